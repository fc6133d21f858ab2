/* rhs_cost.c -- ht_rhs_cost: what one right-hand-side evaluation costs, per path.
 *
 * There is no public hook that evaluates the Simbody right-hand side alone, so
 * the Simbody and yardstick paths run a short fixed simulation (Test 1, the
 * default configuration, --duration S, default 20 s) and report the number of
 * RHS evaluations, so that a profiler's total (or the inclusive count of the
 * RHS function) can be divided by it.  The loop path calls the yardstick RHS
 * alone N times at a warm operating point (after 300 s of Test 1).
 *
 * Usage: ht_rhs_cost simbody|yardstick [--duration S]
 *        ht_rhs_cost loop [--n N]
 * Prints one line "path=... rhs_evals=... wall_s=... ns_per_rhs=..." that
 * bench/run.sh parses.  Wall time is informative only.
 */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hydrotherm/hydrotherm.h"
#include "yardstick.h"

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cfg(const ht_config* c, const char* key) {
  double v = 0;
  ht_config_get(c, key, &v);
  return v;
}

static int run_simbody(const ht_config* c, double t_end) {
  ht_run_options o;
  ht_run_options_default(&o);
  o.rtol = cfg(c, "rtol");
  o.atol_scale = cfg(c, "atol_scale");
  o.reinit_du_V = cfg(c, "reinit_du_V");
  ht_world* w = ht_world_create();
  int rc = w ? ht_bench_build(w, c, NULL) : HT_ENOMEM;
  if (!rc) rc = ht_world_init(w, &o);
  double t0 = now_s();
  if (!rc) rc = ht_world_run(w, t_end, NULL, NULL);
  const double wall = now_s() - t0;
  if (rc) {
    fprintf(stderr, "ht_rhs_cost: simbody: %s: %s\n", ht_code_name(rc), ht_world_errmsg(w));
    ht_world_free(&w);
    return 1;
  }
  ht_stats s;
  ht_world_get_stats(w, &s);
  printf("path=simbody duration_s=%g rhs_evals=%ld steps=%ld jac_evals=%ld reinits=%ld wall_s=%.6f ns_per_rhs=%.1f\n",
         t_end, s.rhs_evals, s.steps, s.jac_evals, s.reinits, wall, wall / (double)s.rhs_evals * 1e9);
  ht_world_free(&w);
  return 0;
}

static int run_yardstick(const ht_config* c, double t_end) {
  char err[512];
  yd_plant* p = yd_create(c, err, sizeof err);
  if (!p) {
    fprintf(stderr, "ht_rhs_cost: %s\n", err);
    return 1;
  }
  const double t0 = now_s();
  const int rc = yd_run(p, t_end, NULL, NULL);
  const double wall = now_s() - t0;
  if (rc) {
    fprintf(stderr, "ht_rhs_cost: %s\n", yd_errmsg(p));
    yd_free(&p);
    return 1;
  }
  yd_stats s;
  yd_get_stats(p, &s);
  printf("path=yardstick duration_s=%g rhs_evals=%ld steps=%ld jac_evals=%ld reinits=%ld wall_s=%.6f ns_per_rhs=%.1f\n",
         t_end, s.rhs_evals, s.steps, s.jac_evals, s.reinits, wall, wall / (double)s.rhs_evals * 1e9);
  yd_free(&p);
  return 0;
}

static int run_loop(const ht_config* c, long n) {
  char err[512];
  yd_plant* p = yd_create(c, err, sizeof err);
  if (!p || yd_run(p, 300.0, NULL, NULL)) {
    fprintf(stderr, "ht_rhs_cost: %s\n", p ? yd_errmsg(p) : err);
    yd_free(&p);
    return 1;
  }
  double y[YD_NY], yd[YD_NY];
  memcpy(y, yd_state(p), sizeof y);
  const long before = yd_rhs_calls(p);
  volatile double sink = 0;
  const double t0 = now_s();
  for (long i = 0; i < n; ++i) {
    y[YD_P_FAN] += 1e-6; /* a different point each time: nothing to hoist */
    yd_rhs(300.0, y, yd, p);
    sink += yd[YD_P_FAN];
  }
  const double wall = now_s() - t0;
  const long calls = yd_rhs_calls(p) - before;
  printf("path=loop rhs_evals=%ld wall_s=%.6f ns_per_rhs=%.2f\n", calls, wall,
         wall / (double)calls * 1e9);
  (void)sink;
  yd_free(&p);
  return 0;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: ht_rhs_cost simbody|yardstick [--duration S] | loop [--n N]\n");
    return 2;
  }
  const char* path = argv[1];
  double duration = 20.0;
  long n = 1000000;
  for (int i = 2; i < argc; ++i) {
    if (!strcmp(argv[i], "--duration") && i + 1 < argc)
      duration = atof(argv[++i]);
    else if (!strcmp(argv[i], "--n") && i + 1 < argc)
      n = atol(argv[++i]);
    else {
      fprintf(stderr, "ht_rhs_cost: unknown option '%s'\n", argv[i]);
      return 2;
    }
  }
  ht_config* c = ht_config_create();
  if (!c) return 1;
  int rc;
  if (!strcmp(path, "simbody"))
    rc = run_simbody(c, duration);
  else if (!strcmp(path, "yardstick"))
    rc = run_yardstick(c, duration);
  else if (!strcmp(path, "loop"))
    rc = run_loop(c, n > 0 ? n : 1);
  else {
    fprintf(stderr, "ht_rhs_cost: unknown path '%s' (simbody, yardstick, loop)\n", path);
    rc = 2;
  }
  ht_config_free(&c);
  return rc;
}
