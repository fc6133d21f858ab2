/* test_results.c -- results files: a MAT file read back with libmatio's reader
 * holds the same columns, units and values as the CSV of the same run.
 *
 * Subtests: a writer fed known rows (CSV and MAT from one row stream, values
 * compared at the CSV's 10 significant digits); the command-line program's
 * `run --out x.csv --out x.mat` on a short Test 1 (every column, every row);
 * refusals (a bad MAT name, a missing directory) leave no file behind; the
 * CSV number formatter gives printf("%.10g")'s text for millions of random
 * values (ties, subnormals, huge, tiny, negative, NaN, inf); a compressed MAT
 * file holds the same data; output paths (a FIFO written through, a symlink
 * followed, a directory and a dangling link refused).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <stdint.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <pthread.h>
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
  do /* the '#' lines of a run's results file */
    assert_non_null(fgets(line, sizeof line, f));
  while (line[0] == '#');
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
  /* the run's meta in the MAT file: numbers as 1 x 1 doubles, text as char
   * arrays, as the CSV's '#' lines give them (streamed and compressed alike) */
  char matz[256];
  snprintf(matz, sizeof matz, "%s/z.mat", dir);
  snprintf(cmd, sizeof cmd, "'%s' run --set duration_s=20 --out '%s' --compress -q >/dev/null", cli,
           matz);
  assert_int_equal(system(cmd), 0);
  const char* mats[2] = {mat, matz};
  for (int f = 0; f < 2; ++f) {
    mat_t* mm = Mat_Open(mats[f], MAT_ACC_RDONLY);
    assert_non_null(mm);
    matvar_t* meta = Mat_VarRead(mm, "meta");
    assert_non_null(meta);
    const char* num[] = {"rows", "duration_s", "period_s", "rtol", "nsets"};
    const double want[] = {2001, 20, 0.01, 1e-6, 1};
    for (int i = 0; i < 5; ++i) {
      matvar_t* v = Mat_VarGetStructFieldByName(meta, num[i], 0);
      if (!v || v->class_type != MAT_C_DOUBLE || v->dims[0] * v->dims[1] != 1)
        fail_msg("%s: meta.%s is not a 1 x 1 double", mats[f], num[i]);
      if (*(const double*)v->data != want[i])
        fail_msg("%s: meta.%s = %.17g, expected %.17g", mats[f], num[i], *(const double*)v->data,
                 want[i]);
    }
    char* t = mat_string_field(meta, "sets");
    assert_non_null(t);
    assert_string_equal(t, "duration_s=20");
    free(t);
    t = mat_string_field(meta, "integrator");
    assert_non_null(t);
    assert_string_equal(t, "cvode");
    free(t);
    Mat_VarFree(meta);
    Mat_Close(mm);
  }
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
  unlink(matz);
  rmdir(dir);
}

/* xorshift64: repeatable random bits */
static uint64_t g_rng = 0x9E3779B97F4A7C15ull;
static uint64_t rnd(void) {
  g_rng ^= g_rng << 13;
  g_rng ^= g_rng >> 7;
  g_rng ^= g_rng << 17;
  return g_rng;
}

/* The formatter's text is printf("%.10g")'s, byte for byte: correctly
 * rounded to 10 significant digits (ties to even), so a value read back
 * equals the computed one rounded to the printed precision. */
static void test_format_double_is_printf(void** st) {
  (void)st;
  char a[64], b[64];
  long n = 0, bad = 0;
  const double special[] = {0.0,     -0.0,   NAN,     -NAN,    INFINITY, -INFINITY,
                            4.9e-324, -4.9e-324, 2.2250738585072009e-308, 1.7976931348623157e308,
                            1e-12,   1e-5,   1e-4,    9.9999999995e-5, 0.99999999995, 9999999999.5,
                            1e10,    322.0,  304.5,   12000.0, 1.63,     0.5e-4};
  for (size_t i = 0; i < sizeof special / sizeof special[0]; ++i) {
    ht_results_format_double(a, special[i]);
    snprintf(b, sizeof b, "%.10g", special[i]);
    if (strcmp(a, b) != 0) fail_msg("%.17g: '%s', printf '%s'", special[i], a, b);
  }
  for (long i = 0; i < 2000000; ++i) {
    double v;
    const uint64_t u = rnd();
    switch (i % 6) {
    case 0: memcpy(&v, &u, sizeof v); break; /* any bit pattern: subnormals, NaN, inf, huge */
    case 1: /* log-uniform over 1e-15 .. 1e12 */
      v = pow(10.0, -15.0 + 27.0 * (double)(u >> 11) / 9007199254740992.0);
      break;
    case 2: /* decimal ties at the 11th digit: x.xxxxxxxxx5 */
      v = ((double)(u % 100000000000ull) + 0.5) / pow(10.0, (double)(rnd() % 22));
      break;
    case 3: /* short decimals (trailing zeros to drop) */
      v = (double)(u % 100000ull) * pow(10.0, (double)(rnd() % 24) - 14.0);
      break;
    case 4: /* the size of the bench's signals */
      v = 304.5 + 30.0 * sin(1e-3 * (double)i);
      break;
    default: { /* subnormals */
      const uint64_t sub = u & 0x000FFFFFFFFFFFFFull;
      memcpy(&v, &sub, sizeof v);
    }
    }
    if (rnd() & 1) v = -v;
    const int len = ht_results_format_double(a, v);
    snprintf(b, sizeof b, "%.10g", v);
    ++n;
    if (strcmp(a, b) != 0 || len != (int)strlen(b)) {
      if (bad < 5) print_message("%.17g: '%s', printf '%s'\n", v, a, b);
      ++bad;
    }
  }
  if (bad) fail_msg("%ld of %ld values differ from printf(\"%%.10g\")", bad, n);
}

/* --compress's file holds what the uncompressed one does. */
static void test_mat_compressed(void** st) {
  (void)st;
  char dir[] = "/tmp/ht_results_z_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char csv[256], mat[256];
  snprintf(csv, sizeof csv, "%s/z.csv", dir);
  snprintf(mat, sizeof mat, "%s/z.mat", dir);
  static const char* const names[] = {"t_s", "x"};
  static const char* const units[] = {"s", "m"};
  const ht_results_spec spec = {2, names, units, "z"};
  char err[512];
  ht_results* a = ht_results_open(csv, &spec, err, sizeof err);
  ht_results* b = ht_results_open(mat, &spec, err, sizeof err);
  assert_non_null(a);
  assert_non_null(b);
  assert_int_equal(ht_results_set_compress(a, 1), HT_EINVAL); /* CSV: no */
  assert_int_equal(ht_results_set_compress(b, 1), HT_OK);
  assert_int_equal(ht_results_reserve(b, 100), HT_OK); /* fewer than written: still grows */
  for (int i = 0; i < 3000; ++i) {
    const double row[2] = {0.01 * i, cos(0.01 * i)};
    assert_int_equal(ht_results_write_row(a, row), HT_OK);
    assert_int_equal(ht_results_write_row(b, row), HT_OK);
  }
  assert_int_equal(ht_results_flush(a), HT_OK);
  assert_int_equal(ht_results_rows_saved(a), 3000);
  assert_int_equal(ht_results_close(&a, err, sizeof err), HT_OK);
  assert_int_equal(ht_results_close(&b, err, sizeof err), HT_OK);
  compare(csv, mat, units);
  unlink(csv);
  unlink(mat);
  rmdir(dir);
}

/* A CSV to a FIFO goes straight through (the FIFO stays a FIFO); a MAT file
 * to it is refused; a symlink is followed (the file it points at is
 * replaced, the link stays); a directory and a dangling link are refused. */
static void test_output_paths(void** st) {
  (void)st;
  char dir[] = "/tmp/ht_results_p_XXXXXX";
  assert_non_null(mkdtemp(dir));
  char fifo[256], link[256], real[256], dangling[256], path[300];
  snprintf(fifo, sizeof fifo, "%s/fifo", dir);
  snprintf(link, sizeof link, "%s/link.csv", dir);
  snprintf(real, sizeof real, "%s/real.csv", dir);
  snprintf(dangling, sizeof dangling, "%s/dangling.csv", dir);
  assert_int_equal(mkfifo(fifo, 0600), 0);
  static const char* const names[] = {"t_s", "x"};
  const ht_results_spec spec = {2, names, NULL, NULL};
  char err[512];
  int pfd[2];
  assert_int_equal(pipe(pfd), 0);
  const pid_t pid = fork();
  assert_true(pid >= 0);
  if (pid == 0) { /* the reader: copies the FIFO into the pipe */
    close(pfd[0]);
    FILE* f = fopen(fifo, "r");
    char buf[4096];
    size_t k;
    while (f && (k = fread(buf, 1, sizeof buf, f)) > 0)
      if (write(pfd[1], buf, k) < 0) break;
    _exit(0);
  }
  close(pfd[1]);
  ht_results* r = ht_results_open(fifo, &spec, err, sizeof err);
  assert_non_null(r);
  for (int i = 0; i < 3; ++i) {
    const double row[2] = {i, 0.5 * i};
    assert_int_equal(ht_results_write_row(r, row), HT_OK);
  }
  assert_int_equal(ht_results_close(&r, err, sizeof err), HT_OK);
  char got[256] = "";
  size_t n = 0;
  ssize_t k;
  while ((k = read(pfd[0], got + n, sizeof got - 1 - n)) > 0) n += (size_t)k;
  got[n] = '\0';
  close(pfd[0]);
  waitpid(pid, NULL, 0);
  assert_string_equal(got, "t_s,x\n0,0\n1,0.5\n2,1\n");
  struct stat sb;
  assert_int_equal(lstat(fifo, &sb), 0);
  assert_true(S_ISFIFO(sb.st_mode));
  snprintf(path, sizeof path, "%s.mat", fifo);
  assert_int_equal(symlink(fifo, path), 0); /* a .mat name on a FIFO */
  assert_null(ht_results_open(path, &spec, err, sizeof err));
  assert_non_null(strstr(err, "FIFO"));
  unlink(path);

  FILE* f = fopen(real, "w");
  assert_non_null(f);
  fputs("old\n", f);
  fclose(f);
  assert_int_equal(symlink("real.csv", link), 0);
  r = ht_results_open(link, &spec, err, sizeof err);
  assert_non_null(r);
  const double row[2] = {1, 2};
  assert_int_equal(ht_results_write_row(r, row), HT_OK);
  assert_int_equal(ht_results_close(&r, err, sizeof err), HT_OK);
  assert_int_equal(lstat(link, &sb), 0);
  assert_true(S_ISLNK(sb.st_mode));
  csv_data d;
  csv_read(real, &d);
  assert_int_equal(d.nrow, 1);
  assert_int_equal(d.ncol, 2);
  csv_free(&d);

  assert_null(ht_results_open(dir, &spec, err, sizeof err));
  assert_non_null(strstr(err, "directory"));
  assert_int_equal(symlink("nowhere.csv", dangling), 0);
  assert_null(ht_results_open(dangling, &spec, err, sizeof err));
  assert_non_null(strstr(err, "missing"));
  assert_int_not_equal(access(dangling, F_OK), 0); /* still dangling: nothing was created */
  unlink(dangling);
  unlink(link);
  unlink(real);
  unlink(fifo);
  assert_int_equal(rmdir(dir), 0); /* no temporary file left */
}

/* Writers opened in one thread never change the process's umask, which every
 * thread shares: another thread polling it (through /proc) must never see it
 * differ, and a results file gets 0666 less the umask. */
typedef struct umask_watch {
  volatile int stop;
  long polls, changed;
  char expect[16];
} umask_watch;

/* The one JSON writer: numbers read back bit for bit (at most 17 digits),
 * null for what JSON cannot hold, strings escaped. */
static void test_json_writer(void** st) {
  (void)st;
  char* buf = NULL;
  size_t len = 0;
  const double v[] = {0.1, 1.0 / 3.0, 353.0206947538244, -2.5e-300, 6.02214076e23,
                      nextafter(1.0, 2.0), 5e-324, 0.0, 1e21, 123456789012345678.0};
  for (size_t i = 0; i < sizeof v / sizeof v[0]; ++i) {
    FILE* f = open_memstream(&buf, &len);
    assert_non_null(f);
    ht_json_number(f, v[i]);
    fclose(f);
    assert_true(strtod(buf, NULL) == v[i]);
    assert_true(strlen(buf) <= 24);
    free(buf);
  }
  FILE* f = open_memstream(&buf, &len);
  ht_json_number(f, 0.1);
  fputc(' ', f);
  ht_json_number(f, NAN);
  fputc(' ', f);
  ht_json_number(f, -INFINITY);
  fputc(' ', f);
  ht_json_string(f, "a\"b\\c\nd\x01\x7f" "e");
  fputc(' ', f);
  ht_json_string(f, NULL);
  fclose(f);
  assert_string_equal(buf, "0.1 null null \"a\\\"b\\\\c\\u000ad\\u0001\\u007fe\" \"\"");
  free(buf);
}

static void* watch_umask(void* arg) {
  umask_watch* u = arg;
  char line[128];
  while (!u->stop) {
    FILE* f = fopen("/proc/self/status", "r");
    if (!f) break;
    while (fgets(line, sizeof line, f))
      if (!strncmp(line, "Umask:", 6)) {
        u->polls++;
        if (!strstr(line, u->expect)) u->changed++;
      }
    fclose(f);
  }
  return NULL;
}

static void test_umask_untouched(void** st) {
  (void)st;
  FILE* probe = fopen("/proc/self/status", "r");
  if (!probe) skip();
  fclose(probe);
  const mode_t old = umask(022);
  umask_watch u = {0, 0, 0, "\t0022"};
  pthread_t th;
  assert_int_equal(pthread_create(&th, NULL, watch_umask, &u), 0);
  char dir[] = "/tmp/ht_umaskXXXXXX";
  assert_non_null(mkdtemp(dir));
  char path[256], err[256];
  snprintf(path, sizeof path, "%s/r.csv", dir);
  const char* names[] = {"t_s"};
  const ht_results_spec spec = {1, names, NULL, NULL};
  for (int i = 0; i < 3000; ++i) {
    ht_results* r = ht_results_open(path, &spec, err, sizeof err);
    assert_non_null(r);
    ht_results_abort(&r);
  }
  u.stop = 1;
  pthread_join(th, NULL);
  ht_results* r = ht_results_open(path, &spec, err, sizeof err);
  const double row[1] = {1.0};
  assert_int_equal(ht_results_write_row(r, row), HT_OK);
  assert_int_equal(ht_results_close(&r, err, sizeof err), HT_OK);
  struct stat sb;
  assert_int_equal(stat(path, &sb), 0);
  assert_int_equal(sb.st_mode & 0777, 0644);
  unlink(path);
  rmdir(dir);
  umask(old);
  fprintf(stderr, "  umask polled %ld times while 3000 writers opened: changed %ld times\n", u.polls, u.changed);
  assert_true(u.polls > 0);
  assert_int_equal(u.changed, 0);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_umask_untouched),
      cmocka_unit_test(test_json_writer),
      cmocka_unit_test(test_format_double_is_printf),
      cmocka_unit_test(test_mat_compressed),
      cmocka_unit_test(test_output_paths),
      cmocka_unit_test(test_writer_roundtrip),
      cmocka_unit_test(test_refusals),
      cmocka_unit_test(test_cli_run_csv_and_mat),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
