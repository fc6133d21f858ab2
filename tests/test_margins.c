/* test_margins.c -- stability margins (ht_sampled_loop_margins,
 * hydrotherm_linear.h; ht_scenario_margins, hydrotherm_control.h) and the
 * command delay they are checked with (command_delay_s).
 *
 * The analytic loop: a first-order plant G(s) = K e^{-theta s}/(tau s + 1)
 * under a PI law C(s) = Kp + Ki/s.  By hand:
 *   |L(jw)|^2 = K^2 (Kp^2 w^2 + Ki^2) / (w^2 (1 + w^2 tau^2)) = 1
 *   <=> tau^2 w^4 + (1 - K^2 Kp^2) w^2 - K^2 Ki^2 = 0, a quadratic in w^2;
 *   arg L(jw) = -w theta - atan(Ki/(w Kp)) - atan(w tau),
 *   PM = 180 deg + arg L(jw_c), DM = PM/w_c, and the phase crossover w_180
 *   where arg L = -180 deg (a scalar equation, solved here by bisection of
 *   that formula), GM = -20 log10 |L(j w_180)|.
 * The library analyses the loop sampled at h (ZOH plant, the PI as the
 * bench's discrete integrator, the delay as theta/h samples), so it must
 * agree to what sampling adds: a zero-order hold delays by h/2, so the delay
 * margin is the continuous one less h/2 to within a sample, and with the
 * command moved only every `hold` samples, less hold h/2. */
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
#include "hydrotherm/hydrotherm_linear.h"

#define PI HT_TEST_PI

typedef struct pi_loop {
  double K, tau, Kp, Ki, theta, h;
  int d; /* theta / h */
  double *Ad, *Bd, *Cd;
  double Ac, Bc, Cc, Dc, Ec;
  ht_sampled_loop L;
} pi_loop;

/* the sampled loop: x = [x_plant; s_1 .. s_d] (the input's last d samples) */
static void pi_make(pi_loop* p, double K, double tau, double Kp, double Ki, double theta, double h, int hold) {
  p->K = K, p->tau = tau, p->Kp = Kp, p->Ki = Ki, p->theta = theta, p->h = h;
  p->d = (int)lround(theta / h);
  const int n = 1 + p->d;
  p->Ad = calloc((size_t)(n * n), sizeof(double));
  p->Bd = calloc((size_t)n, sizeof(double));
  p->Cd = calloc((size_t)n, sizeof(double));
  const double a = exp(-h / tau), b = K * (1.0 - a);
  p->Ad[0] = a;
  if (p->d == 0) {
    p->Bd[0] = b;
  } else {
    p->Ad[0 * n + p->d] = b; /* x+ = a x + b s_d */
    p->Bd[1] = 1.0;           /* s_1+ = u */
    for (int i = 2; i <= p->d; ++i) p->Ad[i * n + (i - 1)] = 1.0;
  }
  p->Cd[0] = 1.0;
  /* PI on e = y (reference 0): I+ = I + Ki h e, u = -(Kp e + I+) */
  p->Ac = 1.0, p->Bc = Ki * h, p->Cc = -1.0, p->Dc = -(Kp + Ki * h), p->Ec = 0.0;
  p->L = (ht_sampled_loop){.nx = n, .nu = 1, .ny = 1, .nq = 1, .Ad = p->Ad, .Bd = p->Bd, .Cd = p->Cd,
                           .Dd = NULL, .Ac = &p->Ac, .Bc = &p->Bc, .Cc = &p->Cc, .Dc = &p->Dc,
                           .Ec = &p->Ec, .h_s = h, .hold = hold};
}
static void pi_free(pi_loop* p) {
  free(p->Ad);
  free(p->Bd);
  free(p->Cd);
}

/* the hand-computed continuous margins */
static double phase_c(const pi_loop* p, double w) {
  return -w * p->theta - atan(p->Ki / (w * p->Kp)) - atan(w * p->tau);
}
static double mag_c(const pi_loop* p, double w) {
  return p->K * sqrt(p->Kp * p->Kp + p->Ki * p->Ki / (w * w)) / sqrt(1.0 + w * w * p->tau * p->tau);
}
static void margins_c(const pi_loop* p, double* wc, double* pm_deg, double* dm, double* w180, double* gm_dB) {
  const double K2 = p->K * p->K, t2 = p->tau * p->tau, bq = 1.0 - K2 * p->Kp * p->Kp;
  *wc = sqrt((-bq + sqrt(bq * bq + 4.0 * t2 * K2 * p->Ki * p->Ki)) / (2.0 * t2));
  const double pm = PI + phase_c(p, *wc);
  *pm_deg = pm * 180.0 / PI;
  *dm = pm / *wc;
  double lo = *wc, hi = 1e3; /* the phase falls monotonically through -180 deg above w_c */
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    if (phase_c(p, mid) > -PI)
      lo = mid;
    else
      hi = mid;
  }
  *w180 = 0.5 * (lo + hi);
  *gm_dB = -20.0 * log10(mag_c(p, *w180));
}

/* K 2, tau 10 s, Kp 1, Ki 0.5 /s, a 0.5 s delay, h 10 ms: w_c 0.3408 rad/s,
 * PM 41.0 deg, DM 2.10 s (2.60 s without the delay), w_180 about 1.9 rad/s */
static void test_pi_first_order_by_hand(void** st) {
  (void)st;
  pi_loop p;
  pi_make(&p, 2.0, 10.0, 1.0, 0.5, 0.5, 0.01, 1);
  double wc, pm, dm, w180, gm;
  margins_c(&p, &wc, &pm, &dm, &w180, &gm);
  /* the same by hand with the hold's h/2 in the delay */
  double wch, pmh, dmh, w180h, gmh;
  p.theta += 0.5 * p.h;
  margins_c(&p, &wch, &pmh, &dmh, &w180h, &gmh);
  p.theta -= 0.5 * p.h;
  ht_margins m;
  char err[256] = "";
  assert_int_equal(ht_sampled_loop_margins(&p.L, 0, &m, err, sizeof err), HT_OK);
  print_message("with h/2: wc %.6g PM %.4g DM %.5g w180 %.5g GM %.4g dB\n", wch, pmh, dmh, w180h, gmh);
  print_message("by hand: wc %.6g PM %.4g DM %.5g w180 %.5g GM %.4g dB; sampled: wc %.6g PM %.4g DM %.5g w180 %.5g GM %.4g dB (%d crossovers)\n",
                wc, pm, dm, w180, gm, m.wc_rad_s, m.pm_deg, m.dm_s, m.w180_rad_s, m.gm_dB, m.crossovers);
  assert_true(m.stable);
  assert_int_equal(m.crossovers, 1);
  assert_true(fabs(wc - 0.34077) < 1e-4); /* the quadratic's root, as in the comment */
  /* the hold adds h/2 of delay: within one sample of DM - h/2 */
  assert_true(fabs(m.dm_s - (dm - 0.5 * p.h)) < 0.5 * p.h);
  assert_true(fabs(m.wc_rad_s - wc) < 1e-3 * wc);
  assert_true(fabs(m.pm_deg - pm) < m.wc_rad_s * p.h * 180.0 / PI);
  assert_true(fabs(m.w180_rad_s - w180h) < 1e-3 * w180h);
  assert_true(fabs(m.gm_dB - gmh) < 0.05);
  /* one input: all together is the same loop */
  ht_margins b;
  assert_int_equal(ht_sampled_loop_margins(&p.L, -1, &b, err, sizeof err), HT_OK);
  assert_true(fabs(b.dm_s - m.dm_s) < 1e-9 * m.dm_s && fabs(b.wc_rad_s - m.wc_rad_s) < 1e-9 * m.wc_rad_s);
  /* L(j w_c) on the unit circle */
  double re, im;
  assert_int_equal(ht_sampled_loop_response(&p.L, 0, m.wc_rad_s, &re, &im), HT_OK);
  assert_true(fabs(hypot(re, im) - 1.0) < 1e-9);
  pi_free(&p);
}

/* The command moved every 20 samples (T = 0.2 s) and held: the hold delays
 * by T/2, so the delay margin is DM - T/2, to within a sample (and to the
 * first order in w_c T = 0.07). */
static void test_pi_held_command(void** st) {
  (void)st;
  pi_loop p;
  pi_make(&p, 2.0, 10.0, 1.0, 0.5, 0.5, 0.01, 20);
  double wc, pm, dm, w180, gm;
  margins_c(&p, &wc, &pm, &dm, &w180, &gm);
  ht_margins m;
  char err[256] = "";
  assert_int_equal(ht_sampled_loop_margins(&p.L, 0, &m, err, sizeof err), HT_OK);
  const double T = 20 * p.h;
  print_message("held: DM %.5g s against %.5g - T/2 = %.5g s\n", m.dm_s, dm, dm - 0.5 * T);
  assert_true(m.stable);
  assert_true(fabs(m.dm_s - (dm - 0.5 * T)) < p.h + 0.1 * T * wc * T);
  pi_free(&p);
}

/* A delay beyond the margin (3 s > 2.60 s): the nominal loop is unstable and
 * its phase margin negative. */
static void test_pi_beyond_the_margin(void** st) {
  (void)st;
  pi_loop p;
  pi_make(&p, 2.0, 10.0, 1.0, 0.5, 3.0, 0.05, 1);
  ht_margins m;
  char err[256] = "";
  assert_int_equal(ht_sampled_loop_margins(&p.L, 0, &m, err, sizeof err), HT_OK);
  print_message("3 s delay: stable %d, PM %.4g deg\n", m.stable, m.pm_deg);
  assert_false(m.stable);
  assert_true(m.pm_deg < 0);
  pi_free(&p);
}

/* command_delay_s: an open-loop step (step_8V: both valves 0/2 -> 8 V at
 * 300 s) with a 3 s delay is the undelayed run shifted by exactly 3 s (300
 * samples): the fan (which the warm-up's heat does not drive) to the
 * solver's tolerance, the valve commands exactly; up to the step the runs are
 * the same bit for bit.  Shifted by one sample more or less it is not. */
typedef struct rec {
  double* fan;
  double* u;
  int n, cap;
} rec;
static int rec_cb(ht_world* w, void* user) {
  rec* r = user;
  if (r->n < r->cap) {
    r->fan[r->n] = sig(w, "fan_rpm");
    r->u[r->n] = sig(w, "u_fan_V");
    r->n++;
  }
  return 0;
}
static void run_step(double delay, rec* r) {
  ht_config* c = ht_config_create();
  char err[512] = "";
  if (ht_config_load_yaml(c, "examples/thesis/step_8V.yaml", err, sizeof err) != HT_OK) fail_msg("%s", err);
  set(c, "command_delay_s", delay);
  ht_world* w = ht_world_create();
  if (ht_scenario_build(w, c, NULL, NULL, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  assert_int_equal(ht_world_run(w, 400.0, rec_cb, r), HT_OK);
  ht_world_free(&w);
  ht_config_free(&c);
}
static void test_command_delay_shifts_a_step(void** st) {
  (void)st;
  enum { CAP = 40001, SHIFT = 300 };
  rec a = {calloc(CAP, sizeof(double)), calloc(CAP, sizeof(double)), 0, CAP};
  rec b = {calloc(CAP, sizeof(double)), calloc(CAP, sizeof(double)), 0, CAP};
  run_step(0.0, &a);
  run_step(3.0, &b);
  assert_int_equal(a.n, CAP);
  assert_int_equal(b.n, CAP);
  double dfan = 0, du = 0, dpre = 0, doff[2] = {0, 0};
  for (int i = 0; i + SHIFT < CAP; ++i) {
    dfan = fmax(dfan, fabs(a.fan[i] - b.fan[i + SHIFT]));
    du = fmax(du, fabs(a.u[i] - b.u[i + SHIFT]));
    if (i + SHIFT + 1 < CAP) doff[0] = fmax(doff[0], fabs(a.fan[i] - b.fan[i + SHIFT + 1]));
    if (i + SHIFT - 1 >= 0) doff[1] = fmax(doff[1], fabs(a.fan[i] - b.fan[i + SHIFT - 1]));
  }
  for (int i = 0; i < 30000; ++i) dpre = fmax(dpre, fabs(a.fan[i] - b.fan[i]) + fabs(a.u[i] - b.u[i]));
  print_message("3 s delay: fan shifted by 300 samples off by %.3g rpm (299: %.3g, 301: %.3g), commands %.3g V\n",
                dfan, doff[1], doff[0], du);
  assert_true(dpre == 0.0);
  assert_true(du == 0.0);
  assert_true(dfan < 1e-3);  /* of about 950 rpm */
  assert_true(doff[0] > 1.0 && doff[1] > 1.0);
  free(a.fan); free(a.u); free(b.fan); free(b.u);
}

/* The refusals: a poppet scenario, a loop with hold 0, a negative delay. */
static void test_refusals(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "valve", 1.0);
  ht_law_margins r;
  char err[512] = "";
  assert_int_equal(ht_scenario_margins(c, NULL, &r, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "poppet"));
  ht_config_free(&c);
  pi_loop p;
  pi_make(&p, 2.0, 10.0, 1.0, 0.5, 0.0, 0.01, 1);
  p.L.hold = 0;
  ht_margins m;
  assert_int_equal(ht_sampled_loop_margins(&p.L, 0, &m, err, sizeof err), HT_EINVAL);
  pi_free(&p);
  ht_world* w = ht_world_create();
  assert_int_equal(ht_world_set_command_delay(w, -1.0), HT_EINVAL);
  assert_non_null(strstr(ht_world_errmsg(w), "expected >= 0"));
  ht_world_free(&w);
}

/* The default keys on the thesis bench: every loop of every law on Test 1
 * (each valve broken with the other loop closed, and both delayed together)
 * has a delay margin of at least 10 s, and the nominal loop is stable.  With
 * the commands' cost scale lq_weight_u_V at 1 V the pump loops of the LQI
 * and the MPC had 2.9 and 3.4 s. */
static void test_default_margins_at_least_10s(void** st) {
  (void)st;
  for (int law = 0; law < 3; ++law) {
    ht_config* c = ht_config_create();
    char err[512] = "";
    if (ht_config_load_yaml(c, "examples/thesis/test01.yaml", err, sizeof err) != HT_OK) fail_msg("%s", err);
    set(c, "controller", law);
    ht_law_margins m;
    if (ht_scenario_margins(c, NULL, &m, err, sizeof err) != HT_OK) fail_msg("%s", err);
    ht_config_free(&c);
    const ht_margins* l[3] = {&m.valve[0], &m.valve[1], &m.both};
    print_message("law %d, Test 1: delay margins fan %.3g s, pump %.3g s, both %.3g s\n", law, l[0]->dm_s,
                  l[1]->dm_s, l[2]->dm_s);
    for (int i = 0; i < 3; ++i) {
      assert_true(l[i]->stable);
      assert_true(l[i]->dm_s >= 10.0); /* +inf: no gain crossover */
    }
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_pi_first_order_by_hand),
      cmocka_unit_test(test_pi_held_command),
      cmocka_unit_test(test_pi_beyond_the_margin),
      cmocka_unit_test(test_command_delay_shifts_a_step),
      cmocka_unit_test(test_refusals),
      cmocka_unit_test(test_default_margins_at_least_10s),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
