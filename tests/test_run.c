/* test_run.c -- one run into sinks (hydrotherm_run.h) on a short Test 1.
 *
 * Subtests:
 *   sinks_agree     a CSV (writer thread), a CSV (no thread), a CSV of every
 *                   7th sample, two MAT files (written in row and through
 *                   the writer thread) and a live callback from one run:
 *                   every CSV cell is the %.10g text of the live sample's
 *                   value, every MAT double is the live value bit for bit,
 *                   the threaded CSV is byte for byte the unthreaded one and
 *                   the file ht_results writes from the live rows directly;
 *                   rows = ceil(samples / every) + the end state when new;
 *   run_world       ht_run_world on a world the test builds gives the same
 *                   live samples, bit for bit;
 *   stop_keeps      a stop hook at t = 1 s: the CSV holds the rows up to it;
 *   writer_error    a CSV under a file size limit (RLIMIT_FSIZE): the writer
 *                   thread's failure stops the run before its end with the
 *                   writer's message, and the file keeps complete rows, each
 *                   the live sample's text;
 *   dev_full        a CSV to /dev/full: the run fails with the message;
 *   size_limit      a run over 2 GB is refused before it starts (nothing
 *                   created, the message names --every); with force it warns;
 *   options_of      the run options come from the scenario's keys;
 *   columns_by_name every column of every row is the world's signal of its
 *                   name (ht_world_get), and ht_world_signals is
 *                   ht_world_signal element by element.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cmocka.h>
#include <matio.h>

#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_control.h" /* ht_scenario_build */
#include "hydrotherm/hydrotherm_run.h"
#include "ht_test.h"

/*------------------------------------------------------------- helpers */

/* The live samples of a run. */
typedef struct live {
  int ncol;
  long n, cap;
  double* v; /* n x ncol */
  double stop_at_s; /* the stop hook's time (inf: never) */
} live;

static int on_live(const ht_run_columns* c, const double* v, void* user) {
  live* l = user;
  if (l->n == l->cap) {
    l->cap = l->cap ? 2 * l->cap : 1024;
    l->v = realloc(l->v, sizeof(double) * (size_t)l->cap * (size_t)c->ncol);
    assert_non_null(l->v);
  }
  l->ncol = c->ncol;
  memcpy(l->v + (size_t)l->n * (size_t)c->ncol, v, sizeof(double) * (size_t)c->ncol);
  l->n++;
  return 0;
}

static int stop_at(void* user) {
  const live* l = user;
  return l->n > 0 && l->v[(size_t)(l->n - 1) * (size_t)l->ncol] >= l->stop_at_s;
}

static char* slurp(const char* path, long* len) {
  FILE* f = fopen(path, "rb");
  if (!f) fail_msg("cannot read '%s'", path);
  fseek(f, 0, SEEK_END);
  *len = ftell(f);
  fseek(f, 0, SEEK_SET);
  char* b = malloc((size_t)*len + 1);
  assert_non_null(b);
  assert_int_equal(fread(b, 1, (size_t)*len, f), (size_t)*len);
  b[*len] = '\0';
  fclose(f);
  return b;
}

/* Checks that the CSV at path has the header names and, in row i, the text
 * ht_results_format_double gives for live row want[i]; returns its rows. */
static long check_csv(const char* path, const ht_run_columns* cols, const live* l,
                      const long* want, long nwant) {
  long len;
  char* b = slurp(path, &len);
  if (len == 0 || b[len - 1] != '\n') fail_msg("'%s': does not end in a complete line", path);
  char* save = NULL;
  char* line = strtok_r(b, "\n", &save);
  while (line && line[0] == '#') line = strtok_r(NULL, "\n", &save); /* the run's meta */
  assert_non_null(line);
  /* the header */
  {
    char* s2 = NULL;
    int k = 0;
    for (char* tok = strtok_r(line, ",", &s2); tok; tok = strtok_r(NULL, ",", &s2), ++k) {
      if (k >= cols->ncol) fail_msg("'%s': more than %d header columns", path, cols->ncol);
      if (strcmp(tok, cols->names[k]) != 0)
        fail_msg("'%s': header column %d is '%s', expected '%s'", path, k, tok, cols->names[k]);
    }
    if (k != cols->ncol) fail_msg("'%s': %d header columns, expected %d", path, k, cols->ncol);
  }
  long r = 0;
  for (line = strtok_r(NULL, "\n", &save); line; line = strtok_r(NULL, "\n", &save), ++r) {
    if (r >= nwant) fail_msg("'%s': more than the %ld rows expected", path, nwant);
    const double* v = l->v + (size_t)want[r] * (size_t)l->ncol;
    char* s2 = NULL;
    int k = 0;
    for (char* tok = strtok_r(line, ",", &s2); tok; tok = strtok_r(NULL, ",", &s2), ++k) {
      char txt[32];
      ht_results_format_double(txt, v[k]);
      if (k >= l->ncol || strcmp(tok, txt) != 0)
        fail_msg("'%s' row %ld column %s: '%s', the live sample %ld gives '%s'", path, r,
                 k < cols->ncol ? cols->names[k] : "?", tok, want[r], txt);
    }
    if (k != l->ncol) fail_msg("'%s' row %ld: %d columns, expected %d", path, r, k, l->ncol);
  }
  free(b);
  return r;
}

static ht_config* test1(double duration_s) {
  ht_config* c = ht_config_create();
  assert_non_null(c);
  set(c, "duration_s", duration_s);
  return c;
}

/* The columns a run of c gives (names, units: the world's strings, valid
 * while *w lives), on its world, initialized at t = 0. */
static ht_run_columns columns_of(const ht_config* c, ht_world** w, const char*** names,
                                 const char*** units) {
  *w = ht_world_create();
  char err[512];
  if (ht_scenario_build(*w, c, NULL, NULL, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_int_equal(ht_world_init(*w, NULL), HT_OK);
  int* src = NULL;
  const int n = ht_run_columns_of(*w, names, units, &src, NULL, NULL);
  assert_true(n > 14);
  free(src);
  return (ht_run_columns){.ncol = n, .names = *names, .units = *units};
}

static void tmp_path(char* buf, size_t n, const char* name) {
  snprintf(buf, n, "%s/%s", getenv("HT_TEST_TMP"), name);
}

/*------------------------------------------------------------- subtests */

static void test_sinks_agree(void** st) {
  (void)st;
  ht_config* c = test1(3.0);
  char csv[4096], csv1[4096], csv7[4096], mat[4096], matt[4096], direct[4096];
  tmp_path(csv, sizeof csv, "a.csv");
  tmp_path(csv1, sizeof csv1, "a1.csv");
  tmp_path(csv7, sizeof csv7, "a7.csv");
  tmp_path(mat, sizeof mat, "a.mat");
  tmp_path(matt, sizeof matt, "at.mat");
  tmp_path(direct, sizeof direct, "direct.csv");
  ht_sink_results_options unthreaded = HT_SINK_RESULTS_OPTIONS_INIT;
  unthreaded.threaded = 0;
  ht_sink_results_options seventh = HT_SINK_RESULTS_OPTIONS_INIT;
  seventh.every = 7;
  ht_sink_results_options threaded = HT_SINK_RESULTS_OPTIONS_INIT;
  threaded.threaded = 1;
  live l = {.stop_at_s = INFINITY};
  ht_sink* s[6] = {ht_sink_results(csv, NULL),        ht_sink_results(csv1, &unthreaded),
                   ht_sink_results(csv7, &seventh),    ht_sink_results(mat, NULL),
                   ht_sink_live(on_live, &l, 1),       ht_sink_results(matt, &threaded)};
  for (int j = 0; j < 6; ++j) assert_non_null(s[j]);
  ht_run_spec spec = HT_RUN_SPEC_INIT;
  spec.where = "test";
  ht_run_result r;
  if (ht_run_config(c, &spec, s, 6, &r) != HT_OK) fail_msg("run: %s", r.err);
  assert_true(r.started);
  assert_false(r.stopped);
  assert_true(fabs(r.t_end_s - 3.0) < 1e-9);
  /* 3 s at 10 ms: t = 0, 0.01, ..., 3 */
  assert_int_equal(r.samples, 301);
  assert_int_equal(l.n, 301);
  assert_int_equal(ht_sink_rows(s[4]), 301);

  ht_world* w;
  const char** names;
  const char** units;
  const ht_run_columns cols = columns_of(c, &w, &names, &units);
  assert_int_equal(cols.ncol, l.ncol);
  long* want = malloc(sizeof(long) * 400);
  for (long i = 0; i < l.n; ++i) want[i] = i;
  assert_int_equal(check_csv(csv, &cols, &l, want, l.n), 301);
  assert_int_equal(ht_sink_results_saved(s[0]), 301);
  assert_true(ht_sink_results_in_place(s[0]));
  /* every 7th: samples 0, 7, ..., 294, then the end state (sample 300) */
  long n7 = 0;
  for (long i = 0; i < l.n; i += 7) want[n7++] = i;
  assert_int_equal(n7, (301 + 6) / 7);
  want[n7++] = 300;
  assert_int_equal(check_csv(csv7, &cols, &l, want, n7), n7);
  assert_int_equal(ht_sink_rows(s[2]), n7);

  /* the threaded CSV is the unthreaded one, and the one ht_results writes
   * from the live rows */
  long la, lb, lc;
  char* a = slurp(csv, &la);
  char* b = slurp(csv1, &lb);
  char err[1024];
  const ht_results_spec rs = {cols.ncol, cols.names, cols.units, NULL};
  ht_results* d = ht_results_open(direct, &rs, err, sizeof err);
  if (!d) fail_msg("%s", err);
  assert_int_equal(ht_results_set_meta(d, &r.meta), HT_OK); /* the run's header */
  for (long i = 0; i < l.n; ++i)
    assert_int_equal(ht_results_write_row(d, l.v + (size_t)i * (size_t)l.ncol), HT_OK);
  assert_int_equal(ht_results_close(&d, err, sizeof err), HT_OK);
  char* dd = slurp(direct, &lc);
  assert_int_equal(la, lb);
  assert_int_equal(la, lc);
  assert_memory_equal(a, b, (size_t)la);
  assert_memory_equal(a, dd, (size_t)la);
  free(a), free(b), free(dd);

  /* the MAT files (written in row, and through the writer thread): each
   * column is the live values, bit for bit */
  const char* mats[2] = {mat, matt};
  for (int f = 0; f < 2; ++f) {
    mat_t* m = Mat_Open(mats[f], MAT_ACC_RDONLY);
    assert_non_null(m);
    for (int k = 0; k < cols.ncol; ++k) {
      matvar_t* v = Mat_VarRead(m, cols.names[k]);
      if (!v) fail_msg("'%s' has no variable '%s'", mats[f], cols.names[k]);
      assert_int_equal(v->dims[0], (size_t)l.n);
      const double* x = v->data;
      for (long i = 0; i < l.n; ++i) {
        const double y = l.v[(size_t)i * (size_t)l.ncol + (size_t)k];
        if (memcmp(&x[i], &y, sizeof y) != 0)
          fail_msg("'%s' %s row %ld: %.17g, the live sample gives %.17g", mats[f], cols.names[k],
                   i, x[i], y);
      }
      Mat_VarFree(v);
    }
    Mat_Close(m);
    assert_int_equal(ht_sink_results_saved(s[f == 0 ? 3 : 5]), l.n);
  }

  /* ht_run_world on a world built here: the same samples, bit for bit */
  live l2 = {.stop_at_s = INFINITY};
  ht_sink* s2 = ht_sink_live(on_live, &l2, 1);
  if (ht_run_world(w, 3.0, 0.01, NULL, &s2, 1, &r) != HT_OK) fail_msg("run_world: %s", r.err);
  assert_int_equal(l2.n, l.n);
  assert_memory_equal(l2.v, l.v, sizeof(double) * (size_t)l.n * (size_t)l.ncol);
  ht_sink_free(&s2);
  free(l2.v);

  for (int j = 0; j < 6; ++j) ht_sink_free(&s[j]);
  assert_null(s[0]);
  free(names), free(units), free(want), free(l.v);
  ht_world_free(&w);
  ht_config_free(&c);
}

static void test_stop_keeps(void** st) {
  (void)st;
  ht_config* c = test1(20.0);
  char csv[4096];
  tmp_path(csv, sizeof csv, "stop.csv");
  live l = {.stop_at_s = 1.0};
  ht_sink* s[2] = {ht_sink_live(on_live, &l, 1), ht_sink_results(csv, NULL)};
  ht_run_spec spec = HT_RUN_SPEC_INIT;
  spec.stop = stop_at;
  spec.user = &l;
  ht_run_result r;
  assert_int_equal(ht_run_config(c, &spec, s, 2, &r), HT_OK);
  assert_true(r.stopped);
  assert_true(fabs(r.t_end_s - 1.0) < 1e-9);
  assert_int_equal(l.n, 101);
  ht_world* w;
  const char** names;
  const char** units;
  const ht_run_columns cols = columns_of(c, &w, &names, &units);
  long want[101];
  for (long i = 0; i < 101; ++i) want[i] = i;
  assert_int_equal(check_csv(csv, &cols, &l, want, 101), 101);
  for (int j = 0; j < 2; ++j) ht_sink_free(&s[j]);
  free(names), free(units), free(l.v);
  ht_world_free(&w);
  ht_config_free(&c);
}

static void test_writer_error(void** st) {
  (void)st;
  ht_config* c = test1(2000.0);
  char csv[4096];
  tmp_path(csv, sizeof csv, "full.csv");
  live l = {.stop_at_s = INFINITY};
  ht_sink* s[2] = {ht_sink_live(on_live, &l, 1), ht_sink_results(csv, NULL)};
  struct rlimit old, lim;
  assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
  lim = old;
  lim.rlim_cur = 1536 * 1024; /* the second 1 MiB buffer fails */
  signal(SIGXFSZ, SIG_IGN);
  assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
  ht_run_result r;
  const int rc = ht_run_config(c, NULL, s, 2, &r);
  assert_int_equal(setrlimit(RLIMIT_FSIZE, &old), 0);
  assert_int_equal(rc, HT_EFILE);
  assert_int_equal(r.failed_sink, 1);
  if (!strstr(r.err, "complete rows") || !strstr(r.err, "(the run stopped at t = "))
    fail_msg("message: %s", r.err);
  /* stopped at the next row after the failure: the second 1 MiB buffer (row
   * 5 461 of about 384 bytes) fails, and the simulation runs at most the
   * queue (128 blocks of 234 rows) and a block ahead of the writer, so it
   * stops before row 35 700 (t = 357 s), whatever the scheduling */
  if (!(r.t_end_s < 400.0)) fail_msg("the run went on to t = %g s after the failure", r.t_end_s);
  assert_true(l.n < 40001);
  const long saved = ht_sink_results_saved(s[1]);
  assert_true(saved > 0);
  assert_true(ht_sink_results_in_place(s[1]));
  ht_world* w;
  const char** names;
  const char** units;
  const ht_run_columns cols = columns_of(c, &w, &names, &units);
  long* want = malloc(sizeof(long) * (size_t)l.n);
  for (long i = 0; i < l.n; ++i) want[i] = i;
  assert_int_equal(check_csv(csv, &cols, &l, want, l.n), saved);
  for (int j = 0; j < 2; ++j) ht_sink_free(&s[j]);
  free(names), free(units), free(want), free(l.v);
  ht_world_free(&w);
  ht_config_free(&c);
}

static void test_dev_full(void** st) {
  (void)st;
  if (access("/dev/full", W_OK) != 0) skip();
  ht_config* c = test1(2000.0);
  ht_sink* s = ht_sink_results("/dev/full", NULL);
  ht_run_result r;
  assert_int_equal(ht_run_config(c, NULL, &s, 1, &r), HT_EFILE);
  if (!strstr(r.err, "/dev/full") || !strstr(r.err, "(the run stopped at t = "))
    fail_msg("message: %s", r.err);
  /* the first 1 MiB write fails (row 2 731): the run stops within the queue */
  if (!(r.t_end_s < 400.0)) fail_msg("the run went on to t = %g s after the failure", r.t_end_s);
  assert_int_equal(ht_sink_results_saved(s), 0);
  ht_sink_free(&s);
  ht_config_free(&c);
}

static int nwarn;
static char warned[1024];
static void on_warn(const char* msg, void* user) {
  (void)user;
  ++nwarn;
  snprintf(warned, sizeof warned, "%s", msg);
}
static int stop_now(void* user) {
  (void)user;
  return 1;
}

static void test_size_limit(void** st) {
  (void)st;
  ht_config* c = test1(1e7);
  char csv[4096];
  tmp_path(csv, sizeof csv, "huge.csv");
  ht_sink* s = ht_sink_results(csv, NULL);
  ht_run_result r;
  assert_int_equal(ht_run_config(c, NULL, &s, 1, &r), HT_EINVAL);
  assert_false(r.started);
  if (!strstr(r.err, "GB limit") || !strstr(r.err, "--every N (N >= ")) fail_msg("%s", r.err);
  struct stat sb;
  assert_int_not_equal(stat(csv, &sb), 0);
  ht_sink_free(&s);
  /* with force: a warning, and the run goes on */
  ht_sink_results_options o = HT_SINK_RESULTS_OPTIONS_INIT;
  o.force = 1;
  s = ht_sink_results(csv, &o);
  ht_run_spec spec = HT_RUN_SPEC_INIT;
  spec.warn = on_warn;
  spec.stop = stop_now;
  nwarn = 0;
  assert_int_equal(ht_run_config(c, &spec, &s, 1, &r), HT_OK);
  assert_true(r.started && r.stopped);
  assert_int_equal(nwarn, 1);
  if (!strstr(warned, "(--force)")) fail_msg("warning: %s", warned);
  assert_int_equal(ht_sink_results_saved(s), 1);
  ht_sink_free(&s);
  ht_config_free(&c);
}

static void test_options_of(void** st) {
  (void)st;
  ht_config* c = test1(10.0);
  set(c, "rtol", 2e-7);
  set(c, "atol_scale", 3.0);
  set(c, "reinit_du_V", 0.25);
  ht_run_options o;
  char err[256] = "";
  assert_int_equal(ht_run_options_of(c, "rkm", &o, err, sizeof err), HT_OK);
  assert_true(o.rtol == 2e-7 && o.atol_scale == 3.0 && o.reinit_du_V == 0.25);
  ht_integrator rkm;
  assert_int_equal(ht_integrator_from_name("rkm", &rkm), HT_OK);
  assert_int_equal(o.integrator, rkm);
  assert_int_equal(ht_run_options_of(c, "euler", &o, err, sizeof err), HT_EINVAL);
  if (!strstr(err, "'euler'")) fail_msg("message: %s", err);
  ht_config_free(&c);
}

/* A row's every column is the world's signal of that name at the sample
 * (ht_world_get: a lookup by name, apart from the run's index table), and
 * ht_world_signals is ht_world_signal element by element. */
typedef struct by_name {
  const ht_world* w;
  long rows;
} by_name;

static int check_by_name(const ht_run_columns* c, const double* v, void* user) {
  by_name* b = user;
  const double* sig = ht_world_signals(b->w);
  assert_non_null(sig);
  for (int i = 0; i < ht_world_signal_count(b->w); ++i) {
    const double x = ht_world_signal(b->w, i);
    if (memcmp(&x, &sig[i], sizeof x) != 0)
      fail_msg("signal %d: ht_world_signals %.17g, ht_world_signal %.17g", i, sig[i], x);
  }
  for (int k = 0; k < c->ncol; ++k) {
    double x;
    assert_int_equal(ht_world_get(b->w, c->names[k], &x), HT_OK);
    if (memcmp(&x, &v[k], sizeof x) != 0)
      fail_msg("row %ld column %s: %.17g, the world's signal %.17g", b->rows, c->names[k], v[k], x);
  }
  b->rows++;
  return 0;
}

static void test_columns_by_name(void** st) {
  (void)st;
  ht_config* c = test1(0.5);
  ht_world* w = ht_world_create();
  char err[512];
  if (ht_scenario_build(w, c, NULL, NULL, err, sizeof err) != HT_OK) fail_msg("%s", err);
  assert_null(ht_world_signals(w)); /* before init */
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  by_name b = {.w = w};
  ht_sink* s[1] = {ht_sink_live(check_by_name, &b, 1)};
  ht_run_result r;
  if (ht_run_world(w, 0.5, 0.01, NULL, s, 1, &r) != HT_OK) fail_msg("run: %s", r.err);
  assert_int_equal(b.rows, 51);
  ht_sink_free(&s[0]);
  ht_world_free(&w);
  ht_config_free(&c);
}

int main(void) {
  char dir[] = "/tmp/test_run.XXXXXX";
  if (!mkdtemp(dir)) return 1;
  setenv("HT_TEST_TMP", dir, 1);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_sinks_agree), cmocka_unit_test(test_stop_keeps),
      cmocka_unit_test(test_writer_error), cmocka_unit_test(test_dev_full),
      cmocka_unit_test(test_size_limit), cmocka_unit_test(test_options_of),
      cmocka_unit_test(test_columns_by_name)};
  const int rc = cmocka_run_group_tests(tests, NULL, NULL);
  char cmd[256];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  if (system(cmd) != 0) return 1;
  return rc;
}
