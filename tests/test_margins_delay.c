/* test_margins_delay.c -- the delay margins of ht_scenario_margins against
 * the nonlinear plant (slow: four 2000 s runs per law).  For the LQI and
 * the MPC on Test 1 the delay margin of both valves delayed together is
 * computed from the linear model; Test 1 is then run with command_delay_s
 * at 0.9 and at 1.1 times it.  Below the margin the loop settles (the pump's
 * command still over its last 500 s by less than 0.01 V); above it the
 * loop oscillates (the pump's command swings by more than 1 V there), at a
 * period near the crossover's, 2 pi / w_c (within 30 %). */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>
#include <cmocka.h>

#include "ht_test.h"
#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_control.h"

#define NWIN 50001 /* the samples of the last 500 s */
typedef struct swing {
  double t_from, lo, hi, u[NWIN], t[NWIN];
  int n;
  int crossings;
  double t_first, t_last;
} swing;

static int swing_cb(ht_world* w, void* user) {
  swing* s = user;
  const double t = ht_world_time(w);
  if (t < s->t_from || s->n >= NWIN) return 0;
  s->t[s->n] = t;
  s->u[s->n++] = sig(w, "u_pump_V");
  return 0;
}

/* the range and the upward crossings of the mean (the periods) */
static void swing_finish(swing* s) {
  double mean = 0;
  s->lo = INFINITY, s->hi = -INFINITY;
  for (int i = 0; i < s->n; ++i) mean += s->u[i] / s->n, s->lo = fmin(s->lo, s->u[i]), s->hi = fmax(s->hi, s->u[i]);
  for (int i = 1; i < s->n; ++i)
    if (s->u[i - 1] <= mean && s->u[i] > mean) {
      if (s->crossings == 0) s->t_first = s->t[i];
      s->t_last = s->t[i];
      s->crossings++;
    }
}

static swing g_swing[2];
static void run_delayed(const char* law, double delay, swing* s) {
  ht_config* c = ht_config_create();
  char err[512] = "";
  if (ht_config_load_yaml(c, "examples/thesis/test01.yaml", err, sizeof err) != HT_OK) fail_msg("%s", err);
  set(c, "controller", !strcmp(law, "mpc") ? 2.0 : 1.0);
  set(c, "command_delay_s", delay);
  ht_world* w = ht_world_create();
  if (ht_scenario_build(w, c, NULL, NULL, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  memset(s, 0, sizeof *s);
  s->t_from = 1500.0;
  assert_int_equal(ht_world_run(w, 2000.0, swing_cb, s), HT_OK);
  swing_finish(s);
  ht_world_free(&w);
  ht_config_free(&c);
}

static void check_law(const char* law) {
  ht_config* c = ht_config_create();
  char err[512] = "";
  if (ht_config_load_yaml(c, "examples/thesis/test01.yaml", err, sizeof err) != HT_OK) fail_msg("%s", err);
  set(c, "controller", !strcmp(law, "mpc") ? 2.0 : 1.0);
  ht_law_margins m;
  if (ht_scenario_margins(c, NULL, &m, err, sizeof err) != HT_OK) fail_msg("%s", err);
  ht_config_free(&c);
  const double dm = m.both.dm_s, wc = m.both.wc_rad_s;
  assert_true(m.both.stable);
  assert_true(isfinite(dm) && dm > 0);
  swing* below = &g_swing[0];
  swing* above = &g_swing[1];
  run_delayed(law, 0.9 * dm, below);
  run_delayed(law, 1.1 * dm, above);
  const double period = above->crossings > 1 ? (above->t_last - above->t_first) / (above->crossings - 1) : NAN;
  print_message("%s, Test 1: delay margin %.3g s at w_c %.4g rad/s (period %.3g s); at %.3g s the pump swings %.3g V, at %.3g s %.3g V with a period of %.3g s\n",
                law, dm, wc, 2 * HT_TEST_PI / wc, 0.9 * dm, below->hi - below->lo, 1.1 * dm, above->hi - above->lo, period);
  assert_true(below->hi - below->lo < 0.01);
  assert_true(above->hi - above->lo > 1.0);
  assert_true(fabs(period - 2 * HT_TEST_PI / wc) < 0.3 * 2 * HT_TEST_PI / wc);
}

static void test_lqi_delay_margin(void** st) {
  (void)st;
  check_law("lqi");
}
static void test_mpc_delay_margin(void** st) {
  (void)st;
  check_law("mpc");
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_lqi_delay_margin),
      cmocka_unit_test(test_mpc_delay_margin),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
