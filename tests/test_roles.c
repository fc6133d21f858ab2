/* test_roles.c -- the model's sensor and actuator vectors, addressed by ids.
 *
 * A model that is not the thesis bench: two identical fans on one radiator
 * (two rotors, two circuits, two air paths) and a pump, built with the C API
 * and run end to end (ht_world_run) by a law of its own that reads both
 * fans' speeds and writes both fans' commands through the vectors
 * (ht_controller_ops.step_vector), with ids found once by kind and
 * component.  What would fail if the I/O were wired wrong:
 *   - each fan turns at the speed of a one-fan world with the same circuit
 *     at its command (the rotors do not feel the air: the fan that turns is
 *     the one commanded), and the law read each fan's own speed;
 *   - swapping the two commands swaps the two speeds; equal commands give
 *     equal speeds;
 *   - the radiator's heat to air is eq. (2.36) with constant effectiveness
 *     summed over the two paths, each at its own fan's speed;
 *   - the energy of the whole plant balances: E_in = E_air + E_out + E_stored;
 *   - a checkpoint (ht_world_copy) of such a world goes on bit for bit alike.
 * External control writes the same vector (ht_world_write_actuators).  And
 * the thesis bench's ht_sensors / ht_actuators are the binding of the
 * same vectors through the roles: each field is its role's channel and the
 * signal of its name.
 *
 * Parameters: the thesis bench's set (the scenario keys' defaults), servo
 * valves without lag, 12 kW into the engine, constant-eps air side (method 0),
 * no ram air; CVODE at the default rtol = 1e-6, samples every 10 ms.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>
#include <cmocka.h>

#include "ht_test.h"
#include "hydrotherm/hydrotherm.h"
#include "rig.h"
#include "two_fans.h"
#include "world_internal.h"

/* The law's speed readings agree with a one-fan world's, and the swapped
 * run's, to the integrator's tolerance (rtol 1e-6) on a rotor at rest in
 * its steady speed. */
#define RTOL_RUN 1e-6

static void run(fans_rig* r, double T) {
  if (ht_world_init(r->w, NULL) != HT_OK) fail_msg("%s", ht_world_errmsg(r->w));
  if (ht_world_run(r->w, T, NULL, NULL) != HT_OK) fail_msg("%s", ht_world_errmsg(r->w));
}

static int rel_close(double a, double b, double rtol) { return fabs(a - b) <= rtol * fmax(fabs(a), fabs(b)); }

/* The fans' channels: a speed sensor per rotor, a command and two coils per
 * circuit, named after their components; ids fixed when the component is
 * added, the same after ht_world_init. */
static void test_channels(void** st) {
  (void)st;
  fans_rig r;
  build(&r, 2, 8.0, 3.0);
  ht_world* w = r.w;
  /* ambient; per fan: speed + 4 circuit sensors; pump: 5; nodes: 2; coolant: 1 */
  assert_int_equal(ht_world_sensor_count(w), 1 + 5 + 5 + 5 + 2 + 1);
  /* per circuit: command and two coils; the heater */
  assert_int_equal(ht_world_actuator_count(w), 3 * 3 + 1);
  ht_channel_info in;
  assert_int_equal(ht_world_sensor_info(w, r.law.s_fan[1], &in), HT_OK);
  assert_string_equal(in.name, "fanB_rpm");
  assert_string_equal(in.unit, "rpm");
  assert_int_equal(in.kind, HT_SENSOR_SPEED);
  assert_int_equal(in.component, ht_rotor_id(r.fan[1]));
  assert_int_equal(in.signal, -1); /* signals come with ht_world_init */
  assert_int_equal(ht_world_sensor_index(w, "fanB_rpm"), r.law.s_fan[1]);
  assert_int_equal(ht_world_actuator_index(w, "u_cB_V"), r.law.a_fan[1]);
  assert_int_equal(ht_world_actuator_info(w, r.law.a_fan[1], &in), HT_OK);
  assert_true(in.lo == 0.0 && in.hi == 10.0);
  /* roles: the first fan is the thesis's fan */
  assert_int_equal(ht_world_sensor_role(w, HT_SENSOR_SPEED, HT_ROLE_FAN), r.law.s_fan[0]);
  assert_int_equal(ht_world_actuator_role(w, HT_ACTUATOR_COMMAND, HT_ROLE_FAN), r.law.a_fan[0]);
  assert_int_equal(ht_world_sensor_role(w, HT_SENSOR_SPEED, HT_ROLE_ENGINE), -1); /* a node has no speed */
  assert_int_equal(ht_world_sensor_role(w, HT_SENSOR_AMBIENT, HT_ROLE_FAN), ht_world_sensor_index(w, "T_amb_K"));
  assert_int_equal(ht_world_sensor_find(w, HT_SENSOR_SPEED, 99), -1);
  assert_int_equal(ht_world_sensor_info(w, ht_world_sensor_count(w), &in), HT_EINVAL);
  const int ny = ht_world_sensor_count(w);
  run(&r, 0.1);
  assert_int_equal(ht_world_sensor_count(w), ny);
  assert_int_equal(ht_world_sensor_index(w, "fanB_rpm"), r.law.s_fan[1]);
  assert_int_equal(ht_world_sensor_info(w, r.law.s_fan[1], &in), HT_OK);
  assert_int_equal(in.signal, ht_world_signal_index(w, "fanB_rpm"));
  /* the model is read-only now */
  assert_null(ht_rotor_add(w, "fanC", &(ht_rotor_params){.J_kgm2 = 1e-3}));
  assert_int_equal(ht_world_sensor_count(w), ny);
  /* vectors of the wrong size are refused */
  double y[64];
  assert_int_equal(ht_world_read_sensors(w, y, ny - 1), HT_EINVAL);
  assert_int_equal(ht_world_read_sensors(w, y, ny), HT_OK);
  /* a law on the vectors is not an external world */
  assert_int_equal(ht_world_write_actuators(w, y, ht_world_actuator_count(w)), HT_ESTATE);
  ht_world_free(&r.w);
}

/* Fan A at 8 V, fan B at 3 V: each turns at the steady speed of a one-fan
 * world at its command, the law read each one's own speed, the plant holds
 * each one's command; swapped commands swap the speeds. */
static void test_two_fans(void** st) {
  (void)st;
  const double T = 20.0;
  fans_rig one8, one3, two, swapped;
  build(&one8, 1, 8.0, 0.0);
  build(&one3, 1, 3.0, 0.0);
  build(&two, 2, 8.0, 3.0);
  build(&swapped, 2, 3.0, 8.0);
  run(&one8, T);
  run(&one3, T);
  run(&two, T);
  run(&swapped, T);
  const double w8 = sig(one8.w, "fanA_rpm"), w3 = sig(one3.w, "fanA_rpm");
  const double a = sig(two.w, "fanA_rpm"), b = sig(two.w, "fanB_rpm");
  printf("one fan: 8 V %.9g rpm, 3 V %.9g rpm; two fans (8 V, 3 V): %.9g, %.9g; swapped: %.9g, %.9g\n", w8, w3, a, b,
         sig(swapped.w, "fanA_rpm"), sig(swapped.w, "fanB_rpm"));
  assert_true(w8 > 1.5 * w3 && w3 > 100.0); /* the commands make different speeds */
  /* the law read each fan's own speed (the last sample is at T) */
  assert_true(two.seen_rpm[0] == a && two.seen_rpm[1] == b);
  assert_true(ht_world_sensor(two.w, two.law.s_fan[0]) == a);
  /* each fan at its command's one-fan speed */
  assert_true(rel_close(a, w8, RTOL_RUN));
  assert_true(rel_close(b, w3, RTOL_RUN));
  /* the held commands, by id and as the signals show them */
  double u[16];
  const int nu = ht_world_actuator_count(two.w);
  assert_int_equal(ht_world_read_actuators(two.w, u, nu), HT_OK);
  assert_true(u[two.law.a_fan[0]] == 8.0 && u[two.law.a_fan[1]] == 3.0);
  assert_true(sig(two.w, "u_cA_V") == 8.0 && sig(two.w, "u_cB_V") == 3.0);
  /* swapped commands swap the speeds */
  assert_true(rel_close(sig(swapped.w, "fanA_rpm"), b, RTOL_RUN));
  assert_true(rel_close(sig(swapped.w, "fanB_rpm"), a, RTOL_RUN));
  /* the thesis binding sees the fan bound to HT_ROLE_FAN: fan A */
  ht_sensors s;
  assert_int_equal(ht_world_get_sensors(two.w, &s), HT_OK);
  assert_true(s.fan_rpm == a && s.pump_rpm == sig(two.w, "pump_rpm"));
  /* a checkpoint of the world under the law on the vectors goes on bit for bit alike */
  ht_world* cp = ht_world_create_like(two.w);
  assert_non_null(cp);
  assert_int_equal(ht_world_copy(cp, two.w), HT_OK);
  assert_int_equal(ht_world_run(two.w, T + 1.0, NULL, NULL), HT_OK);
  assert_int_equal(ht_world_run(cp, T + 1.0, NULL, NULL), HT_OK);
  char what[128];
  if (ht_world_data_diff_(two.w, cp, what, sizeof what)) fail_msg("the copy differs: %s", what);
  ht_world_free(&cp);
  ht_world_free(&one8.w);
  ht_world_free(&one3.w);
  ht_world_free(&two.w);
  ht_world_free(&swapped.w);
}

/* Two identical fans at equal commands turn alike; the radiator's heat to
 * air is eq. (2.36), eps c_a rho A k_v (w_A + w_B) (T_r - T_amb), from the
 * sensor vector; the plant's energy balances. */
static void test_symmetry_and_heat(void** st) {
  (void)st;
  fans_rig r;
  build(&r, 2, 6.0, 6.0);
  run(&r, 60.0);
  ht_world* w = r.w;
  const int ny = ht_world_sensor_count(w);
  double y[64];
  assert_true(ny <= 64);
  assert_int_equal(ht_world_read_sensors(w, y, ny), HT_OK);
  const double a = y[r.law.s_fan[0]], b = y[r.law.s_fan[1]];
  printf("equal commands: %.17g, %.17g rpm (relative difference %.3g)\n", a, b, fabs(a - b) / a);
  assert_true(a > 100.0);
  assert_true(rel_close(a, b, 1e-9));
  const double Tr = y[ht_world_sensor_role(w, HT_SENSOR_TEMPERATURE, HT_ROLE_RADIATOR)];
  const double Ta = y[ht_world_sensor_role(w, HT_SENSOR_AMBIENT, HT_ROLE_FAN)];
  const ht_air_params* p = &r.air;
  const double Q = p->eps * p->c_JkgK * p->rho_kgm3 * p->A_front_m2 * p->k_v_m_per_rad * (a + b) / RPM * (Tr - Ta);
  printf("Q_air %.9g W, from the sensors %.9g W\n", sig(w, "Q_air_W"), Q);
  assert_true(Tr > Ta + 1.0);
  assert_true(rel_close(sig(w, "Q_air_W"), Q, 1e-12));
  ht_metrics m;
  assert_int_equal(ht_world_get_metrics(w, &m), HT_OK);
  assert_true(m.E_air_J > 0.1 * m.E_in_J);
  /* the energy integrals and the temperatures are states of one integration
   * at rtol 1e-6: the balance holds to 0.1 % of what is stored (test_plant's) */
  assert_true(fabs(m.E_in_J - m.E_air_J - m.E_out_J - m.E_stored_J) < 1e-3 * fabs(m.E_stored_J));
  ht_world_free(&r.w);
}

/* External control by vector: fan B, which no thesis field reaches, follows
 * ht_world_write_actuators; the held ht_actuators' bound fields follow the
 * vector; a copy replays the writes and goes on bit for bit alike. */
static void test_external_vector(void** st) {
  (void)st;
  ht_world* w = ht_world_create();
  /* two fans, fan A bound to the thesis's fan role, an external controller */
  const ht_rotor_params fan = {.J_kgm2 = 1.13e-4, .B_Nms_rad = 0.0531};
  ht_config* k = ht_config_create();
  const ht_circuit_params cf = circuit(k, key(k, "p_supply_fan_Pa"), key(k, "D_fan_m3_rad"), key(k, "V_t_fan_m3"));
  ht_rotor* fa = ht_rotor_add(w, "fanA", &fan);
  ht_circuit* ca = ht_circuit_add(w, "cA", fa, &cf);
  ht_rotor* fb = ht_rotor_add(w, "fanB", &fan);
  ht_circuit* cb = ht_circuit_add(w, "cB", fb, &cf);
  assert_true(fa && ca && fb && cb);
  assert_int_equal(ht_world_bind_rotor(w, HT_ROLE_FAN, fa), HT_OK);
  assert_int_equal(ht_world_bind_circuit(w, HT_ROLE_FAN, ca), HT_OK);
  ht_controller_params p;
  ht_bench_controller_params(k, &p);
  p.mode = HT_CONTROL_EXTERNAL;
  assert_int_equal(ht_controller_add(w, &p, NULL), HT_OK);
  const int na = ht_world_actuator_count(w);
  const int uA = ht_world_actuator_find(w, HT_ACTUATOR_COMMAND, ht_circuit_id(ca));
  const int uB = ht_world_actuator_find(w, HT_ACTUATOR_COMMAND, ht_circuit_id(cb));
  double u[8] = {0};
  assert_true(na <= 8);
  u[uB] = 7.0;
  assert_int_equal(ht_world_write_actuators(w, u, na), HT_OK); /* before init: the commands at t = 0 */
  if (ht_world_init(w, NULL) != HT_OK) fail_msg("%s", ht_world_errmsg(w));
  assert_int_equal(ht_world_run(w, 5.0, NULL, NULL), HT_OK);
  assert_true(sig(w, "fanB_rpm") > 100.0);
  assert_true(fabs(sig(w, "fanA_rpm")) < 1e-6);
  /* fan A through the vector, then through the thesis struct: both held */
  u[uA] = 12.0; /* held at its full command */
  assert_int_equal(ht_world_write_actuators(w, u, na), HT_OK);
  double held[8];
  assert_int_equal(ht_world_read_actuators(w, held, na), HT_OK);
  assert_true(held[uA] == 10.0 && held[uB] == 7.0);
  assert_int_equal(ht_world_run(w, 10.0, NULL, NULL), HT_OK);
  assert_true(sig(w, "u_cA_V") == 10.0 && sig(w, "u_cB_V") == 7.0);
  assert_true(sig(w, "fanA_rpm") > sig(w, "fanB_rpm"));
  const ht_actuators a = {.u_fan_V = 2.0};
  assert_int_equal(ht_world_set_actuators(w, &a), HT_OK);
  assert_int_equal(ht_world_run(w, 12.0, NULL, NULL), HT_OK);
  assert_int_equal(ht_world_read_actuators(w, held, na), HT_OK);
  assert_true(held[uA] == 2.0 && held[uB] == 7.0); /* the struct reaches fan A only */
  /* a copy replays both kinds of writes */
  ht_world* cp = ht_world_create_like(w);
  assert_non_null(cp);
  assert_int_equal(ht_world_copy(cp, w), HT_OK);
  assert_int_equal(ht_world_run(w, 14.0, NULL, NULL), HT_OK);
  assert_int_equal(ht_world_run(cp, 14.0, NULL, NULL), HT_OK);
  char what[128];
  assert_int_equal(ht_world_data_diff_(w, cp, what, sizeof what), 0);
  ht_world_free(&cp);
  ht_world_free(&w);
  ht_config_free(&k);
}

/* The thesis bench: every field of ht_sensors is its role's channel of the
 * sensor vector and the signal of the same quantity; the commands its PID
 * held are its role's channels of the actuator vector. */
static void test_thesis_binding(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "T_engine0_K", 324.0); /* above T_ref: the PID drives the fan */
  set(c, "T_radiator0_K", 320.0);
  set(c, "K_f_pump", 0.3); /* the PID commands the fan and the pump apart */
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  assert_int_equal(ht_world_run(w, 30.0, NULL, NULL), HT_OK);
  ht_sensors s;
  assert_int_equal(ht_world_get_sensors(w, &s), HT_OK);
  const int ny = ht_world_sensor_count(w), nu = ht_world_actuator_count(w);
  double y[64], u[64];
  assert_true(ny <= 64 && nu <= 64);
  assert_int_equal(ht_world_read_sensors(w, y, ny), HT_OK);
  assert_int_equal(ht_world_read_actuators(w, u, nu), HT_OK);
  /* the checks tell the fields apart */
  assert_true(s.fan_rpm > 100.0 && s.pump_rpm > 100.0 && s.fan_rpm != s.pump_rpm);
  assert_true(s.T_engine_K != s.T_radiator_K);
  assert_true(s.p_fan_supply_Pa != s.p_fan_return_Pa && s.p_pump_supply_Pa != s.p_pump_return_Pa);
  assert_true(s.p_fan_supply_Pa != s.p_pump_supply_Pa && s.coolant_kgs > 0);
  struct {
    double v;
    ht_sensor_kind kind;
    ht_role role;
    const char* signal;
  } f[] = {
      {s.T_engine_K, HT_SENSOR_TEMPERATURE, HT_ROLE_ENGINE, "T_engine_K"},
      {s.T_radiator_K, HT_SENSOR_TEMPERATURE, HT_ROLE_RADIATOR, "T_radiator_K"},
      {s.T_ambient_K, HT_SENSOR_AMBIENT, HT_ROLE_FAN, "T_amb_K"},
      {s.fan_rpm, HT_SENSOR_SPEED, HT_ROLE_FAN, "fan_rpm"},
      {s.pump_rpm, HT_SENSOR_SPEED, HT_ROLE_PUMP, "pump_rpm"},
      {s.coolant_kgs, HT_SENSOR_COOLANT_FLOW, HT_ROLE_PUMP, "m_coolant_kgs"},
      {s.p_fan_supply_Pa, HT_SENSOR_PRESSURE_SUPPLY, HT_ROLE_FAN, "p_fan_supply_port_Pa"},
      {s.p_fan_return_Pa, HT_SENSOR_PRESSURE_RETURN, HT_ROLE_FAN, "p_fan_return_port_Pa"},
      {s.p_pump_supply_Pa, HT_SENSOR_PRESSURE_SUPPLY, HT_ROLE_PUMP, "p_pump_supply_port_Pa"},
      {s.p_pump_return_Pa, HT_SENSOR_PRESSURE_RETURN, HT_ROLE_PUMP, "p_pump_return_port_Pa"},
  };
  for (size_t i = 0; i < sizeof f / sizeof f[0]; ++i) {
    const int id = ht_world_sensor_role(w, f[i].kind, f[i].role);
    ht_channel_info in;
    assert_int_equal(ht_world_sensor_info(w, id, &in), HT_OK);
    if (f[i].v != y[id] || f[i].v != sig(w, f[i].signal) || in.signal != ht_world_signal_index(w, f[i].signal))
      fail_msg("%s: the struct has %.17g, sensor %d (%s) %.17g", f[i].signal, f[i].v, id, in.name, y[id]);
  }
  /* the PID's commands: the struct the law holds is the binding of the held inputs */
  assert_true(sig(w, "u_fan_V") == u[ht_world_actuator_role(w, HT_ACTUATOR_COMMAND, HT_ROLE_FAN)]);
  assert_true(sig(w, "u_pump_V") == u[ht_world_actuator_role(w, HT_ACTUATOR_COMMAND, HT_ROLE_PUMP)]);
  printf("PID at 30 s: u_fan %.6g V, u_pump %.6g V, fan %.6g rpm, pump %.6g rpm\n", sig(w, "u_fan_V"),
         sig(w, "u_pump_V"), s.fan_rpm, s.pump_rpm);
  /* the PID's fan command is K_f_fan = 0.4 times its output, the pump's K_f_pump
   * = 0.3 times it (eq. 2.37, inside the floors and the ceiling): the struct's
   * u_fan_V reached the fan's circuit, u_pump_V the pump's */
  const double uf = u[ht_world_actuator_role(w, HT_ACTUATOR_COMMAND, HT_ROLE_FAN)];
  const double up = u[ht_world_actuator_role(w, HT_ACTUATOR_COMMAND, HT_ROLE_PUMP)];
  assert_true(uf > 1.0 && uf < 9.0);
  assert_true(fabs(0.3 * uf - 0.4 * up) <= 1e-12 * uf);
  assert_true(sig(w, "Q_in_W") == u[ht_world_actuator_role(w, HT_ACTUATOR_HEATER, HT_ROLE_ENGINE)]);
  ht_world_free(&w);
  ht_config_free(&c);
}

/* With thermocouple lag the engine's temperature sensor reads the lagged
 * state (the struct's T_engine_K and the signal T_engine_sensed_K), while
 * its channel's signal is the node's own temperature. */
static void test_lagged_sensor(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "tau_thermocouple_s", 5.0);
  set(c, "Q_in_W", 20000.0); /* the engine warms: the lag shows */
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  assert_int_equal(ht_world_run(w, 20.0, NULL, NULL), HT_OK);
  const int id = ht_world_sensor_role(w, HT_SENSOR_TEMPERATURE, HT_ROLE_ENGINE);
  ht_sensors s;
  assert_int_equal(ht_world_get_sensors(w, &s), HT_OK);
  assert_true(sig(w, "T_engine_K") > sig(w, "T_engine_sensed_K")); /* the sensor trails the node */
  assert_true(ht_world_sensor(w, id) == sig(w, "T_engine_sensed_K"));
  assert_true(s.T_engine_K == sig(w, "T_engine_sensed_K"));
  assert_int_equal(ht_world_sensor_signal(w, id), ht_world_signal_index(w, "T_engine_K"));
  ht_world_free(&w);
  ht_config_free(&c);
}

/* A law on the vectors reads the simulated plant: a bench backend as the
 * controller's I/O is refused at init, as is a law with neither step. */
static int io_read(void* c, double t, ht_sensors* s) {
  (void)c;
  (void)t;
  (void)s;
  return 0;
}
static void test_vector_law_refusals(void** st) {
  (void)st;
  static const ht_controller_ops none = {.name = "none", .state_size = fl_size};
  static const ht_controller_ops on_vectors = {.name = "on vectors", .state_size = fl_size, .step_vector = fl_step,
                                               .period_s = fl_period};
  fans_rig r;
  build(&r, 1, 1.0, 0.0);
  const ht_controller bad = {&r.law, &none};
  assert_int_equal(ht_world_set_controller(r.w, &bad), HT_EINVAL);
  ht_world_free(&r.w);
  /* the same law with a bench backend as the I/O */
  ht_config* k = ht_config_create();
  ht_world* w = ht_world_create();
  const ht_rotor_params fan = {.J_kgm2 = 1.13e-4, .B_Nms_rad = 0.0531};
  assert_non_null(ht_rotor_add(w, "fanA", &fan));
  static const ht_io_ops io_ops = {.read_sensors = io_read};
  const ht_io io = {NULL, &io_ops};
  ht_controller_params p;
  ht_bench_controller_params(k, &p);
  assert_int_equal(ht_controller_add(w, &p, &io), HT_OK);
  fans_law l = {.ny = ht_world_sensor_count(w), .s_fan = {-1, -1}, .a_pump = -1};
  const ht_controller law = {&l, &on_vectors};
  assert_int_equal(ht_world_set_controller(w, &law), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_EINVAL);
  assert_non_null(strstr(ht_world_errmsg(w), "sensor vector"));
  ht_world_free(&w);
  ht_config_free(&k);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_channels),
      cmocka_unit_test(test_two_fans),
      cmocka_unit_test(test_symmetry_and_heat),
      cmocka_unit_test(test_external_vector),
      cmocka_unit_test(test_thesis_binding),
      cmocka_unit_test(test_lagged_sensor),
      cmocka_unit_test(test_vector_law_refusals),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
