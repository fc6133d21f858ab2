/* test_mpc.c -- the MPC law (controller = mpc, plugin/linear/mpc.c):
 *  - in closed loop on Test 2's set-up (warm-up from 304.5 K with the fan
 *    off from 312 K, then the sine reference), at every sample the commands are inside
 *    the bounds (the fan either off or in [mpc_u_fan_on_V, u_max], the pump in
 *    [u_min_pump_V, u_max]), and every QP solution satisfies the KKT
 *    conditions of its problem, rebuilt from the stored initial state; bounds
 *    are active in some solves (the test covers the constrained case);
 *  - with a long horizon and no bound active, its first move is the
 *    unconstrained LQ law's on the same grid (-K z), and the bounded solver
 *    returns the same move when the bounds are not reached;
 *  - the solver alone: a box QP with a known solution, KKT residual zero;
 *  - scheduled (lq_schedule = 1): each point's gain and QP the single design
 *    at its inputs, and the bounds and KKT checks through the switches of
 *    Test 7 (heat and ram air from 600 to 1100 s). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>
#include <cmocka.h>

#include "ht_test.h"
#include "boxqp.h"
#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_control.h"
#include "mpc.h"

/* a law that runs the MPC and checks every sample */
typedef struct checker {
  ht_controller mpc;
  ht_mpc_dims d;
  double u_fan_on, u_min_pump, u_max;
  long samples, solves, solves_active, fan_off_samples, out_of_bounds;
  long last_index;
  double worst_kkt;
  long solves_at[16];       /* solves per design point */
} checker;

static int ck_size(const void* c) {
  const checker* k = c;
  return k->mpc.ops->state_size(k->mpc.content);
}
static void ck_reset(const void* c, double* x) {
  const checker* k = c;
  k->mpc.ops->reset(k->mpc.content, x);
}
static int ck_step(const void* c, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  checker* k = (checker*)c; /* single-threaded test: the counters live here */
  const int rc = k->mpc.ops->step(k->mpc.content, x, t, s, a);
  if (rc) return rc;
  k->samples++;
  const int fan_off = a->u_fan_V == k->d.u_off_V;
  if (fan_off) k->fan_off_samples++;
  if (!fan_off && (a->u_fan_V < k->u_fan_on - 1e-12 || a->u_fan_V > k->u_max + 1e-12)) k->out_of_bounds++;
  if (a->u_pump_V < k->u_min_pump - 1e-12 || a->u_pump_V > k->u_max + 1e-12) k->out_of_bounds++;
  ht_mpc_sample sm;
  assert_int_equal(ht_mpc_inspect(&k->mpc, x, &sm), HT_OK);
  if (sm.solve_index != k->last_index) {
    k->last_index = sm.solve_index;
    k->solves++;
    if (sm.active > 0) k->solves_active++;
    if (sm.kkt > k->worst_kkt) k->worst_kkt = sm.kkt;
    if (sm.point >= 0 && sm.point < 16) k->solves_at[sm.point]++;
  }
  return 0;
}
static const ht_controller_ops k_ck_ops = {.name = "mpc-check", .state_size = ck_size, .reset = ck_reset, .step = ck_step};

/* overlay: a parameter set loaded over the scenario, or NULL */
static void bounds_and_kkt_run(const char* file, double t_end, int schedule, const char* overlay, int warm_up) {
  ht_config* c = ht_config_create();
  char err[512] = "";
  assert_int_equal(ht_config_load_yaml(c, file, err, sizeof err), HT_OK);
  if (overlay && ht_config_load_params(c, overlay, err, sizeof err) != HT_OK) fail_msg("%s", err);
  set(c, "controller", 2.0);
  set(c, "duration_s", t_end);
  set(c, "lq_schedule", schedule);
  if (warm_up) {
    set(c, "T_engine0_K", 312.0); /* a warm-up first: fan off, pump at its floor */
    set(c, "T_radiator0_K", 310.0);
  }
  checker k = {0};
  k.last_index = -1;
  k.u_fan_on = key(c, "mpc_u_fan_on_V");
  k.u_min_pump = key(c, "u_min_pump_V");
  k.u_max = key(c, "u_max_V");
  if (ht_scenario_controller_create(c, &k.mpc, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_true(ht_mpc_is(&k.mpc));
  assert_int_equal(ht_mpc_get_dims(&k.mpc, &k.d), HT_OK);
  ht_controller law = {&k, &k_ck_ops};
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &law), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  assert_int_equal(ht_world_run(w, t_end, NULL, NULL), HT_OK);
  print_message("MPC, %s%s%s%s, %g s: %ld samples, %ld solves (%ld with bounds active), fan off "
                "%ld samples, out of bounds %ld, worst relative KKT violation %.3g\n", file,
                schedule ? " scheduled" : "", overlay ? " with " : "", overlay ? overlay : "", t_end, k.samples,
                k.solves, k.solves_active, k.fan_off_samples, k.out_of_bounds, k.worst_kkt);
  assert_int_equal(k.out_of_bounds, 0);
  assert_true(k.samples >= (long)(t_end * 100.0));
  assert_true(k.solves >= (long)(t_end / k.d.step_s));
  const int np = ht_mpc_points(&k.mpc);
  if (schedule) { /* the switches happened: solves at more than one point */
    int used = 0;
    for (int i = 0; i < np && i < 16; ++i) {
      print_message("  point %d: %ld solves\n", i, k.solves_at[i]);
      used += k.solves_at[i] > 50;
    }
    assert_true(used >= 2);
  }
  if (warm_up) {
    assert_true(k.solves_active > 10); /* the warm-up: fan off, pump at its floor */
    assert_true(k.fan_off_samples > 1000);
  }
  assert_true(k.worst_kkt < 1e-9);
  ht_world_free(&w);
  ht_controller_free(&k.mpc);
  ht_config_free(&c);
}

static void bounds_and_kkt(const char* overlay, int warm_up) {
  bounds_and_kkt_run("examples/thesis/test02.yaml", 600.0, 0, overlay, warm_up);
}

/* Test 7 scheduled to 1300 s: the heat and ram-air window of 600-1100 s
 * switches the design point twice; the same checks at every sample. */
static void test_bounds_and_kkt_scheduled(void** st) {
  (void)st;
  bounds_and_kkt_run("examples/thesis/test07.yaml", 1300.0, 1, NULL, 1);
}

static void close_all(const double* a, const double* b, int n, const char* what) {
  for (int i = 0; i < n; ++i)
    if (!(a[i] == b[i] || fabs(a[i] - b[i]) <= 1e-12 * fmax(fabs(a[i]), fabs(b[i]))))
      fail_msg("%s[%d]: scheduled %.17g, single %.17g", what, i, a[i], b[i]);
}

/* Test 8's grid {8, 12 kW} x {0, 35 kph}: at each point the scheduled law's
 * LQ gain, QP Hessian, bounds and commands are the single design's made with
 * that point's Q_in_W and v_ram_ms as the base inputs, but at 8 kW with ram
 * air (the fan off, the engine below the reference: no operating point),
 * where it is the base point's (point 0); Test 1 (no schedules) has one
 * point. */
static void test_scheduled_points_are_single_designs(void** st) {
  (void)st;
  char err[512] = "";
  ht_config* c = ht_config_create();
  assert_int_equal(ht_config_load_yaml(c, "examples/thesis/test08.yaml", err, sizeof err), HT_OK);
  set(c, "controller", 2.0);
  set(c, "lq_schedule", 1.0);
  ht_controller law = {0};
  if (ht_mpc_create(c, &law, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_int_equal(ht_mpc_points(&law), 4);
  for (int i = 0; i < 4; ++i) {
    double Q, v;
    ht_mpc_dims d, d1;
    const double *K, *H, *K1, *H1;
    int own;
    assert_int_equal(ht_mpc_point(&law, i, &Q, &v, &own, &d, &K, &H), HT_OK);
    ht_config* c1 = ht_config_create();
    assert_int_equal(ht_config_load_yaml(c1, "examples/thesis/test08.yaml", err, sizeof err), HT_OK);
    set(c1, "controller", 2.0);
    set(c1, "lq_schedule", 0.0);
    set(c1, "Q_in_W", Q);
    set(c1, "v_ram_ms", v);
    ht_controller one = {0};
    if (ht_mpc_create(c1, &one, err, sizeof err) != HT_OK) fail_msg("%s", err);
    assert_int_equal(ht_mpc_points(&one), 1);
    assert_int_equal(ht_mpc_point(&one, 0, NULL, NULL, NULL, &d1, &K1, &H1), HT_OK);
    if (!own) { /* the fan off at these inputs, the reference not held: the base's design */
      print_message("point %d: Q_in %g W, v_ram %g m/s: the base point's design (single: u0 %.3f V, %.3f V)\n", i, Q, v,
                    d1.u0[0], d1.u0[1]);
      assert_true(d1.u0[0] <= 1e-9);
      const double* Kb;
      assert_int_equal(ht_mpc_point(&law, 0, NULL, NULL, NULL, NULL, &Kb, NULL), HT_OK);
      close_all(K, Kb, 2 * d.nz, "K (base)");
      ht_controller_free(&one);
      ht_config_free(&c1);
      continue;
    }
    assert_int_equal(d.nz, d1.nz);
    assert_int_equal(d.N, d1.N);
    close_all(K, K1, 2 * d.nz, "K");
    close_all(H, H1, 4 * d.N * d.N, "H");
    close_all(d.lo, d1.lo, 2, "lo");
    close_all(d.hi, d1.hi, 2, "hi");
    close_all(d.u0, d1.u0, 2, "u0");
    print_message("point %d: Q_in %g W, v_ram %g m/s: u0 %.3f V, %.3f V\n", i, Q, v, d.u0[0], d.u0[1]);
    ht_controller_free(&one);
    ht_config_free(&c1);
  }
  ht_controller_free(&law);
  ht_config_free(&c);
  c = ht_config_create(); /* Test 1: no schedules */
  set(c, "controller", 2.0);
  set(c, "lq_schedule", 1.0);
  assert_int_equal(ht_mpc_create(c, &law, err, sizeof err), HT_OK);
  assert_int_equal(ht_mpc_points(&law), 1);
  ht_controller_free(&law);
  ht_config_free(&c);
}

static void test_bounds_and_kkt(void** st) {
  (void)st;
  bounds_and_kkt(NULL, 1);
}

/* The fitted bench set on Test 2 as it is (from 321.5 K): rotor loads purely
 * quadratic (B = 0), where the terminal Riccati solution is only semidefinite
 * (its Cholesky factor does not exist; the design factors it by eigenvalues,
 * and failed before it did): the same checks hold. */
static void test_bounds_and_kkt_bench_set(void** st) {
  (void)st;
  bounds_and_kkt("examples/thesis/bench.yaml", 0);
}

static void test_unconstrained_is_lq(void** st) {
  (void)st;
  ht_config* c = ht_config_create(); /* Test 1: fixed reference, no heat steps */
  set(c, "controller", 2.0);
  set(c, "mpc_horizon", 200.0);
  char err[512] = "";
  ht_controller law = {0};
  assert_int_equal(ht_mpc_create(c, &law, err, sizeof err), HT_OK);
  ht_mpc_dims d;
  assert_int_equal(ht_mpc_get_dims(&law, &d), HT_OK);
  assert_int_equal(d.N, 200);
  double K[2 * 64];
  assert_int_equal(ht_mpc_lq_gain(&law, K), HT_OK);
  const int nz = d.nz;
  /* a few initial states: the engine 0.05 K hot, the radiator cool, some integral */
  for (int trial = 0; trial < 3; ++trial) {
    double z[64] = {0};
    for (int i = 0; i < nz; ++i) z[i] = 1e-3 * sin(1.0 + i * (trial + 1.3));
    z[nz - 3] = 0.05 * (trial + 1) / 3.0; /* T_engine (second to last of x) */
    double du[2], dc[2], lq[2] = {0, 0};
    for (int k = 0; k < 2; ++k)
      for (int j = 0; j < nz; ++j) lq[k] -= K[k * nz + j] * z[j];
    assert_int_equal(ht_mpc_first_move(&law, z, 0.0, 0, du), HT_OK);
    assert_int_equal(ht_mpc_first_move(&law, z, 0.0, 1, dc), HT_OK);
    print_message("z_e %.3g: LQ %.9g %.9g, MPC unconstrained %.9g %.9g, bounded %.9g %.9g\n",
                  z[nz - 3], lq[0], lq[1], du[0], du[1], dc[0], dc[1]);
    for (int k = 0; k < 2; ++k) {
      assert_true(fabs(lq[k]) > 1e-4); /* the move is not trivially zero */
      assert_true(fabs(du[k] - lq[k]) <= 1e-7 * fabs(lq[k]));
      assert_true(dc[k] > d.lo[k] && dc[k] < d.hi[k]);
      assert_true(fabs(dc[k] - du[k]) <= 1e-9 * fabs(lq[k]));
    }
  }
  ht_controller_free(&law);
  ht_config_free(&c);
}

/* min 1/2 |x - p|^2_H over a box: with H diagonal the answer is the clip of p */
static void test_boxqp(void** st) {
  (void)st;
  enum { n = 6 };
  double H[n * n] = {0}, g[n], lo[n], hi[n], x[n] = {0}, p[n] = {3, -2, 0.5, -0.25, 9, -9};
  signed char ws[n] = {0};
  for (int i = 0; i < n; ++i) {
    H[i * n + i] = 1.0 + i;
    g[i] = -H[i * n + i] * p[i];
    lo[i] = -1.0;
    hi[i] = 1.0;
  }
  ht_boxqp_info info;
  assert_int_equal(ht_boxqp_solve(n, H, g, lo, hi, x, ws, NULL, 100, &info), 0);
  assert_true(info.converged);
  for (int i = 0; i < n; ++i) assert_true(fabs(x[i] - fmax(-1.0, fmin(1.0, p[i]))) < 1e-14);
  assert_int_equal(info.active, 4);
  assert_true(ht_boxqp_kkt(n, H, g, lo, hi, x, 1e-12) < 1e-12);
  /* coupled: a dense H; the KKT conditions hold and a wrong point is caught */
  double A[n * n];
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) A[i * n + j] = (i == j ? 4.0 : 0.0) + cos(1.0 + i * j);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double v = 0;
      for (int k = 0; k < n; ++k) v += A[k * n + i] * A[k * n + j];
      H[i * n + j] = v;
    }
  for (int i = 0; i < n; ++i) g[i] = -10.0 * sin(2.0 + i), x[i] = 0, ws[i] = 0;
  assert_int_equal(ht_boxqp_solve(n, H, g, lo, hi, x, ws, NULL, 100, &info), 0);
  assert_true(info.converged);
  assert_true(info.active > 0 && info.active < n);
  assert_true(ht_boxqp_kkt(n, H, g, lo, hi, x, 1e-12) < 1e-10);
  x[0] = fmax(lo[0], fmin(hi[0], x[0] + 0.01 * (x[0] > 0 ? -1 : 1)));
  assert_true(ht_boxqp_kkt(n, H, g, lo, hi, x, 1e-12) > 1e-4);
}

/* An ill-conditioned H (the Hilbert matrix of order 8, condition ~1e10, times
 * 1e4): the minimum is inside the box, one Newton step away.  A second step
 * from there is rounding alone and need not fall below a fixed step
 * tolerance; the solver stops on the full step and converges in two
 * iterations (before: it stepped to max_iter without converging, and the MPC
 * used that point: a relative KKT violation of 2.85e-6 on Test 7 with
 * radiator_method 3). */
static void test_boxqp_ill_conditioned(void** st) {
  (void)st;
  enum { n = 8 };
  double H[n * n], g[n], lo[n], hi[n], x[n] = {0}, xs[n];
  signed char ws[n] = {0};
  for (int i = 0; i < n; ++i) {
    xs[i] = 0.5 - 0.1 * i; /* the minimum */
    lo[i] = -10.0;
    hi[i] = 10.0;
    for (int j = 0; j < n; ++j) H[i * n + j] = 1e4 / (i + j + 1.0);
  }
  for (int i = 0; i < n; ++i) {
    g[i] = 0;
    for (int j = 0; j < n; ++j) g[i] -= H[i * n + j] * xs[j];
  }
  ht_boxqp_info info;
  assert_int_equal(ht_boxqp_solve(n, H, g, lo, hi, x, ws, NULL, 100, &info), 0);
  print_message("ill-conditioned: %d iterations, converged %d\n", info.iterations, info.converged);
  assert_true(info.converged);
  assert_true(info.iterations <= 3);
  assert_int_equal(info.active, 0);
  double gs = 0;
  for (int i = 0; i < n; ++i) gs = fmax(gs, fabs(g[i]));
  assert_true(ht_boxqp_kkt(n, H, g, lo, hi, x, 1e-12) < 1e-9 * gs);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_boxqp),
      cmocka_unit_test(test_boxqp_ill_conditioned),
      cmocka_unit_test(test_unconstrained_is_lq),
      cmocka_unit_test(test_bounds_and_kkt),
      cmocka_unit_test(test_bounds_and_kkt_bench_set),
      cmocka_unit_test(test_scheduled_points_are_single_designs),
      cmocka_unit_test(test_bounds_and_kkt_scheduled),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
