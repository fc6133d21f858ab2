/* model_cost.c -- what a new model or a new data costs against a run.
 *
 * Sweeps and calibration make hundreds of runs.  This times, over R
 * repetitions (median), for Test 1 (2000 s, default parameters):
 *   - build: ht_config_create + ht_bench_build + ht_world_init (a new model:
 *     a changed parameter set, Simbody system compiled);
 *   - like:  ht_world_create_like (new data on the same model);
 *   - copy:  ht_world_copy (a checkpoint of the data) of a world at 1995 s
 *     (5 s after the last forced restart when they are every 10 s);
 *     it replays the run from its last CVODE restart, so it is timed with
 *     checkpoint_every_s = 0 (the default: no forced restart, Test 1 has no
 *     input jump either, so the copy replays all 2000 s) and 10 s;
 *   - run:   ht_world_run of the whole 2000 s (for both settings).
 * and prints each as a fraction of the run, with the solver counts of both
 * settings (machine-independent).  Wall time on a shared machine:
 * read the ratios of one run, not the absolute times.
 *   usage: ht_model_cost [REPS]   (default 5)
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "hydrotherm/hydrotherm.h"

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int cmp(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

static double median(double* v, int n) {
  qsort(v, (size_t)n, sizeof *v, cmp);
  return v[n / 2];
}

static int measure(int R, double every_s) {
  double* tb = calloc((size_t)R, sizeof(double));
  double* tl = calloc((size_t)R, sizeof(double));
  double* tc = calloc((size_t)R, sizeof(double));
  double* tr = calloc((size_t)R, sizeof(double));
  ht_stats st = {0};
  for (int i = 0; i < R; ++i) {
    double t0 = now_s();
    ht_config* c = ht_config_create();
    ht_world* w = ht_world_create();
    ht_run_options o;
    ht_run_options_default(&o);
    o.checkpoint_every_s = every_s;
    if (ht_bench_build(w, c, NULL) || ht_world_init(w, &o)) {
      fprintf(stderr, "ht_model_cost: %s\n", ht_world_errmsg(w));
      return 1;
    }
    tb[i] = now_s() - t0;
    t0 = now_s();
    ht_world* d = ht_world_create_like(w);
    tl[i] = now_s() - t0;
    t0 = now_s();
    if (ht_world_run(w, 2000.0, NULL, NULL)) return 1;
    tr[i] = now_s() - t0;
    ht_world_get_stats(w, &st);
    /* the checkpoint: 5 s into a restart interval of 10 s */
    ht_world* e = ht_world_create_like(w);
    if (!e || ht_world_run(e, 1995.0, NULL, NULL)) return 1;
    t0 = now_s();
    if (ht_world_copy(d, e)) return 1;
    ht_world_free(&e);
    tc[i] = now_s() - t0;
    ht_world_free(&d);
    ht_world_free(&w);
    ht_config_free(&c);
  }
  const double b = median(tb, R), l = median(tl, R), cp = median(tc, R), r = median(tr, R);
  printf("Test 1, 2000 s, checkpoint_every_s %g, median of %d: run %.3f s (steps %ld, rhs_evals %ld, "
         "jac_evals %ld, restarts %ld); new model %.3f ms (%.3f %% of the run), new data %.3f ms "
         "(%.3f %%), checkpoint copy at 1995 s %.3f ms (%.3f %%)\n",
         every_s, R, r, st.steps, st.rhs_evals, st.jac_evals, st.reinits, 1e3 * b, 100 * b / r,
         1e3 * l, 100 * l / r, 1e3 * cp, 100 * cp / r);
  free(tb);
  free(tl);
  free(tc);
  free(tr);
  return 0;
}

int main(int argc, char** argv) {
  const int R = argc > 1 ? atoi(argv[1]) : 5;
  if (R < 1 || R > 1000) return 2;
  return measure(R, 0.0) || measure(R, 10.0);
}
