/* sweep_cost.c -- what a sweep point costs besides its run, against a run of
 * Test 1 (2000 s, default parameters).
 *
 * Three sweeps through the library (ht_sweep_create + ht_sweep_run, one
 * thread), each of N points:
 *   - data:  --vary duration_s=0:0:N, i.e. N points that differ only in run
 *     data: one compiled model, each point's world ht_world_create_like of it
 *     (share_model = 1, the default);
 *   - model: the same points with share_model = 0: each point builds its own
 *     model (ht_scenario_build + ht_world_init), as a parameter change does;
 *   - param: --vary K_P=0.5:0.8:N on duration_s = 0, a parameter change per
 *     point (a new model each).
 * A point of duration 0 is everything a point does but the integration: the
 * configuration copy and its values, the world (new model or new data), the
 * run's start at t = 0 (the first controller sample), the metrics and the
 * row.  Each is timed as the median over R repetitions and printed per point
 * and as a fraction of the median Test 1 run.  Wall time on a shared machine:
 * read the ratios of one run, not the absolute times.
 *   usage: ht_sweep_cost [REPS [N]]   (default 5, 200)
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_studies.h"

static int cmp(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

static double median(double* v, int n) {
  qsort(v, (size_t)n, sizeof *v, cmp);
  return v[n / 2];
}

/* Seconds of one sweep of the grid `vary` (share as given). */
static double sweep_s(const ht_config* base, const char* vary, int share) {
  ht_sweep_def d = HT_SWEEP_DEF_INIT;
  char err[1024];
  if (ht_sweep_add_vary(&d, vary, err, sizeof err) != HT_OK ||
      ht_sweep_parse_metrics(&d, "steps", err, sizeof err) != HT_OK) {
    fprintf(stderr, "ht_sweep_cost: %s\n", err);
    exit(1);
  }
  ht_sweep_options o = HT_SWEEP_OPTIONS_INIT;
  o.def = &d;
  o.base = base;
  o.share_model = share;
  ht_sweep* s = NULL;
  if (ht_sweep_create(&o, &s, err, sizeof err) != HT_OK) {
    fprintf(stderr, "ht_sweep_cost: %s\n", err);
    exit(1);
  }
  const double t0 = ht_monotonic_s();
  const long n = ht_sweep_run(s, 1);
  const double t = ht_monotonic_s() - t0;
  long failed = 0;
  ht_sweep_counts(s, NULL, NULL, &failed);
  if (n != ht_sweep_npoints(s) || failed) {
    fprintf(stderr, "ht_sweep_cost: %s: %ld of %ld points, %ld failed\n", vary, n,
            ht_sweep_npoints(s), failed);
    exit(1);
  }
  ht_sweep_free(&s);
  return t;
}

int main(int argc, char** argv) {
  const int R = argc > 1 ? atoi(argv[1]) : 5;
  const long N = argc > 2 ? atol(argv[2]) : 200;
  if (R < 1 || R > 1000 || N < 2 || N > 100000) return 2;
  ht_config* base = ht_config_create();
  ht_config* base0 = ht_config_create(); /* duration_s = 0 for the K_P points */
  if (!base || !base0 || ht_config_set(base0, "duration_s", 0.0, NULL, 0) != HT_OK) return 1;
  double* tr = calloc((size_t)R, sizeof(double));
  double* td = calloc((size_t)R, sizeof(double));
  double* tm = calloc((size_t)R, sizeof(double));
  double* tp = calloc((size_t)R, sizeof(double));
  char data[64], param[64];
  snprintf(data, sizeof data, "duration_s=0:0:%ld", N);
  snprintf(param, sizeof param, "K_P=0.5:0.8:%ld", N);
  for (int i = 0; i < R; ++i) {
    tr[i] = sweep_s(base, "duration_s=2000:2000:1", 1); /* a Test 1 run, as a sweep point */
    td[i] = sweep_s(base, data, 1) / (double)N;
    tm[i] = sweep_s(base, data, 0) / (double)N;
    tp[i] = sweep_s(base0, param, 1) / (double)N;
  }
  const double r = median(tr, R), d = median(td, R), m = median(tm, R), p = median(tp, R);
  printf("Test 1 (2000 s) as one sweep point, median of %d: %.3f s\n", R, r);
  printf("per point besides its run (%ld points of duration 0, median of %d):\n", N, R);
  printf("  new data on the shared model (ht_world_create_like): %.3f ms = %.4f %% of the run\n",
         1e3 * d, 100 * d / r);
  printf("  a new model for the same values (share_model = 0):   %.3f ms = %.4f %%\n", 1e3 * m,
         100 * m / r);
  printf("  a parameter change (K_P, a new model each):          %.3f ms = %.4f %%\n", 1e3 * p,
         100 * p / r);
  free(tr);
  free(td);
  free(tm);
  free(tp);
  ht_config_free(&base);
  ht_config_free(&base0);
  return 0;
}
