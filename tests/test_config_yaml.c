/* test_config_yaml.c -- the YAML scenario loader (plugin/config_yaml.c).
 *
 * Checks that the shipped thesis scenarios load with the values of Table 4.3
 * and Figure 4.9, that windows become steps (heat added to Q_in_W, ram air in
 * m/s), that every kind of bad file gives one line "FILE:LINE: key 'KEY': ..."
 * and HT_EPARSE (HT_EFILE for a missing file), and that a failed load leaves
 * the configuration exactly as it was.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "config.h"
#include "hydrotherm/hydrotherm.h"

static double get(const ht_config* c, const char* key) {
  double v = NAN;
  assert_int_equal(ht_config_get(c, key, &v), HT_OK);
  return v;
}

static const char* src_dir(void) {
  const char* s = getenv("HT_SOURCE_DIR");
  return s && *s ? s : ".";
}

/* Writes text to a temporary file; returns its path (static buffer per call). */
static void write_tmp(char* path, size_t n, const char* text) {
  snprintf(path, n, "/tmp/ht_test_yaml_XXXXXX");
  const int fd = mkstemp(path);
  assert_true(fd >= 0);
  FILE* f = fdopen(fd, "w");
  assert_non_null(f);
  fputs(text, f);
  fclose(f);
}

static void load_thesis(ht_config* c, const char* file) {
  char path[1024], err[512];
  snprintf(path, sizeof path, "%s/examples/thesis/%s", src_dir(), file);
  const int rc = ht_config_load_yaml(c, path, err, sizeof err);
  if (rc != HT_OK) fail_msg("%s", err);
}

static void test_test01_is_default(void** st) {
  (void)st;
  ht_config* d = ht_config_create();
  ht_config* c = ht_config_create();
  load_thesis(c, "test01.yaml");
  /* the built-in defaults are Test 1: every value the file gives agrees */
  for (int i = 0; i < ht_key_count(); ++i) assert_true(c->v[i] == d->v[i]);
  assert_string_equal(ht_config_name(c), "test01");
  assert_non_null(strstr(c->source, "test01.yaml"));
  ht_config_free(&c);
  ht_config_free(&d);
}

static void test_table_4_3(void** st) {
  (void)st;
  static const struct {
    int sine;
    double Q_W;
    int heat, ram;
  } t[10] = {{0, 12000, 0, 0}, {1, 12000, 0, 0}, {0, 8000, 1, 0}, {1, 8000, 1, 0}, {0, 12000, 0, 1},
             {1, 12000, 0, 1}, {0, 8000, 1, 1},  {1, 8000, 1, 1}, {0, 8000, 0, 0}, {1, 8000, 0, 0}};
  for (int k = 0; k < 10; ++k) {
    char file[32];
    snprintf(file, sizeof file, "test%02d.yaml", k + 1);
    ht_config* c = ht_config_create();
    load_thesis(c, file);
    assert_true(get(c, "duration_s") == (t[k].sine ? 3000.0 : 2000.0));
    assert_true(get(c, "T_ref_offset_K") == 322.0);
    assert_true(get(c, "T_ref_amplitude_K") == (t[k].sine ? 1.11 : 0.0));
    assert_true(get(c, "T_ref_period_s") == 300.0);
    assert_true(get(c, "Q_in_W") == t[k].Q_W);
    assert_true(get(c, "valve") == 0.0 && get(c, "control") == 0.0);
    assert_true(get(c, "T_engine0_K") <= 322.0);
    const double on = t[k].sine ? 1000.0 : 600.0, off = t[k].sine ? 2000.0 : 1100.0;
    ht_step s[HT_MAX_STEPS];
    int n = ht_config_schedule(c, "Q_in_W", s, HT_MAX_STEPS);
    if (t[k].heat) {
      assert_int_equal(n, 2);
      assert_true(s[0].t_s == on && s[0].value == t[k].Q_W + 4000.0);
      assert_true(s[1].t_s == off && s[1].value == t[k].Q_W);
    } else {
      assert_int_equal(n, 0);
    }
    n = ht_config_schedule(c, "v_ram_ms", s, HT_MAX_STEPS);
    if (t[k].ram) {
      assert_int_equal(n, 2);
      assert_true(s[0].t_s == on && fabs(s[0].value - 35.0 / 3.6) < 1e-12);
      assert_true(s[1].t_s == off && s[1].value == 0.0);
    } else {
      assert_int_equal(n, 0);
    }
    ht_config_free(&c);
  }
}

static void test_step_8V(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  load_thesis(c, "step_8V.yaml");
  assert_true(get(c, "control") == 1.0);
  assert_true(get(c, "duration_s") == 1000.0);
  assert_true(get(c, "C_engine_JK") == 96850.0);
  assert_true(get(c, "Q_in_W") == 11290.0);
  assert_true(get(c, "c_air_JkgK") == 1046.7);
  assert_true(get(c, "T_amb_K") == 298.7);
  ht_step s[HT_MAX_STEPS];
  assert_int_equal(ht_config_schedule(c, "u_fan_V", s, HT_MAX_STEPS), 2);
  assert_true(s[0].t_s == 0.0 && s[0].value == 0.0 && s[1].t_s == 300.0 && s[1].value == 8.0);
  assert_int_equal(ht_config_schedule(c, "u_pump_V", s, HT_MAX_STEPS), 2);
  assert_true(s[0].value == 2.0 && s[1].value == 8.0);
  ht_config_free(&c);
}

static void test_windows_and_lists(void** st) {
  (void)st;
  char path[64], err[512];
  write_tmp(path, sizeof path,
            "name: mine\n"
            "heat_disturbance:\n"
            "  - {t_on_s: 100, t_off_s: 300, dQ_W: 2000}\n"
            "  - {t_on_s: 200, t_off_s: 400, dQ_W: 2000}\n"
            "ram_air:\n"
            "  - {t_on_s: 50, t_off_s: 60, v_ms: 5}\n"
            "ambient:\n"
            "  - {t_s: 10, T_K: 305}\n"
            "Q_in_W: 8000   # the base may come after the windows\n");
  ht_config* c = ht_config_create();
  assert_int_equal(ht_config_load_yaml(c, path, err, sizeof err), HT_OK);
  assert_string_equal(ht_config_name(c), "mine");
  ht_step s[HT_MAX_STEPS];
  assert_int_equal(ht_config_schedule(c, "Q_in_W", s, HT_MAX_STEPS), 4);
  const double want_t[4] = {100, 200, 300, 400}, want_v[4] = {10000, 12000, 10000, 8000};
  for (int i = 0; i < 4; ++i) assert_true(s[i].t_s == want_t[i] && s[i].value == want_v[i]);
  assert_int_equal(ht_config_schedule(c, "v_ram_ms", s, HT_MAX_STEPS), 2);
  assert_true(s[0].value == 5.0 && s[1].value == 0.0);
  assert_int_equal(ht_config_schedule(c, "T_amb_K", s, HT_MAX_STEPS), 1);
  assert_true(s[0].t_s == 10.0 && s[0].value == 305.0);
  /* loading again replaces the schedules instead of adding to them */
  assert_int_equal(ht_config_load_yaml(c, path, err, sizeof err), HT_OK);
  assert_int_equal(ht_config_schedule(c, "Q_in_W", s, HT_MAX_STEPS), 4);
  ht_config_free(&c);
  unlink(path);
}

/* A bad file: HT_EPARSE, one line starting "FILE:LINE: " that holds `want`,
 * and the configuration unchanged. */
static void expect_error(const char* text, int line, const char* want) {
  char path[64], err[512], prefix[96];
  write_tmp(path, sizeof path, text);
  ht_config* c = ht_config_create();
  assert_int_equal(ht_config_add_step(c, "Q_in_W", 5.0, 1.0), HT_OK);
  ht_config* before = ht_config_clone(c);
  const int rc = ht_config_load_yaml(c, path, err, sizeof err);
  if (rc != HT_EPARSE) fail_msg("rc %d for:\n%s", rc, text);
  snprintf(prefix, sizeof prefix, "%s:%d:", path, line);
  if (strncmp(err, prefix, strlen(prefix)) != 0)
    fail_msg("'%s' does not start with '%s'", err, prefix);
  if (!strstr(err, want)) fail_msg("'%s' lacks '%s'", err, want);
  assert_null(strchr(err, '\n'));
  assert_memory_equal(c, before, sizeof *c);
  ht_config_free(&c);
  ht_config_free(&before);
  unlink(path);
}

/* --set of the base value after a file with disturbance windows: the
 * additive heat window rides on the new base; the ram-air window keeps its
 * own speed and the speed outside it follows the base. */
static void test_windows_follow_the_base(void** st) {
  (void)st;
  char err[256];
  ht_config* c = ht_config_create();
  load_thesis(c, "test07.yaml"); /* 8 kW + 4 kW and 35 kph over 600-1100 s */
  assert_int_equal(ht_config_set_arg(c, "Q_in_W=10000", err, sizeof err), HT_OK);
  assert_int_equal(ht_config_set_arg(c, "v_ram_ms=2", err, sizeof err), HT_OK);
  const ht_schedule* q = &c->sched[HT_IN_Q_IN];
  const ht_schedule* r = &c->sched[HT_IN_V_RAM];
  assert_true(ht_schedule_value(q, 100.0, get(c, "Q_in_W")) == 10000.0);
  assert_true(ht_schedule_value(q, 700.0, get(c, "Q_in_W")) == 14000.0);
  assert_true(ht_schedule_value(q, 1500.0, get(c, "Q_in_W")) == 10000.0);
  assert_true(fabs(ht_schedule_value(r, 700.0, get(c, "v_ram_ms")) - 35.0 / 3.6) < 1e-12);
  assert_true(ht_schedule_value(r, 1500.0, get(c, "v_ram_ms")) == 2.0);
  ht_config_free(&c);
}

static void test_errors(void** st) {
  (void)st;
  expect_error("duration_s: 10\nQ_inn_W: 1\n", 2,
               "key 'Q_inn_W': unknown key: did you mean 'Q_in_W'");
  expect_error("params:\n  C_engin_JK: 1\n", 2, "key 'C_engin_JK'");
  expect_error("duration_s: 10\nJ_fan_kgm2: -1\n", 2,
               "expected 1e-09 <= J_fan_kgm2 <= 1000 [kg.m^2]");
  expect_error("T_amb_K: warm\n", 1, "key 'T_amb_K': 'warm' is not a number");
  expect_error("valve: hydraulic\n", 1, "expected servo or poppet");
  /* fractions of an enumeration */
  expect_error("duration_s: 10\nvalve: 0.5\n", 2,
               "key 'valve': '0.5' is not a valve type: expected servo or poppet (or 0 or 1)");
  expect_error("params:\n  control: 1.5\n", 2,
               "key 'control': '1.5' is not a control mode: expected pid, open_loop or external");
  expect_error("radiator_method: 2.5\n", 1, "expected constant, entu, nusselt or inlet (or 0, 1, 2 or 3)");
  expect_error("thermostat: 0.3\n", 1, "key 'thermostat': '0.3' is not a switch: expected off or on");
  expect_error("servo_model: []\n", 1, "got a list, expected proportional or electrohydraulic");
  /* a load torque above the motor's stall torque */
  expect_error("T_load_pump_Nm: 10\n", 1, "expected 0 <= T_load_pump_Nm <= 3.48853 [N.m]");
  expect_error("duration_s: 1\nduration_s: 2\n", 2, "given twice (first at line 1)");
  expect_error("heat_disturbance:\n  - {t_on_s: 7, t_off_s: 7, dQ_W: 1}\n", 2,
               "key 'heat_disturbance': window t_on_s = 7, t_off_s = 7: expected t_off_s > t_on_s");
  expect_error("heat_disturbance:\n  - {t_on_s: 7, t_off_s: 9}\n", 2, "lacks 'dQ_W'");
  expect_error("ram_air:\n  - {t_on_s: 1, t_off_s: 2, v_kph: 3, v_ms: 1}\n", 2,
               "exactly one of v_kph or v_ms");
  expect_error(
      "ram_air:\n  - {t_on_s: 1, t_off_s: 5, v_ms: 1}\n  - {t_on_s: 4, t_off_s: 6, v_ms: 1}\n", 3,
      "overlaps the one at line 2");
  expect_error("commands:\n  - {t_s: 0, u_fan_V: 12}\n", 2, "expected 0 <= u_fan_V <= 10 [V]");
  expect_error("commands:\n  - {t_s: 0, speed: 12}\n", 2, "unknown field 'speed'");
  expect_error("ambient: 300\n", 1, "key 'ambient': got a scalar: expected a list");
  expect_error("duration_s: [1\nQ_in_W: 2\n", 2, "YAML syntax error");
  expect_error("- 1\n- 2\n", 1, "expected a mapping");
  expect_error("", 1, "empty scenario");
  expect_error("duration_s: 1\n---\nduration_s: 2\n", 3, "second YAML document");
}

/* Names and codes of the enumerations in a file. */
static void test_enum_names(void** st) {
  (void)st;
  char path[64], err[512];
  write_tmp(path, sizeof path,
            "valve: poppet\ncontrol: open_loop\nparams:\n  radiator_method: nusselt\n"
            "  servo_model: 1\n  thermostat: on\n  fan_assembly_inertia: yes\n");
  ht_config* c = ht_config_create();
  if (ht_config_load_yaml(c, path, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_true(get(c, "valve") == 1.0);
  assert_true(get(c, "control") == 1.0);
  assert_true(get(c, "radiator_method") == 2.0);
  assert_true(get(c, "servo_model") == 1.0);
  assert_true(get(c, "thermostat") == 1.0);
  assert_true(get(c, "fan_assembly_inertia") == 1.0);
  ht_config_free(&c);
  unlink(path);
}

/* A 500 kB deeply nested flow mapping took 38.5 s to refuse;
 * it is refused at the depth limit, which the message states, and a file over
 * the size limit is refused before it is parsed. */
static void test_limits(void** st) {
  (void)st;
  const size_t n = 500 * 1000 / 4;
  char* text = malloc(4 * n + 1);
  assert_non_null(text);
  for (size_t i = 0; i < n; ++i) memcpy(text + 4 * i, "{a: ", 4);
  text[4 * n] = '\0';
  expect_error(text, 1, "lists and mappings nested too deep: expected at most 32");
  /* the same with lists, on line 2 */
  for (size_t i = 0; i < n; ++i) memcpy(text + 4 * i, "[[[[", 4);
  text[0] = '\n';
  expect_error(text, 2, "nested too deep: expected at most 32");
  /* 32 levels are fine for the parser (the loader then names the bad key) */
  char ok[256] = "";
  for (int i = 0; i < 31; ++i) strcat(ok, "[");
  for (int i = 0; i < 31; ++i) strcat(ok, "]");
  char doc[300];
  snprintf(doc, sizeof doc, "commands: %s\n", ok);
  expect_error(doc, 1, "key 'commands': an item is a list");
  free(text);
  /* over the size limit: a comment of 1 MiB */
  const size_t big = HT_YAML_MAX_BYTES + 1;
  char* pad = malloc(big + 1);
  assert_non_null(pad);
  memset(pad, ' ', big);
  memcpy(pad, "duration_s: 10\n#", 16);
  pad[big] = '\0';
  expect_error(pad, 1, "larger than 1048576 bytes");
  free(pad);
}

/* A 1 MB file of 50 000 anchors and 50 000 aliases took 12 s of CPU to
 * refuse (libyaml looks each alias up through every anchor): at most 256 of
 * each; a few are fine. */
static void test_anchor_limit(void** st) {
  (void)st;
  const int n = 50000;
  char* text = malloc((size_t)n * 20 + 64);
  assert_non_null(text);
  size_t k = (size_t)sprintf(text, "x: [");
  for (int i = 0; i < n; ++i) k += (size_t)sprintf(text + k, "&a%d 1, ", i);
  for (int i = 0; i < n; ++i) k += (size_t)sprintf(text + k, "*a%d, ", n - 1);
  sprintf(text + k, "0]\n");
  expect_error(text, 1, "too many anchors (&name): expected at most 256");
  k = (size_t)sprintf(text, "x: [&a 1");
  for (int i = 0; i < 300; ++i) k += (size_t)sprintf(text + k, ", *a");
  sprintf(text + k, "]\n");
  expect_error(text, 1, "too many aliases (*name): expected at most 256");
  free(text);
  char path[64], err[512];
  write_tmp(path, sizeof path, "T_amb_K: &t 300.5\nT_engine0_K: *t\n");
  ht_config* c = ht_config_create();
  if (ht_config_load_yaml(c, path, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_true(get(c, "T_engine0_K") == 300.5);
  ht_config_free(&c);
  unlink(path);
}

/* A directory is not a scenario (it said "YAML syntax error: input error"). */
static void test_directory(void** st) {
  (void)st;
  char err[256];
  ht_config* c = ht_config_create();
  const int rc = ht_config_load_yaml(c, "/tmp", err, sizeof err);
  assert_true(rc == HT_EFILE);
  assert_non_null(strstr(err, "/tmp: is a directory: expected a regular file (a YAML scenario file)"));
  ht_config_free(&c);
}

static void test_missing_file(void** st) {
  (void)st;
  char err[256];
  ht_config* c = ht_config_create();
  assert_int_equal(ht_config_load_yaml(c, "/nonexistent/x.yaml", err, sizeof err), HT_EFILE);
  assert_non_null(strstr(err, "/nonexistent/x.yaml"));
  ht_config_free(&c);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_test01_is_default),
      cmocka_unit_test(test_table_4_3),
      cmocka_unit_test(test_step_8V),
      cmocka_unit_test(test_windows_and_lists),
      cmocka_unit_test(test_windows_follow_the_base),
      cmocka_unit_test(test_errors),
      cmocka_unit_test(test_enum_names),
      cmocka_unit_test(test_limits),
      cmocka_unit_test(test_anchor_limit),
      cmocka_unit_test(test_directory),
      cmocka_unit_test(test_missing_file),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
