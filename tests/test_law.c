/* test_law.c -- the control law's own outputs as its runners read them: the
 * reference T_ref is the law's (ht_controller_ops.reference), in the world's
 * signals and metrics and in the bench log; a law without one gives NaN. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <cmocka.h>

#include "ht_test.h"
#include "hydrotherm/hydrotherm.h"

static double p_reference(const void* content, const double* x, double t) {
  (void)x;
  (void)t;
  return ((const p_law*)content)->T_set_K;
}
static const ht_controller_ops k_noref_ops = {
    .name = "p-fan", .state_size = p_size, .reset = p_reset, .step = p_step};
static const ht_controller_ops k_ref_ops = {
    .name = "p-fan-ref", .state_size = p_size, .reset = p_reset, .step = p_step, .reference = p_reference};

static ht_world* run_with(const ht_config* c, const ht_controller* law, double T) {
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  if (law) assert_int_equal(ht_world_set_controller(w, law), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  assert_int_equal(ht_world_run(w, T, NULL, NULL), HT_OK);
  return w;
}

/* The built-in law's reference is the scenario's T_ref(t) (the PID's) */
static void test_builtin_reference(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  set(c, "T_ref_amplitude_K", 2.0);
  set(c, "T_ref_period_s", 40.0);
  ht_world* w = run_with(c, NULL, 30.0);
  const double want = key(c, "T_ref_offset_K") + 2.0 * sin(2.0 * HT_TEST_PI * 30.0 / 40.0);
  assert_true(fabs(sig(w, "T_ref_K") - want) < 1e-9);
  assert_true(sig(w, "e_K") == sig(w, "T_engine_K") - sig(w, "T_ref_K"));
  ht_metrics m;
  assert_int_equal(ht_world_get_metrics(w, &m), HT_OK);
  assert_true(isfinite(m.ess_K) && isfinite(m.emax_K));
  ht_world_free(&w);
  ht_config_free(&c);
}

/* A law without a reference: T_ref_K and e_K are NaN, so are e_ss and e_max,
 * t_reach is -1; the same law with one is measured against it */
static void test_law_without_reference(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  p_law law = {318.0, 2.0, 4.0};
  const ht_controller none = {&law, &k_noref_ops}, own = {&law, &k_ref_ops};
  ht_world* w = run_with(c, &none, 60.0);
  assert_true(isnan(sig(w, "T_ref_K")));
  assert_true(isnan(sig(w, "e_K")));
  ht_metrics m;
  assert_int_equal(ht_world_get_metrics(w, &m), HT_OK);
  assert_true(isnan(m.ess_K));
  assert_true(isnan(m.emax_K));
  assert_true(m.t_reach_s == -1);
  ht_world_free(&w);
  w = run_with(c, &own, 60.0);
  assert_true(sig(w, "T_ref_K") == 318.0);
  assert_true(sig(w, "e_K") == sig(w, "T_engine_K") - 318.0);
  assert_int_equal(ht_world_get_metrics(w, &m), HT_OK);
  assert_true(isfinite(m.ess_K) && isfinite(m.emax_K));
  ht_world_free(&w);
  ht_config_free(&c);
}

/* The bench log's T_ref_K column: the law's reference, NaN for a law without */
static int bench_tref(const ht_config* c, const ht_controller* law, double* first, double* last) {
  char rp[] = "/tmp/ht_law_replayXXXXXX";
  const int fd = mkstemp(rp);
  assert_true(fd >= 0);
  FILE* f = fdopen(fd, "w");
  fprintf(f, "t_s,T_engine_K,T_radiator_K,T_ambient_K,fan_rpm,pump_rpm\n");
  for (int k = 0; k < 20; ++k) fprintf(f, "%g,320,310,300,1000,1000\n", 0.01 * k);
  fclose(f);
  char uri[64];
  snprintf(uri, sizeof uri, "replay:%s", rp);
  ht_io io;
  char err[512];
  assert_int_equal(ht_io_open(uri, NULL, &io, err, sizeof err), HT_OK);
  ht_bench_options o;
  ht_bench_options_default(&o);
  o.lockstep = 1;
  o.controller = law;
  o.duration_s = 0.1;
  o.log = tmpfile();
  ht_bench_result res;
  assert_int_equal(ht_bench_run(c, &io, &o, &res, err, sizeof err), HT_OK);
  ht_io_close(&io);
  unlink(rp);
  rewind(o.log);
  char line[4096];
  int col = -1, rows = 0, header = 0;
  while (fgets(line, sizeof line, o.log)) {
    if (line[0] == '#') continue;
    int k = 0;
    char* save = NULL;
    for (char* tok = strtok_r(line, ",\n", &save); tok; tok = strtok_r(NULL, ",\n", &save), ++k) {
      if (!header && !strcmp(tok, "T_ref_K")) col = k;
      if (header && k == col) {
        const double v = strtod(tok, NULL);
        if (rows == 0) *first = v;
        *last = v;
      }
    }
    rows += header;
    header = 1;
  }
  fclose(o.log);
  assert_true(col > 0);
  return rows;
}

static void test_bench_log_reference(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  p_law law = {318.0, 2.0, 4.0};
  const ht_controller none = {&law, &k_noref_ops}, own = {&law, &k_ref_ops};
  double a = 0, b = 0;
  assert_int_equal(bench_tref(c, &none, &a, &b), 10);
  assert_true(isnan(a) && isnan(b));
  assert_int_equal(bench_tref(c, &own, &a, &b), 10);
  assert_true(a == 318.0 && b == 318.0);
  assert_int_equal(bench_tref(c, NULL, &a, &b), 10); /* the scenario's PID */
  assert_true(a == key(c, "T_ref_offset_K"));
  ht_config_free(&c);
}

/* A law with its own period, 0.05 s: it counts its samples (in the content)
 * and holds the heaters at 5 kW */
typedef struct slow_law {
  long* samples;
} slow_law;
static int slow_size(const void* c) {
  (void)c;
  return 0;
}
static int slow_step(const void* content, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  (void)x;
  (void)t;
  (void)s;
  ++*((const slow_law*)content)->samples;
  a->Q_heater_W = 5000.0;
  return 0;
}
static double slow_period(const void* content) {
  (void)content;
  return 0.05;
}
static const ht_controller_ops k_slow_ops = {
    .name = "20 Hz", .state_size = slow_size, .step = slow_step, .period_s = slow_period};

/* with no ht_controller_add: a world of one heated node (and an idle rotor)
 * runs the law at 20 Hz */
static void test_law_with_its_own_period(void** st) {
  (void)st;
  long n = 0;
  slow_law law = {&n};
  const ht_controller ctl = {&law, &k_slow_ops};
  ht_world* w = ht_world_create();
  const ht_rotor_params rp = {.J_kgm2 = 0.1, .B_Nms_rad = 0.01};
  assert_non_null(ht_rotor_add(w, "idle", &rp));
  ht_node* ne = ht_node_add(w, "engine", 1e5, 300.0);
  assert_non_null(ne);
  assert_int_equal(ht_heat_input_add(w, ne, 0.0), HT_OK);
  assert_int_equal(ht_world_bind_node(w, HT_ROLE_ENGINE, ne), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &ctl), HT_OK);
  if (ht_world_init(w, NULL) != HT_OK) fail_msg("%s", ht_world_errmsg(w));
  assert_int_equal(ht_world_run(w, 10.0, NULL, NULL), HT_OK);
  assert_int_equal(n, 201); /* t = 0, 0.05, ..., 10 */
  ht_stats stats;
  assert_int_equal(ht_world_get_stats(w, &stats), HT_OK);
  assert_int_equal(stats.events, 201);
  /* the law's 5 kW heated the node: 50 kJ into 100 kJ/K */
  assert_true(fabs(sig(w, "T_engine_K") - 300.5) < 1e-6);
  ht_world_free(&w);

  /* a law without a period still needs the controller added first */
  static p_law plain = {322.0, 2.0, 5.0};
  const ht_controller none = {&plain, &k_noref_ops};
  w = ht_world_create();
  assert_int_equal(ht_world_set_controller(w, &none), HT_ESTATE);
  ht_world_free(&w);

  /* on a bench too it runs at its own period, not the scenario's 0.01 s */
  ht_config* c = ht_config_create();
  double a = 0, b = 0;
  n = 0;
  assert_int_equal(bench_tref(c, &ctl, &a, &b), 2); /* 0.1 s at 20 Hz */
  assert_int_equal(n, 2);
  /* and in a world built with the scenario's controller */
  set(c, "duration_s", 2.0);
  w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &ctl), HT_OK);
  n = 0;
  assert_int_equal(ht_world_init(w, NULL), HT_OK); /* the sample at t = 0 */
  assert_int_equal(ht_world_run(w, 2.0, NULL, NULL), HT_OK);
  assert_int_equal(n, 41);
  ht_world_free(&w);
  /* a law without a period handed in after it runs at the scenario's again */
  w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &ctl), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &none), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  assert_int_equal(ht_world_run(w, 1.0, NULL, NULL), HT_OK);
  assert_int_equal(ht_world_get_stats(w, &stats), HT_OK);
  assert_int_equal(stats.events, 101);
  ht_world_free(&w);
  ht_config_free(&c);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_builtin_reference),
      cmocka_unit_test(test_law_without_reference),
      cmocka_unit_test(test_bench_log_reference),
      cmocka_unit_test(test_law_with_its_own_period),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
