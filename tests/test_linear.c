/* test_linear.c -- the linear model of the plant (hydrotherm_linear.h):
 * against the hand-derived single rotor and against the nonlinear
 * plant's response to a small step; the frequency response against its own
 * definition at omega = 0. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <cmocka.h>

#include "config.h"
#include "ht_test.h"
#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_linear.h"
#ifdef HT_HAVE_MATIO
#include <matio.h>
#include <stdio.h>
#endif

/* The bench open loop at fixed commands, at rest. */
static ht_world* at_rest(ht_config* c) {
  ht_world* w = ht_world_create();
  assert_non_null(w);
  if (ht_bench_build(w, c, NULL) != HT_OK) fail_msg("build: %s", ht_world_errmsg(w));
  if (ht_world_init(w, NULL) != HT_OK) fail_msg("init: %s", ht_world_errmsg(w));
  double t = 0;
  if (ht_world_run_to_rest(w, 20000.0, &t) != HT_OK) fail_msg("not at rest by %g s", t);
  return w;
}

static ht_config* open_loop(double u_fan, double u_pump) {
  ht_config* c = ht_config_create();
  set(c, "control", 1.0);
  set(c, "u_fan0_V", u_fan);
  set(c, "u_pump0_V", u_pump);
  return c;
}

/* The fan rotor and its motor line, eqs. (2.33), (2.34), (2.8):
 *   J dw/dt = D p - B w - T_load
 *   V_t/(2 beta) dp/dt = Q_v(p_s - p) - D w - p/R_i,
 *   Q_v = k x dp / (dp^2 + lam^2)^(1/4),  k = scale Cd w / sqrt(rho), x = x_max u/u_max,
 * so -dQ_v/dp = k x (dp^2/2 + lam^2) / (dp^2 + lam^2)^(5/4) = K_c and
 *   A = [-B/J, D/J; -a D, -a (K_c + 1/R_i)],  a = 2 beta / V_t:
 * the characteristic polynomial s^2 + c1 s + c0 with c1 = B/J + a (K_c + 1/R_i),
 * c0 = a (B (K_c + 1/R_i) + D^2) / J.  Its roots must be eigenvalues of the
 * linearized coupled plant (the fan's block: nothing else feeds the fan). */
static void single_rotor_case(double assembly) {
  ht_config* c = open_loop(5.0, 5.0);
  set(c, "fan_assembly_inertia", assembly);
  ht_world* w = at_rest(c);
  ht_linear L;
  char err[256] = "";
  assert_int_equal(ht_linearize(w, NULL, 0, NULL, 0, &L, err, sizeof err), HT_OK);
  const double J = assembly > 0 ? 0.5 * key(c, "M_fan_kg") * pow(key(c, "R_fan_m"), 2) : key(c, "J_fan_kgm2");
  const double B = key(c, "B_fan_Nms_rad"), D = key(c, "D_fan_m3_rad");
  const double a = 2.0 * key(c, "beta_Pa") / key(c, "V_t_fan_m3");
  const double k = key(c, "orifice_scale") * key(c, "Cd") * key(c, "w_m") / sqrt(key(c, "rho_oil_kgm3"));
  const double x = key(c, "x_max_m") * 5.0 / key(c, "u_max_V");
  const double p = sig(w, "p_load_fan_Pa"), dp = key(c, "p_supply_fan_Pa") - p;
  const double lam = key(c, "dp_lam_Pa");
  assert_true(p > key(c, "p_min_Pa")); /* above the make-up floor */
  const double Kc = k * x * (0.5 * dp * dp + lam * lam) / pow(dp * dp + lam * lam, 1.25);
  const double g = Kc + 1.0 / key(c, "R_i_Pa_s_m3");
  const double c1 = B / J + a * g, c0 = a * (B * g + D * D) / J;
  const double disc = c1 * c1 - 4.0 * c0;
  double r_re[2], r_im[2];
  if (disc >= 0) {
    r_re[0] = -0.5 * (c1 + sqrt(disc));
    r_re[1] = c0 / r_re[0];
    r_im[0] = r_im[1] = 0.0;
  } else {
    r_re[0] = r_re[1] = -0.5 * c1;
    r_im[0] = 0.5 * sqrt(-disc);
    r_im[1] = -r_im[0];
  }
  for (int r = 0; r < 2; ++r) {
    double best = INFINITY;
    int bk = -1;
    for (int e = 0; e < L.nx; ++e) {
      const double d = hypot(L.eig_re[e] - r_re[r], L.eig_im[e] - r_im[r]);
      if (d < best) {
        best = d;
        bk = e;
      }
    }
    print_message("J = %g: hand root %g%+gi, linearized %g%+gi (%s)\n", J, r_re[r], r_im[r],
                  L.eig_re[bk], L.eig_im[bk], L.states[L.eig_state[bk]]);
    assert_true(best <= 1e-5 * hypot(r_re[r], r_im[r]));
    assert_non_null(strstr(L.states[L.eig_state[bk]], "fan"));
  }
  ht_linear_free(&L);
  ht_world_free(&w);
  ht_config_free(&c);
}

static void test_single_rotor_model_inertia(void** st) {
  (void)st;
  single_rotor_case(0.0);
}
static void test_single_rotor_assembly_inertia(void** st) {
  (void)st;
  single_rotor_case(1.0);
}

/* Samples of the fan speed after the step. */
typedef struct rec {
  int n, cap;
  double t[20000], y[20000], u[20000];
} rec;

static int record(ht_world* w, void* user) {
  rec* r = user;
  if (r->n < r->cap) {
    r->t[r->n] = ht_world_time(w);
    r->y[r->n] = sig(w, "fan_rpm");
    r->u[r->n] = sig(w, "u_fan_V");
    r->n++;
  }
  return 0;
}

/* A 1 % step of the fan command at an open-loop operating point: the linear
 * model's prediction of the fan speed (integrated by RK4 at 1e-5 s) follows
 * the nonlinear plant's deviation within 2 % of the step's final deviation
 * over 10 of the fan's slowest time constants. */
static void test_step_matches_nonlinear(void** st) {
  (void)st;
  const double u0 = 5.0, du = 0.01 * u0, t_step = 10.0;
  ht_config* c = open_loop(u0, 5.0);
  set(c, "period_s", 1e-3);
  assert_int_equal(ht_config_add_step(c, "u_fan_V", t_step, u0 + du), HT_OK);
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  assert_int_equal(ht_world_run(w, t_step - 0.0005, NULL, NULL), HT_OK);
  ht_linear L;
  char err[256] = "";
  assert_int_equal(ht_linearize(w, NULL, 0, NULL, 0, &L, err, sizeof err), HT_OK);
  assert_true(L.u0[0] == u0);
  const int iy = ht_linear_output_index(&L, "fan_rpm");
  assert_true(iy >= 0);
  double tau = 0;
  for (int e = 0; e < L.nx; ++e)
    if (strstr(L.states[L.eig_state[e]], "fan") && L.eig_re[e] < 0) tau = fmax(tau, -1.0 / L.eig_re[e]);
  assert_true(tau > 0);
  const double y0 = sig(w, "fan_rpm");
  rec* r = calloc(1, sizeof *r);
  r->cap = 20000;
  const double t_end = t_step + 10.0 * tau;
  assert_true((t_end - t_step) / 1e-3 < r->cap);
  assert_int_equal(ht_world_run(w, t_end, record, r), HT_OK);
  /* the first sample holding the new command */
  double ts = NAN;
  for (int i = 0; i < r->n; ++i)
    if (r->u[i] > u0 + 0.5 * du) {
      ts = r->t[i];
      break;
    }
  assert_true(isfinite(ts));
  /* linear prediction */
  const int n = L.nx;
  double* x = calloc((size_t)n, sizeof *x);
  double* k1 = calloc((size_t)n, sizeof *k1);
  double* k2 = calloc((size_t)n, sizeof *k2);
  double* k3 = calloc((size_t)n, sizeof *k3);
  double* k4 = calloc((size_t)n, sizeof *k4);
  double* xt = calloc((size_t)n, sizeof *xt);
  const double dt = 1e-5;
  double t = ts, worst = 0, dy_final = 0;
  int i = 0;
  while (i < r->n && r->t[i] < ts) ++i;
  for (; i < r->n; ++i) {
    while (t < r->t[i] - 0.5 * dt) {
      double* ks[4] = {k1, k2, k3, k4};
      const double cs[4] = {0, 0.5, 0.5, 1};
      for (int s = 0; s < 4; ++s) {
        for (int a = 0; a < n; ++a) xt[a] = x[a] + (s ? cs[s] * dt * ks[s - 1][a] : 0.0);
        for (int a = 0; a < n; ++a) {
          double v = L.B[a * L.nu + 0] * du;
          for (int b = 0; b < n; ++b) v += L.A[a * n + b] * xt[b];
          ks[s][a] = v;
        }
      }
      for (int a = 0; a < n; ++a) x[a] += dt / 6.0 * (k1[a] + 2 * k2[a] + 2 * k3[a] + k4[a]);
      t += dt;
    }
    double dy = L.D[iy * L.nu + 0] * du;
    for (int a = 0; a < n; ++a) dy += L.C[iy * n + a] * x[a];
    const double dnl = r->y[i] - y0;
    worst = fmax(worst, fabs(dnl - dy));
    dy_final = dy;
  }
  print_message("fan tau %g s, 1%% step: final deviation %g rpm, worst |nonlinear - linear| %g rpm\n",
                tau, dy_final, worst);
  assert_true(fabs(dy_final) > 1.0); /* a real response */
  assert_true(worst <= 0.02 * fabs(dy_final));
  free(x); free(k1); free(k2); free(k3); free(k4); free(xt); free(r);
  ht_linear_free(&L);
  ht_world_free(&w);
  ht_config_free(&c);
}

/* G(0) = D - C A^-1 B: the static gain of the fan command on the fan speed
 * is the slope of the steady speed over the command (two runs to rest). */
static void test_static_gain(void** st) {
  (void)st;
  ht_config* c = open_loop(5.0, 5.0);
  ht_world* w = at_rest(c);
  ht_linear L;
  char err[256] = "";
  assert_int_equal(ht_linearize(w, NULL, 0, NULL, 0, &L, err, sizeof err), HT_OK);
  double re, im;
  assert_int_equal(ht_linear_freqresp(&L, 0, ht_linear_output_index(&L, "fan_rpm"), 0.0, &re, &im), HT_OK);
  ht_world_free(&w);
  double y[2];
  for (int s = 0; s < 2; ++s) {
    ht_config* c2 = open_loop(5.0 + (s ? 0.01 : -0.01), 5.0);
    ht_world* w2 = at_rest(c2);
    y[s] = sig(w2, "fan_rpm");
    ht_world_free(&w2);
    ht_config_free(&c2);
  }
  const double slope = (y[1] - y[0]) / 0.02;
  print_message("static gain: bode %g rpm/V, steady runs %g rpm/V\n", re, slope);
  assert_true(fabs(im) < 1e-9 * fabs(re));
  assert_true(fabs(re - slope) <= 1e-3 * fabs(slope));
  assert_int_equal(ht_linear_freqresp(&L, 7, 0, 1.0, &re, &im), HT_EINVAL);
  ht_linear_free(&L);
  ht_config_free(&c);
}

/* The MAT file holds A column-major as MATLAB reads it, and the names. */
static void test_mat_file(void** st) {
  (void)st;
#ifdef HT_HAVE_MATIO
  ht_config* c = open_loop(5.0, 5.0);
  ht_world* w = at_rest(c);
  ht_linear L;
  char err[256] = "";
  assert_int_equal(ht_linearize(w, NULL, 0, NULL, 0, &L, err, sizeof err), HT_OK);
  char path[] = "/tmp/ht_test_linear_XXXXXX";
  const int fd = mkstemp(path);
  assert_true(fd >= 0);
  close(fd);
  assert_int_equal(ht_linear_write_mat(&L, path, err, sizeof err), HT_OK);
  mat_t* m = Mat_Open(path, MAT_ACC_RDONLY);
  assert_non_null(m);
  matvar_t* A = Mat_VarRead(m, "A");
  assert_non_null(A);
  assert_int_equal((int)A->dims[0], L.nx);
  assert_int_equal((int)A->dims[1], L.nx);
  const double* a = A->data;
  for (int i = 0; i < L.nx; ++i)
    for (int j = 0; j < L.nx; ++j) assert_true(a[j * L.nx + i] == L.A[i * L.nx + j]);
  matvar_t* S = Mat_VarRead(m, "states");
  assert_non_null(S);
  assert_int_equal((int)S->dims[0], L.nx);
  matvar_t* s0 = Mat_VarGetCell(S, 0);
  assert_non_null(s0);
  assert_int_equal((int)s0->dims[1], (int)strlen(L.states[0]));
  Mat_VarFree(A);
  Mat_VarFree(S);
  Mat_Close(m);
  remove(path);
  ht_linear_free(&L);
  ht_world_free(&w);
  ht_config_free(&c);
#else
  skip();
#endif
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_single_rotor_model_inertia),
      cmocka_unit_test(test_single_rotor_assembly_inertia),
      cmocka_unit_test(test_step_matches_nonlinear),
      cmocka_unit_test(test_static_gain),
      cmocka_unit_test(test_mat_file),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
