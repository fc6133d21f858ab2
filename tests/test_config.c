/* test_config.c -- the key table and the ht_config object (plugin/config.h).
 *
 * Checks that every default lies in its documented range, that ht_config_set
 * refuses what is out of range or unknown (and suggests the right key),
 * ht_config_set_arg's "key=value" parsing, and the input step schedules.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include <cmocka.h>

#include "config.h"
#include "hydrotherm/hydrotherm.h"

static double get(const ht_config* c, const char* key) {
  double v = NAN;
  assert_int_equal(ht_config_get(c, key, &v), HT_OK);
  return v;
}

static void test_defaults_in_range(void** st) {
  (void)st;
  const int n = ht_key_count();
  assert_true(n > 50);
  ht_config* c = ht_config_create();
  assert_non_null(c);
  for (int i = 0; i < n; ++i) {
    const ht_key_info* k = ht_key_at(i);
    assert_non_null(k);
    assert_non_null(k->name);
    assert_true(k->unit && k->unit[0]);
    assert_true(k->doc && k->doc[0]);
    assert_true(k->source && k->source[0]);
    assert_true(k->min <= k->max);
    if (!(isfinite(k->def) && k->def >= k->min && k->def <= k->max))
      fail_msg("%s: default %g outside [%g, %g]", k->name, k->def, k->min, k->max);
    /* the config starts from the defaults, and find agrees with at */
    assert_true(get(c, k->name) == k->def);
    assert_ptr_equal(ht_key_find(k->name), k);
    /* names are unique */
    for (int j = 0; j < i; ++j) assert_string_not_equal(ht_key_at(j)->name, k->name);
  }
  assert_null(ht_key_at(-1));
  assert_null(ht_key_at(n));
  assert_null(ht_key_find("no_such_key"));
  ht_config_free(&c);
  assert_null(c);
}

static void test_set_range_checks(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  char err[256];
  for (int i = 0; i < ht_key_count(); ++i) {
    const ht_key_info* k = ht_key_at(i);
    const double before = get(c, k->name);
    /* just outside each bound */
    const double lo = k->min - (fabs(k->min) * 1e-6 + 1e-9);
    const double hi = k->max + (fabs(k->max) * 1e-6 + 1e-9);
    err[0] = '\0';
    assert_int_equal(ht_config_set(c, k->name, lo, err, sizeof err), HT_EINVAL);
    assert_non_null(strstr(err, k->name));
    assert_non_null(strstr(err, "out of range"));
    assert_int_equal(ht_config_set(c, k->name, hi, err, sizeof err), HT_EINVAL);
    assert_int_equal(ht_config_set(c, k->name, NAN, err, sizeof err), HT_EINVAL);
    assert_int_equal(ht_config_set(c, k->name, INFINITY, NULL, 0), HT_EINVAL);
    assert_true(get(c, k->name) == before); /* refused values leave it alone */
    /* the bounds themselves are accepted */
    assert_int_equal(ht_config_set(c, k->name, k->min, NULL, 0), HT_OK);
    assert_true(get(c, k->name) == k->min);
    assert_int_equal(ht_config_set(c, k->name, k->max, NULL, 0), HT_OK);
    assert_true(get(c, k->name) == k->max);
  }
  /* unknown keys */
  double v = 0.0;
  assert_int_equal(ht_config_set(c, "no_such_key", 1.0, err, sizeof err), HT_ENOTFOUND);
  assert_non_null(strstr(err, "no_such_key"));
  assert_int_equal(ht_config_get(c, "no_such_key", &v), HT_ENOTFOUND);
  /* the error names the closest key */
  assert_int_equal(ht_config_set(c, "J_fan_kg", 1e-3, err, sizeof err), HT_ENOTFOUND);
  assert_non_null(strstr(err, "did you mean 'J_fan_kgm2'"));
  /* a short err buffer is truncated, not overrun */
  char tiny[8];
  memset(tiny, 'x', sizeof tiny);
  assert_int_equal(ht_config_set(c, "duration_s", -1.0, tiny, 5), HT_EINVAL);
  assert_int_equal((int)strlen(tiny), 4);
  assert_true(tiny[5] == 'x');
  ht_config_free(&c);
}

static void test_suggest(void** st) {
  (void)st;
  const char* s[3] = {NULL, NULL, NULL};
  assert_true(ht_key_suggest("J_fan_kg", s, 3) >= 1);
  assert_string_equal(s[0], "J_fan_kgm2");
  assert_true(ht_key_suggest("duration", s, 3) >= 1);
  assert_string_equal(s[0], "duration_s");
  assert_true(ht_key_suggest("p_supply_fan", s, 1) == 1);
  assert_string_equal(s[0], "p_supply_fan_Pa");
  /* a name unlike any key suggests nothing */
  assert_int_equal(ht_key_suggest("zzzzzzzzzzzzzzzzzzzz", s, 3), 0);
  /* n limits the output */
  assert_true(ht_key_suggest("J_fan_kg", s, 1) == 1);
}

static void test_set_arg(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  char err[256];
  assert_int_equal(ht_config_set_arg(c, "valve=poppet", err, sizeof err), HT_OK);
  assert_true(get(c, "valve") == (double)HT_VALVE_POPPET);
  assert_int_equal(ht_config_set_arg(c, "valve=servo", err, sizeof err), HT_OK);
  assert_true(get(c, "valve") == (double)HT_VALVE_SERVO);
  assert_int_equal(ht_config_set_arg(c, "control=open_loop", err, sizeof err), HT_OK);
  assert_true(get(c, "control") == (double)HT_CONTROL_OPEN_LOOP);
  assert_int_equal(ht_config_set_arg(c, "duration_s=400", err, sizeof err), HT_OK);
  assert_true(get(c, "duration_s") == 400.0);
  assert_int_equal(ht_config_set_arg(c, "T_amb_K=2.985e2", err, sizeof err), HT_OK);
  assert_true(get(c, "T_amb_K") == 298.5);
  /* bad values, with messages that say what was expected */
  assert_int_equal(ht_config_set_arg(c, "valve=ball", err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "servo or poppet"));
  assert_int_equal(ht_config_set_arg(c, "duration_s=4OO", err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "not a number"));
  assert_int_equal(ht_config_set_arg(c, "duration_s=", err, sizeof err), HT_EINVAL);
  assert_int_equal(ht_config_set_arg(c, "duration_s=-5", err, sizeof err), HT_EINVAL);
  assert_int_equal(ht_config_set_arg(c, "duration_s=1e999", err, sizeof err), HT_EINVAL);
  assert_int_equal(ht_config_set_arg(c, "duration_s", err, sizeof err), HT_EINVAL);
  assert_int_equal(ht_config_set_arg(c, "=400", err, sizeof err), HT_EINVAL);
  assert_int_equal(ht_config_set_arg(c, "J_fan_kg=1e-3", err, sizeof err), HT_ENOTFOUND);
  assert_non_null(strstr(err, "J_fan_kgm2"));
  /* nothing above changed the accepted values */
  assert_true(get(c, "duration_s") == 400.0);
  assert_true(get(c, "valve") == 0.0);
  ht_config_free(&c);
}

/* Enumerations take integer codes or names, never fractions
 * (valve=0.51 ran poppet, control=1.5 open loop), from --set and the API. */
static void test_enumerations(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  char err[512];
  static const char* const fractions[] = {"valve=0.51", "control=1.5", "servo_model=0.5",
                                          "radiator_method=1.2", "thermostat=0.9",
                                          "fan_assembly_inertia=0.01", "valve=1e-9"};
  for (size_t i = 0; i < sizeof fractions / sizeof fractions[0]; ++i) {
    err[0] = '\0';
    if (ht_config_set_arg(c, fractions[i], err, sizeof err) != HT_EINVAL)
      fail_msg("%s accepted", fractions[i]);
    assert_non_null(strstr(err, "expected"));
    assert_null(strchr(err, '\n'));
  }
  assert_int_equal(ht_config_set_arg(c, "control=1.5", err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "control: '1.5' is not a control mode: expected pid, open_loop or "
                              "external (or 0, 1 or 2)"));
  assert_int_equal(ht_config_set_arg(c, "valve=0.51", err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "expected servo or poppet (or 0 or 1)"));
  /* the numeric API path too */
  assert_int_equal(ht_config_set(c, "control", 1.5, err, sizeof err), HT_EINVAL);
  assert_int_equal(ht_config_set(c, "thermostat", 0.5, err, sizeof err), HT_EINVAL);
  /* integers and names of every enumeration */
  static const struct {
    const char* arg;
    double v;
  } good[] = {{"valve=1", 1},           {"valve=servo", 0},
              {"control=2", 2},         {"control=external", 2},
              {"control=open-loop", 1}, {"servo_model=electrohydraulic", 1},
              {"servo_model=0", 0},     {"radiator_method=nusselt", 2},
              {"radiator_method=entu", 1}, {"thermostat=on", 1},
              {"thermostat=off", 0},    {"fan_assembly_inertia=true", 1},
              {"fan_assembly_inertia=0", 0}};
  for (size_t i = 0; i < sizeof good / sizeof good[0]; ++i) {
    if (ht_config_set_arg(c, good[i].arg, err, sizeof err) != HT_OK) fail_msg("%s: %s", good[i].arg, err);
    const char* eq = strchr(good[i].arg, '=');
    char key[64];
    snprintf(key, sizeof key, "%.*s", (int)(eq - good[i].arg), good[i].arg);
    assert_true(get(c, key) == good[i].v);
  }
  /* the names of an enumeration are its codes 0 .. max: the table agrees with the ranges */
  int n_enum = 0;
  for (int i = 0; i < ht_key_count(); ++i) {
    const int n = ht_key_enum_count(i);
    if (!n) continue;
    ++n_enum;
    const ht_key_info* k = ht_key_at(i);
    assert_true(k->min == 0.0);
    assert_true(k->max == (double)(n - 1));
    assert_true(k->def == floor(k->def));
    for (int code = 0; code < n; ++code) {
      char name[64], arg[160];
      assert_int_equal(ht_key_enum_name(i, code, name, sizeof name), HT_OK);
      snprintf(arg, sizeof arg, "%s=%s", k->name, name);
      assert_int_equal(ht_config_set_arg(c, arg, err, sizeof err), HT_OK);
      assert_true(get(c, k->name) == (double)code);
    }
  }
  assert_int_equal(n_enum, 7); /* valve, control, controller, fan_assembly_inertia, servo_model, radiator_method, thermostat */
  ht_config_free(&c);
}

/* A load torque above the motor's stall torque D * p_supply
 * (Table 4.2 at the thesis pressures) is refused: T_load_pump_Nm=10 drove the
 * pump to -9628 rpm. */
static void test_load_torque_ranges(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  char err[512];
  assert_int_equal(ht_config_set_arg(c, "T_load_pump_Nm=10", err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "T_load_pump_Nm"));
  assert_int_equal(ht_config_set_arg(c, "T_load_fan_Nm=13", err, sizeof err), HT_EINVAL);
  const ht_key_info* tp = ht_key_find("T_load_pump_Nm");
  const ht_key_info* tf = ht_key_find("T_load_fan_Nm");
  const ht_key_info* dp = ht_key_find("D_pump_m3_rad");
  const ht_key_info* pp = ht_key_find("p_supply_pump_Pa");
  const ht_key_info* df = ht_key_find("D_fan_m3_rad");
  const ht_key_info* pf = ht_key_find("p_supply_fan_Pa");
  assert_true(fabs(tp->max - dp->def * pp->def) <= 1e-12 * tp->max);
  assert_true(fabs(tf->max - df->def * pf->def) <= 1e-12 * tf->max);
  /* 3.49 N.m and 12.79 N.m (4F655 at 500 psi, 4F659 at 1000 psi) */
  assert_true(fabs(tp->max - 3.4885) < 1e-3);
  assert_true(fabs(tf->max - 12.785) < 1e-3);
  assert_int_equal(ht_config_set_arg(c, "T_load_pump_Nm=3", err, sizeof err), HT_OK);
  assert_int_equal(ht_config_set_arg(c, "T_load_fan_Nm=12", err, sizeof err), HT_OK);
  ht_config_free(&c);
}

static void test_schedules(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  /* steps added out of order end up sorted */
  assert_int_equal(ht_config_add_step(c, "Q_in_W", 1000.0, 6000.0), HT_OK);
  assert_int_equal(ht_config_add_step(c, "Q_in_W", 200.0, 12000.0), HT_OK);
  assert_int_equal(ht_config_add_step(c, "Q_in_W", 1500.0, 8000.0), HT_OK);
  assert_int_equal(ht_config_add_step(c, "Q_in_W", 500.0, 10000.0), HT_OK);
  ht_step s[HT_MAX_STEPS];
  assert_int_equal(ht_config_schedule(c, "Q_in_W", s, HT_MAX_STEPS), 4);
  const double t_sorted[] = {200.0, 500.0, 1000.0, 1500.0};
  const double v_sorted[] = {12000.0, 10000.0, 6000.0, 8000.0};
  for (int k = 0; k < 4; ++k) {
    assert_true(s[k].t_s == t_sorted[k]);
    assert_true(s[k].value == v_sorted[k]);
  }
  /* a step at an existing time replaces it */
  assert_int_equal(ht_config_add_step(c, "Q_in_W", 500.0, 9000.0), HT_OK);
  assert_int_equal(ht_config_schedule(c, "Q_in_W", s, HT_MAX_STEPS), 4);
  assert_true(s[1].value == 9000.0);
  /* the value holds from its step on (t_s <= t), the default before the first */
  const ht_schedule* q = &c->sched[ht_input_index("Q_in_W")];
  const double def = 1234.0;
  assert_true(ht_schedule_value(q, 0.0, def) == def);
  assert_true(ht_schedule_value(q, 199.999, def) == def);
  assert_true(ht_schedule_value(q, 200.0, def) == 12000.0);
  assert_true(ht_schedule_value(q, 499.0, def) == 12000.0);
  assert_true(ht_schedule_value(q, 500.0, def) == 9000.0);
  assert_true(ht_schedule_value(q, 999.0, def) == 9000.0);
  assert_true(ht_schedule_value(q, 1000.0, def) == 6000.0);
  assert_true(ht_schedule_value(q, 1500.0, def) == 8000.0);
  assert_true(ht_schedule_value(q, 1e9, def) == 8000.0);
  /* an empty schedule gives the default; schedules are per input */
  const ht_schedule* v = &c->sched[ht_input_index("v_ram_ms")];
  assert_true(ht_schedule_value(v, 700.0, 3.5) == 3.5);
  assert_int_equal(ht_config_schedule(c, "v_ram_ms", s, HT_MAX_STEPS), 0);
  /* n limits what is copied; the count is still returned */
  ht_step two[2];
  assert_int_equal(ht_config_schedule(c, "Q_in_W", two, 2), 4);
  assert_true(two[1].t_s == 500.0);
  /* bad steps */
  assert_int_equal(ht_config_add_step(c, "Q_heat", 1.0, 1.0), HT_ENOTFOUND);
  assert_int_equal(ht_config_schedule(c, "Q_heat", s, 1), HT_ENOTFOUND);
  assert_int_equal(ht_config_add_step(c, "Q_in_W", -1.0, 1.0), HT_EINVAL);
  assert_int_equal(ht_config_add_step(c, "Q_in_W", NAN, 1.0), HT_EINVAL);
  assert_int_equal(ht_config_add_step(c, "Q_in_W", 1.0, NAN), HT_EINVAL);
  /* a full schedule refuses more, and stays sorted while filling */
  for (int k = 0; k < HT_MAX_STEPS; ++k) {
    const double t = (double)((k * 37) % HT_MAX_STEPS); /* a permutation of 0..63 */
    assert_int_equal(ht_config_add_step(c, "u_fan_V", t, t / 10.0), HT_OK);
  }
  assert_int_equal(ht_config_add_step(c, "u_fan_V", 100.0, 1.0), HT_EINVAL);
  assert_int_equal(ht_config_schedule(c, "u_fan_V", s, HT_MAX_STEPS), HT_MAX_STEPS);
  for (int k = 0; k < HT_MAX_STEPS; ++k) {
    assert_true(s[k].t_s == (double)k);
    assert_true(s[k].value == k / 10.0);
  }
  /* the clone carries the schedules and values, and is independent */
  ht_config* d = ht_config_clone(c);
  assert_non_null(d);
  assert_int_equal(ht_config_schedule(d, "Q_in_W", s, HT_MAX_STEPS), 4);
  assert_int_equal(ht_config_set(d, "duration_s", 10.0, NULL, 0), HT_OK);
  assert_true(get(c, "duration_s") == 2000.0);
  ht_config_free(&d);
  ht_config_free(&c);
}

/* Defaults against Table 4.2 at its printed precision (the SI values the
 * thesis gives; the M-file conversions are checked in test_hydraulics). */
static void test_defaults_vs_table_4_2(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  struct {
    const char* key;
    double table;   /* Table 4.2 value in SI */
    double tol;     /* relative, from the printed digits */
  } rows[] = {
      {"p_supply_fan_Pa", 6895e3, 1e-4},   {"p_supply_pump_Pa", 3447e3, 2e-4},
      {"D_fan_m3_rad", 1.85e-6, 3e-3},     {"D_pump_m3_rad", 1.01e-6, 5e-3},
      {"V_t_fan_m3", 36871e-6, 1e-4},      {"V_t_pump_m3", 119626e-6, 1e-4},
      {"J_fan_kgm2", 1.13e-4, 5e-3},       {"J_pump_kgm2", 0.904e-4, 1e-3},
      {"Cd", 0.63, 1e-12},                 {"w_m", 3.62e-2, 2e-3},
      {"beta_Pa", 689.48e6, 1e-4},         {"R_i_Pa_s_m3", 400e10, 2e-3}, /* N.s/cm^5 */
      {"rho_oil_kgm3", 900.0, 1e-12},      {"C_engine_JK", 90.69e3, 1e-4},
      {"C_radiator_JK", 34.18e3, 1e-4},    {"c_coolant_JkgK", 4179.0, 1e-4},
      {"c_air_JkgK", 1005.7, 1e-4},        {"eps", 0.69, 1e-12},
      {"Q_in_W", 12e3, 1e-12},             {"Q_out_W", 1054.0, 1e-3},
  };
  for (size_t i = 0; i < sizeof rows / sizeof rows[0]; ++i) {
    const double v = get(c, rows[i].key);
    if (!(fabs(v - rows[i].table) <= rows[i].tol * rows[i].table))
      fail_msg("%s = %.6g, Table 4.2 says %.6g", rows[i].key, v, rows[i].table);
  }
  /* Figure D.2 / footnote controller: K_P 0.65, K_I 0.025, K_D 1.1, K_f 0.4, and the
   * derivative's block 0.6/(0.6 s + 0.6) = 1/(s + 1): its pole is 1 rad/s */
  assert_true(get(c, "K_P") == 0.65);
  assert_true(get(c, "K_I") == 0.025);
  assert_true(get(c, "K_D") == 1.1);
  assert_true(get(c, "K_f_fan") == 0.4 && get(c, "K_f_pump") == 0.4);
  assert_true(get(c, "deriv_pole_rad_s") == 0.6 / 0.6);
  assert_true(get(c, "u_max_V") == 10.0);
  /* 120 degF set point of Figure D.1 is 322 K */
  assert_true(fabs(get(c, "T_ref_offset_K") - (120.0 + 459.67) / 1.8) < 0.1);
  ht_config_free(&c);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_defaults_in_range),
      cmocka_unit_test(test_set_range_checks),
      cmocka_unit_test(test_suggest),
      cmocka_unit_test(test_set_arg),
      cmocka_unit_test(test_enumerations),
      cmocka_unit_test(test_load_torque_ranges),
      cmocka_unit_test(test_schedules),
      cmocka_unit_test(test_defaults_vs_table_4_2),
  };
  return cmocka_run_group_tests_name("config", tests, NULL, NULL);
}
