/* fit.c -- the weighted least-squares fit of a targets file (GSL).
 *
 * Why GSL's gsl_multifit_nlinear: it is in Debian (libgsl-dev), a C library
 * (no C++ or build-time code generation as Ceres), its trust-region
 * Levenberg-Marquardt takes a Jacobian we compute ourselves (so its columns
 * can run in parallel), and it has what the report needs: the residual
 * vector and J at the solution (the covariance is formed here from J^T W J
 * in the physical parameters; gsl_eigen_symmv names the near-singular
 * directions).
 *
 * The solver's variables x are not the parameters p: each parameter maps
 * through a smooth bijection of the real line onto (lo, hi),
 *     p = lo + (hi - lo) s(x)                 (log: false)
 *     ln p = ln lo + (ln hi - ln lo) s(x)     (log: true),  s(x) = 1/(1 + e^-x),
 * so no trial point or finite-difference step can leave the bounds; a
 * parameter whose best value lies beyond a bound ends next to it.
 *
 * One evaluation = the scenario runs of every group with one parameter
 * vector; runs of a Jacobian's columns (and of the groups) are independent
 * tasks on `jobs` threads of the studies' pool (ht_pool_run), each with its
 * own configuration clone and world (worlds share nothing, so a result does
 * not depend on the thread).
 *
 * A run is a deterministic function of its group and the parameter values
 * that reach it, so a run whose inputs did not change is not repeated: each
 * group's result is kept under the values of the parameters that can reach it
 * (reach_of: k_ram cannot reach a run without ram air), and a task whose key
 * is kept (the base point of a Jacobian, its columns for a parameter that
 * cannot reach the group, the final base point) takes the kept values instead
 * of a run: the same numbers bit for bit (options.no_skip runs them all; a
 * test compares).  The runs of a batch go to the threads longest first (each
 * group's last CPU time).
 */
#define _POSIX_C_SOURCE 200809L
#include "calib.h"

#include <gsl/gsl_blas.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_matrix.h>
#include <gsl/gsl_multifit_nlinear.h>
#include <gsl/gsl_vector.h>
#include <ctype.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "ht_base.h"
#include "config.h" /* the keys (K_V_RAM) and the input schedules of a group's configuration */
#include "hydrotherm/hydrotherm_control.h"
#include "hydrotherm/hydrotherm_files.h"
#include "hydrotherm/hydrotherm_studies.h"

/* phases of the fit, for the run accounting */
enum { PH_START, PH_TRIAL, PH_JAC, PH_FINAL, PH_N };
static const char* const k_phase[PH_N] = {"start", "trial", "jacobian", "final"};

static double process_cpu_s(void) {
  struct rusage u;
  if (getrusage(RUSAGE_SELF, &u) != 0) return 0.0;
  return (double)u.ru_utime.tv_sec + 1e-6 * (double)u.ru_utime.tv_usec +
         (double)u.ru_stime.tv_sec + 1e-6 * (double)u.ru_stime.tv_usec;
}

/*-------------------------------------------------------- the transform */

static double sigm(double x) { return 1.0 / (1.0 + exp(-x)); }

static double p_of_x(const cparam* q, double x) {
  const double s = sigm(x);
  double p = q->log_scale ? exp(log(q->lo) + (log(q->hi) - log(q->lo)) * s)
                          : q->lo + (q->hi - q->lo) * s;
  return fmin(q->hi, fmax(q->lo, p)); /* rounding of exp/log */
}

static double x_of_p(const cparam* q, double p) {
  const double u = q->log_scale ? (log(p) - log(q->lo)) / (log(q->hi) - log(q->lo))
                                : (p - q->lo) / (q->hi - q->lo);
  return log(u / (1.0 - u));
}

/*------------------------------------------------------------- one run */

typedef struct collect {
  ht_calib* c;
  int g;
  double* model;
  int* mi;        /* the group's measurements that read a signal  */
  int nmi;
  int* sig;       /* per measurement: signal index in the world (-1: none) */
  int* k;         /* per measurement: next sample of a series              */
  double* acc;    /* per measurement: sum / min / max                      */
  long* cnt;
  double* vprev;  /* per measurement: the signal at the previous sample    */
  /* delay_s: the signal's crossings of its level (times, linear between
   * samples, rising and falling alternately) and whether the first sample
   * was at or above it; the reach of the reference is known at the end */
  double** xt;
  long* xn;
  long* xcap;
  unsigned char* up0;
  int oom;
  double tprev;
  int first;
} collect;

static int on_sample(ht_world* w, void* user) {
  collect* s = user;
  const ht_calib* c = s->c;
  const double t = ht_world_time(w);
  for (int q = 0; q < s->nmi; ++q) {
    const int i = s->mi[q];
    const meas* m = &c->m[i];
    const double v = ht_world_signal(w, s->sig[i]);
    switch (m->kind) {
    case M_MEAN:
    case M_MIN:
    case M_MAX:
      if (t >= m->t0 - 1e-9 && t <= m->t1 + 1e-9) {
        if (s->cnt[i] == 0)
          s->acc[i] = v;
        else if (m->kind == M_MEAN)
          s->acc[i] += v;
        else if (m->kind == M_MIN)
          s->acc[i] = fmin(s->acc[i], v);
        else
          s->acc[i] = fmax(s->acc[i], v);
        s->cnt[i]++;
      }
      break;
    case M_DELAY: {
      const int above = v >= m->level;
      if (s->first) {
        s->up0[i] = (unsigned char)above;
      } else if (above != (s->vprev[i] >= m->level)) {
        if (s->xn[i] == s->xcap[i]) {
          const long cap = s->xcap[i] ? 2 * s->xcap[i] : 16;
          double* nx = realloc(s->xt[i], (size_t)cap * sizeof *nx);
          if (!nx) return s->oom = 1; /* the run stops; ht_calib_run_group reports it */
          s->xt[i] = nx, s->xcap[i] = cap;
        }
        const double dv = v - s->vprev[i];
        s->xt[i][s->xn[i]++] = s->tprev + (t - s->tprev) * (m->level - s->vprev[i]) / dv;
      }
      break;
    }
    case M_VALUE:
    case M_SERIES: {
      const double* ts = m->kind == M_VALUE ? &m->t1 : m->t;
      while (s->k[i] < m->n && ts[s->k[i]] <= t + 1e-9) {
        const double tk = ts[s->k[i]];
        double val = v;
        if (!s->first && t > s->tprev && tk < t)
          val = s->vprev[i] + (v - s->vprev[i]) * (tk - s->tprev) / (t - s->tprev);
        s->model[m->off + s->k[i]] = val;
        s->k[i]++;
      }
      break;
    }
    default: break;
    }
    s->vprev[i] = v;
  }
  s->tprev = t;
  s->first = 0;
  const rgroup* g = &c->g[s->g];
  return !g->full && t >= g->t_stop + 1e-9; /* nothing more to collect */
}

int ht_calib_run_group(ht_calib* c, int gi, const double* p, double* model, char* err,
                       size_t errlen) {
  const rgroup* g = &c->g[gi];
  const char* where = g->scenario[0] ? g->scenario : HT_BUILTIN_SCENARIO;
  ht_config* cfg = ht_config_clone(g->cfg);
  if (!cfg) {
    snprintf(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  int outside = 0;
  for (int j = 0; j < c->np; ++j) {
    if (!(p[j] >= c->p[j].lo && p[j] <= c->p[j].hi)) outside = 1;
    if (g->pin[j]) continue; /* the measurement's set: keeps its value */
    char msg[512];
    if (ht_config_set(cfg, c->p[j].key, p[j], msg, sizeof msg) != HT_OK) {
      snprintf(err, errlen, "%s: %s", where, msg);
      ht_config_free(&cfg);
      return HT_EINVAL;
    }
  }
  pthread_mutex_lock(&c->mu);
  c->sum.runs++;
  c->sum.outside += outside;
  for (int j = 0; j < c->np; ++j) {
    c->p[j].eval_min = fmin(c->p[j].eval_min, p[j]);
    c->p[j].eval_max = fmax(c->p[j].eval_max, p[j]);
  }
  pthread_mutex_unlock(&c->mu);

  if (g->lag) { /* Figure 3.6's set-up: set: and the parameters go last */
    ht_config_free(&cfg);
    char buf[sizeof g->sets];
    snprintf(buf, sizeof buf, "%s", g->sets);
    char pv[HT_CALIB_MAX_PARAMS][128];
    const char* sets[HT_CALIB_MAX_PARAMS + 64];
    int ns = 0;
    char* save = NULL;
    for (char* tok = strtok_r(buf, " ", &save); tok && ns < 64; tok = strtok_r(NULL, " ", &save))
      sets[ns++] = tok;
    for (int j = 0; j < c->np; ++j) {
      if (g->pin[j]) continue;
      snprintf(pv[j], sizeof pv[j], "%s=%.17g", c->p[j].key, p[j]);
      sets[ns++] = pv[j];
    }
    ht_lag_options o = HT_LAG_OPTIONS_INIT;
    o.pump = g->pump;
    o.offset_V = g->offset_V;
    o.amp_V = g->amp_V;
    o.freq_Hz = g->freq_Hz;
    o.sets = sets;
    o.nsets = ns;
    ht_lag_result r;
    char lerr[1024] = "";
    int rc = ht_lag_run(&o, &r, lerr, sizeof lerr);
    for (int i = 0; i < c->nm; ++i) {
      const meas* m = &c->m[i];
      if (m->group != gi) continue;
      if (rc != HT_OK)
        snprintf(err, errlen, "%s: measurement '%s': %s", c->path, m->name, lerr);
      else if (!r.converged) {
        snprintf(err, errlen, "%s: measurement '%s': no periodic steady state within %g s",
                 c->path, m->name, o.t_max_s);
        rc = HT_ESOLVER;
      } else
        model[m->off] = r.lag_s;
    }
    return rc;
  }
  ht_run_options opts;
  ht_run_options_default(&opts);
  double v, duration = 0;
  if (ht_config_get(cfg, "rtol", &v) == HT_OK) opts.rtol = v;
  if (ht_config_get(cfg, "atol_scale", &v) == HT_OK) opts.atol_scale = v;
  if (ht_config_get(cfg, "reinit_du_V", &v) == HT_OK) opts.reinit_du_V = v;
  ht_config_get(cfg, "duration_s", &duration);
  ht_world* w = ht_world_create();
  char lerr[512] = "";
  int rc = w ? ht_scenario_build(w, cfg, NULL, NULL, lerr, sizeof lerr) : HT_ENOMEM;
  if (rc != HT_OK)
    snprintf(err, errlen, "%s: %s", where, w ? (lerr[0] ? lerr : ht_world_errmsg(w)) : "out of memory");
  ht_config_free(&cfg);
  if (rc == HT_OK && (rc = ht_world_init(w, &opts)) != HT_OK)
    snprintf(err, errlen, "%s: initialization failed: %s", where, ht_world_errmsg(w));
  const int nm = c->nm;
  collect s = {.c = c, .g = gi, .model = model, .first = 1};
  s.sig = calloc((size_t)nm, sizeof *s.sig);
  s.k = calloc((size_t)nm, sizeof *s.k);
  s.acc = calloc((size_t)nm, sizeof *s.acc);
  s.cnt = calloc((size_t)nm, sizeof *s.cnt);
  s.vprev = calloc((size_t)nm, sizeof *s.vprev);
  s.mi = calloc((size_t)nm, sizeof *s.mi);
  s.xt = calloc((size_t)nm, sizeof *s.xt);
  s.xn = calloc((size_t)nm, sizeof *s.xn);
  s.xcap = calloc((size_t)nm, sizeof *s.xcap);
  s.up0 = calloc((size_t)nm, sizeof *s.up0);
  if (rc == HT_OK && (!s.sig || !s.k || !s.acc || !s.cnt || !s.vprev || !s.mi || !s.xt || !s.xn ||
                      !s.xcap || !s.up0)) {
    snprintf(err, errlen, "out of memory");
    rc = HT_ENOMEM;
  }
  for (int i = 0; rc == HT_OK && i < nm; ++i) {
    const meas* m = &c->m[i];
    s.sig[i] = -1;
    if (m->group != gi || m->kind < M_MEAN) continue;
    s.sig[i] = ht_world_signal_index(w, m->signal);
    if (s.sig[i] < 0) {
      snprintf(err, errlen, "%s:%d: key '%s': no signal '%s': expected a column of 'hydrotherm run --out'",
               c->path, m->sig_line, m->name, m->signal);
      rc = HT_EINVAL;
    }
    if (rc == HT_OK) s.mi[s.nmi++] = i;
  }
  if (rc == HT_OK) {
    rc = ht_world_run(w, duration, on_sample, &s);
    if (rc != HT_OK)
      snprintf(err, errlen, "%s: run failed at t = %g s: %s", where, ht_world_time(w), ht_world_errmsg(w));
    else if (s.oom) {
      snprintf(err, errlen, "out of memory");
      rc = HT_ENOMEM;
    }
  }
  ht_metrics met;
  if (rc == HT_OK && ht_world_get_metrics(w, &met) != HT_OK) rc = HT_ESTATE;
  for (int i = 0; rc == HT_OK && i < nm; ++i) {
    const meas* m = &c->m[i];
    if (m->group != gi) continue;
    double out = NAN;
    switch (m->kind) {
    case M_ESS: out = met.ess_K; break;
    case M_EMAX: out = met.emax_K; break;
    case M_PAVG: out = met.pavg_W; break;
    case M_MEAN: out = s.cnt[i] ? s.acc[i] / (double)s.cnt[i] : NAN; break;
    case M_MIN:
    case M_MAX: out = s.cnt[i] ? s.acc[i] : NAN; break;
    case M_DELAY: /* from the reach to the first time at or above the level after it */
      if (met.t_reach_s >= 0) {
        long k = 0;
        while (k < s.xn[i] && s.xt[i][k] <= met.t_reach_s) ++k;
        const int above = s.up0[i] ^ (unsigned char)(k & 1); /* the state at the reach */
        out = above ? 0.0 : k < s.xn[i] ? s.xt[i][k] - met.t_reach_s : NAN;
      }
      break;
    default: break;
    }
    if (m->kind < M_VALUE) {
      model[m->off] = out;
      if (!isfinite(out)) {
        snprintf(err, errlen, "%s: measurement '%s': the run gives no value (no sample in the window, "
                 "the engine never reached its reference, or the signal did not rise to its level "
                 "after it)", c->path, m->name);
        rc = HT_ESOLVER;
      }
    } else if (s.k[i] < m->n) {
      snprintf(err, errlen, "%s: measurement '%s': the run ended at %g s before the sample at %g s",
               c->path, m->name, ht_world_time(w), m->kind == M_VALUE ? m->t1 : m->t[s.k[i]]);
      rc = HT_ESOLVER;
    }
  }
  for (int i = 0; s.xt && i < nm; ++i) free(s.xt[i]);
  free(s.sig), free(s.k), free(s.acc), free(s.cnt), free(s.vprev), free(s.mi);
  free(s.xt), free(s.xn), free(s.xcap), free(s.up0);
  ht_world_free(&w);
  return rc;
}

/*------------------------------------------------------ parallel tasks */

typedef struct task {
  const double* p; /* parameter values                          */
  int g;           /* group                                     */
  double* model;   /* residual-sized model vector                */
  double key[HT_CALIB_MAX_PARAMS]; /* the values that reach the group */
  int from;        /* -1: run; else a kept result (cache index) */
  int dup;         /* -1; else an earlier task of the batch with the same key */
  double cpu;      /* CPU s of its run                          */
  int rc;
  char err[1024];
} task;

typedef struct tctx {
  ht_calib* c;
  task* t;
  const int* order; /* the tasks to run, longest first */
  long n, next;
} tctx;

static void work(long i, void* user) {
  tctx* T = user;
  task* t = &T->t[i];
  const double c0 = ht_thread_cpu_s();
  t->rc = ht_calib_run_group(T->c, t->g, t->p, t->model, t->err, sizeof t->err);
  t->cpu = ht_thread_cpu_s() - c0;
}

static long next_task(void* user) { /* under the pool's lock */
  tctx* T = user;
  return T->next < T->n ? T->order[T->next++] : -1;
}

/* Runs the tasks order[0..n-1] on up to jobs threads (the studies' worker
 * pool, ht_pool_run), handed out in that order; HT_OK or the first failing
 * task's code. */
static int run_tasks(ht_calib* c, task* t, const int* order, int n, int jobs) {
  if (n == 0) return HT_OK;
  tctx T = {c, t, order, n, 0};
  const ht_pool_ops ops = {.work = work, .next = next_task};
  if (ht_pool_run(n, jobs < n ? jobs : n, &ops, &T) < 0) {
    snprintf(c->errmsg, sizeof c->errmsg, "out of memory");
    return HT_ENOMEM;
  }
  for (int k = 0; k < n; ++k) {
    const task* ti = &t[order[k]];
    if (ti->rc != HT_OK) {
      /* the message and the parameter values it ran with */
      size_t len = (size_t)snprintf(c->errmsg, sizeof c->errmsg, "%s (with", ti->err);
      for (int j = 0; j < c->np && len < sizeof c->errmsg; ++j)
        len += (size_t)snprintf(c->errmsg + len, sizeof c->errmsg - len, " %s=%.6g", c->p[j].name,
                                ti->p[j]);
      if (len < sizeof c->errmsg) snprintf(c->errmsg + len, sizeof c->errmsg - len, ")");
      return ti->rc;
    }
  }
  return HT_OK;
}

/*------------------------------------------------ what reaches a group */

/* 0 where parameter j provably cannot change a run of group g, bit for bit:
 * k_ram enters the model only as (1 - ram_loss) * v_ram in th_air_speed
 * (thermal/th_thermal.c; ram_loss = 1 - k_ram, plugin/rig/bench.c), and a
 * finite number times a zero ram speed is a zero that leaves the sum
 * k_v w + 0 as it is; so where the group's ram-air input is zero at t = 0 and
 * at every step of its schedule (and v_ram_ms itself is not fitted, which
 * would move it), no value of k_ram changes anything.  A lag group's
 * configuration differs from g->cfg only by the lag's set-up, which sets no
 * ram air.  And no parameter reaches a group whose set: names its key (the
 * run keeps the set: value), a group outside its only: list, or a group where
 * a parameter of the same key with only: wins (rgroup.pin, targets.c).  1
 * everywhere else. */
static int reach_of(const ht_calib* c, int g, int j) {
  if (c->g[g].pin[j]) return 0; /* set: or only: keeps it out (ht_calib_run_group) */
  if (strcmp(c->p[j].key, "k_ram") != 0) return 1;
  for (int k = 0; k < c->np; ++k)
    if (!strcmp(c->p[k].key, "v_ram_ms")) return 1;
  const ht_config* cfg = c->g[g].cfg;
  if (cfg->v[K_V_RAM] != 0.0) return 1;
  const ht_schedule* s = &cfg->sched[HT_IN_V_RAM];
  for (int k = 0; k < s->n; ++k)
    if (s->step[k].value != 0.0) return 1;
  return 0;
}

/*------------------------------------------------------------- the fit */

/* A kept result: group g's model values (its entries of a residual-sized
 * vector, packed in measurement order) for the parameter values key (those
 * that reach it; 0 elsewhere). */
typedef struct kept {
  int g;
  double key[HT_CALIB_MAX_PARAMS];
  double* model;
} kept;

typedef struct fitctx {
  ht_calib* c;
  int jobs;
  int no_skip;
  int failed;   /* a run failed inside the solver: its code */
  double xlast[HT_CALIB_MAX_PARAMS]; /* the last point f was run at ... */
  double* flast;                     /* ... and its weighted residuals   */
  int have_last;
  kept* kept;                        /* results by group and inputs      */
  int nkept;
  /* the solver's last Jacobian: at xjac, weighted residual differences
   * D (nres x np, column j: r(p + dp_j e_j) - r(p)) and the steps dp (in
   * the physical parameters) */
  int have_jac;
  double xjac[HT_CALIB_MAX_PARAMS];
  double dp[HT_CALIB_MAX_PARAMS];
  double* D;
} fitctx;

static void weighted(const ht_calib* c, const double* model, double* r) {
  for (int i = 0; i < c->nm; ++i) {
    const meas* m = &c->m[i];
    for (int k = 0; k < m->n; ++k)
      r[m->off + k] = (model[m->off + k] - m->y[k]) / m->sigma;
  }
}

/* A weighted residual vector whose sum of squares is finite: HT_OK.  Else
 * HT_ESOLVER with a message naming the first measurement whose weighted
 * residual (model - target) / sigma or its square is not finite (an
 * infinite cost would compare as no worse than any other and end the fit
 * "converged"). */
static int finite_cost(ht_calib* c, const double* model, const double* r, const char* when) {
  double s = 0;
  for (int i = 0; i < c->nres; ++i) s += r[i] * r[i];
  if (isfinite(s)) return HT_OK;
  for (int i = 0; i < c->nm; ++i) {
    const meas* m = &c->m[i];
    for (int k = 0; k < m->n; ++k) {
      const double w = r[m->off + k];
      if (isfinite(w * w) && isfinite(s)) continue;
      char shown[160];
      ht_printable(shown, sizeof shown, c->path);
      pthread_mutex_lock(&c->mu);
      snprintf(c->errmsg, sizeof c->errmsg,
               "%s: measurement '%s'%s: at %s the weighted residual (model %g - target %g) / "
               "sigma %g = %g has no finite square: the cost is not finite, the fit failed",
               shown, m->name, m->kind == M_SERIES ? " (a series row)" : "", when,
               model ? model[m->off + k] : NAN, m->y[k], m->sigma, w);
      pthread_mutex_unlock(&c->mu);
      return HT_ESOLVER;
    }
  }
  snprintf(c->errmsg, sizeof c->errmsg, "%s: the cost at %s is not finite (%g): the fit failed",
           c->path, when, s);
  return HT_ESOLVER;
}

/* Copies group g's entries of a residual-sized model vector. */
static void copy_group(const ht_calib* c, int g, double* dst, const double* src) {
  for (int i = 0; i < c->nm; ++i)
    if (c->m[i].group == g) memcpy(dst + c->m[i].off, src + c->m[i].off, (size_t)c->m[i].n * sizeof *dst);
}

/* Group g's entries packed (pack = 1: from the residual-sized v into p) or
 * unpacked (0: from p into v). */
static size_t pack_group(const ht_calib* c, int g, double* v, double* p, int pack) {
  size_t k = 0;
  for (int i = 0; i < c->nm; ++i)
    if (c->m[i].group == g) {
      const size_t n = (size_t)c->m[i].n;
      if (p) memcpy(pack ? p + k : v + c->m[i].off, pack ? v + c->m[i].off : p + k, n * sizeof *v);
      k += n;
    }
  return k;
}

static int find_kept(const fitctx* F, int g, const double* key) {
  for (int k = F->nkept - 1; k >= 0; --k)
    if (F->kept[k].g == g && !memcmp(F->kept[k].key, key, (size_t)F->c->np * sizeof *key)) return k;
  return -1;
}

/* Keeps a run's result; the oldest half goes when (np + 32) ng are kept (a
 * result not found only costs its run again). */
static int keep(fitctx* F, int g, const double* key, double* model) {
  ht_calib* c = F->c;
  const int cap = (c->np + 32) * c->ng;
  if (F->nkept == cap) {
    const int drop = cap / 2;
    for (int k = 0; k < drop; ++k) free(F->kept[k].model);
    memmove(F->kept, F->kept + drop, (size_t)(F->nkept - drop) * sizeof *F->kept);
    F->nkept -= drop;
  }
  if (!F->kept) {
    F->kept = malloc((size_t)cap * sizeof *F->kept);
    if (!F->kept) return HT_ENOMEM;
  }
  kept* k = &F->kept[F->nkept];
  const size_t n = pack_group(c, g, model, NULL, 1);
  k->model = malloc((n ? n : 1) * sizeof *k->model);
  if (!k->model) return HT_ENOMEM;
  k->g = g;
  memcpy(k->key, key, (size_t)c->np * sizeof *key);
  pack_group(c, g, model, k->model, 1);
  F->nkept++;
  return HT_OK;
}

static void free_kept(fitctx* F) {
  for (int k = 0; k < F->nkept; ++k) free(F->kept[k].model);
  free(F->kept);
  F->kept = NULL;
  F->nkept = 0;
}

/* Model values at the parameter vectors P[0..nv-1] (each np long) into
 * M[v * nres ...]: the nv * ng group results, the ones not kept run in
 * parallel, longest first. */
static int eval_many(fitctx* F, const double* P, int nv, double* M, int phase) {
  ht_calib* c = F->c;
  const int n = nv * c->ng, np = c->np;
  task* t = calloc((size_t)n, sizeof *t);
  int* order = malloc((size_t)(n ? n : 1) * sizeof *order);
  if (!t || !order) {
    free(t), free(order);
    return HT_ENOMEM;
  }
  int nrun = 0;
  for (int v = 0; v < nv; ++v)
    for (int g = 0; g < c->ng; ++g) {
      const int i = v * c->ng + g;
      t[i].p = P + (size_t)v * np;
      t[i].g = g;
      t[i].model = M + (size_t)v * c->nres;
      t[i].from = t[i].dup = -1;
      for (int j = 0; j < np; ++j) t[i].key[j] = c->reach[g * np + j] ? t[i].p[j] : 0.0;
      if (!F->no_skip) {
        t[i].from = find_kept(F, g, t[i].key);
        if (t[i].from >= 0) { /* now: keep() below may move the kept results */
          pack_group(c, g, t[i].model, F->kept[t[i].from].model, 0);
          c->ph_reused[phase]++;
          c->sum.runs_reused++;
        }
        for (int e = g; t[i].from < 0 && e < i; e += c->ng) /* the same group earlier in the batch */
          if (t[e].from < 0 && t[e].dup < 0 && !memcmp(t[e].key, t[i].key, (size_t)np * sizeof *t[i].key))
            t[i].dup = e;
      }
      if (t[i].from < 0 && t[i].dup < 0) order[nrun++] = i;
    }
  /* longest first (each group's last run; ties in task order) */
  for (int a = 1; a < nrun; ++a) {
    const int x = order[a];
    int b = a;
    while (b > 0 && c->gcost[t[order[b - 1]].g] < c->gcost[t[x].g]) {
      order[b] = order[b - 1];
      --b;
    }
    order[b] = x;
  }
  int rc = run_tasks(c, t, order, nrun, F->jobs);
  for (int k = 0; rc == HT_OK && k < nrun; ++k) {
    const task* ti = &t[order[k]];
    c->ph_runs[phase]++;
    c->ph_cpu[phase] += ti->cpu;
    c->gcost[ti->g] = ti->cpu;
    c->gcpu[ti->g] += ti->cpu;
    c->gruns[ti->g]++;
    if (!F->no_skip) rc = keep(F, ti->g, ti->key, ti->model);
  }
  for (int i = 0; rc == HT_OK && i < n; ++i)
    if (t[i].dup >= 0) {
      copy_group(c, t[i].g, t[i].model, t[t[i].dup].model);
      c->ph_reused[phase]++;
      c->sum.runs_reused++;
    }
  free(t), free(order);
  c->ph_evals[phase] += nv;
  pthread_mutex_lock(&c->mu);
  c->sum.evaluations += nv;
  pthread_mutex_unlock(&c->mu);
  return rc;
}

static void params_of(const ht_calib* c, const gsl_vector* x, double* p) {
  for (int j = 0; j < c->np; ++j) p[j] = p_of_x(&c->p[j], gsl_vector_get(x, (size_t)j));
}

static int f_cb(const gsl_vector* x, void* user, gsl_vector* f) {
  fitctx* F = user;
  ht_calib* c = F->c;
  int same = F->have_last && F->flast;
  for (int j = 0; same && j < c->np; ++j) same = F->xlast[j] == gsl_vector_get(x, (size_t)j);
  if (same) { /* the start, run before the solver began */
    memcpy(f->data, F->flast, (size_t)c->nres * sizeof *F->flast);
    return GSL_SUCCESS;
  }
  double p[HT_CALIB_MAX_PARAMS];
  params_of(c, x, p);
  double* model = malloc((size_t)c->nres * sizeof *model);
  if (!model) return GSL_ENOMEM;
  int rc = eval_many(F, p, 1, model, PH_TRIAL);
  if (rc == HT_OK) {
    weighted(c, model, f->data);
    rc = finite_cost(c, model, f->data, "a trial point");
  }
  if (rc == HT_OK) {
    /* GSL asks for the Jacobian at the point it accepted, which is the last
     * one f was run at: the columns then need only their own runs */
    if (F->flast) {
      memcpy(F->flast, f->data, (size_t)c->nres * sizeof *F->flast);
      for (int j = 0; j < c->np; ++j) F->xlast[j] = gsl_vector_get(x, (size_t)j);
      F->have_last = 1;
    }
  }
  free(model);
  if (rc != HT_OK) {
    F->failed = rc;
    return GSL_EBADFUNC;
  }
  return GSL_SUCCESS;
}

/* Forward differences in x: the columns' runs in parallel (and f at x when
 * it is not the point f was last run at).  Kept: the differences of the
 * weighted residuals and the physical steps, for the final Jacobian. */
static int df_cb(const gsl_vector* x, void* user, gsl_matrix* J) {
  fitctx* F = user;
  ht_calib* c = F->c;
  const int np = c->np, m = c->nres;
  int reuse = F->have_last && F->flast;
  for (int j = 0; reuse && j < np; ++j) reuse = F->xlast[j] == gsl_vector_get(x, (size_t)j);
  const int v0 = reuse ? 1 : 0; /* first vector to run */
  double* P = malloc((size_t)(np + 1) * (size_t)np * sizeof *P);
  double* M = malloc((size_t)(np + 1) * (size_t)m * sizeof *M);
  double* r0 = malloc((size_t)m * sizeof *r0);
  double* r1 = malloc((size_t)m * sizeof *r1);
  double h[HT_CALIB_MAX_PARAMS];
  int rc = (P && M && r0 && r1) ? HT_OK : HT_ENOMEM;
  if (rc == HT_OK) {
    for (int v = 0; v <= np; ++v)
      for (int j = 0; j < np; ++j) {
        const double x0 = gsl_vector_get(x, (size_t)j);
        double xj = x0;
        if (v > 0 && j == v - 1) {
          xj = x0 + c->fd_step * fmax(1.0, fabs(x0));
          h[j] = xj - x0; /* the step as represented */
        }
        P[(size_t)v * np + j] = p_of_x(&c->p[j], xj);
      }
    rc = eval_many(F, P + (size_t)v0 * np, np + 1 - v0, M + (size_t)v0 * m, PH_JAC);
  }
  F->have_jac = 0;
  if (rc == HT_OK) {
    if (reuse)
      memcpy(r0, F->flast, (size_t)m * sizeof *r0);
    else
      weighted(c, M, r0);
    for (int j = 0; j < np && rc == HT_OK; ++j) {
      weighted(c, M + (size_t)(j + 1) * m, r1);
      if ((rc = finite_cost(c, M + (size_t)(j + 1) * m, r1, "a Jacobian column")) != HT_OK) break;
      for (int i = 0; i < m; ++i) {
        const double d = r1[i] - r0[i];
        gsl_matrix_set(J, (size_t)i, (size_t)j, d / h[j]);
        if (F->D) F->D[(size_t)i * np + j] = d;
      }
      F->dp[j] = P[(size_t)(j + 1) * np + j] - P[j];
      F->xjac[j] = gsl_vector_get(x, (size_t)j);
    }
    F->have_jac = rc == HT_OK && F->D != NULL;
  }
  free(P), free(M), free(r0), free(r1);
  if (rc != HT_OK) {
    F->failed = rc;
    return GSL_EBADFUNC;
  }
  return GSL_SUCCESS;
}

/* The Jacobian of the weighted residuals in the physical parameters at p =
 * p(x): forward differences, stepping inwards from a bound.  Unless
 * final_runs, a column comes from the solver's last Jacobian when that was
 * at x and its physical step dp_j there is at least a tenth of this one's
 * (then the column is (r(p + dp_j e_j) - r(p)) / dp_j, a forward difference
 * in p_j with the step dp_j: no new runs); the other columns run. */
static int jac_physical(fitctx* F, const double* p, const double* x, int final_runs,
                        double* Jp /* nres x np */, double* model) {
  ht_calib* c = F->c;
  const int np = c->np, m = c->nres;
  double* P = malloc((size_t)(np + 1) * (size_t)np * sizeof *P);
  double* M = malloc((size_t)(np + 1) * (size_t)m * sizeof *M);
  double* r0 = malloc((size_t)m * sizeof *r0);
  double* r1 = malloc((size_t)m * sizeof *r1);
  double h[HT_CALIB_MAX_PARAMS];
  int col[HT_CALIB_MAX_PARAMS]; /* the vector its column ran at; -1: from the solver's */
  int merge = !final_runs && F->have_jac;
  for (int j = 0; merge && j < np; ++j) merge = F->xjac[j] == x[j];
  int rc = (P && M && r0 && r1) ? HT_OK : HT_ENOMEM;
  int nv = 1;
  if (rc == HT_OK) {
    for (int j = 0; j < np; ++j) P[j] = p[j];
    for (int j = 0; j < np; ++j) {
      const cparam* q = &c->p[j];
      double d = c->fd_step * (q->log_scale ? p[j] : fmin(q->hi - q->lo, fmax(fabs(p[j]), 1e-3 * (q->hi - q->lo))));
      if (p[j] + d > q->hi) d = -d;
      if (p[j] + d < q->lo) d = 0.5 * (q->hi - p[j]);
      if (merge && fabs(F->dp[j]) >= 0.1 * fabs(d)) {
        h[j] = F->dp[j];
        col[j] = -1;
        continue;
      }
      h[j] = d;
      col[j] = nv;
      for (int k = 0; k < np; ++k) P[(size_t)nv * np + k] = p[k];
      P[(size_t)nv * np + j] = p[j] + d;
      nv++;
    }
    rc = eval_many(F, P, nv, M, PH_FINAL);
  }
  if (rc == HT_OK) {
    memcpy(model, M, (size_t)m * sizeof *model);
    weighted(c, M, r0);
    for (int j = 0; j < np; ++j) {
      if (col[j] < 0) {
        for (int i = 0; i < m; ++i) Jp[(size_t)i * np + j] = F->D[(size_t)i * np + j] / h[j];
        continue;
      }
      weighted(c, M + (size_t)col[j] * m, r1);
      for (int i = 0; i < m; ++i) Jp[(size_t)i * np + j] = (r1[i] - r0[i]) / h[j];
    }
  }
  free(P), free(M), free(r0), free(r1);
  return rc;
}

/* Covariance, standard errors, correlations and unidentifiable groups from
 * the physical Jacobian. */
static void covariance(ht_calib* c, const double* Jp, double s2) {
  const int np = c->np, m = c->nres;
  gsl_matrix* A = gsl_matrix_calloc((size_t)np, (size_t)np);
  gsl_matrix* V = gsl_matrix_alloc((size_t)np, (size_t)np);
  gsl_vector* L = gsl_vector_alloc((size_t)np);
  gsl_eigen_symmv_workspace* ws = gsl_eigen_symmv_alloc((size_t)np);
  double d[HT_CALIB_MAX_PARAMS];
  int noeffect[HT_CALIB_MAX_PARAMS] = {0};
  for (int a = 0; a < np; ++a)
    for (int b = 0; b < np; ++b) {
      double s = 0;
      for (int i = 0; i < m; ++i) s += Jp[(size_t)i * np + a] * Jp[(size_t)i * np + b];
      gsl_matrix_set(A, (size_t)a, (size_t)b, s);
    }
  for (int a = 0; a < np; ++a) {
    d[a] = sqrt(gsl_matrix_get(A, (size_t)a, (size_t)a));
    if (!(d[a] > 0)) {
      noeffect[a] = 1;
      d[a] = 1;
    }
  }
  for (int a = 0; a < np; ++a)
    for (int b = 0; b < np; ++b)
      gsl_matrix_set(A, (size_t)a, (size_t)b,
                     noeffect[a] || noeffect[b] ? (a == b) : gsl_matrix_get(A, (size_t)a, (size_t)b) / (d[a] * d[b]));
  gsl_eigen_symmv(A, L, V, ws);
  gsl_eigen_symmv_sort(L, V, GSL_EIGEN_SORT_VAL_DESC);
  const double lmax = gsl_vector_get(L, 0);
  /* scaled inverse: sum over kept directions; dropped ones make their
   * parameters undetermined */
  double Ci[HT_CALIB_MAX_PARAMS][HT_CALIB_MAX_PARAMS] = {{0}};
  int undetermined[HT_CALIB_MAX_PARAMS] = {0};
  c->ngroups = 0;
  for (int k = 0; k < np; ++k) {
    const double l = gsl_vector_get(L, (size_t)k);
    if (l > 1e-14 * lmax) {
      for (int a = 0; a < np; ++a)
        for (int b = 0; b < np; ++b)
          Ci[a][b] += gsl_matrix_get(V, (size_t)a, (size_t)k) * gsl_matrix_get(V, (size_t)b, (size_t)k) / l;
    } else {
      for (int a = 0; a < np; ++a)
        if (fabs(gsl_matrix_get(V, (size_t)a, (size_t)k)) > 0.1) undetermined[a] = 1;
    }
    if (l < 1e-10 * lmax && c->ngroups < 8) {
      c->sum.near_singular = 1;
      char* o = c->groups[c->ngroups];
      size_t len = 0;
      o[0] = '\0';
      int cnt = 0;
      for (int a = 0; a < np; ++a)
        if (fabs(gsl_matrix_get(V, (size_t)a, (size_t)k)) > 0.1 && !noeffect[a])
          len += (size_t)snprintf(o + len, len < 512 ? 512 - len : 0, "%s%s", cnt++ ? ", " : "", c->p[a].name);
      if (cnt >= 2) {
        snprintf(o + len, len < 512 ? 512 - len : 0,
                 " (J^T W J near singular: eigenvalue ratio %.2g)", l / lmax);
        c->ngroups++;
      }
    }
  }
  for (int a = 0; a < np; ++a) {
    if (noeffect[a]) {
      c->p[a].se = INFINITY;
      if (c->ngroups < 8)
        snprintf(c->groups[c->ngroups++], 512, "%s (no effect on any measurement)", c->p[a].name);
      continue;
    }
    c->p[a].se = undetermined[a] ? INFINITY : sqrt(s2 * Ci[a][a]) / d[a];
  }
  /* the direction of the smallest eigenvalue: where it was dropped, its
   * (unbounded) variance dominates the correlation of the parameters in it */
  const int kmin = np - 1;
  const int dropped = gsl_vector_get(L, (size_t)kmin) <= 1e-14 * lmax;
  for (int a = 0; a < np; ++a)
    for (int b = 0; b < np; ++b) {
      double r = (a == b) ? 1.0 : NAN;
      const double va = gsl_matrix_get(V, (size_t)a, (size_t)kmin);
      const double vb = gsl_matrix_get(V, (size_t)b, (size_t)kmin);
      if (a != b && dropped && fabs(va) > 0.1 && fabs(vb) > 0.1 && !noeffect[a] && !noeffect[b])
        r = va * vb > 0 ? 1.0 : -1.0;
      else if (a != b && !noeffect[a] && !noeffect[b] && Ci[a][a] > 0 && Ci[b][b] > 0)
        r = Ci[a][b] / sqrt(Ci[a][a] * Ci[b][b]);
      c->corr[a * np + b] = r;
    }
  for (int a = 0; a < np; ++a)
    for (int b = a + 1; b < np; ++b) {
      const double r = c->corr[a * np + b];
      if (fabs(r) > 0.95 && c->ngroups < 8)
        snprintf(c->groups[c->ngroups++], 512, "%s and %s (correlation %.4f)", c->p[a].name,
                 c->p[b].name, r);
    }
  gsl_eigen_symmv_free(ws);
  gsl_vector_free(L);
  gsl_matrix_free(V);
  gsl_matrix_free(A);
}

void ht_calib_options_default(ht_calib_options* o) {
  memset(o, 0, sizeof *o);
  o->jobs = 1;
  o->max_iter = 50;
  o->geodesic = 0;
  o->xtol = 1e-5;
  o->gtol = 1e-6;
  o->ftol = 1e-9;
  o->cost_tol = 1e-3;
}

static double sumsq(const double* r, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += r[i] * r[i];
  return s;
}

int ht_calib_fit(ht_calib* c, const ht_calib_options* opt) {
  if (!c) return HT_EINVAL;
  ht_calib_options o;
  if (opt)
    o = *opt;
  else
    ht_calib_options_default(&o);
  if (o.jobs < 1) o.jobs = 1;
  const double wall0 = ht_monotonic_s(), cpu0 = process_cpu_s();
  const int np = c->np, m = c->nres, ng = c->ng;
  memset(&c->sum, 0, sizeof c->sum);
  memset(c->ph_evals, 0, sizeof c->ph_evals);
  memset(c->ph_runs, 0, sizeof c->ph_runs);
  memset(c->ph_reused, 0, sizeof c->ph_reused);
  memset(c->ph_cpu, 0, sizeof c->ph_cpu);
  for (int j = 0; j < np; ++j) {
    c->p[j].eval_min = INFINITY;
    c->p[j].eval_max = -INFINITY;
  }
  free(c->r_init), free(c->r_final), free(c->corr);
  free(c->reach), free(c->gcost), free(c->gcpu), free(c->gruns);
  c->r_init = malloc((size_t)m * sizeof *c->r_init);
  c->r_final = malloc((size_t)m * sizeof *c->r_final);
  c->corr = malloc((size_t)np * (size_t)np * sizeof *c->corr);
  c->reach = malloc((size_t)(ng * np) * sizeof *c->reach);
  c->gcost = calloc((size_t)ng, sizeof *c->gcost);
  c->gcpu = calloc((size_t)ng, sizeof *c->gcpu);
  c->gruns = calloc((size_t)ng, sizeof *c->gruns);
  double* Jp = malloc((size_t)m * (size_t)np * sizeof *Jp);
  double* w0 = malloc((size_t)m * sizeof *w0);
  fitctx F = {.c = c, .jobs = o.jobs, .no_skip = o.no_skip};
  F.D = malloc((size_t)m * (size_t)np * sizeof *F.D);
  gsl_multifit_nlinear_workspace* W = NULL;
  gsl_vector* x = NULL;
  int rc = HT_OK;
  if (!c->r_init || !c->r_final || !c->corr || !c->reach || !c->gcost || !c->gcpu || !c->gruns ||
      !Jp || !w0 || !F.D) {
    snprintf(c->errmsg, sizeof c->errmsg, "out of memory");
    rc = HT_ENOMEM;
    goto out;
  }
  for (int g = 0; g < ng; ++g) {
    for (int j = 0; j < np; ++j) c->reach[g * np + j] = (unsigned char)(o.no_skip || reach_of(c, g, j));
    /* the first batch's order: longer simulated runs first */
    double d = 0;
    ht_config_get(c->g[g].cfg, "duration_s", &d);
    c->gcost[g] = c->g[g].lag ? 0.0 : c->g[g].full ? d : fmin(d, c->g[g].t_stop);
  }
  double p0[HT_CALIB_MAX_PARAMS];
  /* the start as the solver's variables represent it (to the last bit) */
  for (int j = 0; j < np; ++j) p0[j] = p_of_x(&c->p[j], x_of_p(&c->p[j], c->p[j].initial));
  /* the start: its model values (and a clear message if a run fails) */
  if ((rc = eval_many(&F, p0, 1, c->r_init, PH_START)) != HT_OK) goto out;
  weighted(c, c->r_init, w0);
  if ((rc = finite_cost(c, c->r_init, w0, "the start")) != HT_OK) goto out;
  c->sum.cost_initial = sumsq(w0, m);
  if (o.progress) o.progress(c, 0, c->sum.cost_initial, o.user);

  gsl_set_error_handler_off();
  gsl_multifit_nlinear_parameters fp = gsl_multifit_nlinear_default_parameters();
  fp.trs = o.geodesic ? gsl_multifit_nlinear_trs_lmaccel : gsl_multifit_nlinear_trs_lm;
  W = gsl_multifit_nlinear_alloc(gsl_multifit_nlinear_trust, &fp, (size_t)m, (size_t)np);
  x = gsl_vector_alloc((size_t)np);
  F.flast = w0; /* the start's residuals: GSL's first f is there */
  w0 = NULL;
  if (!W || !x) {
    rc = HT_ENOMEM;
    goto out;
  }
  for (int j = 0; j < np; ++j) {
    gsl_vector_set(x, (size_t)j, x_of_p(&c->p[j], c->p[j].initial));
    F.xlast[j] = gsl_vector_get(x, (size_t)j);
  }
  F.have_last = 1;
  gsl_multifit_nlinear_fdf fdf = {.f = f_cb, .df = df_cb, .fvv = NULL, .n = (size_t)m,
                                  .p = (size_t)np, .params = &F};
  int st = gsl_multifit_nlinear_init(x, &fdf, W);
  snprintf(c->status, sizeof c->status, "iteration limit (%d)", o.max_iter);
  int iter = 0;
  double chi2_prev = c->sum.cost_initial;
  while (st == GSL_SUCCESS && iter < o.max_iter) {
    st = gsl_multifit_nlinear_iterate(W);
    if (F.failed) break;
    if (st == GSL_ENOPROG) { /* no step lowers the cost: at the optimum to rounding */
      snprintf(c->status, sizeof c->status, "converged (no further decrease)");
      st = GSL_SUCCESS;
      ++iter;
      break;
    }
    if (st != GSL_SUCCESS) break;
    ++iter;
    const gsl_vector* f = gsl_multifit_nlinear_residual(W);
    double chi2;
    gsl_blas_ddot(f, f, &chi2);
    if (o.progress) {
      double pc[HT_CALIB_MAX_PARAMS];
      params_of(c, gsl_multifit_nlinear_position(W), pc);
      for (int j = 0; j < np; ++j) c->p[j].value = pc[j];
      o.progress(c, iter, chi2, o.user);
    }
    int info = 0;
    const int t = gsl_multifit_nlinear_test(o.xtol, o.gtol, o.ftol, &info, W);
    if (t == GSL_SUCCESS) {
      snprintf(c->status, sizeof c->status, "converged (%s)",
               info == 1 ? "small step" : info == 2 ? "small gradient" : "small change of cost");
      break;
    }
    /* GSL's tests are on the solver's variables; this one is on the cost in
     * chi-square units, where 1 is one standard error */
    if (o.cost_tol > 0 && chi2_prev - chi2 < o.cost_tol) {
      snprintf(c->status, sizeof c->status, "converged (cost change %.2g below %g)",
               chi2_prev - chi2, o.cost_tol);
      break;
    }
    chi2_prev = chi2;
    if (o.stop && o.stop(o.user)) {
      snprintf(c->status, sizeof c->status, "interrupted (not converged)");
      break;
    }
  }
  if (F.failed || st != GSL_SUCCESS) {
    rc = F.failed ? F.failed : HT_ESOLVER;
    if (!F.failed)
      snprintf(c->errmsg, sizeof c->errmsg, "%s: the solver stopped: %s", c->path, gsl_strerror(st));
    goto out;
  }
  c->sum.iterations = iter;
  double p[HT_CALIB_MAX_PARAMS], xf[HT_CALIB_MAX_PARAMS];
  const gsl_vector* pos = gsl_multifit_nlinear_position(W);
  for (int j = 0; j < np; ++j) xf[j] = gsl_vector_get(pos, (size_t)j);
  params_of(c, pos, p);
  for (int j = 0; j < np; ++j) c->p[j].value = p[j];
  /* the end: model values and the Jacobian in the parameters (one batch) */
  if ((rc = jac_physical(&F, p, xf, o.final_runs, Jp, c->r_final)) != HT_OK) goto out;
  double* wf = malloc((size_t)m * sizeof *wf);
  if (!wf) {
    rc = HT_ENOMEM;
    goto out;
  }
  weighted(c, c->r_final, wf);
  rc = finite_cost(c, c->r_final, wf, "the end");
  c->sum.cost_final = sumsq(wf, m);
  free(wf);
  if (rc != HT_OK) goto out;
  c->sum.chi2_reduced = m > np ? c->sum.cost_final / (m - np) : NAN;
  covariance(c, Jp, m > np ? c->sum.chi2_reduced : 1.0);
  c->sum.wall_s = ht_monotonic_s() - wall0;
  c->sum.cpu_s = process_cpu_s() - cpu0;
  c->fitted = 1;
out:
  if (W) gsl_multifit_nlinear_free(W);
  if (x) gsl_vector_free(x);
  free(F.flast), free(F.D), free(w0), free(Jp);
  free_kept(&F);
  return rc;
}

/*------------------------------------------------------------ accessors */

const char* ht_calib_errmsg(const ht_calib* c) { return c ? c->errmsg : "no calibration"; }
const char* ht_calib_status(const ht_calib* c) { return c && c->fitted ? c->status : "not fitted"; }
int ht_calib_param_count(const ht_calib* c) { return c ? c->np : 0; }
const char* ht_calib_param_name(const ht_calib* c, int i) {
  return c && i >= 0 && i < c->np ? c->p[i].name : NULL;
}

int ht_calib_param_get(const ht_calib* c, int i, ht_calib_param* out) {
  if (!c || !out || i < 0 || i >= c->np) return HT_EINVAL;
  const cparam* q = &c->p[i];
  *out = (ht_calib_param){q->lo, q->hi, q->log_scale, q->initial, q->value, q->se, q->eval_min, q->eval_max};
  return HT_OK;
}

double ht_calib_correlation(const ht_calib* c, int i, int j) {
  if (!c || !c->fitted || i < 0 || j < 0 || i >= c->np || j >= c->np) return NAN;
  return c->corr[i * c->np + j];
}

int ht_calib_unidentifiable(const ht_calib* c, int k, char* out, size_t n) {
  if (!c || !c->fitted) return 0;
  if (out && n && k >= 0 && k < c->ngroups) snprintf(out, n, "%s", c->groups[k]);
  return c->ngroups;
}

int ht_calib_residual_count(const ht_calib* c) { return c ? c->nres : 0; }

/* Measurement of residual i, and its sample index. */
static const meas* meas_of(const ht_calib* c, int i, int* k) {
  for (int j = 0; j < c->nm; ++j)
    if (i >= c->m[j].off && i < c->m[j].off + c->m[j].n) {
      *k = i - c->m[j].off;
      return &c->m[j];
    }
  return NULL;
}

int ht_calib_residual_get(const ht_calib* c, int i, ht_calib_residual* r) {
  if (!c || !r || i < 0 || i >= c->nres) return HT_EINVAL;
  int k = 0;
  const meas* m = meas_of(c, i, &k);
  r->name = m->name;
  r->target = m->y[k];
  r->sigma = m->sigma;
  r->initial = c->r_init ? c->r_init[i] : NAN;
  r->final_ = c->fitted ? c->r_final[i] : NAN;
  return HT_OK;
}

int ht_calib_get_summary(const ht_calib* c, ht_calib_summary* s) {
  if (!c || !s) return HT_EINVAL;
  *s = c->sum;
  return HT_OK;
}

int ht_calib_series_count(const ht_calib* c) {
  int n = 0;
  for (int j = 0; c && j < c->nm; ++j) n += c->m[j].kind == M_SERIES;
  return n;
}

static const meas* series_at(const ht_calib* c, int k) {
  for (int j = 0; c && j < c->nm; ++j)
    if (c->m[j].kind == M_SERIES && k-- == 0) return &c->m[j];
  return NULL;
}

const char* ht_calib_series_name(const ht_calib* c, int k) {
  const meas* m = series_at(c, k);
  return m ? m->name : NULL;
}

long ht_calib_series_dropped(const ht_calib* c, int k) {
  const meas* m = series_at(c, k);
  return m ? m->dropped : 0;
}

/*------------------------------------------------------------- writers */

int ht_calib_at_bound(const ht_calib* c, int i) {
  if (!c || !c->fitted || i < 0 || i >= c->np) return 0;
  const cparam* q = &c->p[i];
  const double tol = HT_CALIB_NEAR_BOUND * (q->hi - q->lo);
  if (q->value - q->lo <= tol) return -1;
  if (q->hi - q->value <= tol) return 1;
  return 0;
}

int ht_calib_bound_warning(const ht_calib* c, int i, char* out, size_t n) {
  const int b = ht_calib_at_bound(c, i);
  if (!b) {
    if (n) out[0] = '\0';
    return 0;
  }
  const cparam* q = &c->p[i];
  return snprintf(out, n,
                  "parameter %s ends at %.6g, next to its %s bound %.6g (within %g %% of its "
                  "range [%g, %g]): the best value may lie beyond it",
                  q->name, q->value, b < 0 ? "lower" : "upper", b < 0 ? q->lo : q->hi,
                  100 * HT_CALIB_NEAR_BOUND, q->lo, q->hi);
}

int ht_calib_write_report(const ht_calib* c, FILE* f) {
  if (!c || !f || !c->fitted) return HT_EINVAL;
  fputs("{\n  \"targets\": ", f);
  ht_json_string(f, c->path);
  fputs(",\n  \"status\": ", f);
  ht_json_string(f, c->status);
  fputs(",\n  \"parameters\": {", f);
  for (int j = 0; j < c->np; ++j) {
    fprintf(f, "%s\n    ", j ? "," : "");
    ht_json_string(f, c->p[j].name);
    fputs(": {\"value\": ", f);
    ht_json_number(f, c->p[j].value);
    fputs(", \"stderr\": ", f);
    ht_json_number(f, c->p[j].se);
    fputs(", \"initial\": ", f);
    ht_json_number(f, c->p[j].initial);
    const int b = ht_calib_at_bound(c, j);
    fprintf(f, ", \"at_bound\": %s", b < 0 ? "\"lower\"" : b > 0 ? "\"upper\"" : "null");
    if (c->p[j].scoped) {
      fputs(", \"key\": ", f);
      ht_json_string(f, c->p[j].key);
      fputs(", \"only\": ", f);
      ht_json_string(f, c->p[j].only);
    }
    fputs("}", f);
  }
  fputs("\n  },\n  \"bounds\": {", f);
  for (int j = 0; j < c->np; ++j) {
    const cparam* q = &c->p[j];
    fprintf(f, "%s\n    ", j ? "," : "");
    ht_json_string(f, q->name);
    fputs(": {\"lo\": ", f);
    ht_json_number(f, q->lo);
    fputs(", \"hi\": ", f);
    ht_json_number(f, q->hi);
    fprintf(f, ", \"log\": %s, \"evaluated_min\": ", q->log_scale ? "true" : "false");
    ht_json_number(f, q->eval_min);
    fputs(", \"evaluated_max\": ", f);
    ht_json_number(f, q->eval_max);
    fputs("}", f);
  }
  fputs("\n  },\n  \"warnings\": [", f);
  for (int j = 0, nw = 0; j < c->np; ++j) {
    char w[512];
    if (ht_calib_bound_warning(c, j, w, sizeof w) <= 0) continue;
    fputs(nw++ ? ",\n    " : "\n    ", f);
    ht_json_string(f, w);
  }
  fputs("],\n  \"cost_initial\": ", f);
  ht_json_number(f, c->sum.cost_initial);
  fputs(",\n  \"cost_final\": ", f);
  ht_json_number(f, c->sum.cost_final);
  fputs(",\n  \"chi2_reduced\": ", f);
  ht_json_number(f, c->sum.chi2_reduced);
  fprintf(f, ",\n  \"degrees_of_freedom\": %d", c->nres - c->np);
  fputs(",\n  \"residuals\": [", f);
  for (int i = 0; i < c->nres; ++i) {
    ht_calib_residual r;
    ht_calib_residual_get(c, i, &r);
    int k = 0;
    const meas* m = meas_of(c, i, &k);
    fprintf(f, "%s\n    {\"name\": ", i ? "," : "");
    if (m->kind == M_SERIES) {
      char nm[192];
      snprintf(nm, sizeof nm, "%s[t=%g]", m->name, m->t[k]);
      ht_json_string(f, nm);
    } else {
      ht_json_string(f, m->name);
    }
    fputs(", \"target\": ", f);
    ht_json_number(f, r.target);
    fputs(", \"sigma\": ", f);
    ht_json_number(f, r.sigma);
    fputs(", \"initial\": ", f);
    ht_json_number(f, r.initial);
    fputs(", \"final\": ", f);
    ht_json_number(f, r.final_);
    fputs("}", f);
  }
  fprintf(f, "\n  ],\n  \"evaluations\": %ld,\n  \"runs\": %ld,\n  \"iterations\": %d,\n"
             "  \"runs_outside_bounds\": %ld,\n  \"near_singular\": %s,\n  \"wall_s\": ",
          c->sum.evaluations, c->sum.runs, c->sum.iterations, c->sum.outside,
          c->sum.near_singular ? "true" : "false");
  ht_json_number(f, c->sum.wall_s);
  fprintf(f, ",\n  \"cpu_s\": ");
  ht_json_number(f, c->sum.cpu_s);
  fprintf(f, ",\n  \"runs_reused\": %ld,\n  \"phases\": {", c->sum.runs_reused);
  for (int k = 0; k < PH_N; ++k) {
    fprintf(f, "%s\n    \"%s\": {\"evaluations\": %ld, \"runs\": %ld, \"reused\": %ld, \"run_cpu_s\": ",
            k ? "," : "", k_phase[k], c->ph_evals[k], c->ph_runs[k], c->ph_reused[k]);
    ht_json_number(f, c->ph_cpu[k]);
    fputs("}", f);
  }
  fputs("\n  },\n  \"groups\": [", f);
  for (int g = 0; g < c->ng; ++g) {
    const rgroup* gr = &c->g[g];
    char what[160];
    snprintf(what, sizeof what, "lag_s %s", gr->pump ? "pump" : "fan");
    fprintf(f, "%s\n    {\"scenario\": ", g ? "," : "");
    ht_json_string(f, gr->lag ? what : gr->scenario[0] ? gr->scenario : HT_BUILTIN_SCENARIO);
    fputs(", \"set\": ", f);
    ht_json_string(f, gr->sets);
    fputs(", \"unreached\": [", f);
    for (int j = 0, n = 0; j < c->np; ++j)
      if (c->reach && !c->reach[g * c->np + j]) {
        if (n++) fputs(", ", f);
        ht_json_string(f, c->p[j].name);
      }
    fprintf(f, "], \"runs\": %ld, \"run_cpu_s\": ", c->gruns ? c->gruns[g] : 0L);
    ht_json_number(f, c->gcpu ? c->gcpu[g] : NAN);
    fputs("}", f);
  }
  fputs("\n  ],\n  \"correlation\": {\"names\": [", f);
  for (int j = 0; j < c->np; ++j) {
    if (j) fputs(", ", f);
    ht_json_string(f, c->p[j].name);
  }
  fputs("], \"matrix\": [", f);
  for (int a = 0; a < c->np; ++a) {
    if (a) fputs(", ", f);
    ht_json_array(f, &c->corr[a * c->np], c->np);
  }
  fputs("]},\n  \"unidentifiable\": [", f);
  for (int k = 0; k < c->ngroups; ++k) {
    if (k) fputs(", ", f);
    ht_json_string(f, c->groups[k]);
  }
  fputs("]\n}\n", f);
  return ferror(f) ? HT_EFILE : HT_OK;
}

/* 1 when s can be written as a plain YAML scalar as it is: a number or a
 * word of letters, digits and _ . + - */
static int plain_scalar(const char* s) {
  if (!*s) return 0;
  for (const char* p = s; *p; ++p)
    if (!isalnum((unsigned char)*p) && !strchr("_.+-", *p)) return 0;
  return 1;
}

int ht_calib_write_overlay(const ht_calib* c, FILE* f) {
  if (!c || !f || !c->fitted) return HT_EINVAL;
  /* comment lines: every name through ht_printable (checked where it
   * entered, but no newline may leave a comment whatever the caller did) */
  char shown[4096];
  ht_printable(shown, sizeof shown, c->path);
  fprintf(f, "# hydrotherm %s calibrate: parameters fitted to %s\n", ht_version(), shown);
  fprintf(f, "# %d measurements (%d residuals):", c->nm, c->nres);
  for (int j = 0; j < c->nm; ++j) {
    ht_printable(shown, sizeof shown, c->m[j].name);
    fprintf(f, "%s %s", j ? "," : "", shown);
  }
  fprintf(f, "\n# cost %.6g -> %.6g (chi2/dof %.4g), %d iterations, %ld evaluations, %s\n",
          c->sum.cost_initial, c->sum.cost_final, c->sum.chi2_reduced, c->sum.iterations,
          c->sum.evaluations, c->status);
  /* no date or host: the same fit writes the same file */
  fputs("# a parameter overlay: loaded over a scenario, it sets these keys only\n", f);
  fputs("params:\n", f);
  /* an unscoped parameter's name is its key: a key of the table */
  for (int j = 0; j < c->np; ++j)
    if (!c->p[j].scoped)
      fprintf(f, "  %s: %.17g   # +- %.3g (initial %.6g)\n", c->p[j].key, c->p[j].value,
              c->p[j].se, c->p[j].initial);
  /* a parameter with only: is those experiments' own condition, not the set's */
  for (int j = 0; j < c->np; ++j)
    if (c->p[j].scoped) {
      char nm[sizeof c->p[j].name], only[sizeof c->p[j].only];
      ht_printable(nm, sizeof nm, c->p[j].name);
      ht_printable(only, sizeof only, c->p[j].only);
      fprintf(f, "  # %s = %.17g +- %.3g (initial %.6g): %s of %s only, not part of the set\n",
              nm, c->p[j].value, c->p[j].se, c->p[j].initial, c->p[j].key, only);
    }
  /* the targets file's fixed: values, chosen rather than fitted, belong to the set */
  char buf[sizeof c->fixed];
  snprintf(buf, sizeof buf, "%s", c->fixed);
  char* save = NULL;
  for (char* tok = strtok_r(buf, " ", &save); tok; tok = strtok_r(NULL, " ", &save)) {
    char* eq = strchr(tok, '=');
    if (!eq) continue;
    *eq = '\0';
    /* the key is one of the table (checked where it entered); the value is
     * written plain when it is a number or a word, else quoted */
    fprintf(f, "  %s: ", tok);
    if (plain_scalar(eq + 1))
      fputs(eq + 1, f);
    else
      ht_quote_yaml(f, eq + 1);
    fputs("   # fixed in the targets file (not fitted)\n", f);
  }
  return ferror(f) ? HT_EFILE : HT_OK;
}

int ht_calib_write_series(const ht_calib* c, int k, FILE* f) {
  const meas* m = series_at(c, k);
  if (!m || !f || !c->fitted) return HT_EINVAL;
  char nm[128];
  snprintf(nm, sizeof nm, "%s", m->name);
  for (char* s = nm; *s; ++s)
    if (*s == '_' || *s == ',' || *s == ' ') *s = '-';
  fprintf(f, "t_s,%s_measured,%s_initial,%s_fitted\n", nm, nm, nm);
  for (int i = 0; i < m->n; ++i)
    fprintf(f, "%.10g,%.10g,%.10g,%.10g\n", m->t[i], m->y[i], c->r_init[m->off + i],
            c->r_final[m->off + i]);
  return ferror(f) ? HT_EFILE : HT_OK;
}
