/* cli_calibrate.c -- `hydrotherm calibrate TARGETS.yaml`: fits parameters to
 * measurements (the library's ht_calib, hydrotherm_calib.h; docs/calibrate.md).
 *
 * Prints one progress line per solver iteration on stderr and a summary on
 * stdout; writes the parameter overlay (--out), the JSON report (--report)
 * and, per time-series measurement, a figure of the measurement, the model at
 * the start and the fitted model (--plot DIR).  Files go through
 * cli_file_open/commit (temporary name, renamed into place).
 */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE /* realpath */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "cli.h"
#include "hydrotherm/hydrotherm_calib.h"

static const char k_about[] =
    "Fits model parameters to measurements by weighted nonlinear least squares:\n"
    "minimizes cost = sum ((model - target) / sigma)^2 over the parameters of the\n"
    "targets file (GSL trust region, Levenberg-Marquardt), each kept inside its\n"
    "bounds [lo, hi] by a change of variables (log: true fits log(value)).\n"
    "\n"
    "TARGETS.yaml (docs/calibrate.md):\n"
    "  parameters:                          # any key of 'hydrotherm params'\n"
    "    k_v_m_per_rad: {lo: 0.01, hi: 0.1, initial: 0.03}\n"
    "    C_engine_JK: {lo: 3e4, hi: 3e5, log: true}\n"
    "    T_amb_day2: {key: T_amb_K, lo: 295, hi: 310, only: [Te]}  # Te's runs alone\n"
    "  fixed: {B_fan_Nms_rad: 0}            # chosen, not fitted (optional)\n"
    "  measurements:\n"
    "    - {name: ess, scenario: test01.yaml, metric: ess_K, target: 0.15, sigma: 0.05}\n"
    "    - {name: fan, scenario: test01.yaml, metric: mean, signal: fan_rpm,\n"
    "       window: [1500, 2000], target: 600, sigma: 30}\n"
    "    - {name: Te, scenario: s.yaml, series: bench.log.csv, signal: T_engine_K,\n"
    "       stride: 100, sigma: 0.02, set: {duration_s: 300}}\n"
    "    - {name: pump_lag, metric: lag_s, actuator: pump, target: 0.08, sigma: 0.01}\n"
    "  metric: ess_K | emax_K | pavg_W (of the whole run) | mean | min | max (of\n"
    "  signal over window) | value (of signal at t: T) | delay_s (from the reach of\n"
    "  the reference until signal first rises to level: X) | lag_s (Figure 3.6's\n"
    "  set-up).\n"
    "  series: a CSV with a t_s column (a 'hydrotherm bench' log, '#' lines skipped)\n"
    "  compared with the run's signal at the log's times (column: NAME if the log\n"
    "  names it otherwise).  Paths are relative to the targets file.\n";

static const char k_epilog[] =
    "Standard errors: s^2 (J^T W J)^-1 with s^2 = cost / (m - n) (the reduced\n"
    "chi-square), J the Jacobian in the parameters at the fit.  Parameters whose\n"
    "correlation exceeds 0.95 in magnitude, or that span a near-singular direction\n"
    "of J^T W J, are named as not identifiable apart.\n"
    "Example: hydrotherm calibrate examples/thesis/targets_servo.yaml --out bench.yaml\n"
    "Ctrl-C (SIGINT), SIGTERM, SIGHUP, SIGPIPE, SIGALRM or SIGUSR1: the fit stops\n"
    "after the iteration under way and prints and writes (--out, --report, --plot)\n"
    "its best point so far, status \"interrupted\".\n"
    "Exit status: 0 fitted (also at the iteration limit: the status says so), 1 a\n"
    "run or the solver failed, or interrupted (the files are written), 2 bad input\n"
    "(one line naming the file, line and key).\n";

static void progress(const ht_calib* c, int it, double cost, void* user) {
  (void)user;
  fprintf(stderr, "calibrate: iteration %d  cost %.6g ", it, cost);
  for (int j = 0; j < ht_calib_param_count(c); ++j) { /* every one: a hidden parameter hides a drift */
    ht_calib_param p;
    ht_calib_param_get(c, j, &p);
    fprintf(stderr, " %s=%.6g", ht_calib_param_name(c, j), p.value);
  }
  ht_calib_summary s;
  ht_calib_get_summary(c, &s);
  fprintf(stderr, " (%ld evaluations, %ld runs)\n", s.evaluations, s.runs);
}

/* Signals: main.c's one policy (SIGINT, SIGTERM, SIGHUP, SIGPIPE, SIGALRM,
 * SIGUSR1 set cli_interrupted).  The fit polls it after each iteration: it
 * ends there, at its best point so far, and writes what it was asked to
 * (status "interrupted"; exit 1). */
static int cal_stop(void* user) {
  (void)user;
  static int said = 0;
  if (!cli_interrupted()) return 0;
  if (!said) {
    said = 1;
    fprintf(stderr, "calibrate: stopped%s: the fit ends after the iteration that was under way, "
            "at its best point so far (printed and written)\n", cli_signal_name());
  }
  return 1;
}

/* Writes through cli_file (the files module: temporary name, renamed into
 * place; the extensions exts): fn(c, f). 0 ok. */
static int write_with(const char* path, const char* what, const char* exts, const ht_calib* c,
                      int (*fn)(const ht_calib*, FILE*)) {
  cli_file cf = {0};
  if (cli_file_open_as(&cf, path, what, exts)) return -1;
  if (fn(c, cf.f) != HT_OK) {
    cli_error("'%s': cannot write", path);
    cli_file_abort(&cf);
    return -1;
  }
  return cli_file_commit(&cf);
}

/* DIR/NAME.EXT of series k (its name was checked where the targets file
 * named it: no '/', no control byte; checked again here, where it becomes a
 * file name). 0 ok, reports and -1. */
static int plot_path(const ht_calib* c, int k, const char* dir, const char* ext, char* out,
                     size_t n) {
  const char* name = ht_calib_series_name(c, k);
  char err[512];
  if (ht_name_check("measurement name", name, err, sizeof err) != HT_OK) {
    cli_error("calibrate: --plot: %s", err);
    return -1;
  }
  if ((size_t)snprintf(out, n, "%s/%s.%s", dir, name, ext) >= n) {
    cli_error("calibrate: --plot '%s': path too long", dir);
    return -1;
  }
  return 0;
}

static int plot_series(const ht_calib* c, const char* dir) {
  for (int k = 0; k < ht_calib_series_count(c); ++k) {
    char csv[4096], png[4096];
    if (plot_path(c, k, dir, "csv", csv, sizeof csv) || plot_path(c, k, dir, "png", png, sizeof png))
      return -1;
    cli_file cf = {0};
    if (cli_file_open_as(&cf, csv, "--plot", "csv")) return -1;
    if (ht_calib_write_series(c, k, cf.f) != HT_OK) {
      cli_file_abort(&cf);
      cli_error("'%s': cannot write", csv);
      return -1;
    }
    if (cli_file_commit(&cf)) return -1;
    if (cli_plot_curves(csv, png)) return -1;
  }
  return 0;
}

/* The outputs, up front (after the targets file, its scenarios, their
 * params_file: includes and the series were read and so noted as inputs):
 * each through the files module's rules and extensions; no two the same
 * file.  0 ok; reports and -1. */
typedef struct outlist {
  char target[3 + 3 * 64][8192];
  char what[3 + 3 * 64][64];
  int n;
} outlist;

static int check_out(outlist* L, const char* path, const char* what, const char* exts,
                     int allow_stream) {
  char err[2048];
  if (ht_outfile_check(path, what, exts, allow_stream, err, sizeof err) != HT_OK) {
    cli_error("calibrate: %s", err);
    return -1;
  }
  char target[4096];
  int stream = 0;
  if (ht_output_resolve(path, allow_stream, target, sizeof target, &stream, err, sizeof err) != HT_OK) {
    cli_error("calibrate: %s: %s", what, err);
    return -1;
  }
  if (stream) return 0; /* a FIFO or device: written through, may be shared */
  /* the same file: the same name once the directory is resolved */
  char dir[4096], full[8192];
  const char* slash = strrchr(target, '/');
  const char* base = slash ? slash + 1 : target;
  if (slash) {
    snprintf(dir, sizeof dir, "%.*s", (int)(slash - target), target);
    if (!dir[0]) snprintf(dir, sizeof dir, "/");
  } else {
    snprintf(dir, sizeof dir, ".");
  }
  char real[4096];
  if (!realpath(dir, real)) snprintf(real, sizeof real, "%s", dir);
  snprintf(full, sizeof full, "%s/%s", real, base);
  for (int i = 0; i < L->n; ++i)
    if (!strcmp(L->target[i], full)) {
      cli_error("calibrate: %s '%s' is the file %s names as well: expected different files",
                what, path, L->what[i]);
      return -1;
    }
  if (L->n < (int)(sizeof L->target / sizeof L->target[0])) {
    snprintf(L->target[L->n], sizeof L->target[0], "%s", full);
    snprintf(L->what[L->n], sizeof L->what[0], "%s", what);
    L->n++;
  }
  return 0;
}

int cmd_calibrate(int argc, char** argv) {
  const char* targets = NULL;
  const char* out = NULL;
  const char* report = NULL;
  const char* plot = NULL;
  ht_calib_options o;
  ht_calib_options_default(&o);
  o.jobs = cli_default_jobs();
  long max_iter = o.max_iter;
  const cli_opt opts[] = {
      {.name = "--out", .kind = CLI_STR, .target = &out, .arg = "FILE",
       .help = "the fitted values (and the targets file's fixed: values) as a parameter overlay "
               "(YAML params:) that --params of every command loads (default: none)"},
      {.name = "--report", .kind = CLI_STR, .target = &report, .arg = "FILE",
       .help = "JSON: parameters {name: {value, stderr, initial}}, cost_initial, cost_final, "
               "residuals [{name, target, sigma, initial, final}], evaluations, correlation, "
               "unidentifiable (default: none)"},
      {.name = "--plot", .kind = CLI_STR, .target = &plot, .arg = "DIR",
       .help = "per time series: DIR/NAME.png (measured, initial, fitted) and the CSV and gnuplot "
               "script beside it; DIR is made if its parent exists (default: no figures)"},
      {.name = "--jobs", .kind = CLI_INT, .target = &o.jobs, .arg = "N", .lo = 1,
       .hi = CLI_MAX_JOBS, .help = CLI_JOBS_HELP},
      {.name = "--max-iter", .kind = CLI_LONG, .target = &max_iter, .arg = "N", .lo = 1,
       .hi = 100000, .help = "solver iterations at most (default: 50)"},
      {.name = "--cost-tol", .kind = CLI_NUM, .target = &o.cost_tol, .arg = "X", .lo = 0,
       .hi = 1e9,
       .help = "also stop when an iteration lowers the cost (chi-square) by less than X: the "
               "step moved the parameters by about sqrt(X) standard errors; 0 = off (default: "
               "0.001)"},
      {.name = "--geodesic", .kind = CLI_FLAG, .target = &o.geodesic,
       .help = "geodesic acceleration (default: off; docs/calibrate.md says when it pays)"},
      {.name = "--no-skip", .kind = CLI_FLAG, .target = &o.no_skip,
       .help = "run every scenario of every evaluation, also where the inputs are those of a run "
               "already made (default: reuse it; the fit is the same bit for bit)"},
      {.name = "--final-runs", .kind = CLI_FLAG, .target = &o.final_runs,
       .help = "the final Jacobian (covariance) by its own runs (default: from the solver's last "
               "Jacobian at the same point; docs/calibrate.md)"},
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  int npos = 0;
  const cli_optset set = {.command = "calibrate",
                          .usage = "hydrotherm calibrate TARGETS.yaml [OPTIONS]",
                          .about = k_about,
                          .tables = tables,
                          .pos = &targets,
                          .max_pos = 1,
                          .npos = &npos,
                          .pos_name = "targets file",
                          .epilog = k_epilog};
  const int parsed = cli_opts_parse(&set, argc, argv);
  if (parsed == CLI_OPTS_HELP) return CLI_OK;
  if (parsed != CLI_OK) return CLI_BADINPUT;
  o.max_iter = (int)max_iter;
  if (!targets) {
    cli_error("calibrate: no targets file (see 'hydrotherm calibrate --help')");
    return CLI_BADINPUT;
  }
  /* the targets file first: it, its scenarios (and their params_file:
   * includes) and its series are read, and so noted as inputs, which no
   * output may replace; nothing is written before every output is checked */
  char err[2048];
  ht_calib* c = NULL;
  int rc = ht_calib_load(targets, &c, err, sizeof err);
  if (rc != HT_OK) {
    cli_error("%s", err);
    return CLI_BADINPUT;
  }
  const int nseries = ht_calib_series_count(c);
  int made_dir = 0;
  outlist* ol = calloc(1, sizeof *ol);
  if (!ol) {
    cli_error("calibrate: out of memory");
    ht_calib_free(&c);
    return CLI_FAILED;
  }
  int bad = (out && check_out(ol, out, "--out", "yaml yml", 1)) ||
            (report && check_out(ol, report, "--report", "json", 1));
  if (!bad && plot) {
    if (nseries == 0) {
      cli_error("calibrate: --plot '%s': the targets file has no series measurement: expected "
                "--plot only with a series: target (it draws the series)", plot);
      bad = 1;
    } else if (cli_out_dir("calibrate: --plot", plot, &made_dir)) {
      bad = 1;
    }
    /* every file it will hold: NAME.csv, NAME.gp, NAME.png */
    for (int k = 0; !bad && k < nseries; ++k) {
      static const char* const ext[3] = {"csv", "gp", "png"};
      for (int e = 0; !bad && e < 3; ++e) {
        char path[4096];
        bad = plot_path(c, k, plot, ext[e], path, sizeof path) ||
              check_out(ol, path, "--plot", ext[e], 0) || (e == 2 && cli_check_figure_path(path));
      }
    }
    if (bad && made_dir) rmdir(plot);
  }
  free(ol);
  if (bad) {
    ht_calib_free(&c);
    return CLI_BADINPUT;
  }
  for (int k = 0; k < nseries; ++k) {
    const long d = ht_calib_series_dropped(c, k);
    if (d > 0)
      fprintf(stderr, "calibrate: %s: %ld rows of its log lie outside its window: and are not "
              "compared\n", ht_calib_series_name(c, k), d);
  }
  o.progress = progress;
  o.stop = cal_stop;
  rc = ht_calib_fit(c, &o);
  if (rc != HT_OK) {
    if (made_dir) rmdir(plot); /* nothing drawn: no empty folder left */
    cli_error("%s", ht_calib_errmsg(c));
    ht_calib_free(&c);
    return rc == HT_EINVAL ? CLI_BADINPUT : CLI_FAILED;
  }
  ht_calib_summary s;
  ht_calib_get_summary(c, &s);
  printf("calibrate %s: %s after %d iterations, %ld evaluations (%ld runs, %.1f s)\n", targets,
         ht_calib_status(c), s.iterations, s.evaluations, s.runs, s.wall_s);
  printf("runs: %ld made, %ld results reused from a run with the same inputs; CPU %.1f s\n", s.runs,
         s.runs_reused, s.cpu_s);
  printf("cost %.6g -> %.6g, chi2/dof %.4g (%d residuals, %d parameters)\n", s.cost_initial,
         s.cost_final, s.chi2_reduced, ht_calib_residual_count(c), ht_calib_param_count(c));
  printf("%-24s %14s %12s %14s\n", "parameter", "value", "stderr", "initial");
  for (int j = 0; j < ht_calib_param_count(c); ++j) {
    ht_calib_param p;
    ht_calib_param_get(c, j, &p);
    printf("%-24s %14.6g %12.3g %14.6g%s\n", ht_calib_param_name(c, j), p.value, p.stderr_,
           p.initial, (p.value - p.lo) < 1e-6 * (p.hi - p.lo) || (p.hi - p.value) < 1e-6 * (p.hi - p.lo)
                          ? "  at a bound"
                          : "");
  }
  /* scalar measurements one per line; a time series as one line with its
   * largest and root-mean-square deviations (every row is in --report) */
  const int nr = ht_calib_residual_count(c);
  printf("%-24s %12s %10s %12s %12s\n", "measurement", "target", "sigma", "initial", "final");
  for (int i = 0; i < nr;) {
    ht_calib_residual r;
    ht_calib_residual_get(c, i, &r);
    const char* br = strstr(r.name, "[t=");
    if (!br) {
      printf("%-24s %12.6g %10.3g %12.6g %12.6g\n", r.name, r.target, r.sigma, r.initial, r.final_);
      ++i;
      continue;
    }
    const size_t len = (size_t)(br - r.name);
    double max0 = 0, max1 = 0, ss0 = 0, ss1 = 0;
    int n = 0;
    for (; i < nr; ++i, ++n) {
      ht_calib_residual q;
      ht_calib_residual_get(c, i, &q);
      if (strncmp(q.name, r.name, len) || strncmp(q.name + len, "[t=", 3)) break;
      const double d0 = fabs(q.initial - q.target), d1 = fabs(q.final_ - q.target);
      max0 = fmax(max0, d0);
      max1 = fmax(max1, d1);
      ss0 += d0 * d0;
      ss1 += d1 * d1;
    }
    printf("%-.*s: %d rows, |model - measured| max %.4g -> %.4g, rms %.4g -> %.4g\n", (int)len,
           r.name, n, max0, max1, sqrt(ss0 / n), sqrt(ss1 / n));
  }
  const int ng = ht_calib_unidentifiable(c, 0, NULL, 0);
  for (int k = 0; k < ng; ++k) {
    char g[600];
    ht_calib_unidentifiable(c, k, g, sizeof g);
    printf("not identifiable apart: %s\n", g);
  }
  /* a parameter that ends next to a bound: the data may want a value beyond
   * it (the report says the same) */
  for (int j = 0; j < ht_calib_param_count(c); ++j) {
    char w[512];
    if (ht_calib_bound_warning(c, j, w, sizeof w) > 0) fprintf(stderr, "calibrate: warning: %s\n", w);
  }
  int status = CLI_OK;
  if (out && write_with(out, "--out", "yaml yml", c, ht_calib_write_overlay)) status = CLI_FAILED;
  else if (out) printf("wrote %s\n", out);
  if (report && write_with(report, "--report", "json", c, ht_calib_write_report)) status = CLI_FAILED;
  else if (report) printf("wrote %s\n", report);
  if (plot && plot_series(c, plot)) status = CLI_FAILED;
  if (cli_interrupted()) status = CLI_FAILED; /* written, but not a finished fit */
  ht_calib_free(&c);
  return status;
}
