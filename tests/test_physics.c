/* test_physics.c -- the physics keys for fitting the model to the bench
 * (docs/physics.md: ram-air coupling k_ram, linear + quadratic rotor loads,
 * the thermocouple lag of Figure D.9) in the coupled plant: each against an
 * analytic result worked out here, and each at its default against the law it
 * replaces.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>

#include "ht_test.h"
#include "hydrotherm/hydrotherm.h"

static ht_world* bench(const ht_config* c) {
  ht_world* w = ht_world_create();
  assert_non_null(w);
  if (ht_bench_build(w, c, NULL) != HT_OK) fail_msg("build: %s", ht_world_errmsg(w));
  ht_run_options o;
  ht_run_options_default(&o);
  if (ht_world_init(w, &o) != HT_OK) fail_msg("init: %s", ht_world_errmsg(w));
  return w;
}

static void run(ht_world* w, double t_end) {
  if (ht_world_run(w, t_end, NULL, NULL) != HT_OK) fail_msg("run: %s", ht_world_errmsg(w));
}

static ht_config* open_loop(double u_fan, double u_pump) {
  ht_config* c = ht_config_create();
  set(c, "control", 1);
  set(c, "u_fan0_V", u_fan);
  set(c, "u_pump0_V", u_pump);
  return c;
}

/* k_ram scales the ram-air speed and nothing else: k_ram = 0.4 at 10 m/s is
 * the one-for-one law at 4 m/s, and the radiator's air heat is
 * eps rho A (k_v w + k_ram v_ram) c_a (T_r - T_amb) at the run's fan speed. */
static void test_ram_coupling_in_plant(void** st) {
  (void)st;
  ht_config* a = open_loop(5, 5);
  set(a, "radiator_method", 0); /* the air heat below is taken on T_r */
  set(a, "v_ram_ms", 10.0);
  set(a, "k_ram", 0.4);
  ht_config* b = open_loop(5, 5);
  set(b, "radiator_method", 0);
  set(b, "v_ram_ms", 4.0);
  ht_world* wa = bench(a);
  ht_world* wb = bench(b);
  run(wa, 200.0);
  run(wb, 200.0);
  const char* names[] = {"T_engine_K", "T_radiator_K", "fan_rpm", "pump_rpm", "Q_air_W", "m_air_kgs"};
  for (size_t i = 0; i < 6; ++i) {
    const double x = sig(wa, names[i]), y = sig(wb, names[i]);
    if (!(fabs(x - y) <= 1e-12 * fabs(y))) fail_msg("%s: %.17g against %.17g", names[i], x, y);
  }
  /* the conductance at the face velocity the fan and k_ram v_ram give */
  const double om = sig(wa, "fan_omega_rad_s");
  const double v = key(a, "k_v_m_per_rad") * om + 0.4 * 10.0;
  const double ma = key(a, "rho_air_kgm3") * key(a, "A_front_m2") * v;
  assert_true(fabs(sig(wa, "m_air_kgs") - ma) < 1e-12 * ma);
  const double Q = key(a, "eps") * ma * key(a, "c_air_JkgK") * (sig(wa, "T_radiator_K") - key(a, "T_amb_K"));
  assert_true(fabs(sig(wa, "Q_air_W") - Q) < 1e-9 * fabs(Q));
  /* k_ram = 0 leaves the fan's air alone */
  set(a, "k_ram", 0.0);
  ht_world* w0 = bench(a);
  run(w0, 1.0);
  assert_true(fabs(sig(w0, "m_air_kgs") - key(a, "rho_air_kgm3") * key(a, "A_front_m2") *
                                               key(a, "k_v_m_per_rad") * sig(w0, "fan_omega_rad_s")) < 1e-15);
  ht_world_free(&w0);
  ht_world_free(&wa);
  ht_world_free(&wb);
  ht_config_free(&a);
  ht_config_free(&b);
}

/* Linear + quadratic load B w + K w|w| on the fan: its steady state is the
 * torque balance D p = B w + K w^2 with the line's flow balance
 * K_v x sqrt(ps - p) = D w + p/R_i, solved here by bisection on w. */
static void test_quadratic_load_steady_speed(void** st) {
  (void)st;
  ht_config* c = open_loop(8, 8);
  const double Kq = 3e-4; /* about half the 8 V point's load is quadratic */
  set(c, "K_quad_fan_Nms2", Kq);
  const double B = key(c, "B_fan_Nms_rad"), D = key(c, "D_fan_m3_rad"), ps = key(c, "p_supply_fan_Pa");
  const double Ri = key(c, "R_i_Pa_s_m3");
  const double Kv = key(c, "orifice_scale") * key(c, "Cd") * key(c, "w_m") / sqrt(key(c, "rho_oil_kgm3"));
  const double x = key(c, "x_max_m") * 0.8;
  double lo = 0, hi = 1e4;
  for (int i = 0; i < 200; ++i) {
    const double w = 0.5 * (lo + hi);
    const double p = (B * w + Kq * w * w) / D;
    if (p < ps && Kv * x * sqrt(ps - p) > D * w + p / Ri)
      lo = w;
    else
      hi = w;
  }
  const double w_exp = 0.5 * (lo + hi), p_exp = (B * w_exp + Kq * w_exp * w_exp) / D;
  ht_world* w = bench(c);
  run(w, 30.0);
  const double om = sig(w, "fan_omega_rad_s"), p = sig(w, "p_load_fan_Pa");
  if (fabs(om - w_exp) > 1e-4 * w_exp) fail_msg("fan %.6g rad/s, torque balance %.6g", om, w_exp);
  assert_true(fabs(p - p_exp) < 1e-4 * p_exp);
  /* and it is slower than the linear law alone (the default K = 0) */
  ht_config* c0 = open_loop(8, 8);
  ht_world* w0 = bench(c0);
  run(w0, 30.0);
  assert_true(sig(w0, "fan_omega_rad_s") > om * 1.05);
  ht_world_free(&w);
  ht_world_free(&w0);
  ht_config_free(&c);
  ht_config_free(&c0);
}

/* The thermocouple lag on a node heated at a constant rate r = Q/C (no
 * other flows): T = T0 + r t and the sensor, starting at T0, lags it by
 * r tau (1 - exp(-t/tau)) -- the first-order step response in the rate. */
static void test_thermocouple_lag_ramp(void** st) {
  (void)st;
  const double C = 1e4, Q = 500.0, T0 = 300.0, r = Q / C;
  const double taus[] = {0.5, 1.0, 4.0};
  for (size_t k = 0; k < 3; ++k) {
    ht_world* w = ht_world_create();
    const ht_rotor_params rp = {.J_kgm2 = 1.0, .B_Nms_rad = 1.0};
    assert_non_null(ht_rotor_add(w, "idle", &rp)); /* a world needs a rotor; this one is at rest */
    ht_node* n = ht_node_add(w, "engine", C, T0);
    assert_non_null(n);
    assert_int_equal(ht_node_set_sensor_lag(w, n, taus[k]), HT_OK);
    assert_int_equal(ht_heat_input_add(w, n, Q), HT_OK);
    assert_int_equal(ht_world_bind_node(w, HT_ROLE_ENGINE, n), HT_OK);
    ht_run_options o;
    ht_run_options_default(&o);
    o.rtol = 1e-10; /* the lag is 1e-3 of T: integrate well below it */
    o.atol_scale = 1e-4;
    if (ht_world_init(w, &o) != HT_OK) fail_msg("init: %s", ht_world_errmsg(w));
    const double ts[] = {0.1, 0.5, 1.0, 2.0, 5.0, 10.0};
    for (size_t i = 0; i < 6; ++i) {
      run(w, ts[i]);
      const double lag = r * taus[k] * (1.0 - exp(-ts[i] / taus[k]));
      const double T = sig(w, "T_engine_K"), Ts = sig(w, "T_engine_sensed_K");
      assert_true(fabs(T - (T0 + r * ts[i])) < 1e-9);
      if (fabs((T - Ts) - lag) > 1e-4 * lag) fail_msg("tau %g t %g: lag %.9g, analytic %.9g", taus[k], ts[i], T - Ts, lag);
      ht_sensors s;
      assert_int_equal(ht_world_get_sensors(w, &s), HT_OK);
      assert_true(s.T_engine_K == Ts); /* what a controller or a bench reads */
    }
    ht_world_free(&w);
  }
}

/* Bad lags are refused with a message; a lag after init is refused. */
static void test_thermocouple_lag_refused(void** st) {
  (void)st;
  ht_world* w = ht_world_create();
  ht_node* n = ht_node_add(w, "engine", 1e4, 300.0);
  assert_int_equal(ht_node_set_sensor_lag(w, n, -1.0), HT_EINVAL);
  assert_non_null(strstr(ht_world_errmsg(w), "sensor lag"));
  assert_int_equal(ht_node_set_sensor_lag(w, n, NAN), HT_EINVAL);
  assert_int_equal(ht_node_set_sensor_lag(w, NULL, 1.0), HT_EINVAL);
  ht_world* other = ht_world_create();
  assert_int_equal(ht_node_set_sensor_lag(other, n, 1.0), HT_EINVAL);
  ht_world_free(&other);
  ht_world_free(&w);
}

/* In the bench, the controller sees the lagged engine temperature: with
 * tau = 1 s the PID's inputs are the sensed values, the plant's node is not
 * filtered, and the run differs from the unfiltered one by a small amount
 * (the filter's 1 s against the loop's ~100 s). */
static void test_thermocouple_lag_in_bench(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "tau_thermocouple_s", 1.0);
  ht_world* w = bench(c);
  run(w, 100.0); /* warm-up: the engine heats at about 0.1 K/s */
  ht_sensors s;
  assert_int_equal(ht_world_get_sensors(w, &s), HT_OK);
  const double T = sig(w, "T_engine_K"), Ts = sig(w, "T_engine_sensed_K");
  assert_true(s.T_engine_K == Ts);
  assert_true(s.T_radiator_K == sig(w, "T_radiator_sensed_K"));
  assert_true(T - Ts > 0.01 && T - Ts < 0.5); /* about rate * 1 s */
  ht_config* c0 = ht_config_create();
  ht_world* w0 = bench(c0);
  run(w0, 100.0);
  assert_true(fabs(sig(w0, "T_engine_K") - T) < 1e-3);
  double v;
  assert_int_not_equal(ht_world_get(w0, "T_engine_sensed_K", &v), HT_OK); /* no state, no signal by default */
  ht_world_free(&w);
  ht_world_free(&w0);
  ht_config_free(&c);
  ht_config_free(&c0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_ram_coupling_in_plant),
      cmocka_unit_test(test_quadratic_load_steady_speed),
      cmocka_unit_test(test_thermocouple_lag_ramp),
      cmocka_unit_test(test_thermocouple_lag_refused),
      cmocka_unit_test(test_thermocouple_lag_in_bench),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
