/* realtime.h -- what the bench loop and the virtual bench ask of the kernel
 * for a paced loop: SCHED_FIFO for the calling thread and locked memory.  One
 * policy and one set of messages for both (internal to the library). */
#ifndef HT_IO_REALTIME_H
#define HT_IO_REALTIME_H

#include <stdio.h>

/* Asks for memory locking (lock_memory: mlockall(MCL_CURRENT | MCL_FUTURE),
 * the whole process) and, when rt_priority > 0 and the loop is paced by the
 * wall clock (paced; a lock-step loop waits for its peer, not for the clock,
 * and keeps its priority), SCHED_FIFO at rt_priority for the calling thread
 * only (threads started before keep theirs: a view's server stays at normal
 * priority).  Each request that is refused prints one line on msg (when not
 * NULL) naming who, the errno text and what would permit it, and the run
 * goes on without it; one line says what was granted, and a lock-step loop
 * says that it did not ask.  *rt_granted and *mlock_granted (may be NULL)
 * are set to 1 or 0. */
void ht_realtime_request(const char* who, int rt_priority, int lock_memory, int paced, FILE* msg,
                         int* rt_granted, int* mlock_granted);

#endif
