/* cli_sweep.c -- `hydrotherm sweep`: many runs of one scenario over a set of
 * points in key space, one row of metrics per point.
 *
 * The sweep itself is the library's (hydrotherm_studies.h, "sweep"): the
 * definition parsed from --vary / --dist / --monte-carlo / --lhs / --seed /
 * --metrics, the points (GSL's mt19937 and quantile functions, in the order
 * the header documents), the point runner, the rows, the check of a journal
 * read back and the rule by which runners take the next point.  This file
 * parses the options, reads the scenario, checks and writes the files, draws
 * the progress line and, under MPI, moves points and rows between ranks.
 *
 * Output.  OUT.part is the journal: the header, then each row as its point
 * finishes (completion order), flushed line by line.  At the end OUT is
 * written in point order (CSV, or MAT with a numeric status column: 0 ok,
 * 1 failed, 2 bad_value, no messages) and the journal removed.  --resume reads
 * the journal (or a finished CSV OUT) and runs only the points missing from
 * it, so a killed sweep loses the points that were running; every row read is
 * checked (ht_sweep_resume) and a bad one refused (exit 2, its line and
 * field), a row cut by a kill at the end is dropped and the journal is
 * appended to in place.  Without --resume an existing journal is refused.
 * Every output (OUT, OUT.part, --plot's figure, script and CSV) is checked
 * against the files module's rules after the scenario is read and before any
 * point runs.  --keep-runs is the library's: each point's results file, the
 * columns `hydrotherm run` writes.
 *
 * MPI (built with HT_MPI; active when started by mpirun/srun): rank 0 hands
 * out point indices one at a time to whichever rank asks (dynamic balancing:
 * ht_sweep_take, the same rule its own worker threads take points by), runs
 * points itself on a worker thread between requests, keeps the journal and
 * writes the one output; rows travel as their CSV text.  docs/scaling.md.
 */
#define _XOPEN_SOURCE 700
#include "cli.h"
#include "hydrotherm/hydrotherm_studies.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#ifdef HT_HAVE_MPI
#include <mpi.h>
#endif

typedef struct sweep {
  const char* yaml;
  ht_config* base; /* defaults, FILE, --params, --set */
  ht_sweep_def def;
  ht_sweep* s;
  /* output */
  const char* out;
  char part[4096 + 8];
  int mat;
  const char* keep_dir;
  /* the progress line */
  int progress;
  int shown;
  double t0, last;
  /* MPI */
  long* per_rank; /* rows recorded per rank (rank 0: its local workers) */
  int nranks;
  double serve_s; /* rank 0's time receiving, recording and answering */
  long served;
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
  for (int i = 0; i < ht_sweep_metric_count(); ++i)
    fprintf(f, "  %-22s %s\n", ht_sweep_metric_name(i), ht_sweep_metric_doc(i));
}

static const char k_sweep_epilog[] =
    "random points: one GSL generator, gsl_rng_mt19937 seeded with gsl_rng_set(r, S);\n"
    "with --lhs first one gsl_ran_shuffle permutation of 0..N-1 per key, then per\n"
    "point, per key in --dist order, u = gsl_rng_uniform_pos(r) (--lhs: the stratum\n"
    "(pi_k(p) + u)/N) through the quantile: uniform gsl_cdf_flat_Pinv, normal\n"
    "MU + gsl_cdf_gaussian_Pinv(u, SD), lognormal gsl_cdf_lognormal_Pinv(u, MU, SD).\n"
    "Without --lhs point p's values depend on S, p and the --dist list only.\n"
    "\n"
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

/*------------------------------------------------------------- bookkeeping */

/* The progress line on stderr. */
static void show_progress(sweep* sw, const ht_sweep_progress* p, int final) {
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
  const double rate = el > 0 ? (double)p->run_now / el : 0;
  const long left = p->todo - p->run_now;
  char eta[32];
  cli_format_duration(eta, sizeof eta, rate > 0 ? (double)left / rate : NAN);
  fprintf(stderr, "\r\033[Ksweep: %ld/%ld points, %ld failed, %.2f points/s, %s left", p->have,
          p->npoints, p->failed, rate, eta);
  fflush(stderr);
  sw->shown = 1;
}

/* A row just recorded (completion order, under the library's lock, after
 * the library appended it to the journal): the progress line. */
static void on_recorded(const ht_sweep_progress* p, void* user) { show_progress(user, p, 0); }

/* The table into path (the library's writer), or reported: 0 or -1. */
static int write_table(const sweep* sw, const char* path, const char* what) {
  char err[1024];
  if (ht_sweep_write(sw->s, path, what, err, sizeof err) != HT_OK) {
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
  const ht_sweep_def* d;
  int metric;
} sweep_plot;

static int sweep_plot_body(FILE* g, const char* data, void* ctx, char* err, size_t errlen) {
  (void)err, (void)errlen;
  const sweep_plot* p = ctx;
  const ht_sweep_def* d = p->d;
  const char* m = ht_sweep_metric_name(p->metric);
  fputs("set termoption noenhanced\nset datafile separator ','\nset grid\nset xlabel ", g);
  ht_quote_gnuplot(g, d->key[0].name);
  fputs("\nset ylabel ", g);
  ht_quote_gnuplot(g, d->nk == 1 ? m : d->key[1].name);
  if (d->nk > 1) {
    fputs("\nset cblabel ", g);
    ht_quote_gnuplot(g, m);
    fputs("\nset palette rgb 33,13,10", g);
  }
  fputs("\nset key off\nplot ", g);
  ht_quote_gnuplot(g, data);
  fputs(" using ", g);
  ht_quote_gnuplot(g, d->key[0].name);
  fputc(':', g);
  if (d->nk > 1) {
    ht_quote_gnuplot(g, d->key[1].name);
    fputc(':', g);
  }
  ht_quote_gnuplot(g, m);
  fputs(d->nk > 1       ? " with points pt 5 ps 3 palette\n"
        : d->random_n ? " with points pt 7 lc rgb '#0060a0'\n"
                      : " with linespoints pt 7 lc rgb '#0060a0'\n",
        g);
  return HT_OK;
}

/* The figure through the one gnuplot runner (FIG.gp kept beside it). */
static int draw_plot(const sweep* sw, const char* csv, const char* fig, int metric) {
  const ht_sweep_def* d = &sw->def;
  char about[512];
  snprintf(about, sizeof about, "hydrotherm sweep: %s over %s%s%s", ht_sweep_metric_name(metric),
           d->key[0].name, d->nk > 1 ? " and " : "", d->nk > 1 ? d->key[1].name : "");
  sweep_plot p = {.d = d, .metric = metric};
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
  ht_sweep_run(lp->sw->s, lp->jobs);
  return NULL;
}

/* Rank 0: hand out points (the local workers take theirs by the same rule,
 * from the same list), collect rows, until every other rank has been told to
 * stop. */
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
  char* buf = malloc(HT_SWEEP_ROW_MAX);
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
    if (n < 0 || n >= HT_SWEEP_ROW_MAX) n = HT_SWEEP_ROW_MAX - 1;
    MPI_Recv(buf, n, MPI_CHAR, st.MPI_SOURCE, st.MPI_TAG, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    buf[n] = '\0';
    if (st.MPI_TAG == TAG_ROW) {
      char* end = NULL;
      const long p = strtol(buf, &end, 10);
      if (ht_sweep_record(sw->s, p, buf) == HT_OK && st.MPI_SOURCE < sw->nranks)
        sw->per_rank[st.MPI_SOURCE]++;
    }
    long next = ht_sweep_take(sw->s);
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
  char line[HT_SWEEP_ROW_MAX];
  int have_row = 0;
  for (;;) {
    if (have_row)
      MPI_Send(line, (int)strlen(line), MPI_CHAR, 0, TAG_ROW, MPI_COMM_WORLD);
    else
      MPI_Send(line, 0, MPI_CHAR, 0, TAG_NONE, MPI_COMM_WORLD);
    long p = -1;
    MPI_Recv(&p, 1, MPI_LONG, 0, TAG_WORK, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (p < 0) break;
    have_row = ht_sweep_run_point(sw->s, p, line) == HT_OK;
  }
}
#endif

/*--------------------------------------------------------------- the command */

/* cli_error of a library message (which names the option). */
static int lib_error(int rc, const char* err) {
  cli_error("%s", err);
  return cli_status_of(rc) == CLI_OK ? CLI_FAILED : cli_status_of(rc);
}

int cmd_sweep(int argc, char** argv) {
  sweep sw;
  memset(&sw, 0, sizeof sw);
  const ht_sweep_def d0 = HT_SWEEP_DEF_INIT;
  sw.def = d0;
  sw.out = "sweep.csv";
  const char* metrics = HT_SWEEP_DEFAULT_METRICS;
  const char* plot = NULL;
  const char* plot_metric = NULL;
  const char* integrator = NULL;
  ht_integrator integ = HT_INTEGRATOR_CVODE;
  int jobs = 0, quiet = 0, resume = 0, status = CLI_OK, serve_only = 0, lhs = 0;
  int journal_failed = 0;
  long mc_n = 0;
  char err[1024];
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
  cli_design_opts dso = {0};
  ht_config* design = NULL;
  cli_list vary = {0}, dist = {0};
  const char* seed_text = NULL;
  const char* jobs_text = NULL;
  const cli_opt points_opts[] = {
      {.name = "--vary", .kind = CLI_LIST, .target = &vary, .arg = "KEY=A:B:N",
       .help = "N values from A to B, equally spaced, both included (N = 1: A); several --vary: "
               "every combination, the last one varying fastest"},
      {.name = "--monte-carlo", .kind = CLI_LONG, .target = &mc_n, .arg = "N", .lo = 1,
       .hi = HT_SWEEP_MAX_POINTS, .help = "N random points, one coordinate per --dist"},
      {.name = "--dist", .kind = CLI_LIST, .target = &dist, .arg = "KEY=SPEC",
       .help = "normal:MU:SD | uniform:A:B | lognormal:MU:SD (MU, SD of ln KEY), in the key's SI "
               "unit; a value outside the key's range gives that point status bad_value"},
      {.name = "--seed", .kind = CLI_STR, .target = &seed_text, .arg = "S",
       .help = "seed of the random points, 0..4294967295 (default: 1; GSL's mt19937 takes 0 as "
               "its default seed 4357); the points depend only on S, not on --jobs or the ranks "
               "(the sequence: below)"},
      {.name = "--lhs", .kind = CLI_FLAG, .target = &lhs,
       .help = "Latin hypercube: per key one point in each of N equiprobable strata"},
      {0}};
  const cli_opt opts[] = {
      CLI_SCENARIO_OPTS(&so),
      CLI_DESIGN_OPTS(&dso),
      {.name = "--metrics", .kind = CLI_STR, .target = &metrics, .arg = "LIST",
       .help = "comma separated, from the metrics below (default: " HT_SWEEP_DEFAULT_METRICS ")"},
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
      CLI_SCENARIO_POS(&sw.yaml, &npos),
      .more = sweep_more,
      .epilog = k_sweep_epilog};
  status = cli_opts_parse(&set, argc, argv);
  if (status == CLI_OPTS_HELP) status = -1;
  int rc = HT_OK;
  for (int i = 0; i < vary.n && status == CLI_OK; ++i)
    if ((rc = ht_sweep_add_vary(&sw.def, vary.v[i], err, sizeof err)) != HT_OK)
      status = lib_error(rc, err);
  for (int i = 0; i < dist.n && status == CLI_OK; ++i)
    if ((rc = ht_sweep_add_dist(&sw.def, dist.v[i], err, sizeof err)) != HT_OK)
      status = lib_error(rc, err);
  cli_list_free(&vary);
  cli_list_free(&dist);
  if (status == CLI_OK && seed_text &&
      (rc = ht_sweep_parse_seed(&sw.def, seed_text, err, sizeof err)) != HT_OK)
    status = lib_error(rc, err);
  if (status == CLI_OK && jobs_text) {
    if (!strcmp(jobs_text, "0") && mpi)
      serve_only = 1; /* rank 0 only hands out points */
    else if (cli_parse_jobs(jobs_text, &jobs))
      status = CLI_BADINPUT;
  }
  const char** sets = so.sets.v;
  const int nsets = so.sets.n;
  sw.def.random_n = mc_n;
  sw.def.lhs = lhs;
  /* check everything before the first run */
  if (status == CLI_OK && (rc = (int)ht_sweep_count(&sw.def, err, sizeof err)) < 0)
    status = lib_error(rc, err);
  if (status == CLI_OK && serve_only && size < 2) {
    cli_error("sweep: --jobs 0 (rank 0 only hands out points) needs at least 2 ranks");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && (rc = ht_sweep_parse_metrics(&sw.def, metrics, err, sizeof err)) != HT_OK)
    status = lib_error(rc, err);
  int plot_m = sw.def.nm > 0 ? sw.def.metric[0] : 0;
  if (status == CLI_OK && plot_metric) {
    plot_m = -1;
    for (int j = 0; j < sw.def.nm; ++j)
      if (!strcmp(ht_sweep_metric_name(sw.def.metric[j]), plot_metric)) plot_m = sw.def.metric[j];
    if (plot_m < 0) {
      cli_error("--plot-metric '%s': expected one of the --metrics (%s)", plot_metric, metrics);
      status = CLI_BADINPUT;
    }
  }
  if (status == CLI_OK && integrator && ht_integrator_from_name(integrator, &integ) != HT_OK) {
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
    if (!sw.base) {
      cli_error("out of memory");
      status = CLI_FAILED;
    } else if (sw.yaml && ht_config_load_yaml(sw.base, sw.yaml, err, sizeof err) != HT_OK) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    } else if ((rc = ht_study_overlay(sw.base, so.params, sets, nsets, err, sizeof err)) != HT_OK) {
      status = lib_error(rc, err);
    } else if (cli_design_config(sw.yaml, &dso, &design) != CLI_OK) {
      status = CLI_BADINPUT;
    }
  }
  /* the outputs, after the inputs are read (the scenario, --params: an
   * output over one of them is refused) and before any run */
  snprintf(sw.part, sizeof sw.part, "%s.part", sw.out);
  if (status == CLI_OK && rank == 0) {
    char csvp[4096 + 8];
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
    ht_sweep_options o = HT_SWEEP_OPTIONS_INIT;
    o.def = &sw.def;
    o.base = sw.base;
    o.integrator = integ;
    o.keep_dir = sw.keep_dir;
    o.recorded = on_recorded;
    o.stop = cli_stop;
    o.user = &sw;
    o.design = design;
    /* what each kept point's file says: the scenario, the overlay, the --set
     * list (the point adds its values) */
    static ht_run_meta meta;
    if ((rc = ht_run_meta_inputs(&meta, NULL, sw.yaml, so.params, sets, nsets, err, sizeof err)) !=
            HT_OK ||
        (rc = ht_run_meta_design(&meta, dso.params, dso.sets.v, dso.sets.n, err, sizeof err)) !=
            HT_OK)
      status = lib_error(rc, err);
    o.meta = &meta;
    if (status == CLI_OK && (rc = ht_sweep_create(&o, &sw.s, err, sizeof err)) != HT_OK)
      status = lib_error(rc, err);
  }
  /* rank 0 alone reads and writes the files */
  int resumed = 0, from_out = 0;
  long long keep_bytes = 0;
  long have = 0;
  const long npoints = sw.s ? ht_sweep_npoints(sw.s) : 0;
  if (status == CLI_OK && rank == 0 && resume) {
    struct stat st;
    if (lstat(sw.part, &st) == 0) {
      if ((rc = ht_sweep_resume(sw.s, sw.part, &keep_bytes, err, sizeof err)) != HT_OK)
        status = lib_error(rc == HT_ENOMEM ? rc : HT_EPARSE, err);
      resumed = 1;
    } else if (!sw.mat && stat(sw.out, &st) == 0 && S_ISREG(st.st_mode)) {
      /* a finished sweep's CSV: every point, or it is not one (it is an
       * input now and is not written over) */
      if ((rc = ht_sweep_resume(sw.s, sw.out, &keep_bytes, err, sizeof err)) != HT_OK)
        status = lib_error(rc == HT_ENOMEM ? rc : HT_EPARSE, err);
      from_out = 1;
      ht_sweep_counts(sw.s, &have, NULL, NULL);
      if (status == CLI_OK && have < npoints) {
        cli_error("--resume: '%s' has %ld of the %ld points and no journal '%s': not this "
                  "sweep's finished output (remove it or give another --out)",
                  sw.out, have, npoints, sw.part);
        status = CLI_BADINPUT;
      }
    }
  }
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
  if (rank == 0 && !from_out &&
      (rc = ht_sweep_journal_open(sw.s, sw.part, resumed, keep_bytes, err, sizeof err)) != HT_OK) {
    cli_error("%s", err);
    journal_failed = 1;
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
  ht_sweep_counts(sw.s, &have, NULL, NULL);
  if (rank == 0 && have > 0 && !quiet)
    fprintf(stderr, "hydrotherm: sweep: --resume: %ld of %ld points already in '%s'\n", have,
            npoints, sw.part);
  if (journal_failed) {
    /* under MPI the other ranks are still told to stop: no point is handed out */
    while (ht_sweep_take(sw.s) >= 0) {
    }
  }
  if (!mpi) {
    if (ht_sweep_run(sw.s, jobs) < 0) cli_error("out of memory");
  }
#ifdef HT_HAVE_MPI
  else if (rank == 0) {
    if (!sw.per_rank) {
      cli_error("out of memory");
      status = CLI_FAILED;
      goto out;
    }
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
  show_progress(&sw, NULL, 1);
  if (ht_sweep_journal_close(sw.s, err, sizeof err) != HT_OK) cli_error("%s", err);
  for (long p = 0; p < npoints; ++p) {
    const char* msg = NULL;
    const int st = ht_sweep_row_status(sw.s, p, &msg);
    if (st > HT_SWEEP_OK)
      cli_error("sweep: point %ld %s: %.*s", p, st == HT_SWEEP_BAD_VALUE ? "bad_value" : "failed",
                (int)strcspn(msg, "\n"), msg);
  }
  long run_now = 0, failed = 0;
  ht_sweep_counts(sw.s, &have, &run_now, &failed);
  if (have < npoints) {
    cli_error("sweep: interrupted%s: %ld of %ld points done, kept in '%s'; run again with "
              "--resume", cli_signal_name(), have, npoints, sw.part);
    status = CLI_FAILED;
    goto out;
  }
  /* resumed from a finished CSV: it holds every point already */
  if (!from_out && write_table(&sw, sw.out, "--out") != 0) {
    cli_error("sweep: the rows are kept in '%s'", sw.part);
    status = CLI_FAILED;
    goto out;
  }
  if (!from_out) unlink(sw.part);
  if (failed > 0) status = CLI_FAILED;
  if (!quiet)
    printf("sweep: %ld points (%ld run now, %ld failed) -> %s\n", npoints, run_now, failed, sw.out);
  if (!quiet && sw.per_rank) {
    /* rank 0's own: the rows its worker threads recorded */
    long others = 0;
    for (int r = 1; r < size; ++r) others += sw.per_rank[r];
    sw.per_rank[0] = run_now - others;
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
    if ((sw.mat && write_table(&sw, csv, "--out")) || draw_plot(&sw, csv, plot, plot_m))
      status = CLI_FAILED;
    else if (!quiet)
      printf("  figure: %s\n", plot);
  }

out:
  if (status == -1) status = CLI_OK; /* --help */
  ht_sweep_free(&sw.s);
  free(sw.per_rank);
  ht_config_free(&sw.base);
  ht_config_free(&design);
  cli_list_free(&dso.sets);
  free(sets);
#ifdef HT_HAVE_MPI
  if (mpi) {
    /* a rank that stopped early (interrupt) must not leave the others hanging */
    MPI_Barrier(MPI_COMM_WORLD);
    MPI_Finalize();
  }
#endif
  return status;
}
