/* cli_tune.c -- `hydrotherm tune`: a controller's gains tuned over one or
 * more scenarios for a cost of tracking error and hydraulic power (issue 11).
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

static void run_one(long i, void* ctx) {
  tune* T = ctx;
  ht_config* c = ht_config_clone(T->base[i]);
  char* err = T->err[i];
  err[0] = '\0';
  int rc = c ? HT_OK : HT_ENOMEM;
  for (int k = 0; rc == HT_OK && k < TUNE_NP; ++k) rc = ht_config_set(c, T->keys[k], T->p[k], err, 256);
  ht_controller law = {0};
  ht_world* w = NULL;
  if (rc == HT_OK) rc = ht_scenario_controller_create(c, &law, err, 256);
  if (rc == HT_OK) rc = (w = ht_world_create()) ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) rc = ht_bench_build(w, c, NULL);
  if (rc == HT_OK) rc = ht_world_set_controller(w, &law);
  if (rc == HT_OK) rc = ht_world_init(w, NULL);
  double dur = 0;
  if (rc == HT_OK) ht_config_get(c, "duration_s", &dur);
  if (rc == HT_OK) rc = ht_world_run(w, dur, NULL, NULL);
  if (rc == HT_OK) rc = ht_world_get_metrics(w, &T->met[i]);
  if (rc != HT_OK && !err[0] && w) snprintf(err, 256, "%s", ht_world_errmsg(w));
  T->rc[i] = rc;
  ht_world_free(&w);
  ht_controller_free(&law);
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

static int parse_weights(const char* s, tune* T) {
  char buf[256];
  snprintf(buf, sizeof buf, "%s", s);
  for (char* tok = strtok(buf, ","); tok; tok = strtok(NULL, ",")) {
    char* eq = strchr(tok, '=');
    char* end = NULL;
    if (!eq) goto bad;
    const double v = strtod(eq + 1, &end);
    if (end == eq + 1 || *end || !(v >= 0) || !isfinite(v)) goto bad;
    if (eq - tok == 1 && tok[0] == 'e') T->we = v;
    else if (eq - tok == 1 && tok[0] == 'm') T->wm = v;
    else if (eq - tok == 1 && tok[0] == 'p') T->wp = v;
    else goto bad;
  }
  return 0;
bad:
  cli_error("--weights '%s': expected e=W,m=W,p=W (non-negative numbers; e per K of e_ss, m per K of e_max, p per W of P_avg)", s);
  return -1;
}

static void usage(FILE* f) {
  fputs("usage: hydrotherm tune FILE.yaml... [--controller pid|lqi|mpc] [--weights e=W,m=W,p=W]\n"
        "                       [--out gains.yaml] [--jobs N] [--max-evals N] [--set KEY=VALUE ...]\n"
        "       hydrotherm tune FILE.yaml... --evaluate gains.yaml [--controller ...] [--set ...]\n"
        "\n"
        "Tunes a controller's gains over the scenarios (NLopt LN_BOBYQA, derivative-free) for\n"
        "  J = mean over the scenarios of  w_e e_ss [K] + w_m e_max [K] + w_p P_avg [W]\n"
        "Tuned: pid K_P, K_I, K_D (poppet valves: K_P_poppet, K_I_poppet, K_D_poppet);\n"
        "lqi and mpc lq_weight_e_K, lq_weight_P_W, lq_weight_u_V; each within a factor 10\n"
        "of its starting value.  The scenarios of one evaluation run in parallel.\n"
        "\n"
        "  --controller LAW   the law to tune (default: the scenarios' own, pid if none)\n"
        "  --weights LIST     w_e, w_m, w_p (default e=1,m=0,p=0.002)\n"
        "  --out FILE         the tuned parameters as a parameter overlay (params: mapping)\n"
        "  --jobs N           worker threads (default: the machine's cores)\n"
        "  --max-evals N      evaluations of J (default 40)\n"
        "  --set KEY=VALUE    applied to every scenario first (also the starting values)\n"
        "  --evaluate FILE    no tuning: J with the overlay FILE loaded over each scenario\n",
        f);
}

int cmd_tune(int argc, char** argv) {
  tune* T = calloc(1, sizeof *T);
  if (!T) return CLI_FAILED;
  T->we = 1.0;
  T->wm = 0.0;
  T->wp = 0.002;
  T->jobs = cli_default_jobs();
  const char* law = NULL;
  const char* out = NULL;
  const char* eval_file = NULL;
  const char* sets[256];
  int nsets = 0;
  long max_evals = 40;
  int status = CLI_OK;
  for (int i = 1; i < argc && status == CLI_OK; ++i) {
    const char* v = NULL;
    int r;
    if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help")) {
      usage(stdout);
      free(T);
      return CLI_OK;
    } else if ((r = cli_opt_value(argc, argv, &i, "--controller", &v))) {
      if (r < 0) status = CLI_BADINPUT;
      else if (strcmp(v, "pid") && strcmp(v, "lqi") && strcmp(v, "mpc")) {
        cli_error("--controller '%s': expected pid, lqi or mpc", v);
        status = CLI_BADINPUT;
      } else law = v;
    } else if ((r = cli_opt_value(argc, argv, &i, "--weights", &v))) {
      if (r < 0 || parse_weights(v, T)) status = CLI_BADINPUT;
    } else if ((r = cli_opt_value(argc, argv, &i, "--out", &v))) {
      if (r < 0) status = CLI_BADINPUT;
      else out = v;
    } else if ((r = cli_opt_value(argc, argv, &i, "--evaluate", &v))) {
      if (r < 0) status = CLI_BADINPUT;
      else eval_file = v;
    } else if ((r = cli_opt_value(argc, argv, &i, "--jobs", &v))) {
      if (r < 0 || cli_parse_jobs(v, &T->jobs)) status = CLI_BADINPUT;
    } else if ((r = cli_opt_value(argc, argv, &i, "--max-evals", &v))) {
      if (r < 0 || cli_parse_count("--max-evals", v, 1, 100000, &max_evals)) status = CLI_BADINPUT;
    } else if ((r = cli_opt_value(argc, argv, &i, "--set", &v))) {
      if (r < 0) status = CLI_BADINPUT;
      else if (nsets == 256) {
        cli_error("--set: at most 256");
        status = CLI_BADINPUT;
      } else sets[nsets++] = v;
    } else if (argv[i][0] == '-') {
      cli_error("tune: unknown option '%s' (see 'hydrotherm tune --help')", argv[i]);
      status = CLI_BADINPUT;
    } else if (T->ns == TUNE_MAX_SCEN) {
      cli_error("tune: at most %d scenarios", TUNE_MAX_SCEN);
      status = CLI_BADINPUT;
    } else {
      T->files[T->ns++] = argv[i];
    }
  }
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
    if (ht_config_load_yaml(c, T->files[s], err, sizeof err) != HT_OK) {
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
      if (ht_config_load_yaml(T->base[s], eval_file, err, sizeof err) != HT_OK) {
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
    const nlopt_result res = nlopt_optimize(opt, x, &fx);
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
      if (out) {
        char tmp[4096];
        snprintf(tmp, sizeof tmp, "%s.tmp", out);
        FILE* f = fopen(tmp, "w");
        if (!f) {
          cli_error("--out '%s': cannot write", out);
          status = CLI_FAILED;
        } else {
          fprintf(f, "# hydrotherm tune: J = mean over the scenarios of %g e_ss_K + %g e_max_K + %g P_avg_W = %.10g\n",
                  T->we, T->wm, T->wp, T->best_J);
          fprintf(f, "# scenarios:");
          for (int s = 0; s < T->ns; ++s) fprintf(f, " %s", T->files[s]);
          fprintf(f, "\nparams:\n");
          for (int k = 0; k < TUNE_NP; ++k) fprintf(f, "  %s: %.17g\n", T->keys[k], T->best_p[k]);
          if (fclose(f) != 0 || rename(tmp, out) != 0) {
            cli_error("--out '%s': write failed", out);
            remove(tmp);
            status = CLI_FAILED;
          } else {
            printf("  overlay: %s\n", out);
          }
        }
      }
    }
  }
  for (int s = 0; s < T->ns; ++s) ht_config_free(&T->base[s]);
  free(T);
  return status;
}
