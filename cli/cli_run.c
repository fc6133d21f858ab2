/* cli_run.c -- `hydrotherm run`: one scenario from file (or the built-in
 * Test 1) to a results CSV, metrics on stdout and an optional metrics JSON.
 *
 * Flow: options -> configuration (defaults, YAML file, --params, --set in
 * order) -> the output checks -> one library call, ht_run_config, into the
 * sinks of the results files, the progress line and the metrics JSON
 * (hydrotherm_run.h: the world, its law, the columns, the rows, the end
 * state, the size limit) -> the metrics on stdout and the figure.  Bad input
 * is found before any file is created; the results are written under a
 * temporary name and renamed at the end, also after a solver failure (the
 * rows computed so far are kept).
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "cli_view.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

/*------------------------------------------------------------- output files */

int cli_output_ok(const char* path, int allow_stream) {
  char target[4096], err[1024];
  int stream = 0;
  if (ht_output_resolve(path, allow_stream, target, sizeof target, &stream, err, sizeof err) !=
      HT_OK) {
    cli_error("%s", err);
    return -1;
  }
  return 0;
}

int cli_file_open(cli_file* a, const char* path) { return cli_file_open_as(a, path, NULL, NULL); }

int cli_file_open_as(cli_file* a, const char* path, const char* what, const char* exts) {
  char err[1024];
  if (ht_outfile_open(a, path, what, exts, HT_OUT_STREAM, err, sizeof err) != HT_OK) {
    cli_error("%s", err);
    return -1;
  }
  return 0;
}

int cli_file_commit(cli_file* a) {
  char err[1024];
  if (ht_outfile_commit(a, err, sizeof err) != HT_OK) {
    cli_error("%s", err);
    return -1;
  }
  return 0;
}

void cli_file_abort(cli_file* a) { ht_outfile_abort(a); }

/*------------------------------------------------------------- the run's hooks */

/* main.c's one signal policy: every stopping signal sets cli_interrupted. */
/* run --view: the live sink copies each sample into the view's ring */
typedef struct run_live {
  cli_view* cv;
  int ready;
  int i[12]; /* t_s T_engine_K T_ref_K T_radiator_K fan_rpm pump_rpm u_fan_V u_pump_V duty_fan duty_pump Q_in_W power_W */
} run_live;

static int on_live(const ht_run_columns* c, const double* v, void* user) {
  run_live* L = user;
  static const char* const want[12] = {"t_s", "T_engine_K", "T_ref_K", "T_radiator_K", "fan_rpm", "pump_rpm",
                                       "u_fan_V", "u_pump_V", "duty_fan", "duty_pump", "Q_in_W", "power_W"};
  if (!L->ready) {
    for (int k = 0; k < 12; ++k) {
      L->i[k] = -1;
      for (int j = 0; j < c->ncol; ++j)
        if (strcmp(c->names[j], want[k]) == 0) L->i[k] = j;
    }
    L->ready = 1;
  }
  double x[12];
  for (int k = 0; k < 12; ++k) x[k] = L->i[k] >= 0 ? v[L->i[k]] : NAN;
  const ht_view_sample s = {.t_s = x[0], .T_engine_K = x[1], .T_ref_K = x[2], .T_radiator_K = x[3],
                            .fan_rpm = x[4], .pump_rpm = x[5], .u_fan_V = x[6], .u_pump_V = x[7],
                            .duty_fan = x[8], .duty_pump = x[9], .Q_heater_W = x[10], .P_hyd_W = x[11],
                            .late_us = NAN, .overruns = NAN, .flags = 0, .coils = 0};
  cli_view_push(L->cv, &s);
  return 0;
}

static int run_stop(void* user) {
  (void)user;
  return cli_interrupted();
}

static void run_warn(const char* msg, void* user) {
  (void)user;
  fprintf(stderr, "hydrotherm: warning: %s\n", msg);
}

/* The progress line: simulated time, percent, real-time factor, time left;
 * only on a terminal, once the run has taken a second. */
typedef struct progress_line {
  const char* label;
  double duration_s;
  int shown; /* the line is on the terminal */
} progress_line;

static void on_progress(double t, double fraction, double rtf, int final, void* user) {
  progress_line* p = user;
  if (final) {
    if (p->shown) fputs("\r\033[K", stderr);
    fflush(stderr);
    return;
  }
  const double left = rtf > 0 ? (p->duration_s - t) / rtf : NAN;
  char eta[32];
  cli_format_duration(eta, sizeof eta, left);
  fprintf(stderr, "\r\033[K%s%st = %.0f / %.0f s (%3.0f %%)  %.0fx real time  %s left",
          p->label ? p->label : "", p->label ? ": " : "", t, p->duration_s, 100.0 * fraction, rtf,
          eta);
  fflush(stderr);
  p->shown = 1;
}

/*------------------------------------------------------------- one scenario */

int cli_dir_writable(const char* path) {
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

static int apply_sets_as(ht_config* cfg, const char* const* sets, int nsets, const char* opt) {
  const size_t ol = strlen(opt);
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
        cli_error("%s%s", opt, err + 5);
      else
        cli_error("%.*s %s: %s", (int)ol, opt, sets[i], m);
      return -1;
    }
  }
  return 0;
}

static int apply_sets(ht_config* cfg, const char* const* sets, int nsets) {
  return apply_sets_as(cfg, sets, nsets, "--set");
}

void cli_param_set(char* out, size_t n, const char* params_path, const char* const* sets,
                   int nsets) {
  size_t off = (size_t)snprintf(out, n, "thesis bench");
  if (params_path && off < n) off += (size_t)snprintf(out + off, n - off, " + --params %s", params_path);
  for (int k = 0; k < nsets && off < n; ++k)
    off += (size_t)snprintf(out + off, n - off, "%s%s", k ? " " : " + --set ", sets[k]);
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

int cli_run_make_config(const cli_run_spec* spec, ht_config** out) {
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
  if (spec->params_path) {
    char err[1024];
    const int rc = ht_config_load_params(cfg, spec->params_path, err, sizeof err);
    if (rc != HT_OK) {
      cli_error("%s: %s", spec->params_opt ? spec->params_opt : "--params", err[0] ? err : ht_code_name(rc));
      ht_config_free(&cfg);
      return CLI_BADINPUT;
    }
  }
  if (apply_sets_as(cfg, spec->sets, spec->nsets, spec->set_opt ? spec->set_opt : "--set")) {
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
  const char* paths[2] = {spec->csv_path, spec->mat_path};
  if (!paths[0] && !paths[1]) {
    cli_error("run: no results file to write");
    return CLI_BADINPUT;
  }
  if (spec->mat_path && !ht_results_have_mat()) {
    cli_error("--out '%s': this build has no MAT-file support (libmatio); write a .csv",
              spec->mat_path);
    return CLI_BADINPUT;
  }
  if (spec->plot_path && (!spec->csv_path || cli_check_figure_path(spec->plot_path)))
    return CLI_BADINPUT;

  ht_config* cfg = NULL;
  int status = CLI_OK;
  if (spec->cfg) {
    if (!(cfg = ht_config_clone(spec->cfg))) {
      cli_error("out of memory");
      return CLI_FAILED;
    }
  } else {
    status = cli_run_make_config(spec, &cfg);
  }
  if (status != CLI_OK) return status;
  snprintf(res->name, sizeof res->name, "%s", ht_config_name(cfg)); /* a file's, or HT_BUILTIN_SCENARIO */
  res->duration_s = config_value(cfg, "duration_s", 0.0);
  for (int j = 0; j < 2; ++j)
    if (paths[j] && cli_output_ok(paths[j], j == 0)) {
      ht_config_free(&cfg);
      return CLI_BADINPUT;
    }

  /* the sinks: the results files (formatted on writer threads), the
   * progress line, the metrics JSON */
  ht_sink* sinks[5] = {NULL, NULL, NULL, NULL, NULL};
  run_live live = {.cv = spec->view};
  int n = 0, i_file[2] = {-1, -1};
  progress_line pl = {.label = spec->label, .duration_s = res->duration_s};
  int oom = 0;
  for (int j = 0; j < 2; ++j) {
    if (!paths[j]) continue;
    ht_sink_results_options o = HT_SINK_RESULTS_OPTIONS_INIT;
    o.compress = j == 1 && spec->compress;
    o.force = spec->force;
    i_file[j] = n;
    oom |= !(sinks[n++] = ht_sink_results(paths[j], &o));
  }
  if (!spec->quiet && isatty(fileno(stderr)))
    oom |= !(sinks[n++] = ht_sink_progress(on_progress, &pl, 0.2, 1.0));
  if (spec->metrics_path) oom |= !(sinks[n++] = ht_sink_metrics(spec->metrics_path));
  if (spec->view) oom |= !(sinks[n++] = ht_sink_live(on_live, &live, 1));
  const char* where = spec->yaml_path ? spec->yaml_path : HT_BUILTIN_SCENARIO;
  /* the outputs' header: the files with their hashes, the --set list */
  ht_run_meta meta;
  {
    char err[1024];
    const cli_design_opts* d = spec->design_opts;
    if (ht_run_meta_inputs(&meta, "results", spec->yaml_path, spec->params_path, spec->sets,
                           spec->nsets, err, sizeof err) != HT_OK ||
        (d && ht_run_meta_design(&meta, d->params, d->sets.v, d->sets.n, err, sizeof err) !=
                  HT_OK)) {
      cli_error("%s", err);
      ht_config_free(&cfg);
      for (int j = 0; j < n; ++j) ht_sink_free(&sinks[j]);
      return CLI_BADINPUT;
    }
  }
  ht_run_result rr;
  if (!oom) {
    const ht_run_spec rs = {.name = res->name,
                            .where = where,
                            .integrator = spec->integrator,
                            .every = spec->every > 0 ? spec->every : 1,
                            .stop = run_stop,
                            .warn = run_warn,
                            .design = spec->design,
                            .meta = &meta};
    ht_run_config(cfg, &rs, sinks, n, &rr);
  }
  if (oom) {
    cli_error("out of memory");
    for (int j = 0; j < n; ++j) ht_sink_free(&sinks[j]);
    ht_config_free(&cfg);
    return CLI_FAILED;
  }
  res->run = rr;
  if (!rr.started) {
    /* refused before anything ran (bad input: nothing is written) */
    cli_error("%s", rr.err);
    for (int j = 0; j < n; ++j) ht_sink_free(&sinks[j]);
    ht_config_free(&cfg);
    if (rr.failed_sink >= 0) return rr.status == HT_ENOMEM ? CLI_FAILED : CLI_BADINPUT;
    return status_of(rr.status);
  }
  res->t_end_s = rr.t_end_s;
  res->wall_s = rr.wall_s;
  res->metrics = rr.metrics;
  res->stats = rr.stats;
  res->have_metrics = rr.have_metrics;
  /* the first failure (the solver's, a file's), or the interrupt; then what
   * each other sink could not finish */
  int told = -1;
  if (rr.stopped) {
    cli_error("%s: interrupted%s at t = %g s; the results so far are kept", where,
              cli_signal_name(), rr.t_end_s);
    status = CLI_FAILED;
  } else if (rr.status != HT_OK) {
    cli_error("%s", rr.err);
    told = rr.failed_sink;
    status = CLI_FAILED;
  }
  for (int j = 0; j < n; ++j)
    if (j != told && ht_sink_errmsg(sinks[j])[0]) {
      cli_error("%s", ht_sink_errmsg(sinks[j]));
      status = CLI_FAILED;
    }
  int csv_complete = 0;
  for (int j = 0; j < 2; ++j) {
    if (i_file[j] < 0) continue;
    const ht_sink* s = sinks[i_file[j]];
    res->saved[j] = ht_sink_results_in_place(s);
    if (j == 0) {
      res->rows = ht_sink_results_saved(s);
      csv_complete = res->saved[0] && !ht_sink_errmsg(s)[0];
    } else {
      res->rows_mat = ht_sink_results_saved(s);
    }
  }
  for (int j = 0; j < n; ++j) ht_sink_free(&sinks[j]);
  if (spec->plot_path && res->saved[0] && csv_complete && res->rows > 0) {
    /* the figure: the scenario's title and windows, the parameter set */
    char err[1024], params[1024];
    cli_param_set(params, sizeof params, spec->params_path, spec->sets, spec->nsets);
    if (ht_run_plot(spec->csv_path, spec->plot_path, cfg, params, err, sizeof err) != HT_OK) {
      cli_error("plot: %s", err);
      status = CLI_FAILED;
    } else {
      res->plotted = 1;
    }
  }
  ht_config_free(&cfg);
  return status;
}


void cli_write_metrics_json(FILE* f, const cli_run_result* r, const char* in) {
  ht_run_write_metrics_json(f, &r->run, in);
}


/*------------------------------------------------------------ the command */

/* The help after the options: what a run lasts, writes and measures. */
static void run_more(FILE* f) {
  const ht_key_info* dur = ht_key_find("duration_s");
  const ht_key_info* per = ht_key_find("period_s");
  fprintf(f,
          "The run lasts duration_s (default %g s) on a controller period of period_s\n"
          "(default %g s); both are keys (--set).\n\n",
          dur ? dur->def : 0.0, per ? per->def : 0.0);
  fputs(
      "The results start with t_s, T_engine_K, T_radiator_K, T_ref_K, fan_rpm,\n"
      "pump_rpm, p_load_fan_Pa, p_load_pump_Pa, q_fan_m3s, q_pump_m3s, power_W,\n"
      "u_fan_V, u_pump_V, Q_in_W, then every other signal of the world (poppet runs:\n"
      "fan_rpm_max and fan_rpm_min, the fan's band over the PWM period).\n"
      "Metrics (Table 4.3): ess_K (max |T_engine - T_ref| over the last quarter),\n"
      "emax_K (max error after the engine first reaches the reference), pavg_W\n"
      "(average hydraulic power), and the solver counts steps, rhs_evals, jac_evals,\n"
      "events.\n",
      f);
}

static const char k_run_epilog[] =
    "examples:\n"
    "  hydrotherm run examples/thesis/test08.yaml --set duration_s=400\n"
    "  hydrotherm run examples/thesis/test01.yaml --params fitted.yaml --metrics-json m.json\n"
    "\n"
    "exit status: 0 success; 1 the run failed (solver failure: the message gives\n"
    "the time, step size and state component; the rows computed so far are kept),\n"
    "was interrupted, or a file or figure could not be written; 2 bad input\n"
    "(unknown option or key, value out of range, bad scenario file, an output\n"
    "path that cannot take its file: nothing is written).  When a results write\n"
    "fails (a full disk, a file size limit) the run stops with 1 and the CSV keeps\n"
    "its header and every complete row (the message says how many); a MAT file\n"
    "that could not be written completely is not put in place.  SIGINT, SIGTERM,\n"
    "SIGHUP, SIGPIPE, SIGALRM and SIGUSR1 stop the run like a failure: the results\n"
    "up to the signal, and the state it stopped in, are written.\n";

/* --out: a CSV and a MAT file at most, told apart by the name */
static int run_out(const cli_opt* o, const char* v, void* target) {
  (void)o;
  cli_run_spec* spec = target;
  const char** slot = ht_results_format_of(v) == HT_RESULTS_MAT ? &spec->mat_path : &spec->csv_path;
  if (*slot) {
    cli_error("run: two %s results files ('%s' and '%s'): expected at most one CSV and one .mat",
              slot == &spec->mat_path ? "MAT" : "CSV", *slot, v);
    return -1;
  }
  *slot = v;
  return 0;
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
    printf(" (the reference reached at t = %.1f s)\n", m->t_reach_s);
  else
    printf(" (never reached)\n");
  printf("  pavg_W   %10.3f  W   average hydraulic power\n", m->pavg_W);
  if (!isfinite(m->ess_K) || !isfinite(m->pavg_W))
    printf("  (nan: no samples to measure over, e.g. a run shorter than one controller "
           "period)\n");
  if (m->reversed)
    printf("  warning: a rotor turned backwards (below -1 rpm): a load torque its motor "
           "cannot hold\n");
  printf("  steps %ld  rhs_evals %ld  jac_evals %ld  events %ld  err_test_fails %ld  reinits %ld\n",
         s->steps, s->rhs_evals, s->jac_evals, s->events, s->err_test_fails, s->reinits);
  if (s->events > 0)
    printf("  rhs_evals per controller period %.2f\n", (double)s->rhs_evals / (double)s->events);
  if (spec->csv_path && r->saved[0]) printf("  results: %s (%ld rows)\n", spec->csv_path, r->rows);
  if (spec->mat_path && r->saved[1])
    printf("  results: %s (%ld rows)\n", spec->mat_path, r->rows_mat);
  if (r->plotted) printf("  figure: %s\n", spec->plot_path);
}

/* The same file: both exist and are one inode, or neither exists and the
 * names are the same. */
static int same_file(const char* a, const char* b) {
  struct stat sa, sb;
  const int ea = stat(a, &sa) == 0, eb = stat(b, &sb) == 0;
  if (ea && eb) return sa.st_dev == sb.st_dev && sa.st_ino == sb.st_ino;
  return !ea && !eb && strcmp(a, b) == 0;
}

/* Up front, before anything runs: each output path can take its file
 * (ht_output_resolve: not a directory, not a dangling symlink; a FIFO or
 * character device only where it is written through), a results file that is
 * a regular file ends in .csv or .mat, and no output is the scenario file or
 * another output. */
static int check_outputs(const cli_run_spec* spec, const char* metrics_path, int derived) {
  const char* outs[3] = {spec->csv_path, spec->mat_path, metrics_path};
  const char* what[3] = {derived ? "--plot's CSV" : "--out", "--out", "--metrics-json"};
  int streams[3] = {0, 0, 0};
  for (int j = 0; j < 3; ++j) {
    if (!outs[j]) continue;
    char target[4096], err[1024];
    int stream = 0;
    if (ht_output_resolve(outs[j], j != 1, target, sizeof target, &stream, err, sizeof err) !=
        HT_OK) {
      if (j == 1 && strstr(err, "expected a regular file"))
        cli_error("%s '%s': a MAT file needs a regular file (it is written at the end); write a "
                  "CSV to a FIFO or device",
                  what[j], outs[j]);
      else
        cli_error("%s", err);
      return -1;
    }
    if (j < 2 && !stream && !ht_path_has_ext(outs[j], "csv mat")) {
      cli_error("--out '%s': unknown results file type: expected a name ending in .csv or .mat "
                "(or a FIFO or character device, written as CSV)",
                outs[j]);
      return -1;
    }
    streams[j] = stream;
    if (stream) continue; /* a FIFO or device (/dev/null twice is fine) */
    if (spec->yaml_path && same_file(outs[j], spec->yaml_path)) {
      cli_error("%s '%s' is the scenario file: expected another name", what[j], outs[j]);
      return -1;
    }
    for (int i = 0; i < j; ++i)
      if (outs[i] && !streams[i] && same_file(outs[i], outs[j])) {
        cli_error("%s '%s' is also %s: expected two names", what[j], outs[j], what[i]);
        return -1;
      }
  }
  if (spec->plot_path) {
    char target[4096], err[1024];
    int stream = 0;
    if (spec->csv_path &&
        ht_output_resolve(spec->csv_path, 1, target, sizeof target, &stream, err, sizeof err) ==
            HT_OK &&
        stream) {
      cli_error("--plot '%s' draws from the CSV, and '%s' is a FIFO or device: give the figure "
                "its own --out NAME.csv",
                spec->plot_path, spec->csv_path);
      return -1;
    }
    if (spec->yaml_path && same_file(spec->plot_path, spec->yaml_path)) {
      cli_error("--plot '%s' is the scenario file: expected another name", spec->plot_path);
      return -1;
    }
    for (int i = 0; i < 3; ++i)
      if (outs[i] && !streams[i] && same_file(outs[i], spec->plot_path)) {
        cli_error("--plot '%s' is also %s: expected two names", spec->plot_path, what[i]);
        return -1;
      }
  }
  return 0;
}

int cmd_run(int argc, char** argv) {
  cli_run_spec spec = {.every = 1};
  char derived_csv[4096];
  const char* metrics_path = NULL;
  cli_scenario_opts so = {0};
  cli_design_opts dso = {0};
  cli_view cv;
  memset(&cv, 0, sizeof cv);
  const cli_opt opts[] = {
      CLI_SCENARIO_OPTS(&so),
      CLI_DESIGN_OPTS(&dso),
      {.name = "--out", .kind = CLI_CALL, .target = &spec, .arg = "FILE", .call = run_out,
       .help = "results file, one row per written controller sample: FILE.csv (CSV) or FILE.mat "
               "(MAT v5: one double column vector per CSV column, structs units and meta); give "
               "it twice for both (default: results.csv).  A FIFO or a character device "
               "(/dev/stdout) takes the CSV as it goes; a symlink is followed (the file it points "
               "at is replaced); a directory, a dangling symlink, the scenario file or another "
               "extension are refused"},
      {.name = "--compress", .kind = CLI_FLAG, .target = &spec.compress,
       .help = "zlib-compress the .mat file (Test 1: 30 MB instead of 56 MB, several times slower "
               "to write; default: off)"},
      {.name = "--force", .kind = CLI_FLAG, .target = &spec.force,
       .help = "write results over the 2 GB size limit (default: such a run is refused before it "
               "starts; see --every)"},
      {.name = "--plot", .kind = CLI_STR, .target = &spec.plot_path, .arg = "FIG",
       .help = "draw the run's figure (the panels of Frick 2007, Figures 4.10/4.13, and the "
               "valves and heater; titled with the scenario and its parameter set, its "
               "disturbance windows shaded) to FIG.png, FIG.svg or FIG.pdf with gnuplot; the script is kept as FIG.gp.  Uses the "
               "CSV, or writes FIG.csv when only a .mat is asked for (refused when FIG.csv exists) "
               "(default: no figure)"},
      {.name = "--metrics-json", .kind = CLI_STR, .target = &metrics_path, .arg = "FILE",
       .help = "also write the metrics as JSON (default: none)"},
      {.name = "--integrator", .kind = CLI_STR, .target = &spec.integrator, .arg = "NAME",
       .help = "cvode (SUNDIALS BDF) | rkm (Simbody RungeKuttaMerson) | cpodes (Simbody CPodes) "
               "(default: cvode)"},
      {.name = "--every", .kind = CLI_LONG, .target = &spec.every, .arg = "N", .lo = 1,
       .hi = INFINITY,
       .help = "write every N-th controller sample, N >= 1; the last row is always the state at "
               "the end (default: 1)"},
      CLI_VIEW_OPTS(&cv),
      {.name = "--allow-remote", .kind = CLI_FLAG, .target = &cv.allow_remote,
       .help = "with --view: allow an address other hosts can reach"},
      {.name = "--quiet", .alias = "-q", .kind = CLI_FLAG, .target = &spec.quiet,
       .help = "no progress line (default: a progress line on stderr when it is a terminal and "
               "the run takes over a second: simulated time, percent, real-time factor, time "
               "left)"},
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  int npos = 0;
  const cli_optset set = {
      .command = "run",
      .usage = "hydrotherm run [FILE.yaml] [OPTIONS]",
      .about = "Runs one scenario.  Without FILE it runs thesis Test 1 (fixed 322 K reference,\n"
               "12 kW, servo valves, PID) on the built-in defaults.\n",
      .tables = tables,
      CLI_SCENARIO_POS(&spec.yaml_path, &npos),
      .more = run_more,
      .epilog = k_run_epilog};
  int status = cli_opts_parse(&set, argc, argv);
  const char** sets = so.sets.v;
  const int nsets = so.sets.n;
  if (status != CLI_OK) return cli_opts_end(status, &so.sets, &dso.sets);
  spec.params_path = so.params;
  spec.sets = sets;
  spec.nsets = nsets;
  if (!spec.csv_path && !spec.mat_path) spec.csv_path = "results.csv";
  if (spec.plot_path && !spec.csv_path) {
    /* the figure is drawn from a CSV: write one beside it (fig.png -> fig.csv) */
    const char* slash = strrchr(spec.plot_path, '/');
    const char* dot = strrchr(spec.plot_path, '.');
    const size_t stem = (dot && (!slash || dot > slash)) ? (size_t)(dot - spec.plot_path)
                                                         : strlen(spec.plot_path);
    if (stem + 5 > sizeof derived_csv) {
      cli_error("--plot '%s': path too long", spec.plot_path);
      free(sets);
      cli_list_free(&dso.sets);
      return CLI_BADINPUT;
    }
    snprintf(derived_csv, sizeof derived_csv, "%.*s.csv", (int)stem, spec.plot_path);
    spec.csv_path = derived_csv;
    struct stat st;
    if (stat(derived_csv, &st) == 0) {
      cli_error("--plot '%s' without a CSV --out would write '%s', which exists: give --out "
                "'%s' to replace it, or another --out NAME.csv",
                spec.plot_path, derived_csv, derived_csv);
      free(sets);
      cli_list_free(&dso.sets);
      return CLI_BADINPUT;
    }
  }
  if (spec.compress && !spec.mat_path) {
    cli_error("--compress: applies to a .mat results file, and none is asked for (--out NAME.mat)");
    free(sets);
    cli_list_free(&dso.sets);
    return CLI_BADINPUT;
  }

  /* every output path is checked before the run (nothing is created yet):
   * the files themselves are written after it.  The scenario is read first,
   * so that its files (the overlay, its params_file: includes) are noted as
   * inputs no output may replace. */
  ht_config* cfg = NULL;
  {
    const int rc = cli_run_make_config(&spec, &cfg);
    if (rc != CLI_OK) {
      free(sets);
      cli_list_free(&dso.sets);
      return rc;
    }
  }
  spec.cfg = cfg; /* read once: the run takes this configuration */
  spec.metrics_path = metrics_path;
  ht_config* dcfg = NULL;
  if (cli_design_config(spec.yaml_path, &dso, &dcfg) != CLI_OK) {
    ht_config_free(&cfg);
    cli_list_free(&dso.sets);
    free(sets);
    return CLI_BADINPUT;
  }
  spec.design = dcfg;
  spec.design_opts = &dso;
  if (check_outputs(&spec, metrics_path, spec.csv_path == derived_csv)) {
    ht_config_free(&cfg);
    ht_config_free(&dcfg);
    free(sets);
    cli_list_free(&dso.sets);
    return CLI_BADINPUT;
  }
  if (cv.control) {
    cli_error("--view-control: a simulation has no bench to put in its safe state (run --view is read-only)");
    ht_config_free(&cfg);
    ht_config_free(&dcfg);
    free(sets);
    cli_list_free(&dso.sets);
    return CLI_BADINPUT;
  }
  if (cli_view_start(&cv, cfg, "run", ht_config_name(cfg), "simulation", spec.yaml_path ? spec.yaml_path : "built-in")) {
    ht_config_free(&cfg);
    ht_config_free(&dcfg);
    free(sets);
    cli_list_free(&dso.sets);
    return CLI_BADINPUT;
  }
  if (cv.v) spec.view = &cv;
  cli_run_result r;
  status = cli_run_scenario(&spec, &r);
  cli_view_stop(&cv);
  spec.view = NULL;
  ht_config_free(&cfg);
  ht_config_free(&dcfg);
  spec.cfg = NULL;
  if (status == CLI_BADINPUT) {
    free(sets);
    cli_list_free(&dso.sets);
    return status;
  }
  print_metrics(&spec, &r);
  free(sets);
  cli_list_free(&dso.sets);
  return status;
}
