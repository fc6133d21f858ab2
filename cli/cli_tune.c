/* cli_tune.c -- `hydrotherm tune`: a controller's gains tuned over one or
 * more scenarios, and plants, for a cost of tracking error and hydraulic
 * power.
 *
 *   J = mean over the runs (scenarios x plants) of
 *       w_e e_ss_K + w_m e_max_K + w_p P_avg_W
 *
 * The tuning is the library's (ht_tune_run, hydrotherm_studies.h: which
 * gains, the plants' specs, the NLopt search, one evaluation's runs on
 * --jobs threads); this file reads the scenarios (each FILE, --params,
 * --controller, --set), hands over the --plant specs as given, prints each
 * evaluation and the result, and writes the overlay
 *   params:
 *     K_P: ...
 * which ht_config_load_yaml loads over a scenario; --evaluate FILE runs the
 * scenarios with an overlay loaded and prints J (tests/cli_tune.sh: it
 * reproduces the tuned cost).
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_opts.h"
#include "hydrotherm/hydrotherm_studies.h"

typedef struct tune {
  ht_config* base[HT_TUNE_MAX_SCEN];
  ht_config* design[HT_TUNE_MAX_SCEN]; /* --design-*: each file's (NULL: none) */
  const char* files[HT_TUNE_MAX_SCEN];
  double w[3]; /* e, m, p */
  int jobs;
} tune;

static int weights_opt(const cli_opt* o, const char* value, void* target) {
  (void)o;
  tune* T = target;
  char err[512];
  if (ht_tune_parse_weights(value, T->w, err, sizeof err) != HT_OK) {
    cli_error("%s", err);
    return -1;
  }
  return 0;
}

/* A failed run's line (the evaluation goes on with J = 1e6), and the
 * optimizer's evaluations on stderr. */
static int tune_progress(const ht_tune_eval* e, void* user) {
  const ht_tune_options* o = user;
  const char* keys[HT_TUNE_NP];
  double p0[HT_TUNE_NP];
  ht_tune_keys(o->scen[0], keys, p0);
  char name[1024];
  if (e->failed_run >= 0) ht_tune_run_name(o, e->failed_run, name, sizeof name);
  if (e->failed_run >= 0)
    cli_error("tune: %s: %s%s (%s) at %s=%g %s=%g %s=%g", name, e->err,
              e->code == HT_ESTATE && !strcmp(e->err, "interrupted") ? cli_signal_name() : "",
              ht_code_name(e->code), keys[0], e->p[0], keys[1], e->p[1], keys[2], e->p[2]);
  if (e->index > 0)
    fprintf(stderr, "tune: evaluation %d: J = %.6g (%s %.5g, %s %.5g, %s %.5g)\n", e->index, e->J,
            keys[0], e->p[0], keys[1], e->p[1], keys[2], e->p[2]);
  return 0;
}

static const char k_about[] =
    "Tunes a controller's gains over the scenarios (NLopt LN_BOBYQA, derivative-free) for\n"
    "  J = mean over the runs of  w_e e_ss [K] + w_m e_max [K] + w_p P_avg [W]\n"
    "a run being a scenario, or with --plant each scenario on each plant.\n"
    "Tuned: pid K_P, K_I, K_D (poppet valves: K_P_poppet, K_I_poppet, K_D_poppet);\n"
    "lqi and mpc lq_weight_e_K, lq_weight_P_W, lq_weight_u_V; each within a factor 10\n"
    "of its starting value.  The runs of one evaluation run in parallel.\n"
    "With --evaluate FILE there is no tuning: J with the overlay FILE loaded over each\n"
    "scenario.\n";

static const char k_epilog[] =
    "examples:\n"
    "  hydrotherm tune examples/thesis/test02.yaml examples/thesis/test04.yaml --out gains.yaml\n"
    "  hydrotherm run examples/thesis/test02.yaml --params gains.yaml\n"
    "  hydrotherm tune examples/thesis/test02.yaml --controller lqi --plant eps=0.483 \\\n"
    "      --plant examples/calibrate/bench_loop_gain.yaml --plant Q_in_W=18000,v_ram_ms=9.7222\n"
    "    (the LQI designed on test02.yaml, J over its runs on the three plants)\n"
    "\n"
    "exit status: 0 tuned (or evaluated); 1 a run failed; 2 bad input.\n";

int cmd_tune(int argc, char** argv) {
  tune* T = calloc(1, sizeof *T);
  ht_tune_result* R = calloc(1, sizeof *R);
  if (!T || !R) {
    free(T);
    free(R);
    return CLI_FAILED;
  }
  ht_tune_options o = HT_TUNE_OPTIONS_INIT;
  T->w[0] = o.w_e;
  T->w[1] = o.w_m;
  T->w[2] = o.w_p;
  T->jobs = cli_default_jobs();
  const char* out = NULL;
  const char* eval_file = NULL;
  long max_evals = o.max_evals;
  int status = CLI_OK;
  int law_i = -1;
  static const char* const k_laws[] = {"pid", "lqi", "mpc"};
  cli_scenario_opts so = {0};
  cli_design_opts dso = {0};
  cli_list plants = {0};
  const cli_opt opts[] = {
      {.name = "--controller", .kind = CLI_CHOICE, .target = &law_i, .arg = "pid|lqi|mpc",
       .help = "the law to tune (default: the scenarios' own, pid if none)"},
      {.name = "--weights", .kind = CLI_CALL, .target = T, .arg = "e=W,m=W,p=W", .call = weights_opt,
       .help = "w_e per K of e_ss, w_m per K of e_max, w_p per W of P_avg, each from 0 to 1e6, each key at most once (default: "
               "e=1,m=0,p=0.002: 1 K of steady-state error is worth 500 W)"},
      {.name = "--out", .kind = CLI_STR, .target = &out, .arg = "FILE",
       .help = "the tuned parameters as a parameter overlay (params: mapping) that --params of "
               "every command loads (default: none)"},
      {.name = "--evaluate", .kind = CLI_STR, .target = &eval_file, .arg = "FILE",
       .help = "no tuning: J and each run's metrics (one line per scenario, with --plant per "
               "scenario x plant) with the overlay FILE loaded (default: tune)"},
      {.name = "--plant", .kind = CLI_LIST, .target = &plants, .arg = "SPEC",
       .help = "also a plant: each scenario runs on each plant, J is the mean over all runs; SPEC "
               "is items separated by commas, an item with '=' KEY=VALUE (as --set), one "
               "without a parameter overlay FILE.yaml (as --params; at most one, first), applied "
               "after the scenario's own --params and --set: FILE.yaml, eps=0.483,Q_in_W=18000 "
               "or FILE.yaml,eps=0.483 (a file name with ',' or '=' cannot be given). Without "
               "--design-params/--design-set the law is designed on the scenario without the "
               "plant's changes. Repeatable (default: none, each scenario as it is)"},
      {.name = "--jobs", .kind = CLI_INT, .target = &T->jobs, .arg = "N", .lo = 1,
       .hi = CLI_MAX_JOBS, .help = CLI_JOBS_HELP},
      {.name = "--max-evals", .kind = CLI_LONG, .target = &max_evals, .arg = "N", .lo = 1,
       .hi = 100000, .help = "evaluations of J (default: 40)"},
      CLI_SCENARIO_OPTS(&so),
      CLI_DESIGN_OPTS(&dso),
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  int npos = 0;
  const cli_optset set = {.command = "tune",
                          .usage = "hydrotherm tune FILE.yaml... [OPTIONS]",
                          .about = k_about,
                          .tables = tables,
                          .pos = T->files,
                          .max_pos = HT_TUNE_MAX_SCEN,
                          .npos = &npos,
                          .pos_name = "scenario file",
                          .epilog = k_epilog};
  const int parsed = cli_opts_parse(&set, argc, argv);
  const char** sets = so.sets.v;
  const int nsets = so.sets.n;
  const char* law = law_i >= 0 ? k_laws[law_i] : NULL;
  const int ns = npos;
  if (parsed == CLI_OPTS_HELP) {
    cli_list_free(&dso.sets);
    cli_list_free(&plants);
    free(sets);
    free(T);
    free(R);
    return CLI_OK;
  }
  if (parsed != CLI_OK) status = CLI_BADINPUT;
  if (status == CLI_OK && ns == 0) {
    cli_error("tune: no scenario file (see 'hydrotherm tune --help')");
    status = CLI_BADINPUT;
  }
  char err[1024];
  for (int s = 0; status == CLI_OK && s < ns; ++s) {
    ht_config* c = T->base[s] = ht_config_create();
    if (!c) {
      status = CLI_FAILED;
      break;
    }
    if (ht_config_load_yaml(c, T->files[s], err, sizeof err) != HT_OK ||
        (so.params && ht_config_load_params(c, so.params, err, sizeof err) != HT_OK)) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
      break;
    }
    char law_set[32];
    snprintf(law_set, sizeof law_set, "controller=%s", law ? law : "");
    if (law && ht_config_set_arg(c, law_set, err, sizeof err) != HT_OK) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    }
    for (int k = 0; status == CLI_OK && k < nsets; ++k)
      if (ht_config_set_arg(c, sets[k], err, sizeof err) != HT_OK) {
        cli_error("--set %s", err);
        status = CLI_BADINPUT;
      }
  }
  /* design and plant apart: each file's law designed on the file with the
   * design options, tuned on the file with the run's */
  for (int s = 0; status == CLI_OK && s < ns; ++s)
    status = cli_design_config(T->files[s], &dso, &T->design[s]);
  cli_list_free(&dso.sets);
  if (status == CLI_OK && T->design[0]) o.design = (const ht_config* const*)T->design;
  o.scen = (const ht_config* const*)T->base;
  o.names = T->files;
  o.nscen = ns;
  o.plants = plants.v;
  o.nplants = plants.n;
  o.w_e = T->w[0];
  o.w_m = T->w[1];
  o.w_p = T->w[2];
  o.max_evals = (int)max_evals;
  o.jobs = T->jobs;
  o.progress = tune_progress;
  o.stop = cli_stop;
  o.user = &o;
  int rc = HT_OK;
  if (status == CLI_OK && (rc = ht_tune_check(&o, !eval_file, err, sizeof err)) != HT_OK) {
    cli_error("%s", err);
    status = cli_status_of(rc);
  }
  if (status == CLI_OK && eval_file) {
    for (int s = 0; s < ns && status == CLI_OK; ++s)
      if (ht_config_load_params(T->base[s], eval_file, err, sizeof err) != HT_OK) {
        cli_error("%s", err);
        status = CLI_BADINPUT;
      }
    /* the first scenario's gains (the overlay's) on every scenario */
    const char* keys[HT_TUNE_NP];
    double p[HT_TUNE_NP];
    if (status == CLI_OK) ht_tune_keys(T->base[0], keys, p);
    if (status == CLI_OK && !out) {
      double J = 0;
      if ((rc = ht_tune_evaluate(&o, p, &J, R->m, err, sizeof err)) != HT_OK) {
        cli_error("%s", err);
        status = CLI_FAILED;
      } else {
        for (int i = 0; i < ht_tune_nruns(&o); ++i) {
          char name[1024];
          ht_tune_run_name(&o, i, name, sizeof name);
          printf("%s: e_ss %.4f K, e_max %.4f K, P_avg %.2f W\n", name, R->m[i].ess_K,
                 R->m[i].emax_K, R->m[i].pavg_W);
        }
        printf("J = %.10g\n", J);
      }
    }
  }
  /* the output after every input is read (the scenarios, --params,
   * --evaluate: an overlay over one of them is refused), before any run */
  ht_outfile of = {0};
  int have_of = 0;
  if (status == CLI_OK && out && !eval_file) {
    if (cli_file_open_as(&of, out, "--out", "yaml yml")) status = CLI_BADINPUT;
    else have_of = 1;
  }
  if (status == CLI_OK && out && eval_file) {
    cli_error("tune: --out writes the tuned gains: --evaluate tunes nothing");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && !eval_file) {
    rc = ht_tune_run(&o, R, err, sizeof err);
    if (rc != HT_OK) {
      cli_error("%s", err);
      status = rc == HT_ESTATE ? CLI_FAILED : cli_status_of(rc);
    } else {
      printf("tune: %d evaluations (NLopt LN_BOBYQA, result %d), J = mean of %g e_ss + %g e_max + %g P_avg\n",
             R->evals, R->nlopt_result, o.w_e, o.w_m, o.w_p);
      for (int i = 0; i < ht_tune_nruns(&o); ++i) {
        char name[1024];
        ht_tune_run_name(&o, i, name, sizeof name);
        printf("  %s: e_ss %.4f -> %.4f K, e_max %.4f -> %.4f K, P_avg %.2f -> %.2f W\n", name,
               R->m0[i].ess_K, R->m[i].ess_K, R->m0[i].emax_K, R->m[i].emax_K, R->m0[i].pavg_W,
               R->m[i].pavg_W);
      }
      printf("  J %.10g -> %.10g\n", R->J0, R->J);
      for (int k = 0; k < HT_TUNE_NP; ++k) printf("  %s %.6g -> %.10g\n", R->keys[k], R->p0[k], R->p[k]);
      if (have_of) {
        ht_tune_write_overlay(&o, R, of.f); /* a failed write fails the commit */
        have_of = 0;
        if (cli_file_commit(&of)) status = CLI_FAILED;
        else printf("  overlay: %s\n", out);
      }
    }
  }
  if (have_of) cli_file_abort(&of);
  for (int s = 0; s < ns; ++s) ht_config_free(&T->base[s]), ht_config_free(&T->design[s]);
  cli_list_free(&plants);
  free(sets);
  free(T);
  free(R);
  return status;
}
