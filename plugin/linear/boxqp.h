/* boxqp.h -- a dense convex QP with bounds on the variables only:
 *
 *   min 1/2 x'Hx + g'x   subject to  lo <= x <= hi
 *
 * H symmetric positive definite (n x n, row-major).  Primal active-set
 * method: each iteration solves the equality-constrained problem on the free
 * variables by Cholesky (LAPACK dpotrf/dpotrs), steps to the nearest
 * blocking bound, and releases the bound whose multiplier is most negative
 * once no step is left.  Finite for a positive definite H; warm-started from x
 * and a working set.  Internal to plugin/linear. */
#ifndef HT_BOXQP_H
#define HT_BOXQP_H

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ht_boxqp_info {
  int iterations;   /* active-set iterations (one Cholesky each)           */
  int active;       /* bounds active at the solution                       */
  int converged;    /* 1: the KKT conditions hold (within the tolerance)   */
} ht_boxqp_info;

/* Solves the QP.  x: start (clipped to the bounds) and solution; ws (n):
 * the working set, -1 at lo, +1 at hi, 0 free, in (a warm start) and out;
 * lambda (n, may be NULL): the bounds' multipliers at the solution (>= 0:
 * at lo, lambda = (Hx + g)_i; at hi, lambda = -(Hx + g)_i; free 0).
 * Returns 0, or -1 (out of memory, or H_FF not positive definite). */
int ht_boxqp_solve(int n, const double* H, const double* g, const double* lo, const double* hi,
                   double* x, signed char* ws, double* lambda, int max_iter, ht_boxqp_info* info);

/* The KKT conditions' worst violation at x: max over i of the bound violation,
 * |grad_i| for a variable strictly inside its bounds, and the wrong-signed
 * part of grad_i at a bound (a variable at lo needs grad_i >= 0, at hi
 * grad_i <= 0).  grad = Hx + g.  at_tol: how near a bound counts as at it. */
double ht_boxqp_kkt(int n, const double* H, const double* g, const double* lo, const double* hi,
                    const double* x, double at_tol);

#ifdef __cplusplus
}
#endif
#endif
