/* realtime.c -- a CPU, locked memory and SCHED_FIFO for a paced loop
 * (realtime.h). */
#define _GNU_SOURCE
#include "realtime.h"

#include <dirent.h>
#include <errno.h>
#include <malloc.h>
#include <sched.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#define STACK_PREFAULT (256 * 1024)

/* "0-1", "0,2-3": the CPUs of s */
static void cpus_text(const cpu_set_t* s, char* b, size_t n) {
  size_t o = 0;
  b[0] = '\0';
  for (int c = 0; c < CPU_SETSIZE && o + 16 < n; ++c) {
    if (!CPU_ISSET(c, s)) continue;
    int e = c;
    while (e + 1 < CPU_SETSIZE && CPU_ISSET(e + 1, s)) ++e;
    o += (size_t)snprintf(b + o, n - o, "%s%d", o ? "," : "", c);
    if (e > c) o += (size_t)snprintf(b + o, n - o, "-%d", e);
    c = e;
  }
  if (!b[0]) snprintf(b, n, "none");
}

/* The other threads of this process onto the CPUs of s (those that end
 * meanwhile are no matter). */
static void move_other_threads(const cpu_set_t* s) {
  const pid_t self = gettid();
  DIR* d = opendir("/proc/self/task");
  if (!d) return;
  struct dirent* e;
  while ((e = readdir(d)) != NULL) {
    const long tid = strtol(e->d_name, NULL, 10);
    if (tid > 0 && tid != self) (void)sched_setaffinity((pid_t)tid, sizeof *s, s);
  }
  closedir(d);
}

/* Faults the next STACK_PREFAULT bytes of this thread's stack in (locked
 * from now on), so that a deeper call in a period does not fault. */
static __attribute__((noinline)) void prefault_stack(void) {
  volatile unsigned char b[STACK_PREFAULT];
  for (size_t i = 0; i < sizeof b; i += 4096) b[i] = 0;
  b[sizeof b - 1] = 0;
}

static int pin(const char* who, int cpu, FILE* msg) {
  cpu_set_t allowed, one;
  CPU_ZERO(&allowed);
  if (sched_getaffinity(0, sizeof allowed, &allowed) != 0) CPU_ZERO(&allowed);
  char txt[256];
  cpus_text(&allowed, txt, sizeof txt);
  int ok = 0;
  errno = EINVAL;
  if (cpu < CPU_SETSIZE) {
    CPU_ZERO(&one);
    CPU_SET(cpu, &one);
    ok = CPU_ISSET(cpu, &allowed) && sched_setaffinity(0, sizeof one, &one) == 0;
  }
  if (!ok) {
    if (msg)
      fprintf(msg, "hydrotherm: %s: CPU %d not permitted (%s; this process may run on CPUs %s): running on "
                   "any of them\n", who, cpu, strerror(errno), txt);
    return 0;
  }
  CPU_CLR(cpu, &allowed);
  if (CPU_COUNT(&allowed) > 0) move_other_threads(&allowed);
  return 1;
}

void ht_realtime_request(const char* who, int rt_priority, int lock_memory, int cpu, int paced, FILE* msg,
                         int* rt_granted, int* mlock_granted, int* cpu_granted) {
  int rt = 0, ml = 0, pc = 0;
  if (!who) who = "bench";
  if (cpu >= 0) pc = pin(who, cpu, msg);
  if (lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      ml = 1;
      /* what is faulted in stays: no trimming of the heap, no block of its
       * own mapped (and unmapped) for a large allocation */
      mallopt(M_TRIM_THRESHOLD, -1);
      mallopt(M_MMAP_MAX, 0);
      prefault_stack();
    } else if (msg)
      fprintf(msg, "hydrotherm: %s: memory locking not permitted (%s; needs CAP_IPC_LOCK or a "
                   "memlock limit): running unlocked\n", who, strerror(errno));
  }
  if (rt_priority > 0 && !paced) {
    if (msg)
      fprintf(msg, "hydrotherm: %s: lock-step: SCHED_FIFO not asked for (nothing waits for the "
                   "clock): running at normal priority\n", who);
  } else if (rt_priority > 0) {
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = rt_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0)
      rt = 1;
    else if (msg)
      fprintf(msg, "hydrotherm: %s: SCHED_FIFO priority %d not permitted (%s; needs "
                   "CAP_SYS_NICE or an rtprio limit): running at normal priority\n",
              who, rt_priority, strerror(errno));
  }
  if (msg && (rt || ml || pc)) {
    /* "granted A", "granted A and B", "granted A, B and C" */
    char part[3][48];
    int k = 0;
    if (rt) snprintf(part[k++], sizeof part[0], "SCHED_FIFO priority %d", rt_priority);
    if (ml) snprintf(part[k++], sizeof part[0], "locked memory");
    if (pc) snprintf(part[k++], sizeof part[0], "CPU %d", cpu);
    fprintf(msg, "hydrotherm: %s: granted %s%s%s%s%s\n", who, part[0], k == 3 ? ", " : k == 2 ? " and " : "",
            k >= 2 ? part[1] : "", k == 3 ? " and " : "", k == 3 ? part[2] : "");
  }
  if (msg) fflush(msg);
  if (rt_granted) *rt_granted = rt;
  if (mlock_granted) *mlock_granted = ml;
  if (cpu_granted) *cpu_granted = pc ? cpu : -1;
}
