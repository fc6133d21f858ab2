/* two_fans.h -- the fan models of the tests (include after <cmocka.h>
 * and ht_test.h): identical fans on one radiator (a rotor, a circuit and an
 * air path each; two in the two-fan model, up to FANS_MAX) and a pump, built
 * with the C API, and a law of its own on the model's vectors
 * (ht_controller_ops.step_vector) that holds fixed commands on the fans, the
 * pump and the heater (or leaves the heater as it finds it), written by id,
 * and records what it reads.  tests/test_roles.c runs it in a world,
 * tests/test_bench_roles.c over Modbus against the same model served by the
 * virtual bench.
 *
 * Parameters: the thesis bench's set (the scenario keys' defaults), servo
 * valves without lag, 12 kW into the engine, constant-eps air side (method
 * 0), no ram air. */
#ifndef HT_TWO_FANS_H
#define HT_TWO_FANS_H

#include <math.h>
#include <string.h>

#include "hydrotherm/hydrotherm.h"

static ht_circuit_params circuit(const ht_config* c, double p_supply, double D, double V_t) {
  ht_circuit_params p = {0};
  p.p_supply_Pa = p_supply;
  p.x_max_m = key(c, "x_max_m");
  p.u_max_V = key(c, "u_full_V");
  p.Cd = key(c, "Cd");
  p.w_m = key(c, "w_m");
  p.rho_kgm3 = key(c, "rho_oil_kgm3");
  p.orifice_scale = key(c, "orifice_scale");
  p.dp_lam_Pa = key(c, "dp_lam_Pa");
  p.D_m3_rad = D;
  p.R_i_Pa_s_m3 = key(c, "R_i_Pa_s_m3");
  p.V_t_m3 = V_t;
  p.beta_Pa = key(c, "beta_Pa");
  p.p_min_Pa = key(c, "p_min_Pa");
  p.R_cav_Pa_s_m3 = key(c, "R_cav_Pa_s_m3");
  p.valve_type = HT_VALVE_SERVO;
  return p;
}

#define FANS_MAX 6

/* The law: fixed commands on the fans, the pump and the heater, written by
 * id; each fan's speed as the law read it at its last sample. */
typedef struct fans_law {
  int ny, nu;                 /* the vectors' sizes the law was set up for    */
  int nfans;
  int s_fan[FANS_MAX], a_fan[FANS_MAX]; /* each fan's speed sensor and command (-1: none) */
  int a_pump, a_heater;
  double u_fan_V[FANS_MAX], u_pump_V;
  double Q_W;                 /* the heater's command; NaN: left as held      */
  double* seen_rpm;           /* [nfans]: what the law read                   */
  int s_engine;               /* the engine's temperature sensor              */
  double* trace;              /* NULL, or 3 doubles a sample: what the law read of
                                 fan A's and fan B's speeds and T_engine       */
  int n_trace, cap_trace;
} fans_law;

static int fl_size(const void* c) {
  (void)c;
  return 0;
}
static int fl_step(const void* content, double* x, double t, const double* y, int ny, double* u, int nu) {
  fans_law* l = (fans_law*)content; /* the trace is the test's, not the law's parameters */
  (void)x;
  (void)t;
  if (ny != l->ny || nu != l->nu) return -1;
  for (int i = 0; i < l->nfans; ++i)
    if (l->s_fan[i] >= 0) {
      l->seen_rpm[i] = y[l->s_fan[i]];
      u[l->a_fan[i]] = l->u_fan_V[i];
    }
  u[l->a_pump] = l->u_pump_V;
  if (!isnan(l->Q_W)) u[l->a_heater] = l->Q_W;
  if (l->trace && l->n_trace < l->cap_trace) {
    double* r = l->trace + 3 * l->n_trace++;
    r[0] = l->nfans > 0 && l->s_fan[0] >= 0 ? y[l->s_fan[0]] : NAN;
    r[1] = l->nfans > 1 && l->s_fan[1] >= 0 ? y[l->s_fan[1]] : NAN;
    r[2] = y[l->s_engine];
  }
  return 0;
}
static double fl_period(const void* c) {
  (void)c;
  return 0.01; /* FANS_PERIOD_S */
}
static const ht_controller_ops k_fans_ops = {
    .name = "two fans", .state_size = fl_size, .step_vector = fl_step, .period_s = fl_period};

typedef struct fans_rig {
  ht_world* w;
  ht_rotor* fan[FANS_MAX];
  ht_circuit* kf[FANS_MAX];
  ht_node *ne, *nr;
  ht_air_params air;
  fans_law law;
  ht_controller ctl;
  double seen_rpm[FANS_MAX];
} fans_rig;

/* What to build: nfans fans (1..FANS_MAX) and their commands, the heat input's
 * own power (the heater's command at t = 0), the law's heater command (NaN:
 * the law leaves it as held), external control (below). */
typedef struct fans_spec {
  int nfans;
  double u_fan_V[FANS_MAX];
  double Q0_W, Q_W;
  int external;
} fans_spec;

/* Builds the fans on the radiator, the pump and the two nodes; binds the
 * thesis roles (the first fan is HT_ROLE_FAN); sets up the law with its ids
 * found by kind and component; with external, the world's controller is
 * external (a served plant: its commands come from outside, every
 * FANS_PERIOD_S) and the law is not set, otherwise the world runs it. */
#define FANS_PERIOD_S 0.01
static void build_spec(fans_rig* r, const fans_spec* sp) {
  memset(r, 0, sizeof *r);
  const int nfans = sp->nfans;
  assert_true(nfans >= 1 && nfans <= FANS_MAX);
  ht_config* c = ht_config_create();
  ht_world* w = ht_world_create();
  r->w = w;
  const ht_rotor_params fan = {.J_kgm2 = key(c, "J_fan_kgm2"), .B_Nms_rad = key(c, "B_fan_Nms_rad")};
  const ht_rotor_params pump = {.J_kgm2 = key(c, "J_pump_kgm2"), .B_Nms_rad = key(c, "B_pump_Nms_rad")};
  const ht_circuit_params cf = circuit(c, key(c, "p_supply_fan_Pa"), key(c, "D_fan_m3_rad"), key(c, "V_t_fan_m3"));
  const ht_circuit_params cp = circuit(c, key(c, "p_supply_pump_Pa"), key(c, "D_pump_m3_rad"), key(c, "V_t_pump_m3"));
  static const char* const rn[FANS_MAX] = {"fanA", "fanB", "fanC", "fanD", "fanE", "fanF"};
  static const char* const cn[FANS_MAX] = {"cA", "cB", "cC", "cD", "cE", "cF"};
  for (int i = 0; i < nfans; ++i) {
    r->fan[i] = ht_rotor_add(w, rn[i], &fan);
    assert_non_null(r->fan[i]);
    r->kf[i] = ht_circuit_add(w, cn[i], r->fan[i], &cf);
    assert_non_null(r->kf[i]);
  }
  ht_rotor* rp = ht_rotor_add(w, "pump", &pump);
  ht_circuit* kp = ht_circuit_add(w, "pump", rp, &cp);
  r->ne = ht_node_add(w, "engine", key(c, "C_engine_JK"), key(c, "T_engine0_K"));
  r->nr = ht_node_add(w, "radiator", key(c, "C_radiator_JK"), key(c, "T_radiator0_K"));
  assert_true(rp && kp && r->ne && r->nr);
  const ht_coolant_params cool = {.c_JkgK = key(c, "c_coolant_JkgK"), .gpm_per_rpm = key(c, "gpm_per_rpm"),
                                  .gpm_offset = key(c, "gpm_offset"), .rho_kgm3 = key(c, "rho_coolant_kgm3")};
  assert_int_equal(ht_coolant_loop_add(w, r->ne, r->nr, rp, &cool), HT_OK);
  r->air = (ht_air_params){.eps = key(c, "eps"), .c_JkgK = key(c, "c_air_JkgK"), .rho_kgm3 = key(c, "rho_air_kgm3"),
                           .A_front_m2 = key(c, "A_front_m2"), .k_v_m_per_rad = key(c, "k_v_m_per_rad"), .method = 0};
  for (int i = 0; i < nfans; ++i) assert_int_equal(ht_radiator_air_add(w, r->nr, r->fan[i], &r->air), HT_OK);
  assert_int_equal(ht_heat_input_add(w, r->ne, sp->Q0_W), HT_OK);
  assert_int_equal(ht_heat_loss_add(w, r->nr, key(c, "Q_out_W")), HT_OK);
  assert_int_equal(ht_world_bind_rotor(w, HT_ROLE_FAN, r->fan[0]), HT_OK);
  assert_int_equal(ht_world_bind_circuit(w, HT_ROLE_FAN, r->kf[0]), HT_OK);
  assert_int_equal(ht_world_bind_rotor(w, HT_ROLE_PUMP, rp), HT_OK);
  assert_int_equal(ht_world_bind_circuit(w, HT_ROLE_PUMP, kp), HT_OK);
  assert_int_equal(ht_world_bind_node(w, HT_ROLE_ENGINE, r->ne), HT_OK);
  assert_int_equal(ht_world_bind_node(w, HT_ROLE_RADIATOR, r->nr), HT_OK);
  /* the ids, once, by kind and component */
  fans_law* l = &r->law;
  l->ny = ht_world_sensor_count(w);
  l->nu = ht_world_actuator_count(w);
  l->nfans = nfans;
  for (int i = 0; i < FANS_MAX; ++i) {
    l->s_fan[i] = i < nfans ? ht_world_sensor_find(w, HT_SENSOR_SPEED, ht_rotor_id(r->fan[i])) : -1;
    l->a_fan[i] = i < nfans ? ht_world_actuator_find(w, HT_ACTUATOR_COMMAND, ht_circuit_id(r->kf[i])) : -1;
    if (i < nfans) assert_true(l->s_fan[i] >= 0 && l->a_fan[i] >= 0);
  }
  l->a_pump = ht_world_actuator_find(w, HT_ACTUATOR_COMMAND, ht_circuit_id(kp));
  l->a_heater = ht_world_actuator_find(w, HT_ACTUATOR_HEATER, ht_node_id(r->ne));
  assert_true(l->a_pump >= 0 && l->a_heater >= 0);
  memcpy(l->u_fan_V, sp->u_fan_V, sizeof l->u_fan_V);
  l->u_pump_V = 8.0;
  l->Q_W = sp->Q_W;
  l->s_engine = ht_world_sensor_role(w, HT_SENSOR_TEMPERATURE, HT_ROLE_ENGINE);
  assert_true(l->s_engine >= 0);
  l->seen_rpm = r->seen_rpm;
  r->ctl = (ht_controller){l, &k_fans_ops};
  if (sp->external) {
    ht_controller_params p;
    ht_bench_controller_params(c, &p);
    p.mode = HT_CONTROL_EXTERNAL;
    p.period_s = FANS_PERIOD_S;
    assert_int_equal(ht_controller_add(w, &p, NULL), HT_OK);
  } else {
    assert_int_equal(ht_world_set_controller(w, &r->ctl), HT_OK);
  }
  ht_config_free(&c);
}

/* One or two fans at uA and uB, 12 kW commanded into a heat input of 0 W. */
static void build_as(fans_rig* r, int nfans, double uA, double uB, int external) {
  const fans_spec sp = {.nfans = nfans, .u_fan_V = {uA, uB}, .Q0_W = 0.0, .Q_W = 12000.0, .external = external};
  build_spec(r, &sp);
}

static void build(fans_rig* r, int nfans, double uA, double uB) { build_as(r, nfans, uA, uB, 0); }


#endif
