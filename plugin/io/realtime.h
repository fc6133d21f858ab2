/* realtime.h -- what the bench loop and the virtual bench ask of the kernel
 * for a paced loop: SCHED_FIFO for the calling thread, locked memory and a
 * CPU of its own.  One policy and one set of messages for both (internal to
 * the library). */
#ifndef HT_IO_REALTIME_H
#define HT_IO_REALTIME_H

#include <stdio.h>

/* Asks for, in this order:
 *  - a CPU (cpu >= 0): the calling thread is pinned to CPU cpu, and the
 *    process's other threads (started before: a view's server, its
 *    collector) are moved to the other CPUs the process may use, so that the
 *    loop's CPU runs the loop (threads they start later inherit that);
 *  - memory locking (lock_memory: mlockall(MCL_CURRENT | MCL_FUTURE), the
 *    whole process); once granted, malloc is told never to give memory back
 *    and never to map a large block of its own (M_TRIM_THRESHOLD,
 *    M_MMAP_MAX: a locked page, once faulted in, stays), and 256 KiB of the
 *    calling thread's stack are faulted in now rather than in a period;
 *  - SCHED_FIFO at rt_priority for the calling thread only, when
 *    rt_priority > 0 and the loop is paced by the wall clock (paced; a
 *    lock-step loop waits for its peer, not for the clock, and keeps its
 *    priority; threads started before keep theirs: a view's server stays at
 *    normal priority).
 * Each request that is refused prints one line on msg (when not NULL)
 * naming who, the errno text and what would permit it, and the run goes on
 * without it; one line says what was granted, and a lock-step loop says that
 * it did not ask for SCHED_FIFO.  *rt_granted and *mlock_granted (may be
 * NULL) are set to 1 or 0, *cpu_granted (may be NULL) to the CPU or -1. */
void ht_realtime_request(const char* who, int rt_priority, int lock_memory, int cpu, int paced, FILE* msg,
                         int* rt_granted, int* mlock_granted, int* cpu_granted);

#endif
