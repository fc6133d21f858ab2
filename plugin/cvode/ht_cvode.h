/* ht_cvode.h -- the only door to SUNDIALS CVODE.
 *
 * libht_cvode.so links SUNDIALS 6's static archives privately and exports only
 * these functions, so that they cannot collide with the old SUNDIALS copy inside
 * Simbody's libSimTKmath (docs/design-notes.md, "Linking SUNDIALS 6 beside
 * Simbody").  The interface speaks plain
 * C arrays: no SUNDIALS type crosses it.
 */
#ifndef HT_CVODE_H
#define HT_CVODE_H

#include <stddef.h>

#if defined(HT_CV_BUILD)
#define HT_CV_API __attribute__((visibility("default")))
#else
#define HT_CV_API
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Right-hand side: ydot = f(t, y).  0 ok, >0 recoverable (CVODE retries with a
 * smaller step), <0 fatal. */
typedef int (*ht_cv_rhs_fn)(double t, const double* y, double* ydot, void* user);

typedef struct ht_cv ht_cv;

typedef struct ht_cv_stats {
  long steps, rhs_evals, rhs_evals_jac, jac_evals, err_test_fails, nonlin_fails, nonlin_iters;
  int last_order;
  double last_step;
} ht_cv_stats;

/* BDF + Newton + dense direct solver with a difference-quotient Jacobian.
 * atol has n entries.  Returns NULL with a message in err on failure. */
HT_CV_API ht_cv* ht_cv_create(int n, double t0, const double* y0, ht_cv_rhs_fn f, void* user,
                              double rtol, const double* atol, char* err, size_t errlen);
/* Restart from (t0, y0) after an input jump. */
HT_CV_API int ht_cv_reinit(ht_cv* cv, double t0, const double* y0);
/* Integrate exactly to tstop (stop time), leaving y(tstop) in y. 0 ok, <0 failure. */
HT_CV_API int ht_cv_advance(ht_cv* cv, double tstop, double* y);
HT_CV_API void ht_cv_set_max_step(ht_cv* cv, double hmax);
/* Steps between Jacobian re-evaluations (CVodeSetJacEvalFrequency). */
HT_CV_API void ht_cv_set_jac_every(ht_cv* cv, long steps);
HT_CV_API void ht_cv_get_stats(const ht_cv* cv, ht_cv_stats* s);
/* Adds add's counters to the ones ht_cv_get_stats reports (a copy's solver,
 * rebuilt by a replay, takes over the counters of the run it copies). */
HT_CV_API void ht_cv_add_counters(ht_cv* cv, const ht_cv_stats* add);
/* Index of the component with the largest weighted local error estimate. */
HT_CV_API int ht_cv_worst_component(const ht_cv* cv);
HT_CV_API double ht_cv_current_time(const ht_cv* cv);
HT_CV_API const char* ht_cv_errmsg(const ht_cv* cv);
HT_CV_API void ht_cv_free(ht_cv** cv);

#ifdef __cplusplus
}
#endif
#endif
