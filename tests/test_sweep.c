/* test_sweep.c -- the sweep and tune of the studies library (hydrotherm_studies.h).
 *
 *   - the random points are the documented sequence: GSL's mt19937 seeded
 *     with the seed (its first output for 5489 is the reference MT19937's
 *     3499211612), drawn point after point, key after key, through the
 *     documented quantiles; recomputed here with GSL directly;
 *   - without --lhs a point's values do not depend on the number of points;
 *     with it, every key has one point in each stratum (and the permutations
 *     are the documented shuffles); the grid's last key varies fastest;
 *   - the definition's parsers refuse bad specs with one line naming them;
 *   - the runs: rows the same for 1 and 2 threads, the progress callback in
 *     point order, every row one the journal check accepts; points that
 *     differ only in duration_s give the same rows on their group's shared
 *     model (one model per group) as on a model each; a journal read back gives the rows and leaves the missing
 *     points in order for ht_sweep_take, a bad row is refused naming its line
 *     and field; a stop hook stops the handing out;
 *   - every point runs through the run path: a program's sinks see each
 *     sample, leave the rows as they are, and fail the point with their
 *     message; the journal and the table file hold the header and the rows;
 *   - tune: the weights parser, the gains per law, the valve check, and J of
 *     an evaluation is the documented mean of the runs' own metrics.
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

#include <gsl/gsl_cdf.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>

#include "hydrotherm/hydrotherm_run.h" /* the sinks */
#include "hydrotherm/hydrotherm_studies.h"

static void def_random(ht_sweep_def* d, long n, const char* const* dists, int nd) {
  const ht_sweep_def d0 = HT_SWEEP_DEF_INIT;
  *d = d0;
  char err[512];
  for (int i = 0; i < nd; ++i) assert_int_equal(ht_sweep_add_dist(d, dists[i], err, sizeof err), HT_OK);
  d->random_n = n;
  assert_int_equal(ht_sweep_parse_metrics(d, "steps", err, sizeof err), HT_OK);
}

/* The reference MT19937: init_genrand(5489) gives 3499211612 first. */
static void test_generator_is_mt19937(void** state) {
  (void)state;
  ht_sweep_def d;
  const char* dist[] = {"K_P=uniform:0:1"};
  def_random(&d, 3, dist, 1);
  d.seed = 5489;
  double v[3];
  char err[256];
  assert_int_equal(ht_sweep_points(&d, v, err, sizeof err), HT_OK);
  assert_true(v[0] == 3499211612.0 / 4294967296.0);
}

/* Seed 42, three keys: every value is the documented draw through the
 * documented quantile, bit for bit; the quantiles invert (erfc). */
static void test_documented_draws(void** state) {
  (void)state;
  ht_sweep_def d;
  const char* dist[] = {"Q_in_W=normal:10000:500", "K_P=uniform:0.5:0.8", "K_I=lognormal:-3.7:0.2"};
  enum { N = 7, NK = 3 };
  def_random(&d, N, dist, NK);
  d.seed = 42;
  double v[N * NK];
  char err[256];
  assert_int_equal(ht_sweep_points(&d, v, err, sizeof err), HT_OK);
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, 42);
  for (int p = 0; p < N; ++p) {
    const double u0 = gsl_rng_uniform_pos(r), u1 = gsl_rng_uniform_pos(r), u2 = gsl_rng_uniform_pos(r);
    assert_true(v[p * NK + 0] == 10000.0 + gsl_cdf_gaussian_Pinv(u0, 500.0));
    assert_true(v[p * NK + 1] == (1 - u1) * 0.5 + u1 * 0.8);
    assert_true(v[p * NK + 2] == gsl_cdf_lognormal_Pinv(u2, -3.7, 0.2));
    /* the normal and lognormal values are the u-quantiles (Phi by erfc) */
    const double z0 = (v[p * NK + 0] - 10000.0) / 500.0;
    const double z2 = (log(v[p * NK + 2]) + 3.7) / 0.2;
    assert_true(fabs(0.5 * erfc(-z0 / sqrt(2.0)) - u0) < 1e-12);
    assert_true(fabs(0.5 * erfc(-z2 / sqrt(2.0)) - u2) < 1e-12);
  }
  gsl_rng_free(r);
  /* the first two points pinned as numbers (as the sweep writes them; the
   * same in tests/cli_sweep.sh): the sequence is the documented one on any
   * machine */
  static const char* const pinned[2 * NK] = {"9840.07380370175", "0.7389628952601925",
                                             "0.03440215317959149", "9548.823684287538",
                                             "0.7195981814991683", "0.02884640243773413"};
  for (int i = 0; i < 2 * NK; ++i) {
    char num[64];
    ht_sweep_fmt_double(num, sizeof num, v[i]);
    assert_string_equal(num, pinned[i]);
  }
  /* without lhs the first points do not depend on N */
  ht_sweep_def d5 = d;
  d5.random_n = 5;
  double v5[5 * NK];
  assert_int_equal(ht_sweep_points(&d5, v5, err, sizeof err), HT_OK);
  assert_memory_equal(v5, v, sizeof v5);
  /* another seed, other values */
  d5.seed = 43;
  assert_int_equal(ht_sweep_points(&d5, v5, err, sizeof err), HT_OK);
  assert_true(v5[0] != v[0]);
}

/* lhs: the permutations first (one gsl_ran_shuffle per key), then the
 * uniforms; one point per stratum for every key. */
static void test_lhs(void** state) {
  (void)state;
  ht_sweep_def d;
  const char* dist[] = {"Q_in_W=uniform:8000:12000", "K_P=normal:0.65:0.05"};
  enum { N = 20, NK = 2 };
  def_random(&d, N, dist, NK);
  d.seed = 9;
  d.lhs = 1;
  double v[N * NK];
  char err[256];
  assert_int_equal(ht_sweep_points(&d, v, err, sizeof err), HT_OK);
  int seen[N] = {0};
  for (int p = 0; p < N; ++p) {
    const int s = (int)floor((v[p * NK] - 8000.0) / 4000.0 * N);
    assert_true(s >= 0 && s < N);
    seen[s]++;
  }
  for (int s = 0; s < N; ++s) assert_int_equal(seen[s], 1);
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  gsl_rng_set(r, 9);
  long pi[NK][N];
  for (int k = 0; k < NK; ++k) {
    for (long i = 0; i < N; ++i) pi[k][i] = i;
    gsl_ran_shuffle(r, pi[k], N, sizeof(long));
  }
  for (int p = 0; p < N; ++p) {
    const double u0 = ((double)pi[0][p] + gsl_rng_uniform_pos(r)) / N;
    const double u1 = ((double)pi[1][p] + gsl_rng_uniform_pos(r)) / N;
    assert_true(v[p * NK] == (1 - u0) * 8000.0 + u0 * 12000.0);
    assert_true(v[p * NK + 1] == 0.65 + gsl_cdf_gaussian_Pinv(u1, 0.05));
  }
  gsl_rng_free(r);
}

static void test_grid_and_parsing(void** state) {
  (void)state;
  ht_sweep_def d = HT_SWEEP_DEF_INIT;
  char err[512];
  assert_int_equal(ht_sweep_add_vary(&d, "Q_in_W=8000:12000:3", err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_add_vary(&d, "K_P=0.5:0.8:2", err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_count(&d, err, sizeof err), 6);
  double v[12];
  assert_int_equal(ht_sweep_points(&d, v, err, sizeof err), HT_OK);
  const double want[12] = {8000, 0.5, 8000, 0.8, 10000, 0.5, 10000, 0.8, 12000, 0.5, 12000, 0.8};
  assert_memory_equal(v, want, sizeof want);
  /* refused, one line naming what */
  struct {
    int twice;
    int vary;
    const char* arg;
    const char* want;
  } bad[] = {{0, 1, "Q_inW=1:2:3", "unknown key 'Q_inW' (did you mean Q_in_W"},
             {0, 1, "Q_in_W=-5:2:3", "outside its range"},
             {0, 1, "Q_in_W=1:2", "expected KEY=A:B:N"},
             {0, 1, "Q_in_W=1:2:0.5", "N a count"},
             {1, 1, "Q_in_W=1:2:3", "given twice"},
             {1, 0, "Q_in_W=normal:1:2", "given twice"},
             {0, 0, "K_I=gauss:1:2", "normal:MU:SD"},
             {0, 0, "K_I=normal:1", "two numbers"},
             {0, 0, "K_I=normal:1:0", "expected SD > 0"},
             {0, 0, "K_I=uniform:2:1", "expected A < B"},
             {0, 0, "=1", "expected KEY="}};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
    err[0] = '\0';
    ht_sweep_def t = HT_SWEEP_DEF_INIT;
    ht_sweep_def* dt = bad[i].twice ? &d : &t;
    const int rc = bad[i].vary ? ht_sweep_add_vary(dt, bad[i].arg, err, sizeof err)
                               : ht_sweep_add_dist(dt, bad[i].arg, err, sizeof err);
    assert_int_equal(rc, HT_EINVAL);
    if (!strstr(err, bad[i].want)) fail_msg("'%s': '%s' not in '%s'", bad[i].arg, bad[i].want, err);
    assert_null(strchr(err, '\n'));
  }
  assert_int_equal(d.nk, 2);
  assert_int_equal(ht_sweep_parse_seed(&d, "4294967296", err, sizeof err), HT_EINVAL);
  assert_int_equal(ht_sweep_parse_seed(&d, "-1", err, sizeof err), HT_EINVAL);
  assert_int_equal(ht_sweep_parse_seed(&d, "4294967295", err, sizeof err), HT_OK);
  assert_true(d.seed == 4294967295UL);
  assert_int_equal(ht_sweep_parse_metrics(&d, "ess_K,foo", err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "unknown metric 'foo'"));
  /* grid and random together; random without keys; lhs without random */
  d.random_n = 3;
  assert_int_equal(ht_sweep_count(&d, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "not both"));
  ht_sweep_def e = HT_SWEEP_DEF_INIT;
  e.random_n = 3;
  assert_int_equal(ht_sweep_count(&e, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "needs at least one --dist"));
  e.random_n = 0;
  e.lhs = 1;
  assert_int_equal(ht_sweep_count(&e, err, sizeof err), HT_EINVAL);
  ht_sweep_def big = HT_SWEEP_DEF_INIT;
  assert_int_equal(ht_sweep_add_vary(&big, "Q_in_W=8000:12000:10000", err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_add_vary(&big, "T_amb_K=290:300:1000", err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_count(&big, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "expected at most 1000000"));
}

/*------------------------------------------------------------- runs */

typedef struct seen {
  long order[64];
  int n;
  long recorded;
} seen;

static int on_progress(const ht_sweep_progress* p, void* user) {
  seen* s = user;
  if (s->n < 64) s->order[s->n++] = p->point;
  return 0;
}

static void on_recorded(const ht_sweep_progress* p, void* user) {
  (void)p;
  ((seen*)user)->recorded++;
}

static const double* sweep_values(const void* user, long p) {
  return ht_sweep_values(user, p);
}

/* A sweep of def on base with jobs threads; the rows joined. */
static char* run_sweep(const ht_config* base, const ht_sweep_def* d, int jobs, int share, seen* s,
                       long* models) {
  ht_sweep_options o = HT_SWEEP_OPTIONS_INIT;
  o.def = d;
  o.base = base;
  o.share_model = share;
  o.progress = on_progress;
  o.recorded = on_recorded;
  o.user = s;
  ht_sweep* sw = NULL;
  char err[512];
  assert_int_equal(ht_sweep_create(&o, &sw, err, sizeof err), HT_OK);
  const long n = ht_sweep_npoints(sw);
  assert_int_equal(ht_sweep_run(sw, jobs), n);
  size_t cap = 1 << 16, len = 0;
  char* all = calloc(cap, 1);
  int metric_count[HT_SWEEP_MAX_METRICS];
  for (int j = 0; j < d->nm; ++j) metric_count[j] = ht_sweep_metric_is_count(d->metric[j]);
  const char* names[1 + HT_SWEEP_MAX_KEYS + HT_SWEEP_MAX_METRICS + 2] = {"point"};
  const ht_sweep_rowspec spec = {n, d->nk, d->nm, metric_count, names, sweep_values, sw};
  for (long p = 0; p < n; ++p) {
    const char* row = ht_sweep_row(sw, p);
    assert_non_null(row);
    assert_int_equal(ht_sweep_row_status(sw, p, NULL), HT_SWEEP_OK);
    /* every row is one the journal check takes back, as this point's */
    long q = -1;
    int st = -1;
    const size_t l = strlen(row);
    if (ht_sweep_check_row(&spec, row, l - 1, &q, &st, err, sizeof err) != HT_OK)
      fail_msg("row %ld '%s': %s", p, row, err);
    assert_int_equal(q, p);
    assert_int_equal(st, HT_SWEEP_OK);
    assert_true(len + l < cap);
    memcpy(all + len, row, l + 1);
    len += l;
  }
  if (models) *models = ht_sweep_models(sw);
  ht_sweep_free(&sw);
  return all;
}

static void test_threads_and_order(void** state) {
  (void)state;
  ht_config* base = ht_config_create();
  char err[512];
  assert_int_equal(ht_config_set(base, "duration_s", 2.0, err, sizeof err), HT_OK);
  ht_sweep_def d = HT_SWEEP_DEF_INIT;
  assert_int_equal(ht_sweep_add_dist(&d, "Q_in_W=normal:10000:500", err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_add_dist(&d, "K_P=uniform:0.5:0.8", err, sizeof err), HT_OK);
  d.random_n = 6;
  d.seed = 7;
  assert_int_equal(ht_sweep_parse_metrics(&d, NULL, err, sizeof err), HT_OK);
  seen s1 = {0}, s2 = {0};
  long models = 0;
  char* a = run_sweep(base, &d, 1, 1, &s1, NULL);
  char* b = run_sweep(base, &d, 2, 1, &s2, &models);
  assert_int_equal(models, 6); /* Q_in_W and K_P are model keys: one each */
  assert_string_equal(a, b);
  assert_int_equal(s2.n, 6);
  for (int i = 0; i < 6; ++i) assert_int_equal(s2.order[i], i);
  assert_int_equal(s2.recorded, 6);
  free(a);
  free(b);
  ht_config_free(&base);
}

/* Points that differ only in duration_s: one model per group (create_like)
 * gives the rows a model per point gives. */
static void test_shared_model(void** state) {
  (void)state;
  ht_config* base = ht_config_create();
  char err[512];
  ht_sweep_def d = HT_SWEEP_DEF_INIT;
  assert_int_equal(ht_sweep_add_vary(&d, "duration_s=1:3:3", err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_parse_metrics(&d, "ess_K,pavg_W,t_end_s,steps,rhs_evals,events", err,
                                          sizeof err), HT_OK);
  seen s1 = {0}, s2 = {0};
  long m1 = 0, m0 = 0;
  char* shared = run_sweep(base, &d, 2, 1, &s1, &m1);
  char* own = run_sweep(base, &d, 2, 0, &s2, &m0);
  assert_string_equal(shared, own);
  assert_int_equal(m1, 1);
  assert_int_equal(m0, 3);
  free(shared);
  free(own);
  /* a grid of a model key and duration_s (duration_s first: the groups
   * interleave): one model per Q_in_W */
  ht_sweep_def g = HT_SWEEP_DEF_INIT;
  assert_int_equal(ht_sweep_add_vary(&g, "duration_s=1:2:2", err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_add_vary(&g, "Q_in_W=8000:12000:3", err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_parse_metrics(&g, "ess_K,pavg_W,t_end_s,steps,rhs_evals", err,
                                          sizeof err), HT_OK);
  seen s3 = {0}, s4 = {0};
  shared = run_sweep(base, &g, 2, 1, &s3, &m1);
  own = run_sweep(base, &g, 2, 0, &s4, &m0);
  assert_string_equal(shared, own);
  assert_int_equal(m1, 3);
  assert_int_equal(m0, 6);
  free(shared);
  free(own);
  ht_config_free(&base);
}

static int stop_now(void* user) {
  (void)user;
  return 1;
}

static void test_resume_and_take(void** state) {
  (void)state;
  ht_config* base = ht_config_create();
  char err[1024];
  assert_int_equal(ht_config_set(base, "duration_s", 1.0, err, sizeof err), HT_OK);
  ht_sweep_def d = HT_SWEEP_DEF_INIT;
  assert_int_equal(ht_sweep_add_vary(&d, "Q_in_W=8000:12000:5", err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_parse_metrics(&d, "ess_K,steps", err, sizeof err), HT_OK);
  ht_sweep_options o = HT_SWEEP_OPTIONS_INIT;
  o.def = &d;
  o.base = base;
  ht_sweep* sw = NULL;
  assert_int_equal(ht_sweep_create(&o, &sw, err, sizeof err), HT_OK);
  char r1[HT_SWEEP_ROW_MAX], r3[HT_SWEEP_ROW_MAX];
  assert_int_equal(ht_sweep_run_point(sw, 1, r1), HT_OK);
  assert_int_equal(ht_sweep_run_point(sw, 3, r3), HT_OK);
  char path[] = "/tmp/test_sweep_XXXXXX";
  const int fd = mkstemp(path);
  assert_true(fd >= 0);
  FILE* f = fdopen(fd, "w");
  fprintf(f, "%s%s%s%.10s", ht_sweep_header(sw), r3, r1, r1); /* a last row cut by a kill */
  fclose(f);
  ht_sweep* back = NULL;
  assert_int_equal(ht_sweep_create(&o, &back, err, sizeof err), HT_OK);
  long long keep = 0;
  assert_int_equal(ht_sweep_resume(back, path, &keep, err, sizeof err), HT_OK);
  assert_int_equal(keep, (long long)(strlen(ht_sweep_header(sw)) + strlen(r1) + strlen(r3)));
  assert_string_equal(ht_sweep_row(back, 1), r1);
  assert_string_equal(ht_sweep_row(back, 3), r3);
  long have = 0;
  ht_sweep_counts(back, &have, NULL, NULL);
  assert_int_equal(have, 2);
  /* the points left, in order */
  assert_int_equal(ht_sweep_take(back), 0);
  assert_int_equal(ht_sweep_take(back), 2);
  assert_int_equal(ht_sweep_take(back), 4);
  assert_int_equal(ht_sweep_take(back), -1);
  assert_int_equal(ht_sweep_record(back, 1, r1), HT_EINVAL); /* held already */
  ht_sweep_free(&back);
  /* a row with another value: refused, naming the line and the field */
  f = fopen(path, "w");
  char other[HT_SWEEP_ROW_MAX];
  snprintf(other, sizeof other, "1,8001%s", strchr(r1 + 2, ','));
  fprintf(f, "%s%s", ht_sweep_header(sw), other);
  fclose(f);
  assert_int_equal(ht_sweep_create(&o, &back, err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_resume(back, path, &keep, err, sizeof err), HT_EPARSE);
  if (!strstr(err, "line 2: field 2 (Q_in_W)")) fail_msg("%s", err);
  ht_sweep_free(&back);
  unlink(path);
  /* a stop hook: nothing more is handed out */
  o.stop = stop_now;
  assert_int_equal(ht_sweep_create(&o, &back, err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_take(back), -1);
  assert_int_equal(ht_sweep_run(back, 2), 0);
  ht_sweep_free(&back);
  ht_sweep_free(&sw);
  ht_config_free(&base);
}

/*------------------------------------------------------------- the run path */

/* A sink of the test's own: counts rows, keeps the last time, and fails at
 * row fail_at (0: never). */
typedef struct count_sink {
  long rows, fail_at;
  double last_t;
  int ncol_ok;
} count_sink;
static int cs_begin(void* c, const ht_run_columns* cols, char* err, size_t n) {
  (void)err, (void)n;
  ((count_sink*)c)->ncol_ok = cols->ncol > 14 && !strcmp(cols->names[0], "t_s");
  return HT_OK;
}
static int cs_row(void* c, const double* v, char* err, size_t n) {
  count_sink* k = c;
  if (k->fail_at && ++k->rows == k->fail_at) {
    snprintf(err, n, "the test's sink fails here");
    return HT_EFILE;
  }
  if (!k->fail_at) k->rows++;
  k->last_t = v[0];
  return HT_OK;
}
static const ht_sink_ops k_count_ops = {.begin = cs_begin, .row = cs_row};
typedef struct sinks_ctx {
  count_sink k[4];
  long fail_at;
} sinks_ctx;
static int make_sinks(long p, const ht_config* c, void* user, struct ht_sink** out, int max,
                      char* err, size_t errlen) {
  (void)c, (void)err, (void)errlen;
  sinks_ctx* x = user;
  assert_true(p >= 0 && p < 4 && max >= 1);
  x->k[p].fail_at = x->fail_at;
  out[0] = ht_sink_create(&k_count_ops, &x->k[p], 0, 1);
  return out[0] ? 1 : HT_ENOMEM;
}

static char* slurp(const char* path) {
  FILE* f = fopen(path, "rb");
  assert_non_null(f);
  static char buf[1 << 16];
  const size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  return strdup(buf);
}

/* Each point runs through ht_run_world: a program's sinks see every sample
 * of its run (t = 0 .. duration_s) and leave the rows as they are without
 * them; a sink that fails fails its point with its message, where the run
 * stopped; the journal and the table file hold the header and the rows. */
static void test_run_path_and_files(void** state) {
  (void)state;
  ht_config* base = ht_config_create();
  char err[1024];
  assert_int_equal(ht_config_set(base, "duration_s", 0.5, err, sizeof err), HT_OK);
  ht_sweep_def d = HT_SWEEP_DEF_INIT;
  assert_int_equal(ht_sweep_add_vary(&d, "Q_in_W=8000:12000:2", err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_parse_metrics(&d, "ess_K,t_end_s,steps", err, sizeof err), HT_OK);
  ht_sweep_options o = HT_SWEEP_OPTIONS_INIT;
  o.def = &d;
  o.base = base;
  ht_sweep* plain = NULL;
  assert_int_equal(ht_sweep_create(&o, &plain, err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_run(plain, 1), 2);
  sinks_ctx x = {0};
  o.sinks = make_sinks;
  o.sinks_user = &x;
  ht_sweep* with = NULL;
  assert_int_equal(ht_sweep_create(&o, &with, err, sizeof err), HT_OK);
  char jpath[] = "/tmp/test_sweep_journal_XXXXXX";
  const int fd = mkstemp(jpath);
  assert_true(fd >= 0);
  close(fd);
  unlink(jpath); /* a new journal: the files module creates it */
  char part[64];
  snprintf(part, sizeof part, "%s.part", jpath);
  assert_int_equal(ht_sweep_journal_open(with, part, 0, 0, err, sizeof err), HT_OK);
  assert_int_equal(ht_sweep_run(with, 1), 2);
  assert_int_equal(ht_sweep_journal_close(with, err, sizeof err), HT_OK);
  for (long p = 0; p < 2; ++p) {
    assert_string_equal(ht_sweep_row(plain, p), ht_sweep_row(with, p));
    assert_int_equal(x.k[p].rows, 51); /* 0.5 s at 10 ms, t = 0 included */
    assert_true(x.k[p].ncol_ok);
    assert_true(fabs(x.k[p].last_t - 0.5) < 1e-9);
  }
  /* journal (completion order = point order on one thread) and table */
  char want[2 * HT_SWEEP_ROW_MAX + 512];
  snprintf(want, sizeof want, "%s%s%s", ht_sweep_header(with), ht_sweep_row(with, 0),
           ht_sweep_row(with, 1));
  char* j = slurp(part);
  assert_string_equal(j, want);
  free(j);
  char csv[64];
  snprintf(csv, sizeof csv, "%s.csv", jpath);
  assert_int_equal(ht_sweep_write(with, csv, "--out", err, sizeof err), HT_OK);
  j = slurp(csv);
  assert_string_equal(j, want);
  free(j);
  unlink(part);
  unlink(csv);
  ht_sweep_free(&with);
  /* a sink that fails at its 3rd row: the point failed, with its message */
  memset(&x, 0, sizeof x);
  x.fail_at = 3;
  assert_int_equal(ht_sweep_create(&o, &with, err, sizeof err), HT_OK);
  char row[HT_SWEEP_ROW_MAX];
  assert_int_equal(ht_sweep_run_point(with, 0, row), HT_OK);
  if (!strstr(row, ",0.02,") || !strstr(row, ",failed,the test's sink fails here"))
    fail_msg("%s", row);
  ht_sweep_free(&with);
  ht_sweep_free(&plain);
  ht_config_free(&base);
}

/*------------------------------------------------------------- tune */

static void test_tune(void** state) {
  (void)state;
  char err[512];
  double w[3] = {1, 0, 0.002};
  assert_int_equal(ht_tune_parse_weights("m=2", w, err, sizeof err), HT_OK);
  assert_true(w[0] == 1 && w[1] == 2 && w[2] == 0.002);
  assert_int_equal(ht_tune_parse_weights("e=1,e=2", w, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "e given twice"));
  assert_int_equal(ht_tune_parse_weights("e=1e308", w, err, sizeof err), HT_EINVAL);
  assert_true(w[1] == 2); /* unchanged by a refused list */
  ht_config* c[2] = {ht_config_create(), ht_config_create()};
  const char* keys[HT_TUNE_NP];
  double p[HT_TUNE_NP];
  ht_tune_keys(c[0], keys, p);
  assert_string_equal(keys[0], "K_P");
  assert_string_equal(keys[2], "K_D");
  assert_int_equal(ht_config_set_arg(c[1], "valve=1", err, sizeof err), HT_OK);
  ht_tune_keys(c[1], keys, p);
  assert_string_equal(keys[1], "K_I_poppet");
  const char* names[2] = {"a.yaml", "b.yaml"};
  ht_tune_options o = HT_TUNE_OPTIONS_INIT;
  o.scen = (const ht_config* const*)c;
  o.names = names;
  o.nscen = 2;
  assert_int_equal(ht_tune_check(&o, 1, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "b.yaml: valve differs from a.yaml's"));
  /* J is the mean of w_e e_ss + w_m e_max + w_p P_avg over the runs */
  assert_int_equal(ht_config_set_arg(c[1], "valve=0", err, sizeof err), HT_OK);
  /* short runs that start above T_ref, so that the law acts at once */
  for (int s = 0; s < 2; ++s) {
    assert_int_equal(ht_config_set(c[s], "duration_s", 3.0 + s, err, sizeof err), HT_OK);
    assert_int_equal(ht_config_set(c[s], "T_engine0_K", 325.0, err, sizeof err), HT_OK);
  }
  o.w_e = 1.0, o.w_m = 0.5, o.w_p = 0.002;
  o.jobs = 2;
  double J = 0;
  ht_metrics m[2];
  ht_tune_keys(c[0], keys, p);
  p[0] *= 2;
  assert_int_equal(ht_tune_evaluate(&o, p, &J, m, err, sizeof err), HT_OK);
  const double want = 0.5 * ((m[0].ess_K + 0.5 * m[0].emax_K + 0.002 * m[0].pavg_W) +
                             (m[1].ess_K + 0.5 * m[1].emax_K + 0.002 * m[1].pavg_W));
  assert_true(fabs(J - want) <= 1e-15 * fabs(want));
  assert_true(m[0].pavg_W > 0 && m[1].pavg_W > 0);
  /* the gains reach the runs: the start's gains give another J */
  double J0 = 0;
  assert_int_equal(ht_tune_evaluate(&o, NULL, &J0, m, err, sizeof err), HT_OK);
  assert_true(J0 != J);
  ht_config_free(&c[0]);
  ht_config_free(&c[1]);
}

/* Plants: a spec's items applied in order, the runs scenario-major, every
 * spec checked without a run. */
static void test_tune_plants(void** state) {
  (void)state;
  char err[1024];
  ht_config* c = ht_config_create();
  assert_int_equal(ht_tune_plant_apply(c, "eps=0.5,Q_in_W=9000,eps=0.6", err, sizeof err), HT_OK);
  double v = 0;
  assert_int_equal(ht_config_get(c, "eps", &v), HT_OK);
  assert_true(v == 0.6);
  assert_int_equal(ht_config_get(c, "Q_in_W", &v), HT_OK);
  assert_true(v == 9000);
  const struct {
    const char* spec;
    const char* says;
  } bad[] = {{"eps=abc", "plant 'eps=abc': "},
             {"eps=0.5,bogus=1", "plant 'eps=0.5,bogus=1': bogus=1: unknown key 'bogus'"},
             {"x.yaml.txt", "'x.yaml.txt' is neither KEY=VALUE nor an overlay file"},
             {"eps=0.5,a.yaml", "overlay 'a.yaml' after other items"},
             {"eps=0.5,", "an empty item"},
             {"/nonexistent/p.yaml", "plant '/nonexistent/p.yaml': /nonexistent/p.yaml"},
             {"", "plant '': empty"}};
  for (size_t k = 0; k < sizeof bad / sizeof bad[0]; ++k) {
    err[0] = '\0';
    assert_int_not_equal(ht_tune_plant_apply(c, bad[k].spec, err, sizeof err), HT_OK);
    if (!strstr(err, bad[k].says)) fail_msg("'%s': %s", bad[k].spec, err);
  }
  ht_config* s[2] = {c, ht_config_create()};
  const char* names[2] = {"a.yaml", "b.yaml"};
  const char* plants[3] = {"eps=0.483", "Q_in_W=18000", "v_ram_ms=9.7222"};
  ht_tune_options o = HT_TUNE_OPTIONS_INIT;
  o.scen = (const ht_config* const*)s;
  o.names = names;
  o.nscen = 2;
  o.plants = plants;
  o.nplants = 3;
  assert_int_equal(ht_tune_nruns(&o), 6);
  char name[256];
  ht_tune_run_name(&o, 4, name, sizeof name); /* scenario 1 on plant 1 */
  assert_string_equal(name, "b.yaml, plant Q_in_W=18000");
  assert_int_equal(ht_tune_check(&o, 1, err, sizeof err), HT_OK);
  plants[2] = "K_P=1,valve=1";
  assert_int_equal(ht_tune_check(&o, 1, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "plant 'K_P=1,valve=1': changes the valves on a.yaml"));
  o.nplants = 33; /* 66 runs */
  assert_int_equal(ht_tune_check(&o, 1, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "2 scenarios x 33 plants: expected at most 64 runs"));
  o.nplants = 0;
  assert_int_equal(ht_tune_nruns(&o), 2);
  ht_tune_run_name(&o, 1, name, sizeof name);
  assert_string_equal(name, "b.yaml");
  ht_config_free(&s[0]);
  ht_config_free(&s[1]);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_generator_is_mt19937), cmocka_unit_test(test_documented_draws),
      cmocka_unit_test(test_lhs),                  cmocka_unit_test(test_grid_and_parsing),
      cmocka_unit_test(test_threads_and_order),    cmocka_unit_test(test_shared_model),
      cmocka_unit_test(test_resume_and_take),      cmocka_unit_test(test_tune),
      cmocka_unit_test(test_tune_plants),
      cmocka_unit_test(test_run_path_and_files),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
