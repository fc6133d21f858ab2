/* store.c -- the view's sample store (store.h): fixed arrays, no allocation. */
#include "store.h"

#include <math.h>
#include <string.h>

void ht_view_store_init(ht_view_store* s) {
  memset(s, 0, sizeof *s);
  s->t_hist = -INFINITY;
  s->last_flags = -1;
}

int ht_view_store_take(ht_view_store* s, const ht_view_sample* x) {
  int live = 0;
  s->latest = *x;
  ++s->pending;
  ++s->seen;
  s->jt[s->jit_seq % HT_VIEW_JIT_N] = x->t_s;
  s->jl[s->jit_seq % HT_VIEW_JIT_N] = x->late_us;
  ++s->jit_seq;
  if (x->t_s >= s->t_hist + 1.0 || x->t_s < s->t_hist) {
    s->hist[s->hist_seq % HT_VIEW_HIST_N] = *x;
    ++s->hist_seq;
    s->t_hist = x->t_s;
  }
  /* a change of the fault flags is shown at once */
  if (x->flags != s->last_flags) {
    s->live[s->live_seq % HT_VIEW_LIVE_N] = *x;
    ++s->live_seq;
    s->last_flags = x->flags;
    s->pending = 0;
    live = 1;
  }
  return live;
}

int ht_view_store_live(ht_view_store* s) {
  if (!s->seen || !s->pending) return 0;
  s->live[s->live_seq % HT_VIEW_LIVE_N] = s->latest;
  ++s->live_seq;
  s->pending = 0;
  return 1;
}

static void swap(double* a, size_t i, size_t j) {
  const double t = a[i];
  a[i] = a[j];
  a[j] = t;
}

/* The k-th smallest (from 0) of a[0..n), in place (quickselect, a three-way
 * partition about the median of three, so that runs of equal values cost
 * nothing): afterwards a[i] <= a[k] for i < k. */
static double kth(double* a, size_t n, size_t k) {
  size_t lo = 0, hi = n;
  while (hi - lo > 1) {
    const double x = a[lo], y = a[lo + (hi - lo) / 2], z = a[hi - 1];
    const double mn = x < y ? x : y, mx = x < y ? y : x;
    const double p = z < mn ? mn : z > mx ? mx : z;
    size_t lt = lo, i = lo, gt = hi; /* [lo,lt) < p, [lt,gt) == p, [gt,hi) > p */
    while (i < gt) {
      if (a[i] < p)
        swap(a, lt++, i++);
      else if (a[i] > p)
        swap(a, i, --gt);
      else
        ++i;
    }
    if (k < lt)
      hi = lt;
    else if (k >= gt)
      lo = gt;
    else
      return p;
  }
  return a[k];
}

void ht_view_store_stats(ht_view_store* s) {
  const uint64_t n = s->jit_seq < HT_VIEW_JIT_N ? s->jit_seq : HT_VIEW_JIT_N;
  if (!n) return;
  const double t_last = s->jt[(s->jit_seq - 1) % HT_VIEW_JIT_N];
  size_t m = 0;
  for (uint64_t k = 0; k < n; ++k) {
    const uint64_t i = (s->jit_seq - 1 - k) % HT_VIEW_JIT_N;
    if (s->jt[i] < t_last - HT_VIEW_JIT_WINDOW_S) break;
    if (isfinite(s->jl[i])) s->scratch[m++] = s->jl[i];
  }
  if (!m) return;
  const size_t k99 = (size_t)ceil(0.99 * (double)m) - 1, k50 = (size_t)ceil(0.50 * (double)m) - 1;
  s->p99_us = kth(s->scratch, m, k99);
  s->p50_us = kth(s->scratch, k99 + 1, k50); /* a[0..k99] holds the k99 + 1 smallest */
}
