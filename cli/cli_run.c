/* cli_run.c -- `hydrotherm run`: one scenario from file (or the built-in
 * Test 1) to a results CSV, metrics on stdout and an optional metrics JSON.
 *
 * Flow: configuration (defaults, YAML file, --set in order) -> world ->
 * ht_bench_build -> run options (rtol, atol_scale, reinit_du_V keys and
 * --integrator) -> ht_world_init -> ht_world_run with a sample callback that
 * writes one CSV row per controller sample.  Bad input is found before any
 * file is created; the CSV is written to a temporary file and renamed at the
 * end, also after a solver failure (the rows computed so far are kept).
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/*------------------------------------------------------------- output files */

int cli_file_open(cli_file* a, const char* path) {
  memset(a, 0, sizeof *a);
  if (!path || !*path || strlen(path) >= sizeof a->path) {
    cli_error("output file '%s': expected a file name shorter than %zu characters",
              path ? path : "", sizeof a->path);
    return -1;
  }
  snprintf(a->path, sizeof a->path, "%s", path);
  snprintf(a->tmp, sizeof a->tmp, "%s.tmp.XXXXXX", path);
  const int fd = mkstemp(a->tmp);
  if (fd < 0) {
    cli_error("cannot create '%s': %s", path, strerror(errno));
    return -1;
  }
  /* mkstemp makes the file 0600; give it the mode fopen would have */
  const mode_t mask = umask(0);
  umask(mask);
  if (fchmod(fd, 0666 & ~mask) != 0) {
    /* not fatal: the file is still ours and readable by us */
  }
  a->f = fdopen(fd, "w");
  if (!a->f) {
    cli_error("cannot create '%s': %s", path, strerror(errno));
    close(fd);
    unlink(a->tmp);
    return -1;
  }
  return 0;
}

int cli_file_commit(cli_file* a) {
  if (!a->f) return -1;
  const int bad = ferror(a->f);
  const int closed = fclose(a->f);
  a->f = NULL;
  if (bad || closed != 0) {
    cli_error("writing '%s' failed: %s", a->path, strerror(errno));
    unlink(a->tmp);
    return -1;
  }
  if (rename(a->tmp, a->path) != 0) {
    cli_error("cannot rename '%s' to '%s': %s", a->tmp, a->path, strerror(errno));
    unlink(a->tmp);
    return -1;
  }
  return 0;
}

void cli_file_abort(cli_file* a) {
  if (!a->f) return;
  fclose(a->f);
  a->f = NULL;
  unlink(a->tmp);
}

/*------------------------------------------------------------- the CSV rows */

/* Columns every results file has first, in this order (issue 2). */
static const char* const k_columns[] = {
    "t_s",      "T_engine_K",    "T_radiator_K",   "T_ref_K",   "fan_rpm",
    "pump_rpm", "p_load_fan_Pa", "p_load_pump_Pa", "q_fan_m3s", "q_pump_m3s",
    "power_W",  "u_fan_V",       "u_pump_V",       "Q_in_W"};
#define NCOLUMNS ((int)(sizeof k_columns / sizeof k_columns[0]))

enum { COL_TIME = -1, COL_POWER_SUM = -2, COL_NAN = -3 };

typedef struct csv_writer {
  FILE* f;
  int ncol;
  int* src;        /* signal index per column, or COL_*                  */
  int i_power_fan; /* for COL_POWER_SUM                                  */
  int i_power_pump;
  int i_T_engine; /* for the progress line (-1: none)                   */
  long every;     /* write every n-th sample                            */
  long count;     /* samples seen                                       */
  long rows;      /* rows written                                       */
  int failed;     /* a write failed                                     */
  int stopped;    /* interrupted                                        */
  /* progress */
  int progress;
  const char* label;
  double duration_s;
  struct timespec last;
} csv_writer;

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* Chooses the columns: the required ones, then every other signal. */
static int csv_columns(csv_writer* c, const ht_world* w) {
  const int ns = ht_world_signal_count(w);
  c->src = malloc(sizeof(int) * (size_t)(NCOLUMNS + (ns > 0 ? ns : 0)));
  if (!c->src) return -1;
  c->i_power_fan = ht_world_signal_index(w, "power_fan_W");
  c->i_power_pump = ht_world_signal_index(w, "power_pump_W");
  c->i_T_engine = ht_world_signal_index(w, "T_engine_K");
  c->ncol = 0;
  for (int k = 0; k < NCOLUMNS; ++k) {
    int i = ht_world_signal_index(w, k_columns[k]);
    if (i < 0) {
      if (strcmp(k_columns[k], "t_s") == 0)
        i = COL_TIME;
      else if (strcmp(k_columns[k], "power_W") == 0 && c->i_power_fan >= 0 && c->i_power_pump >= 0)
        i = COL_POWER_SUM;
      else {
        fprintf(stderr, "hydrotherm: warning: the world has no signal '%s'; its column is nan\n",
                k_columns[k]);
        i = COL_NAN;
      }
    }
    c->src[c->ncol++] = i;
  }
  for (int i = 0; i < ns; ++i) {
    int dup = 0;
    for (int k = 0; k < NCOLUMNS && !dup; ++k) dup = c->src[k] == i;
    if (!dup) c->src[c->ncol++] = i;
  }
  return 0;
}

static void csv_header(csv_writer* c, const ht_world* w) {
  for (int k = 0; k < c->ncol; ++k) {
    const char* name = k < NCOLUMNS ? k_columns[k] : ht_world_signal_name(w, c->src[k]);
    fprintf(c->f, "%s%s", k ? "," : "", name ? name : "?");
  }
  fputc('\n', c->f);
}

/* Writes v with 10 significant digits, as "%.10g" would but several times
 * faster (a results file has millions of values); the last digit may differ
 * from printf's by one where two roundings meet.  Returns the length. */
static int format_double(char* buf, size_t n, double v) {
  static const double k_pow10[] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
  const double a = fabs(v);
  if (v == 0.0) return snprintf(buf, n, "0");
  if (!isfinite(v) || a < 1e-4 || a >= 1e10) return snprintf(buf, n, "%.10g", v);
  int e = (int)floor(log10(a));
  const int k = 9 - e; /* scale to a 10-digit integer */
  long long m = llround(k >= 0 ? a * k_pow10[k] : a / k_pow10[-k]);
  if (m >= 10000000000LL) { /* rounded up to 11 digits */
    m /= 10;
    ++e;
  } else if (m < 1000000000LL) { /* log10 rounded up */
    m = llround(k + 1 >= 0 ? a * k_pow10[k + 1] : a / k_pow10[-(k + 1)]);
    --e;
  }
  char d[11];
  for (int i = 9; i >= 0; --i) {
    d[i] = (char)('0' + m % 10);
    m /= 10;
  }
  int nd = 10;
  while (nd > 1 && d[nd - 1] == '0') --nd; /* significant digits left */
  char* p = buf;
  if (v < 0) *p++ = '-';
  if (e >= 0) {
    for (int i = 0; i <= e; ++i) *p++ = i < nd ? d[i] : '0';
    if (nd > e + 1) {
      *p++ = '.';
      for (int i = e + 1; i < nd; ++i) *p++ = d[i];
    }
  } else {
    *p++ = '0';
    *p++ = '.';
    for (int i = 0; i < -e - 1; ++i) *p++ = '0';
    for (int i = 0; i < nd; ++i) *p++ = d[i];
  }
  *p = '\0';
  return (int)(p - buf);
}

static void csv_row(csv_writer* c, const ht_world* w) {
  char buf[32];
  for (int k = 0; k < c->ncol; ++k) {
    double v;
    switch (c->src[k]) {
    case COL_TIME: v = ht_world_time(w); break;
    case COL_POWER_SUM:
      v = ht_world_signal(w, c->i_power_fan) + ht_world_signal(w, c->i_power_pump);
      break;
    case COL_NAN: v = NAN; break;
    default: v = ht_world_signal(w, c->src[k]); break;
    }
    const int n = format_double(buf, sizeof buf, v);
    if (k) fputc(',', c->f);
    fwrite(buf, 1, (size_t)n, c->f);
  }
  fputc('\n', c->f);
  c->rows++;
}

static void progress(csv_writer* c, const ht_world* w, int final) {
  const double t = ht_world_time(w);
  const double Te = c->i_T_engine >= 0 ? ht_world_signal(w, c->i_T_engine) : NAN;
  if (final)
    fputs("\r\033[K", stderr);
  else
    fprintf(stderr, "\r\033[K%s%st = %.0f / %.0f s (%.0f %%)  T_engine = %.2f K",
            c->label ? c->label : "", c->label ? ": " : "", t, c->duration_s,
            c->duration_s > 0 ? 100.0 * t / c->duration_s : 100.0, Te);
  fflush(stderr);
}

/* Called by ht_world_run after every controller sample (and at t = 0). */
static int on_sample(ht_world* w, void* user) {
  csv_writer* c = user;
  if (c->count++ % c->every == 0) {
    csv_row(c, w);
    if (ferror(c->f)) {
      c->failed = 1;
      return 1;
    }
  }
  if (cli_interrupted()) {
    c->stopped = 1;
    return 1;
  }
  if (c->progress && (c->count & 255) == 0) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    const double dt =
        (double)(t.tv_sec - c->last.tv_sec) + 1e-9 * (double)(t.tv_nsec - c->last.tv_nsec);
    if (dt > 0.2) {
      c->last = t;
      progress(c, w, 0);
    }
  }
  return 0;
}

/*------------------------------------------------------------- one scenario */

/* 0 when the directory of path exists and is writable; reports, -1. */
static int dir_writable(const char* path) {
  char dir[4096];
  const char* slash = strrchr(path, '/');
  if (!slash) {
    snprintf(dir, sizeof dir, ".");
  } else {
    const size_t n = slash == path ? 1 : (size_t)(slash - path);
    if (n >= sizeof dir) {
      cli_error("'%s': path too long", path);
      return -1;
    }
    memcpy(dir, path, n);
    dir[n] = '\0';
  }
  if (access(dir, W_OK) != 0) {
    cli_error("cannot write '%s': %s: %s", path, dir, strerror(errno));
    return -1;
  }
  return 0;
}

/* Exit status for a failing library call while building a world. */
static int status_of(int code) {
  return (code == HT_EINVAL || code == HT_ENOTFOUND || code == HT_EPARSE) ? CLI_BADINPUT
                                                                          : CLI_FAILED;
}

static int apply_sets(ht_config* cfg, const char* const* sets, int nsets) {
  for (int i = 0; i < nsets; ++i) {
    char err[512];
    if (ht_config_set_arg(cfg, sets[i], err, sizeof err) != HT_OK) {
      /* config.c may start with "KEY: " or "--set 'ARG': ": say it once */
      const char* eq = strchr(sets[i], '=');
      const size_t kl = eq ? (size_t)(eq - sets[i]) : 0;
      const char* m = err;
      if (kl && strncmp(err, sets[i], kl) == 0 && err[kl] == ':' && err[kl + 1] == ' ')
        m = err + kl + 2;
      if (strncmp(err, "--set", 5) == 0)
        cli_error("%s", err);
      else
        cli_error("--set %s: %s", sets[i], m);
      return -1;
    }
  }
  return 0;
}

int cli_check_sets(const char* const* sets, int nsets) {
  ht_config* cfg = ht_config_create();
  if (!cfg) {
    cli_error("out of memory");
    return CLI_FAILED;
  }
  const int rc = apply_sets(cfg, sets, nsets) ? CLI_BADINPUT : CLI_OK;
  ht_config_free(&cfg);
  return rc;
}

/* Builds the configuration of a spec; CLI_OK or CLI_BADINPUT (reported). */
static int make_config(const cli_run_spec* spec, ht_config** out) {
  ht_config* cfg = ht_config_create();
  if (!cfg) {
    cli_error("out of memory");
    return CLI_FAILED;
  }
  if (spec->yaml_path) {
    char err[1024];
    const int rc = ht_config_load_yaml(cfg, spec->yaml_path, err, sizeof err);
    if (rc != HT_OK) {
      cli_error("%s", err[0] ? err : ht_code_name(rc));
      ht_config_free(&cfg);
      return CLI_BADINPUT;
    }
  }
  if (apply_sets(cfg, spec->sets, spec->nsets)) {
    ht_config_free(&cfg);
    return CLI_BADINPUT;
  }
  *out = cfg;
  return CLI_OK;
}

static double config_value(const ht_config* cfg, const char* key, double def) {
  double v;
  return ht_config_get(cfg, key, &v) == HT_OK ? v : def;
}

int cli_run_scenario(const cli_run_spec* spec, cli_run_result* res) {
  memset(res, 0, sizeof *res);
  ht_run_options opts;
  ht_run_options_default(&opts);
  if (spec->integrator && ht_integrator_from_name(spec->integrator, &opts.integrator) != HT_OK) {
    cli_error("--integrator '%s': expected cvode, rkm or cpodes", spec->integrator);
    return CLI_BADINPUT;
  }

  ht_config* cfg = NULL;
  int status = make_config(spec, &cfg);
  if (status != CLI_OK) return status;
  if (spec->yaml_path)
    snprintf(res->name, sizeof res->name, "%s", ht_config_name(cfg));
  else
    snprintf(res->name, sizeof res->name, "built-in Test 1");
  res->duration_s = config_value(cfg, "duration_s", 0.0);
  opts.rtol = config_value(cfg, "rtol", opts.rtol);
  opts.atol_scale = config_value(cfg, "atol_scale", opts.atol_scale);
  opts.reinit_du_V = config_value(cfg, "reinit_du_V", opts.reinit_du_V);

  if (dir_writable(spec->csv_path)) {
    ht_config_free(&cfg);
    return CLI_BADINPUT;
  }
  ht_world* w = ht_world_create();
  if (!w) {
    cli_error("out of memory");
    ht_config_free(&cfg);
    return CLI_FAILED;
  }
  const char* where = spec->yaml_path ? spec->yaml_path : "built-in Test 1";
  int rc = ht_bench_build(w, cfg, NULL);
  ht_config_free(&cfg);
  if (rc != HT_OK) {
    cli_error("%s: building the bench failed: %s (%s)", where, ht_world_errmsg(w),
              ht_code_name(rc));
    ht_world_free(&w);
    return status_of(rc);
  }
  const double wall0 = now_s();
  rc = ht_world_init(w, &opts);
  if (rc != HT_OK) {
    cli_error("%s: initialization failed: %s (%s)", where, ht_world_errmsg(w), ht_code_name(rc));
    ht_world_free(&w);
    return status_of(rc);
  }

  /* Inputs are good: now create the output. */
  cli_file out;
  if (cli_file_open(&out, spec->csv_path)) {
    ht_world_free(&w);
    return CLI_BADINPUT;
  }
  setvbuf(out.f, NULL, _IOFBF, 1 << 16);
  csv_writer c = {.f = out.f,
                  .every = spec->every > 0 ? spec->every : 1,
                  .label = spec->label,
                  .duration_s = res->duration_s};
  c.progress = !spec->quiet && isatty(fileno(stderr));
  clock_gettime(CLOCK_MONOTONIC, &c.last);
  if (csv_columns(&c, w)) {
    cli_error("out of memory");
    cli_file_abort(&out);
    ht_world_free(&w);
    return CLI_FAILED;
  }
  csv_header(&c, w);

  rc = ht_world_run(w, res->duration_s, on_sample, &c);
  if (c.progress) progress(&c, w, 1);
  res->wall_s = now_s() - wall0;
  res->t_end_s = ht_world_time(w);
  res->rows = c.rows;
  status = CLI_OK;
  if (rc != HT_OK) {
    cli_error("%s: run failed at t = %g s: %s (%s)", where, res->t_end_s, ht_world_errmsg(w),
              ht_code_name(rc));
    status = CLI_FAILED;
  } else if (c.failed) {
    cli_error("writing '%s' failed at t = %g s: %s", spec->csv_path, res->t_end_s, strerror(errno));
    status = CLI_FAILED;
  } else if (c.stopped) {
    cli_error("%s: interrupted at t = %g s; the results so far are in '%s'", where, res->t_end_s,
              spec->csv_path);
    status = CLI_FAILED;
  }
  if (ht_world_get_metrics(w, &res->metrics) == HT_OK &&
      ht_world_get_stats(w, &res->stats) == HT_OK)
    res->have_metrics = 1;
  free(c.src);
  ht_world_free(&w);
  if (cli_file_commit(&out)) status = CLI_FAILED;
  return status;
}

void cli_write_metrics_json(FILE* f, const cli_run_result* r, const char* in) {
  const ht_metrics* m = &r->metrics;
  const ht_stats* s = &r->stats;
  fprintf(f, "{\n%s  \"name\": ", in);
  cli_json_string(f, r->name);
  fprintf(f, ",\n%s  \"duration_s\": ", in);
  cli_json_number(f, r->duration_s);
  fprintf(f, ",\n%s  \"t_end_s\": ", in);
  cli_json_number(f, r->t_end_s);
  const double nan = NAN;
  const struct {
    const char* k;
    double v;
  } d[] = {{"ess_K", r->have_metrics ? m->ess_K : nan},
           {"emax_K", r->have_metrics ? m->emax_K : nan},
           {"pavg_W", r->have_metrics ? m->pavg_W : nan},
           {"t_reach_s", r->have_metrics ? m->t_reach_s : nan},
           {"E_in_J", r->have_metrics ? m->E_in_J : nan},
           {"E_air_J", r->have_metrics ? m->E_air_J : nan},
           {"E_out_J", r->have_metrics ? m->E_out_J : nan},
           {"E_stored_J", r->have_metrics ? m->E_stored_J : nan}};
  for (size_t i = 0; i < sizeof d / sizeof d[0]; ++i) {
    fprintf(f, ",\n%s  \"%s\": ", in, d[i].k);
    cli_json_number(f, d[i].v);
  }
  const struct {
    const char* k;
    long v;
  } n[] = {{"steps", s->steps},
           {"rhs_evals", s->rhs_evals},
           {"jac_evals", s->jac_evals},
           {"events", s->events},
           {"err_test_fails", s->err_test_fails},
           {"nonlin_fails", s->nonlin_fails},
           {"reinits", s->reinits}};
  for (size_t i = 0; i < sizeof n / sizeof n[0]; ++i) {
    if (r->have_metrics)
      fprintf(f, ",\n%s  \"%s\": %ld", in, n[i].k, n[i].v);
    else
      fprintf(f, ",\n%s  \"%s\": null", in, n[i].k);
  }
  fprintf(f, ",\n%s  \"wall_s\": ", in);
  cli_json_number(f, r->wall_s);
  fprintf(f, "\n%s}", in);
}

/*------------------------------------------------------------ the command */

static void run_usage(FILE* f) {
  fputs(
      "usage: hydrotherm run [FILE.yaml] [OPTIONS]\n"
      "\n"
      "Runs one scenario.  Without FILE it runs thesis Test 1 (fixed 322 K reference,\n"
      "12 kW, 2000 s, servo valves, PID) on the built-in defaults.\n"
      "\n"
      "options:\n"
      "  --set KEY=VALUE        override a parameter or scenario key (SI units, see\n"
      "                         'hydrotherm params'); repeatable, applied in order after\n"
      "                         the file, e.g. --set duration_s=400\n"
      "  --out FILE             results CSV, one row per controller sample\n"
      "                         (default: results.csv)\n"
      "  --metrics-json FILE    also write the metrics as JSON (default: none)\n"
      "  --integrator NAME      cvode (BDF, default) | rkm (Simbody RungeKuttaMerson)\n"
      "                         | cpodes (Simbody CPodes)\n"
      "  --every N              write every N-th controller sample (default: 1)\n"
      "  -q, --quiet            no progress line (it is shown only on a terminal)\n"
      "  -h, --help             this help\n"
      "\n"
      "The CSV starts with t_s, T_engine_K, T_radiator_K, T_ref_K, fan_rpm, pump_rpm,\n"
      "p_load_fan_Pa, p_load_pump_Pa, q_fan_m3s, q_pump_m3s, power_W, u_fan_V,\n"
      "u_pump_V, Q_in_W, then every other signal of the world.  Metrics (Table 4.3):\n"
      "ess_K (max |T_engine - T_ref| over the last quarter), emax_K (max error after\n"
      "the engine first reaches the reference), pavg_W (average hydraulic power), and\n"
      "the solver counts steps, rhs_evals, jac_evals, events.\n"
      "\n"
      "exit status: 0 success; 1 the run failed (the rows computed so far are kept);\n"
      "2 bad input (nothing is written).\n",
      f);
}

static void print_metrics(const cli_run_spec* spec, const cli_run_result* r) {
  printf("%s: %g s simulated in %.2f s wall (%s)\n", r->name, r->t_end_s, r->wall_s,
         spec->integrator ? spec->integrator : "cvode");
  if (!r->have_metrics) {
    printf("  (no metrics)\n");
    return;
  }
  const ht_metrics* m = &r->metrics;
  const ht_stats* s = &r->stats;
  printf("  ess_K    %10.4f  K   steady-state error (max over the last quarter)\n", m->ess_K);
  printf("  emax_K   %10.4f  K   max error after reaching the reference", m->emax_K);
  if (m->t_reach_s >= 0)
    printf(" (at t = %.1f s)\n", m->t_reach_s);
  else
    printf(" (never reached)\n");
  printf("  pavg_W   %10.3f  W   average hydraulic power\n", m->pavg_W);
  printf("  steps %ld  rhs_evals %ld  jac_evals %ld  events %ld  err_test_fails %ld  reinits %ld\n",
         s->steps, s->rhs_evals, s->jac_evals, s->events, s->err_test_fails, s->reinits);
  if (s->events > 0)
    printf("  rhs_evals per controller period %.2f\n", (double)s->rhs_evals / (double)s->events);
  printf("  results: %s (%ld rows)\n", spec->csv_path, r->rows);
}

static void write_metrics(FILE* f, const cli_run_result* r) {
  cli_write_metrics_json(f, r, "");
  fputc('\n', f);
}

int cmd_run(int argc, char** argv) {
  cli_run_spec spec = {.csv_path = "results.csv", .every = 1};
  const char* metrics_path = NULL;
  const char** sets = malloc(sizeof(char*) * (size_t)(argc > 0 ? argc : 1));
  if (!sets) {
    cli_error("out of memory");
    return CLI_FAILED;
  }
  int nsets = 0, status = CLI_OK;
  for (int i = 1; i < argc && status == CLI_OK; ++i) {
    const char* a = argv[i];
    const char* v = NULL;
    int m;
    if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
      run_usage(stdout);
      free(sets);
      return CLI_OK;
    } else if (strcmp(a, "-q") == 0 || strcmp(a, "--quiet") == 0) {
      spec.quiet = 1;
    } else if ((m = cli_opt_value(argc, argv, &i, "--set", &v)) != 0) {
      if (m < 0)
        status = CLI_BADINPUT;
      else
        sets[nsets++] = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--out", &v)) != 0) {
      if (m < 0)
        status = CLI_BADINPUT;
      else
        spec.csv_path = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--metrics-json", &v)) != 0) {
      if (m < 0)
        status = CLI_BADINPUT;
      else
        metrics_path = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--integrator", &v)) != 0) {
      if (m < 0)
        status = CLI_BADINPUT;
      else
        spec.integrator = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--every", &v)) != 0) {
      if (m < 0 || cli_parse_count("--every", v, 1, 1000000000L, &spec.every))
        status = CLI_BADINPUT;
    } else if (a[0] == '-' && a[1] != '\0') {
      cli_error("run: unknown option '%s' (see 'hydrotherm run --help')", a);
      status = CLI_BADINPUT;
    } else if (spec.yaml_path) {
      cli_error("run: more than one scenario file ('%s' and '%s'): expected one", spec.yaml_path,
                a);
      status = CLI_BADINPUT;
    } else {
      spec.yaml_path = a;
    }
  }
  if (status != CLI_OK) {
    free(sets);
    return status;
  }
  spec.sets = sets;
  spec.nsets = nsets;

  /* a metrics path in a missing or read-only directory is bad input, found
   * before the run; the file itself is written (temp + rename) after it */
  if (metrics_path && dir_writable(metrics_path) != 0) {
    free(sets);
    return CLI_BADINPUT;
  }
  cli_run_result r;
  status = cli_run_scenario(&spec, &r);
  if (status == CLI_BADINPUT) {
    free(sets);
    return status;
  }
  print_metrics(&spec, &r);
  cli_file mf;
  if (metrics_path) {
    if (cli_file_open(&mf, metrics_path) == 0) {
      write_metrics(mf.f, &r);
      if (cli_file_commit(&mf)) status = CLI_FAILED;
    } else {
      status = CLI_FAILED;
    }
  }
  free(sets);
  return status;
}
