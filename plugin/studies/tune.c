/* tune.c -- a controller's three gains tuned over scenarios and plants for a
 * cost of tracking error and hydraulic power (hydrotherm_studies.h, "tune").
 *
 *   J = mean over the runs of  w_e e_ss_K + w_m e_max_K + w_p P_avg_W
 *
 * A run is a scenario, or with plants a scenario on a plant (the plant's
 * changes after the scenario's, the law designed on the scenario without
 * them unless design options say otherwise); the runs are configured once,
 * before the first evaluation.  NLopt's LN_BOBYQA searches
 * x_k = ln(p_k / p0_k) in [-ln 10, ln 10].  One evaluation of J runs every
 * run, with the gains set last, on its own world (ht_pool_run over the
 * runs); the metrics are the runs' own.
 * The gains are part of a world's compiled model (its control law; lqi and
 * mpc are designed from them), so an evaluation cannot reuse the models of
 * the one before: each scenario is built anew.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_studies.h"
#include "hydrotherm/hydrotherm_files.h" /* ht_printable, ht_format_shortest, ht_path_has_ext */
#include "hydrotherm/hydrotherm_config_yaml.h" /* ht_config_load_params */
#include "hydrotherm/hydrotherm_run.h" /* ht_run_config */

#include <math.h>
#include <nlopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ht_base.h"

int ht_tune_parse_weights(const char* s, double w_io[3], char* err, size_t errlen) {
  char buf[256];
  char what[128] = "";
  int seen[3] = {0, 0, 0};
  double w[3] = {w_io[0], w_io[1], w_io[2]};
  if (strlen(s) >= sizeof buf) {
    snprintf(what, sizeof what, "too long");
    goto bad;
  }
  snprintf(buf, sizeof buf, "%s", s);
  for (char* p = buf;;) {
    char* c = strchr(p, ',');
    if (c) *c = '\0';
    char* eq = strchr(p, '=');
    const int k =
        eq && eq - p == 1 ? (p[0] == 'e' ? 0 : p[0] == 'm' ? 1 : p[0] == 'p' ? 2 : -1) : -1;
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
    if (end == eq + 1 || *end || !isfinite(v) || !(v >= 0) || v > HT_TUNE_W_MAX) {
      snprintf(what, sizeof what, "%c = '%.40s' is not a number from 0 to 1e6", p[0], eq + 1);
      goto bad;
    }
    w[k] = v;
    if (!c) break;
    p = c + 1;
  }
  memcpy(w_io, w, sizeof w);
  return HT_OK;
bad:
  ht_format_error(err, errlen,
                  "--weights '%s': %s: expected e=W,m=W,p=W, each key once (at least one), W a "
                  "number from 0 to 1e6 (e per K of e_ss, m per K of e_max, p per W of P_avg)",
                  s, what);
  return HT_EINVAL;
}

/*------------------------------------------------------------- plants */

int ht_tune_plant_apply(ht_config* c, const char* spec, char* err, size_t errlen) {
  char buf[HT_TUNE_PLANT_MAX];
  const char* const expect =
      "expected FILE.yaml and/or KEY=VALUE items separated by commas, the file first";
  if (!spec || !spec[0]) {
    ht_format_error(err, errlen, "plant '': empty: %s", expect);
    return HT_EINVAL;
  }
  if (strlen(spec) >= sizeof buf) {
    ht_format_error(err, errlen, "plant '%.60s...': longer than %d bytes", spec,
                    HT_TUNE_PLANT_MAX - 1);
    return HT_EINVAL;
  }
  snprintf(buf, sizeof buf, "%s", spec);
  int item = 0;
  for (char* p = buf;; ++item) {
    char* comma = strchr(p, ',');
    if (comma) *comma = '\0';
    char e[1024];
    const char* eq = strchr(p, '=');
    int rc = HT_OK;
    if (!p[0]) {
      ht_format_error(err, errlen, "plant '%s': an empty item: %s", spec, expect);
      return HT_EINVAL;
    } else if (!eq) {
      if (!ht_path_has_ext(p, "yaml yml")) {
        ht_format_error(err, errlen,
                        "plant '%s': '%s' is neither KEY=VALUE nor an overlay file (.yaml, .yml): %s",
                        spec, p, expect);
        return HT_EINVAL;
      }
      if (item > 0) {
        ht_format_error(err, errlen, "plant '%s': overlay '%s' after other items: %s", spec, p,
                        expect);
        return HT_EINVAL;
      }
      if ((rc = ht_config_load_params(c, p, e, sizeof e)) != HT_OK) {
        ht_format_error(err, errlen, "plant '%s': %s", spec, e[0] ? e : ht_code_name(rc));
        return rc;
      }
    } else if ((rc = ht_config_set_arg(c, p, e, sizeof e)) != HT_OK) {
      /* config.c's message may start with "KEY: " or "--set 'ARG': ": say it once */
      const size_t kl = (size_t)(eq - p);
      const char* m = e;
      const char* q = strstr(e, "': ");
      if (kl && !strncmp(e, p, kl) && e[kl] == ':' && e[kl + 1] == ' ') m = e + kl + 2;
      else if (!strncmp(e, "--set '", 7) && q) m = q + 3;
      if (!comma && item == 0) ht_format_error(err, errlen, "plant '%s': %s", spec, m);
      else ht_format_error(err, errlen, "plant '%s': %s: %s", spec, p, m);
      return rc;
    }
    if (!comma) break;
    p = comma + 1;
  }
  return HT_OK;
}

int ht_tune_nruns(const ht_tune_options* o) {
  return o->nscen * (o->nplants > 0 ? o->nplants : 1);
}

void ht_tune_run_name(const ht_tune_options* o, int i, char* buf, size_t n) {
  const int np = o->nplants > 0 ? o->nplants : 1;
  const int s = i / np;
  const char* name = o->names ? o->names[s] : "scenario";
  if (o->nplants > 0) snprintf(buf, n, "%s, plant %s", name, o->plants[i % np]);
  else snprintf(buf, n, "%s", name);
}

void ht_tune_keys(const ht_config* c, const char* keys[HT_TUNE_NP], double p[HT_TUNE_NP]) {
  double valve = 0, ctl = 0;
  ht_config_get(c, "valve", &valve);
  ht_config_get(c, "controller", &ctl);
  static const char* const k_lq[] = {"lq_weight_e_K", "lq_weight_P_W", "lq_weight_u_V"};
  static const char* const k_poppet[] = {"K_P_poppet", "K_I_poppet", "K_D_poppet"};
  static const char* const k_servo[] = {"K_P", "K_I", "K_D"};
  const char* const* k = ctl > 0.5 ? k_lq : valve > 0.5 ? k_poppet : k_servo;
  for (int i = 0; i < HT_TUNE_NP; ++i) {
    keys[i] = k[i];
    p[i] = NAN;
    ht_config_get(c, k[i], &p[i]);
  }
}

/* The runs of one evaluation, configured once: scenario s on plant p (the
 * plant's changes after the scenario's), and the configuration its law is
 * designed on. */
typedef struct tune_runs {
  int n;
  ht_config* c[HT_TUNE_MAX_SCEN];
  const ht_config* design[HT_TUNE_MAX_SCEN];
  char name[HT_TUNE_MAX_SCEN][512];
} tune_runs;

static void runs_free(tune_runs* R) {
  for (int i = 0; i < R->n; ++i) ht_config_free(&R->c[i]);
  R->n = 0;
}

/* The options' checks and, into R (NULL: checked only), the runs. */
static int runs_make(const ht_tune_options* o, int need_start, tune_runs* R, char* err,
                     size_t errlen) {
  if (!o || o->nscen < 1 || o->nscen > HT_TUNE_MAX_SCEN || !o->scen) {
    ht_format_error(err, errlen, "tune: expected 1 to %d scenarios", HT_TUNE_MAX_SCEN);
    return HT_EINVAL;
  }
  if (o->nplants < 0 || (o->nplants > 0 && !o->plants)) {
    ht_format_error(err, errlen, "tune: %d plants without their specs", o->nplants);
    return HT_EINVAL;
  }
  if (o->nplants > HT_TUNE_MAX_SCEN || ht_tune_nruns(o) > HT_TUNE_MAX_SCEN) {
    ht_format_error(err, errlen,
                    "tune: %d scenarios x %d plants: expected at most %d runs per evaluation",
                    o->nscen, o->nplants, HT_TUNE_MAX_SCEN);
    return HT_EINVAL;
  }
  const double w[3] = {o->w_e, o->w_m, o->w_p};
  for (int k = 0; k < 3; ++k)
    if (!(w[k] >= 0 && w[k] <= HT_TUNE_W_MAX)) {
      ht_format_error(err, errlen, "tune: weight %c = %g: expected 0 to 1e6", "emp"[k], w[k]);
      return HT_EINVAL;
    }
  double valve0 = 0;
  ht_config_get(o->scen[0], "valve", &valve0);
  const char* keys0[HT_TUNE_NP];
  double p0[HT_TUNE_NP];
  ht_tune_keys(o->scen[0], keys0, p0);
  for (int s = 1; s < o->nscen; ++s) {
    double valve = 0;
    ht_config_get(o->scen[s], "valve", &valve);
    if (valve != valve0) {
      ht_format_error(err, errlen,
                      "tune: %s: valve differs from %s's: tune servo and poppet scenarios separately",
                      o->names ? o->names[s] : "a scenario", o->names ? o->names[0] : "the first");
      return HT_EINVAL;
    }
  }
  if (need_start)
    for (int k = 0; k < HT_TUNE_NP; ++k)
      if (!(p0[k] > 0)) {
        ht_format_error(err, errlen,
                        "tune: %s = %g: the start must be positive (the search is on its logarithm)",
                        keys0[k], p0[k]);
        return HT_EINVAL;
      }
  /* every plant on every scenario, before any run */
  const int np = o->nplants, nruns = ht_tune_nruns(o);
  tune_runs* own = NULL;
  if (!R && np > 0 && !(R = own = calloc(1, sizeof *R))) return HT_ENOMEM;
  if (R) R->n = 0;
  int rc = HT_OK;
  for (int i = 0; R && rc == HT_OK && i < nruns; ++i) {
    const int s = np > 0 ? i / np : i;
    ht_config* c = ht_config_clone(o->scen[s]);
    if (!c) {
      rc = HT_ENOMEM;
      break;
    }
    R->c[R->n++] = c;
    R->design[i] = o->design && o->design[s] ? o->design[s] : np > 0 ? o->scen[s] : NULL;
    ht_tune_run_name(o, i, R->name[i], sizeof R->name[i]);
    if (np == 0) continue;
    char e[1024];
    const char* spec = o->plants[i % np];
    if ((rc = ht_tune_plant_apply(c, spec, e, sizeof e)) != HT_OK) {
      ht_format_error(err, errlen, "tune: %s", e);
      break;
    }
    double valve = 0, ctl = 0, ctl_s = 0;
    ht_config_get(c, "valve", &valve);
    ht_config_get(c, "controller", &ctl);
    ht_config_get(o->scen[s], "controller", &ctl_s);
    if (valve != valve0 || ctl != ctl_s) {
      ht_format_error(err, errlen,
                      "tune: plant '%s': changes the %s on %s: a plant changes the plant, not "
                      "the law or the valves that are tuned",
                      spec, valve != valve0 ? "valves" : "law", o->names ? o->names[s] : "a scenario");
      rc = HT_EINVAL;
      break;
    }
  }
  if (own) {
    runs_free(own);
    free(own);
  } else if (rc != HT_OK && R) {
    runs_free(R);
  }
  return rc;
}

int ht_tune_check(const ht_tune_options* o, int need_start, char* err, size_t errlen) {
  return runs_make(o, need_start, NULL, err, errlen);
}

/*------------------------------------------------------------- one evaluation */

typedef struct eval_ctx {
  const ht_tune_options* o;
  const tune_runs* R;
  const char* keys[HT_TUNE_NP];
  double p0[HT_TUNE_NP]; /* the first scenario's gains */
  const double* p; /* NULL: each run's own gains */
  ht_metrics* m;
  int rc[HT_TUNE_MAX_SCEN];
  char err[HT_TUNE_MAX_SCEN][256];
} eval_ctx;

static void run_one(long i, void* ctx) {
  eval_ctx* E = ctx;
  const ht_tune_options* o = E->o;
  ht_config* c = ht_config_clone(E->R->c[i]);
  char* err = E->err[i];
  err[0] = '\0';
  int rc = c ? HT_OK : HT_ENOMEM;
  for (int k = 0; rc == HT_OK && E->p && k < HT_TUNE_NP; ++k)
    rc = ht_config_set(c, E->keys[k], E->p[k], err, 256);
  if (rc == HT_OK) {
    /* the one run path, into no sinks: `hydrotherm run`'s metrics; an LQI or
     * MPC is designed there, and the design stops when asked too */
    ht_run_spec spec = HT_RUN_SPEC_INIT;
    spec.where = E->R->name[i];
    spec.stop = o->stop;
    spec.user = o->user;
    spec.design = E->R->design[i];
    ht_run_result r;
    rc = ht_run_config(c, &spec, NULL, 0, &r);
    if (rc == HT_OK && (r.stopped || (o->stop && o->stop(o->user)))) {
      snprintf(err, 256, "interrupted");
      rc = HT_ESTATE;
    } else if (rc == HT_OK && !r.have_metrics) {
      rc = HT_ESTATE;
    }
    if (rc == HT_OK) {
      E->m[i] = r.metrics;
    } else if (!err[0]) {
      /* the message without the run's name, which the caller puts first */
      const size_t n = strlen(spec.where);
      const char* m = r.err;
      if (!strncmp(m, spec.where, n) && !strncmp(m + n, ": ", 2)) m += n + 2;
      ht_format_error(err, 256, "%s", m[0] ? m : ht_code_name(rc));
    }
  }
  E->rc[i] = rc;
  ht_config_free(&c);
}

/* J of one evaluation into *J; the first failed run (or -1). */
static int evaluate(const ht_tune_options* o, const tune_runs* R, const double* p, double* J,
                    ht_metrics* m, eval_ctx* E) {
  memset(E, 0, sizeof *E);
  E->o = o;
  E->R = R;
  E->p = p;
  E->m = m;
  ht_tune_keys(o->scen[0], E->keys, E->p0);
  const ht_pool_ops ops = {.work = run_one};
  if (ht_pool_run(R->n, o->jobs, &ops, E) < 0) {
    for (int i = 0; i < R->n; ++i) E->rc[i] = HT_ENOMEM;
  }
  for (int i = 0; i < R->n; ++i)
    if (E->rc[i] != HT_OK) {
      *J = HT_TUNE_FAILED_J;
      return i;
    }
  double sum = 0;
  for (int i = 0; i < R->n; ++i)
    sum += o->w_e * m[i].ess_K + o->w_m * m[i].emax_K + o->w_p * m[i].pavg_W;
  *J = sum / R->n;
  return -1;
}

int ht_tune_evaluate(const ht_tune_options* o, const double* p, double* J, ht_metrics* m,
                     char* err, size_t errlen) {
  tune_runs* R = calloc(1, sizeof *R);
  eval_ctx* E = malloc(sizeof *E);
  int rc = R && E ? runs_make(o, 0, R, err, errlen) : HT_ENOMEM;
  if (rc == HT_OK) {
    const int bad = evaluate(o, R, p, J, m, E);
    if (bad >= 0) {
      rc = E->rc[bad];
      const double* q = p ? p : E->p0;
      ht_format_error(err, errlen, "tune: %s: %s (%s) at %s=%g %s=%g %s=%g", R->name[bad],
                      E->err[bad], ht_code_name(rc), E->keys[0], q[0], E->keys[1], q[1],
                      E->keys[2], q[2]);
    }
    runs_free(R);
  }
  free(E);
  free(R);
  return rc;
}

/*------------------------------------------------------------- the search */

typedef struct tune_ctx {
  const ht_tune_options* o;
  ht_tune_result* r;
  tune_runs R;
  ht_metrics met[HT_TUNE_MAX_SCEN];
  eval_ctx E;
  nlopt_opt opt;
  int stopped;
} tune_ctx;

/* Evaluates at p, hands the evaluation to progress, keeps the best. */
static double eval_at(tune_ctx* T, const double* p) {
  const ht_tune_options* o = T->o;
  ht_tune_result* r = T->r;
  double J;
  const int bad = evaluate(o, &T->R, p, &J, T->met, &T->E);
  ht_tune_eval e = {.index = r->evals, .J = J, .failed_run = bad, .code = HT_OK, .err = NULL};
  memcpy(e.p, p, sizeof e.p);
  if (bad >= 0) {
    e.code = T->E.rc[bad];
    e.err = T->E.err[bad];
  }
  r->evals++;
  if (J < r->J || r->evals == 1) {
    r->J = J;
    memcpy(r->p, p, sizeof r->p);
    memcpy(r->m, T->met, sizeof(ht_metrics) * (size_t)T->R.n);
  }
  if (o->progress && o->progress(&e, o->user)) T->stopped = 1;
  if (o->stop && o->stop(o->user)) T->stopped = 1;
  if (T->stopped && T->opt) nlopt_force_stop(T->opt);
  return J;
}

static double objective(unsigned n, const double* x, double* grad, void* data) {
  (void)grad;
  tune_ctx* T = data;
  double p[HT_TUNE_NP];
  for (unsigned k = 0; k < n; ++k) p[k] = T->r->p0[k] * exp(x[k]);
  return eval_at(T, p);
}

int ht_tune_run(const ht_tune_options* o, ht_tune_result* r, char* err, size_t errlen) {
  memset(r, 0, sizeof *r);
  tune_ctx* T = calloc(1, sizeof *T);
  if (!T) return HT_ENOMEM;
  const int rc0 = runs_make(o, 1, &T->R, err, errlen);
  if (rc0 != HT_OK) {
    free(T);
    return rc0;
  }
  if (o->max_evals < 1) {
    ht_format_error(err, errlen, "tune: max_evals %d: expected at least 1", o->max_evals);
    runs_free(&T->R);
    free(T);
    return HT_EINVAL;
  }
  T->o = o;
  T->r = r;
  ht_tune_keys(o->scen[0], r->keys, r->p0);
  r->J = INFINITY;
  r->J0 = eval_at(T, r->p0);
  memcpy(r->m0, T->met, sizeof(ht_metrics) * (size_t)T->R.n);
  nlopt_opt opt = nlopt_create(NLOPT_LN_BOBYQA, HT_TUNE_NP);
  if (!opt) {
    runs_free(&T->R);
    free(T);
    return HT_ENOMEM;
  }
  double lb[HT_TUNE_NP], ub[HT_TUNE_NP], x[HT_TUNE_NP] = {0}, step[HT_TUNE_NP], fx = 0;
  for (int k = 0; k < HT_TUNE_NP; ++k) lb[k] = -log(10.0), ub[k] = log(10.0), step[k] = 0.5;
  nlopt_set_lower_bounds(opt, lb);
  nlopt_set_upper_bounds(opt, ub);
  nlopt_set_initial_step(opt, step);
  T->opt = opt;
  nlopt_set_min_objective(opt, objective, T);
  nlopt_set_maxeval(opt, o->max_evals);
  nlopt_set_xtol_rel(opt, 1e-3);
  /* stopped in the first evaluation: no search */
  const nlopt_result res = T->stopped ? NLOPT_FORCED_STOP : nlopt_optimize(opt, x, &fx);
  nlopt_destroy(opt);
  r->nlopt_result = (int)res;
  const int stopped = T->stopped;
  runs_free(&T->R);
  free(T);
  if (stopped) {
    ht_format_error(err, errlen, "tune: interrupted after %d evaluations", r->evals - 1);
    return HT_ESTATE;
  }
  return HT_OK;
}

int ht_tune_write_overlay(const ht_tune_options* o, const ht_tune_result* r, FILE* f) {
  if (!o || !r || !f) return HT_EINVAL;
  char name[4096];
  fprintf(f, "# hydrotherm tune: J = mean over the runs of %g e_ss_K + %g e_max_K + %g P_avg_W = %.10g\n",
          o->w_e, o->w_m, o->w_p, r->J);
  fprintf(f, "# scenarios:");
  for (int s = 0; s < o->nscen; ++s) {
    ht_printable(name, sizeof name, o->names ? o->names[s] : "?"); /* a comment stays one line */
    fprintf(f, " %s", name);
  }
  if (o->nplants > 0) fprintf(f, "\n# plants:");
  for (int p = 0; p < o->nplants; ++p) {
    ht_printable(name, sizeof name, o->plants[p]);
    fprintf(f, " %s", name);
  }
  fprintf(f, "\nparams:\n");
  for (int k = 0; k < HT_TUNE_NP; ++k) {
    char num[32];
    ht_format_shortest(num, sizeof num, r->p[k]); /* reads back as r->p[k], in the fewest digits */
    fprintf(f, "  %s: %s\n", r->keys[k], num);
  }
  return ferror(f) ? HT_EFILE : HT_OK;
}
