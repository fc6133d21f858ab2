/* test_results.c -- results files: a MAT file read back with libmatio's reader
 * holds the same columns, units and values as the CSV of the same run.
 *
 * Subtests: a writer fed known rows (CSV and MAT from one row stream, values
 * compared at the CSV's 10 significant digits); the command-line program's
 * `run --out x.csv --out x.mat` on a short Test 1 (every column, every row);
 * refusals (a bad MAT name, a missing directory) leave no file behind.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>
#include <matio.h>

#include "hydrotherm/hydrotherm.h"

typedef struct csv_data {
  int ncol;
  long nrow;
  char* names[512];
  double* v; /* nrow x ncol, row major */
} csv_data;

static void csv_free(csv_data* d) {
  for (int i = 0; i < d->ncol; ++i) free(d->names[i]);
  free(d->v);
}

static void csv_read(const char* path, csv_data* d) {
  memset(d, 0, sizeof *d);
  FILE* f = fopen(path, "r");
  assert_non_null(f);
  static char line[1 << 16];
  assert_non_null(fgets(line, sizeof line, f));
  line[strcspn(line, "\r\n")] = '\0';
  for (char* tok = strtok(line, ","); tok; tok = strtok(NULL, ",")) d->names[d->ncol++] = strdup(tok);
  long cap = 1024;
  d->v = malloc(sizeof(double) * (size_t)(cap * d->ncol));
  while (fgets(line, sizeof line, f)) {
    if (d->nrow == cap) {
      cap *= 2;
      d->v = realloc(d->v, sizeof(double) * (size_t)(cap * d->ncol));
    }
    char* p = line;
    for (int k = 0; k < d->ncol; ++k) {
      char* end;
      d->v[d->nrow * d->ncol + k] = strtod(p, &end);
      assert_true(end != p);
      p = end + (*end == ',');
    }
    d->nrow++;
  }
  fclose(f);
}

static int close_to(double a, double b) {
  if (isnan(a) || isnan(b)) return isnan(a) && isnan(b);
  return fabs(a - b) <= 1e-9 * fmax(fabs(a), fabs(b)) + 1e-300;
}

static char* mat_string_field(matvar_t* st, const char* field) {
  matvar_t* v = Mat_VarGetStructFieldByName(st, field, 0);
  if (!v || v->class_type != MAT_C_CHAR) return NULL;
  const size_t n = v->dims[0] * v->dims[1];
  char* s = calloc(n + 1, 1);
  const unsigned char* p = v->data;
  if (v->data_type == MAT_T_UINT16 || v->data_type == MAT_T_UTF16) {
    const unsigned short* q = v->data;
    for (size_t i = 0; i < n; ++i) s[i] = (char)q[i];
  } else {
    memcpy(s, p, n);
  }
  return s;
}

/* Every CSV column is a rows x 1 double in the MAT file with the same values,
 * and units.<name> is a string. */
static void compare(const char* csv_path, const char* mat_path, const char* const* units) {
  csv_data d;
  csv_read(csv_path, &d);
  assert_true(d.ncol > 0);
  mat_t* mat = Mat_Open(mat_path, MAT_ACC_RDONLY);
  assert_non_null(mat);
  assert_int_equal(Mat_GetVersion(mat), MAT_FT_MAT5);
  matvar_t* u = Mat_VarRead(mat, "units");
  assert_non_null(u);
  assert_int_equal(u->class_type, MAT_C_STRUCT);
  for (int k = 0; k < d.ncol; ++k) {
    matvar_t* v = Mat_VarRead(mat, d.names[k]);
    if (!v) fail_msg("MAT file has no variable '%s'", d.names[k]);
    assert_int_equal(v->class_type, MAT_C_DOUBLE);
    assert_int_equal(v->rank, 2);
    assert_int_equal(v->dims[0], (size_t)d.nrow);
    assert_int_equal(v->dims[1], 1);
    const double* x = v->data;
    for (long r = 0; r < d.nrow; ++r)
      if (!close_to(x[r], d.v[r * d.ncol + k]))
        fail_msg("%s row %ld: MAT %.17g, CSV %.17g", d.names[k], r, x[r], d.v[r * d.ncol + k]);
    char* unit = mat_string_field(u, d.names[k]);
    if (!unit) fail_msg("units.%s missing", d.names[k]);
    if (units) assert_string_equal(unit, units[k]);
    free(unit);
    Mat_VarFree(v);
  }
  Mat_VarFree(u);
  matvar_t* meta = Mat_VarRead(mat, "meta");
  assert_non_null(meta);
  char* ver = mat_string_field(meta, "version");
  assert_non_null(ver);
  assert_string_equal(ver, ht_version());
  free(ver);
  Mat_VarFree(meta);
  Mat_Close(mat);
  csv_free(&d);
}

static void test_writer_roundtrip(void** st) {
  (void)st;
  char dir[] = "/tmp/ht_results_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char csv[256], mat[256];
  snprintf(csv, sizeof csv, "%s/a.csv", dir);
  snprintf(mat, sizeof mat, "%s/a.mat", dir);
  static const char* const names[] = {"t_s", "T_engine_K", "tiny", "neg_big"};
  static const char* const units[] = {"s", "K", "-", "Pa"};
  const ht_results_spec spec = {4, names, units, "roundtrip"};
  char err[512];
  ht_results* a = ht_results_open(csv, &spec, err, sizeof err);
  ht_results* b = ht_results_open(mat, &spec, err, sizeof err);
  assert_non_null(a);
  assert_non_null(b);
  /* nothing is in place until close */
  assert_int_not_equal(access(csv, F_OK), 0);
  assert_int_not_equal(access(mat, F_OK), 0);
  for (int i = 0; i < 5000; ++i) {
    const double row[4] = {0.01 * i, 304.5 + 17.5 * sin(0.001 * i), 1e-7 * i * 1.234567891,
                           -3.3e7 / (i + 1.0)};
    assert_int_equal(ht_results_write_row(a, row), HT_OK);
    assert_int_equal(ht_results_write_row(b, row), HT_OK);
  }
  assert_int_equal(ht_results_rows(b), 5000);
  assert_int_equal(ht_results_close(&a, err, sizeof err), HT_OK);
  assert_int_equal(ht_results_close(&b, err, sizeof err), HT_OK);
  assert_null(a);
  assert_null(b);
  compare(csv, mat, units);
  unlink(csv);
  unlink(mat);
  rmdir(dir);
}

static void test_refusals(void** st) {
  (void)st;
  static const char* const bad[] = {"ok", "1bad"};
  const ht_results_spec spec = {2, bad, NULL, NULL};
  char err[512] = "";
  assert_null(ht_results_open("/tmp/ht_results_bad.mat", &spec, err, sizeof err));
  assert_non_null(strstr(err, "1bad"));
  assert_int_not_equal(access("/tmp/ht_results_bad.mat", F_OK), 0);
  static const char* const good[] = {"x"};
  const ht_results_spec s1 = {1, good, NULL, NULL};
  assert_null(ht_results_open("/nonexistent/dir/r.csv", &s1, err, sizeof err));
  assert_non_null(strstr(err, "/nonexistent/dir/r.csv"));
  /* abort leaves nothing */
  ht_results* r = ht_results_open("/tmp/ht_results_abort.csv", &s1, err, sizeof err);
  assert_non_null(r);
  ht_results_abort(&r);
  assert_null(r);
  assert_int_not_equal(access("/tmp/ht_results_abort.csv", F_OK), 0);
  assert_int_equal(ht_results_format_of("a/B.MAT"), HT_RESULTS_MAT);
  assert_int_equal(ht_results_format_of("a.mat.csv"), HT_RESULTS_CSV);
}

/* The command-line program writes the same run as CSV and MAT. */
static void test_cli_run_csv_and_mat(void** st) {
  (void)st;
  const char* cli = getenv("HT_CLI");
  if (!cli) skip();
  char dir[] = "/tmp/ht_results_cli_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char cmd[1024], csv[256], mat[256];
  snprintf(csv, sizeof csv, "%s/r.csv", dir);
  snprintf(mat, sizeof mat, "%s/r.mat", dir);
  snprintf(cmd, sizeof cmd, "'%s' run --set duration_s=20 --out '%s' --out '%s' -q >/dev/null", cli,
           csv, mat);
  assert_int_equal(system(cmd), 0);
  compare(csv, mat, NULL);
  /* a few units by name */
  mat_t* m = Mat_Open(mat, MAT_ACC_RDONLY);
  assert_non_null(m);
  matvar_t* u = Mat_VarRead(m, "units");
  assert_non_null(u);
  char* s = mat_string_field(u, "t_s");
  assert_string_equal(s, "s");
  free(s);
  s = mat_string_field(u, "T_engine_K");
  assert_string_equal(s, "K");
  free(s);
  Mat_VarFree(u);
  Mat_Close(m);
  unlink(csv);
  unlink(mat);
  rmdir(dir);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_writer_roundtrip),
      cmocka_unit_test(test_refusals),
      cmocka_unit_test(test_cli_run_csv_and_mat),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
