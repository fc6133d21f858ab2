/* pool.c -- independent items on worker threads (the studies' and the
 * program's --jobs N).
 *
 * Each run builds its own world from its own configuration (worlds share no
 * state: tests/test_plant.c checks that one world per thread gives bit for bit
 * what it gives alone), so a run's result does not depend on the thread it ran
 * on or on what ran beside it.  Results are delivered to the caller in item
 * order (emit), so what a caller prints and writes is the same for every N.
 * With N = 1 the items run on the calling thread, one after the other.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_studies.h"

#include <pthread.h>
#include <stdlib.h>
#include <unistd.h>

int ht_default_jobs(void) {
  const long n = sysconf(_SC_NPROCESSORS_ONLN);
  return n >= 1 ? (n > HT_MAX_JOBS ? HT_MAX_JOBS : (int)n) : 1;
}

typedef struct pool {
  long n;
  const ht_pool_ops* ops;
  void* ctx;
  pthread_mutex_t mu;
  long next;    /* next item to hand out (no ops->next)        */
  long emitted; /* items emitted in order                      */
  unsigned char* done;
  int stop;     /* emit or done asked to stop, or stop() did    */
} pool;

/* Next item, or -1; under the lock. */
static long take(pool* p) {
  if (p->stop || (p->ops->stop && p->ops->stop(p->ctx))) return -1;
  if (p->ops->next) return p->ops->next(p->ctx);
  return p->next < p->n ? p->next++ : -1;
}

/* Item i finished; under the lock. */
static void finished(pool* p, long i) {
  if (p->ops->done && p->ops->done(i, p->ctx)) p->stop = 1;
  if (!p->done || i < 0 || i >= p->n) return;
  p->done[i] = 1;
  while (!p->stop && p->emitted < p->n && p->done[p->emitted]) {
    if (p->ops->emit && p->ops->emit(p->emitted, p->ctx)) p->stop = 1;
    p->emitted++;
  }
}

static void* worker(void* arg) {
  pool* p = arg;
  for (;;) {
    pthread_mutex_lock(&p->mu);
    const long i = take(p);
    pthread_mutex_unlock(&p->mu);
    if (i < 0) break;
    p->ops->work(i, p->ctx);
    pthread_mutex_lock(&p->mu);
    finished(p, i);
    pthread_mutex_unlock(&p->mu);
  }
  return NULL;
}

long ht_pool_run(long n, int jobs, const ht_pool_ops* ops, void* ctx) {
  pool p = {.n = n, .ops = ops, .ctx = ctx};
  if (!ops->next && n > 0) {
    p.done = calloc((size_t)n, 1);
    if (!p.done) return -1;
  }
  pthread_mutex_init(&p.mu, NULL);
  if (jobs <= 1) {
    worker(&p);
  } else {
    pthread_t th[HT_MAX_JOBS];
    int started = 0;
    for (int k = 0; k < jobs && k < HT_MAX_JOBS; ++k) {
      if (pthread_create(&th[started], NULL, worker, &p) != 0) break;
      ++started;
    }
    if (started == 0) worker(&p); /* no thread to be had: run here */
    for (int k = 0; k < started; ++k) pthread_join(th[k], NULL);
  }
  pthread_mutex_destroy(&p.mu);
  free(p.done);
  return p.emitted;
}
