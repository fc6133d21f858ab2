/* store.h -- what the view keeps of the samples (internal to the view).
 *
 * The collector thread takes every sample it drains from the ring into a
 * store: one per second of controller time into the history, every sample's
 * lateness into the jitter window, a change of the fault flags at once into
 * the live buffer; every 50 ms of wall time the latest sample into the live
 * buffer (the page's ~20 Hz); every second the p50/p99 of the last minute's
 * lateness.  All of it is in fixed arrays sized here: taking a sample, the
 * live decimation and the statistics allocate nothing and touch no page the
 * store did not have from the start (tests/test_view_ring.c counts both).
 * The connections read the arrays under the view's mutex.
 */
#ifndef HT_VIEW_STORE_H
#define HT_VIEW_STORE_H

#include <stdint.h>

#include "hydrotherm/hydrotherm_view.h"

#define HT_VIEW_LIVE_N 4096  /* decimated samples (> 3 min at 20 Hz)          */
#define HT_VIEW_HIST_N 7200  /* 1 Hz history: two hours                       */
#define HT_VIEW_JIT_N 16384  /* lateness samples of the last minute (up to 273 Hz) */
#define HT_VIEW_JIT_WINDOW_S 60.0 /* the jitter window, controller time       */

typedef struct ht_view_store {
  ht_view_sample live[HT_VIEW_LIVE_N];
  uint64_t live_seq;            /* samples appended to live                   */
  ht_view_sample hist[HT_VIEW_HIST_N];
  uint64_t hist_seq;
  double jt[HT_VIEW_JIT_N], jl[HT_VIEW_JIT_N]; /* controller time, lateness */
  uint64_t jit_seq;
  double scratch[HT_VIEW_JIT_N]; /* the statistics' working copy              */
  double p50_us, p99_us;        /* of the window (0 until there is one)       */
  uint64_t seen;                /* samples taken                              */
  /* the collector's own */
  ht_view_sample latest;        /* the newest sample taken                    */
  uint64_t pending;             /* taken since the last live entry            */
  double t_hist;                /* controller time of the last history entry  */
  double last_flags;
} ht_view_store;

/* An empty store (the arrays written once, so that their pages are there). */
void ht_view_store_init(ht_view_store* s);
/* One sample, in order: history, jitter window, live on a change of the
 * flags.  1 when live got an entry. */
int ht_view_store_take(ht_view_store* s, const ht_view_sample* x);
/* The latest sample into live, when one came since the last entry; 1 when
 * it did. */
int ht_view_store_live(ht_view_store* s);
/* p50_us and p99_us of the lateness within the last HT_VIEW_JIT_WINDOW_S of
 * controller time (the finite values; order statistics ceil(q n), as a sort
 * would give them). */
void ht_view_store_stats(ht_view_store* s);

#endif
