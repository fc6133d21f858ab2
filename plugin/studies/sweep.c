/* sweep.c -- many runs of one scenario over points in key space, one row of
 * metrics per point (hydrotherm_studies.h, "sweep").
 *
 * The definition (keys, grid or distributions, seed, metrics) is parsed from
 * the same texts the program takes (--vary KEY=A:B:N, --dist KEY=SPEC), so
 * any front-end gives the same sweep for the same words.  The points are
 * computed once, up front, from GSL's generator and quantile functions in
 * the order the header documents; a point's row then depends on the point
 * alone: its own configuration, its own world (or its own data on a model
 * shared with the points that differ from it only in run data), whatever
 * thread or MPI rank runs it.
 *
 * Shared models.  The points of one group (the same values of every key but
 * the run-data keys, i.e. duration_s) need the same compiled model: the first
 * point of a group to run builds it (from its own configuration) and every
 * point of the group runs on ht_world_create_like of it.  A group's model is
 * freed when all its points have rows; at most HT_SWEEP_LIVE_MODELS are kept
 * at once (past that a point builds its own, as without share_model).
 *
 * State.  The rows are kept in memory (row[p], NULL while missing); todo
 * lists the missing points in order and cursor is the next one handed out
 * (ht_sweep_take).  Rows are recorded under mu: the recorded callback in
 * completion order (the journal), the progress callback in point order.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_studies.h"
#include "hydrotherm/hydrotherm_control.h" /* ht_scenario_build */
#include "hydrotherm/hydrotherm_files.h"
#include "hydrotherm/hydrotherm_run.h" /* ht_run_world, the sinks */

#include <errno.h>
#include <gsl/gsl_cdf.h>
#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <unistd.h> /* truncate */

#include "ht_base.h"

/*------------------------------------------------------------- the metrics */

enum { M_DOUBLE, M_LONG };
typedef struct metric_def {
  const char* name;
  int kind;
  size_t off; /* in point_out */
  const char* doc;
} metric_def;

/* What one point gave. */
typedef struct point_out {
  ht_metrics m;
  ht_stats s;
  double t_end_s;
} point_out;

#define MD(f) offsetof(point_out, m.f)
#define SD(f) offsetof(point_out, s.f)
static const metric_def k_metrics[] = {
    {"ess_K", M_DOUBLE, MD(ess_K), "max |T_engine - T_ref| over the last quarter [K]"},
    {"emax_K", M_DOUBLE, MD(emax_K), "max error after first reaching T_ref [K]"},
    {"pavg_W", M_DOUBLE, MD(pavg_W), "average hydraulic power [W]"},
    {"t_reach_s", M_DOUBLE, MD(t_reach_s), "when T_engine first reached T_ref (-1: never) [s]"},
    {"E_in_J", M_DOUBLE, MD(E_in_J), "heat input [J]"},
    {"E_air_J", M_DOUBLE, MD(E_air_J), "heat to air [J]"},
    {"E_out_J", M_DOUBLE, MD(E_out_J), "Q_out [J]"},
    {"E_stored_J", M_DOUBLE, MD(E_stored_J), "change of stored heat [J]"},
    {"t_end_s", M_DOUBLE, offsetof(point_out, t_end_s), "simulated time reached [s]"},
    {"steps", M_LONG, SD(steps), "integrator steps"},
    {"rhs_evals", M_LONG, SD(rhs_evals), "right-hand-side evaluations"},
    {"jac_evals", M_LONG, SD(jac_evals), "Jacobian evaluations"},
    {"err_test_fails", M_LONG, SD(err_test_fails), "local error test failures"},
    {"nonlin_fails", M_LONG, SD(nonlin_fails), "nonlinear solver failures"},
    {"events", M_LONG, SD(events), "controller events"},
    {"reinits", M_LONG, SD(reinits), "integrator restarts"},
};
#define NMETRICS ((int)(sizeof k_metrics / sizeof k_metrics[0]))

int ht_sweep_metric_count(void) { return NMETRICS; }
const char* ht_sweep_metric_name(int i) { return i >= 0 && i < NMETRICS ? k_metrics[i].name : NULL; }
const char* ht_sweep_metric_doc(int i) { return i >= 0 && i < NMETRICS ? k_metrics[i].doc : NULL; }
int ht_sweep_metric_is_count(int i) { return i >= 0 && i < NMETRICS && k_metrics[i].kind == M_LONG; }

/*------------------------------------------------------------- parsing */

static const ht_key_info* find_key(const char* opt, const char* name, char* err, size_t errlen) {
  const ht_key_info* k = ht_key_find(name);
  if (k) return k;
  const char* sug[3];
  const int ns = ht_key_suggest(name, sug, 3);
  if (ns > 0)
    ht_format_error(err, errlen, "%s: unknown key '%s' (did you mean %s%s%s%s%s?)", opt, name,
                    sug[0], ns > 1 ? ", " : "", ns > 1 ? sug[1] : "", ns > 2 ? ", " : "",
                    ns > 2 ? sug[2] : "");
  else
    ht_format_error(err, errlen, "%s: unknown key '%s' (see 'hydrotherm params')", opt, name);
  return NULL;
}

/* Up to max numbers separated by ':'; how many, or -1. */
static int split_numbers(const char* s, double* v, int max) {
  int n = 0;
  while (n < max) {
    char* end = NULL;
    errno = 0;
    v[n] = strtod(s, &end);
    if (end == s || errno == ERANGE || !isfinite(v[n])) return -1;
    ++n;
    if (*end == '\0') return n;
    if (*end != ':') return -1;
    s = end + 1;
  }
  return -1;
}

/* "KEY=rest": the key's entry (the next free one of d, not yet counted) and
 * rest, or NULL with err. */
static ht_sweep_key* start_key(ht_sweep_def* d, const char* opt, const char* arg,
                               const ht_key_info** info, const char** rest, char* err,
                               size_t errlen) {
  if (d->nk >= HT_SWEEP_MAX_KEYS) {
    ht_format_error(err, errlen, "%s: at most %d keys", opt, HT_SWEEP_MAX_KEYS);
    return NULL;
  }
  char name[128];
  const char* eq = strchr(arg, '=');
  if (!eq || eq == arg || (size_t)(eq - arg) >= sizeof name) {
    ht_format_error(err, errlen, "%s '%s': expected KEY=...", opt, arg);
    return NULL;
  }
  memcpy(name, arg, (size_t)(eq - arg));
  name[eq - arg] = '\0';
  *info = find_key(opt, name, err, errlen);
  if (!*info) return NULL;
  for (int k = 0; k < d->nk; ++k)
    if (!strcmp(d->key[k].name, (*info)->name)) {
      ht_format_error(err, errlen, "%s: key '%s' given twice", opt, name);
      return NULL;
    }
  *rest = eq + 1;
  ht_sweep_key* k = &d->key[d->nk];
  memset(k, 0, sizeof *k);
  k->name = (*info)->name;
  return k;
}

int ht_sweep_add_vary(ht_sweep_def* d, const char* arg, char* err, size_t errlen) {
  const ht_key_info* info = NULL;
  const char* rest = NULL;
  ht_sweep_key* k = start_key(d, "--vary", arg, &info, &rest, err, errlen);
  if (!k) return HT_EINVAL;
  double v[3];
  if (split_numbers(rest, v, 3) != 3 || v[2] != floor(v[2]) || v[2] < 1 || v[2] > 1e6) {
    ht_format_error(err, errlen,
                    "--vary '%s': expected KEY=A:B:N (numbers, N a count from 1 to 1000000)", arg);
    return HT_EINVAL;
  }
  for (int j = 0; j < 2; ++j)
    if (!(v[j] >= info->min && v[j] <= info->max)) {
      ht_format_error(err, errlen, "--vary '%s': %s = %g is outside its range [%g, %g] %s", arg,
                      info->name, v[j], info->min, info->max, info->unit);
      return HT_EINVAL;
    }
  k->kind = HT_SWEEP_GRID;
  k->a = v[0];
  k->b = v[1];
  k->n = (long)v[2];
  d->nk++;
  return HT_OK;
}

int ht_sweep_add_dist(ht_sweep_def* d, const char* arg, char* err, size_t errlen) {
  const ht_key_info* info = NULL;
  const char* rest = NULL;
  ht_sweep_key* k = start_key(d, "--dist", arg, &info, &rest, err, errlen);
  if (!k) return HT_EINVAL;
  const char* colon = strchr(rest, ':');
  const size_t kl = colon ? (size_t)(colon - rest) : strlen(rest);
  if (kl == 6 && !strncmp(rest, "normal", 6))
    k->kind = HT_SWEEP_NORMAL;
  else if (kl == 7 && !strncmp(rest, "uniform", 7))
    k->kind = HT_SWEEP_UNIFORM;
  else if (kl == 9 && !strncmp(rest, "lognormal", 9))
    k->kind = HT_SWEEP_LOGNORMAL;
  else {
    ht_format_error(err, errlen,
                    "--dist '%s': expected KEY=normal:MU:SD, KEY=uniform:A:B or KEY=lognormal:MU:SD",
                    arg);
    return HT_EINVAL;
  }
  double v[2];
  if (!colon || split_numbers(colon + 1, v, 2) != 2) {
    ht_format_error(err, errlen,
                    "--dist '%s': expected two numbers after the distribution, e.g. %s=%s:1:0.1",
                    arg, info->name, k->kind == HT_SWEEP_UNIFORM ? "uniform" : "normal");
    return HT_EINVAL;
  }
  if (k->kind == HT_SWEEP_UNIFORM ? !(v[1] > v[0]) : !(v[1] > 0)) {
    ht_format_error(err, errlen, "--dist '%s': %s", arg,
                    k->kind == HT_SWEEP_UNIFORM ? "expected A < B" : "expected SD > 0");
    return HT_EINVAL;
  }
  k->a = v[0];
  k->b = v[1];
  d->nk++;
  return HT_OK;
}

int ht_sweep_parse_seed(ht_sweep_def* d, const char* text, char* err, size_t errlen) {
  char* end = NULL;
  errno = 0;
  const unsigned long long v = strtoull(text, &end, 10);
  if (end == text || *end || errno == ERANGE || text[0] == '-' || v > HT_SWEEP_SEED_MAX) {
    ht_format_error(err, errlen, "sweep: --seed: expected an integer from 0 to %lu, got '%s'",
                    HT_SWEEP_SEED_MAX, text);
    return HT_EINVAL;
  }
  d->seed = (unsigned long)v;
  return HT_OK;
}

int ht_sweep_parse_metrics(ht_sweep_def* d, const char* list, char* err, size_t errlen) {
  if (!list) list = HT_SWEEP_DEFAULT_METRICS;
  d->nm = 0;
  const char* p = list;
  while (*p) {
    const char* c = strchr(p, ',');
    const size_t n = c ? (size_t)(c - p) : strlen(p);
    int found = -1;
    for (int i = 0; i < NMETRICS && found < 0; ++i)
      if (strlen(k_metrics[i].name) == n && !strncmp(k_metrics[i].name, p, n)) found = i;
    if (found < 0 || d->nm >= HT_SWEEP_MAX_METRICS) {
      char names[1024];
      size_t len = 0;
      names[0] = '\0';
      for (int i = 0; i < NMETRICS && len + 40 < sizeof names; ++i)
        len += (size_t)snprintf(names + len, sizeof names - len, "%s%s", k_metrics[i].name,
                                i + 1 < NMETRICS ? "," : "");
      ht_format_error(err, errlen, "--metrics '%s': unknown metric '%.*s': expected names from %s",
                      list, (int)n, p, names);
      return HT_EINVAL;
    }
    d->metric[d->nm++] = found;
    if (!c) break;
    p = c + 1;
  }
  if (d->nm == 0) {
    ht_format_error(err, errlen, "--metrics: no metric");
    return HT_EINVAL;
  }
  return HT_OK;
}

long ht_sweep_count(const ht_sweep_def* d, char* err, size_t errlen) {
  int ngrid = 0, ndist = 0;
  for (int k = 0; k < d->nk; ++k) {
    if (d->key[k].kind == HT_SWEEP_GRID) ++ngrid;
    else ++ndist;
  }
  if (ngrid && (ndist || d->random_n)) {
    ht_format_error(err, errlen,
                    "sweep: give --vary (a grid) or --monte-carlo with --dist, not both");
    return HT_EINVAL;
  }
  if (!ngrid && !d->random_n) {
    ht_format_error(err, errlen,
                    "sweep: no points: give --vary KEY=A:B:N or --monte-carlo N with --dist KEY=...");
    return HT_EINVAL;
  }
  if (d->random_n && !ndist) {
    ht_format_error(err, errlen, "sweep: --monte-carlo %ld needs at least one --dist KEY=...",
                    d->random_n);
    return HT_EINVAL;
  }
  if (ndist && !d->random_n) {
    ht_format_error(err, errlen, "sweep: --dist needs --monte-carlo N");
    return HT_EINVAL;
  }
  if (d->lhs && !d->random_n) {
    ht_format_error(err, errlen, "sweep: --lhs goes with --monte-carlo N");
    return HT_EINVAL;
  }
  if (d->random_n) {
    if (d->random_n < 1 || d->random_n > HT_SWEEP_MAX_POINTS) {
      ht_format_error(err, errlen, "--monte-carlo %ld: expected 1 to %ld points", d->random_n,
                      HT_SWEEP_MAX_POINTS);
      return HT_EINVAL;
    }
    return d->random_n;
  }
  long n = 1;
  double total = 1;
  for (int k = 0; k < d->nk; ++k) total *= (double)d->key[k].n;
  for (int k = 0; k < d->nk; ++k) {
    if (n > HT_SWEEP_MAX_POINTS / d->key[k].n) {
      ht_format_error(err, errlen,
                      "--vary: the grid has %.0f points: expected at most %ld (the rows are kept in "
                      "memory; split the sweep)",
                      total, HT_SWEEP_MAX_POINTS);
      return HT_EINVAL;
    }
    n *= d->key[k].n;
  }
  return n;
}

/*------------------------------------------------------------- the points */

int ht_sweep_points(const ht_sweep_def* d, double* val, char* err, size_t errlen) {
  const long np = ht_sweep_count(d, err, errlen);
  if (np < 0) return (int)np;
  const size_t nk = (size_t)d->nk;
  if (!d->random_n) {
    for (long p = 0; p < np; ++p) {
      long rest = p;
      for (int k = d->nk - 1; k >= 0; --k) {
        const ht_sweep_key* key = &d->key[k];
        const long i = rest % key->n;
        rest /= key->n;
        double v = key->a;
        if (key->n > 1)
          v = i == key->n - 1 ? key->b
                              : ht_round_decimal(key->a + (key->b - key->a) * (double)i /
                                                              (double)(key->n - 1));
        val[(size_t)p * nk + (size_t)k] = v;
      }
    }
    return HT_OK;
  }
  gsl_rng* r = gsl_rng_alloc(gsl_rng_mt19937);
  long* perm = d->lhs ? malloc(sizeof(long) * (size_t)np * nk) : NULL;
  if (!r || (d->lhs && !perm)) {
    gsl_rng_free(r);
    free(perm);
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  gsl_rng_set(r, d->seed);
  if (perm)
    for (size_t k = 0; k < nk; ++k) {
      long* pk = perm + k * (size_t)np;
      for (long i = 0; i < np; ++i) pk[i] = i;
      gsl_ran_shuffle(r, pk, (size_t)np, sizeof(long));
    }
  for (long p = 0; p < np; ++p)
    for (size_t k = 0; k < nk; ++k) {
      const ht_sweep_key* key = &d->key[k];
      double u = gsl_rng_uniform_pos(r);
      if (perm) u = ((double)perm[k * (size_t)np + (size_t)p] + u) / (double)np;
      double v;
      switch (key->kind) {
        case HT_SWEEP_UNIFORM: v = gsl_cdf_flat_Pinv(u, key->a, key->b); break;
        case HT_SWEEP_LOGNORMAL: v = gsl_cdf_lognormal_Pinv(u, key->a, key->b); break;
        default: v = key->a + gsl_cdf_gaussian_Pinv(u, key->b); break;
      }
      val[(size_t)p * nk + k] = v;
    }
  free(perm);
  gsl_rng_free(r);
  return HT_OK;
}

/*------------------------------------------------------------- the sweep */

#define HT_SWEEP_LIVE_MODELS 64

/* The model of a group of points. */
typedef struct model_slot {
  ht_world* w; /* built and initialized (NULL: not yet, failed, or freed) */
  char* err;   /* failed: its message */
  int rc;
  int state;   /* 0 none, 1 being built, 2 built (or failed), 3 not kept */
  long left;   /* points of the group without a row */
} model_slot;

struct ht_sweep {
  ht_sweep_options o;
  ht_sweep_def def;
  long npoints;
  double* val; /* npoints x nk */
  char header[HT_SWEEP_ROW_MAX];
  int share; /* points of a group share its model */
  pthread_mutex_t mu;
  char** row;
  long* todo;
  long ntodo, cursor, emitted;
  long have, run_now, failed;
  long models; /* compiled (build) */
  int stopped;
  /* the groups' models (share), under mu; model_cv: one was built */
  pthread_cond_t model_cv;
  model_slot* slot;
  long nslots, live;
  /* the journal (ht_sweep_journal_open), appended to under mu */
  FILE* journal;
  char journal_path[4096];
  int journal_bad;
};

/* Appends s to buf (length *len, capacity HT_SWEEP_ROW_MAX). */
static void cat(char* buf, size_t* len, const char* s) {
  const size_t n = strlen(s);
  if (*len + n + 1 >= HT_SWEEP_ROW_MAX) return;
  memcpy(buf + *len, s, n + 1);
  *len += n;
}

/* The keys that are run data, not model: what ht_world_run is given. */
static int data_key(const char* name) { return !strcmp(name, "duration_s"); }

/* Point p's group: the mixed-radix index of its model keys' grid indices. */
static long group_of(const ht_sweep* s, long p) {
  if (s->def.random_n) return 0;
  long idx[HT_SWEEP_MAX_KEYS];
  long rest = p;
  for (int k = s->def.nk - 1; k >= 0; --k) {
    idx[k] = rest % s->def.key[k].n;
    rest /= s->def.key[k].n;
  }
  long g = 0;
  for (int k = 0; k < s->def.nk; ++k)
    if (!data_key(s->def.key[k].name)) g = g * s->def.key[k].n + idx[k];
  return g;
}

/* Point p has its row: its group needs the model one point less; under mu. */
static void group_done(ht_sweep* s, long p) {
  if (!s->share) return;
  model_slot* m = &s->slot[group_of(s, p)];
  if (--m->left <= 0 && m->state == 2 && m->w) {
    ht_world_free(&m->w);
    s->live--;
  }
}

int ht_sweep_create(const ht_sweep_options* o, ht_sweep** out, char* err, size_t errlen) {
  *out = NULL;
  if (!o || !o->def || !o->base) {
    ht_format_error(err, errlen, "ht_sweep_create: no definition or no scenario");
    return HT_EINVAL;
  }
  if (o->def->nm < 1) {
    ht_format_error(err, errlen, "--metrics: no metric");
    return HT_EINVAL;
  }
  const long np = ht_sweep_count(o->def, err, errlen);
  if (np < 0) return (int)np;
  ht_sweep* s = calloc(1, sizeof *s);
  if (!s) {
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  s->o = *o;
  s->def = *o->def;
  s->o.def = &s->def;
  s->npoints = np;
  pthread_mutex_init(&s->mu, NULL);
  pthread_cond_init(&s->model_cv, NULL);
  const size_t nk = (size_t)s->def.nk;
  s->val = malloc(sizeof(double) * (size_t)np * (nk ? nk : 1));
  s->row = calloc((size_t)np, sizeof(char*));
  s->todo = malloc(sizeof(long) * (size_t)np);
  if (!s->val || !s->row || !s->todo) {
    ht_sweep_free(&s);
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  const int rc = ht_sweep_points(&s->def, s->val, err, errlen);
  if (rc != HT_OK) {
    ht_sweep_free(&s);
    return rc;
  }
  size_t len = 0;
  cat(s->header, &len, "point");
  for (int k = 0; k < s->def.nk; ++k) {
    cat(s->header, &len, ",");
    cat(s->header, &len, s->def.key[k].name);
  }
  for (int j = 0; j < s->def.nm; ++j) {
    cat(s->header, &len, ",");
    cat(s->header, &len, k_metrics[s->def.metric[j]].name);
  }
  cat(s->header, &len, ",status,message\n");
  /* groups: the grid's model keys' values (random points: only when every
   * key is run data, one group) */
  int ndata = 0;
  long groups = 1;
  for (int k = 0; k < s->def.nk; ++k) {
    if (data_key(s->def.key[k].name)) ++ndata;
    else if (!s->def.random_n) groups *= s->def.key[k].n;
  }
  s->share = o->share_model && ndata > 0 && (!s->def.random_n || ndata == s->def.nk);
  if (s->share) {
    s->nslots = groups;
    s->slot = calloc((size_t)groups, sizeof *s->slot);
    if (!s->slot) {
      ht_sweep_free(&s);
      ht_format_error(err, errlen, "out of memory");
      return HT_ENOMEM;
    }
    for (long p = 0; p < np; ++p) s->slot[group_of(s, p)].left++;
  }
  s->ntodo = np;
  for (long p = 0; p < np; ++p) s->todo[p] = p;
  *out = s;
  return HT_OK;
}

void ht_sweep_free(ht_sweep** sp) {
  ht_sweep* s = sp ? *sp : NULL;
  if (!s) return;
  if (s->row)
    for (long p = 0; p < s->npoints; ++p) free(s->row[p]);
  free(s->row);
  free(s->todo);
  free(s->val);
  for (long i = 0; s->slot && i < s->nslots; ++i) {
    ht_world_free(&s->slot[i].w);
    free(s->slot[i].err);
  }
  free(s->slot);
  if (s->journal) fclose(s->journal);
  pthread_mutex_destroy(&s->mu);
  pthread_cond_destroy(&s->model_cv);
  free(s);
  *sp = NULL;
}

long ht_sweep_npoints(const ht_sweep* s) { return s->npoints; }
const ht_sweep_def* ht_sweep_definition(const ht_sweep* s) { return &s->def; }
const double* ht_sweep_values(const ht_sweep* s, long p) {
  return p >= 0 && p < s->npoints ? s->val + (size_t)p * (size_t)s->def.nk : NULL;
}
const char* ht_sweep_header(const ht_sweep* s) { return s->header; }
const char* ht_sweep_row(const ht_sweep* s, long p) {
  return p >= 0 && p < s->npoints ? s->row[p] : NULL;
}
void ht_sweep_counts(const ht_sweep* s, long* have, long* run_now, long* failed) {
  ht_sweep* m = (ht_sweep*)s; /* the lock only */
  pthread_mutex_lock(&m->mu);
  if (have) *have = s->have;
  if (run_now) *run_now = s->run_now;
  if (failed) *failed = s->failed;
  pthread_mutex_unlock(&m->mu);
}

/* The status field of a row. */
static int row_status(const ht_sweep* s, const char* line) {
  const char* p = line;
  for (int f = 0; f < 1 + s->def.nk + s->def.nm && p; ++f) {
    p = strchr(p, ',');
    if (p) ++p;
  }
  if (!p || !strncmp(p, "ok,", 3)) return HT_SWEEP_OK;
  return !strncmp(p, "bad_value,", 10) ? HT_SWEEP_BAD_VALUE : HT_SWEEP_FAILED;
}

int ht_sweep_row_status(const ht_sweep* s, long p, const char** message) {
  const char* line = ht_sweep_row(s, p);
  if (message) *message = "";
  if (!line) return -1;
  const char* f = line;
  for (int i = 0; i < 1 + s->def.nk + s->def.nm && f; ++i) {
    f = strchr(f, ',');
    if (f) ++f;
  }
  if (f && message) {
    const char* c = strchr(f, ',');
    *message = c ? c + 1 : "";
  }
  return row_status(s, line);
}

/* The missing points, in order, after a resume. */
static void list_todo(ht_sweep* s) {
  s->ntodo = 0;
  for (long p = 0; p < s->npoints; ++p)
    if (!s->row[p]) s->todo[s->ntodo++] = p;
  s->cursor = 0;
}

static const double* spec_values(const void* user, long p) {
  const ht_sweep* s = user;
  return s->val + (size_t)p * (size_t)s->def.nk;
}

int ht_sweep_resume(ht_sweep* s, const char* path, long long* keep, char* err, size_t errlen) {
  char e[1024];
  *keep = 0;
  FILE* f = ht_input_open(path, "a sweep journal", HT_INPUT_MAX_CSV, e, sizeof e);
  if (!f) {
    ht_format_error(err, errlen, "--resume: %s", e);
    return HT_EFILE;
  }
  int metric_count[HT_SWEEP_MAX_METRICS];
  const char* names[1 + HT_SWEEP_MAX_KEYS + HT_SWEEP_MAX_METRICS + 2];
  int c = 0;
  names[c++] = "point";
  for (int k = 0; k < s->def.nk; ++k) names[c++] = s->def.key[k].name;
  for (int j = 0; j < s->def.nm; ++j) {
    names[c++] = k_metrics[s->def.metric[j]].name;
    metric_count[j] = k_metrics[s->def.metric[j]].kind == M_LONG;
  }
  names[c++] = "status";
  names[c++] = "message";
  const ht_sweep_rowspec spec = {s->npoints, s->def.nk, s->def.nm, metric_count, names,
                                 spec_values, s};
  char* line = NULL;
  size_t cap = 0;
  long lineno = 0;
  int rc = HT_OK;
  ssize_t n;
  pthread_mutex_lock(&s->mu);
  while ((n = ht_input_getline(f, path, &line, &cap, &lineno, e, sizeof e)) > 0) {
    if (line[n - 1] != '\n') break; /* a row cut by a kill */
    if (lineno == 1) {
      if (strcmp(line, s->header) != 0) {
        line[n - 1] = '\0';
        char shown[256];
        ht_printable(shown, sizeof shown, line);
        ht_format_error(err, errlen,
                        "--resume: '%s' line 1 has the columns '%s': expected '%.*s' (another "
                        "sweep's file: remove it or give another --out)",
                        path, shown, (int)strlen(s->header) - 1, s->header);
        rc = HT_EPARSE;
        break;
      }
      *keep += n;
      continue;
    }
    long p = -1;
    int st = HT_SWEEP_OK;
    if (ht_sweep_check_row(&spec, line, (size_t)n - 1, &p, &st, e, sizeof e) != HT_OK) {
      ht_format_error(err, errlen,
                      "--resume: '%s' line %ld: %s (not a row this sweep wrote: remove the file or "
                      "give another --out)",
                      path, lineno, e);
      rc = HT_EPARSE;
      break;
    }
    if (s->row[p]) { /* the same row twice is harmless; two rows of a point are not */
      if (!strcmp(s->row[p], line)) {
        *keep += n;
        continue;
      }
      ht_format_error(err, errlen,
                      "--resume: '%s' line %ld: point %ld again with another row (not a file this "
                      "sweep wrote: remove it or give another --out)",
                      path, lineno, p);
      rc = HT_EPARSE;
      break;
    }
    s->row[p] = strdup(line);
    if (!s->row[p]) {
      ht_format_error(err, errlen, "out of memory");
      rc = HT_ENOMEM;
      break;
    }
    *keep += n;
    s->have++;
    if (st != HT_SWEEP_OK) s->failed++;
    group_done(s, p);
  }
  if (n < 0 && rc == HT_OK) {
    ht_format_error(err, errlen, "--resume: %s", e);
    rc = HT_EFILE;
  }
  list_todo(s);
  pthread_mutex_unlock(&s->mu);
  free(line);
  fclose(f);
  return rc;
}

long ht_sweep_take(ht_sweep* s) {
  pthread_mutex_lock(&s->mu);
  long p = -1;
  if (!s->stopped && s->o.stop && s->o.stop(s->o.user)) s->stopped = 1;
  if (!s->stopped && s->cursor < s->ntodo) p = s->todo[s->cursor++];
  pthread_mutex_unlock(&s->mu);
  return p;
}

int ht_sweep_record(ht_sweep* s, long p, const char* line) {
  char* copy = strdup(line);
  if (!copy) return HT_ENOMEM;
  pthread_mutex_lock(&s->mu);
  if (p < 0 || p >= s->npoints || s->row[p]) {
    pthread_mutex_unlock(&s->mu);
    free(copy);
    return HT_EINVAL;
  }
  s->row[p] = copy;
  s->have++;
  s->run_now++;
  const int st = row_status(s, line);
  if (st != HT_SWEEP_OK) s->failed++;
  group_done(s, p);
  if (s->journal && !s->journal_bad &&
      (fputs(copy, s->journal) == EOF || fflush(s->journal) != 0))
    s->journal_bad = 1;
  ht_sweep_progress pr = {p, copy, st, s->have, s->npoints, s->run_now, s->ntodo, s->failed};
  if (s->o.recorded) s->o.recorded(&pr, s->o.user);
  while (s->emitted < s->npoints && s->row[s->emitted]) {
    const long q = s->emitted++;
    if (!s->o.progress) continue;
    pr.point = q;
    pr.row = s->row[q];
    pr.status = row_status(s, s->row[q]);
    if (s->o.progress(&pr, s->o.user)) s->stopped = 1;
  }
  pthread_mutex_unlock(&s->mu);
  return HT_OK;
}

/*------------------------------------------------------------- the journal */

int ht_sweep_journal_open(ht_sweep* s, const char* path, int resumed, long long keep, char* err,
                          size_t errlen) {
  const char* header = s->header;
  if (s->journal) {
    ht_format_error(err, errlen, "'%s': the sweep has a journal already", path);
    return HT_ESTATE;
  }
  if (!resumed) {
    ht_outfile jf;
    int rc = ht_outfile_open(&jf, path, "the journal", "part", HT_OUT_STREAM, err, errlen);
    if (rc != HT_OK) return rc;
    ht_outfile_printf(&jf, "%s", header);
    for (long p = 0; p < s->npoints; ++p)
      if (s->row[p]) ht_outfile_printf(&jf, "%s", s->row[p]);
    if ((rc = ht_outfile_commit(&jf, err, errlen)) != HT_OK) return rc;
  } else if (truncate(path, (off_t)keep) != 0) {
    ht_format_error(err, errlen, "cannot cut '%s' back to its complete rows: %s", path,
                    strerror(errno));
    return HT_EFILE;
  }
  FILE* f = fopen(path, "a");
  if (!f) {
    ht_format_error(err, errlen, "cannot append to '%s': %s", path, strerror(errno));
    return HT_EFILE;
  }
  if (resumed && keep == 0 && (fputs(header, f) == EOF || fflush(f))) {
    ht_format_error(err, errlen, "writing '%s' failed: %s", path, strerror(errno));
    fclose(f);
    return HT_EFILE;
  }
  pthread_mutex_lock(&s->mu);
  s->journal = f;
  s->journal_bad = 0;
  snprintf(s->journal_path, sizeof s->journal_path, "%s", path);
  pthread_mutex_unlock(&s->mu);
  return HT_OK;
}

int ht_sweep_journal_close(ht_sweep* s, char* err, size_t errlen) {
  pthread_mutex_lock(&s->mu);
  FILE* f = s->journal;
  int bad = s->journal_bad;
  s->journal = NULL;
  pthread_mutex_unlock(&s->mu);
  if (!f) return HT_OK;
  if (fclose(f) != 0) bad = 1;
  if (!bad) return HT_OK;
  ht_format_error(err, errlen, "writing '%s' failed: the rows are kept in memory", s->journal_path);
  return HT_EFILE;
}

/*------------------------------------------------------------- one point */

static double config_value(const ht_config* c, const char* key, double def) {
  double v;
  return ht_config_get(c, key, &v) == HT_OK ? v : def;
}

long ht_sweep_models(const ht_sweep* s) {
  ht_sweep* m = (ht_sweep*)s; /* the lock only */
  pthread_mutex_lock(&m->mu);
  const long n = s->models;
  pthread_mutex_unlock(&m->mu);
  return n;
}

static void run_options(const ht_sweep* s, const ht_config* c, ht_run_options* opts) {
  ht_run_options_default(opts);
  opts->integrator = s->o.integrator;
  opts->rtol = config_value(c, "rtol", opts->rtol);
  opts->atol_scale = config_value(c, "atol_scale", opts->atol_scale);
  opts->reinit_du_V = config_value(c, "reinit_du_V", opts->reinit_du_V);
}

/* A new model of configuration c: *w built and initialized, or a code with
 * msg. */
static int build(ht_sweep* s, const ht_config* c, ht_world** w, char* msg, size_t n) {
  pthread_mutex_lock(&s->mu);
  s->models++;
  pthread_mutex_unlock(&s->mu);
  ht_run_options opts;
  run_options(s, c, &opts);
  *w = ht_world_create();
  /* the point's own law (lqi and mpc are designed for each point) */
  const ht_design_options dopt = {.stop = s->o.stop, .user = s->o.user, .design = s->o.design};
  char berr[512] = "";
  int rc = *w ? ht_scenario_build(*w, c, NULL, &dopt, berr, sizeof berr) : HT_ENOMEM;
  if (rc == HT_OK) rc = ht_world_init(*w, &opts);
  if (rc != HT_OK)
    snprintf(msg, n, "%s", *w ? (berr[0] ? berr : ht_world_errmsg(*w)) : "out of memory");
  return rc;
}

/* Point p's world on its group's model (built by the first point of the
 * group from its configuration c); a point past HT_SWEEP_LIVE_MODELS builds
 * its own. */
static int group_world(ht_sweep* s, long p, const ht_config* c, ht_world** w, char* msg,
                       size_t n) {
  pthread_mutex_lock(&s->mu);
  model_slot* m = &s->slot[group_of(s, p)];
  while (m->state == 1) pthread_cond_wait(&s->model_cv, &s->mu);
  if (m->state == 0 && s->live >= HT_SWEEP_LIVE_MODELS) m->state = 3;
  if (m->state == 3) {
    pthread_mutex_unlock(&s->mu);
    return build(s, c, w, msg, n);
  }
  if (m->state == 0) {
    m->state = 1;
    s->live++;
    pthread_mutex_unlock(&s->mu);
    ht_world* model = NULL;
    char e[1024] = "";
    const int rc = build(s, c, &model, e, sizeof e);
    if (rc != HT_OK) ht_world_free(&model);
    pthread_mutex_lock(&s->mu);
    m->w = model;
    m->rc = rc;
    if (rc != HT_OK) {
      m->err = strdup(e);
      s->live--;
    }
    m->state = 2;
    pthread_cond_broadcast(&s->model_cv);
  }
  int rc = m->rc;
  if (rc == HT_OK) {
    *w = m->w ? ht_world_create_like(m->w) : NULL;
    if (!*w) {
      rc = HT_ENOMEM;
      snprintf(msg, n, "out of memory");
    }
  } else {
    snprintf(msg, n, "%s", m->err ? m->err : "out of memory");
  }
  pthread_mutex_unlock(&s->mu);
  return rc;
}

/* CSV field: quoted when it holds a comma, quote or line break. */
static void csv_field(char* out, size_t n, const char* str) {
  if (!strpbrk(str, ",\"\n\r")) {
    snprintf(out, n, "%s", str);
    return;
  }
  size_t j = 0;
  if (j + 1 < n) out[j++] = '"';
  for (; *str && j + 3 < n; ++str) {
    const char ch = (*str == '\n' || *str == '\r') ? ' ' : *str;
    if (ch == '"') out[j++] = '"';
    out[j++] = ch;
  }
  if (j + 1 < n) out[j++] = '"';
  out[j] = '\0';
}

/* The point's sinks: its kept results file and the program's own. */
static int point_sinks(const ht_sweep* s, long p, const ht_config* c, ht_sink** sk, char* err,
                       size_t errlen) {
  int n = 0;
  if (s->o.keep_dir) {
    char path[4096 + 64];
    snprintf(path, sizeof path, "%s/point_%06ld.%s", s->o.keep_dir, p,
             s->o.keep_ext ? s->o.keep_ext : "csv");
    const ht_sink_results_options ro = HT_SINK_RESULTS_OPTIONS_INIT;
    if (!(sk[n] = ht_sink_results(path, &ro))) {
      ht_format_error(err, errlen, "'%s': out of memory", path);
      return HT_ENOMEM;
    }
    ++n;
  }
  if (s->o.sinks) {
    const int k = s->o.sinks(p, c, s->o.sinks_user, sk + n, HT_SWEEP_MAX_SINKS - 1, err, errlen);
    if (k < 0) {
      for (int j = 0; j < n; ++j) ht_sink_free(&sk[j]);
      return k;
    }
    n += k < HT_SWEEP_MAX_SINKS - 1 ? k : HT_SWEEP_MAX_SINKS - 1;
  }
  return n;
}

/* What point p's outputs say about its run: the front-end's meta, the
 * point's values as more --set arguments, the configuration's part. */
static void point_meta(const ht_sweep* s, long p, const ht_config* c, ht_run_meta* m) {
  if (s->o.meta)
    *m = *s->o.meta;
  else
    (void)ht_run_meta_inputs(m, NULL, NULL, NULL, NULL, 0, NULL, 0); /* no files: cannot fail */
  for (int k = 0; k < s->def.nk; ++k) {
    char num[40];
    ht_format_shortest(num, sizeof num, s->val[(size_t)p * (size_t)s->def.nk + (size_t)k]);
    const size_t used = strlen(m->sets);
    const int need = snprintf(m->sets + used, sizeof m->sets - used, "%s%s=%s", used ? " " : "",
                              s->def.key[k].name, num);
    if (need < 0 || (size_t)need >= sizeof m->sets - used) {
      m->sets[used] = '\0'; /* no room: the sets so far */
      break;
    }
    m->nsets++;
  }
  ht_run_options ro;
  if (ht_run_options_of(c, NULL, &ro, NULL, 0) == HT_OK) {
    ro.integrator = s->o.integrator;
    ht_run_meta_config(m, c, &ro);
  }
}

int ht_sweep_run_point(ht_sweep* s, long p, char* line) {
  char err[1024] = "", msg[1200] = "";
  const char* status = "ok";
  point_out o;
  memset(&o, 0, sizeof o);
  int have = 0, interrupted = 0;
  ht_config* c = ht_config_clone(s->o.base);
  ht_world* w = NULL;
  ht_sink* sk[HT_SWEEP_MAX_SINKS] = {0};
  int nsk = 0;
  const int nk = s->def.nk;
  if (!c) {
    status = "failed";
    snprintf(msg, sizeof msg, "out of memory");
    goto row;
  }
  for (int k = 0; k < nk; ++k) {
    const double v = s->val[(size_t)p * (size_t)nk + (size_t)k];
    if (ht_config_set(c, s->def.key[k].name, v, err, sizeof err) != HT_OK) {
      status = "bad_value";
      snprintf(msg, sizeof msg, "%s", err); /* names the key, the value and the range */
      goto row;
    }
  }
  const double duration = config_value(c, "duration_s", 0.0);
  int rc = s->share ? group_world(s, p, c, &w, msg, sizeof msg) : build(s, c, &w, msg, sizeof msg);
  if (rc != HT_OK) {
    status = rc == HT_EINVAL ? "bad_value" : "failed";
    goto row;
  }
  if ((nsk = point_sinks(s, p, c, sk, err, sizeof err)) < 0) {
    status = "failed";
    snprintf(msg, sizeof msg, "%s", err);
    nsk = 0;
    goto row;
  }
  /* the one run path (hydrotherm_run.h), as `hydrotherm run` takes it */
  ht_run_spec spec = HT_RUN_SPEC_INIT;
  spec.name = ht_config_name(c);
  spec.stop = s->o.stop;
  spec.user = s->o.user;
  ht_run_meta meta;
  point_meta(s, p, c, &meta);
  spec.meta = &meta;
  ht_run_result r;
  rc = ht_run_world(w, duration, config_value(c, "period_s", 0.0), &spec, sk, nsk, &r);
  o.t_end_s = r.started ? r.t_end_s : ht_world_time(w);
  if (r.have_metrics) {
    o.m = r.metrics;
    o.s = r.stats;
    have = 1;
  }
  if (rc != HT_OK) {
    status = "failed";
    if (r.failed_sink >= 0 || !r.started) /* a sink's message names its file */
      snprintf(msg, sizeof msg, "%s", r.err);
    else
      snprintf(msg, sizeof msg, "run failed at t = %g s: %s (%s)", o.t_end_s, ht_world_errmsg(w),
               ht_code_name(rc));
  } else if (r.stopped && o.t_end_s < duration) {
    interrupted = 1;
  }

row:
  for (int j = 0; j < nsk; ++j) ht_sink_free(&sk[j]);
  ht_world_free(&w);
  ht_config_free(&c);
  if (interrupted) return HT_ESTATE;
  size_t len = 0;
  char num[64];
  line[0] = '\0';
  snprintf(num, sizeof num, "%ld", p);
  cat(line, &len, num);
  for (int k = 0; k < nk; ++k) {
    ht_sweep_fmt_double(num, sizeof num, s->val[(size_t)p * (size_t)nk + (size_t)k]);
    cat(line, &len, ",");
    cat(line, &len, num);
  }
  const int ok = !strcmp(status, "ok");
  for (int j = 0; j < s->def.nm; ++j) {
    const metric_def* d = &k_metrics[s->def.metric[j]];
    if (d->kind == M_LONG) {
      if (have)
        snprintf(num, sizeof num, "%ld", *(const long*)((const char*)&o + d->off));
      else
        snprintf(num, sizeof num, "nan");
    } else {
      /* a failed run's Table 4.3 metrics mean nothing: nan; t_end_s says where */
      const double v = *(const double*)((const char*)&o + d->off);
      ht_sweep_fmt_double(num, sizeof num,
                          (have && (ok || d->off == offsetof(point_out, t_end_s))) ? v : NAN);
    }
    cat(line, &len, ",");
    cat(line, &len, num);
  }
  char field[1400];
  cat(line, &len, ",");
  cat(line, &len, status);
  cat(line, &len, ",");
  csv_field(field, sizeof field, msg);
  cat(line, &len, field);
  cat(line, &len, "\n");
  return HT_OK;
}

/*------------------------------------------------------------- on threads */

static long pool_next(void* ctx) { return ht_sweep_take(ctx); }

static void pool_work(long p, void* ctx) {
  ht_sweep* s = ctx;
  char line[HT_SWEEP_ROW_MAX];
  if (ht_sweep_run_point(s, p, line) == HT_OK) ht_sweep_record(s, p, line);
}

long ht_sweep_run(ht_sweep* s, int jobs) {
  long before;
  ht_sweep_counts(s, NULL, &before, NULL);
  const ht_pool_ops ops = {.work = pool_work, .next = pool_next};
  if (ht_pool_run(0, jobs, &ops, s) < 0) return HT_ENOMEM;
  long after;
  ht_sweep_counts(s, NULL, &after, NULL);
  return after - before;
}
