/* bench_main.c -- ht_bench: Test 1 and the thesis campaign, through Simbody and
 * through the plain-C yardstick, in one process.
 *
 * For every run: wall time of the run (CLOCK_MONOTONIC, ht_world_run resp.
 * yd_run; building and ht_world_init are timed apart), steps, RHS evaluations
 * (CVODE's count including the difference-quotient Jacobian columns), RHS per
 * control period, Jacobian evaluations, restarts, error-test failures, the
 * wall-time ratio Simbody / yardstick, and max |T_engine difference| over all
 * samples as the cross-check that both integrate the same plant.
 *
 * Usage: ht_bench [--tests LIST] [--quick] [--duration S] [--repeat N]
 *                 [--json FILE] [--examples DIR]
 *   LIST: comma-separated; 0 = the default configuration (Test 1), 1..10 =
 *   examples/thesis/testNN.yaml.  Default: 0,1,...,10.
 *   --quick: every run shortened to 50 s (or --duration S).
 *   --repeat N: run each path N times, report the smallest wall time.
 * No timing is asserted: the exit status reports failures only.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hydrotherm/hydrotherm.h"
#include "yardstick.h"

#ifndef HT_BENCH_EXAMPLES_DIR
#define HT_BENCH_EXAMPLES_DIR "examples/thesis"
#endif

#define MAX_RUNS 16

typedef struct path_result {
  int ok;                  /* 1 when the run finished                          */
  double init_s;           /* build + init wall time                           */
  double wall_s;           /* run wall time (smallest over repeats)            */
  long steps, rhs, rhs_jac, jac, reinits, etf, ncf, events;
  double pavg_W;           /* E_hyd / t                                        */
  double T_engine_end_K;   /* T_engine at the end                              */
  char err[512];
} path_result;

typedef struct run_result {
  char name[64];
  int test;                /* 0 default, 1..10 campaign                        */
  double duration_s;
  long periods;            /* control periods                                  */
  path_result sb, yd;      /* Simbody, yardstick                               */
  double dTe_max_K;        /* max |T_engine(simbody) - T_engine(yardstick)|   */
} run_result;

/* T_engine at each sample, for the cross-check */
typedef struct trace {
  double* T;
  long n, cap;
  int sig;                 /* signal index of T_engine_K (Simbody path)        */
} trace;

static void trace_push(trace* tr, double v) {
  if (tr->n < tr->cap) tr->T[tr->n] = v;
  tr->n++;
}

static int sb_sample(ht_world* w, void* user) {
  trace* tr = user;
  trace_push(tr, ht_world_signal(w, tr->sig));
  return 0;
}

static int yd_sample(const yd_plant* p, void* user) {
  trace_push((trace*)user, yd_state(p)[YD_T_ENGINE]);
  return 0;
}

static double cfg(const ht_config* c, const char* key) {
  double v = 0;
  ht_config_get(c, key, &v);
  return v;
}

static void run_simbody(const ht_config* c, double t_end, trace* tr, path_result* r) {
  ht_run_options o;
  ht_run_options_default(&o);
  o.rtol = cfg(c, "rtol");
  o.atol_scale = cfg(c, "atol_scale");
  o.reinit_du_V = cfg(c, "reinit_du_V");
  const double t0 = ht_monotonic_s();
  ht_world* w = ht_world_create();
  int rc = w ? ht_bench_build(w, c, NULL) : HT_ENOMEM;
  if (!rc) rc = ht_world_init(w, &o);
  const double t1 = ht_monotonic_s();
  if (rc) {
    snprintf(r->err, sizeof r->err, "simbody build/init: %s: %s", ht_code_name(rc), ht_world_errmsg(w));
    ht_world_free(&w);
    return;
  }
  tr->n = 0;
  tr->sig = ht_world_signal_index(w, "T_engine_K");
  rc = ht_world_run(w, t_end, sb_sample, tr);
  const double t2 = ht_monotonic_s();
  if (rc) {
    snprintf(r->err, sizeof r->err, "simbody run: %s: %s", ht_code_name(rc), ht_world_errmsg(w));
    ht_world_free(&w);
    return;
  }
  ht_stats s;
  ht_world_get_stats(w, &s);
  ht_metrics m;
  ht_world_get_metrics(w, &m);
  const double wall = t2 - t1;
  if (!r->ok || wall < r->wall_s) r->wall_s = wall;
  r->init_s = t1 - t0;
  r->steps = s.steps;
  r->rhs = s.rhs_evals;
  r->rhs_jac = -1; /* not split by ht_stats */
  r->jac = s.jac_evals;
  r->reinits = s.reinits;
  r->etf = s.err_test_fails;
  r->ncf = s.nonlin_fails;
  r->events = s.events;
  r->pavg_W = m.pavg_W;
  ht_world_get(w, "T_engine_K", &r->T_engine_end_K);
  r->ok = 1;
  ht_world_free(&w);
}

static void run_yardstick(const ht_config* c, double t_end, trace* tr, path_result* r) {
  const double t0 = ht_monotonic_s();
  char err[512] = "";
  yd_plant* p = yd_create(c, err, sizeof err);
  const double t1 = ht_monotonic_s();
  if (!p) {
    snprintf(r->err, sizeof r->err, "%s", err);
    return;
  }
  tr->n = 0;
  const int rc = yd_run(p, t_end, yd_sample, tr);
  const double t2 = ht_monotonic_s();
  if (rc) {
    snprintf(r->err, sizeof r->err, "%s", yd_errmsg(p));
    yd_free(&p);
    return;
  }
  yd_stats s;
  yd_get_stats(p, &s);
  const double wall = t2 - t1;
  if (!r->ok || wall < r->wall_s) r->wall_s = wall;
  r->init_s = t1 - t0;
  r->steps = s.steps;
  r->rhs = s.rhs_evals;
  r->rhs_jac = s.rhs_evals_jac;
  r->jac = s.jac_evals;
  r->reinits = s.reinits;
  r->etf = s.err_test_fails;
  r->ncf = s.nonlin_fails;
  r->events = s.events;
  r->pavg_W = yd_time(p) > 0 ? yd_state(p)[YD_E_HYD] / yd_time(p) : 0.0;
  r->T_engine_end_K = yd_state(p)[YD_T_ENGINE];
  r->ok = 1;
  yd_free(&p);
}

static int load_config(int test, const char* dir, ht_config** out, char* name, size_t nlen,
                       char* err, size_t errlen) {
  ht_config* c = ht_config_create();
  if (!c) {
    snprintf(err, errlen, "out of memory");
    return -1;
  }
  if (test == 0) {
    snprintf(name, nlen, "default (Test 1)");
  } else {
    char path[1024];
    snprintf(path, sizeof path, "%s/test%02d.yaml", dir, test);
    if (ht_config_load_yaml(c, path, err, errlen)) {
      ht_config_free(&c);
      return -1;
    }
    snprintf(name, nlen, "test%02d", test);
  }
  *out = c;
  return 0;
}

static double ratio(const run_result* r) {
  return r->sb.ok && r->yd.ok && r->yd.wall_s > 0 ? r->sb.wall_s / r->yd.wall_s : NAN;
}

static void print_path(const char* name, const char* path, const run_result* r, const path_result* p) {
  if (!p->ok) {
    printf("%-17s %-9s FAILED: %s\n", name, path, p->err);
    return;
  }
  printf("%-17s %-9s %8.1f %8.3f %8ld %9ld %7.3f %6ld %7ld %5ld %9.2f\n", name, path, r->duration_s,
         p->wall_s, p->steps, p->rhs, r->periods > 0 ? (double)p->rhs / (double)r->periods : 0.0,
         p->jac, p->reinits, p->etf, p->wall_s / (double)(p->rhs > 0 ? p->rhs : 1) * 1e9);
}

static void json_path(FILE* f, const char* key, const run_result* r, const path_result* p) {
  fprintf(f, "      \"%s\": {\"ok\": %s", key, p->ok ? "true" : "false");
  if (p->ok)
    fprintf(f,
            ", \"wall_s\": %.6f, \"init_s\": %.6f, \"steps\": %ld, \"rhs_evals\": %ld, "
            "\"rhs_evals_jac\": %ld, \"rhs_per_period\": %.4f, \"jac_evals\": %ld, "
            "\"reinits\": %ld, \"err_test_fails\": %ld, \"nonlin_fails\": %ld, \"events\": %ld, "
            "\"wall_ns_per_rhs\": %.1f, \"pavg_W\": %.6g, \"T_engine_end_K\": %.9g",
            p->wall_s, p->init_s, p->steps, p->rhs, p->rhs_jac,
            r->periods > 0 ? (double)p->rhs / (double)r->periods : 0.0, p->jac, p->reinits, p->etf,
            p->ncf, p->events, p->wall_s / (double)(p->rhs > 0 ? p->rhs : 1) * 1e9, p->pavg_W,
            p->T_engine_end_K);
  else
    fprintf(f, ", \"error\": \"%s\"", p->err);
  fprintf(f, "}");
}

static int parse_tests(const char* s, int* tests, int* n) {
  *n = 0;
  char buf[256];
  snprintf(buf, sizeof buf, "%s", s);
  for (char* tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
    char* end;
    const long v = strtol(tok, &end, 10);
    if (*end || v < 0 || v > 10 || *n >= MAX_RUNS) return -1;
    tests[(*n)++] = (int)v;
  }
  return *n > 0 ? 0 : -1;
}

static void usage(FILE* f) {
  fprintf(f,
          "usage: ht_bench [--tests LIST] [--quick] [--duration S] [--repeat N] [--json FILE] "
          "[--examples DIR]\n"
          "  LIST: comma-separated, 0 = default configuration (Test 1), 1..10 = testNN.yaml\n");
}

int main(int argc, char** argv) {
  int tests[MAX_RUNS], ntests = 11;
  for (int i = 0; i < 11; ++i) tests[i] = i;
  const char* json = NULL;
  const char* dir = HT_BENCH_EXAMPLES_DIR;
  double duration = -1;
  int quick = 0, repeat = 1;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const int more = i + 1 < argc;
    if (!strcmp(a, "--tests") && more) {
      if (parse_tests(argv[++i], tests, &ntests)) {
        fprintf(stderr, "ht_bench: --tests %s: expected a comma-separated list of 0..10\n", argv[i]);
        return 2;
      }
    } else if (!strcmp(a, "--quick")) {
      quick = 1;
    } else if (!strcmp(a, "--duration") && more) {
      duration = atof(argv[++i]);
    } else if (!strcmp(a, "--repeat") && more) {
      repeat = atoi(argv[++i]);
      if (repeat < 1) repeat = 1;
    } else if (!strcmp(a, "--json") && more) {
      json = argv[++i];
    } else if (!strcmp(a, "--examples") && more) {
      dir = argv[++i];
    } else if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      usage(stdout);
      return 0;
    } else {
      fprintf(stderr, "ht_bench: unknown or incomplete option '%s'\n", a);
      usage(stderr);
      return 2;
    }
  }
  if (quick && duration <= 0) duration = 50.0;

  static run_result runs[MAX_RUNS];
  int failures = 0;
  trace tsb = {0}, tyd = {0};
  printf("hydrotherm %s bench: Simbody-backed world vs plain-C yardstick, CVODE BDF both%s\n",
         ht_version(), quick ? " (quick)" : "");
  printf("%-17s %-9s %8s %8s %8s %9s %7s %6s %7s %5s %9s\n", "run", "path", "sim_s", "wall_s",
         "steps", "rhs", "rhs/per", "jac", "reinit", "etf", "ns/rhs");
  for (int ti = 0; ti < ntests; ++ti) {
    run_result* r = &runs[ti];
    memset(r, 0, sizeof *r);
    r->test = tests[ti];
    ht_config* c = NULL;
    char err[512];
    if (load_config(r->test, dir, &c, r->name, sizeof r->name, err, sizeof err)) {
      fprintf(stderr, "ht_bench: %s\n", err);
      snprintf(r->sb.err, sizeof r->sb.err, "%s", err);
      snprintf(r->yd.err, sizeof r->yd.err, "%s", err);
      ++failures;
      continue;
    }
    if (duration > 0 && ht_config_set(c, "duration_s", duration, err, sizeof err)) {
      fprintf(stderr, "ht_bench: %s\n", err);
      ht_config_free(&c);
      return 2;
    }
    r->duration_s = cfg(c, "duration_s");
    const double period = cfg(c, "period_s");
    r->periods = (long)floor(r->duration_s / period + 1e-9);
    const long cap = r->periods + 2;
    if (tsb.cap < cap) {
      free(tsb.T);
      free(tyd.T);
      tsb.T = malloc(sizeof(double) * (size_t)cap);
      tyd.T = malloc(sizeof(double) * (size_t)cap);
      tsb.cap = tyd.cap = (tsb.T && tyd.T) ? cap : 0;
    }
    /* alternate the order across repeats so neither path always runs on a
     * cold cache */
    for (int k = 0; k < repeat; ++k) {
      if (k % 2 == 0) {
        run_simbody(c, r->duration_s, &tsb, &r->sb);
        run_yardstick(c, r->duration_s, &tyd, &r->yd);
      } else {
        run_yardstick(c, r->duration_s, &tyd, &r->yd);
        run_simbody(c, r->duration_s, &tsb, &r->sb);
      }
    }
    r->dTe_max_K = NAN;
    if (r->sb.ok && r->yd.ok && tsb.n == tyd.n) {
      const long n = tsb.n < tsb.cap ? tsb.n : tsb.cap;
      double d = 0;
      for (long i = 0; i < n; ++i) d = fmax(d, fabs(tsb.T[i] - tyd.T[i]));
      r->dTe_max_K = d;
    }
    failures += !r->sb.ok + !r->yd.ok;
    print_path(r->name, "simbody", r, &r->sb);
    print_path("", "yardstick", r, &r->yd);
    printf("%-17s ratio simbody/yardstick wall %.2f   max|dT_engine| %.3g K   P_avg %.2f / %.2f W\n",
           "", ratio(r), r->dTe_max_K, r->sb.pavg_W, r->yd.pavg_W);
    fflush(stdout);
    ht_config_free(&c);
  }
  free(tsb.T);
  free(tyd.T);

  /* campaign totals: tests 1..10 that ran on both paths */
  long periods = 0, rhs_sb = 0, rhs_yd = 0, steps_sb = 0, steps_yd = 0, re_sb = 0, re_yd = 0;
  double wall_sb = 0, wall_yd = 0, dTe = 0;
  int ncamp = 0;
  for (int ti = 0; ti < ntests; ++ti) {
    const run_result* r = &runs[ti];
    if (r->test == 0 || !r->sb.ok || !r->yd.ok) continue;
    ++ncamp;
    periods += r->periods;
    rhs_sb += r->sb.rhs;
    rhs_yd += r->yd.rhs;
    steps_sb += r->sb.steps;
    steps_yd += r->yd.steps;
    re_sb += r->sb.reinits;
    re_yd += r->yd.reinits;
    wall_sb += r->sb.wall_s;
    wall_yd += r->yd.wall_s;
    dTe = fmax(dTe, r->dTe_max_K);
  }
  if (ncamp > 0) {
    printf("campaign (%d runs, %ld periods): simbody %.3f s, %ld steps, %.3f rhs/period, %ld reinits; "
           "yardstick %.3f s, %ld steps, %.3f rhs/period, %ld reinits; ratio %.2f; max|dT_engine| %.3g K\n",
           ncamp, periods, wall_sb, steps_sb, (double)rhs_sb / (double)periods, re_sb, wall_yd,
           steps_yd, (double)rhs_yd / (double)periods, re_yd, wall_yd > 0 ? wall_sb / wall_yd : NAN,
           dTe);
  }

  if (json) {
    FILE* f = fopen(json, "w");
    if (!f) {
      fprintf(stderr, "ht_bench: cannot write %s\n", json);
      return 1;
    }
    fprintf(f, "{\n  \"hydrotherm\": \"%s\",\n  \"quick\": %s,\n  \"repeat\": %d,\n  \"runs\": [\n",
            ht_version(), quick ? "true" : "false", repeat);
    for (int ti = 0; ti < ntests; ++ti) {
      const run_result* r = &runs[ti];
      fprintf(f, "    {\"name\": \"%s\", \"test\": %d, \"duration_s\": %.9g, \"periods\": %ld,\n",
              r->name, r->test, r->duration_s, r->periods);
      json_path(f, "simbody", r, &r->sb);
      fprintf(f, ",\n");
      json_path(f, "yardstick", r, &r->yd);
      const double q = ratio(r);
      fprintf(f, ",\n      \"ratio_wall\": ");
      if (isfinite(q)) fprintf(f, "%.4f", q); else fprintf(f, "null");
      fprintf(f, ", \"max_dT_engine_K\": ");
      if (isfinite(r->dTe_max_K)) fprintf(f, "%.6g", r->dTe_max_K); else fprintf(f, "null");
      fprintf(f, "}%s\n", ti + 1 < ntests ? "," : "");
    }
    fprintf(f, "  ],\n  \"campaign\": ");
    if (ncamp > 0)
      fprintf(f,
              "{\"runs\": %d, \"periods\": %ld, \"simbody\": {\"wall_s\": %.6f, \"steps\": %ld, "
              "\"rhs_evals\": %ld, \"rhs_per_period\": %.4f, \"reinits\": %ld}, \"yardstick\": "
              "{\"wall_s\": %.6f, \"steps\": %ld, \"rhs_evals\": %ld, \"rhs_per_period\": %.4f, "
              "\"reinits\": %ld}, \"ratio_wall\": %.4f, \"max_dT_engine_K\": %.6g}\n",
              ncamp, periods, wall_sb, steps_sb, rhs_sb, (double)rhs_sb / (double)periods, re_sb,
              wall_yd, steps_yd, rhs_yd, (double)rhs_yd / (double)periods, re_yd,
              wall_yd > 0 ? wall_sb / wall_yd : 0.0, dTe);
    else
      fprintf(f, "null\n");
    fprintf(f, "}\n");
    fclose(f);
  }
  return failures ? 1 : 0;
}
