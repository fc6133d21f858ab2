/* test_lqi.c -- the LQI law through the C API (hydrotherm_control.h):
 * ht_scenario_controller_create gives the built-in law unless controller =
 * lqi; the LQI runs as a world's law (ht_world_set_controller) and holds the
 * engine at a fixed reference; bad configurations are refused. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>
#include <cmocka.h>

#include "ht_test.h"
#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_control.h"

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

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_selection),
      cmocka_unit_test(test_lqi_in_a_world),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
