/* test_thermal.c -- flow maps and the two-node thermal model of th_thermal.h
 * against Frick (2007): Figure C.13 (air speed 0.2 m/s per rev/s of the fan),
 * Appendix E.2 (coolant 0.01124 gpm/rpm - 1.67494 gpm, clipped at zero) and
 * eqs. (2.35)-(2.36), integrated here by RK4 at constant flows and compared
 * with the closed-form steady state
 *   T_r = T_amb + (Q_in - Q_out) / (eps m_a c_a),  T_e = T_r + Q_in / (m_c c_c),
 * and with the energy balance C_e dT_e + C_r dT_r = (Q_in - Q_out - Q_air) dt.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include "hydrotherm/hydrotherm.h"
#include "th_thermal.h"

#define PI 3.14159265358979323846
#define GAL_M3 3.785411784e-3   /* US gallon (exact)      */
#define FT_M 0.3048             /* foot (exact)           */
#define LBM_KG 0.45359237       /* pound mass (exact)     */

static double cfg(const ht_config* c, const char* key) {
  double v = NAN;
  assert_int_equal(ht_config_get(c, key, &v), HT_OK);
  return v;
}

static double rel(double a, double b) { return fabs(a - b) / fabs(b); }

static double rad_s(double rpm) { return rpm * 2.0 * PI / 60.0; }

static th_air_params air_from(const ht_config* c) {
  th_air_params a = {.k_v_m_per_rad = cfg(c, "k_v_m_per_rad"),
                     .rho_air_kgm3 = cfg(c, "rho_air_kgm3"),
                     .A_front_m2 = cfg(c, "A_front_m2")};
  return a;
}

/* The effective ram-air coupling (k_ram = 1 - ram_loss): the face velocity is
 * k_v w + k_ram v_ram, so the constant-eps radiator's conductance at a known
 * face velocity is eps rho A (k_v w + k_ram v_ram) c_a; ram_loss = 0 is the
 * one-for-one law exactly (same bits as v + v_ram). */
static void test_ram_coupling(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  th_air_params a = air_from(c);
  assert_true(a.ram_loss == 0.0);
  const double w = 2.0 * PI * 10.0; /* 600 rpm: 2 m/s from the fan */
  const double v_ram = 35.0 / 3.6;
  assert_true(th_air_speed(&a, w, v_ram) == a.k_v_m_per_rad * w + v_ram);
  const double ks[] = {0.0, 0.1, 0.25, 0.5, 1.0};
  const double eps = cfg(c, "eps"), ca = cfg(c, "c_air_JkgK");
  for (size_t i = 0; i < 5; ++i) {
    a.ram_loss = 1.0 - ks[i];
    const double v = 2.0 + ks[i] * v_ram; /* 0.2 m/s per rev/s times 10 rev/s */
    assert_true(rel(th_air_speed(&a, w, v_ram), v) < 1e-12);
    const double UA = eps * th_air_mass_flow(&a, w, v_ram) * ca;
    const double UA_expected = eps * cfg(c, "rho_air_kgm3") * 4.1 * FT_M * FT_M * v * ca;
    assert_true(rel(UA, UA_expected) < 1e-12);
    assert_true(rel(th_air_heat(eps, th_air_mass_flow(&a, w, v_ram), ca, 320.0, 302.0), 18.0 * UA_expected) < 1e-12);
    /* with the fan stopped ram air alone blows k_ram v_ram */
    assert_true(fabs(th_air_speed(&a, 0.0, v_ram) - ks[i] * v_ram) < 1e-12);
  }
  /* the scenario key is k_ram, default 1 (the M-file's one-for-one law) */
  assert_true(cfg(c, "k_ram") == 1.0);
  ht_config_free(&c);
}

static th_coolant_params coolant_from(const ht_config* c) {
  th_coolant_params p = {.gpm_per_rpm = cfg(c, "gpm_per_rpm"),
                         .gpm_offset = cfg(c, "gpm_offset"),
                         .rho_w_kgm3 = cfg(c, "rho_coolant_kgm3")};
  return p;
}

/* Figure C.13: v = 0.2 m/s per rev/s of the fan; m_a = rho_a A_r v. */
static void test_air_map(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  const th_air_params a = air_from(c);
  /* 10 rev/s (600 rpm) blows 2 m/s */
  assert_true(rel(th_air_speed(&a, 2.0 * PI * 10.0, 0.0), 2.0) < 1e-12);
  const double revs[] = {1.0, 7.5, 15.9, 25.0};
  for (size_t i = 0; i < 4; ++i) {
    const double w = 2.0 * PI * revs[i];
    const double v = 0.2 * revs[i];
    assert_true(rel(th_air_speed(&a, w, 0.0), v) < 1e-12);
    assert_true(rel(th_air_mass_flow(&a, w, 0.0), a.rho_air_kgm3 * a.A_front_m2 * v) < 1e-12);
    /* ram air adds to the fan's */
    assert_true(rel(th_air_speed(&a, w, 9.72), v + 9.72) < 1e-12);
  }
  /* a stopped or reversed fan blows nothing; ram air alone still flows */
  assert_true(th_air_speed(&a, 0.0, 0.0) == 0.0);
  assert_true(th_air_speed(&a, -50.0, 0.0) == 0.0);
  assert_true(rel(th_air_speed(&a, -50.0, 3.0), 3.0) < 1e-15);
  assert_true(th_air_mass_flow(&a, -50.0, 0.0) == 0.0);
  /* a tail wind stronger than the fan's draught never gives negative air flow */
  assert_true(th_air_speed(&a, 2.0 * PI * 5.0, -3.0) == 0.0);
  assert_true(rel(th_air_speed(&a, 2.0 * PI * 20.0, -3.0), 1.0) < 1e-12);
  /* the M-file's chain in lbm/s: rad/s /(2 pi) * 0.2 * 3.28084 ft/s * rho_a A_r with
   * rho_a = 0.06243 lbm/ft^3, A_r = 4.1 ft^2 (the SI defaults round rho_a to 1) */
  const double w = rad_s(955.0);
  const double mfile_lbm_s = w / (2.0 * PI) * 0.2 * 3.28084 * 0.06243 * 4.1;
  assert_true(rel(th_air_mass_flow(&a, w, 0.0), mfile_lbm_s * LBM_KG) < 1e-4);
  assert_true(rel(a.A_front_m2, 4.1 * FT_M * FT_M) < 1e-12);
  ht_config_free(&c);
}

/* Appendix E.2: Q [gpm] = 0.01124 rpm - 1.67494, clipped at 0 (below ~149 rpm). */
static void test_coolant_map(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  const th_coolant_params p = coolant_from(c);
  const double rho = cfg(c, "rho_coolant_kgm3");
  const double rpms[] = {200.0, 315.0, 600.0, 1290.0, 1500.0};
  for (size_t i = 0; i < 5; ++i) {
    const double gpm = 0.01124 * rpms[i] - 1.67494;
    assert_true(rel(th_coolant_mass_flow(&p, rad_s(rpms[i])), rho * gpm * GAL_M3 / 60.0) < 1e-12);
  }
  /* the regression crosses zero at 1.67494 / 0.01124 = 149.016 rpm */
  const double rpm0 = 1.67494 / 0.01124;
  assert_true(fabs(rpm0 - 149.0) < 0.1);
  assert_true(th_coolant_mass_flow(&p, rad_s(rpm0 - 0.01)) == 0.0);
  assert_true(th_coolant_mass_flow(&p, rad_s(100.0)) == 0.0);
  assert_true(th_coolant_mass_flow(&p, 0.0) == 0.0);
  assert_true(th_coolant_mass_flow(&p, -100.0) == 0.0);
  assert_true(th_coolant_mass_flow(&p, rad_s(rpm0 + 0.01)) > 0.0);
  /* continuous at the clip: 0.02 rpm above it is 0.01124*0.02 gpm */
  assert_true(rel(th_coolant_mass_flow(&p, rad_s(rpm0 + 0.02)), rho * 0.01124 * 0.02 * GAL_M3 / 60.0) <
              1e-6);
  /* the M-file chain (Figure C.14): gpm * 0.002228 ft^3/s * 62.43 lbm/ft^3 */
  const double gpm = 0.01124 * 1290.0 - 1.67494;
  assert_true(rel(th_coolant_mass_flow(&p, rad_s(1290.0)), gpm * 0.002228 * 62.43 * LBM_KG) < 1e-4);
  ht_config_free(&c);
}

static void test_heat_helpers(void** st) {
  (void)st;
  /* m c dT, with the sign of the temperature difference */
  assert_true(rel(th_coolant_heat(0.8, 4179.0, 325.0, 321.5), 0.8 * 4179.0 * 3.5) < 1e-12);
  assert_true(rel(th_coolant_heat(0.8, 4179.0, 321.5, 325.0), -0.8 * 4179.0 * 3.5) < 1e-12);
  assert_true(th_coolant_heat(0.0, 4179.0, 325.0, 300.0) == 0.0);
  assert_true(th_coolant_heat(0.8, 4179.0, 310.0, 310.0) == 0.0);
  assert_true(rel(th_air_heat(0.69, 1.2, 1005.7, 315.0, 302.0), 0.69 * 1.2 * 1005.7 * 13.0) < 1e-12);
  assert_true(rel(th_air_heat(0.69, 1.2, 1005.7, 295.0, 302.0), -0.69 * 1.2 * 1005.7 * 7.0) < 1e-12);
  assert_true(th_air_heat(0.69, 0.0, 1005.7, 315.0, 302.0) == 0.0);
}

/* Two-node model, eqs. (2.35)-(2.36), with constant m_c and m_a. */
typedef struct two_node {
  double C_e, C_r, c_c, c_a, eps, Q_in, Q_out, T_amb, m_c, m_a;
} two_node;

/* y = [T_e, T_r, E_air]; E_air integrates the heat given to the air. */
static void rhs(const two_node* p, const double y[3], double dy[3]) {
  const double q_c = th_coolant_heat(p->m_c, p->c_c, y[0], y[1]);
  const double q_a = th_air_heat(p->eps, p->m_a, p->c_a, y[1], p->T_amb);
  dy[0] = (p->Q_in - q_c) / p->C_e;
  dy[1] = (-p->Q_out + q_c - q_a) / p->C_r;
  dy[2] = q_a;
}

static void rk4(const two_node* p, double y[3], double h) {
  double k1[3], k2[3], k3[3], k4[3], t[3];
  rhs(p, y, k1);
  for (int i = 0; i < 3; ++i) t[i] = y[i] + 0.5 * h * k1[i];
  rhs(p, t, k2);
  for (int i = 0; i < 3; ++i) t[i] = y[i] + 0.5 * h * k2[i];
  rhs(p, t, k3);
  for (int i = 0; i < 3; ++i) t[i] = y[i] + h * k3[i];
  rhs(p, t, k4);
  for (int i = 0; i < 3; ++i) y[i] += h / 6.0 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
}

static void check_two_node(const two_node* p, double T0_e, double T0_r) {
  /* the slowest time constant is below the sum of both, -trace(A^-1) =
   * (C_e + C_r) / (eps m_a c_a) + C_e / (m_c c_c); run 30 of those */
  const double tau = (p->C_e + p->C_r) / (p->eps * p->m_a * p->c_a) + p->C_e / (p->m_c * p->c_c);
  const double t_end = 30.0 * tau, h = 0.5;
  const int n = (int)ceil(t_end / h);
  double y[3] = {T0_e, T0_r, 0.0};
  for (int k = 0; k < n; ++k) rk4(p, y, h);
  const double T_r = p->T_amb + (p->Q_in - p->Q_out) / (p->eps * p->m_a * p->c_a);
  const double T_e = T_r + p->Q_in / (p->m_c * p->c_c);
  print_message("two-node: tau %.1f s; T_e %.6f K (closed form %.6f), T_r %.6f K (%.6f)\n", tau,
                y[0], T_e, y[1], T_r);
  assert_true(fabs(y[0] - T_e) < 1e-6);
  assert_true(fabs(y[1] - T_r) < 1e-6);
  /* energy: stored = in - out - to air */
  const double stored = p->C_e * (y[0] - T0_e) + p->C_r * (y[1] - T0_r);
  const double net = (p->Q_in - p->Q_out) * n * h - y[2];
  assert_true(fabs(stored - net) < 1e-9 * (p->Q_in * n * h));
}

static void test_two_node_steady_state(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  const th_air_params a = air_from(c);
  const th_coolant_params cp = coolant_from(c);
  two_node p = {.C_e = cfg(c, "C_engine_JK"), .C_r = cfg(c, "C_radiator_JK"),
                .c_c = cfg(c, "c_coolant_JkgK"), .c_a = cfg(c, "c_air_JkgK"),
                .eps = cfg(c, "eps"), .Q_in = cfg(c, "Q_in_W"), .Q_out = cfg(c, "Q_out_W"),
                .T_amb = cfg(c, "T_amb_K")};
  /* the 8 V operating point: fan 955 rpm, pump 1290 rpm */
  p.m_a = th_air_mass_flow(&a, rad_s(955.0), 0.0);
  p.m_c = th_coolant_mass_flow(&cp, rad_s(1290.0));
  assert_true(p.m_a > 0.0 && p.m_c > 0.0);
  check_two_node(&p, cfg(c, "T_engine0_K"), cfg(c, "T_radiator0_K"));
  /* a low operating point with ram air (35 kph) and the pump at 315 rpm */
  p.m_a = th_air_mass_flow(&a, rad_s(200.0), 35.0 / 3.6);
  p.m_c = th_coolant_mass_flow(&cp, rad_s(315.0));
  check_two_node(&p, 340.0, 290.0);
  ht_config_free(&c);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_air_map),
      cmocka_unit_test(test_ram_coupling),
      cmocka_unit_test(test_coolant_map),
      cmocka_unit_test(test_heat_helpers),
      cmocka_unit_test(test_two_node_steady_state),
  };
  return cmocka_run_group_tests_name("thermal", tests, NULL, NULL);
}
