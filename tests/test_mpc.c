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
 *    Test 7 (heat and ram air from 600 to 1100 s), N solves per switch made
 *    across it;
 *  - a prediction across a switch (mpc_preview_points = 1): the condensed
 *    M U + rho equals the stage residuals of the two points' grid models
 *    stepped one by one in absolute coordinates (the point of each step read
 *    off the test's own schedule); without a switch the prediction made per
 *    solve is the design's to the bit, and in closed loop the commands are
 *    those of mpc_preview_points = 0 to the bit until the first horizon that
 *    reaches a switch; the unconstrained first move across a switch is the
 *    time-varying LQ law's of a backward Riccati recursion over the
 *    piecewise models (and the whole horizon on the point at t's is not). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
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
  long solves_crossing;     /* solves whose horizon crossed a switch */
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
    k->solves_crossing += sm.crosses;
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
    /* Test 7's two switches (600 and 1100 s): the N solves before each see
     * it in their horizon (to one at each end: a sample time on the grid) */
    print_message("  %ld solves across a switch (horizon %d)\n", k.solves_crossing, k.d.N);
    assert_true(k.solves_crossing >= 2 * (k.d.N - 1) && k.solves_crossing <= 2 * (k.d.N + 1));
  } else {
    assert_int_equal(k.solves_crossing, 0);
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

/* ---- the preview across a schedule's switch ---- */

/* Test 7's schedules as the test reads them (the scenario file: 4 kW more
 * and 35 kph of ram air from 600 s to 1100 s) and the reference */
static double t7_Q(double t) { return t >= 600.0 && t < 1100.0 ? 12000.0 : 8000.0; }
static double t7_v(double t) { return t >= 600.0 && t < 1100.0 ? 35.0 / 3.6 : 0.0; }
/* the grid point of (Q, v) */
static int point_of_inputs(const ht_controller* law, double Q, double v) {
  for (int i = 0; i < ht_mpc_points(law); ++i) {
    double Qi, vi;
    assert_int_equal(ht_mpc_point(law, i, &Qi, &vi, NULL, NULL, NULL, NULL), HT_OK);
    if (fabs(Qi - Q) < 1e-9 && fabs(vi - v) < 1e-9) return i;
  }
  fail_msg("no point at Q_in %g W, v_ram %g m/s", Q, v);
  return -1;
}

/* Test 7's scheduled law with mpc_preview_points 0 or 1, made once (four
 * operating points each) for the tests that read it */
static ht_controller g_t7[2];
static ht_config* g_t7c[2];
static const ht_controller* t7_law(int preview_points) {
  if (g_t7[preview_points].content) return &g_t7[preview_points];
  ht_config* c = ht_config_create();
  char err[512] = "";
  assert_int_equal(ht_config_load_yaml(c, "examples/thesis/test07.yaml", err, sizeof err), HT_OK);
  set(c, "controller", 2.0);
  set(c, "lq_schedule", 1.0);
  set(c, "mpc_preview_points", preview_points);
  if (ht_mpc_create(c, &g_t7[preview_points], err, sizeof err) != HT_OK) fail_msg("%s", err);
  g_t7c[preview_points] = c;
  return &g_t7[preview_points];
}
static int t7_free(void** st) {
  (void)st;
  for (int i = 0; i < 2; ++i) ht_controller_free(&g_t7[i]), ht_config_free(&g_t7c[i]);
  return 0;
}

/* a deterministic spread of values in [-1, 1] */
static double wiggle(int i, double seed) { return sin(1.7 * i + seed) * cos(0.37 * i * i + 2.0 * seed); }

/* z0 about the point at t (its nz), xp the pump's integral */
static void random_start(const ht_mpc_grid* g, double seed, double* z0, double* xp) {
  for (int j = 0; j < g->nx; ++j) z0[j] = 0.01 * (fabs(g->x0[j]) + 1.0) * wiggle(j, seed);
  z0[g->nx] = 3.0 * wiggle(g->nx, seed);
  *xp = 2000.0 * wiggle(g->nx + 1, seed);
  if (g->nz == g->nx + 2) z0[g->nx + 1] = *xp;
}

/* The residuals of the commands u0_0 + U from z0 at t, stepped one step at a
 * time through the absolute state (X = x0_p + x at every step's point p):
 * each step's grid model in its own point's coordinates. */
static int stepped_residuals(const ht_controller* law, const double* z0, double xp, double t, const double* U,
                             double* r) {
  ht_mpc_dims d;
  assert_int_equal(ht_mpc_get_dims(law, &d), HT_OK);
  const int N = d.N;
  const double hp = d.step_s;
  ht_mpc_grid g0;
  assert_int_equal(ht_mpc_grid_model(law, point_of_inputs(law, t7_Q(t), t7_v(t)), &g0), HT_OK);
  const int n = g0.nx;
  double X[64], xi = z0[n];
  for (int j = 0; j < n; ++j) X[j] = g0.x0[j] + z0[j];
  for (int k = 0; k <= N; ++k) {
    const double tk = t + k * hp;
    ht_mpc_grid g;
    assert_int_equal(ht_mpc_grid_model(law, point_of_inputs(law, t7_Q(tk), t7_v(tk)), &g), HT_OK);
    double z[66];
    for (int j = 0; j < n; ++j) z[j] = X[j] - g.x0[j];
    z[n] = xi;
    if (g.nz == n + 2) z[n + 1] = xp;
    const int nz = g.nz;
    if (k == N) { /* the terminal rows */
      for (int i = 0; i < nz; ++i) {
        double v = 0;
        for (int j = 0; j < nz; ++j) v += g.Rx[i * nz + j] * z[j];
        r[6 * N + i] = v;
      }
      return 6 * N + nz;
    }
    const double u[2] = {g0.u0[0] + U[2 * k] - g.u0[0], g0.u0[1] + U[2 * k + 1] - g.u0[1]};
    const double dr = 0.0; /* Test 7: a fixed reference at T_off */
    const double dq = t7_Q(tk) - g.Q0_W;
    for (int i = 0; i < 6; ++i) {
      double v = -g.se[i] * dr + g.Su[2 * i] * u[0] + g.Su[2 * i + 1] * u[1];
      for (int j = 0; j < nz; ++j) v += g.Sz[i * nz + j] * z[j];
      r[6 * k + i] = v;
    }
    double zn[66];
    for (int i = 0; i < nz; ++i) {
      double v = g.Bqz[i] * dq + g.Bz[2 * i] * u[0] + g.Bz[2 * i + 1] * u[1];
      for (int j = 0; j < nz; ++j) v += g.Az[i * nz + j] * z[j];
      zn[i] = v;
    }
    zn[n] -= hp * dr;
    for (int j = 0; j < n; ++j) X[j] = g.x0[j] + zn[j];
    xi = zn[n];
    if (nz == n + 2) xp = zn[n + 1]; /* a point without the pump's integral holds it */
  }
  return -1;
}

/* worst |a - b| over each step's block relative to that block's largest |b| */
static double block_rel_diff(const double* a, const double* b, int nrow) {
  double worst = 0;
  for (int k0 = 0; k0 < nrow; k0 += 6) {
    const int k1 = k0 + 6 < nrow ? k0 + 6 : nrow;
    double sc = 0, d = 0;
    for (int i = k0; i < k1; ++i) sc = fmax(sc, fabs(b[i])), d = fmax(d, fabs(a[i] - b[i]));
    worst = fmax(worst, d / fmax(sc, 1e-300));
  }
  return worst;
}

/* Test 7: into the window at 600 s (8 kW, no ram air -> 12 kW with ram
 * air, a point without the pump's integral), out of it at 1100 s, and a
 * horizon inside it: M U + rho against the stepped residuals, for a few
 * starting states and command sequences */
static void test_prediction_across_switch(void** st) {
  (void)st;
  const ht_controller* law = t7_law(1);
  ht_mpc_dims d;
  assert_int_equal(ht_mpc_get_dims(law, &d), HT_OK);
  const int N = d.N, nv = 2 * N;
  const double ts[] = {530.0, 571.3, 1070.0, 1098.0, 800.0};
  const int expect_cross[] = {1, 1, 1, 1, 0};
  double r[6 * 500 + 64], rs[6 * 500 + 64], rf[6 * 500 + 64], U[1000];
  for (int it = 0; it < 5; ++it) {
    const double t = ts[it];
    ht_mpc_grid g0;
    assert_int_equal(ht_mpc_grid_model(law, point_of_inputs(law, t7_Q(t), t7_v(t)), &g0), HT_OK);
    for (int trial = 0; trial < 2; ++trial) {
      double z0[64], xp;
      random_start(&g0, 0.3 + trial + it, z0, &xp);
      for (int j = 0; j < nv; ++j) U[j] = 0.5 * wiggle(j, 1.1 + trial);
      int nrow, nrow_s, cross;
      assert_int_equal(ht_mpc_prediction(law, z0, xp, t, U, 0, r, &nrow, &cross), HT_OK);
      nrow_s = stepped_residuals(law, z0, xp, t, U, rs);
      assert_int_equal(nrow, nrow_s);
      assert_int_equal(cross, expect_cross[it]);
      const double rel = block_rel_diff(r, rs, nrow);
      double sc = 0;
      for (int i = 0; i < nrow; ++i) sc = fmax(sc, fabs(rs[i]));
      print_message("t %g (crosses %d, %d rows): M U + rho against the stepped residuals: %.3g relative (largest %.3g)\n",
                    t, cross, nrow, rel, sc);
      assert_true(rel < 1e-10);
      /* the prediction made per solve without a switch: the design's, to the bit */
      if (!cross) {
        assert_int_equal(ht_mpc_prediction(law, z0, xp, t, U, 1, rf, &nrow, NULL), HT_OK);
        for (int i = 0; i < nrow; ++i)
          if (rf[i] != r[i]) fail_msg("row %d: made per solve %.17g, the design's %.17g", i, rf[i], r[i]);
      }
    }
  }
  /* the horizon on the point at t throughout (mpc_preview_points = 0) is
   * another prediction: it fails the check */
  const ht_controller* old = t7_law(0);
  {
    ht_mpc_grid g0;
    assert_int_equal(ht_mpc_grid_model(old, point_of_inputs(old, 8000.0, 0.0), &g0), HT_OK);
    double z0[64], xp;
    random_start(&g0, 0.3, z0, &xp);
    for (int j = 0; j < nv; ++j) U[j] = 0.5 * wiggle(j, 1.1);
    int nrow, cross;
    assert_int_equal(ht_mpc_prediction(old, z0, xp, 530.0, U, 0, r, &nrow, &cross), HT_OK);
    assert_int_equal(cross, 0);
    const int nrow_s = stepped_residuals(law, z0, xp, 530.0, U, rs);
    const double rel = nrow == nrow_s ? block_rel_diff(r, rs, nrow) : 1.0;
    print_message("mpc_preview_points = 0 at t 530: %.3g relative\n", rel);
    assert_true(rel > 1e-3);
  }
}

/* The unconstrained first move from z0 at t by a backward Riccati
 * recursion over the steps' own models (the point of each step read off
 * the test's schedule), on the state [x; xi; xp; 1] about each step's
 * point, the commands about each step's u0, the reference, heater and
 * coordinate shifts in the last column; a point without the pump's
 * integral holds it.  The move about the point at t's u0. */
static void tv_lq_first_move(const ht_controller* law, const double* z0, double xp, double t, double* du) {
  ht_mpc_dims d;
  assert_int_equal(ht_mpc_get_dims(law, &d), HT_OK);
  const int N = d.N;
  const double hp = d.step_s;
  ht_mpc_grid g0;
  assert_int_equal(ht_mpc_grid_model(law, point_of_inputs(law, t7_Q(t), t7_v(t)), &g0), HT_OK);
  const int n = g0.nx, m = n + 3, one = n + 2; /* the augmented state's size and its constant */
  enum { MX = 70 };
  static double P[MX * MX], A[MX * MX], T[MX * MX], S[6 * MX], B[MX * 2], K[2 * MX];
  memset(P, 0, sizeof P);
  ht_mpc_grid gN;
  assert_int_equal(ht_mpc_grid_model(law, point_of_inputs(law, t7_Q(t + N * hp), t7_v(t + N * hp)), &gN), HT_OK);
  for (int i = 0; i < gN.nz; ++i) /* P = Rx'Rx */
    for (int j = 0; j < gN.nz; ++j) {
      double v = 0;
      for (int r = 0; r < gN.nz; ++r) v += gN.Rx[r * gN.nz + i] * gN.Rx[r * gN.nz + j];
      P[i * m + j] = v;
    }
  for (int k = N - 1; k >= 0; --k) {
    const double tk = t + k * hp;
    ht_mpc_grid g, gn;
    assert_int_equal(ht_mpc_grid_model(law, point_of_inputs(law, t7_Q(tk), t7_v(tk)), &g), HT_OK);
    assert_int_equal(ht_mpc_grid_model(law, point_of_inputs(law, t7_Q(tk + hp), t7_v(tk + hp)), &gn), HT_OK);
    const int nz = g.nz;
    const double dq = t7_Q(tk) - g.Q0_W, dr = 0.0;
    memset(A, 0, sizeof A);
    memset(B, 0, sizeof B);
    memset(S, 0, sizeof S);
    for (int i = 0; i < nz; ++i) {
      for (int j = 0; j < nz; ++j) A[i * m + j] = g.Az[i * nz + j];
      A[i * m + one] = g.Bqz[i] * dq;
      B[i * 2] = g.Bz[2 * i], B[i * 2 + 1] = g.Bz[2 * i + 1];
    }
    A[n * m + one] -= hp * dr;
    if (nz == n + 1) A[(n + 1) * m + n + 1] = 1.0;
    for (int j = 0; j < n; ++j) A[j * m + one] += g.x0[j] - gn.x0[j]; /* into the next step's point */
    A[one * m + one] = 1.0;
    for (int r = 0; r < 6; ++r) {
      for (int j = 0; j < nz; ++j) S[r * m + j] = g.Sz[r * nz + j];
      S[r * m + one] = -g.se[r] * dr;
    }
    /* G = Su'Su + B'PB (2 x 2), Hm = B'PA + Su'S (2 x m) */
    double PB[MX * 2], G[4], Hm[2 * MX];
    for (int i = 0; i < m; ++i)
      for (int c = 0; c < 2; ++c) {
        double v = 0;
        for (int j = 0; j < m; ++j) v += P[i * m + j] * B[j * 2 + c];
        PB[i * 2 + c] = v;
      }
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        double v = 0;
        for (int r = 0; r < 6; ++r) v += g.Su[2 * r + a] * g.Su[2 * r + b];
        for (int i = 0; i < m; ++i) v += B[i * 2 + a] * PB[i * 2 + b];
        G[a * 2 + b] = v;
      }
    for (int a = 0; a < 2; ++a)
      for (int j = 0; j < m; ++j) {
        double v = 0;
        for (int r = 0; r < 6; ++r) v += g.Su[2 * r + a] * S[r * m + j];
        for (int i = 0; i < m; ++i) v += PB[i * 2 + a] * A[i * m + j];
        Hm[a * m + j] = v;
      }
    const double det = G[0] * G[3] - G[1] * G[2];
    for (int j = 0; j < m; ++j) {
      K[j] = (G[3] * Hm[j] - G[1] * Hm[m + j]) / det;
      K[m + j] = (-G[2] * Hm[j] + G[0] * Hm[m + j]) / det;
    }
    /* P = S'S + A'PA - Hm'K */
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) {
        double v = 0;
        for (int l = 0; l < m; ++l) v += P[i * m + l] * A[l * m + j];
        T[i * m + j] = v;
      }
    static double Pn[MX * MX];
    for (int i = 0; i < m; ++i)
      for (int j = 0; j < m; ++j) {
        double v = -(Hm[i] * K[j] + Hm[m + i] * K[m + j]);
        for (int r = 0; r < 6; ++r) v += S[r * m + i] * S[r * m + j];
        for (int l = 0; l < m; ++l) v += A[l * m + i] * T[l * m + j];
        Pn[i * m + j] = v;
      }
    for (int i = 0; i < m; ++i) /* symmetric to the rounding */
      for (int j = 0; j < m; ++j) P[i * m + j] = 0.5 * (Pn[i * m + j] + Pn[j * m + i]);
  }
  double zt[MX] = {0};
  for (int j = 0; j < g0.nz; ++j) zt[j] = z0[j];
  zt[n + 1] = xp;
  zt[one] = 1.0;
  for (int a = 0; a < 2; ++a) {
    double v = 0;
    for (int j = 0; j < m; ++j) v -= K[a * m + j] * zt[j];
    du[a] = v;
  }
}

static void test_first_move_is_tv_lq(void** st) {
  (void)st;
  const ht_controller *law = t7_law(1), *old = t7_law(0);
  const double ts[] = {540.0, 1060.0, 1096.0, 800.0};
  for (int it = 0; it < 4; ++it) {
    const double t = ts[it];
    ht_mpc_grid g0;
    assert_int_equal(ht_mpc_grid_model(law, point_of_inputs(law, t7_Q(t), t7_v(t)), &g0), HT_OK);
    double z0[64], xp, du[2], dl[2], dold[2];
    random_start(&g0, 0.7 + it, z0, &xp);
    if (g0.nz == g0.nx + 1) xp = 0.0; /* ht_mpc_first_move: no pump integral in z0, none */
    assert_int_equal(ht_mpc_first_move(law, z0, t, 0, du), HT_OK);
    assert_int_equal(ht_mpc_first_move(old, z0, t, 0, dold), HT_OK);
    tv_lq_first_move(law, z0, xp, t, dl);
    double rel = 0, rel_old = 0;
    for (int a = 0; a < 2; ++a) {
      const double sc = fmax(fabs(dl[0]), fabs(dl[1]));
      rel = fmax(rel, fabs(du[a] - dl[a]) / sc);
      rel_old = fmax(rel_old, fabs(dold[a] - dl[a]) / sc);
    }
    print_message("t %g: first move %.9g %.9g, time-varying LQ %.9g %.9g (%.2g relative); on the point at t %.6g %.6g (%.2g)\n",
                  t, du[0], du[1], dl[0], dl[1], rel, dold[0], dold[1], rel_old);
    assert_true(fabs(dl[0]) + fabs(dl[1]) > 1e-3); /* not trivially zero */
    assert_true(rel < 1e-7);
    if (it < 3) assert_true(rel_old > 1e-3); /* the horizon crosses a switch */
    else assert_true(rel_old < 1e-7);
  }
}

/* Test 3 scheduled (a heat step at 600 s) in closed loop with the steps'
 * own points and with the point at t throughout: the commands of every
 * sample are the same to the bit until the first solve whose horizon
 * reaches 600 s (t = 600 - N mpc_step_s), and differ after it */
typedef struct recorder {
  ht_controller mpc;
  double* u;  /* 2 per sample */
  long n, cap;
} recorder;
static int rec_size(const void* c) { const recorder* k = c; return k->mpc.ops->state_size(k->mpc.content); }
static void rec_reset(const void* c, double* x) { const recorder* k = c; k->mpc.ops->reset(k->mpc.content, x); }
static int rec_step(const void* c, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  recorder* k = (recorder*)c;
  const int rc = k->mpc.ops->step(k->mpc.content, x, t, s, a);
  if (k->n < k->cap) k->u[2 * k->n] = a->u_fan_V, k->u[2 * k->n + 1] = a->u_pump_V, k->n++;
  return rc;
}
static const ht_controller_ops k_rec_ops = {.name = "mpc-rec", .state_size = rec_size, .reset = rec_reset, .step = rec_step};

static long record_test3(int preview_points, double t_end, double* u, long cap) {
  ht_config* c = ht_config_create();
  char err[512] = "";
  assert_int_equal(ht_config_load_yaml(c, "examples/thesis/test03.yaml", err, sizeof err), HT_OK);
  set(c, "controller", 2.0);
  set(c, "lq_schedule", 1.0);
  set(c, "mpc_preview_points", preview_points);
  recorder k = {.u = u, .cap = cap};
  if (ht_scenario_controller_create(c, &k.mpc, err, sizeof err) != HT_OK) fail_msg("%s", err);
  ht_controller law = {&k, &k_rec_ops};
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &law), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  assert_int_equal(ht_world_run(w, t_end, NULL, NULL), HT_OK);
  ht_world_free(&w);
  ht_controller_free(&k.mpc);
  ht_config_free(&c);
  return k.n;
}

static void test_no_switch_in_horizon_is_unchanged(void** st) {
  (void)st;
  enum { CAP = 70100 };
  double* a = malloc(sizeof(double) * 2 * CAP);
  double* b = malloc(sizeof(double) * 2 * CAP);
  assert_non_null(a);
  assert_non_null(b);
  const long na = record_test3(1, 700.0, a, CAP), nb = record_test3(0, 700.0, b, CAP);
  assert_int_equal(na, nb);
  assert_true(na >= 70000);
  long first = -1;
  for (long i = 0; i < na && first < 0; ++i)
    if (a[2 * i] != b[2 * i] || a[2 * i + 1] != b[2 * i + 1]) first = i;
  print_message("Test 3 scheduled: commands the same to the bit for the first %ld samples (t < %.2f s)\n", first,
                first * 0.01);
  /* the samples are 0.01 s apart: the first solve whose horizon (50 x 2 s)
   * reaches 600 s is at 500 s */
  assert_true(first >= 0);
  assert_true(fabs(first * 0.01 - 500.0) < 0.015);
  free(a);
  free(b);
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
      cmocka_unit_test(test_prediction_across_switch),
      cmocka_unit_test(test_first_move_is_tv_lq),
      cmocka_unit_test(test_no_switch_in_horizon_is_unchanged),
  };
  return cmocka_run_group_tests(tests, NULL, t7_free);
}
