/* hydrotherm_calib.h -- calibrating the model to measurements.
 *
 * A targets file (YAML, docs/calibrate.md) names the parameters to fit (keys
 * of `hydrotherm params`, each with bounds and optionally a log scale) and the
 * measurements: a metric of a scenario run (ess_K, emax_K, pavg_W, a signal's
 * mean, min, max or value over a time window) or a time series from a CSV log
 * (a `hydrotherm bench` log or any CSV with t_s and named columns) against
 * the same signal of a scenario run, each with its uncertainty sigma.
 *
 * ht_calib_fit minimizes the weighted sum of squares
 *     cost = sum_i ((model_i - target_i) / sigma_i)^2
 * with GSL's gsl_multifit_nlinear trust region (Levenberg-Marquardt).  Bounds
 * hold by a change of variables (the solver never evaluates outside them);
 * the Jacobian is forward differences, its columns run in parallel (one
 * configuration clone and one world per run).  The covariance of the fitted
 * parameters is s^2 (J^T W J)^-1, J the Jacobian in the physical parameters
 * at the end, s^2 = cost / (m - n) the reduced chi-square.
 *
 * Errors: one line in err, as a bad scenario ("FILE:LINE: key 'KEY': ...").
 */
#ifndef HYDROTHERM_CALIB_H
#define HYDROTHERM_CALIB_H

#include <stdio.h>

#include "hydrotherm/hydrotherm_base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ht_calib ht_calib; /* a targets file and, after a fit, its result */

/* Loads a targets file: its scenarios, CSV logs and parameters are read and
 * checked now.  HT_OK; HT_EFILE (a file cannot be read), HT_EPARSE (bad
 * contents: err names file, line, key, value and what was expected). */
int ht_calib_load(const char* path, ht_calib** out, char* err, size_t errlen);
void ht_calib_free(ht_calib** c);
const char* ht_calib_errmsg(const ht_calib* c);

/* Called after every iteration of the solver (iteration 0: the start). */
typedef void (*ht_calib_progress_fn)(const ht_calib* c, int iteration, double cost, void* user);

typedef struct ht_calib_options {
  int jobs;          /* runs at the same time (threads), >= 1            */
  int max_iter;      /* solver iterations at most                        */
  int geodesic;      /* 1: geodesic acceleration (LM + acceleration)     */
  double xtol, gtol, ftol; /* gsl_multifit_nlinear_test tolerances       */
  ht_calib_progress_fn progress;
  void* user;
  /* 1: run every group of every evaluation (no reuse of a run whose inputs
   * did not change, no skipping of the groups a parameter cannot reach);
   * the fit is the same bit for bit, only slower (for tests and benches) */
  int no_skip;
  /* 1: the final Jacobian in the physical parameters by its own runs, as
   * before; 0 (default): its columns from the solver's last Jacobian (at the
   * same point, a forward difference in each parameter with the step the
   * solver's variable took), and runs only for a column whose step there was
   * below a tenth of the physical one (a parameter at a bound) */
  int final_runs;
  /* the fit also ends when an iteration lowers the cost (chi-square) by less
   * than cost_tol: its step moved the parameters by about sqrt(cost_tol)
   * standard errors (1e-3: 0.03); 0 turns the test off.  Default 1e-3. */
  double cost_tol;
  /* called after each iteration; nonzero ends the fit there, at the best point
   * so far, with the status "interrupted" (the results are those of a fit
   * stopped at the iteration limit).  NULL: never. */
  int (*stop)(void* user);
} ht_calib_options;
void ht_calib_options_default(ht_calib_options* o);

/* Fits.  HT_OK (also when the iteration limit was reached: see
 * ht_calib_status), HT_ESOLVER (a scenario run failed at the start: the
 * message names it), HT_ENOMEM. */
int ht_calib_fit(ht_calib* c, const ht_calib_options* o);
/* After ht_calib_fit: "converged (small step)", "iteration limit", ... */
const char* ht_calib_status(const ht_calib* c);

/* The parameters: name, bounds, start, fitted value and its standard error
 * (INFINITY when the data do not determine it). */
int ht_calib_param_count(const ht_calib* c);
const char* ht_calib_param_name(const ht_calib* c, int i);
typedef struct ht_calib_param {
  double lo, hi;          /* bounds                                     */
  int log_scale;          /* fitted in log(value)                      */
  double initial, value, stderr_;
  double eval_min, eval_max; /* smallest and largest value run          */
} ht_calib_param;
int ht_calib_param_get(const ht_calib* c, int i, ht_calib_param* p);
/* A fitted value within HT_CALIB_NEAR_BOUND of its bound range (hi - lo) of
 * a bound: the data may want a value beyond it.  -1 the lower bound, +1 the
 * upper, 0 neither (or not fitted).  The report (ht_calib_write_report) gives
 * it per parameter ("at_bound") and as a line of "warnings"; `calibrate`
 * prints the same line on stderr (ht_calib_bound_warning). */
#define HT_CALIB_NEAR_BOUND 0.01
int ht_calib_at_bound(const ht_calib* c, int i);
/* The warning for parameter i ("" when it is not at a bound); returns its
 * length. */
int ht_calib_bound_warning(const ht_calib* c, int i, char* out, size_t n);
/* Correlation of parameters i and j (NaN before a fit). */
double ht_calib_correlation(const ht_calib* c, int i, int j);
/* Parameters the data cannot tell apart: the pairs with |correlation| >
 * 0.95, and the near-singular directions of J^T W J.  Writes a text like
 * "A and B (correlation -0.999)" per group; returns the number of groups. */
int ht_calib_unidentifiable(const ht_calib* c, int k, char* out, size_t n);

/* The residuals (a time series gives one per compared sample). */
int ht_calib_residual_count(const ht_calib* c);
typedef struct ht_calib_residual {
  const char* name;   /* measurement name ("name[t=...]" for a series sample) */
  double target, sigma;
  double initial, final_; /* the model at the start and at the end      */
} ht_calib_residual;
int ht_calib_residual_get(const ht_calib* c, int i, ht_calib_residual* r);

typedef struct ht_calib_summary {
  double cost_initial, cost_final; /* sum of squared weighted residuals */
  double chi2_reduced;             /* cost_final / (m - n)              */
  int iterations;
  long evaluations;   /* residual vectors computed (each Jacobian column one) */
  long runs;          /* scenario simulations                               */
  long outside;       /* runs with a parameter outside its bounds (0)       */
  int near_singular;  /* J^T W J near singular                             */
  double wall_s;      /* wall time of the fit                               */
  long runs_reused;   /* group results taken from a run with the same inputs
                         (not counted in runs)                              */
  double cpu_s;       /* CPU time of the process during the fit (user + sys) */
} ht_calib_summary;
int ht_calib_get_summary(const ht_calib* c, ht_calib_summary* s);

/* The report (JSON: parameters, cost_initial, cost_final, residuals,
 * evaluations, correlation, unidentifiable, ...). */
int ht_calib_write_report(const ht_calib* c, FILE* f);
/* The fitted values as a parameter overlay: "params: {key: value}" with a
 * comment header; ht_config_load_yaml loads it over a configuration. */
int ht_calib_write_overlay(const ht_calib* c, FILE* f);

/* Time-series measurements: count, name, and a CSV "t_s,NAME_measured,
 * NAME_initial,NAME_fitted" of the compared samples (for ht_plot). */
int ht_calib_series_count(const ht_calib* c);
const char* ht_calib_series_name(const ht_calib* c, int k);
int ht_calib_write_series(const ht_calib* c, int k, FILE* f);
/* The rows of series k's log that its window: left out (not compared; 0
 * without a window, where every row must lie inside the run). */
long ht_calib_series_dropped(const ht_calib* c, int k);

#ifdef __cplusplus
}
#endif
#endif
