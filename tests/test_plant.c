/* test_plant.c -- the coupled plant (Simbody rotors + hydraulic/thermal states,
 * CVODE and Simbody integrators) against analytic solutions, the M-file's
 * steady states, conservation of energy, and each other.
 *
 * Each case states what it checks; expected values are derived here from
 * the equations, never read back from the code under test.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cmocka.h>
#include <pthread.h>

#include "ht_test.h"
#include "hydrotherm/hydrotherm.h"



static ht_world* bench_world_du(const ht_config* c, ht_integrator integ, ht_rhs_path path,
                                double reinit_du_V) {
  ht_world* w = ht_world_create();
  assert_non_null(w);
  if (ht_bench_build(w, c, NULL) != HT_OK) fail_msg("build: %s", ht_world_errmsg(w));
  ht_run_options o;
  ht_run_options_default(&o);
  o.integrator = integ;
  o.rhs_path = path;
  if (integ != HT_INTEGRATOR_CVODE) o.rtol = 1e-7;
  if (reinit_du_V >= 0) o.reinit_du_V = reinit_du_V;
  if (ht_world_init(w, &o) != HT_OK) fail_msg("init: %s", ht_world_errmsg(w));
  return w;
}

static ht_world* bench_world(const ht_config* c, ht_integrator integ, ht_rhs_path path) {
  return bench_world_du(c, integ, path, -1);
}

static void run(ht_world* w, double t_end) {
  if (ht_world_run(w, t_end, NULL, NULL) != HT_OK) fail_msg("run: %s", ht_world_errmsg(w));
}

/* An open-loop configuration: both valves at u volts from t = 0. */
static ht_config* open_loop(double u_fan, double u_pump) {
  ht_config* c = ht_config_create();
  set(c, "control", 1);
  set(c, "u_fan0_V", u_fan);
  set(c, "u_pump0_V", u_pump);
  return c;
}

/* Steady state of one circuit solved independently: omega = D p / B and
 * K x sqrt(ps - p) = (D^2/B + 1/R_i) p, by bisection on p. */
static void steady(const ht_config* c, const char* which, double u, double* rpm, double* p) {
  char k[64];
  snprintf(k, sizeof k, "p_supply_%s_Pa", which);
  const double ps = key(c, k);
  snprintf(k, sizeof k, "D_%s_m3_rad", which);
  const double D = key(c, k);
  snprintf(k, sizeof k, "B_%s_Nms_rad", which);
  const double B = key(c, k);
  const double Ri = key(c, "R_i_Pa_s_m3");
  const double K = key(c, "orifice_scale") * key(c, "Cd") * key(c, "w_m") / sqrt(key(c, "rho_oil_kgm3"));
  const double x = key(c, "x_max_m") * u / 10.0;
  double lo = 0, hi = ps;
  for (int i = 0; i < 200; ++i) {
    const double m = 0.5 * (lo + hi);
    if (K * x * sqrt(ps - m) > (D * D / B + 1.0 / Ri) * m)
      lo = m;
    else
      hi = m;
  }
  *p = 0.5 * (lo + hi);
  *rpm = D * *p / B * RPM;
}

/* An 8 V step on both valves from rest gives the Figure
 * 4.7/4.8 steady states of the M-file model: fan 955 rpm at 2.86 MPa, pump
 * 1290 rpm at 1.27 MPa (within 2 %), and the simulation settles on the
 * independently solved steady state to 1e-4. */
static void test_step_8V_steady_state(void** st) {
  (void)st;
  ht_config* c = open_loop(8, 8);
  ht_world* w = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  run(w, 30.0);
  const double fan = sig(w, "fan_rpm"), pump = sig(w, "pump_rpm");
  const double pf = sig(w, "p_load_fan_Pa"), pp = sig(w, "p_load_pump_Pa");
  assert_true(fabs(fan - 955.0) / 955.0 < 0.02);
  assert_true(fabs(pf - 2.86e6) / 2.86e6 < 0.02);
  assert_true(fabs(pump - 1290.0) / 1290.0 < 0.02);
  assert_true(fabs(pp - 1.27e6) / 1.27e6 < 0.02);
  double rpm, p;
  steady(c, "fan", 8, &rpm, &p);
  assert_true(fabs(fan - rpm) / rpm < 1e-4);
  assert_true(fabs(pf - p) / p < 1e-4);
  steady(c, "pump", 8, &rpm, &p);
  assert_true(fabs(pump - rpm) / rpm < 1e-4);
  assert_true(fabs(pp - p) / p < 1e-4);
  ht_world_free(&w);
  ht_config_free(&c);
}

/* Quadratic loads K w|w| with K = D p / w^2 taken at the M-file's 8 V point
 * (computed here from the independent steady state) reproduce that point. */
static void test_quadratic_loads_keep_8V_point(void** st) {
  (void)st;
  ht_config* ref = ht_config_create();
  double rpm_f, p_f, rpm_p, p_p;
  steady(ref, "fan", 8, &rpm_f, &p_f);
  steady(ref, "pump", 8, &rpm_p, &p_p);
  const double wf = rpm_f / RPM, wp = rpm_p / RPM;
  ht_config* c = open_loop(8, 8);
  set(c, "B_fan_Nms_rad", 0);
  set(c, "B_pump_Nms_rad", 0);
  set(c, "K_quad_fan_Nms2", key(ref, "D_fan_m3_rad") * p_f / (wf * wf));
  set(c, "K_quad_pump_Nms2", key(ref, "D_pump_m3_rad") * p_p / (wp * wp));
  ht_world* w = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  run(w, 30.0);
  assert_true(fabs(sig(w, "fan_rpm") - rpm_f) / rpm_f < 1e-4);
  assert_true(fabs(sig(w, "pump_rpm") - rpm_p) / rpm_p < 1e-4);
  assert_true(fabs(sig(w, "p_load_fan_Pa") - p_f) / p_f < 1e-4);
  ht_world_free(&w);
  ht_config_free(&c);
  ht_config_free(&ref);
}

/* Chapter 2: the pump's minimum command keeps it near 315 rpm in warm-up. */
/* Test 1's warm-up (Figure 4.11): the engine below its set point, the fan off,
 * the pump held at its floor u_min_pump_V.  The plant's pump settles at the
 * thesis's 315 rpm (1 %), and at the speed an independent steady-state solve
 * of the pump circuit at that command gives (1e-3). */
static void test_pump_floor_gives_315_rpm(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  ht_world* w = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  run(w, 60.0);
  assert_true(sig(w, "T_engine_K") < key(c, "T_ref_offset_K") - 1.0);  /* still warming up */
  assert_true(sig(w, "fan_rpm") < 1.0);
  double rpm, p;
  steady(c, "pump", key(c, "u_min_pump_V"), &rpm, &p);
  const double got = sig(w, "pump_rpm");
  fprintf(stderr, "  warm-up pump %.2f rpm (steady solve %.2f, thesis 315)\n", got, rpm);
  assert_true(fabs(got - 315.0) / 315.0 < 0.01);
  assert_true(fabs(got - rpm) / rpm < 1e-3);
  ht_world_free(&w);
  ht_config_free(&c);
}

/* A rotor alone under damping: J dw/dt = -B w, so w = w0 exp(-B t / J). */
static void test_spin_down_exponential(void** st) {
  (void)st;
  ht_world* w = ht_world_create();
  const ht_rotor_params rp = {2e-3, 5e-3, 0.0, 100.0, 0, 0, 0, 0};
  assert_non_null(ht_rotor_add(w, "r", &rp));
  ht_run_options o;
  ht_run_options_default(&o);
  o.rtol = 1e-9;
  o.atol_scale = 1e-6;
  assert_int_equal(ht_world_init(w, &o), HT_OK);
  for (int k = 1; k <= 5; ++k) {
    run(w, 0.2 * k);
    const double expect = 100.0 * exp(-5e-3 / 2e-3 * 0.2 * k);
    assert_true(fabs(sig(w, "r_omega_rad_s") - expect) < 1e-6 * 100.0);
  }
  ht_world_free(&w);
}

/* A blocked motor (huge inertia, no leakage): the line pressure rises at
 * 2 beta / V_t * Q with Q the valve flow at the current drop. */
static void test_blocked_motor_pressure_rate(void** st) {
  (void)st;
  ht_world* w = ht_world_create();
  const ht_rotor_params rp = {1e12, 0.0, 0.0, 0.0, 0, 0, 0, 0};
  ht_rotor* r = ht_rotor_add(w, "r", &rp);
  ht_circuit_params cp = {0};
  cp.p_supply_Pa = 7e6;
  cp.x_max_m = 3e-3;
  cp.u_max_V = 10;
  cp.Cd = 0.63;
  cp.w_m = 0.036;
  cp.rho_kgm3 = 900;
  cp.orifice_scale = 0.05;
  cp.dp_lam_Pa = 1e4;
  cp.D_m3_rad = 1.85e-6;
  cp.R_i_Pa_s_m3 = 1e30;
  cp.V_t_m3 = 0.0369;
  cp.beta_Pa = 6.9e8;
  cp.p_min_Pa = -1e5;
  cp.R_cav_Pa_s_m3 = 1e8;
  ht_circuit* k = ht_circuit_add(w, "fan", r, &cp);
  assert_non_null(k);
  assert_int_equal(ht_world_bind_circuit(w, HT_ROLE_FAN, k), HT_OK); /* the u_fan_V schedule drives it */
  ht_config* c = ht_config_create(); /* only for the open-loop command */
  assert_int_equal(ht_world_schedule(w, "u_fan_V", 0.0, 5.0), HT_OK);
  ht_run_options o;
  ht_run_options_default(&o);
  o.rtol = 1e-9;
  assert_int_equal(ht_world_init(w, &o), HT_OK);
  /* dp/dt = (2 beta / V) K x sqrt(ps - p): separable, sqrt(ps - p) falls
   * linearly: sqrt(ps - p(t)) = sqrt(ps) - a t / 2, a = 2 beta K x / V. */
  const double K = 0.05 * 0.63 * 0.036 / sqrt(900.0), x = 1.5e-3;
  const double a = 2 * 6.9e8 / 0.0369 * K * x;
  const double t = 0.05;
  run(w, t);
  const double s = sqrt(7e6) - 0.5 * a * t;
  const double expect = 7e6 - s * s;
  assert_true(fabs(sig(w, "p_load_fan_Pa") - expect) / expect < 1e-4);
  ht_world_free(&w);
  ht_config_free(&c);
}

/* Conservation over a warm-up and control transient: the integral of Q_in
 * minus the heat to air minus Q_out equals the change of stored heat
 * C_e dT_e + C_r dT_r to 0.1 %.  The heat flows are computed here from the
 * sampled state by eq. (2.36) -- Q_air = eps m_a c_a (T_r - T_amb), m_a =
 * rho_a A k_v omega_fan; with radiator_method 3 eps min(m_a c_a, m_c c_c)
 * (T_e - T_amb), m_c from the pump speed by Appendix E.2's regression -- the
 * loss Q_out + UA_out (T_r - T_amb) and the heater's 12 kW, not read from the
 * plant, and integrated by the trapezoid rule; the solver's own energy
 * integrals must agree with them too. */
typedef struct trap {
  const ht_config* c;
  double t, qin, qair, qua;
  double E_in, E_air, E_ua;
  int started;
} trap;

static int trap_cb(ht_world* w, void* user) {
  trap* z = user;
  const ht_config* c = z->c;
  const double t = sig(w, "t_s");
  const double qin = key(c, "Q_in_W");
  const double m_a = key(c, "rho_air_kgm3") * key(c, "A_front_m2") * key(c, "k_v_m_per_rad") *
                     sig(w, "fan_omega_rad_s");
  const double T_amb = key(c, "T_amb_K");
  double qair = key(c, "eps") * m_a * key(c, "c_air_JkgK") * (sig(w, "T_radiator_K") - T_amb);
  if (key(c, "radiator_method") == 3) {
    const double gpm = key(c, "gpm_per_rpm") * sig(w, "pump_rpm") + key(c, "gpm_offset");
    const double m_c = gpm > 0 ? key(c, "rho_coolant_kgm3") * gpm * 3.785411784e-3 / 60.0 : 0.0;
    qair = key(c, "eps") * fmin(m_a * key(c, "c_air_JkgK"), m_c * key(c, "c_coolant_JkgK")) *
           (sig(w, "T_engine_K") - T_amb);
  }
  const double qua = key(c, "UA_out_WK") * (sig(w, "T_radiator_K") - T_amb);
  if (z->started) {
    z->E_in += 0.5 * (qin + z->qin) * (t - z->t);
    z->E_air += 0.5 * (qair + z->qair) * (t - z->t);
    z->E_ua += 0.5 * (qua + z->qua) * (t - z->t);
  }
  z->started = 1;
  z->t = t;
  z->qin = qin;
  z->qair = qair;
  z->qua = qua;
  return 0;
}

/* eta is heater_efficiency: the engine gets eta Q_in, and the heaters' loss
 * (1 - eta) Q_in joins Q_out in the solver's E_out_J. */
static void energy_conservation(double eta, int method, double UA) {
  ht_config* c = ht_config_create();
  char err[256];
  assert_int_equal(ht_config_set(c, "heater_efficiency", eta, err, sizeof err), HT_OK);
  assert_int_equal(ht_config_set(c, "radiator_method", method, err, sizeof err), HT_OK);
  assert_int_equal(ht_config_set(c, "UA_out_WK", UA, err, sizeof err), HT_OK);
  const double Ce = key(c, "C_engine_JK"), Cr = key(c, "C_radiator_JK");
  const double Te0 = key(c, "T_engine0_K"), Tr0 = key(c, "T_radiator0_K");
  const double Qout = key(c, "Q_out_W");
  ht_world* w = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  trap z = {.c = c};
  const double T = 600.0;
  assert_int_equal(ht_world_run(w, T, trap_cb, &z), HT_OK);
  const double stored = Ce * (sig(w, "T_engine_K") - Te0) + Cr * (sig(w, "T_radiator_K") - Tr0);
  const double lhs_trap = eta * z.E_in - z.E_air - Qout * T - z.E_ua;
  const double out = Qout * T + z.E_ua + (1.0 - eta) * z.E_in;
  fprintf(stderr, "  eta %.2f: stored %.1f J, eta in - air - out (eq. 2.36, trapezoid) %.1f J, air by the solver %.1f J, here %.1f J\n",
          eta, stored, lhs_trap, sig(w, "E_air_J"), z.E_air);
  assert_true(z.E_air > 0.05 * z.E_in);  /* the fan ran: the air term is not negligible */
  assert_true(fabs(lhs_trap - stored) < 1e-3 * fabs(stored));
  assert_true(fabs(sig(w, "E_air_J") - z.E_air) < 1e-3 * z.E_air);
  assert_true(fabs(sig(w, "E_in_J") - z.E_in) < 1e-6 * z.E_in);
  assert_true(fabs(sig(w, "E_out_J") - out) < (UA > 0 ? 1e-3 : 1e-6) * out);
  if (UA > 0) assert_true(z.E_ua > 0.05 * Qout * T); /* the conductance took a share worth testing */
  ht_world_free(&w);
  ht_config_free(&c);
}

static void test_energy_conservation(void** st) {
  (void)st;
  energy_conservation(1.0, 0, 0.0);
}

static void test_energy_conservation_heater_loss(void** st) {
  (void)st;
  energy_conservation(0.8, 0, 0.0);
}

/* radiator_method 3 (eq. 2.36 on the coolant inlet) and a loss conductance:
 * the air heat computed here on T_e, and the loss on T_r, balance the store. */
static void test_energy_conservation_inlet_conductance(void** st) {
  (void)st;
  energy_conservation(1.0, 3, 60.0);
}

/* The three integrators on the same plant, in one process (the SUNDIALS 6 /
 * Simbody symbol trap of docs/design-notes.md): CVODE, RungeKuttaMerson and CPodes agree
 * on the step response and on the first 250 s of Test 1 (warm-up and the fan
 * cutting in).  Here CVODE restarts at every command change, as the Simbody
 * integrators do after each event. */
static void compare_integrators(ht_config* c, double T, double tol_T, double tol_rpm) {
  ht_world* a = bench_world_du(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR, 0.0);
  ht_world* b = bench_world(c, HT_INTEGRATOR_RKM, HT_RHS_OPERATOR);
  ht_world* d = bench_world(c, HT_INTEGRATOR_CPODES, HT_RHS_OPERATOR);
  run(a, T);
  run(b, T);
  run(d, T);
  const char* names[] = {"T_engine_K", "T_radiator_K"};
  fprintf(stderr, "  T_engine: cvode %.6f rkm %.6f cpodes %.6f; fan: %.3f %.3f %.3f rpm\n",
          sig(a, "T_engine_K"), sig(b, "T_engine_K"), sig(d, "T_engine_K"), sig(a, "fan_rpm"),
          sig(b, "fan_rpm"), sig(d, "fan_rpm"));
  for (int i = 0; i < 2; ++i) {
    assert_true(fabs(sig(a, names[i]) - sig(b, names[i])) < tol_T);
    assert_true(fabs(sig(a, names[i]) - sig(d, names[i])) < tol_T);
  }
  const char* rpms[] = {"fan_rpm", "pump_rpm"};
  for (int i = 0; i < 2; ++i) {
    const double ra = sig(a, rpms[i]);
    assert_true(fabs(ra - sig(b, rpms[i])) < tol_rpm * fmax(ra, 1.0));
    assert_true(fabs(ra - sig(d, rpms[i])) < tol_rpm * fmax(ra, 1.0));
  }
  ht_stats s;
  ht_world_get_stats(b, &s);
  assert_true(s.steps > 0);
  ht_world_get_stats(d, &s);
  assert_true(s.steps > 0);
  ht_world_free(&a);
  ht_world_free(&b);
  ht_world_free(&d);
}

static void test_integrators_agree_step(void** st) {
  (void)st;
  ht_config* c = open_loop(8, 8);
  set(c, "period_s", 0.05);
  compare_integrators(c, 5.0, 1e-4, 1e-4);
  ht_config_free(&c);
}

static void test_integrators_agree_test1(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "period_s", 0.1); /* fewer restarts of the Simbody integrators */
  compare_integrators(c, 250.0, 1e-3, 1e-4);
  ht_config_free(&c);
}

/* The default restart policy leaves command changes below reinit_du_V to
 * CVODE's error test instead of restarting.  At the thesis's 10 ms period the
 * PID's per-sample changes are small, and the result stays within 1e-3 K of
 * restarting at every change over the warm-up and the fan cutting in. */
static void test_restart_policy_accuracy(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  ht_world* a = bench_world_du(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR, 0.0);
  ht_world* b = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  run(a, 250.0);
  run(b, 250.0);
  assert_true(fabs(sig(a, "T_engine_K") - sig(b, "T_engine_K")) < 1e-3);
  ht_stats sa, sb;
  ht_world_get_stats(a, &sa);
  ht_world_get_stats(b, &sb);
  fprintf(stderr, "  restart at every change: %ld RHS, %ld restarts; policy: %ld RHS, %ld restarts\n",
          sa.rhs_evals, sa.reinits, sb.rhs_evals, sb.reinits);
  assert_true(sb.rhs_evals < sa.rhs_evals);
  ht_world_free(&a);
  ht_world_free(&b);
  ht_config_free(&c);
}

/* The lean operator right-hand side equals Simbody's realize path. */
static void test_rhs_paths_agree(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  ht_world* a = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  ht_world* b = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_REALIZE);
  run(a, 300.0);
  run(b, 300.0);
  assert_true(fabs(sig(a, "T_engine_K") - sig(b, "T_engine_K")) < 1e-6);
  assert_true(fabs(sig(a, "fan_rpm") - sig(b, "fan_rpm")) < 1e-4 * fmax(1.0, sig(a, "fan_rpm")));
  ht_world_free(&a);
  ht_world_free(&b);
  ht_config_free(&c);
}

/* Two worlds in one process, stepped alternately, give exactly what each
 * gives alone: no hidden shared state. */
static void test_two_worlds_independent(void** st) {
  (void)st;
  ht_config* c1 = ht_config_create();
  ht_config* c2 = ht_config_create();
  set(c2, "Q_in_W", 8000);
  set(c2, "J_fan_kgm2", 5e-3);
  ht_world* a = bench_world(c1, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  ht_world* b = bench_world(c2, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  for (int k = 0; k < 2000; ++k) {
    assert_int_equal(ht_world_step(a), HT_OK);
    assert_int_equal(ht_world_step(b), HT_OK);
  }
  ht_world* a1 = bench_world(c1, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  ht_world* b1 = bench_world(c2, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  for (int k = 0; k < 2000; ++k) assert_int_equal(ht_world_step(a1), HT_OK);
  for (int k = 0; k < 2000; ++k) assert_int_equal(ht_world_step(b1), HT_OK);
  assert_true(sig(a, "T_engine_K") == sig(a1, "T_engine_K"));
  assert_true(sig(b, "T_engine_K") == sig(b1, "T_engine_K"));
  assert_true(sig(a, "fan_rpm") == sig(a1, "fan_rpm"));
  assert_true(sig(a, "T_engine_K") != sig(b, "T_engine_K"));
  ht_world_free(&a);
  ht_world_free(&b);
  ht_world_free(&a1);
  ht_world_free(&b1);
  ht_config_free(&c1);
  ht_config_free(&c2);
}

/* One plant per thread, run at the same time, gives what each gives alone. */
typedef struct thread_run {
  const ht_config* c;
  double T_engine, fan_rpm;
  int rc;
} thread_run;

static void* run_thread(void* arg) {
  thread_run* r = arg;
  ht_world* w = ht_world_create();
  ht_run_options o;
  ht_run_options_default(&o);
  r->rc = ht_bench_build(w, r->c, NULL);
  if (!r->rc) r->rc = ht_world_init(w, &o);
  if (!r->rc) r->rc = ht_world_run(w, 300.0, NULL, NULL);
  if (!r->rc) r->rc = ht_world_get(w, "T_engine_K", &r->T_engine);
  if (!r->rc) r->rc = ht_world_get(w, "fan_rpm", &r->fan_rpm);
  ht_world_free(&w);
  return NULL;
}

static void test_worlds_in_threads(void** st) {
  (void)st;
  ht_config* c1 = ht_config_create();
  ht_config* c2 = ht_config_create();
  set(c2, "Q_in_W", 8000);
  thread_run par[2] = {{c1, 0, 0, -1}, {c2, 0, 0, -1}}, seq[2] = {{c1, 0, 0, -1}, {c2, 0, 0, -1}};
  pthread_t th[2];
  for (int i = 0; i < 2; ++i) assert_int_equal(pthread_create(&th[i], NULL, run_thread, &par[i]), 0);
  for (int i = 0; i < 2; ++i) assert_int_equal(pthread_join(th[i], NULL), 0);
  for (int i = 0; i < 2; ++i) run_thread(&seq[i]);
  for (int i = 0; i < 2; ++i) {
    assert_int_equal(par[i].rc, HT_OK);
    assert_int_equal(seq[i].rc, HT_OK);
    assert_true(par[i].T_engine == seq[i].T_engine);
    assert_true(par[i].fan_rpm == seq[i].fan_rpm);
  }
  assert_true(par[0].T_engine != par[1].T_engine);
  ht_config_free(&c1);
  ht_config_free(&c2);
}

/* Test 1 (Figure 4.10/4.11): warm-up with the fan off and the pump at its
 * floor until the engine reaches 322 K (about 200 s on the bench), an
 * overshoot, and settling at the set point: e_ss within Table 4.3's 0.2 K
 * (the largest e_ss of the fixed-reference servo tests). */
static void test_test1_behaviour(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  ht_world* w = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  run(w, 150.0);
  assert_true(sig(w, "fan_rpm") < 1.0);                       /* fan off in warm-up */
  assert_true(fabs(sig(w, "pump_rpm") - 315.0) < 0.02 * 315.0); /* pump at its floor */
  run(w, key(c, "duration_s"));
  ht_metrics m;
  assert_int_equal(ht_world_get_metrics(w, &m), HT_OK);
  assert_true(m.t_reach_s > 150.0 && m.t_reach_s < 250.0);
  assert_true(m.emax_K > 1.0 && m.emax_K < 8.0);
  assert_true(m.ess_K < 0.2);
  assert_true(fabs(sig(w, "T_engine_K") - 322.0) < 0.2);
  ht_stats s;
  ht_world_get_stats(w, &s);
  /* the core's target: at most 1.5 RHS evaluations per control period */
  assert_true((double)s.rhs_evals / (double)s.events <= 1.5);
  ht_world_free(&w);
  ht_config_free(&c);
}

/* A compliant fan hub with a very stiff coupling behaves as one rotor of the
 * summed inertia. */
static void test_stiff_hub_is_one_rotor(void** st) {
  (void)st;
  ht_config* c1 = open_loop(8, 8);
  set(c1, "J_fan_kgm2", 5e-4);
  set(c1, "k_hub_Nm_rad", 1e4);
  set(c1, "c_hub_Nms_rad", 1.0);
  set(c1, "J_hub_kgm2", 1.5e-3);
  ht_config* c2 = open_loop(8, 8);
  set(c2, "J_fan_kgm2", 2e-3);
  ht_world* a = bench_world(c1, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  ht_world* b = bench_world(c2, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  for (int k = 1; k <= 10; ++k) {
    run(a, 0.05 * k);
    run(b, 0.05 * k);
    assert_true(fabs(sig(a, "fan_rpm") - sig(b, "fan_rpm")) < 0.01 * sig(b, "fan_rpm") + 1.0);
  }
  ht_world_free(&a);
  ht_world_free(&b);
  ht_config_free(&c1);
  ht_config_free(&c2);
}

/* The solver's energy integrals balance the heat stored in the nodes:
 * E_in - E_air - E_out = E_stored to 0.1 %. */
static void assert_energy_balance(const ht_metrics* m) {
  assert_true(fabs(m->E_in_J - m->E_air_J - m->E_out_J - m->E_stored_J) < 1e-3 * fabs(m->E_stored_J));
}

/* Chapter 5's thermostat: coolant bypasses the radiator in warm-up, so the
 * engine reaches the set point sooner; energy is still conserved. */
static void test_thermostat_shortens_warmup(void** st) {
  (void)st;
  ht_config* c0 = ht_config_create();
  ht_config* c1 = ht_config_create();
  set(c1, "thermostat", 1);
  ht_world* a = bench_world(c0, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  ht_world* b = bench_world(c1, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  run(a, 400.0);
  run(b, 400.0);
  ht_metrics ma, mb;
  ht_world_get_metrics(a, &ma);
  ht_world_get_metrics(b, &mb);
  assert_true(ma.t_reach_s > 0 && mb.t_reach_s > 0);
  assert_true(mb.t_reach_s < ma.t_reach_s - 10.0);
  assert_energy_balance(&mb);
  ht_world_free(&a);
  ht_world_free(&b);
  ht_config_free(&c0);
  ht_config_free(&c1);
}

/* The return hose (V_hose_m3, n_hose_cells): the coolant runs radiator ->
 * hose1 -> ... -> hoseN -> engine.  (1) Energy: E_in - E_air - E_out equals
 * the heat stored in every node, hose cells included (the metrics' E_stored
 * sums C T over the nodes; the RHS's advection must neither make nor lose
 * heat).  (2) In a steady ramp (fan off, pump held, the engine warming)
 * each cell lags its inflow by its own time constant, so the last cell lags
 * the radiator by rho V / m_c: T_r - T_N = (rho V / m_c) dT_r/dt, the plug
 * flow's delay, to 1 %.  (3) At rest the hose changes nothing: the same T_e
 * and T_r with and without it (its cells sit at T_r). */
static void test_return_hose(void** st) {
  (void)st;
  const double V = 0.01;
  ht_config* c = ht_config_create();
  set(c, "V_hose_m3", V);
  ht_world* w = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  run(w, 600.0);
  ht_metrics mt;
  ht_world_get_metrics(w, &mt);
  const int n = (int)key(c, "n_hose_cells");
  const double Ch = key(c, "rho_coolant_kgm3") * key(c, "c_coolant_JkgK") * V / n;
  double hose = 0;
  for (int i = 1; i <= n; ++i) {
    char name[32];
    snprintf(name, sizeof name, "T_hose%d_K", i);
    hose += Ch * (sig(w, name) - key(c, "T_radiator0_K"));
  }
  fprintf(stderr, "  hose of %g L in %d cells: stores %.1f kJ of %.1f kJ; in - air - out %.1f kJ\n", V * 1e3, n,
          hose / 1e3, mt.E_stored_J / 1e3, (mt.E_in_J - mt.E_air_J - mt.E_out_J) / 1e3);
  assert_true(mt.E_air_J > 0.05 * mt.E_in_J);
  assert_true(hose > 0.1 * mt.E_stored_J); /* the cells hold a share worth testing */
  assert_energy_balance(&mt);
  ht_world_free(&w);

  /* (2) the ramp: open loop, fan off, pump at 6 V */
  set(c, "control", 1.0);
  set(c, "u_fan0_V", 0.0);
  set(c, "u_pump0_V", 6.0);
  w = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  run(w, 599.0);
  const double Tr_before = sig(w, "T_radiator_K");
  run(w, 600.0);
  char last[32];
  snprintf(last, sizeof last, "T_hose%d_K", n);
  const double tau = key(c, "rho_coolant_kgm3") * V / sig(w, "m_coolant_kgs");
  const double lag = sig(w, "T_radiator_K") - sig(w, last);
  run(w, 601.0);
  const double rate = (sig(w, "T_radiator_K") - Tr_before) / 2.0;
  fprintf(stderr, "  ramp %.5f K/s, m_c %.4f kg/s: T_r - T_hose%d %.5f K, rho V / m_c * dT_r/dt %.5f K (delay %.2f s)\n",
          rate, sig(w, "m_coolant_kgs"), n, lag, tau * rate, tau);
  assert_true(rate > 0.01);
  assert_true(fabs(lag - tau * rate) < 0.01 * tau * rate);
  ht_world_free(&w);

  /* (3) at rest, with and without the hose (open loop, sampled every 1 s) */
  set(c, "u_fan0_V", 6.0);
  set(c, "period_s", 1.0);
  double T[2][2];
  for (int k = 0; k < 2; ++k) {
    set(c, "V_hose_m3", k ? V : 0.0);
    w = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
    run(w, 20000.0); /* some 100 of the slowest thermal time constants */
    T[k][0] = sig(w, "T_engine_K");
    T[k][1] = sig(w, "T_radiator_K");
    ht_world_free(&w);
  }
  fprintf(stderr, "  at rest: T_e %.6f / %.6f K, T_r %.6f / %.6f K (without / with the hose)\n", T[0][0], T[1][0],
          T[0][1], T[1][1]);
  assert_true(fabs(T[0][0] - T[1][0]) < 1e-4 && fabs(T[0][1] - T[1][1]) < 1e-4);
  ht_config_free(&c);
}

/* The e-NTU, Nusselt and inlet-temperature radiators in the coupled plant
 * conserve energy too. */
static void test_radiator_methods_conserve_energy(void** st) {
  (void)st;
  for (int m = 1; m <= 3; ++m) {
    ht_config* c = ht_config_create();
    set(c, "radiator_method", m);
    ht_world* w = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
    run(w, 400.0);
    ht_metrics mt;
    ht_world_get_metrics(w, &mt);
    assert_true(mt.E_air_J > 0);
    assert_energy_balance(&mt);
    ht_world_free(&w);
    ht_config_free(&c);
  }
}

/* The electro-hydraulic servo valve in the coupled plant: in steady state the
 * solenoid current is u/R (eq. 2.1), and with its spool scaled to x_max at
 * 10 V the fan runs within 10 % of the reduced model's speed. */
static void test_electrohydraulic_valve_in_plant(void** st) {
  (void)st;
  ht_config* c0 = open_loop(10, 10);
  ht_config* c1 = open_loop(10, 10);
  set(c1, "servo_model", 1);
  ht_world* a = bench_world(c0, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  ht_world* b = bench_world(c1, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  run(a, 20.0);
  run(b, 20.0);
  assert_true(fabs(sig(b, "i_solenoid_A") - 10.0 / 4.3) < 1e-6);
  assert_true(sig(b, "x_spool_m") > 0);
  assert_true(fabs(sig(b, "fan_rpm") - sig(a, "fan_rpm")) < 0.1 * sig(a, "fan_rpm"));
  ht_world_free(&a);
  ht_world_free(&b);
  ht_config_free(&c0);
  ht_config_free(&c1);
}

/* Bad component parameters are refused with a message naming the value. */
/* Metrics over no data: a run shorter than one controller period has no
 * sample in its last quarter, so no e_ss (NaN, not 0). */
static void test_ess_of_no_samples_is_nan(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "period_s", 100.0);
  ht_world* w = bench_world(c, HT_INTEGRATOR_CVODE, HT_RHS_OPERATOR);
  run(w, 50.0);
  ht_metrics m;
  assert_int_equal(ht_world_get_metrics(w, &m), HT_OK);
  assert_true(isnan(m.ess_K));
  run(w, 400.0); /* samples at 100..400 s: the last quarter (300..400 s) has two */
  assert_int_equal(ht_world_get_metrics(w, &m), HT_OK);
  assert_true(isfinite(m.ess_K) && m.ess_K > 0);
  ht_world_free(&w);
  ht_config_free(&c);
}

/* A rotor that a load torque turns backwards is flagged in the metrics: a
 * pump whose valve stays shut (no controller, command 0 V) under a 0.5 N.m
 * load turns backwards from rest; without the load it stays at rest. */
static int reversed_after(double T_load_Nm, double* rpm) {
  ht_config* c = ht_config_create();
  ht_world* w = ht_world_create();
  const ht_rotor_params rp = {.J_kgm2 = key(c, "J_pump_kgm2"), .B_Nms_rad = key(c, "B_pump_Nms_rad"),
                              .T_load_Nm = T_load_Nm, .omega0_rad_s = 0.0};
  ht_rotor* r = ht_rotor_add(w, "pump", &rp);
  ht_circuit_params cp = {0};
  cp.p_supply_Pa = key(c, "p_supply_pump_Pa");
  cp.x_max_m = key(c, "x_max_m");
  cp.u_max_V = 10.0;
  cp.Cd = key(c, "Cd");
  cp.w_m = key(c, "w_m");
  cp.rho_kgm3 = key(c, "rho_oil_kgm3");
  cp.orifice_scale = key(c, "orifice_scale");
  cp.dp_lam_Pa = key(c, "dp_lam_Pa");
  cp.D_m3_rad = key(c, "D_pump_m3_rad");
  cp.R_i_Pa_s_m3 = key(c, "R_i_Pa_s_m3");
  cp.V_t_m3 = key(c, "V_t_pump_m3");
  cp.beta_Pa = key(c, "beta_Pa");
  cp.p_min_Pa = key(c, "p_min_Pa");
  cp.R_cav_Pa_s_m3 = key(c, "R_cav_Pa_s_m3");
  assert_non_null(ht_circuit_add(w, "pump", r, &cp));
  if (ht_world_init(w, NULL) != HT_OK) fail_msg("init: %s", ht_world_errmsg(w));
  run(w, 5.0);
  ht_metrics m;
  assert_int_equal(ht_world_get_metrics(w, &m), HT_OK);
  *rpm = sig(w, "pump_rpm");
  ht_world_free(&w);
  ht_config_free(&c);
  return m.reversed;
}

static void test_reversed_rotor_flagged(void** st) {
  (void)st;
  double rpm;
  assert_int_equal(reversed_after(0.0, &rpm), 0);
  assert_true(rpm >= -1.0);
  assert_int_equal(reversed_after(0.5, &rpm), 1);
  assert_true(rpm < -1.0);
}

static void test_bad_parameters_refused(void** st) {
  (void)st;
  ht_world* w = ht_world_create();
  const ht_rotor_params bad = {-1.0, 0.0, 0.0, 0.0, 0, 0, 0, 0};
  assert_null(ht_rotor_add(w, "r", &bad));
  assert_non_null(strstr(ht_world_errmsg(w), "J_kgm2 = -1"));
  /* a handle belongs to the world that made it */
  ht_world* other = ht_world_create();
  const ht_rotor_params good = {.J_kgm2 = 1e-3, .B_Nms_rad = 0.01};
  ht_rotor* mine = ht_rotor_add(other, "r", &good);
  ht_node* node = ht_node_add(other, "n", 1000.0, 300.0);
  assert_non_null(mine);
  assert_non_null(node);
  ht_circuit_params cp = {0};
  assert_null(ht_circuit_add(w, "c", mine, &cp));
  assert_non_null(strstr(ht_world_errmsg(w), "no such rotor"));
  assert_int_not_equal(ht_world_bind_rotor(w, HT_ROLE_FAN, mine), HT_OK);
  assert_int_not_equal(ht_world_bind_node(w, HT_ROLE_ENGINE, node), HT_OK);
  assert_int_not_equal(ht_heat_input_add(w, node, 100.0), HT_OK);
  assert_int_equal(ht_world_bind_rotor(other, HT_ROLE_FAN, mine), HT_OK);
  ht_world_free(&other);
  ht_world_free(&w);
  assert_null(w);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_step_8V_steady_state),
      cmocka_unit_test(test_pump_floor_gives_315_rpm),
      cmocka_unit_test(test_quadratic_loads_keep_8V_point),
      cmocka_unit_test(test_spin_down_exponential),
      cmocka_unit_test(test_blocked_motor_pressure_rate),
      cmocka_unit_test(test_energy_conservation),
      cmocka_unit_test(test_energy_conservation_heater_loss),
      cmocka_unit_test(test_energy_conservation_inlet_conductance),
      cmocka_unit_test(test_integrators_agree_step),
      cmocka_unit_test(test_integrators_agree_test1),
      cmocka_unit_test(test_restart_policy_accuracy),
      cmocka_unit_test(test_rhs_paths_agree),
      cmocka_unit_test(test_two_worlds_independent),
      cmocka_unit_test(test_worlds_in_threads),
      cmocka_unit_test(test_test1_behaviour),
      cmocka_unit_test(test_stiff_hub_is_one_rotor),
      cmocka_unit_test(test_thermostat_shortens_warmup),
      cmocka_unit_test(test_radiator_methods_conserve_energy),
      cmocka_unit_test(test_return_hose),
      cmocka_unit_test(test_electrohydraulic_valve_in_plant),
      cmocka_unit_test(test_ess_of_no_samples_is_nan),
      cmocka_unit_test(test_reversed_rotor_flagged),
      cmocka_unit_test(test_bad_parameters_refused),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
