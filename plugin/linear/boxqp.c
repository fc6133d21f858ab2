/* boxqp.c -- the bound-constrained dense QP of the MPC (boxqp.h). */
#include "boxqp.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <lapacke.h> /* LAPACK through its C interface (liblapacke) */

static void gradient(int n, const double* H, const double* g, const double* x, double* gr) {
  for (int i = 0; i < n; ++i) {
    double v = g[i];
    for (int j = 0; j < n; ++j) v += H[i * n + j] * x[j];
    gr[i] = v;
  }
}

int ht_boxqp_solve(int n, const double* H, const double* g, const double* lo, const double* hi,
                   double* x, signed char* ws, double* lambda, int max_iter, ht_boxqp_info* info) {
  ht_boxqp_info inf = {0, 0, 0};
  double* gr = malloc(sizeof(double) * (size_t)n);
  double* p = malloc(sizeof(double) * (size_t)n);
  double* Hf = malloc(sizeof(double) * (size_t)n * (size_t)n);
  int* fi = malloc(sizeof(int) * (size_t)n);
  int rc = -1;
  if (!gr || !p || !Hf || !fi) goto out;
  /* a feasible start consistent with the working set */
  for (int i = 0; i < n; ++i) {
    if (ws[i] < 0) x[i] = lo[i];
    else if (ws[i] > 0) x[i] = hi[i];
    else if (!(x[i] >= lo[i])) x[i] = lo[i], ws[i] = -1;
    else if (x[i] > hi[i]) x[i] = hi[i], ws[i] = 1;
    if (lo[i] == hi[i]) x[i] = lo[i], ws[i] = -1;
  }
  double scale = 0;
  for (int i = 0; i < n; ++i) scale = fmax(scale, fabs(H[i * n + i]));
  /* after a full Newton step on the free set x is that working set's minimum:
   * the next step would be rounding alone, which on an ill-conditioned H_FF
   * need not fall below any fixed tolerance (the solver then stepped to
   * max_iter without converging), so the multipliers are checked at once */
  int at_min = 0;
  for (int it = 0; it < max_iter; ++it) {
    inf.iterations = it + 1;
    gradient(n, H, g, x, gr);
    int nf = 0;
    for (int i = 0; i < n; ++i)
      if (ws[i] == 0) fi[nf++] = i;
    memset(p, 0, sizeof(double) * (size_t)n);
    double pmax = 0, xmax = 0;
    if (nf > 0 && !at_min) {
      /* H_FF p_F = -grad_F (column-major = row-major for a symmetric matrix) */
      for (int a = 0; a < nf; ++a)
        for (int b = 0; b < nf; ++b) Hf[a * nf + b] = H[fi[a] * n + fi[b]];
      double* rhs = gr; /* reuse: only the free entries are needed */
      double* b = malloc(sizeof(double) * (size_t)nf);
      if (!b) goto out;
      for (int a = 0; a < nf; ++a) b[a] = -rhs[fi[a]];
      int info_l = LAPACKE_dpotrf_work(LAPACK_COL_MAJOR, 'U', nf, Hf, nf);
      if (info_l == 0) info_l = LAPACKE_dpotrs_work(LAPACK_COL_MAJOR, 'U', nf, 1, Hf, nf, b, nf);
      if (info_l != 0) {
        free(b);
        goto out;
      }
      for (int a = 0; a < nf; ++a) {
        p[fi[a]] = b[a];
        pmax = fmax(pmax, fabs(b[a]));
        xmax = fmax(xmax, fabs(x[fi[a]]));
      }
      free(b);
    }
    if (at_min || pmax <= 1e-12 * (1.0 + xmax)) {
      /* at the minimum on this working set: check the multipliers */
      at_min = 0;
      int worst = -1;
      double wl = -1e-10 * (1.0 + scale);
      for (int i = 0; i < n; ++i) {
        if (ws[i] == 0 || lo[i] == hi[i]) continue;
        const double l = ws[i] < 0 ? gr[i] : -gr[i];
        if (l < wl) wl = l, worst = i;
      }
      if (worst < 0) {
        inf.converged = 1;
        break;
      }
      ws[worst] = 0;
      continue;
    }
    /* step toward the minimum until a bound blocks */
    double alpha = 1.0;
    int block = -1;
    signed char side = 0;
    for (int a = 0; a < nf; ++a) {
      const int i = fi[a];
      if (p[i] < 0) {
        const double s = (lo[i] - x[i]) / p[i];
        if (s < alpha) alpha = s, block = i, side = -1;
      } else if (p[i] > 0) {
        const double s = (hi[i] - x[i]) / p[i];
        if (s < alpha) alpha = s, block = i, side = 1;
      }
    }
    if (alpha < 0) alpha = 0;
    for (int a = 0; a < nf; ++a) x[fi[a]] += alpha * p[fi[a]];
    if (block >= 0) {
      ws[block] = side;
      x[block] = side < 0 ? lo[block] : hi[block];
    } else {
      at_min = 1; /* the full step: the minimum on this working set */
    }
  }
  gradient(n, H, g, x, gr);
  for (int i = 0; i < n; ++i) {
    if (ws[i] != 0) inf.active++;
    if (lambda) lambda[i] = ws[i] < 0 ? gr[i] : ws[i] > 0 ? -gr[i] : 0.0;
  }
  rc = 0;
out:
  free(gr);
  free(p);
  free(Hf);
  free(fi);
  if (info) *info = inf;
  return rc;
}

double ht_boxqp_kkt(int n, const double* H, const double* g, const double* lo, const double* hi,
                    const double* x, double at_tol) {
  double worst = 0;
  for (int i = 0; i < n; ++i) {
    double gi = g[i];
    for (int j = 0; j < n; ++j) gi += H[i * n + j] * x[j];
    worst = fmax(worst, fmax(lo[i] - x[i], x[i] - hi[i]));
    const int at_lo = x[i] <= lo[i] + at_tol, at_hi = x[i] >= hi[i] - at_tol;
    if (at_lo && at_hi) continue;
    if (at_lo) worst = fmax(worst, -gi);
    else if (at_hi) worst = fmax(worst, gi);
    else worst = fmax(worst, fabs(gi));
  }
  return worst;
}
