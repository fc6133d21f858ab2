/* test_pid.c -- the discrete PID law of plugin/pid.h (eq. 2.37, Figure D.2).
 *
 * Expected values come from the control law itself, worked out here:
 *   u = clamp(K_f (I + K_P e + K_D d), u_min, u_max),  e = error_scale (T - T_ref),
 *   I = integral of K_I e held in [int_min, int_max],
 *   d = de/dt through the unity-gain low pass a / (s + a): for a ramp e = r t
 *       d(t) = r (1 - exp(-a t)), up to the O(a dt) error of sampling.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include "pid.h"
#include "rig.h"

#define PI 3.14159265358979323846

/* A controller with only the term under test switched on. */
static ht_controller_params base(void) {
  ht_controller_params p = {.mode = HT_CONTROL_PID, .valve = HT_VALVE_SERVO, .period_s = 0.01,
                            .K_f_fan = 1.0, .K_f_pump = 1.0, .K_P = 0.0, .K_I = 0.0, .K_D = 0.0,
                            .deriv_pole_rad_s = 0.6, .error_scale = 1.0, .int_min = -1e9,
                            .int_max = 1e9, .u_min_fan_V = -1e9, .u_min_pump_V = -1e9,
                            .u_max_V = 1e9, .T_ref_offset_K = 322.0, .T_ref_amplitude_K = 0.0,
                            .T_ref_period_s = 300.0, .pwm_freq_Hz = 1.0};
  return p;
}

static double rel(double a, double b) { return fabs(a - b) / fabs(b); }

static void test_proportional(void** st) {
  (void)st;
  ht_controller_params p = base();
  p.K_P = 0.65;
  ht_pid_state s = {0};
  ht_pid_out o;
  const double errs[] = {2.0, -1.5, 0.0, 7.25, 7.25};
  for (size_t i = 0; i < 5; ++i) {
    ht_pid_step(&p, &s, 322.0 + errs[i], 322.0, &o);
    assert_true(fabs(o.e - errs[i]) < 1e-12);
    assert_true(fabs(o.u_fan_V - 0.65 * errs[i]) < 1e-12);
    assert_true(fabs(o.u_pump_V - 0.65 * errs[i]) < 1e-12);
  }
  /* the error is measured against the reference passed in, sign: hot is positive */
  ht_pid_step(&p, &s, 320.0, 322.0, &o);
  assert_true(o.e < 0.0);
}

/* The first sample has no derivative kick: d = 0 whatever the error. */
static void test_no_first_kick(void** st) {
  (void)st;
  ht_controller_params p = base();
  p.K_D = 1.1;
  ht_pid_state s = {0};
  ht_pid_out o;
  ht_pid_step(&p, &s, 340.0, 322.0, &o);
  assert_true(o.deriv == 0.0);
  assert_true(o.u_fan_V == 0.0);
}

/* Integrator: forward Euler of K_I e, then held in [int_min, int_max]. */
static void test_integrator_and_windup(void** st) {
  (void)st;
  ht_controller_params p = base();
  p.K_I = 0.025;
  p.int_min = 0.0;
  p.int_max = 25.0;
  ht_pid_state s = {0};
  ht_pid_out o;
  /* constant error 2 K for 10 s: I = K_I e t = 0.5 V */
  for (int k = 0; k < 1000; ++k) ht_pid_step(&p, &s, 324.0, 322.0, &o);
  assert_true(rel(o.u_fan_V, 0.025 * 2.0 * 10.0) < 1e-9);
  /* a long hot spell winds the integrator up to int_max and no further */
  for (int k = 0; k < 200000; ++k) ht_pid_step(&p, &s, 350.0, 322.0, &o);
  assert_true(s.integ == 25.0);
  assert_true(o.u_fan_V == 25.0);
  /* ... so it leaves the limit at once when the error turns: one sample of
   * -1 K takes off exactly K_I * 1 * dt (no stored windup) */
  ht_pid_step(&p, &s, 321.0, 322.0, &o);
  assert_true(fabs(s.integ - (25.0 - 0.025 * 0.01)) < 1e-12);
  /* cold for a long time (warm-up): held at the lower saturation int_min */
  for (int k = 0; k < 200000; ++k) ht_pid_step(&p, &s, 300.0, 322.0, &o);
  assert_true(s.integ == 0.0);
  /* and rises from it as soon as the engine is above the reference */
  ht_pid_step(&p, &s, 323.0, 322.0, &o);
  assert_true(fabs(s.integ - 0.025 * 1.0 * 0.01) < 1e-15);
}

/* Derivative through a/(s+a) on a ramp e = r t: d(t) = r (1 - exp(-a t)), which
 * settles to r with time constant 1/a.  Sampling at dt adds a relative error
 * of order a dt / 2 (half a sample of delay); it must vanish as dt -> 0. */
static double ramp_error(double dt, double a, double r, double t_check, double t_end,
                         double* d_check) {
  ht_controller_params p = base();
  p.period_s = dt;
  p.deriv_pole_rad_s = a;
  p.K_D = 1.0;
  ht_pid_state s = {0};
  ht_pid_out o;
  const long n_check = lround(t_check / dt), n_end = lround(t_end / dt);
  *d_check = NAN;
  for (long k = 0; k <= n_end; ++k) {
    const double t = k * dt;
    ht_pid_step(&p, &s, 322.0 + r * t, 322.0, &o);
    assert_true(fabs(o.u_fan_V - o.deriv) < 1e-12); /* K_D = 1: u is d */
    if (k == n_check) *d_check = o.deriv;
  }
  return o.deriv;
}

static void test_derivative_filter(void** st) {
  (void)st;
  const double a = 0.6, r = 0.05; /* K/s */
  double d_tau, d_tau_fine;
  const double d_end = ramp_error(0.01, a, r, 1.0 / a, 30.0 / a, &d_tau);
  const double d_end_fine = ramp_error(0.001, a, r, 1.0 / a, 30.0 / a, &d_tau_fine);
  print_message("ramp r = %g: d(inf) = %.6g (dt 0.01), %.6g (dt 0.001); d(1/a) = %.6g, %.6g; "
                "r (1 - 1/e) = %.6g\n",
                r, d_end, d_end_fine, d_tau, d_tau_fine, r * (1.0 - exp(-1.0)));
  /* settles to r (unity gain) */
  assert_true(rel(d_end, r) < a * 0.01);
  assert_true(rel(d_end_fine, r) < a * 0.001);
  /* time constant 1/a: 63.2 % of the way at t = 1/a */
  assert_true(rel(d_tau, r * (1.0 - exp(-1.0))) < a * 0.01);
  assert_true(rel(d_tau_fine, r * (1.0 - exp(-1.0))) < a * 0.001);
  /* and 95 % at 3/a, not yet at 2/a */
  double d3, d2;
  ramp_error(0.001, a, r, 3.0 / a, 3.0 / a, &d3);
  ramp_error(0.001, a, r, 2.0 / a, 2.0 / a, &d2);
  assert_true(rel(d3, r * (1.0 - exp(-3.0))) < a * 0.001);
  assert_true(d2 < 0.95 * r);
  /* a constant error has no derivative once the filter has settled */
  ht_controller_params p = base();
  p.K_D = 1.0;
  ht_pid_state s = {0};
  ht_pid_out o;
  ht_pid_step(&p, &s, 322.0, 322.0, &o);
  ht_pid_step(&p, &s, 323.0, 322.0, &o); /* a 1 K step: d jumps by a * 1 */
  assert_true(rel(o.deriv, 0.6) < 1e-12);
  for (int k = 0; k < 10000; ++k) ht_pid_step(&p, &s, 323.0, 322.0, &o);
  assert_true(fabs(o.deriv) < 1e-12);
}

/* The bench's derivative filter is Figure D.2's block num/(den1 s + den0) =
 * 0.6/(0.6 s + 0.6) after du/dt: unity gain num/den0 = 1, pole den0/den1 =
 * 1 rad/s.  A unit error step at sample 1 gives the filtered derivative of
 * s/(s + a) applied to the step: d(t) = a e^(-a t), sampled exactly by the
 * law's discretization.  The pole read off its decay and its first value
 * must be the block's, with the thesis bench's default parameters. */
static void test_derivative_pole_figure_D2(void** st) {
  (void)st;
  const double num = 0.6, den1 = 0.6, den0 = 0.6; /* Figure D.2, Transfer Fcn4 */
  const double pole = den0 / den1, gain = num / den0;
  ht_config* c = ht_config_create();
  ht_controller_params p;
  ht_bench_controller_params(c, &p);
  ht_config_free(&c);
  assert_true(fabs(p.deriv_pole_rad_s - pole) < 1e-15);
  /* only the derivative path, on the error in degF */
  p.K_P = 0.0;
  p.K_I = 0.0;
  p.K_D = 1.0;
  p.K_f_fan = 1.0;
  p.u_min_fan_V = -1e9;
  p.u_max_V = 1e9;
  ht_pid_state s = {0};
  ht_pid_out o;
  ht_pid_step(&p, &s, 322.0, 322.0, &o); /* settled at zero error */
  const double E = 1.0 / p.error_scale;  /* a 1 degF step */
  ht_pid_step(&p, &s, 322.0 + E, 322.0, &o);
  const double d0 = o.deriv;
  assert_true(rel(d0, pole * gain * 1.0) < 1e-12); /* a E at the step */
  const double dt = p.period_s;
  const int ns[] = {10, 100, 300};
  int k = 0;
  for (int j = 0; j < 3; ++j) {
    for (; k < ns[j]; ++k) ht_pid_step(&p, &s, 322.0 + E, 322.0, &o);
    const double t = ns[j] * dt;
    assert_true(rel(o.deriv, d0 * exp(-pole * t)) < 1e-9);
    const double a_fit = -log(o.deriv / d0) / t;
    if (fabs(a_fit - pole) > 1e-9) fail_msg("pole %.12g rad/s at t = %g s, Figure D.2: %g", a_fit, t, pole);
  }
}

/* Clamps: fan floor 0 (off), pump floor u_min_pump (its minimum speed), ceiling 10 V. */
static void test_output_clamps(void** st) {
  (void)st;
  ht_controller_params p = base();
  p.K_P = 0.65;
  p.u_min_fan_V = 0.0;
  p.u_min_pump_V = 1.63;
  p.u_max_V = 10.0;
  ht_pid_state s = {0};
  ht_pid_out o;
  ht_pid_step(&p, &s, 300.0, 322.0, &o); /* cold: raw negative */
  assert_true(o.raw < 0.0);
  assert_true(o.u_fan_V == 0.0);
  assert_true(o.u_pump_V == 1.63);
  ht_pid_step(&p, &s, 322.0 + 1.0 / 0.65, 322.0, &o); /* raw = 1 V */
  assert_true(fabs(o.u_fan_V - 1.0) < 1e-12);
  assert_true(o.u_pump_V == 1.63);
  ht_pid_step(&p, &s, 322.0 + 5.0 / 0.65, 322.0, &o); /* raw = 5 V: between the clamps */
  assert_true(fabs(o.u_fan_V - 5.0) < 1e-12);
  assert_true(fabs(o.u_pump_V - 5.0) < 1e-12);
  ht_pid_step(&p, &s, 400.0, 322.0, &o); /* very hot */
  assert_true(o.u_fan_V == 10.0);
  assert_true(o.u_pump_V == 10.0);
}

/* Intensity factors scale each actuator's share of the same PID output. */
static void test_intensity_factors(void** st) {
  (void)st;
  ht_controller_params p = base();
  p.K_P = 1.0;
  p.K_f_fan = 0.4;
  p.K_f_pump = 0.25;
  ht_pid_state s = {0};
  ht_pid_out o;
  ht_pid_step(&p, &s, 330.0, 322.0, &o);
  assert_true(fabs(o.raw - 8.0) < 1e-12);
  assert_true(fabs(o.u_fan_V - 3.2) < 1e-12);
  assert_true(fabs(o.u_pump_V - 2.0) < 1e-12);
  /* with the clamps on, a larger factor saturates first */
  p.u_max_V = 10.0;
  ht_pid_step(&p, &s, 352.0, 322.0, &o); /* raw 30: fan 12 -> 10, pump 7.5 */
  assert_true(o.u_fan_V == 10.0);
  assert_true(fabs(o.u_pump_V - 7.5) < 1e-12);
}

/* The bench ran in degF: with error_scale 1.8 a 1 K error is 1.8 error units. */
static void test_error_scale(void** st) {
  (void)st;
  ht_controller_params p = base();
  p.K_P = 0.65;
  p.K_I = 0.025;
  p.error_scale = 1.8;
  ht_pid_state s = {0};
  ht_pid_out o;
  ht_pid_step(&p, &s, 323.0, 322.0, &o);
  assert_true(fabs(o.e - 1.8) < 1e-12);
  assert_true(fabs(o.raw - (0.65 * 1.8 + 0.025 * 1.8 * 0.01)) < 1e-12);
  /* the derivative sees the scaled error too: a ramp of 1 K/s is 1.8 degF/s */
  p.K_P = 0.0;
  p.K_I = 0.0;
  p.K_D = 1.0;
  ht_pid_state s2 = {0};
  for (int k = 0; k <= 10000; ++k) ht_pid_step(&p, &s2, 322.0 + 0.01 * k, 322.0, &o);
  assert_true(rel(o.deriv, 1.8) < 0.6 * 0.01);
}

/* T_ref(t) = offset + amplitude sin(2 pi t / period) (Table 4.3's sine tests). */
static void test_reference_sine(void** st) {
  (void)st;
  ht_controller_params p = base();
  p.T_ref_offset_K = 322.0;
  p.T_ref_amplitude_K = 1.11;
  p.T_ref_period_s = 300.0;
  assert_true(fabs(ht_pid_reference(&p, 0.0) - 322.0) < 1e-12);
  assert_true(fabs(ht_pid_reference(&p, 75.0) - 323.11) < 1e-12);
  assert_true(fabs(ht_pid_reference(&p, 150.0) - 322.0) < 1e-12);
  assert_true(fabs(ht_pid_reference(&p, 225.0) - 320.89) < 1e-12);
  assert_true(fabs(ht_pid_reference(&p, 300.0 + 75.0) - 323.11) < 1e-12);
  assert_true(fabs(ht_pid_reference(&p, 50.0) - (322.0 + 1.11 * sin(PI / 3.0))) < 1e-12);
  /* amplitude 0: a fixed set point */
  p.T_ref_amplitude_K = 0.0;
  for (double t = 0.0; t < 1000.0; t += 37.0) assert_true(ht_pid_reference(&p, t) == 322.0);
}

/* Two controllers with their own state do not interfere (no hidden state). */
static void test_state_is_callers(void** st) {
  (void)st;
  ht_controller_params p = base();
  p.K_I = 1.0;
  p.K_D = 1.0;
  ht_pid_state a = {0}, b = {0};
  ht_pid_out oa, ob, oa2;
  ht_pid_step(&p, &a, 330.0, 322.0, &oa);
  ht_pid_step(&p, &b, 310.0, 322.0, &ob);
  ht_pid_state a2 = {0};
  ht_pid_step(&p, &a2, 330.0, 322.0, &oa2);
  assert_true(oa.u_fan_V == oa2.u_fan_V);
  assert_true(a.integ == a2.integ && a.filt == a2.filt);
}

/* The PWM poppet drive's first pulse for an open-loop duty (10 V = 100 %):
 * its on-time over the first period, from the drive's own edges. */
static double first_pulse(double duty, double min_pulse_s, int min_floor, double duty_step) {
  ht_controller_params p = base();
  p.mode = HT_CONTROL_OPEN_LOOP;
  p.valve = HT_VALVE_POPPET;
  p.pwm_min_pulse_s = min_pulse_s;
  p.pwm_min_floor = min_floor;
  p.pwm_duty_step = duty_step;
  p.duty_pump = 1.0;
  p.u_full_V = 10.0;
  const ht_step u[] = {{0.0, 10.0 * duty}};
  const ht_controller_schedules sc = {.n_u_fan = 1, .u_fan = u};
  ht_controller c;
  assert_int_equal(ht_controller_create(&p, &sc, &c), HT_OK);
  double x[16];
  assert_true(c.ops->state_size(c.content) <= 16);
  c.ops->reset(c.content, x);
  ht_actuators a = {0};
  ht_sensors s = {0};
  double on = 0.0, t_on = NAN;
  for (int k = 0; k < 100; ++k) { /* the first 1 s period, 0.01 s samples */
    const double t = 0.01 * k;
    assert_int_equal(ht_controller_sample(&c, x, t, &s, 10.0, &a), 0);
    if (a.poppet[0] && isnan(t_on)) t_on = t;
    if (!a.poppet[0] && !isnan(t_on)) on += t - t_on, t_on = NAN;
    double te = c.ops->next_event(c.content, x, t + 0.01);
    while (te < t + 0.01) {
      c.ops->event(c.content, x, te, &a);
      if (a.poppet[0] && isnan(t_on)) t_on = te;
      if (!a.poppet[0] && !isnan(t_on)) on += te - t_on, t_on = NAN;
      te = c.ops->next_event(c.content, x, t + 0.01);
    }
  }
  if (!isnan(t_on)) on += 1.0 - t_on;
  ht_controller_free(&c);
  return on;
}

/* The shortest pulse: a duty whose pulse would be shorter gives none
 * (pwm_min_floor 0, skipped) or the shortest pulse (pwm_min_floor 1); a
 * longer one is its own length either way; a zero duty gives none. */
static void test_pwm_min_pulse_floor(void** st) {
  (void)st;
  assert_true(fabs(first_pulse(0.3, 0.0, 0, 0.0) - 0.3) < 1e-9);
  assert_true(first_pulse(0.02, 0.1, 0, 0.0) == 0.0);
  assert_true(fabs(first_pulse(0.02, 0.1, 1, 0.0) - 0.1) < 1e-9);
  assert_true(fabs(first_pulse(0.3, 0.1, 0, 0.0) - 0.3) < 1e-9);
  assert_true(fabs(first_pulse(0.3, 0.1, 1, 0.0) - 0.3) < 1e-9);
  assert_true(first_pulse(0.0, 0.1, 1, 0.0) == 0.0);
}

/* The duty resolution: the pulse is the duty rounded to the nearest step. */
static void test_pwm_duty_step(void** st) {
  (void)st;
  assert_true(fabs(first_pulse(0.234, 0.0, 0, 0.0) - 0.234) < 1e-9);
  assert_true(fabs(first_pulse(0.234, 0.0, 0, 0.05) - 0.25) < 1e-9);
  assert_true(fabs(first_pulse(0.22, 0.0, 0, 0.05) - 0.2) < 1e-9);
  assert_true(first_pulse(0.02, 0.0, 0, 0.05) == 0.0); /* rounds to no pulse */
  assert_true(fabs(first_pulse(0.99, 0.0, 0, 0.05) - 1.0) < 1e-9);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_proportional),
      cmocka_unit_test(test_no_first_kick),
      cmocka_unit_test(test_integrator_and_windup),
      cmocka_unit_test(test_derivative_filter),
      cmocka_unit_test(test_derivative_pole_figure_D2),
      cmocka_unit_test(test_output_clamps),
      cmocka_unit_test(test_intensity_factors),
      cmocka_unit_test(test_error_scale),
      cmocka_unit_test(test_reference_sine),
      cmocka_unit_test(test_state_is_callers),
      cmocka_unit_test(test_pwm_min_pulse_floor),
      cmocka_unit_test(test_pwm_duty_step),
  };
  return cmocka_run_group_tests_name("pid", tests, NULL, NULL);
}
