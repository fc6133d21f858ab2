/* test_lqi.c -- the LQI law through the C API (hydrotherm_control.h):
 * ht_scenario_controller_create gives the built-in law unless controller =
 * lqi; the LQI runs as a world's law (ht_world_set_controller) and holds the
 * engine at a fixed reference; bad configurations are refused; gain
 * scheduling (lq_schedule = 1): one point without schedules, each point's
 * design the single-point design at its inputs, and a heat step followed
 * far more closely than by the single design; with lagging thermocouples
 * the estimate of the true engine temperature is right; the LQ preview
 * (lqi_preview_s): its feedforward of the known reference and heater
 * schedule is, on the MPC's grid and horizon, the unconstrained MPC's first
 * move (two paths: the Riccati recursion here, the condensed QP there), and
 * the law's closed form of it is the direct sum of its gains; on poppet
 * valves with the pump's duty the law's (lq_poppet_pump) Test 11 is held
 * under ram air the design did not have, which the key off cannot, and the
 * pump's pulses at a full duty are the open valve bit for bit. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>
#include <cmocka.h>

#include "ht_test.h"
#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_control.h"
#include "lq.h"
#include "lqi.h"
#include "mpc.h"

static void test_selection(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  ht_controller a = {0}, b = {0};
  assert_int_equal(ht_scenario_controller_create(c, &a, NULL, 0), HT_OK);
  assert_int_equal(ht_bench_controller_create(c, &b), HT_OK);
  assert_string_equal(a.ops->name, b.ops->name); /* pid stays the default */
  ht_controller_free(&a);
  ht_controller_free(&b);
  set(c, "controller", 1.0);
  assert_int_equal(ht_scenario_controller_create(c, &a, NULL, 0), HT_OK);
  assert_string_equal(a.ops->name, "lqi");
  ht_controller_free(&a);
  char err[256];
  set(c, "valve", 1.0); /* poppet valves: the fan's duty through the PWM drive */
  assert_int_equal(ht_lqi_create(c, &a, err, sizeof err), HT_OK);
  assert_string_equal(a.ops->name, "lqi");
  assert_non_null(a.ops->next_event); /* the PWM edges */
  ht_controller_free(&a);
  set(c, "valve", 0.0);
  set(c, "control", 1.0);
  assert_int_equal(ht_lqi_create(c, &a, err, sizeof err), HT_EINVAL);
  assert_null(a.ops);
  ht_config_free(&c);
}

/* Test 1's set-up (12 kW, fixed 322 K) from 321.5 K: after 1000 s under the
 * LQI the engine is within 0.01 K of the reference, and the law's state is
 * in the world (its commands are not the PID's). */
static void test_lqi_in_a_world(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "controller", 1.0);
  set(c, "T_engine0_K", 321.5);
  ht_controller law = {0};
  assert_int_equal(ht_scenario_controller_create(c, &law, NULL, 0), HT_OK);
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &law), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  assert_int_equal(ht_world_run(w, 1000.0, NULL, NULL), HT_OK);
  const double e = sig(w, "T_engine_K") - key(c, "T_ref_offset_K");
  print_message("LQI, Test 1 set-up: T_e - T_ref = %g K at 1000 s, u_fan %g V, u_pump %g V\n", e,
                sig(w, "u_fan_V"), sig(w, "u_pump_V"));
  assert_true(fabs(e) < 0.01);
  ht_world_free(&w);
  ht_controller_free(&law);
  ht_config_free(&c);
}


/* a run of a law on c to t_end: the largest |T_e - T_ref| after t_from, the
 * largest change of a command between two samples after t_from, the end */
typedef struct track {
  double t_from, ref, emax, jump, u_prev[2];
  double t_sw[2], jump_sw; /* the jumps at the samples of the switches apart */
  int have_prev;
} track;
static int track_cb(ht_world* w, void* user) {
  track* k = user;
  if (ht_world_time(w) < k->t_from) return 0;
  const double u[2] = {sig(w, "u_fan_V"), sig(w, "u_pump_V")};
  k->emax = fmax(k->emax, fabs(sig(w, "T_engine_K") - k->ref));
  const double t = ht_world_time(w);
  const int at_sw = fabs(t - k->t_sw[0]) < 1e-6 || fabs(t - k->t_sw[1]) < 1e-6;
  if (k->have_prev)
    for (int i = 0; i < 2; ++i) {
      double* j = at_sw ? &k->jump_sw : &k->jump;
      *j = fmax(*j, fabs(u[i] - k->u_prev[i]));
    }
  k->u_prev[0] = u[0], k->u_prev[1] = u[1], k->have_prev = 1;
  return 0;
}
static void run_law(const ht_config* c, double t_end, track* k, double* end3) {
  ht_controller law = {0};
  char err[512] = "";
  if (ht_scenario_controller_create(c, &law, err, sizeof err) != HT_OK) fail_msg("%s", err);
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &law), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  k->ref = key(c, "T_ref_offset_K");
  assert_int_equal(ht_world_run(w, t_end, track_cb, k), HT_OK);
  if (end3) end3[0] = sig(w, "T_engine_K"), end3[1] = sig(w, "u_fan_V"), end3[2] = sig(w, "u_pump_V");
  ht_world_free(&w);
  ht_controller_free(&law);
}
static ht_config* load(const char* file) {
  ht_config* c = ht_config_create();
  char err[512] = "";
  if (ht_config_load_yaml(c, file, err, sizeof err) != HT_OK) fail_msg("%s", err);
  return c;
}

/* Test 1 has no schedules: lq_schedule = 1 is one point, the same run. */
static void test_schedule_one_point(void** st) {
  (void)st;
  ht_config* c = load("examples/thesis/test01.yaml");
  set(c, "controller", 1.0);
  set(c, "lq_schedule", 0.0);
  double a[3], b[3];
  track ka = {.t_from = 0}, kb = {.t_from = 0};
  run_law(c, 400.0, &ka, a);
  set(c, "lq_schedule", 1.0);
  ht_controller law = {0};
  assert_int_equal(ht_lqi_create(c, &law, NULL, 0), HT_OK);
  assert_int_equal(ht_lqi_points(&law), 1);
  ht_controller_free(&law);
  run_law(c, 400.0, &kb, b);
  for (int i = 0; i < 3; ++i) assert_true(fabs(a[i] - b[i]) <= 1e-12 * fmax(1.0, fabs(a[i])));
  assert_true(ka.emax == kb.emax);
  ht_config_free(&c);
}

static void assert_close(const double* a, const double* b, int n, const char* what) {
  for (int i = 0; i < n; ++i)
    if (!(fabs(a[i] - b[i]) <= 1e-12 * fmax(1e-300, fmax(fabs(a[i]), fabs(b[i]))) || a[i] == b[i]))
      fail_msg("%s[%d]: scheduled %.17g, single %.17g", what, i, a[i], b[i]);
}

/* Test 8 (8 kW; 4 kW more and 35 kph ram air from 1000 to 2000 s): the grid
 * {8, 12 kW} x {0, 35 kph}, and at each point the scheduled law's gain,
 * operating point and Kalman gain are those of the single design made with
 * that point's Q_in_W and v_ram_ms as the scenario's base inputs; at 8 kW
 * with ram air the fan is off and the engine below the reference (no
 * operating point): there the base point's design. */
static void test_schedule_points_are_single_designs(void** st) {
  (void)st;
  ht_config* c = load("examples/thesis/test08.yaml");
  set(c, "controller", 1.0);
  set(c, "lq_schedule", 1.0);
  ht_controller law = {0};
  char err[512] = "";
  if (ht_lqi_create(c, &law, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_int_equal(ht_lqi_points(&law), 4);
  int seen_base = 0, seen_ram_heat = 0;
  double u_fan[4];
  for (int i = 0; i < 4; ++i) {
    ht_lqi_point_info p, s;
    assert_int_equal(ht_lqi_point(&law, i, &p), HT_OK);
    ht_config* c1 = load("examples/thesis/test08.yaml");
    set(c1, "controller", 1.0);
    set(c1, "lq_schedule", 0.0);
    set(c1, "Q_in_W", p.Q_in_W);
    set(c1, "v_ram_ms", p.v_ram_ms);
    ht_controller one = {0};
    if (ht_lqi_create(c1, &one, err, sizeof err) != HT_OK) fail_msg("%s", err);
    assert_int_equal(ht_lqi_points(&one), 1);
    assert_int_equal(ht_lqi_point(&one, 0, &s), HT_OK);
    assert_int_equal(p.nx, s.nx);
    if (!p.own) { /* the fan off at these inputs, the reference not held: the base's design */
      ht_lqi_point_info b;
      assert_int_equal(ht_lqi_point(&law, 0, &b), HT_OK);
      assert_true(b.base);
      assert_true(s.u0[0] <= 1e-9);
      assert_close(p.Kx, b.Kx, 2 * p.nx, "Kx (base)");
      print_message("point %d: Q_in %g W, v_ram %g m/s: the base point's design (single: u0 %.3f V, %.3f V)\n", i,
                    p.Q_in_W, p.v_ram_ms, s.u0[0], s.u0[1]);
      u_fan[i] = NAN;
      ht_controller_free(&one);
      ht_config_free(&c1);
      continue;
    }
    assert_close(p.Kx, s.Kx, 2 * p.nx, "Kx");
    assert_close(p.Ki, s.Ki, 2, "Ki");
    assert_close(p.u0, s.u0, 2, "u0");
    assert_close(p.x0, s.x0, p.nx, "x0");
    assert_close(p.L, s.L, 4 * p.nx, "L");
    seen_base += p.base && p.Q_in_W == 8000.0 && p.v_ram_ms == 0.0;
    seen_ram_heat += p.Q_in_W == 12000.0 && fabs(p.v_ram_ms - 35.0 / 3.6) < 1e-9;
    u_fan[i] = p.u0[0];
    print_message("point %d: Q_in %g W, v_ram %g m/s: u0 %.3f V, %.3f V\n", i, p.Q_in_W, p.v_ram_ms, p.u0[0], p.u0[1]);
    ht_controller_free(&one);
    ht_config_free(&c1);
  }
  assert_int_equal(seen_base, 1);
  assert_int_equal(seen_ram_heat, 1);
  /* the points are different plants: 4 kW more needs a faster fan */
  ht_lqi_point_info p0, p1;
  for (int i = 0; i < 4; ++i) {
    assert_int_equal(ht_lqi_point(&law, i, &p0), HT_OK);
    for (int j = 0; j < 4; ++j) {
      assert_int_equal(ht_lqi_point(&law, j, &p1), HT_OK);
      if (p0.v_ram_ms == p1.v_ram_ms && p1.Q_in_W > p0.Q_in_W && p0.own && p1.own) assert_true(u_fan[j] > u_fan[i] + 0.1);
    }
  }
  ht_controller_free(&law);
  ht_config_free(&c);
}

/* A poppet point whose operating run ends between pulses, with the fan
 * standing (a short duty: the fan coasts to a stop within the period), is
 * linearized where the fan turns at its mean speed, not at the run's end: a
 * standing fan moves no air, its column of the plant's linearization is zero,
 * and the point had no steady gain and no design of its own.  The case that
 * showed it: Test 15 (poppet, 12 kW, 35 kph ram air) on the bench set of
 * 96147f9 (tests/data_bench_96147f9.yaml) with the pump at the defaults'
 * 891.5 kPa; its ram-air point fell back to the base design.  Now every point
 * has its own design, and the scheduled law holds the engine through the ram
 * air's switches on and off (600 and 1100 s) within 0.1 K and within half the
 * single design's largest error (one point, at the base inputs).  A point
 * that still has no gain would fall back to the base design (lq.c,
 * HT_LQ_ENOGAIN). */
static void test_poppet_point_at_a_standing_fan(void** st) {
  (void)st;
  ht_config* c = load("examples/thesis/test15.yaml");
  char err[512] = "";
  if (ht_config_load_yaml(c, "tests/data_bench_96147f9.yaml", err, sizeof err) != HT_OK) fail_msg("%s", err);
  set(c, "pump_open_rad_s", 0.0);
  set(c, "p_supply_pump_Pa", 891500.0);
  set(c, "controller", 1.0);
  set(c, "lq_schedule", 1.0);
  ht_controller law = {0};
  if (ht_lqi_create(c, &law, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_int_equal(ht_lqi_points(&law), 2);
  for (int i = 0; i < 2; ++i) {
    ht_lqi_point_info p;
    assert_int_equal(ht_lqi_point(&law, i, &p), HT_OK);
    print_message("point %d: v_ram %g m/s: %s, u0 %.3f V\n", i, p.v_ram_ms, p.own ? "own design" : "the base design", p.u0[0]);
    assert_true(p.own);
  }
  ht_controller_free(&law);
  track k1 = {.t_from = 500}, k0 = {.t_from = 500};
  run_law(c, 1400.0, &k1, NULL);
  set(c, "lq_schedule", 0.0);
  run_law(c, 1400.0, &k0, NULL);
  print_message("Test 15, 500-1400 s: e_max %.3f K scheduled, %.3f K single\n", k1.emax, k0.emax);
  assert_true(k1.emax < 0.1);
  assert_true(k1.emax < 0.5 * k0.emax);
  ht_config_free(&c);
}

/* Where the poppet design linearizes: at the fan's first crossing of its mean
 * speed after the operating run (a pulsing fan passes its mean twice a
 * period), not wherever a PWM phase happens to leave it.  Test 11 on the
 * bench set: the fan swings about 120 rpm (12.6 rad/s) per pulse, so a
 * linearization at an arbitrary phase is several rad/s from the mean, while
 * one controller sample after the crossing it is within a fraction of one
 * rad/s.  The 0.5 rad/s bound was measured on the degF-gain bench set, and
 * the test stays pinned to that file: on it the linearization is 0.11 rad/s
 * from the mean; on the gain-fitted examples/thesis/bench.yaml it is 0.66
 * rad/s, inside one sample's rise at the mean's upward crossing (up to 0.69
 * rad/s per 10 ms on both sets, Test 11 from 500 s, every sample), but not
 * inside 0.5. */
static void test_poppet_linearizes_at_the_mean_speed(void** st) {
  (void)st;
  ht_config* c = load("examples/thesis/test11.yaml");
  char err[512] = "";
  if (ht_config_load_yaml(c, "examples/calibrate/bench_fahrenheit_gain.yaml", err, sizeof err) != HT_OK)
    fail_msg("%s", err);
  ht_lq_model m;
  if (ht_lq_model_build(c, "lqi", NULL, &m, err, sizeof err) != HT_OK) fail_msg("%s", err);
  print_message("fan mean %.3f rad/s, at the linearization %.3f rad/s\n", m.omega_fan_mean, m.omega_fan_lin);
  assert_true(m.omega_fan_mean > 30.0); /* the fan pulses: a mean to cross */
  assert_true(fabs(m.omega_fan_lin - m.omega_fan_mean) < 0.5);
  ht_lq_model_free(&m);
  ht_config_free(&c);
}

/* Test 3 (8 kW, fixed 322 K, 4 kW more from 600 to 1100 s): over the heat
 * step on and off the scheduled law holds the engine far closer than the
 * single design without preview (which meets the step with its integral
 * alone).  The
 * commands jump at the switches (the new point's steady commands: a
 * feedforward of the known step), and only there: the estimate, moved into
 * the new point's coordinates, needs no correction afterwards (without the
 * move the Kalman filter would correct the points' difference of states over
 * the following samples). */
static void test_schedule_heat_step(void** st) {
  (void)st;
  ht_config* c = load("examples/thesis/test03.yaml");
  set(c, "controller", 1.0);
  set(c, "lq_schedule", 0.0);
  /* without the preview: its feedforward of the heater power now meets the
   * step in the single design too (e_max 0.035 K against 0.155 K) */
  set(c, "lqi_preview_s", 0.0);
  track k0 = {.t_from = 500, .t_sw = {600, 1100}}, k1 = {.t_from = 500, .t_sw = {600, 1100}};
  run_law(c, 1400.0, &k0, NULL);
  set(c, "lq_schedule", 1.0);
  run_law(c, 1400.0, &k1, NULL);
  ht_controller law = {0};
  assert_int_equal(ht_lqi_create(c, &law, NULL, 0), HT_OK);
  assert_int_equal(ht_lqi_points(&law), 2);
  ht_lqi_point_info a, b;
  assert_int_equal(ht_lqi_point(&law, 0, &a), HT_OK);
  assert_int_equal(ht_lqi_point(&law, 1, &b), HT_OK);
  const double du0 = fmax(fabs(a.u0[0] - b.u0[0]), fabs(a.u0[1] - b.u0[1]));
  ht_controller_free(&law);
  print_message("Test 3, 500-1400 s: e_max %.3f K single, %.3f K scheduled; largest command change per sample "
                "%.3f V, %.3f V, at the switches %.3f V, %.3f V (steady commands differ by %.3f V)\n", k0.emax, k1.emax,
                k0.jump, k1.jump, k0.jump_sw, k1.jump_sw, du0);
  assert_true(k1.emax < 0.25 * k0.emax);
  assert_true(k1.jump_sw > 0.5 * du0);
  assert_true(k1.jump < 0.05 * du0);
  ht_config_free(&c);
}

/* a law that runs an LQI and keeps its estimate of the engine temperature
 * for the sample now (the prediction its state holds before the step) */
typedef struct est_law {
  ht_controller lqi;
  double est, t;
} est_law;
static int el_size(const void* c) {
  const est_law* k = c;
  return k->lqi.ops->state_size(k->lqi.content);
}
static void el_reset(const void* c, double* x) {
  const est_law* k = c;
  k->lqi.ops->reset(k->lqi.content, x);
}
static int el_step(const void* c, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  est_law* k = (est_law*)c; /* single-threaded test */
  assert_int_equal(ht_lqi_estimate(&k->lqi, x, &k->est), HT_OK);
  k->t = t;
  return k->lqi.ops->step(k->lqi.content, x, t, s, a);
}
static const ht_controller_ops k_el_ops = {.name = "lqi-estimate", .state_size = el_size, .reset = el_reset, .step = el_step};
typedef struct est_track {
  est_law* law;
  double t_from, worst, worst_sensor;
} est_track;
static int est_cb(ht_world* w, void* user) {
  est_track* k = user;
  if (ht_world_time(w) < k->t_from || k->law->t != ht_world_time(w)) return 0;
  const double T = sig(w, "T_engine_K");
  k->worst = fmax(k->worst, fabs(k->law->est - T));
  double Ts = T;
  if (ht_world_get(w, "T_engine_sensed_K", &Ts) == HT_OK) k->worst_sensor = fmax(k->worst_sensor, fabs(Ts - T));
  return 0;
}

/* Test 2 (12 kW, the sine reference) with thermocouples of 5 s and 20 s
 * (tau_thermocouple_s), and Test 20 (poppet valves, 8 kW, the sine) with 5 s:
 * the sensors lag the engine as it follows the sine; the estimator's model
 * reads the sensors as the thermocouples' states, so its estimate of the true
 * engine temperature is off by well under that lag (a model reading them as
 * the node temperatures estimated the sensor's value, an error as large as
 * the lag: 0.128 K at 5 s, 0.997 K at 20 s, on Test 20 0.277 K, measured).
 * Test 2 runs with a 0.5 K sine (amplitude > 0): at the thesis's 1.11 K its
 * LQI swings the pump from 3 to 9 V about a point at 4.7 V, and the linear
 * model's own error, which grows with the square of the swing, is then as
 * large as the lag (0.110 K at 5 s, 0.228 K at 20 s with the printed eq.
 * 2.36; 0.021 K without a lag).  At 0.5 K the model holds and the test sees
 * the lag's handling alone. */
static void estimate_with_lag(const char* file, double amplitude, double tau, double ratio) {
  ht_config* c = load(file);
  set(c, "controller", 1.0);
  set(c, "tau_thermocouple_s", tau);
  if (amplitude > 0) set(c, "T_ref_amplitude_K", amplitude);
  est_law k = {0};
  char err[512] = "";
  if (ht_lqi_create(c, &k.lqi, err, sizeof err) != HT_OK) fail_msg("%s", err);
  ht_controller law = {&k, &k_el_ops};
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &law), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  est_track tr = {&k, 500.0, 0.0, 0.0};
  assert_int_equal(ht_world_run(w, 1400.0, est_cb, &tr), HT_OK);
  double amp = 0;
  assert_int_equal(ht_config_get(c, "T_ref_amplitude_K", &amp), HT_OK);
  print_message("%s, T_ref_amplitude_K = %g, tau_thermocouple_s = %g, 500-1400 s: the sensor lags the engine by up to %.3f K, the "
                "LQI's estimate of the engine is off by up to %.4f K\n", file, amp, tau, tr.worst_sensor, tr.worst);
  assert_true(tr.worst_sensor > 0.05);
  assert_true(tr.worst < ratio * tr.worst_sensor);
  ht_world_free(&w);
  ht_controller_free(&k.lqi);
  ht_config_free(&c);
}
static void test_estimate_with_thermocouple_lag(void** st) {
  (void)st;
  estimate_with_lag("examples/thesis/test02.yaml", 0.5, 5.0, 0.6);
  estimate_with_lag("examples/thesis/test02.yaml", 0.5, 20.0, 0.3);
  estimate_with_lag("examples/thesis/test20.yaml", 0.0, 5.0, 0.6); /* poppet: 0.277 K without */
}

/* The schedule's weights on the grid {8, 12 kW} x {0, 10 m/s}: at a grid
 * value one point with weight 1, between them bilinear (continuous in the
 * scheduling variables), outside the grid its edge. */
static void test_schedule_weights(void** st) {
  (void)st;
  ht_lq_sched s;
  memset(&s, 0, sizeof s);
  s.nq = s.nv = 2;
  s.Qg[0] = 8000, s.Qg[1] = 12000, s.vg[0] = 0, s.vg[1] = 10;
  s.Q_base = 8000, s.v_base = 0;
  const double Qs[] = {8000, 12000, 9000, 13000, 11999.999}, vs[] = {0, 10, 2.5, -1, 10};
  s.qs.n = s.vs.n = 5;
  for (int k = 0; k < 5; ++k) {
    s.qs.step[k].t_s = s.vs.step[k].t_s = 10.0 * k;
    s.qs.step[k].value = Qs[k];
    s.vs.step[k].value = vs[k];
  }
  int idx[4];
  double w[4];
  /* t = 0: the base point; 10: (12 kW, 10 m/s) */
  assert_int_equal(ht_lq_sched_weights(&s, 0.0, idx, w), 1);
  assert_int_equal(idx[0], 0);
  assert_true(w[0] == 1.0);
  assert_int_equal(ht_lq_sched_weights(&s, 10.0, idx, w), 1);
  assert_int_equal(idx[0], 3);
  /* 9 kW, 2.5 m/s: weights (0.75, 0.25) x (0.75, 0.25) */
  assert_int_equal(ht_lq_sched_weights(&s, 20.0, idx, w), 4);
  double want[4] = {0.75 * 0.75, 0.75 * 0.25, 0.25 * 0.75, 0.25 * 0.25}, got[4] = {0};
  for (int i = 0; i < 4; ++i) got[idx[i]] = w[i];
  for (int i = 0; i < 4; ++i) assert_true(fabs(got[i] - want[i]) < 1e-15);
  /* outside: 13 kW, -1 m/s -> the edge point (12 kW, 0) */
  assert_int_equal(ht_lq_sched_weights(&s, 30.0, idx, w), 1);
  assert_int_equal(idx[0], 2);
  /* just below 12 kW: nearly all on the 12 kW points */
  const int k = ht_lq_sched_weights(&s, 40.0, idx, w);
  double w12 = 0;
  for (int i = 0; i < k; ++i) w12 += idx[i] / 2 == 1 ? w[i] : 0.0;
  assert_true(fabs(w12 - 1.0) < 1e-6);
}

/* Test 3 (a 4 kW heat step from 600 to 1100 s) with the thesis's sine
 * reference: the known future has both parts the preview takes */
static ht_config* preview_config(double controller) {
  ht_config* c = ht_config_create();
  char err[512] = "";
  if (ht_config_load_yaml(c, "examples/thesis/test03.yaml", err, sizeof err) != HT_OK) fail_msg("%s", err);
  set(c, "controller", controller);
  set(c, "T_ref_amplitude_K", 1.11);
  set(c, "lq_schedule", 0.0);
  return c;
}

/* The preview's gains on the MPC's prediction grid (mpc_step_s 2 s, held
 * commands) over its horizon (mpc_horizon, 50 steps): -K z0 + (K z_r + u_r)
 * r_0 + sum_j Kr_j r_j + sum_j Kq_j dQ_j is the MPC's unconstrained first
 * move, at instants where the heat step, its end or neither lie within the
 * 100 s ahead and from states off the steady one.  The two differ in the
 * cost beyond the horizon only: the MPC's is about z = 0, the preview's
 * about the steady state of the reference at the window's end, r_N, and
 * that difference is exactly the term of r_N (Kr_N), so it is left out
 * here (with it the moves differ by up to 2 % of the preview at 200 steps:
 * the slow modes of the loop do not forget the terminal cost).  Without the
 * preview terms the move would be off by the preview's size. */
static void test_preview_is_the_mpcs_first_move(void** st) {
  (void)st;
  ht_config* c = preview_config(2.0);
  char err[512] = "";
  ht_controller law = {0};
  if (ht_mpc_create(c, &law, err, sizeof err) != HT_OK) fail_msg("%s", err);
  ht_mpc_dims d;
  assert_int_equal(ht_mpc_get_dims(&law, &d), HT_OK);
  const ht_lq_model* m = ht_mpc_model(&law);
  assert_non_null(m);
  assert_non_null(m->qs);
  const int n = m->nx, nz = ht_lq_nz(m), nu = HT_LQ_NU, N = d.N;
  assert_int_equal(nz, d.nz);
  const double hp = d.step_s;
  double *Ad = ht_lq_zeros(n * n), *Bd = ht_lq_zeros(n * nu), *Bqd = ht_lq_zeros(n);
  double *Az = ht_lq_zeros(nz * nz), *Bz = ht_lq_zeros(nz * nu), *X = ht_lq_zeros(nz * nz);
  double *Kr = ht_lq_zeros(nu * (N + 1)), *Kq = ht_lq_zeros(nu * N), Bqz[HT_LQ_MAXZ] = {0};
  double K[2 * HT_LQ_MAXZ], Kp[2 * HT_LQ_MAXZ];
  assert_int_equal(ht_lq_discretize(m, hp, Ad, Bd, Bqd), 0);
  ht_lq_augment(m, hp, Ad, Bd, Az, Bz);
  for (int i = 0; i < n; ++i) Bqz[i] = Bqd[i];
  assert_int_equal(ht_lq_gain(m, Az, Bz, K, X), 0);
  assert_int_equal(ht_mpc_lq_gain(&law, Kp), HT_OK);
  for (int i = 0; i < nu * nz; ++i) assert_true(K[i] == Kp[i]); /* the same grid model */
  assert_int_equal(ht_lqi_preview_gains(m, hp, Az, Bz, Bqz, K, X, N, Kr, Kq), HT_OK);
  const double ts[] = {0.0, 250.0, 520.0, 1050.0, 1700.0};
  double worst = 0;
  for (int it = 0; it < 5; ++it) {
    const double t = ts[it];
    double z[HT_LQ_MAXZ] = {0};
    for (int i = 0; i < nz; ++i) z[i] = 1e-3 * sin(1.0 + i * (it + 1.3)) * (i < n ? fabs(m->x0[i]) * 1e-3 + 1e-2 : 1.0);
    double ff[2] = {0, 0}, fb[2] = {0, 0};
    const double r0 = ht_lq_reference(m, t) - m->T_off;
    for (int k = 0; k < nu; ++k) {
      ff[k] = m->dur[k] * r0;
      for (int j = 0; j < nz; ++j) {
        fb[k] -= K[k * nz + j] * z[j];
        if (j < n) ff[k] += K[k * nz + j] * m->dxr[j] * r0;
      }
      for (int j = 0; j < N; ++j) ff[k] += Kr[j * nu + k] * (ht_lq_reference(m, t + j * hp) - m->T_off);
      for (int j = 0; j < N; ++j)
        ff[k] += Kq[j * nu + k] * (ht_schedule_value(m->qs, t + j * hp, m->Q_base) - m->Q0_W);
    }
    double du[2];
    assert_int_equal(ht_mpc_first_move(&law, z, t, 0, du), HT_OK);
    for (int k = 0; k < nu; ++k) {
      const double rel = fabs(fb[k] + ff[k] - du[k]) / fabs(ff[k]);
      print_message("t = %6.0f s, %s: MPC %.9g V, LQ %.9g V + preview %.9g V, relative difference %.2e of the preview\n",
                    t, k ? "pump" : "fan", du[k], fb[k], ff[k], rel);
      assert_true(fabs(ff[k]) > 1e-3);                 /* the preview is not trivially small */
      assert_true(fabs(fb[k] - du[k]) > 0.1 * fabs(ff[k])); /* and the move is not the feedback's */
      if (rel > worst) worst = rel;
    }
  }
  print_message("worst relative difference %.2e\n", worst);
  assert_true(worst < 1e-8);
  free(Ad); free(Bd); free(Bqd); free(Az); free(Bz); free(X); free(Kr); free(Kq);
  ht_controller_free(&law);
  ht_config_free(&c);
}

/* The law's preview at the controller period (lqi_preview_s 300 s: 30 000
 * steps of 10 ms): its command shift at t, in closed form for the sine, is
 * the direct sum of its gains over the window, plus its heater gains' sum
 * times the heater power now less the design's (4 kW from 600 to 1100 s,
 * unscheduled); with lqi_preview_s 0 there is none. */
static void test_preview_closed_form(void** st) {
  (void)st;
  ht_config* c = preview_config(1.0);
  set(c, "lqi_preview_s", 300.0);
  char err[512] = "";
  ht_controller law = {0};
  if (ht_lqi_create(c, &law, err, sizeof err) != HT_OK) fail_msg("%s", err);
  const ht_lq_model* m = ht_lqi_model(&law, NULL, NULL);
  int P = 0;
  const double *Kr = NULL, *KqS = NULL;
  assert_int_equal(ht_lqi_preview(&law, 0.0, NULL, &P, &Kr, &KqS), HT_OK);
  assert_int_equal(P, 30000);
  const double h = m->h;
  const double ts[] = {0.0, 300.0, 300.005, 599.995, 600.0, 800.0, 1099.99, 1500.0};
  for (int it = 0; it < 8; ++it) {
    const double t = ts[it];
    double sh[2], dir[2] = {0, 0};
    assert_int_equal(ht_lqi_preview(&law, t, sh, NULL, NULL, NULL), HT_OK);
    for (int k = 0; k < 2; ++k) {
      double sr = 0;
      for (int j = 0; j <= P; ++j) sr += Kr[j * 2 + k] * (ht_lq_reference(m, t + j * h) - m->T_off);
      dir[k] = sr + KqS[k] * (ht_schedule_value(m->qs, t, m->Q_base) - m->Q0_W);
      print_message("t = %8.3f s, %s: closed form %.12g V, direct sum %.12g V\n", t, k ? "pump" : "fan", sh[k], dir[k]);
      assert_true(fabs(sh[k] - dir[k]) <= 1e-9 * (fabs(dir[k]) + 1e-3));
    }
    if (it == 0) assert_true(fabs(dir[0]) > 1e-3);
  }
  assert_true(fabs(KqS[0]) * 4000.0 > 1e-2); /* the heat's part is not trivially small */
  ht_controller_free(&law);
  set(c, "lqi_preview_s", 0.0);
  if (ht_lqi_create(c, &law, err, sizeof err) != HT_OK) fail_msg("%s", err);
  double sh[2] = {1, 1};
  assert_int_equal(ht_lqi_preview(&law, 400.0, sh, &P, NULL, NULL), HT_OK);
  assert_int_equal(P, 0);
  assert_true(sh[0] == 0.0 && sh[1] == 0.0);
  ht_controller_free(&law);
  ht_config_free(&c);
}

/* Poppet valves with the pump's duty the law's (lq_poppet_pump = 1): Test 11
 * (12 kW, fixed 322 K) under 35 kph ram air the design did not have (the law
 * designed on the scenario file, as bench/robust.sh's ram plant).  With the
 * fan off the engine is held by slowing the pump: from 600 to 800 s within
 * 0.1 K of the reference (measured 0.0071 K, the pump at a mean duty of 0.56;
 * the 1 Hz pulses of the pump alone move T_e by 0.016 K peak to peak at a
 * duty of 0.5, open loop).  With the key off the fan is off and the pump's
 * valves open throughout, nothing can warm the engine and it stays 8.1 K
 * below: the bound fails.  Key off is the old law: its model has the three
 * states of the fan's averaged model and no pump command (bounds 0), and the
 * pump's duty and its valve's coil are 1 at every sample; key on the model
 * has the pump's averaged speed too, and the pump's coil is on for its
 * commanded duty (the means over 600-800 s within 0.02: the coil is read at
 * the 10 ms samples, a pulse's end falls between two of them). */
typedef struct pump_track {
  double t_from, ref, emax, coil, duty, duty_min;
  long n;
} pump_track;
static int pump_cb(ht_world* w, void* user) {
  pump_track* k = user;
  const double duty = sig(w, "duty_pump"), coil = sig(w, "coil1_pump");
  if (ht_world_time(w) >= 1.0) k->duty_min = fmin(k->duty_min, fmin(duty, coil));
  if (ht_world_time(w) < k->t_from) return 0;
  k->emax = fmax(k->emax, fabs(sig(w, "T_engine_K") - k->ref));
  k->coil += coil;
  k->duty += duty;
  k->n++;
  return 0;
}
static void poppet_pump_run(double key_on, pump_track* k) {
  ht_config* d = load("examples/thesis/test11.yaml");
  ht_config* c = load("examples/thesis/test11.yaml");
  set(c, "controller", 1.0);
  set(c, "lq_poppet_pump", key_on);
  set(c, "v_ram_ms", 35.0 / 3.6);
  ht_design_options o = {0};
  o.design = d;
  char err[512] = "";
  ht_lq_model m;
  ht_config* dc = NULL;
  assert_int_equal(ht_lq_design_config(c, &o, &dc, err, sizeof err), HT_OK);
  if (ht_lq_model_build(dc, "lqi", NULL, &m, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_int_equal(m.pump_duty, key_on != 0);
  assert_int_equal(m.nx, key_on != 0 ? 4 : 3);
  if (key_on != 0)
    assert_true(m.u_hi[1] == m.u_full && m.u0[1] == m.u_full); /* designed at duty_pump = 1 */
  else
    assert_true(m.u_lo[1] == 0.0 && m.u_hi[1] == 0.0);
  ht_lq_model_free(&m);
  ht_config_free(&dc);
  ht_controller law = {0};
  if (ht_scenario_controller_design(c, &o, &law, err, sizeof err) != HT_OK) fail_msg("%s", err);
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &law), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  k->t_from = 600.0;
  k->ref = key(c, "T_ref_offset_K");
  k->duty_min = 1.0;
  assert_int_equal(ht_world_run(w, 800.0, pump_cb, k), HT_OK);
  k->coil /= (double)k->n;
  k->duty /= (double)k->n;
  print_message("lq_poppet_pump %g, Test 11 + ram air: max |T_e - T_ref| over 600-800 s %.4f K, pump duty %.4f, "
                "its coil on %.4f of the samples\n", key_on, k->emax, k->duty, k->coil);
  ht_world_free(&w);
  ht_controller_free(&law);
  ht_config_free(&c);
  ht_config_free(&d);
}
static void test_poppet_pump_holds_ram_air(void** st) {
  (void)st;
  pump_track on = {0}, off = {0};
  poppet_pump_run(1.0, &on);
  poppet_pump_run(0.0, &off);
  assert_true(on.emax < 0.1);
  assert_true(off.emax > 0.1);
  assert_true(off.duty_min == 1.0); /* the old law: the pump's valves open */
  assert_true(on.duty > 0.2 && on.duty < 0.9);
  assert_true(fabs(on.coil - on.duty) < 0.02);
}

/* The drive's pump pulses at a full duty are the open valve: Test 12 (poppet,
 * the sine) under its PID for 300 s with lq_poppet_pump = 1 and duty_pump = 1
 * is bit for bit the run with the key off (every sample's T_e, pump and fan
 * speeds, coil), so the pulsed pump adds nothing where it is not asked to. */
typedef struct bits_track {
  double v[4][30500];
  long n;
} bits_track;
static int bits_cb(ht_world* w, void* user) {
  bits_track* k = user;
  if (k->n >= 30500) return 0;
  k->v[0][k->n] = sig(w, "T_engine_K");
  k->v[1][k->n] = sig(w, "pump_omega_rad_s");
  k->v[2][k->n] = sig(w, "fan_omega_rad_s");
  k->v[3][k->n] = sig(w, "coil1_pump");
  k->n++;
  return 0;
}
static void test_poppet_pump_full_duty_is_open(void** st) {
  (void)st;
  bits_track* k[2] = {calloc(1, sizeof(bits_track)), calloc(1, sizeof(bits_track))};
  assert_non_null(k[0]);
  assert_non_null(k[1]);
  for (int on = 0; on < 2; ++on) {
    ht_config* c = load("examples/thesis/test12.yaml");
    set(c, "lq_poppet_pump", on);
    ht_world* w = ht_world_create();
    assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
    assert_int_equal(ht_world_init(w, NULL), HT_OK);
    assert_int_equal(ht_world_run(w, 300.0, bits_cb, k[on]), HT_OK);
    ht_world_free(&w);
    ht_config_free(&c);
  }
  assert_int_equal(k[0]->n, k[1]->n);
  assert_true(k[0]->n > 1000);
  print_message("%ld samples equal\n", k[0]->n);
  for (int i = 0; i < 4; ++i)
    for (long j = 0; j < k[0]->n; ++j)
      if (k[0]->v[i][j] != k[1]->v[i][j]) fail_msg("signal %d differs at sample %ld: %.17g, %.17g", i, j, k[0]->v[i][j], k[1]->v[i][j]);
  free(k[0]);
  free(k[1]);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_selection),
      cmocka_unit_test(test_lqi_in_a_world),
      cmocka_unit_test(test_schedule_weights),
      cmocka_unit_test(test_schedule_one_point),
      cmocka_unit_test(test_schedule_points_are_single_designs),
      cmocka_unit_test(test_poppet_point_at_a_standing_fan),
      cmocka_unit_test(test_poppet_linearizes_at_the_mean_speed),
      cmocka_unit_test(test_poppet_pump_holds_ram_air),
      cmocka_unit_test(test_poppet_pump_full_duty_is_open),
      cmocka_unit_test(test_schedule_heat_step),
      cmocka_unit_test(test_estimate_with_thermocouple_lag),
      cmocka_unit_test(test_preview_is_the_mpcs_first_move),
      cmocka_unit_test(test_preview_closed_form),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
