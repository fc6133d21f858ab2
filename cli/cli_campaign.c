/* cli_campaign.c -- `hydrotherm campaign`: the servo-valve tests 1-10 of
 * Frick (2007), Table 4.3, and the poppet-valve tests 11-20, Table 4.4 (--valves),
 * run from examples/thesis/testNN.yaml, printed side
 * by side with the thesis's measured e_ss, e_max and P_avg, and written to
 * DIR/campaign.json and DIR/testNN.csv.
 *
 * The scenario directory is the first of: --examples DIR, $HT_EXAMPLES_DIR,
 * ./examples/thesis, <executable's dir>/../examples/thesis,
 * <executable's dir>/../share/hydrotherm/examples/thesis, and the source tree
 * this program was compiled from.  Every scenario (with the --set overrides) is
 * checked before the first run, so bad input stops the campaign before any
 * time is spent or any file is written.  The tests, the thesis's values and
 * the parallel runs are the library's (ht_thesis_tests, ht_campaign_run:
 * plugin/studies/campaign.c); this file finds the scenarios, runs each
 * through cli_run_scenario (the library's run, ht_run_config, into the results
 * CSV and the progress line) and prints.
 */
#define _XOPEN_SOURCE 700
#include "cli.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

#define NTESTS HT_THESIS_TESTS
typedef ht_thesis_test thesis_test;

static const char k_campaign_about[] =
    "Runs the servo-valve tests of Table 4.3 (examples/thesis/test01.yaml ...\n"
    "test10.yaml) and/or the poppet-valve tests of Table 4.4 (test11.yaml ...\n"
    "test20.yaml), prints e_ss, e_max and P_avg beside the thesis's measured values,\n"
    "and writes DIR/campaign.json and DIR/testNN.csv.\n";
static const char k_campaign_epilog[] =
    "examples:\n"
    "  hydrotherm campaign --valves all --jobs 2\n"
    "  hydrotherm campaign --tests 1-3 --params fitted.yaml --set duration_s=400\n"
    "\n"
    "exit status: 0 every test ran; 1 a test failed (the others still run and are\n"
    "reported), or a figure could not be drawn; 2 bad input (nothing is run or\n"
    "written).\n";

/* snprintf for paths; -1 when the result would not fit. */
static int fmt_path(char* out, size_t n, const char* fmt, ...)
    __attribute__((format(printf, 3, 4)));
static int fmt_path(char* out, size_t n, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  const int k = vsnprintf(out, n, fmt, ap);
  va_end(ap);
  return (k < 0 || (size_t)k >= n) ? -1 : 0;
}

static int is_dir(const char* path) {
  struct stat st;
  return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

static int has_tests(const char* dir) {
  char f[PATH_MAX + 32];
  return fmt_path(f, sizeof f, "%s/test01.yaml", dir) == 0 && access(f, R_OK) == 0;
}

/* Directory part of a path, in place ("a/b/c" -> "a/b"; "c" -> "."). */
static void dirname_inplace(char* p) {
  char* s = strrchr(p, '/');
  if (s == p)
    p[1] = '\0';
  else if (s)
    *s = '\0';
  else
    strcpy(p, ".");
}

static int find_examples(const char* opt, char* out, size_t outlen) {
  if (opt) {
    if (!is_dir(opt)) {
      cli_error("--examples '%s': no such directory", opt);
      return -1;
    }
    return fmt_path(out, outlen, "%s", opt);
  }
  const char* env = getenv("HT_EXAMPLES_DIR");
  if (env && *env) {
    if (!is_dir(env)) {
      cli_error("HT_EXAMPLES_DIR='%s': no such directory", env);
      return -1;
    }
    return fmt_path(out, outlen, "%s", env);
  }
  char cand[4][PATH_MAX + 64];
  int nc = 0;
  fmt_path(cand[nc++], sizeof cand[0], "examples/thesis");
  char exe[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n > 0) {
    exe[n] = '\0';
    dirname_inplace(exe);
    if (fmt_path(cand[nc], sizeof cand[0], "%s/../examples/thesis", exe) == 0) ++nc;
    if (fmt_path(cand[nc], sizeof cand[0], "%s/../share/hydrotherm/examples/thesis", exe) == 0)
      ++nc;
  }
  /* the source tree this program was built from (CMakeLists.txt), for a
   * build directory anywhere; __FILE__ would not do, since a compiler cache
   * may rewrite it relative to the build */
#ifdef HT_SOURCE_DIR
  if (fmt_path(cand[nc], sizeof cand[0], "%s/examples/thesis", HT_SOURCE_DIR) == 0) ++nc;
#endif
  for (int i = 0; i < nc; ++i)
    if (has_tests(cand[i])) {
      char real[PATH_MAX];
      return fmt_path(out, outlen, "%s", realpath(cand[i], real) ? real : cand[i]);
    }
  cli_error(
      "cannot find the thesis scenarios (test01.yaml): give --examples DIR or set "
      "HT_EXAMPLES_DIR");
  return -1;
}

typedef struct outcome {
  int ran;
  int status;
  char yaml[sizeof ((ht_campaign_item*)0)->yaml]; /* the item's path, whole */
  char csv[PATH_MAX + 32];
  cli_run_result r;
} outcome;

static void print_header(void) {
  printf("                                 |        model           |   thesis (Table 4.3/4.4)\n");
  printf(
      "test  ref    Q_in  disturbance   |  ess_K emax_K  pavg_W  |  ess_K emax_K  pavg_W   "
      "wall_s\n");
}

static void print_row(const thesis_test* t, const outcome* o) {
  const char* dist = t->heat && t->ram ? "4 kW+35 kph" : t->heat ? "4 kW" : t->ram ? "35 kph" : "-";
  printf("%4d  %-5s %4.0f kW %-12s |", t->no, t->sine ? "sine" : "fixed", t->Q_kW, dist);
  if (o->r.have_metrics)
    printf(" %6.2f %6.2f %7.2f  |", o->r.metrics.ess_K, o->r.metrics.emax_K, o->r.metrics.pavg_W);
  else
    printf(" %6s %6s %7s  |", "-", "-", "-");
  printf(" %6.2f %6.2f %7.2f  %7.1f%s\n", t->ess_K, t->emax_K, t->pavg_W, o->r.wall_s,
         o->status == CLI_OK ? "" : "  FAILED");
  fflush(stdout);
}

typedef struct campaign_doc {
  const char* examples;
  const char* integrator;
  const char* const* sets;
  int nsets;
  const outcome* o; /* indexed 1..10 */
} campaign_doc;

static void write_json(FILE* f, const campaign_doc* d) {
  fputs("{\n  \"thesis\": \"Frick (2007), Tables 4.3 (servo, 1-10) and 4.4 (poppet, 11-20), PID\",\n", f);
  fputs("  \"examples_dir\": ", f);
  ht_json_string(f, d->examples);
  fputs(",\n  \"integrator\": ", f);
  ht_json_string(f, d->integrator ? d->integrator : "cvode");
  fputs(",\n  \"sets\": [", f);
  for (int i = 0; i < d->nsets; ++i) {
    if (i) fputs(", ", f);
    ht_json_string(f, d->sets[i]);
  }
  fputs("],\n  \"tests\": [", f);
  int first = 1;
  for (int k = 0; k < NTESTS; ++k) {
    const thesis_test* t = &ht_thesis_tests()[k];
    const outcome* o = &d->o[t->no];
    if (!o->ran) continue;
    fprintf(f, "%s\n    {\n      \"test\": %d,\n      \"reference\": \"%s\",\n", first ? "" : ",",
            t->no, t->sine ? "sine" : "fixed");
    first = 0;
    const ht_json_num q[] = {{"Q_in_kW", t->Q_kW}};
    ht_json_numbers(f, "      ", "", q, 1);
    fprintf(f, ",\n      \"heat_disturbance\": %s,\n      \"ram_air\": %s,\n", t->heat ? "true" : "false",
            t->ram ? "true" : "false");
    fputs("      \"file\": ", f);
    ht_json_string(f, o->yaml);
    fputs(",\n      \"csv\": ", f);
    ht_json_string(f, o->csv);
    fprintf(f, ",\n      \"status\": \"%s\",\n      \"model\": ",
            o->status == CLI_OK ? "ok" : "failed");
    cli_write_metrics_json(f, &o->r, "      ");
    const ht_json_num th[] = {{"ess_K", t->ess_K}, {"emax_K", t->emax_K}, {"pavg_W", t->pavg_W}};
    fputs(",\n      \"thesis\": {", f);
    ht_json_numbers(f, "", ", ", th, 3);
    fputs("}\n    }", f);
  }
  fputs("\n  ]\n}\n", f);
}

/* DIR/<label>.png from a test's CSV; 0 ok, reports and returns -1. */
static int plot_one(const char* dir, const char* label, const char* csv) {
  char fig[PATH_MAX + 32], err[1024];
  if (fmt_path(fig, sizeof fig, "%s/%s.png", dir, label)) {
    cli_error("--plot '%s': path too long", dir);
    return -1;
  }
  if (ht_plot(csv, fig, HT_PLOT_RUN, err, sizeof err) != HT_OK) {
    cli_error("plot %s: %s", label, err);
    return -1;
  }
  return 0;
}

/* DIR/summary.csv (model and Table 4.3/4.4 per test) and DIR/summary.png. */
static int plot_summary(const char* dir, const outcome* o, const int want[NTESTS + 1]) {
  char csv[PATH_MAX + 32], fig[PATH_MAX + 32], err[1024];
  if (fmt_path(csv, sizeof csv, "%s/summary.csv", dir) ||
      fmt_path(fig, sizeof fig, "%s/summary.png", dir)) {
    cli_error("--plot '%s': path too long", dir);
    return -1;
  }
  cli_file f;
  if (cli_file_open_as(&f, csv, "--plot", "csv")) return -1;
  fputs("test,ess_K,emax_K,pavg_W,ess_K_thesis,emax_K_thesis,pavg_W_thesis\n", f.f);
  int n = 0;
  for (int k = 0; k < NTESTS; ++k) {
    const thesis_test* t = &ht_thesis_tests()[k];
    const outcome* r = &o[t->no];
    if (!want[t->no] || !r->ran) continue;
    const double nan = NAN;
    fprintf(f.f, "%d,%.6g,%.6g,%.6g,%g,%g,%g\n", t->no,
            r->r.have_metrics ? r->r.metrics.ess_K : nan,
            r->r.have_metrics ? r->r.metrics.emax_K : nan,
            r->r.have_metrics ? r->r.metrics.pavg_W : nan, t->ess_K, t->emax_K, t->pavg_W);
    ++n;
  }
  if (cli_file_commit(&f)) return -1;
  if (n == 0) return 0;
  if (ht_plot(csv, fig, HT_PLOT_SUMMARY, err, sizeof err) != HT_OK) {
    cli_error("plot summary: %s", err);
    return -1;
  }
  printf("wrote %s and the test figures in %s/\n", fig, dir);
  return 0;
}

/* The runs of a campaign, one item per test (ht_campaign_run, --jobs). */
typedef struct campaign_job {
  outcome* o;
  const char* const* sets;
  int nsets;
  const char* params;
  const char* integrator;
  long every;
  int quiet;
  const char* plot_dir;
  const cli_design_opts* design; /* --design-params, --design-set */
  int failed;
} campaign_job;

/* The library's runner: one test through cli_run_scenario (its CSV). */
static void campaign_work(long k, ht_campaign_item* it, void* ctx) {
  (void)k;
  campaign_job* j = ctx;
  const int t = it->test->no;
  char label[16];
  snprintf(label, sizeof label, "test%02d", t);
  cli_run_spec spec = {.yaml_path = it->yaml,
                       .params_path = j->params,
                       .sets = j->sets,
                       .nsets = j->nsets,
                       .csv_path = j->o[t].csv,
                       .integrator = j->integrator,
                       .every = j->every,
                       .quiet = j->quiet,
                       .label = label};
  ht_config* dcfg = NULL; /* the test's design configuration */
  j->o[t].status = cli_design_config(it->yaml, j->design, &dcfg);
  spec.design = dcfg;
  spec.design_opts = j->design;
  if (j->o[t].status == CLI_OK) j->o[t].status = cli_run_scenario(&spec, &j->o[t].r);
  ht_config_free(&dcfg);
  it->status = j->o[t].status == CLI_OK ? HT_OK : j->o[t].status == CLI_BADINPUT ? HT_EINVAL
                                                                                  : HT_ESOLVER;
  it->have_metrics = j->o[t].r.have_metrics;
  it->metrics = j->o[t].r.metrics;
  it->wall_s = j->o[t].r.wall_s;
}

/* In test order: the table row and the figure. */
static int campaign_emit(long k, const ht_campaign_item* it, void* ctx) {
  (void)k;
  campaign_job* j = ctx;
  const thesis_test* tt = it->test;
  outcome* r = &j->o[tt->no];
  r->ran = 1; /* reported: what ran beyond an interrupt is not */
  if (r->status != CLI_OK) j->failed = 1;
  print_row(tt, r);
  char label[16];
  snprintf(label, sizeof label, "test%02d", tt->no);
  if (j->plot_dir && r->r.rows > 0 && plot_one(j->plot_dir, label, r->csv)) j->failed = 1;
  return cli_interrupted();
}

static void write_json_cb(FILE* f, const void* arg) {
  write_json(f, arg);
}

int cmd_campaign(int argc, char** argv) {
  const char* out_dir = "campaign";
  const char* tests = NULL;
  const char* valves = "servo";
  const char* examples_opt = NULL;
  const char* integrator = NULL;
  const char* plot_dir = NULL;
  long every = 1;
  int quiet = 0, status = CLI_OK, jobs = cli_default_jobs();
  cli_scenario_opts so = {0};
  cli_design_opts dso = {0};
  const cli_opt opts[] = {
      {.name = "--out", .kind = CLI_STR, .target = &out_dir, .arg = "DIR",
       .help = "output directory, created if missing (default: campaign)"},
      {.name = "--tests", .kind = CLI_STR, .target = &tests, .arg = "LIST",
       .help = "tests to run (1-20), e.g. 1-10, 2,4,6 or 1-3,19 (default: as --valves)"},
      {.name = "--valves", .kind = CLI_STR, .target = &valves, .arg = "KIND",
       .help = "servo: tests 1-10 (Table 4.3), poppet: tests 11-20 (Table 4.4), all: 1-20 "
               "(default: servo; --tests wins)"},
      CLI_SCENARIO_OPTS(&so),
      CLI_DESIGN_OPTS(&dso),
      {.name = "--examples", .kind = CLI_STR, .target = &examples_opt, .arg = "DIR",
       .help = "where testNN.yaml are (default: $HT_EXAMPLES_DIR, else ./examples/thesis, else "
               "../examples/thesis or ../share/hydrotherm/examples/thesis beside the executable, "
               "else the source tree it was built from)"},
      {.name = "--integrator", .kind = CLI_STR, .target = &integrator, .arg = "NAME",
       .help = "cvode (default) | rkm | cpodes"},
      {.name = "--every", .kind = CLI_LONG, .target = &every, .arg = "N", .lo = 1, .hi = INFINITY,
       .help = "write every N-th controller sample to the CSVs (default: 1)"},
      {.name = "--plot", .kind = CLI_STR, .target = &plot_dir, .arg = "DIR",
       .help = "draw DIR/testNN.png (the run's figure, Figures 4.10/4.13) for every test and "
               "DIR/summary.png, bars of e_ss [K], e_max [K] and P_avg [W] against Tables "
               "4.3/4.4 (data in DIR/summary.csv); DIR is created if missing; needs gnuplot "
               "(default: none)"},
      {.name = "--jobs", .kind = CLI_INT, .target = &jobs, .arg = "N", .lo = 1, .hi = CLI_MAX_JOBS,
       .help = "run N tests at a time, one world per thread; the results are the same for every "
               "N, bit for bit, and printed in test order (default: the machine's cores)"},
      {.name = "--quiet", .alias = "-q", .kind = CLI_FLAG, .target = &quiet,
       .help = "no progress line (with --jobs above 1 there is none)"},
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "campaign",
                          .usage = "hydrotherm campaign [OPTIONS]",
                          .about = k_campaign_about,
                          .tables = tables,
                          .epilog = k_campaign_epilog};
  status = cli_opts_parse(&set, argc, argv);
  if (status != CLI_OK) return cli_opts_end(status, &so.sets, &dso.sets);
  const char** sets = so.sets.v;
  const int nsets = so.sets.n;
  const char* params = so.params;
  outcome* o = calloc(NTESTS + 1, sizeof *o);
  if (!o) {
    free(sets);
    cli_list_free(&dso.sets);
    cli_error("out of memory");
    return CLI_FAILED;
  }

  /* Check everything before the first run. */
  int want[NTESTS + 1];
  char examples[PATH_MAX + 64];
  ht_integrator integ;
  char err[1024];
  if (status == CLI_OK && ht_campaign_select(tests, valves, want, err, sizeof err) != HT_OK) {
    cli_error("%s", err);
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && integrator && ht_integrator_from_name(integrator, &integ) != HT_OK) {
    cli_error("--integrator '%s': expected cvode, rkm or cpodes", integrator);
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && cli_check_sets(sets, nsets) != CLI_OK) status = CLI_BADINPUT;
  if (status == CLI_OK && cli_check_sets(dso.sets.v, dso.sets.n) != CLI_OK) status = CLI_BADINPUT;
  if (status == CLI_OK && find_examples(examples_opt, examples, sizeof examples))
    status = CLI_BADINPUT;
  ht_campaign_options co = HT_CAMPAIGN_OPTIONS_INIT;
  co.examples_dir = examples;
  co.want = want;
  co.params_path = params;
  co.sets = sets;
  co.nsets = nsets;
  co.integrator = integrator;
  co.jobs = jobs;
  co.stop = cli_stop;
  static ht_campaign_item items[NTESTS];
  int nitems = 0;
  if (status == CLI_OK) {
    nitems = ht_campaign_prepare(&co, items, err, sizeof err);
    if (nitems < 0) {
      cli_error("%s", err);
      status = cli_status_of(nitems);
    }
  }
  for (int k = 0; k < nitems && status == CLI_OK; ++k) {
    const int t = items[k].test->no;
    snprintf(o[t].yaml, sizeof o[t].yaml, "%s", items[k].yaml);
    if (fmt_path(o[t].csv, sizeof o[t].csv, "%s/test%02d.csv", out_dir, t)) {
      cli_error("--out or --examples: path too long");
      status = CLI_BADINPUT;
    }
  }
  /* the outputs, against the inputs just loaded, before the first run: the
   * directories (made here, removed again when a file in them is refused),
   * every results CSV, campaign.json, and with --plot every figure */
  int made_out = 0, made_plot = 0;
  if (status == CLI_OK && cli_out_dir("--out", out_dir, &made_out)) status = CLI_BADINPUT;
  if (status == CLI_OK && plot_dir && cli_out_dir("--plot", plot_dir, &made_plot))
    status = CLI_BADINPUT;
  for (int k = 0; k < nitems && status == CLI_OK; ++k) {
    const int t = items[k].test->no;
    char fig[PATH_MAX + 32];
    if (ht_outfile_check(o[t].csv, "--out", "csv", 1, err, sizeof err) != HT_OK) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    } else if (plot_dir && fmt_path(fig, sizeof fig, "%s/test%02d.png", plot_dir, t)) {
      cli_error("--plot '%s': path too long", plot_dir);
      status = CLI_BADINPUT;
    } else if (plot_dir && cli_check_figure_path(fig)) {
      status = CLI_BADINPUT;
    }
  }
  if (status == CLI_OK && plot_dir) {
    char csv[PATH_MAX + 32], fig[PATH_MAX + 32];
    if (fmt_path(csv, sizeof csv, "%s/summary.csv", plot_dir) ||
        fmt_path(fig, sizeof fig, "%s/summary.png", plot_dir)) {
      cli_error("--plot '%s': path too long", plot_dir);
      status = CLI_BADINPUT;
    } else if (cli_check_figure_path(fig)) {
      status = CLI_BADINPUT;
    } else if (ht_outfile_check(csv, "--plot", "csv", 1, err, sizeof err) != HT_OK) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    }
  }
  char json_path[PATH_MAX + 32];
  cli_file jf = {0};
  if (status == CLI_OK) {
    if (fmt_path(json_path, sizeof json_path, "%s/campaign.json", out_dir)) {
      cli_error("--out '%s': path too long", out_dir);
      status = CLI_BADINPUT;
    } else if (cli_file_open_as(&jf, json_path, "--out", "json")) {
      status = CLI_BADINPUT;
    }
  }
  if (status != CLI_OK) {
    if (made_plot) rmdir(plot_dir);
    if (made_out) rmdir(out_dir);
    free(sets);
    cli_list_free(&dso.sets);
    free(o);
    return status;
  }

  print_header();
  campaign_job job = {.o = o, .sets = sets, .nsets = nsets, .params = params,
                      .integrator = integrator, .every = every, .quiet = quiet || jobs > 1,
                      .plot_dir = plot_dir, .design = &dso};
  co.run = campaign_work;
  co.progress = campaign_emit;
  co.user = &job;
  if (ht_campaign_run(&co, items, nitems) < 0) {
    cli_error("out of memory");
    job.failed = 1;
  }
  int failed = job.failed;
  if (plot_dir && plot_summary(plot_dir, o, want)) failed = 1;
  campaign_doc doc = {examples, integrator, sets, nsets, o};
  write_json_cb(jf.f, &doc);
  if (cli_file_commit(&jf))
    failed = 1;
  else
    printf("wrote %s and the results CSVs in %s/\n", json_path, out_dir);
  free(sets);
  cli_list_free(&dso.sets);
  free(o);
  return failed ? CLI_FAILED : CLI_OK;
}
