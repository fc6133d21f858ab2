/* test_poppet.c -- poppet valves with PWM, and the speed lag behind a
 * sinusoidal valve command (Frick 2007, chapter 2 "Solenoid Poppet Valves",
 * Figure 3.6), through the public API only.
 *
 * Expected values are derived here from the equations of the model
 *   J w' = D p_L - B w,
 *   V_t/(2 beta) p_L' = Q_valve + Q_makeup - D w - p_L/R_i,
 *   Q_valve = K x (dp) / (dp^2 + dp_lam^2)^(1/4),  dp = p_s - p_L,
 *   Q_makeup = (p_min - p_L)/R_cav below p_min (the check valve),
 *   poppet opening s' = (cmd - s)/tau_open|tau_close,
 * never read back from the code under test.
 */
#define _POSIX_C_SOURCE 200809L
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

#define PI 3.14159265358979323846


static ht_world* bench(const ht_config* c) {
  ht_world* w = ht_world_create();
  assert_non_null(w);
  if (ht_bench_build(w, c, NULL) != HT_OK) fail_msg("build: %s", ht_world_errmsg(w));
  if (ht_world_init(w, NULL) != HT_OK) fail_msg("init: %s", ht_world_errmsg(w));
  return w;
}

static void run(ht_world* w, double t_end, ht_sample_fn fn, void* user) {
  if (ht_world_run(w, t_end, fn, user) != HT_OK) fail_msg("run: %s", ht_world_errmsg(w));
}

/* The thesis-bench fan circuit as component parameters. */
static ht_circuit_params fan_circuit(const ht_config* c, ht_valve_type type) {
  ht_circuit_params p = {0};
  p.p_supply_Pa = 6890e3;
  p.x_max_m = key(c, "x_max_m");
  p.u_max_V = 10.0;
  p.Cd = key(c, "Cd");
  p.w_m = key(c, "w_m");
  p.rho_kgm3 = key(c, "rho_oil_kgm3");
  p.orifice_scale = key(c, "orifice_scale");
  p.dp_lam_Pa = key(c, "dp_lam_Pa");
  p.D_m3_rad = key(c, "D_fan_m3_rad");
  p.R_i_Pa_s_m3 = key(c, "R_i_Pa_s_m3");
  p.V_t_m3 = 1e-6; /* a stiff line: its time constant is microseconds */
  p.beta_Pa = 1e10;
  p.p_min_Pa = key(c, "p_min_Pa");
  p.R_cav_Pa_s_m3 = key(c, "R_cav_Pa_s_m3");
  p.valve_type = type;
  p.tau_open_s = key(c, "tau_open_s");
  p.tau_close_s = key(c, "tau_close_s");
  return p;
}

static ht_controller_params open_loop(ht_valve_type v, double period_s) {
  ht_controller_params p = {0};
  p.mode = HT_CONTROL_OPEN_LOOP;
  p.valve = v;
  p.period_s = period_s;
  p.K_f_fan = p.K_f_pump = 1.0;
  p.deriv_pole_rad_s = 1.0;
  p.error_scale = 1.0;
  p.int_max = 1.0;
  p.u_max_V = 10.0;
  p.T_ref_offset_K = 300.0;
  p.T_ref_period_s = 300.0;
  p.pwm_freq_Hz = 1.0;
  p.duty_pump = 1.0;
  p.u_sine_freq_Hz = 1.0;
  return p;
}

/* ---- PWM ------------------------------------------------------------------ */

/* Duty 0 %: the poppet stays shut and the fan freewheels, drawing oil from tank
 * through the check valve.  With p_min = 0 the make-up branch holds
 * p_L = -R_eff D w (R_eff = R_cav || R_i) once the fast line settles, so
 * J w' = -(B + D^2 R_eff) w: an exponential decay with tau = J/(B + D^2 R_eff). */
static void duty0_fan_spins_down(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  ht_world* w = ht_world_create();
  const double J = 0.1319, B = key(c, "B_fan_Nms_rad"), w0 = 100.0;
  ht_rotor_params rp = {.J_kgm2 = J, .B_Nms_rad = B, .omega0_rad_s = w0};
  ht_rotor* r = ht_rotor_add(w, "fan", &rp);
  ht_circuit_params cp = fan_circuit(c, HT_VALVE_POPPET);
  cp.p_min_Pa = 0.0;
  ht_circuit* k = ht_circuit_add(w, "fan", r, &cp);
  assert_non_null(k);
  assert_int_equal(ht_world_bind_rotor(w, HT_ROLE_FAN, r), HT_OK);
  assert_int_equal(ht_world_bind_circuit(w, HT_ROLE_FAN, k), HT_OK);
  ht_controller_params ctl = open_loop(HT_VALVE_POPPET, 0.01);
  assert_int_equal(ht_controller_add(w, &ctl, NULL), HT_OK);
  assert_int_equal(ht_world_schedule(w, "u_fan_V", 0.0, 0.0), HT_OK); /* duty 0 */
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  const double D = cp.D_m3_rad, Reff = 1.0 / (1.0 / cp.R_cav_Pa_s_m3 + 1.0 / cp.R_i_Pa_s_m3);
  const double tau = J / (B + D * D * Reff);
  for (double t = 0.5; t <= 6.0 + 1e-9; t += 0.5) {
    run(w, t, NULL, NULL);
    const double expect = w0 * exp(-t / tau);
    assert_true(fabs(sig(w, "fan_omega_rad_s") - expect) < 2e-4 * w0);
    assert_true(sig(w, "s1_fan") == 0.0);
    assert_true(sig(w, "duty_fan") == 0.0);
  }
  assert_true(sig(w, "fan_rpm") < 0.1 * w0 * RPM); /* 6 s is 2.4 tau */
  ht_world_free(&w);
  ht_config_free(&c);
}

static double steady_fan_rpm(ht_config* c, double t_end) {
  ht_world* w = bench(c);
  run(w, t_end, NULL, NULL);
  const double v = sig(w, "fan_rpm");
  ht_world_free(&w);
  return v;
}

/* Duty 100 %: the pulse never ends, the poppet's opening tends to 1, and an open
 * poppet passes what the servo spool passes at x_max: the same steady speed. */
static void duty100_equals_servo_fully_open(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "control", 1);
  set(c, "u_fan0_V", 10.0);
  set(c, "Q_in_W", 0.0);
  const double servo = steady_fan_rpm(c, 20.0);
  set(c, "valve", 1);
  const double poppet = steady_fan_rpm(c, 20.0);
  assert_true(servo > 500.0);
  assert_true(fabs(poppet - servo) < 1e-4 * servo);
  ht_config_free(&c);
}

/* pump_open_rad_s: the supply that ht_circuit_open_supply solves for holds the
 * open pump at the asked speed in the integrated world, whatever its loads
 * (the defaults' viscous B, the bench set's quadratic K_quad, both with a
 * constant torque): the algebraic steady state against the integrator. */
static void open_pump_holds_its_speed(void** st) {
  (void)st;
  const double w600 = 600.0 / RPM;
  const struct {
    double B, K, T;
  } loads[] = {{-1.0, 0.0, 0.0}, {0.0, 6.53e-5, 0.0}, {0.004, 3e-5, 0.3}};
  for (size_t i = 0; i < sizeof loads / sizeof loads[0]; ++i) {
    ht_config* c = ht_config_create();
    set(c, "control", 1);
    set(c, "valve", 1);
    set(c, "Q_in_W", 0.0);
    set(c, "u_fan0_V", 0.0);
    if (loads[i].B >= 0) set(c, "B_pump_Nms_rad", loads[i].B);
    set(c, "K_quad_pump_Nms2", loads[i].K);
    set(c, "T_load_pump_Nm", loads[i].T);
    set(c, "pump_open_rad_s", w600);
    ht_world* w = bench(c);
    run(w, 20.0, NULL, NULL);
    assert_true(fabs(sig(w, "pump_omega_rad_s") - w600) < 1e-6 * w600);
    const double ps = sig(w, "p_pump_supply_port_Pa") + sig(w, "p_pump_return_port_Pa");
    if (i == 0) /* the defaults: p_L = B w / D = 589.3 kPa and 302.2 kPa across the poppet */
      assert_true(fabs(ps - 891.5e3) < 0.5e3);
    ht_world_free(&w);
    /* without the key the supply is p_supply_pump_Pa, and the speed is another */
    set(c, "pump_open_rad_s", 0.0);
    w = bench(c);
    run(w, 20.0, NULL, NULL);
    assert_true(fabs(sig(w, "p_pump_supply_port_Pa") + sig(w, "p_pump_return_port_Pa") -
                     key(c, "p_supply_pump_Pa")) < 1e-6 * key(c, "p_supply_pump_Pa"));
    assert_true(fabs(sig(w, "pump_omega_rad_s") - w600) > 0.1 * w600);
    ht_world_free(&w);
    ht_config_free(&c);
  }
  /* bad parameters are refused, not solved */
  ht_circuit_params cp = {0};
  ht_rotor_params rp = {0};
  double ps = -1.0;
  assert_int_equal(ht_circuit_open_supply(&cp, &rp, w600, &ps), HT_EINVAL);
  assert_true(ps == -1.0);
}

typedef struct avg_acc {
  double t0, sum;
  long n;
} avg_acc;

static int avg_cb(ht_world* w, void* u) {
  avg_acc* a = u;
  if (ht_world_time(w) > a->t0 + 1e-9) {
    a->sum += sig(w, "fan_rpm");
    a->n++;
  }
  return 0;
}

/* The mean fan speed over whole PWM periods rises with the duty. */
static void mean_speed_rises_with_duty(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "control", 1);
  set(c, "valve", 1);
  set(c, "fan_assembly_inertia", 1);
  set(c, "Q_in_W", 0.0);
  double prev = -1.0;
  for (double d = 0.0; d <= 1.0 + 1e-9; d += 0.2) {
    set(c, "u_fan0_V", 10.0 * d);
    ht_world* w = bench(c);
    avg_acc a = {50.0, 0.0, 0};
    run(w, 60.0, avg_cb, &a);
    const double mean = a.sum / (double)a.n;
    if (d == 0.0)
      assert_true(mean < 1e-6);
    else
      assert_true(mean > prev + 20.0);
    if (d > 0.0 && d < 1.0) { /* a band, and the mean inside it */
      assert_true(sig(w, "fan_rpm_max") > sig(w, "fan_rpm_min") + 1.0);
      assert_true(mean > sig(w, "fan_rpm_min") && mean < sig(w, "fan_rpm_max"));
    }
    prev = mean;
    ht_world_free(&w);
  }
  ht_config_free(&c);
}

/* Pulse edges are integration stops of their own: with a 0.1 s controller
 * period and a 37 % duty the pulse of period n ends at n + 0.37 s, between
 * samples.  From the opening at the sample t = 1.3 s, the first-order opening
 * and closing laws give the opening at the samples 1.4 s and 1.5 s:
 *   s(1.37) = 1 - (1 - s(1.3)) exp(-0.07/tau_open),
 *   s(t)    = s(1.37) exp(-(t - 1.37)/tau_close)  for t > 1.37.
 * An edge moved to the next sample (1.4 s) would give a different value by
 * about 0.1 (checked below). */
static void pulse_edges_land_on_their_times(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "control", 1);
  set(c, "valve", 1);
  set(c, "fan_assembly_inertia", 1);
  set(c, "period_s", 0.1);
  set(c, "u_fan0_V", 3.7); /* 37 % duty */
  set(c, "Q_in_W", 0.0);
  const double to = key(c, "tau_open_s"), tc = key(c, "tau_close_s");
  ht_world* w = bench(c);
  run(w, 1.3, NULL, NULL);
  const double s13 = sig(w, "s1_fan");
  assert_true(s13 > 0.9 && s13 < 1.0);
  run(w, 1.4, NULL, NULL);
  const double s_off = 1.0 - (1.0 - s13) * exp(-0.07 / to);
  const double e14 = s_off * exp(-0.03 / tc);
  assert_true(fabs(sig(w, "s1_fan") - e14) < 1e-5);
  const double wrong = 1.0 - (1.0 - s13) * exp(-0.1 / to); /* edge at the sample */
  assert_true(fabs(wrong - e14) > 0.05);
  run(w, 1.5, NULL, NULL);
  assert_true(fabs(sig(w, "s1_fan") - s_off * exp(-0.13 / tc)) < 1e-5);
  /* the next pulse starts at 2 s exactly: still shut at 1.9 s, opening at 2.1 s */
  run(w, 1.9, NULL, NULL);
  const double s19 = sig(w, "s1_fan");
  assert_true(fabs(s19 - s_off * exp(-0.53 / tc)) < 1e-5);
  run(w, 2.1, NULL, NULL);
  const double s20 = s19 * exp(-0.1 / tc);
  assert_true(fabs(sig(w, "s1_fan") - (1.0 - (1.0 - s20) * exp(-0.1 / to))) < 1e-5);
  ht_world_free(&w);
  ht_config_free(&c);
}

/* ---- lag ------------------------------------------------------------------ */

typedef struct fourier {
  double w, t0, t1; /* angular frequency; window [t0, t1) */
  double re, im;
  long n;
  const char* signal;
} fourier;

static int fourier_cb(ht_world* w, void* u) {
  fourier* f = u;
  const double t = ht_world_time(w);
  if (t >= f->t0 - 1e-9 && t < f->t1 - 1e-9) {
    const double y = sig(w, f->signal);
    f->re += y * cos(f->w * t);
    f->im -= y * sin(f->w * t);
    f->n++;
  }
  return 0;
}

/* Lag [s] of the fundamental of `signal` behind sin(w t) over [t0, t1) (whole
 * periods), less the half sample of the command's zero-order hold. */
static double lag_of(ht_world* w, const char* signal, double f_Hz, double h, double t0,
                     double t1) {
  fourier f = {2.0 * PI * f_Hz, t0, t1, 0, 0, 0, signal};
  run(w, t1, fourier_cb, &f);
  assert_true(f.n == lround((t1 - t0) / h));
  double phi = -0.5 * PI - atan2(f.im, f.re) - PI * f_Hz * h;
  while (phi <= -0.5 * PI) phi += 2 * PI;
  while (phi > 1.5 * PI) phi -= 2 * PI;
  return phi / f.w;
}

/* Regularized orifice root and its derivative. */
static double g(double dp, double lam) { return dp / pow(dp * dp + lam * lam, 0.25); }
static double dg(double dp, double lam) {
  return (0.5 * dp * dp + lam * lam) / pow(dp * dp + lam * lam, 1.25);
}

/* Time constant of the linearized speed response of a rotor on a stiff line
 * at command u: steady state D p_L = B w, K x g(p_s - p_L) = D w + p_L/R_i
 * (bisection on p_L); with the line stiff, p_L follows
 * (K g dx - D dw)/K_ce, K_ce = K x g'(dp) + 1/R_i, so
 * J dw' = -(B + D^2/K_ce) dw + ...: tau = J/(B + D^2/K_ce). */
static double tau_first_order(const ht_circuit_params* p, double J, double B, double u_V) {
  const double K = p->orifice_scale * p->Cd * p->w_m / sqrt(p->rho_kgm3);
  const double x = p->x_max_m * u_V / p->u_max_V, D = p->D_m3_rad;
  double lo = 0.0, hi = p->p_supply_Pa;
  for (int i = 0; i < 200; ++i) {
    const double pL = 0.5 * (lo + hi);
    const double net = K * x * g(p->p_supply_Pa - pL, p->dp_lam_Pa) - D * (D * pL / B) -
                       pL / p->R_i_Pa_s_m3;
    if (net > 0) lo = pL;
    else hi = pL;
  }
  const double Kce = K * x * dg(p->p_supply_Pa - lo, p->dp_lam_Pa) + 1.0 / p->R_i_Pa_s_m3;
  return J / (B + D * D / Kce);
}

static ht_world* sine_world(const ht_config* c, double J, double amp_V, double f_Hz,
                            double h, ht_circuit_params* cp_out) {
  ht_world* w = ht_world_create();
  ht_rotor_params rp = {.J_kgm2 = J, .B_Nms_rad = key(c, "B_fan_Nms_rad")};
  ht_rotor* r = ht_rotor_add(w, "fan", &rp);
  ht_circuit_params cp = fan_circuit(c, HT_VALVE_SERVO);
  ht_circuit* k = ht_circuit_add(w, "fan", r, &cp);
  assert_non_null(k);
  assert_int_equal(ht_world_bind_rotor(w, HT_ROLE_FAN, r), HT_OK);
  assert_int_equal(ht_world_bind_circuit(w, HT_ROLE_FAN, k), HT_OK);
  ht_controller_params ctl = open_loop(HT_VALVE_SERVO, h);
  ctl.u_fan_amp_V = amp_V;
  ctl.u_sine_freq_Hz = f_Hz;
  assert_int_equal(ht_controller_add(w, &ctl, NULL), HT_OK);
  assert_int_equal(ht_world_schedule(w, "u_fan_V", 0.0, 5.0), HT_OK);
  ht_run_options o;
  ht_run_options_default(&o);
  /* restart CVODE at every sample: carried across the small command steps of
   * the sine, BDF's history delays their effect by about half a sample */
  o.reinit_du_V = 0.0;
  assert_int_equal(ht_world_init(w, &o), HT_OK);
  if (cp_out) *cp_out = cp;
  return w;
}

/* A single rotor on a stiff line has a first-order speed response: the lag of
 * its speed behind a small sine on the command is atan(w tau)/w, with tau from
 * the linearized steady state.  Checked at three frequencies. */
static void lag_first_order_atan(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  const double J = 0.045, h = 1e-3;
  const double f_Hz[] = {0.5, 1.0, 2.0};
  for (int i = 0; i < 3; ++i) {
    ht_circuit_params cp;
    ht_world* w = sine_world(c, J, 0.05, f_Hz[i], h, &cp);
    const double tau = tau_first_order(&cp, J, key(c, "B_fan_Nms_rad"), 5.0);
    assert_true(tau > 0.05 && tau < 0.5);
    const double T = 1.0 / f_Hz[i], t0 = T * ceil(12.0 * tau / T);
    const double lag = lag_of(w, "fan_rpm", f_Hz[i], h, t0, t0 + 2.0 * T);
    const double om = 2.0 * PI * f_Hz[i], expect = atan(om * tau) / om;
    if (fabs(lag - expect) > 2e-3 * expect)
      fail_msg("f = %g Hz: lag %.6f s, atan(w tau)/w = %.6f s (tau = %.6f s)", f_Hz[i], lag,
               expect, tau);
    ht_world_free(&w);
  }
  ht_config_free(&c);
}

/* The lag grows with the rotor inertia: on the stiff line (first order) and on
 * the thesis bench's line (V_t = 36.9 L, second order). */
static void lag_grows_with_J(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  const double h = 1e-3;
  double prev = 0.0;
  const double Js[] = {0.005, 0.02, 0.08};
  for (int i = 0; i < 3; ++i) {
    ht_world* w = sine_world(c, Js[i], 0.05, 1.0, h, NULL);
    const double lag = lag_of(w, "fan_rpm", 1.0, h, 10.0, 12.0);
    assert_true(lag > prev + 0.005);
    prev = lag;
    ht_world_free(&w);
  }
  prev = 0.0;
  set(c, "control", 1);
  set(c, "period_s", h);
  set(c, "u_fan0_V", 5.0);
  set(c, "u_fan_amp_V", 3.0);
  set(c, "Q_in_W", 0.0);
  const double Jb[] = {key(c, "J_fan_kgm2"), 0.01, 0.1319};
  for (int i = 0; i < 3; ++i) {
    set(c, "J_fan_kgm2", Jb[i]);
    ht_world* w = bench(c);
    const double lag = lag_of(w, "fan_rpm", 1.0, h, 38.0, 40.0);
    assert_true(lag > prev + 0.01);
    prev = lag;
    ht_world_free(&w);
  }
  ht_config_free(&c);
}

/* The command-line program's `lag` agrees with the analytic first-order lag on
 * the same stiff line (bench parameters, J = 0.045 kg.m^2). */
static void cli_lag_matches_first_order(void** st) {
  (void)st;
  const char* cli = getenv("HT_CLI");
  if (!cli || !*cli) skip();
  char cmd[4096];
  snprintf(cmd, sizeof cmd,
           "'%s' lag --actuator fan --set V_t_fan_m3=1e-6 --set beta_Pa=1e10 "
           "--set J_fan_kgm2=0.045 --amplitude-V 0.05 --json",
           cli);
  FILE* p = popen(cmd, "r");
  assert_non_null(p);
  char out[1024] = "";
  size_t n = fread(out, 1, sizeof out - 1, p);
  out[n] = '\0';
  assert_int_equal(pclose(p), 0);
  const char* k = strstr(out, "\"lag_s\": ");
  assert_non_null(k);
  const double lag = strtod(k + 9, NULL);
  ht_config* c = ht_config_create();
  ht_circuit_params cp = fan_circuit(c, HT_VALVE_SERVO);
  cp.beta_Pa = 1e10;
  const double tau = tau_first_order(&cp, 0.045, key(c, "B_fan_Nms_rad"), 5.0);
  const double om = 2.0 * PI, expect = atan(om * tau) / om;
  if (fabs(lag - expect) > 2e-3 * expect)
    fail_msg("hydrotherm lag: %.6f s, atan(w tau)/w = %.6f s", lag, expect);
  ht_config_free(&c);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(duty0_fan_spins_down),
      cmocka_unit_test(duty100_equals_servo_fully_open),
      cmocka_unit_test(open_pump_holds_its_speed),
      cmocka_unit_test(mean_speed_rises_with_duty),
      cmocka_unit_test(pulse_edges_land_on_their_times),
      cmocka_unit_test(lag_first_order_atan),
      cmocka_unit_test(lag_grows_with_J),
      cmocka_unit_test(cli_lag_matches_first_order),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
