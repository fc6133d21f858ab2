/* cli_tune.c -- `hydrotherm tune`: a controller's gains tuned over one or
 * more scenarios for a cost of tracking error and hydraulic power.
 *
 *   J = mean over the scenarios of  w_e e_ss_K + w_m e_max_K + w_p P_avg_W
 *
 * (the run's own metrics; --weights e=W,m=W,p=W, default e=1,m=0,p=0.002:
 * 1 K of steady-state error is worth 500 W).  The tuned parameters:
 *   pid, servo valves:  K_P, K_I, K_D
 *   pid, poppet valves: K_P_poppet, K_I_poppet, K_D_poppet
 *   lqi, mpc:           lq_weight_e_K, lq_weight_P_W, lq_weight_u_V
 * each as the log of its ratio to the starting value (the scenario's, or
 * --set), within a factor 10 either way, by NLopt's derivative-free BOBYQA
 * (LN_BOBYQA; --max-evals evaluations of J).  One evaluation runs every
 * scenario on its own worker thread (--jobs), each with its own
 * configuration and world.  The result is a parameter overlay
 *   params:
 *     K_P: ...
 * which ht_config_load_yaml loads over a scenario; --evaluate FILE runs the
 * scenarios with an overlay loaded and prints J (tests/cli_tune.sh: it
 * reproduces the tuned cost).
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli_opts.h"
#include "hydrotherm/hydrotherm_control.h"

#define TUNE_MAX_SCEN 64
#define TUNE_NP 3

typedef struct tune {
  int ns;
  ht_config* base[TUNE_MAX_SCEN];
  const char* files[TUNE_MAX_SCEN];
  const char* keys[TUNE_NP];
  double p0[TUNE_NP];
  double we, wm, wp;
  int jobs;
  /* one evaluation */
  double p[TUNE_NP];
  ht_metrics met[TUNE_MAX_SCEN];
  int rc[TUNE_MAX_SCEN];
  char err[TUNE_MAX_SCEN][256];
  int evals;
  double best_J, best_p[TUNE_NP];
  ht_metrics best_met[TUNE_MAX_SCEN];
  int failed;
  nlopt_opt opt;
} tune;

/* A scenario's run stops at an interrupt. */
static int run_sample(ht_world* w, void* user) {
  (void)w;
  (void)user;
  return cli_interrupted();
}

static void run_one(long i, void* ctx) {
  tune* T = ctx;
  ht_config* c = ht_config_clone(T->base[i]);
  char* err = T->err[i];
  err[0] = '\0';
  int rc = c ? HT_OK : HT_ENOMEM;
  for (int k = 0; rc == HT_OK && k < TUNE_NP; ++k) rc = ht_config_set(c, T->keys[k], T->p[k], err, 256);
  ht_world* w = NULL;
  /* an LQI or MPC is designed here: the design stops at an interrupt too */
  const ht_design_options design = {cli_stop, NULL, NULL};
  if (rc == HT_OK) rc = (w = ht_world_create()) ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) rc = ht_scenario_build(w, c, NULL, &design, err, 256);
  if (rc == HT_OK) rc = ht_world_init(w, NULL);
  double dur = 0;
  if (rc == HT_OK) ht_config_get(c, "duration_s", &dur);
  if (rc == HT_OK) rc = ht_world_run(w, dur, run_sample, NULL);
  if (rc == HT_OK && cli_interrupted()) {
    snprintf(err, 256, "interrupted%s", cli_signal_name());
    rc = HT_ESTATE;
  }
  if (rc == HT_OK) rc = ht_world_get_metrics(w, &T->met[i]);
  if (rc != HT_OK && !err[0] && w) snprintf(err, 256, "%s", ht_world_errmsg(w));
  T->rc[i] = rc;
  ht_world_free(&w);
  ht_config_free(&c);
}

static double cost_of(const tune* T, const ht_metrics* m) {
  double J = 0;
  for (int s = 0; s < T->ns; ++s) J += T->we * m[s].ess_K + T->wm * m[s].emax_K + T->wp * m[s].pavg_W;
  return J / T->ns;
}

/* J at parameters p (absolute values); a failed run: +1e6 */
static double evaluate(tune* T, const double* p) {
  memcpy(T->p, p, sizeof T->p);
  const cli_pool_ops ops = {run_one, NULL, NULL, NULL};
  cli_pool_run(T->ns, T->jobs, &ops, T);
  if (cli_interrupted()) T->failed = 1;
  for (int s = 0; s < T->ns; ++s)
    if (T->rc[s] != HT_OK) {
      cli_error("tune: %s: %s (%s) at %s=%g %s=%g %s=%g", T->files[s], T->err[s], ht_code_name(T->rc[s]),
                T->keys[0], p[0], T->keys[1], p[1], T->keys[2], p[2]);
      return 1e6;
    }
  return cost_of(T, T->met);
}

static double objective(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;
  tune* T = data;
  double p[TUNE_NP];
  for (unsigned k = 0; k < n; ++k) p[k] = T->p0[k] * exp(x[k]);
  const double J = evaluate(T, p);
  T->evals++;
  if (J < T->best_J) {
    T->best_J = J;
    memcpy(T->best_p, p, sizeof p);
    memcpy(T->best_met, T->met, sizeof(ht_metrics) * (size_t)T->ns);
  }
  fprintf(stderr, "tune: evaluation %d: J = %.6g (%s %.5g, %s %.5g, %s %.5g)\n", T->evals, J, T->keys[0], p[0],
          T->keys[1], p[1], T->keys[2], p[2]);
  if (T->failed && T->opt) nlopt_force_stop(T->opt);
  return J;
}

/* --weights: e=W,m=W,p=W, each key at most once, at least one; each W
 * finite, 0 <= W <= TUNE_W_MAX (J must stay finite: a failed run costs
 * 1e6). */
#define TUNE_W_MAX 1e6
static int parse_weights(const char* s, tune* T) {
  char buf[256];
  char what[128] = "";
  int seen[3] = {0, 0, 0}, n = 0;
  double w[3] = {T->we, T->wm, T->wp};
  if (strlen(s) >= sizeof buf) {
    snprintf(what, sizeof what, "too long");
    goto bad;
  }
  snprintf(buf, sizeof buf, "%s", s);
  for (char* p = buf;; ++n) {
    char* c = strchr(p, ',');
    if (c) *c = '\0';
    char* eq = strchr(p, '=');
    const int k = eq && eq - p == 1 ? (p[0] == 'e' ? 0 : p[0] == 'm' ? 1 : p[0] == 'p' ? 2 : -1) : -1;
    if (k < 0) {
      snprintf(what, sizeof what, "'%.40s' is not e=W, m=W or p=W", p);
      goto bad;
    }
    if (seen[k]++) {
      snprintf(what, sizeof what, "%c given twice", p[0]);
      goto bad;
    }
    char* end = NULL;
    const double v = strtod(eq + 1, &end);
    if (end == eq + 1 || *end || !isfinite(v) || !(v >= 0) || v > TUNE_W_MAX) {
      snprintf(what, sizeof what, "%c = '%.40s' is not a number from 0 to 1e6", p[0], eq + 1);
      goto bad;
    }
    w[k] = v;
    if (!c) break;
    p = c + 1;
  }
  T->we = w[0], T->wm = w[1], T->wp = w[2];
  return 0;
bad:
  cli_error("--weights '%s': %s: expected e=W,m=W,p=W, each key once (at least one), W a "
            "number from 0 to 1e6 (e per K of e_ss, m per K of e_max, p per W of P_avg)",
            s, what);
  return -1;
}

static int weights_opt(const cli_opt* o, const char* value, void* target) {
  (void)o;
  return parse_weights(value, target);
}

static const char k_about[] =
    "Tunes a controller's gains over the scenarios (NLopt LN_BOBYQA, derivative-free) for\n"
    "  J = mean over the scenarios of  w_e e_ss [K] + w_m e_max [K] + w_p P_avg [W]\n"
    "Tuned: pid K_P, K_I, K_D (poppet valves: K_P_poppet, K_I_poppet, K_D_poppet);\n"
    "lqi and mpc lq_weight_e_K, lq_weight_P_W, lq_weight_u_V; each within a factor 10\n"
    "of its starting value.  The scenarios of one evaluation run in parallel.\n"
    "With --evaluate FILE there is no tuning: J with the overlay FILE loaded over each\n"
    "scenario.\n";

static const char k_epilog[] =
    "examples:\n"
    "  hydrotherm tune examples/thesis/test02.yaml examples/thesis/test04.yaml --out gains.yaml\n"
    "  hydrotherm run examples/thesis/test02.yaml --params gains.yaml\n"
    "\n"
    "exit status: 0 tuned (or evaluated); 1 a run failed; 2 bad input.\n";

int cmd_tune(int argc, char** argv) {
  tune* T = calloc(1, sizeof *T);
  if (!T) return CLI_FAILED;
  T->we = 1.0;
  T->wm = 0.0;
  T->wp = 0.002;
  T->jobs = cli_default_jobs();
  const char* out = NULL;
  const char* eval_file = NULL;
  long max_evals = 40;
  int status = CLI_OK;
  int law_i = -1;
  static const char* const k_laws[] = {"pid", "lqi", "mpc"};
  cli_scenario_opts so = {0};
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
       .help = "no tuning: J and each scenario's metrics with the overlay FILE loaded (default: "
               "tune)"},
      {.name = "--jobs", .kind = CLI_INT, .target = &T->jobs, .arg = "N", .lo = 1,
       .hi = CLI_MAX_JOBS, .help = CLI_JOBS_HELP},
      {.name = "--max-evals", .kind = CLI_LONG, .target = &max_evals, .arg = "N", .lo = 1,
       .hi = 100000, .help = "evaluations of J (default: 40)"},
      CLI_SCENARIO_OPTS(&so),
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  int npos = 0;
  const cli_optset set = {.command = "tune",
                          .usage = "hydrotherm tune FILE.yaml... [OPTIONS]",
                          .about = k_about,
                          .tables = tables,
                          .pos = T->files,
                          .max_pos = TUNE_MAX_SCEN,
                          .npos = &npos,
                          .pos_name = "scenario file",
                          .epilog = k_epilog};
  const int parsed = cli_opts_parse(&set, argc, argv);
  const char** sets = so.sets.v;
  const int nsets = so.sets.n;
  const char* law = law_i >= 0 ? k_laws[law_i] : NULL;
  T->ns = npos;
  if (parsed == CLI_OPTS_HELP) {
    free(sets);
    free(T);
    return CLI_OK;
  }
  if (parsed != CLI_OK) status = CLI_BADINPUT;
  if (status == CLI_OK && T->ns == 0) {
    cli_error("tune: no scenario file (see 'hydrotherm tune --help')");
    status = CLI_BADINPUT;
  }
  char err[1024];
  double valve0 = -1;
  for (int s = 0; status == CLI_OK && s < T->ns; ++s) {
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
    if (law && ht_config_set_arg(c, !strcmp(law, "pid") ? "controller=pid" : !strcmp(law, "lqi") ? "controller=lqi" : "controller=mpc", err, sizeof err) != HT_OK) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    }
    for (int k = 0; status == CLI_OK && k < nsets; ++k)
      if (ht_config_set_arg(c, sets[k], err, sizeof err) != HT_OK) {
        cli_error("--set %s", err);
        status = CLI_BADINPUT;
      }
    double valve = 0, ctl = 0;
    ht_config_get(c, "valve", &valve);
    ht_config_get(c, "controller", &ctl);
    if (status == CLI_OK && s > 0 && valve != valve0) {
      cli_error("tune: %s: valve differs from %s's: tune servo and poppet scenarios separately", T->files[s], T->files[0]);
      status = CLI_BADINPUT;
    }
    valve0 = valve;
    if (status == CLI_OK && s == 0) {
      if (ctl > 0.5) {
        T->keys[0] = "lq_weight_e_K", T->keys[1] = "lq_weight_P_W", T->keys[2] = "lq_weight_u_V";
      } else if (valve > 0.5) {
        T->keys[0] = "K_P_poppet", T->keys[1] = "K_I_poppet", T->keys[2] = "K_D_poppet";
      } else {
        T->keys[0] = "K_P", T->keys[1] = "K_I", T->keys[2] = "K_D";
      }
      for (int k = 0; k < TUNE_NP; ++k) ht_config_get(c, T->keys[k], &T->p0[k]);
    }
  }
  if (status == CLI_OK && eval_file) {
    for (int s = 0; s < T->ns && status == CLI_OK; ++s)
      if (ht_config_load_params(T->base[s], eval_file, err, sizeof err) != HT_OK) {
        cli_error("%s", err);
        status = CLI_BADINPUT;
      }
    double p[TUNE_NP];
    for (int k = 0; status == CLI_OK && k < TUNE_NP; ++k) ht_config_get(T->base[0], T->keys[k], &p[k]);
    if (status == CLI_OK) {
      const double J = evaluate(T, p);
      if (J >= 1e6) status = CLI_FAILED;
      else {
        for (int s = 0; s < T->ns; ++s)
          printf("%s: e_ss %.4f K, e_max %.4f K, P_avg %.2f W\n", T->files[s], T->met[s].ess_K, T->met[s].emax_K,
                 T->met[s].pavg_W);
        printf("J = %.10g\n", J);
      }
    }
  } else if (status == CLI_OK) {
    for (int k = 0; k < TUNE_NP; ++k)
      if (!(T->p0[k] > 0)) {
        cli_error("tune: %s = %g: the start must be positive (the search is on its logarithm)", T->keys[k], T->p0[k]);
        status = CLI_BADINPUT;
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
    T->best_J = INFINITY;
    const double J0 = evaluate(T, T->p0);
    ht_metrics m0[TUNE_MAX_SCEN];
    memcpy(m0, T->met, sizeof(ht_metrics) * (size_t)T->ns);
    T->best_J = J0;
    memcpy(T->best_p, T->p0, sizeof T->p0);
    memcpy(T->best_met, T->met, sizeof(ht_metrics) * (size_t)T->ns);
    nlopt_opt opt = nlopt_create(NLOPT_LN_BOBYQA, TUNE_NP);
    double lb[TUNE_NP], ub[TUNE_NP], x[TUNE_NP] = {0}, step[TUNE_NP], fx = 0;
    for (int k = 0; k < TUNE_NP; ++k) lb[k] = -log(10.0), ub[k] = log(10.0), step[k] = 0.5;
    nlopt_set_lower_bounds(opt, lb);
    nlopt_set_upper_bounds(opt, ub);
    nlopt_set_initial_step(opt, step);
    T->opt = opt;
    nlopt_set_min_objective(opt, objective, T);
    nlopt_set_maxeval(opt, (int)max_evals);
    nlopt_set_xtol_rel(opt, 1e-3);
    /* interrupted in the first evaluation: no search */
    const nlopt_result res = T->failed ? NLOPT_FORCED_STOP : nlopt_optimize(opt, x, &fx);
    nlopt_destroy(opt);
    T->opt = NULL;
    if (T->failed) {
      cli_error("tune: interrupted after %d evaluations", T->evals);
      status = CLI_FAILED;
    } else {
      printf("tune: %d evaluations (NLopt LN_BOBYQA, result %d), J = mean of %g e_ss + %g e_max + %g P_avg\n",
             T->evals + 1, (int)res, T->we, T->wm, T->wp);
      for (int s = 0; s < T->ns; ++s)
        printf("  %s: e_ss %.4f -> %.4f K, e_max %.4f -> %.4f K, P_avg %.2f -> %.2f W\n", T->files[s], m0[s].ess_K,
               T->best_met[s].ess_K, m0[s].emax_K, T->best_met[s].emax_K, m0[s].pavg_W, T->best_met[s].pavg_W);
      printf("  J %.10g -> %.10g\n", J0, T->best_J);
      for (int k = 0; k < TUNE_NP; ++k) printf("  %s %.6g -> %.10g\n", T->keys[k], T->p0[k], T->best_p[k]);
      if (have_of) {
        char name[4096];
        ht_outfile_printf(&of, "# hydrotherm tune: J = mean over the scenarios of %g e_ss_K + %g e_max_K + %g P_avg_W = %.10g\n",
                          T->we, T->wm, T->wp, T->best_J);
        ht_outfile_printf(&of, "# scenarios:");
        for (int s = 0; s < T->ns; ++s) {
          ht_printable(name, sizeof name, T->files[s]); /* a comment line stays one line */
          ht_outfile_printf(&of, " %s", name);
        }
        ht_outfile_printf(&of, "\nparams:\n");
        for (int k = 0; k < TUNE_NP; ++k) ht_outfile_printf(&of, "  %s: %.17g\n", T->keys[k], T->best_p[k]);
        have_of = 0;
        if (cli_file_commit(&of)) status = CLI_FAILED;
        else printf("  overlay: %s\n", out);
      }
    }
  }
  if (have_of) cli_file_abort(&of);
  for (int s = 0; s < T->ns; ++s) ht_config_free(&T->base[s]);
  free(sets);
  free(T);
  return status;
}
