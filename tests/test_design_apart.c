/* test_design_apart.c -- design and plant apart (ht_design_options.design,
 * hydrotherm_control.h): a model-based law designed on another configuration
 * is the law designed on that configuration with the run's own law keys; the
 * run's plant does not enter its design; without a design configuration
 * nothing changes; the heater power it asks for is the run's; a design
 * configuration of other valves is refused. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>
#include <cmocka.h>

#include "ht_test.h"
#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_control.h"
#include "lq.h"
#include "lqi.h"

static ht_config* load(const char* file) {
  ht_config* c = ht_config_create();
  char err[512] = "";
  if (ht_config_load_yaml(c, file, err, sizeof err) != HT_OK) fail_msg("%s", err);
  return c;
}

/* 1 when the two LQI laws' base points have the same design, bit for bit */
static int same_design(const ht_controller* a, const ht_controller* b) {
  ht_lqi_point_info p, q;
  assert_int_equal(ht_lqi_point(a, 0, &p), HT_OK);
  assert_int_equal(ht_lqi_point(b, 0, &q), HT_OK);
  if (p.nx != q.nx || p.u0[0] != q.u0[0] || p.u0[1] != q.u0[1] || p.Ki[0] != q.Ki[0] || p.Ki[1] != q.Ki[1])
    return 0;
  for (int i = 0; i < 2 * p.nx; ++i)
    if (p.Kx[i] != q.Kx[i]) return 0;
  for (int i = 0; i < p.nx; ++i)
    if (p.x0[i] != q.x0[i]) return 0;
  return 1;
}

static ht_controller design(const ht_config* run, const ht_config* on) {
  ht_controller law = {0};
  char err[512] = "";
  const ht_design_options o = {.stop = NULL, .user = NULL, .design = on};
  if (ht_scenario_controller_design(run, &o, &law, err, sizeof err) != HT_OK) fail_msg("%s", err);
  return law;
}

/* Test 1 with the LQI; the run's plant has a radiator 30 % less effective and
 * its own command weight: designed on the scenario file, the law is the one
 * designed there with the run's weight, not the one of the run's plant. */
static void test_designed_on_the_design_configuration(void** st) {
  (void)st;
  ht_config* def = load("examples/thesis/test01.yaml");
  set(def, "controller", 1.0);
  ht_config* run = ht_config_clone(def);
  set(run, "eps", 0.7 * key(def, "eps"));
  set(run, "lq_weight_u_V", 2.0);
  ht_config* want = ht_config_clone(def); /* the design configuration with the run's law keys */
  set(want, "lq_weight_u_V", 2.0);
  char err[512] = "";
  ht_controller a = design(run, def), b = {0}, own = {0}, none = {0};
  if (ht_lqi_create(want, &b, err, sizeof err) != HT_OK) fail_msg("%s", err);
  if (ht_lqi_create(run, &own, err, sizeof err) != HT_OK) fail_msg("%s", err);
  none = design(run, NULL);
  ht_lqi_point_info pa, po;
  assert_int_equal(ht_lqi_point(&a, 0, &pa), HT_OK);
  assert_int_equal(ht_lqi_point(&own, 0, &po), HT_OK);
  print_message("u0 fan: designed on the file %.4f V, on the run's plant %.4f V\n", pa.u0[0], po.u0[0]);
  assert_true(same_design(&a, &b));
  assert_false(same_design(&a, &own));
  assert_true(fabs(pa.u0[0] - po.u0[0]) > 0.1); /* the weaker radiator needs more fan */
  assert_true(same_design(&none, &own));         /* no design configuration: the run's own */
  ht_controller_free(&a);
  ht_controller_free(&b);
  ht_controller_free(&own);
  ht_controller_free(&none);
  ht_config_free(&want);
  ht_config_free(&run);
  ht_config_free(&def);
}

/* The heater power the law asks for is the run's (18 kW), not the design's
 * 12 kW; the same for the MPC. */
static void test_heater_power_is_the_runs(void** st) {
  (void)st;
  for (int law = 1; law <= 2; ++law) {
    ht_config* def = load("examples/thesis/test01.yaml");
    set(def, "controller", law);
    ht_config* run = ht_config_clone(def);
    set(run, "Q_in_W", 18000.0);
    ht_world* w = ht_world_create();
    char err[512] = "";
    const ht_design_options o = {.stop = NULL, .user = NULL, .design = def};
    if (ht_scenario_build(w, run, NULL, &o, err, sizeof err) != HT_OK) fail_msg("%s", err);
    assert_int_equal(ht_world_init(w, NULL), HT_OK);
    assert_int_equal(ht_world_run(w, 1.0, NULL, NULL), HT_OK);
    print_message("controller %d: heater power asked for %g W\n", law, sig(w, "Q_in_W"));
    assert_true(sig(w, "Q_in_W") == 18000.0);
    ht_world_free(&w);
    ht_config_free(&run);
    ht_config_free(&def);
  }
}

/* A design configuration of poppet valves for a servo run is refused. */
static void test_other_valves_refused(void** st) {
  (void)st;
  ht_config* run = ht_config_create();
  set(run, "controller", 1.0);
  ht_config* on = ht_config_clone(run);
  set(on, "valve", 1.0);
  ht_controller law = {0};
  char err[512] = "";
  const ht_design_options o = {.stop = NULL, .user = NULL, .design = on};
  assert_int_equal(ht_scenario_controller_design(run, &o, &law, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "valve"));
  set(run, "controller", 0.0); /* the PID is designed on nothing */
  assert_int_equal(ht_scenario_controller_design(run, &o, &law, err, sizeof err), HT_OK);
  ht_controller_free(&law);
  ht_config_free(&on);
  ht_config_free(&run);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_designed_on_the_design_configuration),
      cmocka_unit_test(test_heater_power_is_the_runs),
      cmocka_unit_test(test_other_valves_refused),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
