/* sink_results.c -- the results sink: a CSV or MAT file through ht_results,
 * a CSV formatted on a writer thread (hydrotherm_run.h).
 *
 * The queue is a ring of nblocks fixed blocks of block_rows rows.  The
 * simulation thread fills the block after the committed ones (wblk) and
 * commits it when full, waiting while every block is committed (the writer
 * holds the oldest); the writer thread takes the oldest committed block,
 * writes its rows through ht_results, and hands it back.  Invariants: the
 * committed blocks are head .. head + count - 1 (mod nblocks) and wblk is the
 * next one; a block is written or dropped whole, in order; after a failed
 * write the writer drops what follows (the file keeps its complete rows:
 * ht_results's own rule) and `failed` tells the simulation thread, which
 * stops at its next row.
 */
#define _GNU_SOURCE /* MAP_ANONYMOUS, MADV_HUGEPAGE */
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>

#include "ht_base.h" /* ht_format_error */
#include "hydrotherm/hydrotherm_results.h"
#include "hydrotherm/hydrotherm_run.h"
#include "run.h"

/* The bytes a CSV value takes on average (Test 1: 76 620 681 bytes for
 * 200 001 rows of 35 columns = 10.9); a MAT value is 8 bytes, also held in
 * memory until the file is written at the end. */
#define CSV_BYTES_PER_VALUE 11.0
/* The queue: about 64 KiB a block, 128 blocks (8 MiB: Test 1's rows of 35
 * columns, 30 000 of them, some 75 ms of the simulation, so a writer that
 * waits for a core on a busy machine seldom holds the simulation up).  The
 * writer is woken once WAKE_BLOCKS are committed (or at the end), not at
 * every block. */
#define BLOCK_BYTES 65536
#define NBLOCKS 128
#define WAKE_BLOCKS 8

typedef struct results_sink {
  char path[4096];
  ht_sink_results_options o;
  ht_results* r;          /* open between begin and end                     */
  long saved;             /* after end: complete rows in the file           */
  int in_place;           /* after end: the file is in place                */
  int reported;           /* a row returned the writer's failure to the run */
  int threaded;           /* this run's rows go through the writer thread   */
  /* the writer thread and its queue (o.threaded) */
  int ncol, block_rows;
  double* mem;            /* NBLOCKS * block_rows * ncol values (mapped)    */
  size_t mem_bytes;       /* its size                                       */
  int fill[NBLOCKS];      /* rows in each committed block                   */
  int head, count;        /* committed blocks (under mu)                    */
  int wblk, cur;          /* the simulation thread's block and its rows     */
  int done;               /* no more blocks (under mu)                      */
  int thread_on;
  pthread_t th;
  pthread_mutex_t mu;
  pthread_cond_t cv_full, cv_free;
  atomic_int failed;      /* a write failed: werr holds the message         */
  char werr[1024];
} results_sink;

static void queue_free(results_sink* s) {
  if (s->mem) munmap(s->mem, s->mem_bytes);
  s->mem = NULL;
}

/* The writer thread. */
static void* writer_main(void* arg) {
  results_sink* s = arg;
  pthread_mutex_lock(&s->mu);
  for (;;) {
    while (s->count == 0 && !s->done) pthread_cond_wait(&s->cv_full, &s->mu);
    if (s->count == 0) break;
    const int b = s->head, rows = s->fill[b];
    pthread_mutex_unlock(&s->mu);
    if (!atomic_load_explicit(&s->failed, memory_order_relaxed)) {
      const double* v = s->mem + (size_t)b * (size_t)s->block_rows * (size_t)s->ncol;
      for (int i = 0; i < rows; ++i, v += s->ncol)
        if (ht_results_write_row(s->r, v) != HT_OK) {
          snprintf(s->werr, sizeof s->werr, "%s", ht_results_errmsg(s->r));
          atomic_store_explicit(&s->failed, 1, memory_order_release);
          break;
        }
    }
    pthread_mutex_lock(&s->mu);
    s->head = (s->head + 1) % NBLOCKS;
    s->count--;
    pthread_cond_signal(&s->cv_free);
  }
  pthread_mutex_unlock(&s->mu);
  return NULL;
}

/* Commits the simulation thread's block; with wait, waits for a free one. */
static void commit(results_sink* s, int wait) {
  pthread_mutex_lock(&s->mu);
  s->fill[s->wblk] = s->cur;
  s->count++;
  if (s->count >= WAKE_BLOCKS) pthread_cond_signal(&s->cv_full);
  s->wblk = (s->wblk + 1) % NBLOCKS;
  s->cur = 0;
  if (wait)
    while (s->count == NBLOCKS) pthread_cond_wait(&s->cv_free, &s->mu);
  pthread_mutex_unlock(&s->mu);
}

/* Ends the writer thread once it has written (or dropped) every block. */
static void writer_stop(results_sink* s) {
  if (!s->thread_on) return;
  if (s->cur > 0) commit(s, 0);
  pthread_mutex_lock(&s->mu);
  s->done = 1;
  pthread_cond_signal(&s->cv_full);
  pthread_mutex_unlock(&s->mu);
  pthread_join(s->th, NULL);
  s->thread_on = 0;
  queue_free(s);
  pthread_mutex_destroy(&s->mu);
  pthread_cond_destroy(&s->cv_full);
  pthread_cond_destroy(&s->cv_free);
}

static int writer_start(results_sink* s, int ncol) {
  s->ncol = ncol;
  s->block_rows = BLOCK_BYTES / (int)sizeof(double) / (ncol > 0 ? ncol : 1);
  if (s->block_rows < 16) s->block_rows = 16;
  queue_free(s);
  /* one mapping asked for huge pages: the simulation thread's first touch of
   * the queue costs a few page faults, not one per 4 kB */
  s->mem_bytes = sizeof(double) * (size_t)NBLOCKS * (size_t)s->block_rows * (size_t)ncol;
  void* m = mmap(NULL, s->mem_bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (m == MAP_FAILED) return HT_ENOMEM;
#ifdef MADV_HUGEPAGE
  (void)madvise(m, s->mem_bytes, MADV_HUGEPAGE);
#endif
  s->mem = m;
  s->head = s->count = s->wblk = s->cur = s->done = 0;
  atomic_store(&s->failed, 0);
  s->werr[0] = '\0';
  pthread_mutex_init(&s->mu, NULL);
  pthread_cond_init(&s->cv_full, NULL);
  pthread_cond_init(&s->cv_free, NULL);
  /* the writer takes no asynchronous signals: they go to the program's
   * threads, and its write(2)s are not interrupted by them */
  sigset_t block, old;
  sigemptyset(&block);
  const int sigs[] = {SIGINT, SIGTERM, SIGHUP, SIGALRM, SIGUSR1, SIGUSR2, SIGQUIT, SIGCHLD};
  for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; ++i) sigaddset(&block, sigs[i]);
  pthread_sigmask(SIG_BLOCK, &block, &old);
  const int rc = pthread_create(&s->th, NULL, writer_main, s);
  pthread_sigmask(SIG_SETMASK, &old, NULL);
  if (rc != 0) {
    pthread_mutex_destroy(&s->mu);
    pthread_cond_destroy(&s->cv_full);
    pthread_cond_destroy(&s->cv_free);
    return HT_ENOMEM;
  }
  s->thread_on = 1;
  return HT_OK;
}

/* Refuses (or, with force, warns about: a positive return) a file over the
 * size limit. */
static int check_size(const results_sink* s, const ht_run_columns* c, char* err, size_t errlen) {
  if (!(c->period_s > 0) || !(c->duration_s > 0)) return HT_OK;
  const double samples = floor(c->duration_s / c->period_s) + 1.0;
  const double rows = floor((samples - 1.0) / (double)c->every) + 2.0; /* + the final state */
  const double per_value =
      ht_results_format_of(s->path) == HT_RESULTS_MAT ? 8.0 : CSV_BYTES_PER_VALUE;
  const double bytes = rows * c->ncol * per_value;
  if (bytes <= HT_RESULTS_LIMIT_BYTES) return HT_OK;
  const double n_every = ceil((double)c->every * bytes / HT_RESULTS_LIMIT_BYTES);
  if (s->o.force) {
    ht_format_error(err, errlen,
                    "'%s' will be about %.3g GB (%.0f rows of %d columns), over the %.0f GB "
                    "limit (--force)",
                    s->path, bytes / 1e9, rows, c->ncol, HT_RESULTS_LIMIT_BYTES / 1e9);
    return 1;
  }
  ht_format_error(err, errlen,
                  "'%s' would be about %.3g GB (%.0f rows of %d columns, duration_s %g / "
                  "period_s %g%s), over the %.0f GB limit: write every N-th sample with --every N "
                  "(N >= %.0f), or pass --force",
                  s->path, bytes / 1e9, rows, c->ncol, c->duration_s, c->period_s,
                  c->every > 1 ? ", --every" : "", HT_RESULTS_LIMIT_BYTES / 1e9, n_every);
  return HT_EINVAL;
}

static int results_begin(void* content, const ht_run_columns* c, char* err, size_t errlen) {
  results_sink* s = content;
  s->saved = 0;
  s->in_place = 0;
  s->reported = 0;
  if (s->o.compress && ht_results_format_of(s->path) != HT_RESULTS_MAT) {
    ht_format_error(err, errlen, "'%s': compression applies to a .mat file", s->path);
    return HT_EINVAL;
  }
  const int warn = check_size(s, c, err, errlen);
  if (warn < 0) return warn;
  char e[1024];
  const ht_results_spec rs = {c->ncol, c->names, c->units, c->scenario};
  s->r = ht_results_open(s->path, &rs, e, sizeof e);
  if (!s->r) {
    ht_format_error(err, errlen, "%s", e);
    return HT_EINVAL;
  }
  if (c->meta && ht_results_set_meta(s->r, c->meta) != HT_OK) {
    ht_results_abort(&s->r);
    ht_format_error(err, errlen, "'%s': out of memory", s->path);
    return HT_ENOMEM;
  }
  if (ht_results_format_of(s->path) == HT_RESULTS_MAT) {
    if (s->o.compress) ht_results_set_compress(s->r, 1);
    /* the rows the run will give (hydrotherm_run.h: ceil(samples / every),
     * and the end state when it is not the last of them), so the file is
     * laid out once (a hint: another count lays it out anew) */
    if (c->period_s > 0 && c->duration_s > 0 && c->duration_s / c->period_s < 1e9) {
      const double d = c->duration_s, p = c->period_s;
      const long last = (long)floor(d / p + 1e-9); /* the last sample's index */
      const long taken = last / c->every;          /* the last taken, / every */
      const int final_new = (double)(taken * c->every) * p < d - 1e-9 * fmax(1.0, d);
      (void)ht_results_reserve(s->r, taken + 1 + final_new);
    }
  }
  s->threaded = s->o.threaded == HT_SINK_THREAD_AUTO
                    ? !(ht_results_format_of(s->path) == HT_RESULTS_MAT && s->o.compress)
                    : s->o.threaded != 0;
  if (s->threaded && writer_start(s, c->ncol) != HT_OK) {
    ht_results_abort(&s->r);
    ht_format_error(err, errlen, "'%s': out of memory for the writer thread", s->path);
    return HT_ENOMEM;
  }
  return warn; /* HT_OK or the size warning */
}

static int results_row(void* content, const double* v, char* err, size_t errlen) {
  results_sink* s = content;
  if (!s->threaded) {
    if (ht_results_write_row(s->r, v) == HT_OK) return HT_OK;
    ht_format_error(err, errlen, "%s", ht_results_errmsg(s->r));
    s->reported = 1;
    return HT_EFILE;
  }
  if (atomic_load_explicit(&s->failed, memory_order_acquire)) {
    ht_format_error(err, errlen, "%s", s->werr);
    s->reported = 1;
    return HT_EFILE;
  }
  double* dst = s->mem + ((size_t)s->wblk * (size_t)s->block_rows + (size_t)s->cur) * (size_t)s->ncol;
  memcpy(dst, v, sizeof(double) * (size_t)s->ncol);
  if (++s->cur == s->block_rows) commit(s, 1);
  return HT_OK;
}

static int results_end(void* content, const ht_run_result* res, char* err, size_t errlen) {
  results_sink* s = content;
  writer_stop(s);
  if (!s->r) return HT_OK;
  if (!res->started) { /* refused before the run: nothing is kept */
    ht_results_abort(&s->r);
    return HT_OK;
  }
  /* a failure of the writer thread the run has not been told of */
  int rc = HT_OK;
  int known = s->reported; /* its message is out */
  if (!known && atomic_load(&s->failed)) {
    ht_format_error(err, errlen, "%s", s->werr);
    rc = HT_EFILE;
    known = 1;
  }
  const int csv = ht_results_format_of(s->path) != HT_RESULTS_MAT;
  long saved = 0;
  if (csv && ht_results_flush(s->r) != HT_OK) {
    if (!known) ht_format_error(err, errlen, "%s", ht_results_errmsg(s->r));
    rc = HT_EFILE;
    known = 1;
  }
  if (csv) saved = ht_results_rows_saved(s->r);
  const long rows = ht_results_rows(s->r);
  char e[1024];
  if (ht_results_close(&s->r, e, sizeof e) != HT_OK) {
    if (!known) ht_format_error(err, errlen, "%s", e);
    rc = HT_EFILE;
    s->in_place = csv && saved > 0;
  } else {
    s->in_place = 1;
    if (!csv) saved = rows;
  }
  s->saved = s->in_place ? saved : 0;
  if (s->reported && rc == HT_OK) rc = HT_EFILE;
  return rc;
}

static void results_free(void* content) {
  results_sink* s = content;
  if (!s) return;
  writer_stop(s);
  ht_results_abort(&s->r);
  queue_free(s);
  free(s);
}

static const ht_sink_ops k_results_ops = {
    .begin = results_begin, .row = results_row, .end = results_end, .free = results_free};

ht_sink* ht_sink_results(const char* path, const ht_sink_results_options* o) {
  const ht_sink_results_options def = HT_SINK_RESULTS_OPTIONS_INIT;
  if (!path || strlen(path) >= sizeof((results_sink*)0)->path) return NULL;
  results_sink* s = calloc(1, sizeof *s);
  if (!s) return NULL;
  snprintf(s->path, sizeof s->path, "%s", path);
  s->o = o ? *o : def;
  ht_sink* k = ht_sink_create(&k_results_ops, s, s->o.every, 1);
  if (!k) free(s);
  return k;
}

long ht_sink_results_saved(const ht_sink* k) {
  return k && k->ops == &k_results_ops ? ((const results_sink*)k->content)->saved : 0;
}

int ht_sink_results_in_place(const ht_sink* k) {
  return k && k->ops == &k_results_ops ? ((const results_sink*)k->content)->in_place : 0;
}
