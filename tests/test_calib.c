/* test_calib.c -- `hydrotherm calibrate`'s library (plugin/calib).
 *
 * Data are made by the model with known parameters (the scenario's own
 * k_v_m_per_rad = 0.04 and C_engine_JK = 80 000) plus seeded Gaussian noise
 * (sigma 0.05 K), sampled every 5 s of a 400 s open-loop cool-down with the
 * fan on, and of a warm-up with the fan off (that one sees C_engine_JK, not
 * the air map).  Then:
 *   - recovery: from 30 % off, on four draws of the noise, each fitted
 *     value lies within 3 standard errors of the truth and their squared
 *     z-scores sum to a chi-square of 8 degrees of freedom (inside its 1 %
 *     and 99 % points); on the first draw the reduced chi-square lies within 3 of its
 *     standard deviations sqrt(2/dof) of 1 (the standard errors fit the
 *     noise), nothing is reported unidentifiable, and --jobs 1 and 2 give
 *     the same fit bit for bit;
 *   - bounds: with the air map's upper bound below the truth the fit ends at
 *     the bound, and no run had a parameter outside its bounds (the library
 *     records the smallest and largest value it ran);
 *   - an unidentifiable pair: rho_air_kgm3 and A_front_m2 enter only as
 *     their product (the air mass flow): named, and their product is fitted;
 *   - the overlay loads over a configuration with the fitted values;
 *   - the metrics (mean, min, max over a window, a value between samples,
 *     ess_K, emax_K, pavg_W, and delay_s from the reach of the reference to
 *     a signal's rise) equal the same quantities taken from a run of the
 *     world here;
 *   - bad targets files: one line "FILE:LINE: key ..." and HT_EPARSE (HT_EFILE
 *     for a file it names that cannot be read);
 *   - reuse: a fit that reuses the runs whose inputs did not change (and skips
 *     k_ram where there is no ram air) is, bit for bit, the fit that runs
 *     everything (--no-skip), with fewer runs; k_ram reaches a run whose ram
 *     air starts after t = 0 or is set by set: (a column skipped there would
 *     make it "no effect" and change the fit); a run without ram air is the
 *     same bit for bit for any k_ram; the final Jacobian from the solver's
 *     last one ends at the same values bit for bit, its standard errors close.
 */
#define _POSIX_C_SOURCE 200809L
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <cmocka.h>

#include "ht_test.h"
#include "hydrotherm/hydrotherm_calib.h"

#define KV_TRUE 0.04
#define T_WARM 305.0 /* the warm day's cell (the scenario's default is 302 K) */
#define CE_TRUE 80000.0
#define NOISE_K 0.05

static char g_dir[256];

static void write_file(const char* name, const char* text) {
  char p[512];
  snprintf(p, sizeof p, "%s/%s", g_dir, name);
  FILE* f = fopen(p, "w");
  assert_non_null(f);
  fputs(text, f);
  fclose(f);
}

/* xorshift64* and Box-Muller: the same noise on every machine */
static uint64_t g_rng = 0x9E3779B97F4A7C15ull;
static double uniform01(void) {
  g_rng ^= g_rng >> 12;
  g_rng ^= g_rng << 25;
  g_rng ^= g_rng >> 27;
  return ((double)((g_rng * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
}
static double gauss(void) {
  return sqrt(-2.0 * log(uniform01())) * cos(2.0 * HT_TEST_PI * uniform01());
}

typedef struct sampler {
  FILE* f;
} sampler;

static int on_sample(ht_world* w, void* user) {
  sampler* s = user;
  const double t = ht_world_time(w);
  const double k = round(t / 5.0);
  if (t > 0 && fabs(t - 5.0 * k) < 1e-6)
    fprintf(s->f, "%.10g,%.6f,%.6f\n", t, sig(w, "T_engine_K") + NOISE_K * gauss(),
            sig(w, "T_radiator_K") + NOISE_K * gauss());
  return 0;
}

/* Runs the scenario (with the fan at u_fan and, unless NAN, the cell's air at
 * T_amb) and writes its noisy samples. */
static void make_data_amb(const char* csv, double u_fan, double T_amb) {
  char p[512], err[512];
  snprintf(p, sizeof p, "%s/syn.yaml", g_dir);
  ht_config* c = ht_config_create();
  if (ht_config_load_yaml(c, p, err, sizeof err) != HT_OK) fail_msg("%s", err);
  set(c, "u_fan0_V", u_fan);
  if (!isnan(T_amb)) set(c, "T_amb_K", T_amb);
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  snprintf(p, sizeof p, "%s/%s", g_dir, csv);
  sampler s = {fopen(p, "w")};
  assert_non_null(s.f);
  fprintf(s.f, "# synthetic: k_v_m_per_rad %g, C_engine_JK %g, noise %g K\nt_s,T_engine_K,T_radiator_K\n",
          KV_TRUE, CE_TRUE, NOISE_K);
  assert_int_equal(ht_world_run(w, key(c, "duration_s"), on_sample, &s), HT_OK);
  fclose(s.f);
  ht_world_free(&w);
  ht_config_free(&c);
}

static void make_data(const char* csv, double u_fan) { make_data_amb(csv, u_fan, NAN); }

static int setup(void** state) {
  (void)state;
  snprintf(g_dir, sizeof g_dir, "/tmp/ht_calib_XXXXXX");
  if (!mkdtemp(g_dir)) return -1;
  char text[512];
  snprintf(text, sizeof text,
           "name: syn\nduration_s: 400\nperiod_s: 0.1\ncontrol: open_loop\nu_fan0_V: 6\n"
           "u_pump0_V: 6\nQ_in_W: 12000\nT_engine0_K: 330\nT_radiator0_K: 325\n"
           "k_v_m_per_rad: %.17g\nC_engine_JK: %.17g\n",
           KV_TRUE, CE_TRUE);
  write_file("syn.yaml", text);
  make_data("fan.csv", 6.0);
  make_data("nofan.csv", 0.0);
  make_data_amb("warm.csv", 6.0, T_WARM); /* another day: the cell 3 K warmer */
  return 0;
}

static int teardown(void** state) {
  (void)state;
  char cmd[300];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", g_dir);
  return system(cmd) == 0 ? 0 : -1;
}

/* Loads a targets file `name` of the parameters `params` and the three
 * measurements of a draw: the engine and radiator of the fan-on series `fan`,
 * the engine of the fan-off series `nofan`. */
static ht_calib* load_series(const char* name, const char* params, const char* fan, const char* nofan) {
  char text[2048], p[512], err[1024];
  snprintf(text, sizeof text,
           "parameters:\n%s"
           "measurements:\n"
           "  - {name: Te, scenario: syn.yaml, series: %s, signal: T_engine_K, sigma: 0.05}\n"
           "  - {name: Tr, scenario: syn.yaml, series: %s, signal: T_radiator_K, sigma: 0.05}\n"
           "  - {name: Te_nofan, scenario: syn.yaml, series: %s, signal: T_engine_K, sigma: 0.05,\n"
           "     set: {u_fan0_V: 0}}\n",
           params, fan, fan, nofan);
  write_file(name, text);
  snprintf(p, sizeof p, "%s/%s", g_dir, name);
  ht_calib* c = NULL;
  if (ht_calib_load(p, &c, err, sizeof err) != HT_OK) fail_msg("%s", err);
  return c;
}

static ht_calib* load(const char* name, const char* params) { return load_series(name, params, "fan.csv", "nofan.csv"); }

static void fit(ht_calib* c, int jobs) {
  ht_calib_options o;
  ht_calib_options_default(&o);
  o.jobs = jobs;
  if (ht_calib_fit(c, &o) != HT_OK) fail_msg("%s", ht_calib_errmsg(c));
}

static ht_calib_param param(const ht_calib* c, int i) {
  ht_calib_param p;
  assert_int_equal(ht_calib_param_get(c, i, &p), HT_OK);
  return p;
}

/* What write (ht_calib_write_report or _overlay) writes for c, as a string
 * (free it). */
static char* written(const ht_calib* c, int (*write)(const ht_calib*, FILE*)) {
  char* out = NULL;
  size_t len = 0;
  FILE* f = open_memstream(&out, &len);
  assert_non_null(f);
  assert_int_equal(write(c, f), HT_OK);
  fclose(f);
  return out;
}

static void check_inside(const ht_calib* c) {
  ht_calib_summary s;
  ht_calib_get_summary(c, &s);
  assert_int_equal(s.outside, 0);
  for (int i = 0; i < ht_calib_param_count(c); ++i) {
    const ht_calib_param p = param(c, i);
    assert_true(p.eval_min >= p.lo && p.eval_max <= p.hi);
    assert_true(p.eval_max > p.eval_min); /* it did move */
  }
}

static void test_recovery(void** state) {
  (void)state;
  const char* params =
      "  k_v_m_per_rad: {lo: 0.005, hi: 0.2, initial: 0.052}\n"          /* +30 % */
      "  C_engine_JK: {lo: 20000, hi: 400000, log: true, initial: 56000}\n"; /* -30 % */
  ht_calib* c = load("recovery.yaml", params);
  fit(c, 2);
  const double truth[2] = {KV_TRUE, CE_TRUE};
  /* the fit of setup's data and of N_DRAWS - 1 more draws of the noise: each
   * value within 3 standard errors of the truth (a 2-sigma bound on one draw
   * fails by chance 5 % of the time per parameter: the first draw's k_v lies
   * at -2.10 sigma), and the draws' squared z-scores sum to a chi-square
   * with 2 N_DRAWS degrees of freedom (its 1 % and 99 % points): the
   * standard errors are neither too small nor too large for the scatter */
  enum { N_DRAWS = 4 };
  double z2 = 0;
  for (int d = 0; d < N_DRAWS; ++d) {
    ht_calib* cd = c;
    if (d > 0) {
      char fan[32], nofan[32];
      snprintf(fan, sizeof fan, "fan_%d.csv", d);
      snprintf(nofan, sizeof nofan, "nofan_%d.csv", d);
      make_data(fan, 6.0);
      make_data(nofan, 0.0);
      cd = load_series("recovery_draw.yaml", params, fan, nofan);
      fit(cd, 2);
    }
    for (int i = 0; i < 2; ++i) {
      const ht_calib_param p = param(cd, i);
      const double z = (p.value - truth[i]) / p.stderr_;
      printf("  draw %d: %s: %.6g +- %.3g (truth %g, %.2f standard errors)\n", d, ht_calib_param_name(cd, i),
             p.value, p.stderr_, truth[i], z);
      assert_true(isfinite(p.stderr_) && p.stderr_ > 0);
      assert_true(fabs(z) < 3.0);
      /* and the error bars are not so wide that anything passes */
      assert_true(p.stderr_ < 0.02 * truth[i]);
      z2 += z * z;
    }
    if (cd != c) ht_calib_free(&cd);
  }
  printf("  sum of squared z over %d draws: %.2f (chi-square, %d dof: 1 %% point 1.65, 99 %% point 20.09)\n",
         N_DRAWS, z2, 2 * N_DRAWS);
  assert_true(z2 > 1.646 && z2 < 20.09);
  ht_calib_summary s;
  ht_calib_get_summary(c, &s);
  const int dof = ht_calib_residual_count(c) - 2;
  printf("  chi2/dof %.4f (dof %d, spread %.3f), cost %.4g -> %.4g, %d iterations, %ld evaluations\n",
         s.chi2_reduced, dof, sqrt(2.0 / dof), s.cost_initial, s.cost_final, s.iterations,
         s.evaluations);
  assert_int_equal(ht_calib_residual_count(c), 3 * 80);
  assert_true(fabs(s.chi2_reduced - 1.0) < 3.0 * sqrt(2.0 / dof));
  assert_true(s.cost_final < 1e-3 * s.cost_initial);
  assert_int_equal(ht_calib_unidentifiable(c, 0, NULL, 0), 0);
  assert_true(fabs(ht_calib_correlation(c, 0, 1)) < 0.95);
  check_inside(c);

  /* one thread: the same fit bit for bit */
  ht_calib* c1 = load("recovery.yaml", params);
  fit(c1, 1);
  for (int i = 0; i < 2; ++i) {
    assert_true(param(c1, i).value == param(c, i).value);
    assert_true(param(c1, i).stderr_ == param(c, i).stderr_);
  }

  /* the overlay loads over a configuration with the fitted values */
  char p[512], err[512];
  snprintf(p, sizeof p, "%s/fitted.yaml", g_dir);
  FILE* f = fopen(p, "w");
  assert_non_null(f);
  assert_int_equal(ht_calib_write_overlay(c, f), HT_OK);
  fclose(f);
  ht_config* cfg = ht_config_create();
  if (ht_config_load_yaml(cfg, p, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_true(key(cfg, "k_v_m_per_rad") == param(c, 0).value);
  assert_true(key(cfg, "C_engine_JK") == param(c, 1).value);
  assert_true(key(cfg, "Q_in_W") == ht_key_find("Q_in_W")->def); /* nothing else */
  ht_config_free(&cfg);
  ht_calib_free(&c1);
  ht_calib_free(&c);
}

/* What the metrics of a run are, taken here from the world's samples. */
typedef struct metric_acc {
  double sum, mn, mx, tprev, vprev, value;
  long n;
} metric_acc;

static int on_metric_sample(ht_world* w, void* user) {
  metric_acc* a = user;
  const double t = ht_world_time(w);
  const double te = sig(w, "T_engine_K");
  if (t >= 100 - 1e-9 && t <= 200 + 1e-9) a->sum += te, a->n++;
  const double tr = sig(w, "T_radiator_K");
  a->mn = fmin(a->mn, tr);
  if (t <= 50 + 1e-9) a->mx = fmax(a->mx, sig(w, "fan_rpm"));
  if (a->tprev < 123.45 && t >= 123.45)
    a->value = a->vprev + (te - a->vprev) * (123.45 - a->tprev) / (t - a->tprev);
  a->tprev = t;
  a->vprev = te;
  return 0;
}

/* The targets file NAME (written in g_dir with TEXT) loaded and fitted one
 * iteration: its residuals are those at the initial values. */
static ht_calib* fit_once(const char* name, const char* text) {
  char p[512], err[1024];
  write_file(name, text);
  snprintf(p, sizeof p, "%s/%s", g_dir, name);
  ht_calib* c = NULL;
  if (ht_calib_load(p, &c, err, sizeof err) != HT_OK) fail_msg("%s", err);
  ht_calib_options o;
  ht_calib_options_default(&o);
  o.max_iter = 1;
  if (ht_calib_fit(c, &o) != HT_OK) fail_msg("%s", ht_calib_errmsg(c));
  return c;
}

/* The thesis bench built from scenario NAME in g_dir with KEY = V, initialized;
 * its configuration in *cfg (free both). */
static ht_world* world_of(const char* name, const char* k, double v, ht_config** cfg) {
  char p[512], err[1024];
  snprintf(p, sizeof p, "%s/%s", g_dir, name);
  *cfg = ht_config_create();
  if (ht_config_load_yaml(*cfg, p, err, sizeof err) != HT_OK) fail_msg("%s", err);
  set(*cfg, k, v);
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, *cfg, NULL), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  return w;
}

static void test_metrics(void** state) {
  (void)state;
  char text[2048];
  snprintf(text, sizeof text,
           "parameters:\n  k_v_m_per_rad: {lo: 0.005, hi: 0.2, initial: 0.05}\n"
           "measurements:\n"
           "  - {name: mean, scenario: syn.yaml, metric: mean, signal: T_engine_K, window: [100, 200], target: 0, sigma: 1}\n"
           "  - {name: min, scenario: syn.yaml, metric: min, signal: T_radiator_K, target: 0, sigma: 1}\n"
           "  - {name: max, scenario: syn.yaml, metric: max, signal: fan_rpm, window: [0, 50], target: 0, sigma: 1}\n"
           "  - {name: value, scenario: syn.yaml, metric: value, signal: T_engine_K, t: 123.45, target: 0, sigma: 1}\n"
           "  - {name: ess, scenario: syn.yaml, metric: ess_K, target: 0, sigma: 1}\n"
           "  - {name: emax, scenario: syn.yaml, metric: emax_K, target: 0, sigma: 1}\n"
           "  - {name: pavg, scenario: syn.yaml, metric: pavg_W, target: 0, sigma: 1}\n");
  ht_calib* c = fit_once("metrics.yaml", text);
  ht_config* cfg = NULL;
  ht_world* w = world_of("syn.yaml", "k_v_m_per_rad", 0.05, &cfg);
  metric_acc a = {.mn = INFINITY, .mx = -INFINITY, .tprev = -1};
  assert_int_equal(ht_world_run(w, key(cfg, "duration_s"), on_metric_sample, &a), HT_OK);
  ht_metrics m;
  assert_int_equal(ht_world_get_metrics(w, &m), HT_OK);
  const double want[7] = {a.sum / (double)a.n, a.mn, a.mx, a.value, m.ess_K, m.emax_K, m.pavg_W};
  assert_int_equal(ht_calib_residual_count(c), 7);
  for (int i = 0; i < 7; ++i) {
    ht_calib_residual r;
    assert_int_equal(ht_calib_residual_get(c, i, &r), HT_OK);
    printf("  %-6s %.10g (here %.10g)\n", r.name, r.initial, want[i]);
    assert_true(isfinite(want[i]));
    assert_true(fabs(r.initial - want[i]) <= 1e-9 * fmax(1.0, fabs(want[i])));
  }
  assert_true(a.mx > 100); /* the fan spun up inside the window */
  ht_world_free(&w);
  ht_config_free(&cfg);
  ht_calib_free(&c);
}

/* delay_s: from the engine's reach of its reference (the world's t_reach_s)
 * to the first time after it that the signal is at or above its level,
 * linear between the samples: the same quantity taken here from the samples
 * of a run of the world (Test 1's warm-up, the fan held off by an integrator
 * floor below zero, as in Figure 4.11). */
typedef struct delay_acc {
  double* t;
  double* v;
  long n, cap;
} delay_acc;

static int on_delay_sample(ht_world* w, void* user) {
  delay_acc* a = user;
  if (a->n == a->cap) {
    a->cap = a->cap ? 2 * a->cap : 4096;
    a->t = realloc(a->t, (size_t)a->cap * sizeof *a->t);
    a->v = realloc(a->v, (size_t)a->cap * sizeof *a->v);
    assert_non_null(a->t);
    assert_non_null(a->v);
  }
  a->t[a->n] = ht_world_time(w);
  a->v[a->n++] = sig(w, "fan_rpm");
  return 0;
}

static void test_delay(void** state) {
  (void)state;
  write_file("warmup.yaml", "name: warmup\nduration_s: 400\nint_min: -1\n");
  char text[1024];
  snprintf(text, sizeof text,
           "parameters:\n  K_I: {lo: 0.01, hi: 1}\n"
           "measurements:\n"
           "  - {name: d20, scenario: warmup.yaml, metric: delay_s, signal: fan_rpm, level: 20, target: 15, sigma: 2}\n"
           "  - {name: d200, scenario: warmup.yaml, metric: delay_s, signal: fan_rpm, level: 200, target: 15, sigma: 2}\n");
  ht_calib* c = fit_once("delay.yaml", text);
  ht_config* cfg = NULL;
  ht_world* w = world_of("warmup.yaml", "K_I", param(c, 0).initial, &cfg);
  delay_acc a = {0};
  assert_int_equal(ht_world_run(w, key(cfg, "duration_s"), on_delay_sample, &a), HT_OK);
  ht_metrics m;
  assert_int_equal(ht_world_get_metrics(w, &m), HT_OK);
  assert_true(m.t_reach_s > 0);
  const double level[2] = {20, 200};
  double prev = 0;
  for (int q = 0; q < 2; ++q) {
    long k = 0;
    while (k < a.n && !(a.t[k] > m.t_reach_s && a.v[k] >= level[q])) ++k;
    assert_true(k > 0 && k < a.n);
    assert_true(a.v[k - 1] < level[q]); /* off at the reach, on later */
    const double want = a.t[k - 1] + (a.t[k] - a.t[k - 1]) * (level[q] - a.v[k - 1]) /
                                          (a.v[k] - a.v[k - 1]) - m.t_reach_s;
    ht_calib_residual r;
    assert_int_equal(ht_calib_residual_get(c, q, &r), HT_OK);
    printf("  %-4s %.10g s (here %.10g s; reach at %.6g s)\n", r.name, r.initial, want, m.t_reach_s);
    assert_true(fabs(r.initial - want) <= 1e-9 * fmax(1.0, want));
    assert_true(want > 1.0 && want > prev); /* the floor holds the fan off; 200 rpm comes later */
    prev = want;
  }
  free(a.t);
  free(a.v);
  ht_world_free(&w);
  ht_config_free(&cfg);
  ht_calib_free(&c);
}

static void test_bounds(void** state) {
  (void)state;
  ht_calib* c = load("bounds.yaml",
                     "  k_v_m_per_rad: {lo: 0.005, hi: 0.035, initial: 0.02}\n"
                     "  C_engine_JK: {lo: 20000, hi: 400000, log: true, initial: 56000}\n");
  fit(c, 2);
  const ht_calib_param p = param(c, 0);
  printf("  k_v_m_per_rad: %.8g (bound %g, truth %g); evaluated %.8g .. %.8g\n", p.value, p.hi,
         KV_TRUE, p.eval_min, p.eval_max);
  assert_true(p.hi - p.value < 1e-3 * (p.hi - p.lo));
  check_inside(c);
  ht_calib_free(&c);
}

static void test_unidentifiable(void** state) {
  (void)state;
  /* rho_air * A_front is what the data see: 1.0 * 0.38090 at the truth */
  ht_calib* c = load("pair.yaml",
                     "  rho_air_kgm3: {lo: 0.5, hi: 2.0, initial: 1.3}\n"
                     "  A_front_m2: {lo: 0.1, hi: 1.0, initial: 0.27}\n");
  fit(c, 2);
  const int n = ht_calib_unidentifiable(c, 0, NULL, 0);
  assert_true(n >= 1);
  int named = 0;
  for (int k = 0; k < n; ++k) {
    char g[600];
    ht_calib_unidentifiable(c, k, g, sizeof g);
    printf("  not identifiable apart: %s\n", g);
    named |= strstr(g, "rho_air_kgm3") && strstr(g, "A_front_m2");
  }
  assert_true(named);
  assert_true(ht_calib_correlation(c, 0, 1) < -0.95); /* one up, the other down */
  const double prod = param(c, 0).value * param(c, 1).value;
  const double truth = ht_key_find("rho_air_kgm3")->def * ht_key_find("A_front_m2")->def;
  printf("  product %.6g (truth %.6g)\n", prod, truth);
  assert_true(fabs(prod / truth - 1.0) < 0.01);
  check_inside(c);
  ht_calib_free(&c);
}

/* A bad targets file: HT_EPARSE and one line starting "PATH:LINE:" that
 * contains `what`. */
static void refused_rc(const char* text, int line, const char* what, int want_rc) {
  write_file("bad.yaml", text);
  char p[512], err[2048], want[600];
  snprintf(p, sizeof p, "%s/bad.yaml", g_dir);
  ht_calib* c = NULL;
  const int rc = ht_calib_load(p, &c, err, sizeof err);
  printf("  %s\n", err);
  assert_int_equal(rc, want_rc);
  assert_null(c);
  snprintf(want, sizeof want, "%s:%d:", p, line);
  assert_true(strncmp(err, want, strlen(want)) == 0);
  assert_null(strchr(err, '\n'));
  assert_non_null(strstr(err, what));
}

static void refused(const char* text, int line, const char* what) {
  refused_rc(text, line, what, HT_EPARSE);
}

static void test_errors(void** state) {
  (void)state;
  const char* m = "measurements:\n  - {name: a, scenario: syn.yaml, metric: ess_K, target: 0, sigma: 1}\n";
  char t[1024];
  snprintf(t, sizeof t, "parameters:\n  k_v_m_per_rd: {lo: 0.01, hi: 0.1}\n%s", m);
  refused(t, 2, "did you mean 'k_v_m_per_rad'");
  snprintf(t, sizeof t, "parameters:\n  k_v_m_per_rad: {lo: 0.1, hi: 0.01}\n%s", m);
  refused(t, 2, "expected lo < hi");
  snprintf(t, sizeof t, "parameters:\n  k_v_m_per_rad: {lo: -1, hi: 0.1, log: true}\n%s", m);
  refused(t, 2, "key 'k_v_m_per_rad'");
  snprintf(t, sizeof t, "parameters:\n  k_v_m_per_rad: {lo: 0.01, hi: 0.1, initial: 0.5}\n%s", m);
  refused(t, 2, "expected lo < initial < hi");
  snprintf(t, sizeof t, "parameters:\n  valve: {lo: 0, hi: 1}\n%s", m);
  refused(t, 2, "enumerated");
  const char* p = "parameters:\n  k_v_m_per_rad: {lo: 0.01, hi: 0.1}\nmeasurements:\n";
  snprintf(t, sizeof t, "%s  - {name: a, scenario: syn.yaml, metric: e_ss, target: 0, sigma: 1}\n", p);
  refused(t, 4, "metric 'e_ss': expected ess_K, emax_K");
  snprintf(t, sizeof t, "%s  - {name: a, scenario: syn.yaml, metric: ess_K, target: 0}\n", p);
  refused(t, 4, "lacks 'sigma'");
  snprintf(t, sizeof t, "%s  - {name: a, scenario: syn.yaml, metric: ess_K, target: 0, sigma: -1}\n", p);
  refused(t, 4, "sigma");
  snprintf(t, sizeof t, "%s  - {name: a, scenario: syn.yaml, series: fan.csv, signal: T_engine_K,\n"
                        "     column: T_eng, sigma: 1}\n", p);
  refused(t, 4, "no column 'T_eng'");
  snprintf(t, sizeof t, "%s  - {name: a, scenario: nothere.yaml, metric: ess_K, target: 0, sigma: 1}\n", p);
  refused_rc(t, 4, "nothere.yaml: cannot open", HT_EFILE);
  snprintf(t, sizeof t, "%s  - {name: a, scenario: syn.yaml, metric: mean, signal: fan_rpm,\n"
                        "     window: [0, 900], target: 0, sigma: 1}\n", p);
  refused(t, 5, "expected t1 <= duration_s");
  snprintf(t, sizeof t, "%s  - {name: a, scenario: syn.yaml, metric: ess_K, target: 0, sigma: 1, sgima: 2}\n", p);
  refused(t, 4, "unknown field 'sgima'");
  snprintf(t, sizeof t, "%s  - {name: a, metric: lag_s, actuator: motor, target: 0.08, sigma: 0.01}\n", p);
  refused(t, 4, "actuator 'motor': expected fan or pump");
  snprintf(t, sizeof t, "%s  - {name: a, scenario: syn.yaml, metric: lag_s, actuator: fan, target: 0.2, sigma: 0.01}\n", p);
  refused(t, 4, "expected no scenario");
  snprintf(t, sizeof t, "%s  - {name: a, scenario: syn.yaml, metric: delay_s, signal: fan_rpm, target: 15, sigma: 2}\n", p);
  refused(t, 4, "metric delay_s lacks 'level'");
  snprintf(t, sizeof t, "%s  - {name: a, scenario: syn.yaml, metric: mean, signal: fan_rpm, level: 20,\n"
                        "     target: 0, sigma: 1}\n", p);
  refused(t, 4, "level: belongs to metric delay_s");
  snprintf(t, sizeof t, "parameters:\n  k_v_m_per_rad: {lo: 0.01, hi: 0.1}\nfixed: {k_v_m_per_rad: 0.03}\n%s", m);
  refused(t, 3, "is a fitted parameter");
  snprintf(t, sizeof t, "parameters:\n  k_v_m_per_rad: {lo: 0.01, hi: 0.1}\nfixed: {C_engine: 9e4}\n%s", m);
  refused(t, 3, "did you mean 'C_engine_JK'");
  refused("parameters: [1, 2]\nmeasurements: []\n", 1, "expected a mapping");
  refused("parameters:\n  k_v_m_per_rad: {lo: 0.01, hi: 0.1}\nmeasurements: [\n", 4, "YAML syntax error");
}

/* fixed: values are applied to every run before its set: and written into
 * the overlay: a fit with fixed: {C_engine_JK: X} is the fit with set:
 * {C_engine_JK: X} on every measurement, bit for bit; with a wrong fixed value
 * k_v moves away from the truth (the value did reach the runs). */
static void test_fixed(void** state) {
  (void)state;
  char text[2048], path[512], err[1024];
  snprintf(text, sizeof text,
           "parameters:\n  k_v_m_per_rad: {lo: 0.005, hi: 0.1, initial: %.17g}\n"
           "measurements:\n"
           "  - {name: Te, scenario: syn.yaml, series: fan.csv, signal: T_engine_K, sigma: 0.05,\n"
           "     set: {C_engine_JK: %.17g}}\n"
           "  - {name: Tr, scenario: syn.yaml, series: fan.csv, signal: T_radiator_K, sigma: 0.05,\n"
           "     set: {C_engine_JK: %.17g}}\n"
           "  - {name: Te_nofan, scenario: syn.yaml, series: nofan.csv, signal: T_engine_K, sigma: 0.05,\n"
           "     set: {C_engine_JK: %.17g, u_fan0_V: 0}}\n",
           0.7 * KV_TRUE, CE_TRUE, CE_TRUE, CE_TRUE);
  write_file("set_each.yaml", text);
  snprintf(path, sizeof path, "%s/set_each.yaml", g_dir);
  ht_calib* ref = NULL;
  if (ht_calib_load(path, &ref, err, sizeof err) != HT_OK) fail_msg("%s", err);
  fit(ref, 2);

  char params[512];
  snprintf(params, sizeof params,
           "  k_v_m_per_rad: {lo: 0.005, hi: 0.1, initial: %.17g}\nfixed: {C_engine_JK: %.17g}\n",
           0.7 * KV_TRUE, CE_TRUE);
  ht_calib* c = load("fixed.yaml", params);
  fit(c, 2);
  const ht_calib_param p = param(c, 0), r = param(ref, 0);
  printf("  fixed C_e: k_v %.10g +- %.3g; set: on each measurement %.10g +- %.3g (truth %g)\n",
         p.value, p.stderr_, r.value, r.stderr_, KV_TRUE);
  assert_true(p.value == r.value && p.stderr_ == r.stderr_);
  ht_calib_summary a, b;
  ht_calib_get_summary(c, &a);
  ht_calib_get_summary(ref, &b);
  assert_true(a.cost_final == b.cost_final && a.evaluations == b.evaluations);
  ht_calib_free(&ref);

  char* out = written(c, ht_calib_write_overlay);
  assert_non_null(strstr(out, "k_v_m_per_rad:"));
  assert_non_null(strstr(out, "C_engine_JK: 80000"));
  write_file("fixed_overlay.yaml", out);
  free(out);
  /* the overlay loads and sets both */
  snprintf(path, sizeof path, "%s/fixed_overlay.yaml", g_dir);
  ht_config* cfg = ht_config_create();
  if (ht_config_load_yaml(cfg, path, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_true(key(cfg, "C_engine_JK") == CE_TRUE);
  assert_true(fabs(key(cfg, "k_v_m_per_rad") - p.value) <= 1e-12 * p.value);
  ht_config_free(&cfg);
  ht_calib_free(&c);

  snprintf(params, sizeof params,
           "  k_v_m_per_rad: {lo: 0.005, hi: 0.1, initial: %.17g}\nfixed: {C_engine_JK: %.17g}\n",
           0.7 * KV_TRUE, 0.75 * CE_TRUE);
  c = load("fixed_wrong.yaml", params);
  fit(c, 2);
  const ht_calib_param q = param(c, 0);
  ht_calib_summary w;
  ht_calib_get_summary(c, &w);
  printf("  C_e fixed 25 %% low: k_v %.8g +- %.3g, cost %.4g (at the true C_e %.4g)\n", q.value,
         q.stderr_, w.cost_final, a.cost_final);
  /* the misfit shows: k_v is pulled off by far more than the noise allows, and
   * the cost is several times that of the true heat capacity */
  assert_true(fabs(q.value - KV_TRUE) > 20 * p.stderr_);
  assert_true(w.cost_final > 3 * a.cost_final);
  ht_calib_free(&c);
}

/* A measurement's set: names its experiment's conditions and wins over a
 * fitted parameter of the same key: the run keeps the set: value and the
 * parameter does not reach it.  C_engine_JK is fitted from the fan runs (30 %
 * off at the start); the fan-off run pins it at 0.8 of the truth.  Its
 * residuals then depend on nothing fitted (the fan is off: k_v multiplies a
 * zero speed), so they are the same at the start and at the end, bit for bit;
 * if the fitted value reached that run they would move with C_e.  The fit
 * still recovers the truth from the fan runs, and the report names the pinned
 * group's unreached parameter. */
static void test_set_pins_a_fitted_key(void** state) {
  (void)state;
  char text[2048], path[512], err[1024];
  snprintf(text, sizeof text,
           "parameters:\n  k_v_m_per_rad: {lo: 0.005, hi: 0.1, initial: %.17g}\n"
           "  C_engine_JK: {lo: 2e4, hi: 4e5, initial: %.17g}\n"
           "measurements:\n"
           "  - {name: Te, scenario: syn.yaml, series: fan.csv, signal: T_engine_K, sigma: 0.05}\n"
           "  - {name: Tr, scenario: syn.yaml, series: fan.csv, signal: T_radiator_K, sigma: 0.05}\n"
           "  - {name: Te_nofan, scenario: syn.yaml, series: nofan.csv, signal: T_engine_K, sigma: 0.05,\n"
           "     set: {u_fan0_V: 0, C_engine_JK: %.17g}}\n",
           0.7 * KV_TRUE, 1.3 * CE_TRUE, 0.8 * CE_TRUE);
  write_file("pin.yaml", text);
  snprintf(path, sizeof path, "%s/pin.yaml", g_dir);
  ht_calib* c = NULL;
  if (ht_calib_load(path, &c, err, sizeof err) != HT_OK) fail_msg("%s", err);
  fit(c, 2);
  const ht_calib_param kv = param(c, 0), ce = param(c, 1);
  printf("  pinned C_e on the fan-off run: k_v %.6g +- %.3g, C_e %.6g +- %.3g (truth %g, %g)\n",
         kv.value, kv.stderr_, ce.value, ce.stderr_, KV_TRUE, CE_TRUE);
  assert_true(fabs(ce.value - 1.3 * CE_TRUE) > 0.2 * CE_TRUE); /* C_e did move */
  assert_true(fabs(ce.value - CE_TRUE) < 2 * ce.stderr_ && fabs(kv.value - KV_TRUE) < 2 * kv.stderr_);
  int pinned = 0;
  ht_calib_residual r;
  for (int i = 0; ht_calib_residual_get(c, i, &r) == HT_OK; ++i) {
    if (strcmp(r.name, "Te_nofan") != 0) continue; /* the model, with the pinned C_e */
    ++pinned;
    assert_true(r.initial == r.final_);
  }
  assert_true(pinned > 10);
  char* out = written(c, ht_calib_write_report);
  const char* u = strstr(out, "\"unreached\": [\"C_engine_JK\"]");
  assert_non_null(u);
  assert_null(strstr(u + 1, "\"unreached\": [\"C_engine_JK\"]"));
  free(out);
  ht_calib_free(&c);
  /* a key both fitted and fixed: is refused, naming it */
  snprintf(text, sizeof text,
           "parameters:\n  C_engine_JK: {lo: 2e4, hi: 4e5}\nfixed: {C_engine_JK: 8e4}\n"
           "measurements:\n"
           "  - {name: Te, scenario: syn.yaml, series: fan.csv, signal: T_engine_K, sigma: 0.05}\n");
  write_file("pin_bad.yaml", text);
  snprintf(path, sizeof path, "%s/pin_bad.yaml", g_dir);
  assert_int_equal(ht_calib_load(path, &c, err, sizeof err), HT_EPARSE);
  printf("  %s\n", err);
  assert_non_null(strstr(err, "pin_bad.yaml:3:"));
  assert_non_null(strstr(err, "C_engine_JK"));
  assert_non_null(strstr(err, "is a fitted parameter"));
}

/* A parameter with only: fits one experiment's own condition: the warm day's
 * cell air (T_WARM, unknown to the fit) for the two series of that day alone,
 * while k_v and C_e are fitted to all three.  All three come back within 2
 * standard errors of the truth, the warm-day ambient moved from its start, it
 * reaches none of the other runs (the report's unreached), and the overlay
 * does not carry it as a key of the set.  Without only: the ambient would be
 * the scenario's 302 K on the warm day and the fit could not reach T_WARM. */
static void test_only_fits_one_days_condition(void** state) {
  (void)state;
  char text[2048], path[512], err[1024];
  snprintf(text, sizeof text,
           "parameters:\n  k_v_m_per_rad: {lo: 0.005, hi: 0.1, initial: %.17g}\n"
           "  C_engine_JK: {lo: 2e4, hi: 4e5, initial: %.17g}\n"
           "  T_amb_warm: {key: T_amb_K, lo: 295, hi: 315, initial: 300, only: [Te_warm, Tr_warm]}\n"
           "measurements:\n"
           "  - {name: Te, scenario: syn.yaml, series: fan.csv, signal: T_engine_K, sigma: 0.05}\n"
           "  - {name: Tr, scenario: syn.yaml, series: fan.csv, signal: T_radiator_K, sigma: 0.05}\n"
           "  - {name: Te_warm, scenario: syn.yaml, series: warm.csv, signal: T_engine_K, sigma: 0.05,\n"
           "     set: {duration_s: 400}}\n"
           "  - {name: Tr_warm, scenario: syn.yaml, series: warm.csv, signal: T_radiator_K, sigma: 0.05,\n"
           "     set: {duration_s: 400}}\n",
           0.7 * KV_TRUE, 1.3 * CE_TRUE);
  write_file("only.yaml", text);
  snprintf(path, sizeof path, "%s/only.yaml", g_dir);
  ht_calib* c = NULL;
  if (ht_calib_load(path, &c, err, sizeof err) != HT_OK) fail_msg("%s", err);
  fit(c, 2);
  const ht_calib_param kv = param(c, 0), ce = param(c, 1), ta = param(c, 2);
  printf("  k_v %.6g +- %.3g, C_e %.6g +- %.3g, warm day's ambient %.4f +- %.3g K (truth %g, %g, %g)\n",
         kv.value, kv.stderr_, ce.value, ce.stderr_, ta.value, ta.stderr_, KV_TRUE, CE_TRUE, T_WARM);
  assert_true(fabs(ta.value - 300.0) > 2.0); /* it moved */
  assert_true(fabs(ta.value - T_WARM) < 2 * ta.stderr_);
  assert_true(fabs(kv.value - KV_TRUE) < 2 * kv.stderr_ && fabs(ce.value - CE_TRUE) < 2 * ce.stderr_);
  check_inside(c);
  char* out = written(c, ht_calib_write_report);
  assert_non_null(strstr(out, "\"key\": \"T_amb_K\", \"only\": \"Te_warm Tr_warm\""));
  const char* u = strstr(out, "\"unreached\": [\"T_amb_warm\"]"); /* the fan.csv runs */
  assert_non_null(u);
  assert_null(strstr(u + 1, "\"unreached\": [\"T_amb_warm\"]")); /* and no other */
  free(out);
  out = written(c, ht_calib_write_overlay);
  assert_null(strstr(out, "\n  T_amb_K:"));
  assert_null(strstr(out, "\n  T_amb_warm:"));
  assert_non_null(strstr(out, "# T_amb_warm = "));
  free(out);
  ht_calib_free(&c);
  /* the errors, each naming the file's line */
  const char* head = "parameters:\n  C_engine_JK: {lo: 2e4, hi: 4e5}\n";
  const char* meas =
      "measurements:\n"
      "  - {name: Te, scenario: syn.yaml, series: fan.csv, signal: T_engine_K, sigma: 0.05}\n"
      "  - {name: Tr, scenario: syn.yaml, series: fan.csv, signal: T_radiator_K, sigma: 0.05}\n";
  snprintf(text, sizeof text, "%s  Ta: {key: T_amb_K, lo: 295, hi: 315, only: [Te]}\n%s", head, meas);
  refused(text, 3, "shares its runs");
  snprintf(text, sizeof text, "%s  Ta: {key: T_amb_K, lo: 295, hi: 315, only: [Tx]}\n%s", head, meas);
  refused(text, 3, "no measurement named 'Tx'");
  snprintf(text, sizeof text, "%s  Ta: {key: T_amb_K, lo: 295, hi: 315}\n%s", head, meas);
  refused(text, 3, "key: is given without only:");
  snprintf(text, sizeof text, "%s  Ta: {key: T_nope, lo: 295, hi: 315, only: [Te, Tr]}\n%s", head, meas);
  refused(text, 3, "T_nope");
}

/* T_engine_K at every sample of a scenario of g_dir with k_ram = k (n at most). */
static int engine_series(const char* scen, double k, double* out, int n) {
  char p[512], err[512];
  snprintf(p, sizeof p, "%s/%s", g_dir, scen);
  ht_config* c = ht_config_create();
  if (ht_config_load_yaml(c, p, err, sizeof err) != HT_OK) fail_msg("%s", err);
  set(c, "k_ram", k);
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  int i = 0;
  while (i < n && ht_world_time(w) < key(c, "duration_s") - 1e-9) {
    assert_int_equal(ht_world_step(w), HT_OK);
    out[i++] = sig(w, "T_engine_K");
  }
  ht_world_free(&w);
  ht_config_free(&c);
  return i;
}

static ht_calib* fit_with(const char* path, int no_skip, int final_runs) {
  char err[1024];
  ht_calib* c = NULL;
  if (ht_calib_load(path, &c, err, sizeof err) != HT_OK) fail_msg("%s", err);
  ht_calib_options o;
  ht_calib_options_default(&o);
  o.jobs = 2;
  o.no_skip = no_skip;
  o.final_runs = final_runs;
  if (ht_calib_fit(c, &o) != HT_OK) fail_msg("%s", ht_calib_errmsg(c));
  return c;
}

static void test_reuse(void** state) {
  (void)state;
  /* ram air only after t = 0: 4 m/s from 150 s to 300 s.  The pump at 8 V
   * keeps the coolant's capacity rate (3.38 kW/K) above the air's for every
   * k_ram up to its bound 1 (2.76 kW/K there): where the air's exceeded it,
   * eq. (2.9)'s C_min would make the air heat of radiator_method 3 blind to
   * k_ram (at 6 V and 10 m/s it did from k_ram 0.4 on) */
  write_file("ram.yaml",
             "name: ram\nduration_s: 400\nperiod_s: 0.1\ncontrol: open_loop\nu_fan0_V: 6\n"
             "u_pump0_V: 8\nQ_in_W: 12000\nT_engine0_K: 330\nT_radiator0_K: 325\nv_ram_ms: 0\n"
             "k_v_m_per_rad: 0.04\nC_engine_JK: 80000\nk_ram: 0.4\n"
             "ram_air:\n  - {t_on_s: 150, t_off_s: 300, v_ms: 4}\n");
  /* the structural fact the skipping rests on: without ram air k_ram changes
   * nothing, bit for bit; with it, it does */
  static double a[4001], b[4001];
  const int na = engine_series("syn.yaml", 0.1, a, 4001), nb = engine_series("syn.yaml", 0.9, b, 4001);
  assert_int_equal(na, 4000);
  assert_int_equal(na, nb);
  assert_memory_equal(a, b, (size_t)na * sizeof *a);
  engine_series("ram.yaml", 0.1, a, 4001);
  engine_series("ram.yaml", 0.9, b, 4001);
  assert_memory_equal(a, b, 1500 * sizeof *a); /* before the ram air */
  assert_true(fabs(a[2000] - b[2000]) > 1e-3);

  /* data of the ram scenario (k_ram 0.4) */
  char p[512];
  snprintf(p, sizeof p, "%s/ram.csv", g_dir);
  FILE* f = fopen(p, "w");
  assert_non_null(f);
  fputs("t_s,T_engine_K\n", f);
  engine_series("ram.yaml", 0.4, a, 4001);
  for (int i = 49; i < 4000; i += 50) fprintf(f, "%.10g,%.6f\n", 0.1 * (i + 1), a[i] + NOISE_K * gauss());
  fclose(f);
  write_file("reuse.yaml",
             "parameters:\n"
             "  k_v_m_per_rad: {lo: 0.005, hi: 0.2, initial: 0.052}\n"
             "  k_ram: {lo: 0, hi: 1, initial: 0.7}\n"
             "measurements:\n"
             "  - {name: Te, scenario: syn.yaml, series: fan.csv, signal: T_engine_K, sigma: 0.05}\n"
             "  - {name: Tr, scenario: syn.yaml, series: fan.csv, signal: T_radiator_K, sigma: 0.05}\n"
             "  - {name: Te_nofan, scenario: syn.yaml, series: nofan.csv, signal: T_engine_K, sigma: 0.05,\n"
             "     set: {u_fan0_V: 0}}\n"
             "  - {name: Te_ram, scenario: ram.yaml, series: ram.csv, signal: T_engine_K, sigma: 0.05}\n"
             "  - {name: Te_set, scenario: syn.yaml, metric: mean, signal: T_engine_K, target: 320,\n"
             "     sigma: 100, set: {v_ram_ms: 3}}\n");
  snprintf(p, sizeof p, "%s/reuse.yaml", g_dir);
  ht_calib* all = fit_with(p, 1, 1);   /* every run made, the final Jacobian by runs */
  ht_calib* kept = fit_with(p, 0, 1);  /* reused, the final Jacobian by runs */
  ht_calib* merged = fit_with(p, 0, 0); /* the default */
  ht_calib_summary sa, sk, sm;
  ht_calib_get_summary(all, &sa);
  ht_calib_get_summary(kept, &sk);
  ht_calib_get_summary(merged, &sm);
  printf("  every run: %d iterations, %ld evaluations, %ld runs; reusing: %ld runs + %ld reused; "
         "final Jacobian from the solver's: %ld runs + %ld reused\n",
         sa.iterations, sa.evaluations, sa.runs, sk.runs, sk.runs_reused, sm.runs, sm.runs_reused);
  /* the same fit, bit for bit */
  assert_int_equal(sa.iterations, sk.iterations);
  assert_int_equal(sa.evaluations, sk.evaluations);
  assert_true(sa.cost_final == sk.cost_final && sa.cost_initial == sk.cost_initial);
  for (int i = 0; i < 2; ++i) {
    assert_true(param(all, i).value == param(kept, i).value);
    assert_true(param(all, i).stderr_ == param(kept, i).stderr_);
    assert_true(param(all, i).eval_min == param(kept, i).eval_min);
    assert_true(param(all, i).eval_max == param(kept, i).eval_max);
  }
  assert_true(ht_calib_correlation(all, 0, 1) == ht_calib_correlation(kept, 0, 1));
  for (int i = 0; i < ht_calib_residual_count(all); ++i) {
    ht_calib_residual x, y;
    ht_calib_residual_get(all, i, &x);
    ht_calib_residual_get(kept, i, &y);
    assert_true(x.initial == y.initial && x.final_ == y.final_);
  }
  /* the same tasks: each run or reused; fewer runs */
  assert_int_equal(sa.runs_reused, 0);
  assert_int_equal(sk.runs + sk.runs_reused, sa.runs);
  assert_true(sk.runs_reused > 0 && sk.runs < sa.runs);
  /* k_ram is fitted (a skipped column of the ram group would leave it with no
   * effect: an infinite standard error) and recovered */
  const ht_calib_param kr = param(kept, 1);
  printf("  k_ram %.4g +- %.3g (truth 0.4)\n", kr.value, kr.stderr_);
  assert_true(isfinite(kr.stderr_) && kr.stderr_ > 0 && fabs(kr.value - 0.4) < 2 * kr.stderr_);
  /* which groups k_ram cannot reach: the two without ram air, not the one with
   * ram air after t = 0, nor the one with v_ram_ms set */
  char* out = written(kept, ht_calib_write_report);
  int unreached = 0;
  for (const char* q = out; (q = strstr(q, "\"unreached\": [\"k_ram\"]")); ++q) ++unreached;
  assert_int_equal(unreached, 2);
  assert_non_null(strstr(out, "\"phases\""));
  free(out);
  /* the final Jacobian from the solver's last one: the same values bit for
   * bit (the solver's path is the same), standard errors within 5 %, fewer runs */
  assert_int_equal(sm.evaluations + 2, sk.evaluations);
  assert_true(sm.runs < sk.runs);
  for (int i = 0; i < 2; ++i) {
    const ht_calib_param x = param(kept, i), y = param(merged, i);
    printf("  %s: stderr %.6g (final Jacobian by runs) %.6g (from the solver's)\n",
           ht_calib_param_name(kept, i), x.stderr_, y.stderr_);
    assert_true(x.value == y.value);
    assert_true(fabs(y.stderr_ - x.stderr_) < 0.05 * x.stderr_);
  }
  assert_true(sm.cost_final == sk.cost_final);
  ht_calib_free(&all);
  ht_calib_free(&kept);
  ht_calib_free(&merged);
}


/* The cost test and the stop callback end a fit early, at a point the full fit
 * would also have passed through: the same first iteration bit for bit. */
static int stop_now(void* user) {
  ++*(int*)user;
  return 1;
}
/* load(name, params) fitted with the options o */
static ht_calib* fit_opts(const char* name, const char* params, const ht_calib_options* o) {
  ht_calib* c = load(name, params);
  if (ht_calib_fit(c, o) != HT_OK) fail_msg("%s", ht_calib_errmsg(c));
  return c;
}
static void test_cost_tol_and_stop(void** state) {
  (void)state;
  const char* params =
      "  k_v_m_per_rad: {lo: 0.005, hi: 0.2, initial: 0.052}\n"
      "  C_engine_JK: {lo: 20000, hi: 400000, log: true, initial: 56000}\n";
  ht_calib_options o;
  ht_calib_summary s;
  /* the reference: one iteration at most */
  ht_calib_options_default(&o);
  assert_true(o.cost_tol == 1e-3);
  o.max_iter = 1;
  o.cost_tol = 0;
  ht_calib* c1 = fit_opts("tol1.yaml", params, &o);
  /* a cost tolerance no iteration can beat: it stops after the first, there */
  ht_calib_options_default(&o);
  o.cost_tol = 1e12;
  ht_calib* ct = fit_opts("tol2.yaml", params, &o);
  ht_calib_get_summary(ct, &s);
  printf("  cost_tol 1e12: %s, %d iterations\n", ht_calib_status(ct), s.iterations);
  assert_int_equal(s.iterations, 1);
  assert_non_null(strstr(ht_calib_status(ct), "converged (cost change"));
  /* a stop asked for at the first chance: the same point, status interrupted */
  ht_calib_options_default(&o);
  int calls = 0;
  o.stop = stop_now;
  o.user = &calls;
  ht_calib* cs = fit_opts("tol3.yaml", params, &o);
  ht_calib_get_summary(cs, &s);
  printf("  stop: %s, %d iterations, %d calls\n", ht_calib_status(cs), s.iterations, calls);
  assert_int_equal(s.iterations, 1);
  assert_int_equal(calls, 1);
  assert_non_null(strstr(ht_calib_status(cs), "interrupted"));
  for (int i = 0; i < 2; ++i) {
    assert_true(param(ct, i).value == param(c1, i).value);
    assert_true(param(cs, i).value == param(c1, i).value);
    assert_true(isfinite(param(cs, i).stderr_)); /* the results are all there */
  }
  /* the default tolerance ends the synthetic recovery no farther from the full
   * fit than a small fraction of a standard error */
  ht_calib_options_default(&o);
  ht_calib* cd = fit_opts("tol4.yaml", params, &o);
  o.cost_tol = 0;
  ht_calib* c0 = fit_opts("tol5.yaml", params, &o);
  ht_calib_summary sd, s0;
  ht_calib_get_summary(cd, &sd);
  ht_calib_get_summary(c0, &s0);
  printf("  default: %s after %d; off: %s after %d\n", ht_calib_status(cd), sd.iterations,
         ht_calib_status(c0), s0.iterations);
  assert_true(sd.iterations <= s0.iterations);
  for (int i = 0; i < 2; ++i)
    assert_true(fabs(param(cd, i).value - param(c0, i).value) < 0.1 * param(c0, i).stderr_);
  ht_calib_free(&c1);
  ht_calib_free(&ct);
  ht_calib_free(&cs);
  ht_calib_free(&cd);
  ht_calib_free(&c0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_errors),
      cmocka_unit_test(test_metrics),
      cmocka_unit_test(test_delay),
      cmocka_unit_test(test_recovery),
      cmocka_unit_test(test_bounds),
      cmocka_unit_test(test_unidentifiable),
      cmocka_unit_test(test_fixed),
      cmocka_unit_test(test_set_pins_a_fitted_key),
      cmocka_unit_test(test_only_fits_one_days_condition),
      cmocka_unit_test(test_reuse),
      cmocka_unit_test(test_cost_tol_and_stop),
  };
  return cmocka_run_group_tests(tests, setup, teardown);
}
