/* cli_sweep.c -- `hydrotherm sweep`: many runs of one scenario over a set of
 * points in key space, one row of metrics per point.
 *
 * Points.  --vary KEY=A:B:N gives N equally spaced values from A to B (both
 * included); several --vary make the full-factorial grid, the last --vary
 * varying fastest.  --monte-carlo N draws N points, each --dist KEY=... giving
 * one coordinate: normal:MU:SD, uniform:A:B, lognormal:MU:SD (MU and SD of the
 * log).  --lhs makes it a Latin hypercube: for every key the N points fall one
 * in each of N equiprobable strata.
 *
 * Random numbers (our own, so a sweep is repeatable on any machine and for any
 * --jobs or rank count).  Point p draws from its own xoshiro256** generator,
 * seeded with four outputs of splitmix64 started at S ^ mix(p + 1) (S the
 * --seed, mix the splitmix64 finalizer), so its values depend on (S, p) only.
 * Each key takes one uniform u in (0, 1) from it, in --dist order: 53 bits,
 * u = (r >> 11 + 0.5) 2^-53.  With --lhs, key k's strata are a Fisher-Yates
 * permutation pi_k of 0..N-1 drawn from a generator seeded the same way from
 * S ^ mix(~k), and u = (pi_k(p) + u') / N.  u goes through the inverse
 * distribution function: uniform A + (B - A) u; normal MU + SD z(u), z the
 * standard normal quantile (an Abramowitz-Stegun 26.2.23 start refined by
 * Halley steps on erfc to full double precision); lognormal exp(MU + SD z(u)).
 *
 * Runs.  Each point is the scenario (FILE, then --set in order) with the
 * point's values set last (ht_config_set), built with ht_bench_build and run
 * for duration_s with the rtol, atol_scale and reinit_du_V keys, on its own
 * world: a point's row does not depend on --jobs, on the rank that ran it or
 * on what ran beside it.  A point whose value is refused (outside the key's
 * range: status bad_value) or whose run fails (status failed) gets its row with
 * the message; the sweep goes on.
 *
 * Output.  OUT.part is the journal: the header, then each row as its point
 * finishes (completion order), flushed line by line.  At the end OUT is
 * written in point order (CSV, or MAT with a numeric status column: 0 ok,
 * 1 failed, 2 bad_value, no messages) and the journal removed.  --resume reads
 * the journal (or a finished CSV OUT) and runs only the points missing from
 * it, so a killed sweep loses the points that were running; every row read is
 * checked (cli_sweep_journal.c) and a bad one refused (exit 2, its line and
 * field), a row cut by a kill at the end is dropped and the journal is
 * appended to in place.  Without --resume an existing journal is refused.
 * Every output (OUT, OUT.part, --plot's figure, script and CSV) is checked
 * against the files module's rules after the scenario is read and before any
 * point runs.  Numbers are
 * printed in the shortest form that reads back to the same double.
 *
 * MPI (built with HT_MPI; active when started by mpirun/srun): rank 0 hands
 * out point indices one at a time to whichever rank asks (dynamic balancing),
 * runs points itself on a worker thread between requests, keeps the journal
 * and writes the one output; rows travel as their CSV text.  docs/scaling.md.
 */
#define _XOPEN_SOURCE 700
#include "cli.h"
#include "hydrotherm/hydrotherm_control.h"
#include "cli_sweep_journal.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#ifdef HT_HAVE_MPI
#include <mpi.h>
#endif

#define SW_MAX_KEYS 16
#define SW_MAX_METRICS 24
#define SW_MAX_POINTS 1000000L /* rows are kept in memory: about 200 bytes each */
#define SW_ROW_MAX 4096

/*------------------------------------------------------------------ numbers */

#define fmt_double swj_fmt_double

/*------------------------------------------------------- random numbers */

static uint64_t mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

static uint64_t splitmix64(uint64_t* x) {
  *x += 0x9E3779B97F4A7C15ULL;
  return mix64(*x);
}

typedef struct rng {
  uint64_t s[4];
} rng;

static void rng_seed(rng* r, uint64_t seed, uint64_t stream) {
  uint64_t x = seed ^ mix64(stream);
  for (int i = 0; i < 4; ++i) r->s[i] = splitmix64(&x);
}

static uint64_t rotl(uint64_t x, int k) {
  return (x << k) | (x >> (64 - k));
}

/* xoshiro256** */
static uint64_t rng_next(rng* r) {
  uint64_t* s = r->s;
  const uint64_t out = rotl(s[1] * 5, 7) * 9, t = s[1] << 17;
  s[2] ^= s[0];
  s[3] ^= s[1];
  s[1] ^= s[2];
  s[0] ^= s[3];
  s[2] ^= t;
  s[3] = rotl(s[3], 45);
  return out;
}

/* Uniform in the open interval (0, 1). */
static double rng_u01(rng* r) {
  return ((double)(rng_next(r) >> 11) + 0.5) * 0x1.0p-53;
}

/* Standard normal quantile: z with Phi(z) = u, 0 < u < 1. */
static double norm_quantile(double u) {
  const int upper = u > 0.5;
  const double q = upper ? 1.0 - u : u; /* the lower tail, computed accurately */
  if (q <= 0.0) return upper ? INFINITY : -INFINITY;
  const double t = sqrt(-2.0 * log(q));
  double x = -(t - (2.515517 + 0.802853 * t + 0.010328 * t * t) /
                       (1.0 + 1.432788 * t + 0.189269 * t * t + 0.001308 * t * t * t));
  for (int k = 0; k < 4; ++k) {
    const double phi = exp(-0.5 * x * x) * 0.39894228040143267794;
    if (!(phi > 0)) break;
    const double d = (0.5 * erfc(-x * 0.70710678118654752440) - q) / phi;
    x -= d / (1.0 + 0.5 * x * d);
  }
  return upper ? -x : x;
}

/*------------------------------------------------------------------ the spec */

typedef enum { DIST_NORMAL, DIST_UNIFORM, DIST_LOGNORMAL } dist_kind;

typedef struct sweep_key {
  const char* name;
  double a, b; /* grid A:B, or the distribution's two parameters */
  long n;      /* grid points                                    */
  dist_kind dist;
} sweep_key;

enum { M_DOUBLE, M_LONG };
typedef struct metric_def {
  const char* name;
  int kind;
  size_t off; /* in sweep_out */
  const char* doc;
} metric_def;

/* What one point gave. */
typedef struct sweep_out {
  ht_metrics m;
  ht_stats s;
  double t_end_s;
} sweep_out;

#define MD(f) offsetof(sweep_out, m.f)
#define SD(f) offsetof(sweep_out, s.f)
static const metric_def k_metrics[] = {
    {"ess_K", M_DOUBLE, MD(ess_K), "max |T_engine - T_ref| over the last quarter [K]"},
    {"emax_K", M_DOUBLE, MD(emax_K), "max error after first reaching T_ref [K]"},
    {"pavg_W", M_DOUBLE, MD(pavg_W), "average hydraulic power [W]"},
    {"t_reach_s", M_DOUBLE, MD(t_reach_s), "when T_engine first reached T_ref (-1: never) [s]"},
    {"E_in_J", M_DOUBLE, MD(E_in_J), "heat input [J]"},
    {"E_air_J", M_DOUBLE, MD(E_air_J), "heat to air [J]"},
    {"E_out_J", M_DOUBLE, MD(E_out_J), "Q_out [J]"},
    {"E_stored_J", M_DOUBLE, MD(E_stored_J), "change of stored heat [J]"},
    {"t_end_s", M_DOUBLE, offsetof(sweep_out, t_end_s), "simulated time reached [s]"},
    {"steps", M_LONG, SD(steps), "integrator steps"},
    {"rhs_evals", M_LONG, SD(rhs_evals), "right-hand-side evaluations"},
    {"jac_evals", M_LONG, SD(jac_evals), "Jacobian evaluations"},
    {"err_test_fails", M_LONG, SD(err_test_fails), "local error test failures"},
    {"nonlin_fails", M_LONG, SD(nonlin_fails), "nonlinear solver failures"},
    {"events", M_LONG, SD(events), "controller events"},
    {"reinits", M_LONG, SD(reinits), "integrator restarts"},
};
#define NMETRICS ((int)(sizeof k_metrics / sizeof k_metrics[0]))
#define DEFAULT_METRICS "ess_K,emax_K,pavg_W,t_reach_s,steps,rhs_evals,jac_evals"

typedef struct sweep {
  /* the scenario */
  const char* yaml;
  ht_config* base; /* defaults, FILE, --set (read only once the runs start) */
  ht_integrator integ;
  /* the points */
  sweep_key key[SW_MAX_KEYS];
  int nk;
  int mc; /* 1: Monte Carlo / LHS, 0: grid */
  int lhs;
  uint64_t seed;
  long npoints;
  double* val; /* npoints x nk */
  /* the row */
  int metric[SW_MAX_METRICS];
  int nm;
  char header[SW_ROW_MAX];
  /* output */
  const char* out;
  char part[4096 + 8];
  int mat;
  const char* keep_dir;
  /* state of the runs */
  pthread_mutex_t mu;
  char** row;   /* per point: its CSV line (with '\n'), or NULL */
  long* todo;   /* points to run, in order                     */
  long ntodo, cursor;
  long done_now, failed, failed_total, have;
  FILE* journal;
  int journal_bad;
  int progress;
  int shown;
  long* per_rank; /* MPI: rows recorded per rank (rank 0's local workers: 0) */
  int nranks;
  double serve_s; /* MPI: rank 0's time receiving, recording and answering */
  long served;
  double t0, last;
  int interrupted;
} sweep;

static const char k_sweep_about[] =
    "Runs the scenario (no FILE: thesis Test 1 on the built-in defaults) at every\n"
    "point of a grid, a Monte Carlo sample or a Latin hypercube over any documented\n"
    "keys ('hydrotherm params'), and writes one row per point: point, the varied\n"
    "values, the metrics, status (ok, failed, bad_value) and message.  A failed\n"
    "point is recorded and the sweep goes on.\n";

/* The metrics --metrics may name. */
static void sweep_more(FILE* f) {
  fputs("metrics (--metrics):\n", f);
  for (int i = 0; i < NMETRICS; ++i) fprintf(f, "  %-22s %s\n", k_metrics[i].name, k_metrics[i].doc);
}

static const char k_sweep_epilog[] =
    "MPI: mpirun -n R hydrotherm sweep ... spreads the points over R ranks (rank 0\n"
    "hands them out one at a time and writes the one output, the same as one\n"
    "machine's); see docs/scaling.md.\n"
    "\n"
    "examples:\n"
    "  hydrotherm sweep examples/thesis/test01.yaml --vary Q_in_W=8000:12000:5 --out s.csv\n"
    "  hydrotherm sweep --monte-carlo 100 --dist J_fan_kgm2=lognormal:-9:0.2 --lhs\n"
    "\n"
    "exit status: 0 every point ok; 1 a point failed (its row says why; every other\n"
    "point ran), the sweep was interrupted (rerun with --resume), or the output could\n"
    "not be written; 2 bad input (nothing is run or written).\n";

/*--------------------------------------------------------------- parsing */

static const ht_key_info* find_key(const char* opt, const char* name) {
  const ht_key_info* k = ht_key_find(name);
  if (k) return k;
  const char* sug[3];
  const int ns = ht_key_suggest(name, sug, 3);
  if (ns > 0)
    cli_error("%s: unknown key '%s' (did you mean %s%s%s%s%s?)", opt, name, sug[0],
              ns > 1 ? ", " : "", ns > 1 ? sug[1] : "", ns > 2 ? ", " : "", ns > 2 ? sug[2] : "");
  else
    cli_error("%s: unknown key '%s' (see 'hydrotherm params')", opt, name);
  return NULL;
}

/* Splits "KEY=rest" into sw->key[nk].name (allocated copy kept in the
 * argument: KEY points into arg) and returns rest, or NULL (reported). */
static const char* split_key(const char* opt, const char* arg, char* name, size_t n) {
  const char* eq = strchr(arg, '=');
  if (!eq || eq == arg || (size_t)(eq - arg) >= n) {
    cli_error("%s '%s': expected KEY=...", opt, arg);
    return NULL;
  }
  memcpy(name, arg, (size_t)(eq - arg));
  name[eq - arg] = '\0';
  return eq + 1;
}

/* Up to 3 numbers separated by ':'; returns how many. */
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

static int add_key(sweep* sw, const char* opt, const char* arg, char names[][128]) {
  if (sw->nk >= SW_MAX_KEYS) {
    cli_error("%s: at most %d keys", opt, SW_MAX_KEYS);
    return -1;
  }
  char* name = names[sw->nk];
  const char* rest = split_key(opt, arg, name, 128);
  if (!rest) return -1;
  const ht_key_info* info = find_key(opt, name);
  if (!info) return -1;
  for (int k = 0; k < sw->nk; ++k)
    if (!strcmp(sw->key[k].name, info->name)) {
      cli_error("%s: key '%s' given twice", opt, name);
      return -1;
    }
  sweep_key* k = &sw->key[sw->nk];
  memset(k, 0, sizeof *k);
  k->name = info->name;
  double v[3];
  if (!strcmp(opt, "--vary")) {
    if (split_numbers(rest, v, 3) != 3 || v[2] != floor(v[2]) || v[2] < 1 || v[2] > 1e6) {
      cli_error("--vary '%s': expected KEY=A:B:N (numbers, N a count from 1 to 1000000)", arg);
      return -1;
    }
    for (int j = 0; j < 2; ++j)
      if (!(v[j] >= info->min && v[j] <= info->max)) {
        cli_error("--vary '%s': %s = %g is outside its range [%g, %g] %s", arg, info->name, v[j],
                  info->min, info->max, info->unit);
        return -1;
      }
    k->a = v[0];
    k->b = v[1];
    k->n = (long)v[2];
  } else {
    const char* colon = strchr(rest, ':');
    const size_t kl = colon ? (size_t)(colon - rest) : strlen(rest);
    if (kl == 6 && !strncmp(rest, "normal", 6))
      k->dist = DIST_NORMAL;
    else if (kl == 7 && !strncmp(rest, "uniform", 7))
      k->dist = DIST_UNIFORM;
    else if (kl == 9 && !strncmp(rest, "lognormal", 9))
      k->dist = DIST_LOGNORMAL;
    else {
      cli_error("--dist '%s': expected KEY=normal:MU:SD, KEY=uniform:A:B or KEY=lognormal:MU:SD",
                arg);
      return -1;
    }
    if (!colon || split_numbers(colon + 1, v, 2) != 2) {
      cli_error("--dist '%s': expected two numbers after the distribution, e.g. %s=%s:1:0.1", arg,
                name, k->dist == DIST_UNIFORM ? "uniform" : "normal");
      return -1;
    }
    if (k->dist == DIST_UNIFORM ? !(v[1] > v[0]) : !(v[1] > 0)) {
      cli_error("--dist '%s': %s", arg,
                k->dist == DIST_UNIFORM ? "expected A < B" : "expected SD > 0");
      return -1;
    }
    k->a = v[0];
    k->b = v[1];
  }
  sw->nk++;
  return 0;
}

static int parse_metrics(sweep* sw, const char* list) {
  sw->nm = 0;
  const char* p = list;
  while (*p) {
    const char* c = strchr(p, ',');
    const size_t n = c ? (size_t)(c - p) : strlen(p);
    int found = -1;
    for (int i = 0; i < NMETRICS && found < 0; ++i)
      if (strlen(k_metrics[i].name) == n && !strncmp(k_metrics[i].name, p, n)) found = i;
    if (found < 0 || sw->nm >= SW_MAX_METRICS) {
      fprintf(stderr, "hydrotherm: --metrics '%s': unknown metric '%.*s': expected names from ",
              list, (int)n, p);
      for (int i = 0; i < NMETRICS; ++i)
        fprintf(stderr, "%s%s", k_metrics[i].name, i + 1 < NMETRICS ? "," : "\n");
      return -1;
    }
    sw->metric[sw->nm++] = found;
    if (!c) break;
    p = c + 1;
  }
  if (sw->nm == 0) {
    cli_error("--metrics: no metric");
    return -1;
  }
  return 0;
}

/*------------------------------------------------------------- the points */

/* 0; -1 more than SW_MAX_POINTS (reported); -2 out of memory (reported). */
static int make_points(sweep* sw) {
  long n = 1;
  if (!sw->mc) {
    double total = 1;
    for (int k = 0; k < sw->nk; ++k) total *= (double)sw->key[k].n;
    for (int k = 0; k < sw->nk; ++k) {
      if (n > SW_MAX_POINTS / sw->key[k].n) {
        cli_error("--vary: the grid has %.0f points: expected at most %ld (the rows are kept in "
                  "memory; split the sweep)", total, SW_MAX_POINTS);
        return -1;
      }
      n *= sw->key[k].n;
    }
    sw->npoints = n;
  }
  const size_t nk = (size_t)sw->nk;
  sw->val = malloc(sizeof(double) * (size_t)sw->npoints * (nk ? nk : 1));
  if (!sw->val) {
    cli_error("out of memory");
    return -2;
  }
  if (!sw->mc) {
    for (long p = 0; p < sw->npoints; ++p) {
      long rest = p;
      for (int k = sw->nk - 1; k >= 0; --k) {
        const sweep_key* key = &sw->key[k];
        const long i = rest % key->n;
        rest /= key->n;
        double v = key->a;
        if (key->n > 1)
          v = i == key->n - 1 ? key->b : key->a + (key->b - key->a) * (double)i / (double)(key->n - 1);
        sw->val[(size_t)p * nk + (size_t)k] = v;
      }
    }
    return 0;
  }
  long* perm = NULL;
  if (sw->lhs) {
    perm = malloc(sizeof(long) * (size_t)sw->npoints * nk);
    if (!perm) {
      cli_error("out of memory");
      return -2;
    }
    for (int k = 0; k < sw->nk; ++k) {
      long* pk = perm + (size_t)k * (size_t)sw->npoints;
      for (long i = 0; i < sw->npoints; ++i) pk[i] = i;
      rng r;
      rng_seed(&r, sw->seed, ~(uint64_t)k);
      for (long i = sw->npoints - 1; i > 0; --i) {
        const long j = (long)(rng_next(&r) % (uint64_t)(i + 1));
        const long t = pk[i];
        pk[i] = pk[j];
        pk[j] = t;
      }
    }
  }
  for (long p = 0; p < sw->npoints; ++p) {
    rng r;
    rng_seed(&r, sw->seed, (uint64_t)p + 1);
    for (int k = 0; k < sw->nk; ++k) {
      const sweep_key* key = &sw->key[k];
      double u = rng_u01(&r);
      if (perm) u = ((double)perm[(size_t)k * (size_t)sw->npoints + (size_t)p] + u) / (double)sw->npoints;
      double v;
      switch (key->dist) {
      case DIST_UNIFORM: v = key->a + (key->b - key->a) * u; break;
      case DIST_LOGNORMAL: v = exp(key->a + key->b * norm_quantile(u)); break;
      default: v = key->a + key->b * norm_quantile(u); break;
      }
      sw->val[(size_t)p * nk + (size_t)k] = v;
    }
  }
  free(perm);
  return 0;
}

/*------------------------------------------------------------- one point */

typedef struct keep_writer {
  ht_results* r;
  double* row;
  int ns;
  int tcol; /* 1: column 0 is the clock, the signals follow */
  int failed;
} keep_writer;

typedef struct point_run {
  keep_writer* keep;
} point_run;

static int point_sample(ht_world* w, void* user) {
  point_run* pr = user;
  if (pr->keep && pr->keep->r && !pr->keep->failed) {
    keep_writer* k = pr->keep;
    k->row[0] = ht_world_time(w);
    for (int i = 0; i < k->ns; ++i) k->row[i + k->tcol] = ht_world_signal(w, i);
    if (ht_results_write_row(k->r, k->row) != HT_OK) k->failed = 1;
  }
  return cli_interrupted();
}

static double config_value(const ht_config* c, const char* key, double def) {
  double v;
  return ht_config_get(c, key, &v) == HT_OK ? v : def;
}

/* CSV field: quoted when it holds a comma, quote or line break. */
static void csv_field(char* out, size_t n, const char* s) {
  if (!strpbrk(s, ",\"\n\r")) {
    snprintf(out, n, "%s", s);
    return;
  }
  size_t j = 0;
  if (j + 1 < n) out[j++] = '"';
  for (; *s && j + 3 < n; ++s) {
    const char ch = (*s == '\n' || *s == '\r') ? ' ' : *s;
    if (ch == '"') out[j++] = '"';
    out[j++] = ch;
  }
  if (j + 1 < n) out[j++] = '"';
  out[j] = '\0';
}

/* Appends to buf (length *len, capacity SW_ROW_MAX). */
static void cat(char* buf, size_t* len, const char* s) {
  const size_t n = strlen(s);
  if (*len + n + 1 >= SW_ROW_MAX) return;
  memcpy(buf + *len, s, n + 1);
  *len += n;
}

/* The point's leading fields "p,v1,...,vk" (also what --resume compares). */
static void point_prefix(const sweep* sw, long p, char* buf, size_t* len) {
  char num[64];
  *len = 0;
  buf[0] = '\0';
  snprintf(num, sizeof num, "%ld", p);
  cat(buf, len, num);
  for (int k = 0; k < sw->nk; ++k) {
    fmt_double(num, sizeof num, sw->val[(size_t)p * (size_t)sw->nk + (size_t)k]);
    cat(buf, len, ",");
    cat(buf, len, num);
  }
}

/* Runs point p and formats its row into line (SW_ROW_MAX).  Returns 0, or -1
 * when interrupted (no row: --resume runs it again). */
static int run_point(const sweep* sw, long p, char* line) {
  char err[1024] = "", msg[1200] = "";
  const char* status = "ok";
  sweep_out o;
  memset(&o, 0, sizeof o);
  int have = 0, interrupted = 0;
  ht_config* c = ht_config_clone(sw->base);
  ht_world* w = NULL;
  keep_writer kw = {0};
  if (!c) {
    status = "failed";
    snprintf(msg, sizeof msg, "out of memory");
    goto row;
  }
  for (int k = 0; k < sw->nk; ++k) {
    const double v = sw->val[(size_t)p * (size_t)sw->nk + (size_t)k];
    if (ht_config_set(c, sw->key[k].name, v, err, sizeof err) != HT_OK) {
      status = "bad_value";
      snprintf(msg, sizeof msg, "%s", err); /* names the key, the value and the range */
      goto row;
    }
  }
  ht_run_options opts;
  ht_run_options_default(&opts);
  opts.integrator = sw->integ;
  opts.rtol = config_value(c, "rtol", opts.rtol);
  opts.atol_scale = config_value(c, "atol_scale", opts.atol_scale);
  opts.reinit_du_V = config_value(c, "reinit_du_V", opts.reinit_du_V);
  const double duration = config_value(c, "duration_s", 0.0);
  w = ht_world_create();
  /* the point's own law (lqi and mpc are designed for each point) */
  const ht_design_options dopt = {.stop = cli_stop, .user = NULL};
  char berr[512] = "";
  int rc = w ? ht_scenario_build(w, c, NULL, &dopt, berr, sizeof berr) : HT_ENOMEM;
  if (rc == HT_OK) rc = ht_world_init(w, &opts);
  if (rc != HT_OK) {
    status = rc == HT_EINVAL ? "bad_value" : "failed";
    snprintf(msg, sizeof msg, "%s", w ? (berr[0] ? berr : ht_world_errmsg(w)) : "out of memory");
    goto row;
  }
  if (sw->keep_dir) {
    const int ns = ht_world_signal_count(w);
    const char** names = malloc(sizeof(char*) * (size_t)(ns + 1));
    const char** units = malloc(sizeof(char*) * (size_t)(ns + 1));
    kw.row = malloc(sizeof(double) * (size_t)(ns + 1));
    kw.ns = ns;
    char path[4096 + 32];
    snprintf(path, sizeof path, "%s/point_%06ld.csv", sw->keep_dir, p);
    if (names && units && kw.row) {
      /* t_s first (from the clock when the world has no such signal) */
      kw.tcol = ht_world_signal_index(w, "t_s") < 0;
      names[0] = "t_s";
      units[0] = "s";
      for (int i = 0; i < ns; ++i) {
        names[i + kw.tcol] = ht_world_signal_name(w, i);
        units[i + kw.tcol] = ht_world_signal_unit(w, i);
      }
      const ht_results_spec rs = {ns + kw.tcol, names, units, ht_config_name(c)};
      kw.r = ht_results_open(path, &rs, err, sizeof err);
    }
    free(names);
    free(units);
    if (!kw.r) {
      status = "failed";
      snprintf(msg, sizeof msg, "--keep-runs: %s", err[0] ? err : "out of memory");
      goto row;
    }
  }
  point_run pr = {sw->keep_dir ? &kw : NULL};
  rc = ht_world_run(w, duration, point_sample, &pr);
  o.t_end_s = ht_world_time(w);
  if (ht_world_get_metrics(w, &o.m) == HT_OK && ht_world_get_stats(w, &o.s) == HT_OK) have = 1;
  if (rc != HT_OK) {
    status = "failed";
    snprintf(msg, sizeof msg, "run failed at t = %g s: %s (%s)", o.t_end_s, ht_world_errmsg(w),
             ht_code_name(rc));
  } else if (cli_interrupted() && o.t_end_s < duration) {
    interrupted = 1;
  } else if (kw.failed) {
    status = "failed";
    snprintf(msg, sizeof msg, "--keep-runs: %s", ht_results_errmsg(kw.r));
  }
  if (kw.r && ht_results_close(&kw.r, err, sizeof err) != HT_OK && !strcmp(status, "ok")) {
    status = "failed";
    snprintf(msg, sizeof msg, "--keep-runs: %s", err);
  }

row:
  if (kw.r) ht_results_abort(&kw.r);
  free(kw.row);
  ht_world_free(&w);
  ht_config_free(&c);
  if (interrupted) return -1;
  size_t len;
  point_prefix(sw, p, line, &len);
  const int ok = !strcmp(status, "ok");
  char num[64];
  for (int j = 0; j < sw->nm; ++j) {
    const metric_def* d = &k_metrics[sw->metric[j]];
    if (d->kind == M_LONG) {
      if (have)
        snprintf(num, sizeof num, "%ld", *(const long*)((const char*)&o + d->off));
      else
        snprintf(num, sizeof num, "nan");
    } else {
      /* a failed run's Table 4.3 metrics mean nothing: nan; t_end_s says where */
      const double v = *(const double*)((const char*)&o + d->off);
      fmt_double(num, sizeof num,
                 (have && (ok || d->off == offsetof(sweep_out, t_end_s))) ? v : NAN);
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
  return 0;
}

/*------------------------------------------------------------- bookkeeping */

/* Progress line on stderr; under sw->mu. */
static void show_progress(sweep* sw, int final) {
  if (!sw->progress) return;
  const double t = ht_monotonic_s();
  if (final) {
    if (sw->shown) fputs("\r\033[K", stderr);
    fflush(stderr);
    return;
  }
  if (t - sw->last < 0.2) return;
  sw->last = t;
  const double el = t - sw->t0;
  const double rate = el > 0 ? (double)sw->done_now / el : 0;
  const long left = sw->ntodo - sw->done_now;
  char eta[32];
  cli_format_duration(eta, sizeof eta, rate > 0 ? (double)left / rate : NAN);
  fprintf(stderr, "\r\033[Ksweep: %ld/%ld points, %ld failed, %.2f points/s, %s left", sw->have,
          sw->npoints, sw->failed_total, rate, eta);
  fflush(stderr);
  sw->shown = 1;
}

/* Status field of a row (after the metrics). */
static const char* row_status(const sweep* sw, const char* line, char* buf, size_t n) {
  const char* p = line;
  for (int f = 0; f < 1 + sw->nk + sw->nm && p; ++f) {
    p = strchr(p, ',');
    if (p) ++p;
  }
  if (!p) return "";
  const char* e = strchr(p, ',');
  const size_t len = e ? (size_t)(e - p) : strcspn(p, "\n");
  snprintf(buf, n, "%.*s", (int)(len < n ? len : n - 1), p);
  return buf;
}

/* Records the row of point p from rank `from` (keeps a copy); takes sw->mu. */
static void record_row(sweep* sw, long p, const char* line, int from) {
  char* copy = strdup(line);
  char st[32];
  pthread_mutex_lock(&sw->mu);
  if (copy && p >= 0 && p < sw->npoints && !sw->row[p]) {
    sw->row[p] = copy;
    copy = NULL;
    if (sw->per_rank && from >= 0 && from < sw->nranks) sw->per_rank[from]++;
    sw->have++;
    sw->done_now++;
    if (strcmp(row_status(sw, line, st, sizeof st), "ok")) {
      sw->failed++;
      sw->failed_total++;
    }
    if (sw->journal && !sw->journal_bad) {
      if (fputs(line, sw->journal) == EOF || fflush(sw->journal) != 0) sw->journal_bad = 1;
    }
    show_progress(sw, 0);
  }
  pthread_mutex_unlock(&sw->mu);
  free(copy);
}

/* Next point to run, or -1; takes sw->mu. */
static long take_point(sweep* sw) {
  pthread_mutex_lock(&sw->mu);
  long p = -1;
  if (!cli_interrupted() && sw->cursor < sw->ntodo) p = sw->todo[sw->cursor++];
  pthread_mutex_unlock(&sw->mu);
  return p;
}

/* Pool items are point indices handed out by next. */
static long pool_next(void* ctx) {
  return take_point(ctx);
}

static void pool_work(long p, void* ctx) {
  sweep* sw = ctx;
  char line[SW_ROW_MAX];
  if (run_point(sw, p, line) == 0) record_row(sw, p, line, 0);
}

/*------------------------------------------------------------ the journal */

static const double* point_values(const void* user, long p) {
  const sweep* sw = user;
  return sw->val + (size_t)p * (size_t)sw->nk;
}

/* Reads a journal or a finished CSV (ht_input_getline) and keeps its rows.
 * Every row is checked (swj_check_row: the field count, the point's values
 * against the point it claims to be, the numbers, the status, the quotes; a
 * point twice only with the same row); a
 * last line without its newline is a row cut by a kill and is dropped (*keep
 * is the length of the complete lines).  0, or -1 reported (exit 2). */
static int read_previous(sweep* sw, const char* path, long long* keep) {
  char err[1024];
  *keep = 0;
  FILE* f = ht_input_open(path, "a sweep journal", HT_INPUT_MAX_CSV, err, sizeof err);
  if (!f) {
    cli_error("--resume: %s", err);
    return -1;
  }
  int metric_count[SW_MAX_METRICS];
  const char* names[1 + SW_MAX_KEYS + SW_MAX_METRICS + 2];
  int c = 0;
  names[c++] = "point";
  for (int k = 0; k < sw->nk; ++k) names[c++] = sw->key[k].name;
  for (int j = 0; j < sw->nm; ++j) {
    names[c++] = k_metrics[sw->metric[j]].name;
    metric_count[j] = k_metrics[sw->metric[j]].kind == M_LONG;
  }
  names[c++] = "status";
  names[c++] = "message";
  const swj_spec spec = {sw->npoints, sw->nk, sw->nm, metric_count, names, point_values, sw};
  char* line = NULL;
  size_t cap = 0;
  long lineno = 0;
  int status = 0;
  ssize_t n;
  while ((n = ht_input_getline(f, path, &line, &cap, &lineno, err, sizeof err)) > 0) {
    if (line[n - 1] != '\n') break; /* a row cut by a kill */
    if (lineno == 1) {
      if (strcmp(line, sw->header) != 0) {
        line[n - 1] = '\0';
        char shown[256];
        ht_printable(shown, sizeof shown, line);
        cli_error("--resume: '%s' line 1 has the columns '%s': expected '%.*s' (another "
                  "sweep's file: remove it or give another --out)",
                  path, shown, (int)strlen(sw->header) - 1, sw->header);
        status = -1;
        break;
      }
      *keep += n;
      continue;
    }
    long p = -1;
    int st = SWJ_OK;
    if (swj_check_row(&spec, line, (size_t)n - 1, &p, &st, err, sizeof err) != 0) {
      cli_error("--resume: '%s' line %ld: %s (not a row this sweep wrote: remove the file or "
                "give another --out)", path, lineno, err);
      status = -1;
      break;
    }
    if (sw->row[p]) { /* the same row twice is harmless; two rows of a point are not */
      if (!strcmp(sw->row[p], line)) {
        *keep += n;
        continue;
      }
      cli_error("--resume: '%s' line %ld: point %ld again with another row (not a file this "
                "sweep wrote: remove it or give another --out)", path, lineno, p);
      status = -1;
      break;
    }
    sw->row[p] = strdup(line);
    if (!sw->row[p]) {
      cli_error("out of memory");
      status = -1;
      break;
    }
    *keep += n;
    sw->have++;
    if (st != SWJ_OK) sw->failed_total++;
  }
  if (n < 0 && status == 0) {
    cli_error("--resume: %s", err);
    status = -1;
  }
  free(line);
  fclose(f);
  return status;
}

/* The journal: a new one (header and the rows kept, through the files
 * module), or with --resume the one read, cut back to its complete lines and
 * appended to in place.  0, or -1 reported. */
static int open_journal(sweep* sw, int resumed, long long keep) {
  if (!resumed) {
    cli_file jf;
    if (cli_file_open_as(&jf, sw->part, "the journal", "part")) return -1;
    ht_outfile_printf(&jf, "%s", sw->header);
    for (long p = 0; p < sw->npoints; ++p)
      if (sw->row[p]) ht_outfile_printf(&jf, "%s", sw->row[p]);
    if (cli_file_commit(&jf)) return -1;
  } else if (truncate(sw->part, (off_t)keep) != 0) {
    cli_error("cannot cut '%s' back to its complete rows: %s", sw->part, strerror(errno));
    return -1;
  }
  sw->journal = fopen(sw->part, "a");
  if (!sw->journal) {
    cli_error("cannot append to '%s': %s", sw->part, strerror(errno));
    return -1;
  }
  if (resumed && keep == 0 && (fputs(sw->header, sw->journal) == EOF || fflush(sw->journal))) {
    cli_error("writing '%s' failed: %s", sw->part, strerror(errno));
    return -1;
  }
  return 0;
}

/*-------------------------------------------------------------- the output */

static int write_csv(const sweep* sw, const char* path) {
  cli_file f;
  if (cli_file_open_as(&f, path, "--out", "csv")) return -1;
  fputs(sw->header, f.f);
  for (long p = 0; p < sw->npoints; ++p)
    if (sw->row[p]) fputs(sw->row[p], f.f);
  return cli_file_commit(&f);
}

static int write_mat(const sweep* sw, const char* path) {
  const int ncol = 1 + sw->nk + sw->nm + 1;
  const char* names[1 + SW_MAX_KEYS + SW_MAX_METRICS + 1];
  const char* units[1 + SW_MAX_KEYS + SW_MAX_METRICS + 1];
  int c = 0;
  names[c] = "point";
  units[c++] = "-";
  for (int k = 0; k < sw->nk; ++k) {
    const ht_key_info* info = ht_key_find(sw->key[k].name);
    names[c] = sw->key[k].name;
    units[c++] = info ? info->unit : "-";
  }
  for (int j = 0; j < sw->nm; ++j) {
    names[c] = k_metrics[sw->metric[j]].name;
    units[c++] = "-";
  }
  names[c] = "status";
  units[c++] = "0 ok, 1 failed, 2 bad_value";
  const ht_results_spec rs = {ncol, names, units, "sweep"};
  char err[1024];
  ht_results* r = ht_results_open(path, &rs, err, sizeof err);
  if (!r) {
    cli_error("%s", err);
    return -1;
  }
  double row[1 + SW_MAX_KEYS + SW_MAX_METRICS + 1];
  for (long p = 0; p < sw->npoints; ++p) {
    if (!sw->row[p]) continue;
    const char* s = sw->row[p];
    for (int j = 0; j < ncol - 1; ++j) {
      char* end = NULL;
      row[j] = strtod(s, &end);
      s = end && *end == ',' ? end + 1 : end;
    }
    row[ncol - 1] = !strncmp(s, "ok", 2) ? 0 : !strncmp(s, "failed", 6) ? 1 : 2;
    if (ht_results_write_row(r, row) != HT_OK) {
      cli_error("%s", ht_results_errmsg(r));
      ht_results_abort(&r);
      return -1;
    }
  }
  if (ht_results_close(&r, err, sizeof err) != HT_OK) {
    cli_error("%s", err);
    return -1;
  }
  return 0;
}

/* The CSV --plot draws from when --out is a MAT file: FIG.csv. */
static void plot_csv_path(const char* fig, char* csv, size_t n) {
  const char* dot = strrchr(fig, '.');
  const char* slash = strrchr(fig, '/');
  const size_t stem = (dot && (!slash || dot > slash)) ? (size_t)(dot - fig) : strlen(fig);
  snprintf(csv, n, "%.*s.csv", (int)stem, fig);
}

/* The --plot figure's script (ht_plot_draw writes its header and terminal). */
typedef struct sweep_plot {
  const sweep* sw;
  int metric;
} sweep_plot;

static int sweep_plot_body(FILE* g, const char* data, void* ctx, char* err, size_t errlen) {
  (void)err, (void)errlen;
  const sweep_plot* p = ctx;
  const sweep* sw = p->sw;
  const char* m = k_metrics[p->metric].name;
  fputs("set termoption noenhanced\nset datafile separator ','\nset grid\nset xlabel ", g);
  ht_quote_gnuplot(g, sw->key[0].name);
  fputs("\nset ylabel ", g);
  ht_quote_gnuplot(g, sw->nk == 1 ? m : sw->key[1].name);
  if (sw->nk > 1) {
    fputs("\nset cblabel ", g);
    ht_quote_gnuplot(g, m);
    fputs("\nset palette rgb 33,13,10", g);
  }
  fputs("\nset key off\nplot ", g);
  ht_quote_gnuplot(g, data);
  fputs(" using ", g);
  ht_quote_gnuplot(g, sw->key[0].name);
  fputc(':', g);
  if (sw->nk > 1) {
    ht_quote_gnuplot(g, sw->key[1].name);
    fputc(':', g);
  }
  ht_quote_gnuplot(g, m);
  fputs(sw->nk > 1 ? " with points pt 5 ps 3 palette\n"
        : sw->mc   ? " with points pt 7 lc rgb '#0060a0'\n"
                   : " with linespoints pt 7 lc rgb '#0060a0'\n",
        g);
  return HT_OK;
}

/* The figure through the one gnuplot runner (FIG.gp kept beside it). */
static int draw_plot(const sweep* sw, const char* csv, const char* fig, int metric) {
  char about[512];
  snprintf(about, sizeof about, "hydrotherm sweep: %s over %s%s%s", k_metrics[metric].name,
           sw->key[0].name, sw->nk > 1 ? " and " : "", sw->nk > 1 ? sw->key[1].name : "");
  sweep_plot p = {.sw = sw, .metric = metric};
  const ht_plot_script s = {
      .csv = csv,
      .who = "sweep --plot",
      .about = about,
      .terminal = {"pngcairo size 900,600", "svg size 900,600", "pdfcairo size 9in,6in"},
      .body = sweep_plot_body,
      .ctx = &p};
  char err[1024];
  if (ht_plot_draw(fig, &s, err, sizeof err) != HT_OK) {
    cli_error("--plot: %s", err);
    return -1;
  }
  return 0;
}

/*------------------------------------------------------------------- MPI */

#ifdef HT_HAVE_MPI
enum { TAG_ROW = 1, TAG_NONE = 2, TAG_WORK = 3 };

/* Started by mpirun or srun: the launcher's environment. */
static int under_mpi(void) {
  const char* off = getenv("HT_NO_MPI");
  if (off && *off && strcmp(off, "0")) return 0;
  return getenv("OMPI_COMM_WORLD_SIZE") || getenv("PMIX_RANK") || getenv("PMI_RANK") ||
         getenv("PMI_SIZE");
}

typedef struct local_pool {
  sweep* sw;
  int jobs;
} local_pool;

static void* local_pool_main(void* arg) {
  local_pool* lp = arg;
  cli_pool_ops ops = {.work = pool_work, .next = pool_next};
  cli_pool_run(0, lp->jobs, &ops, lp->sw);
  return NULL;
}

/* Rank 0: hand out points (the local workers take theirs from the same
 * cursor), collect rows, until every other rank has been told to stop. */
static void mpi_master(sweep* sw, int size, int jobs) {
  local_pool lp = {sw, jobs};
  pthread_t th;
  const int threaded = jobs > 0 && pthread_create(&th, NULL, local_pool_main, &lp) == 0;
  if (jobs > 0 && !threaded) cli_error("sweep: no worker thread on rank 0; it only hands out points");
  if (size == 1 && !threaded) {
    cli_error("sweep: --jobs 0 on a single rank: nothing would run the points");
    return;
  }
  int active = size - 1;
  char* buf = malloc(SW_ROW_MAX);
  long nap_ns = 10000;
  while (active > 0 && buf) {
    int flag = 0;
    MPI_Status st;
    MPI_Iprobe(MPI_ANY_SOURCE, MPI_ANY_TAG, MPI_COMM_WORLD, &flag, &st);
    if (!flag) {
      /* a blocking receive would spin (OpenMPI polls): nap instead, 10 us
       * after a request doubling to 1 ms, leaving the core to the workers */
      const struct timespec ts = {0, nap_ns};
      nanosleep(&ts, NULL);
      if (nap_ns < 1000000) nap_ns *= 2;
      continue;
    }
    nap_ns = 10000;
    const double t_in = ht_monotonic_s();
    int n = 0;
    MPI_Get_count(&st, MPI_CHAR, &n);
    if (n < 0 || n >= SW_ROW_MAX) n = SW_ROW_MAX - 1;
    MPI_Recv(buf, n, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    buf[n] = '\0';
    if (st.MPI_TAG == TAG_ROW) {
      char* end = NULL;
      const long p = strtol(buf, &end, 10);
      record_row(sw, p, buf, st.MPI_SOURCE);
    }
    long next = take_point(sw);
    MPI_Send(&next, 1, MPI_LONG, st.MPI_SOURCE, TAG_WORK, MPI_COMM_WORLD);
    if (next < 0) --active;
    sw->serve_s += ht_monotonic_s() - t_in;
    sw->served++;
  }
  free(buf);
  if (threaded) pthread_join(th, NULL);
}

/* Other ranks: ask, run, send the row with the next request. */
static void mpi_worker(sweep* sw) {
  char line[SW_ROW_MAX];
  int have_row = 0;
  for (;;) {
    if (have_row)
      MPI_Send(line, (int)strlen(line), MPI_CHAR, 0, TAG_ROW, MPI_COMM_WORLD);
    else
      MPI_Send(line, 0, MPI_CHAR, 0, TAG_NONE, MPI_COMM_WORLD);
    long p = -1;
    MPI_Recv(&p, 1, MPI_LONG, 0, TAG_WORK, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (p < 0) break;
    have_row = run_point(sw, p, line) == 0;
  }
}
#endif

/*--------------------------------------------------------------- the command */

int cmd_sweep(int argc, char** argv) {
  sweep sw;
  memset(&sw, 0, sizeof sw);
  sw.out = "sweep.csv";
  sw.seed = 1;
  pthread_mutex_init(&sw.mu, NULL);
  const char* metrics = DEFAULT_METRICS;
  const char* plot = NULL;
  const char* plot_metric = NULL;
  const char* integrator = NULL;
  int jobs = 0, quiet = 0, resume = 0, status = CLI_OK, nvary = 0, ndist = 0, serve_only = 0;
  int journal_failed = 0;
  long mc_n = 0;
  char names[SW_MAX_KEYS][128];
  int rank = 0, size = 1, mpi = 0;
#ifdef HT_HAVE_MPI
  if (under_mpi()) {
    int provided = 0;
    if (MPI_Init_thread(&argc, &argv, MPI_THREAD_FUNNELED, &provided) == MPI_SUCCESS) {
      mpi = 1;
      MPI_Comm_rank(MPI_COMM_WORLD, &rank);
      MPI_Comm_size(MPI_COMM_WORLD, &size);
      if (rank != 0) cli_error_mute(1);
    }
  }
#endif
  cli_scenario_opts so = {0};
  cli_list vary = {0}, dist = {0};
  const char* seed_text = NULL;
  const char* jobs_text = NULL;
  const cli_opt points_opts[] = {
      {.name = "--vary", .kind = CLI_LIST, .target = &vary, .arg = "KEY=A:B:N",
       .help = "N values from A to B, equally spaced, both included (N = 1: A); several --vary: "
               "every combination, the last one varying fastest"},
      {.name = "--monte-carlo", .kind = CLI_LONG, .target = &mc_n, .arg = "N", .lo = 1,
       .hi = SW_MAX_POINTS, .help = "N random points, one coordinate per --dist"},
      {.name = "--dist", .kind = CLI_LIST, .target = &dist, .arg = "KEY=SPEC",
       .help = "normal:MU:SD | uniform:A:B | lognormal:MU:SD (MU, SD of ln KEY), in the key's SI "
               "unit; a value outside the key's range gives that point status bad_value"},
      {.name = "--seed", .kind = CLI_STR, .target = &seed_text, .arg = "S",
       .help = "seed of the random points, 0..2^64-1 (default: 1); point p's values depend only "
               "on S and p (xoshiro256** seeded by splitmix64), not on --jobs or the ranks"},
      {.name = "--lhs", .kind = CLI_FLAG, .target = &sw.lhs,
       .help = "Latin hypercube: per key one point in each of N equiprobable strata"},
      {0}};
  const cli_opt opts[] = {
      CLI_SCENARIO_OPTS(&so),
      {.name = "--metrics", .kind = CLI_STR, .target = &metrics, .arg = "LIST",
       .help = "comma separated, from the metrics below (default: "
               "ess_K,emax_K,pavg_W,t_reach_s,steps,rhs_evals,jac_evals)"},
      {.name = "--out", .kind = CLI_STR, .target = &sw.out, .arg = "FILE",
       .help = "sweep.csv (default) or FILE.mat (numeric columns, status 0 ok, 1 failed, 2 "
               "bad_value); rows in point order.  While it runs, FILE.part holds the rows "
               "finished so far"},
      {.name = "--resume", .kind = CLI_FLAG, .target = &resume,
       .help = "keep the rows of FILE.part (or of a finished CSV FILE) and run only the missing "
               "points; the sweep must be the same (checked against the points' values)"},
      {.name = "--plot", .kind = CLI_STR, .target = &plot, .arg = "FIG",
       .help = "FIG.png|svg|pdf through gnuplot (script kept as FIG.gp): the first metric "
               "against the first key, or a colour map over the first two keys (--plot-metric "
               "NAME to choose)"},
      {.name = "--plot-metric", .kind = CLI_STR, .target = &plot_metric, .arg = "NAME",
       .help = "the metric --plot draws (default: the first of --metrics)"},
      {.name = "--keep-runs", .kind = CLI_STR, .target = &sw.keep_dir, .arg = "DIR",
       .help = "also write each point's time series to DIR/point_NNNNNN.csv (every signal of "
               "the world, t_s first, every controller sample)"},
      {.name = "--integrator", .kind = CLI_STR, .target = &integrator, .arg = "NAME",
       .help = "cvode (default) | rkm | cpodes"},
      {.name = "--jobs", .kind = CLI_STR, .target = &jobs_text, .arg = "N",
       .help = "points at a time on this machine, one world per thread (default: the machine's "
               "cores; under MPI: 1 per rank; --jobs 0 under MPI: rank 0 only hands out points); "
               "the output is the same for every N, byte for byte"},
      {.name = "--quiet", .alias = "-q", .kind = CLI_FLAG, .target = &quiet,
       .help = "no progress line (default: on a terminal, points done, failed, points/s and "
               "time left on stderr)"},
      {0}};
  const cli_opt* const tables[] = {points_opts, opts, NULL};
  const char* const titles[] = {"points", "options"};
  int npos = 0;
  const cli_optset set = {
      .command = "sweep",
      .usage = "hydrotherm sweep [FILE.yaml] (--vary KEY=A:B:N ... | --monte-carlo N\n"
               "                        --dist KEY=SPEC ... [--seed S] [--lhs]) [OPTIONS]",
      .about = k_sweep_about,
      .tables = tables,
      .titles = titles,
      .mute = rank != 0,
      .pos = &sw.yaml,
      .max_pos = 1,
      .npos = &npos,
      .pos_name = "scenario file",
      .more = sweep_more,
      .epilog = k_sweep_epilog};
  status = cli_opts_parse(&set, argc, argv);
  if (status == CLI_OPTS_HELP) status = -1;
  for (int i = 0; i < vary.n && status == CLI_OK; ++i) {
    if (add_key(&sw, "--vary", vary.v[i], names)) status = CLI_BADINPUT;
    else ++nvary;
  }
  for (int i = 0; i < dist.n && status == CLI_OK; ++i) {
    if (add_key(&sw, "--dist", dist.v[i], names)) status = CLI_BADINPUT;
    else ++ndist;
  }
  cli_list_free(&vary);
  cli_list_free(&dist);
  if (status == CLI_OK && seed_text) {
    char* end = NULL;
    errno = 0;
    sw.seed = strtoull(seed_text, &end, 10);
    if (end == seed_text || *end || errno == ERANGE || seed_text[0] == '-') {
      cli_error("sweep: --seed: expected an integer from 0 to 2^64-1, got '%s'", seed_text);
      status = CLI_BADINPUT;
    }
  }
  if (status == CLI_OK && jobs_text) {
    if (!strcmp(jobs_text, "0") && mpi)
      serve_only = 1; /* rank 0 only hands out points */
    else if (cli_parse_jobs(jobs_text, &jobs))
      status = CLI_BADINPUT;
  }
  const char** sets = so.sets.v;
  const int nsets = so.sets.n;
  /* check everything before the first run */
  if (status == CLI_OK && nvary && (ndist || mc_n)) {
    cli_error("sweep: give --vary (a grid) or --monte-carlo with --dist, not both");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && !nvary && !mc_n) {
    cli_error("sweep: no points: give --vary KEY=A:B:N or --monte-carlo N with --dist KEY=...");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && mc_n && !ndist) {
    cli_error("sweep: --monte-carlo %ld needs at least one --dist KEY=...", mc_n);
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && ndist && !mc_n) {
    cli_error("sweep: --dist needs --monte-carlo N");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && sw.lhs && !mc_n) {
    cli_error("sweep: --lhs goes with --monte-carlo N");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && serve_only && size < 2) {
    cli_error("sweep: --jobs 0 (rank 0 only hands out points) needs at least 2 ranks");
    status = CLI_BADINPUT;
  }
  sw.mc = mc_n > 0;
  sw.npoints = mc_n;
  if (status == CLI_OK && parse_metrics(&sw, metrics)) status = CLI_BADINPUT;
  int plot_m = sw.nm > 0 ? sw.metric[0] : 0;
  if (status == CLI_OK && plot_metric) {
    plot_m = -1;
    for (int j = 0; j < sw.nm; ++j)
      if (!strcmp(k_metrics[sw.metric[j]].name, plot_metric)) plot_m = sw.metric[j];
    if (plot_m < 0) {
      cli_error("--plot-metric '%s': expected one of the --metrics (%s)", plot_metric, metrics);
      status = CLI_BADINPUT;
    }
  }
  if (status == CLI_OK && integrator && ht_integrator_from_name(integrator, &sw.integ) != HT_OK) {
    cli_error("--integrator '%s': expected cvode, rkm or cpodes", integrator);
    status = CLI_BADINPUT;
  }
  sw.mat = ht_results_format_of(sw.out) == HT_RESULTS_MAT;
  if (status == CLI_OK && sw.mat && !ht_results_have_mat()) {
    cli_error("--out '%s': this build has no MAT-file support (libmatio); write a .csv", sw.out);
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && (strlen(sw.out) + 8 > sizeof sw.part)) {
    cli_error("--out '%s': path too long", sw.out);
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && sw.keep_dir) {
    struct stat st;
    if (stat(sw.keep_dir, &st) != 0 && mkdir(sw.keep_dir, 0777) != 0 && errno != EEXIST) {
      cli_error("--keep-runs '%s': cannot create the directory: %s", sw.keep_dir, strerror(errno));
      status = CLI_BADINPUT;
    } else if (stat(sw.keep_dir, &st) != 0 || !S_ISDIR(st.st_mode) ||
               access(sw.keep_dir, W_OK) != 0) {
      cli_error("--keep-runs '%s': not a writable directory", sw.keep_dir);
      status = CLI_BADINPUT;
    }
  }
  if (status == CLI_OK) {
    sw.base = ht_config_create();
    char err[1024];
    if (!sw.base) {
      cli_error("out of memory");
      status = CLI_FAILED;
    } else if (sw.yaml && ht_config_load_yaml(sw.base, sw.yaml, err, sizeof err) != HT_OK) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    } else if (so.params && ht_config_load_params(sw.base, so.params, err, sizeof err) != HT_OK) {
      cli_error("--params: %s", err);
      status = CLI_BADINPUT;
    }
    for (int i = 0; i < nsets && status == CLI_OK; ++i)
      if (ht_config_set_arg(sw.base, sets[i], err, sizeof err) != HT_OK) {
        cli_error("--set %s: %s", sets[i], err);
        status = CLI_BADINPUT;
      }
  }
  /* the outputs, after the inputs are read (the scenario, --params: an
   * output over one of them is refused) and before any run */
  snprintf(sw.part, sizeof sw.part, "%s.part", sw.out);
  if (status == CLI_OK && rank == 0) {
    char err[1024], csvp[4096 + 8];
    if (ht_outfile_check(sw.out, "--out", "csv mat", !sw.mat, err, sizeof err) != HT_OK ||
        ht_outfile_check(sw.part, "--out", "part", 0, err, sizeof err) != HT_OK) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    } else if (plot && cli_check_figure_path(plot)) {
      status = CLI_BADINPUT;
    } else if (plot && sw.mat) { /* cli_check_figure_path checked FIG.gp too */
      plot_csv_path(plot, csvp, sizeof csvp);
      if (ht_outfile_check(csvp, "--plot", "csv", 0, err, sizeof err) != HT_OK) {
        cli_error("%s", err);
        status = CLI_BADINPUT;
      }
    }
    struct stat st;
    if (status == CLI_OK && !resume && lstat(sw.part, &st) == 0) {
      cli_error("sweep: '%s' exists: --resume to continue it, or remove it", sw.part);
      status = CLI_BADINPUT;
    }
  }
  if (status == CLI_OK) {
    const int mp = make_points(&sw); /* -1 too many points (bad input), -2 out of memory */
    if (mp) status = mp == -1 ? CLI_BADINPUT : CLI_FAILED;
  }
  if (status == CLI_OK) {
    size_t len = 0;
    cat(sw.header, &len, "point");
    for (int k = 0; k < sw.nk; ++k) {
      cat(sw.header, &len, ",");
      cat(sw.header, &len, sw.key[k].name);
    }
    for (int j = 0; j < sw.nm; ++j) {
      cat(sw.header, &len, ",");
      cat(sw.header, &len, k_metrics[sw.metric[j]].name);
    }
    cat(sw.header, &len, ",status,message\n");
    sw.row = calloc((size_t)sw.npoints, sizeof(char*));
    sw.todo = malloc(sizeof(long) * (size_t)sw.npoints);
    if (!sw.row || !sw.todo) {
      cli_error("out of memory");
      status = CLI_FAILED;
    }
  }
  /* rank 0 alone reads and writes the files */
  int resumed = 0, from_out = 0;
  long long keep = 0;
  if (status == CLI_OK && rank == 0 && resume) {
    struct stat st;
    if (lstat(sw.part, &st) == 0) {
      status = read_previous(&sw, sw.part, &keep) ? CLI_BADINPUT : CLI_OK;
      resumed = 1;
    } else if (!sw.mat && stat(sw.out, &st) == 0 && S_ISREG(st.st_mode)) {
      /* a finished sweep's CSV: every point, or it is not one (it is an
       * input now and is not written over) */
      status = read_previous(&sw, sw.out, &keep) ? CLI_BADINPUT : CLI_OK;
      from_out = 1;
      if (status == CLI_OK && sw.have < sw.npoints) {
        cli_error("--resume: '%s' has %ld of the %ld points and no journal '%s': not this "
                  "sweep's finished output (remove it or give another --out)",
                  sw.out, sw.have, sw.npoints, sw.part);
        status = CLI_BADINPUT;
      }
    }
  }
  if (status == CLI_OK && rank == 0)
    for (long p = 0; p < sw.npoints; ++p)
      if (!sw.row[p]) sw.todo[sw.ntodo++] = p;
#ifdef HT_HAVE_MPI
  if (mpi) {
    /* every rank checked the same input (rank 0 also the journal): the
     * worst verdict decides for all; only rank 0 speaks */
    int st0 = status;
    MPI_Allreduce(&status, &st0, 1, MPI_INT, MPI_MAX, MPI_COMM_WORLD);
    if (rank == 0 && status == CLI_OK && st0 != CLI_OK)
      cli_error("sweep: another rank could not read the input (the scenario file must be "
                "readable on every node; run it there alone to see the message)");
    status = st0;
  }
#endif
  if (status != CLI_OK) goto out;
  /* inputs are good: now the journal */
  journal_failed = 0;
  if (rank == 0 && !from_out && open_journal(&sw, resumed, keep)) {
    journal_failed = 1;
    sw.ntodo = 0; /* under MPI the other ranks are still told to stop */
    if (!mpi) {
      status = CLI_FAILED;
      goto out;
    }
  }

  if (jobs <= 0) jobs = serve_only ? 0 : mpi ? 1 : cli_default_jobs();
  if (mpi && rank == 0) {
    sw.nranks = size;
    sw.per_rank = calloc((size_t)size, sizeof(long));
  }
  sw.progress = rank == 0 && !quiet && isatty(fileno(stderr));
  sw.t0 = sw.last = ht_monotonic_s();
  if (rank == 0 && sw.have > 0 && !quiet)
    fprintf(stderr, "hydrotherm: sweep: --resume: %ld of %ld points already in '%s'\n", sw.have,
            sw.npoints, sw.part);
  if (!mpi) {
    cli_pool_ops ops = {.work = pool_work, .next = pool_next};
    cli_pool_run(0, jobs, &ops, &sw);
  }
#ifdef HT_HAVE_MPI
  else if (rank == 0) {
    mpi_master(&sw, size, jobs);
  } else {
    mpi_worker(&sw);
  }
#endif
  if (rank != 0) goto out;
  if (journal_failed) {
    status = CLI_FAILED;
    goto out;
  }
  pthread_mutex_lock(&sw.mu);
  show_progress(&sw, 1);
  pthread_mutex_unlock(&sw.mu);
  if (sw.journal) fclose(sw.journal);
  sw.journal = NULL;
  if (sw.journal_bad) cli_error("writing '%s' failed: the rows are kept in memory", sw.part);
  for (long p = 0; p < sw.npoints; ++p) {
    if (!sw.row[p]) continue;
    char st[32];
    const char* s = row_status(&sw, sw.row[p], st, sizeof st);
    if (strcmp(s, "ok")) {
      const char* msg = strstr(sw.row[p], s) + strlen(s);
      cli_error("sweep: point %ld %s: %.*s", p, s, (int)strcspn(msg + 1, "\n"), msg + 1);
    }
  }
  if (sw.have < sw.npoints) {
    cli_error("sweep: interrupted%s: %ld of %ld points done, kept in '%s'; run again with "
              "--resume", cli_signal_name(), sw.have, sw.npoints, sw.part);
    status = CLI_FAILED;
    goto out;
  }
  /* resumed from a finished CSV: it holds every point already */
  if (!from_out && (sw.mat ? write_mat(&sw, sw.out) : write_csv(&sw, sw.out)) != 0) {
    cli_error("sweep: the rows are kept in '%s'", sw.part);
    status = CLI_FAILED;
    goto out;
  }
  if (!from_out) unlink(sw.part);
  if (sw.failed_total > 0) status = CLI_FAILED;
  if (!quiet)
    printf("sweep: %ld points (%ld run now, %ld failed) -> %s\n", sw.npoints, sw.done_now,
           sw.failed_total, sw.out);
  if (!quiet && sw.per_rank) {
    printf("  %d ranks; points run per rank:", size);
    for (int r = 0; r < size; ++r) printf(" %ld", sw.per_rank[r]);
    printf("; rank 0 served %ld requests, %.1f us each\n", sw.served,
           sw.served ? 1e6 * sw.serve_s / (double)sw.served : 0.0);
  }
  if (plot) {
    char csvp[4096 + 8];
    const char* csv = sw.out;
    if (sw.mat) {
      plot_csv_path(plot, csvp, sizeof csvp);
      csv = csvp;
    }
    if ((sw.mat && write_csv(&sw, csv)) || draw_plot(&sw, csv, plot, plot_m))
      status = CLI_FAILED;
    else if (!quiet)
      printf("  figure: %s\n", plot);
  }

out:
  if (status == -1) status = CLI_OK; /* --help */
  if (sw.row)
    for (long p = 0; p < sw.npoints; ++p) free(sw.row[p]);
  free(sw.row);
  free(sw.todo);
  free(sw.per_rank);
  free(sw.val);
  ht_config_free(&sw.base);
  free(sets);
  pthread_mutex_destroy(&sw.mu);
#ifdef HT_HAVE_MPI
  if (mpi) {
    /* a rank that stopped early (interrupt) must not leave the others hanging */
    MPI_Barrier(MPI_COMM_WORLD);
    MPI_Finalize();
  }
#endif
  return status;
}
