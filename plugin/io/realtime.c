/* realtime.c -- SCHED_FIFO and locked memory for a paced loop (realtime.h). */
#define _GNU_SOURCE
#include "realtime.h"

#include <errno.h>
#include <sched.h>
#include <string.h>
#include <sys/mman.h>

void ht_realtime_request(const char* who, int rt_priority, int lock_memory, int paced, FILE* msg,
                         int* rt_granted, int* mlock_granted) {
  int rt = 0, ml = 0;
  if (!who) who = "bench";
  if (lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
      ml = 1;
    else if (msg)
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
  if (msg && (rt || ml)) {
    char pr[48] = "";
    if (rt) snprintf(pr, sizeof pr, "SCHED_FIFO priority %d", rt_priority);
    fprintf(msg, "hydrotherm: %s: granted %s%s%s\n", who, pr, rt && ml ? " and " : "", ml ? "locked memory" : "");
  }
  if (msg) fflush(msg);
  if (rt_granted) *rt_granted = rt;
  if (mlock_granted) *mlock_granted = ml;
}
