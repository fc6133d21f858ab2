/* test_studies.c -- the studies as library functions (hydrotherm_studies.h).
 *
 *   - the campaign's own runner (no files) gives the metrics `hydrotherm run`
 *     gives for the same scenario and overrides, to the JSON's 10 digits;
 *   - the campaign reads the thesis's values from the one table, whose rows
 *     are the tests 1-20 in order; test selection refuses bad lists;
 *   - the pool hands results on in item order whatever the threads, and a
 *     stop hook stops it; a lag run asked to stop stops with HT_ESTATE;
 *   - bad input (a clipped sine, an unknown key) is refused before any run,
 *     with one line naming it.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <cmocka.h>

#include "hydrotherm/hydrotherm_studies.h"

static const char* src_dir(void) {
  const char* s = getenv("HT_SOURCE_DIR");
  return s && *s ? s : ".";
}

/* The value of "key": in a JSON text, or NAN. */
static double json_value(const char* text, const char* key) {
  char pat[64];
  snprintf(pat, sizeof pat, "\"%s\": ", key);
  const char* p = strstr(text, pat);
  return p ? strtod(p + strlen(pat), NULL) : NAN;
}

static void test_thesis_table(void** state) {
  (void)state;
  const ht_thesis_test* t = ht_thesis_tests();
  for (int k = 0; k < HT_THESIS_TESTS; ++k) {
    assert_int_equal(t[k].no, k + 1);
    assert_int_equal(t[k].poppet, k >= 10);
    assert_ptr_equal(ht_thesis_test_find(k + 1), &t[k]);
    /* tests k and k + 10 are the same profile on the two valve kinds */
    if (k < 10) {
      assert_int_equal(t[k].sine, t[k + 10].sine);
      assert_int_equal(t[k].heat, t[k + 10].heat);
      assert_int_equal(t[k].ram, t[k + 10].ram);
      assert_true(t[k].Q_kW == t[k + 10].Q_kW);
    }
  }
  assert_null(ht_thesis_test_find(0));
  assert_null(ht_thesis_test_find(21));
  int want[HT_THESIS_TESTS + 1];
  char err[256];
  assert_int_equal(ht_campaign_select(NULL, "poppet", want, err, sizeof err), HT_OK);
  for (int t1 = 1; t1 <= HT_THESIS_TESTS; ++t1) assert_int_equal(want[t1], t1 >= 11);
  assert_int_equal(ht_campaign_select("1-3,19", "servo", want, err, sizeof err), HT_OK);
  assert_true(want[1] && want[2] && want[3] && want[19] && !want[4] && !want[18]);
  assert_int_equal(ht_campaign_select("0-11", NULL, want, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "--tests '0-11'"));
  assert_int_equal(ht_campaign_select(NULL, "both", want, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "--valves 'both'"));
}

/* the campaign's runner against `hydrotherm run ... --metrics-json` */
static int progressed[HT_THESIS_TESTS];
static int nprogressed;
static int note_progress(long k, const ht_campaign_item* it, void* user) {
  (void)user;
  progressed[nprogressed++] = it->test->no;
  assert_int_equal(k, nprogressed - 1);
  return 0;
}

static void test_campaign_runner_equals_run(void** state) {
  (void)state;
  const char* cli = getenv("HT_CLI");
  if (!cli || !*cli) skip();
  char examples[4096];
  snprintf(examples, sizeof examples, "%s/examples/thesis", src_dir());
  int want[HT_THESIS_TESTS + 1] = {0};
  want[3] = want[11] = 1;
  const char* sets[] = {"duration_s=120"};
  ht_campaign_options o = HT_CAMPAIGN_OPTIONS_INIT;
  o.examples_dir = examples;
  o.want = want;
  o.sets = sets;
  o.nsets = 1;
  o.jobs = 2;
  o.progress = note_progress;
  static ht_campaign_item items[HT_THESIS_TESTS];
  char err[512];
  const int n = ht_campaign_prepare(&o, items, err, sizeof err);
  assert_int_equal(n, 2);
  nprogressed = 0;
  assert_int_equal(ht_campaign_run(&o, items, n), 2);
  assert_int_equal(nprogressed, 2);
  assert_int_equal(progressed[0], 3);
  assert_int_equal(progressed[1], 11);
  for (int k = 0; k < n; ++k) {
    assert_int_equal(items[k].status, HT_OK);
    assert_true(items[k].have_metrics);
    char cmd[16384], json[64] = "/tmp/ht_test_studies_XXXXXX";
    const int fd = mkstemp(json);
    assert_true(fd >= 0);
    close(fd);
    snprintf(cmd, sizeof cmd, "'%s' run '%s' --set duration_s=120 --out /dev/null -q --metrics-json '%s' >/dev/null",
             cli, items[k].yaml, json);
    assert_int_equal(system(cmd), 0);
    FILE* f = fopen(json, "r");
    assert_non_null(f);
    static char text[65536];
    const size_t len = fread(text, 1, sizeof text - 1, f);
    text[len] = '\0';
    fclose(f);
    unlink(json);
    const struct {
      const char* k;
      double v;
    } m[] = {{"ess_K", items[k].metrics.ess_K},
             {"emax_K", items[k].metrics.emax_K},
             {"pavg_W", items[k].metrics.pavg_W},
             {"E_in_J", items[k].metrics.E_in_J}};
    for (size_t i = 0; i < sizeof m / sizeof m[0]; ++i) {
      const double v = json_value(text, m[i].k);
      if (!(fabs(v - m[i].v) <= 1e-9 * fabs(v) + 1e-12))
        fail_msg("test %d %s: campaign runner %.12g, hydrotherm run %.12g", items[k].test->no,
                 m[i].k, m[i].v, v);
    }
  }
  /* an unknown key in the sets: refused before any run, naming it */
  const char* bad[] = {"nosuchkey=1"};
  o.sets = bad;
  assert_true(ht_campaign_prepare(&o, items, err, sizeof err) < 0);
  assert_non_null(strstr(err, "nosuchkey"));
}

/* the pool: emit in item order with 4 threads; stop stops */
typedef struct pool_ctx {
  long order[100];
  long nemit;
  long worked;
  int stop_after;
} pool_ctx;
static void pool_work(long i, void* ctx) {
  pool_ctx* c = ctx;
  /* later items finish first */
  const struct timespec ts = {0, 100000L * (10 - i % 7)};
  nanosleep(&ts, NULL);
  __atomic_add_fetch(&c->worked, 1, __ATOMIC_SEQ_CST);
}
static int pool_emit(long i, void* ctx) {
  pool_ctx* c = ctx;
  c->order[c->nemit++] = i;
  return 0;
}
static int pool_stop(void* ctx) {
  const pool_ctx* c = ctx;
  return c->stop_after > 0 && c->nemit >= c->stop_after;
}

static void test_pool_order_and_stop(void** state) {
  (void)state;
  static pool_ctx c;
  memset(&c, 0, sizeof c);
  ht_pool_ops ops = {.work = pool_work, .emit = pool_emit, .stop = pool_stop};
  assert_int_equal(ht_pool_run(100, 4, &ops, &c), 100);
  for (long i = 0; i < 100; ++i) assert_int_equal(c.order[i], i);
  memset(&c, 0, sizeof c);
  c.stop_after = 10;
  const long n = ht_pool_run(100, 1, &ops, &c);
  assert_int_equal(n, 10);
  assert_int_equal(c.worked, 10);
  assert_true(ht_default_jobs() >= 1 && ht_default_jobs() <= HT_MAX_JOBS);
}

static int stop_now(void* user) {
  (void)user;
  return 1;
}

static void test_lag_input_and_stop(void** state) {
  (void)state;
  char err[512];
  ht_lag_result r;
  ht_lag_options o = HT_LAG_OPTIONS_INIT;
  o.offset_V = 2.0; /* 2 - 3 V: the valve would clip */
  assert_int_equal(ht_lag_run(&o, &r, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "below 0 V"));
  o = (ht_lag_options)HT_LAG_OPTIONS_INIT;
  const char* sets[] = {"nosuchkey=1"};
  o.sets = sets;
  o.nsets = 1;
  assert_true(ht_lag_run(&o, &r, err, sizeof err) != HT_OK);
  assert_non_null(strstr(err, "--set nosuchkey=1"));
  o = (ht_lag_options)HT_LAG_OPTIONS_INIT;
  o.stop = stop_now;
  assert_int_equal(ht_lag_run(&o, &r, err, sizeof err), HT_ESTATE);
  assert_non_null(strstr(err, "interrupted"));
  /* the J sweep's defaults start at the model's inertia and hold the fan
   * assembly's 1/2 M R^2 */
  double v[HT_LAG_MAX_SWEEP];
  o = (ht_lag_options)HT_LAG_OPTIONS_INIT;
  assert_int_equal(ht_lag_sweep_defaults(&o, HT_LAG_SWEEP_J, v, HT_LAG_MAX_SWEEP, err, sizeof err), 6);
  ht_config* c = ht_config_create();
  double J = 0, M = 0, R = 0;
  ht_config_get(c, "J_fan_kgm2", &J);
  ht_config_get(c, "M_fan_kg", &M);
  ht_config_get(c, "R_fan_m", &R);
  ht_config_free(&c);
  assert_true(v[0] == J);
  assert_true(v[4] == 0.5 * M * R * R);
}

static int char_points_seen;
static int char_count(const ht_char_point* p, void* user) {
  (void)p;
  (void)user;
  ++char_points_seen;
  return 0;
}

static void test_characterize_refuses_before_running(void** state) {
  (void)state;
  char err[512];
  static ht_char_point pts[HT_CHAR_MAX_POINTS * HT_CHAR_MAX_SUPPLY];
  ht_char_options o = HT_CHAR_OPTIONS_INIT;
  const char* sets[] = {"J_fan_kgm2=-1"};
  o.sets = sets;
  o.nsets = 1;
  o.progress = char_count;
  char_points_seen = 0;
  assert_true(ht_characterize(&o, pts, err, sizeof err) < 0);
  assert_int_equal(char_points_seen, 0);
  assert_non_null(strstr(err, "J_fan_kgm2"));
  o = (ht_char_options)HT_CHAR_OPTIONS_INIT;
  o.points = 1;
  assert_int_equal(ht_characterize(&o, pts, err, sizeof err), HT_EINVAL);
  /* Figure 3.5's pressures */
  double P[HT_CHAR_MAX_SUPPLY];
  o.pump = 1;
  assert_int_equal(ht_char_supplies(&o, P), 3);
  assert_true(P[0] == 1720e3 && P[1] == 3450e3 && P[2] == 5170e3);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_thesis_table),
      cmocka_unit_test(test_pool_order_and_stop),
      cmocka_unit_test(test_lag_input_and_stop),
      cmocka_unit_test(test_characterize_refuses_before_running),
      cmocka_unit_test(test_campaign_runner_equals_run),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
