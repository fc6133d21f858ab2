/* run.c -- one run into sinks (hydrotherm_run.h): the columns, the samples
 * each sink takes, the end state, the messages; and the sinks that need no
 * file (progress, live samples, metrics).  The results sink, with its writer
 * thread, is sink_results.c.
 *
 * Invariants: the row is computed once per sample that some sink takes, and
 * only then; a sink gets end exactly when its begin succeeded; r->err holds
 * the first failure, and r->failed_sink the sink it came from.
 */
#define _POSIX_C_SOURCE 200809L /* open_memstream */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "ht_base.h" /* ht_format_error */
#include "hydrotherm/hydrotherm_control.h" /* ht_scenario_build */
#include "hydrotherm/hydrotherm_files.h"   /* ht_outfile, ht_json_* */
#include "hydrotherm/hydrotherm_run.h"
#include "run.h"

/*------------------------------------------------------------- sinks */

ht_sink* ht_sink_create(const ht_sink_ops* ops, void* content, long every, int final_row) {
  if (!ops || !ops->row) return NULL;
  ht_sink* s = calloc(1, sizeof *s);
  if (!s) return NULL;
  s->ops = ops;
  s->content = content;
  s->every = every > 0 ? every : 0;
  s->final_row = final_row;
  return s;
}

void ht_sink_free(ht_sink** s) {
  if (!s || !*s) return;
  if ((*s)->ops->free) (*s)->ops->free((*s)->content);
  free(*s);
  *s = NULL;
}

const char* ht_sink_errmsg(const ht_sink* s) { return s ? s->err : ""; }
long ht_sink_rows(const ht_sink* s) { return s ? s->rows : 0; }

/*------------------------------------------------------------- the columns */

/* Columns every results file has first, in this order. */
static const char* const k_columns[] = {
    "t_s",      "T_engine_K",    "T_radiator_K",   "T_ref_K",   "fan_rpm",
    "pump_rpm", "p_load_fan_Pa", "p_load_pump_Pa", "q_fan_m3s", "q_pump_m3s",
    "power_W",  "u_fan_V",       "u_pump_V",       "Q_in_W"};
#define NFIRST ((int)(sizeof k_columns / sizeof k_columns[0]))

int ht_run_columns_of(const ht_world* w, const char*** names_out, const char*** units_out,
                      int** src_out, void (*warn)(const char* msg, void* user), void* user) {
  const int ns = ht_world_signal_count(w);
  const size_t cap = (size_t)(NFIRST + (ns > 0 ? ns : 0));
  const char** names = malloc(sizeof(char*) * cap);
  const char** units = malloc(sizeof(char*) * cap);
  int* src = malloc(sizeof(int) * cap);
  if (!names || !units || !src) {
    free(names), free(units), free(src);
    return HT_ENOMEM;
  }
  const int i_fan = ht_world_signal_index(w, "power_fan_W");
  const int i_pump = ht_world_signal_index(w, "power_pump_W");
  int n = 0;
  for (int k = 0; k < NFIRST; ++k) {
    int i = ht_world_signal_index(w, k_columns[k]);
    const char* unit = i >= 0 ? ht_world_signal_unit(w, i) : "-";
    if (i < 0) {
      if (strcmp(k_columns[k], "t_s") == 0) {
        i = HT_RUN_COL_TIME;
        unit = "s";
      } else if (strcmp(k_columns[k], "power_W") == 0 && i_fan >= 0 && i_pump >= 0) {
        i = HT_RUN_COL_POWER_SUM;
        unit = "W";
      } else {
        if (warn) {
          char msg[256];
          snprintf(msg, sizeof msg, "the world has no signal '%s'; its column is nan",
                   k_columns[k]);
          warn(msg, user);
        }
        i = HT_RUN_COL_NAN;
      }
    }
    names[n] = k_columns[k];
    units[n] = unit;
    src[n++] = i;
  }
  for (int i = 0; i < ns; ++i) {
    int dup = 0;
    for (int k = 0; k < NFIRST && !dup; ++k) dup = src[k] == i;
    if (dup) continue;
    names[n] = ht_world_signal_name(w, i);
    units[n] = ht_world_signal_unit(w, i);
    src[n++] = i;
  }
  *names_out = names;
  *units_out = units;
  *src_out = src;
  return n;
}

/*------------------------------------------------------------- one run */

typedef struct run_ctx {
  ht_world* w;
  const ht_run_spec* spec;
  ht_sink* const* sinks;
  int n;
  int ncol;
  const int* src;
  int i_fan, i_pump;
  double* row;
  long* next;    /* per sink: samples until it takes the next one         */
  long* every;   /* per sink: its every                                   */
  double* last_t;/* per sink: time of the last row it took (-inf: none)   */
  long samples;
  int failed;    /* a sink's row failed: failed_sink, err                 */
  int failed_sink;
  int stopped;
  char err[1024];
} run_ctx;

static void make_row(run_ctx* c) {
  const ht_world* w = c->w;
  const double* sig = ht_world_signals(w); /* one evaluation for the row */
  for (int k = 0; k < c->ncol; ++k) {
    const int i = c->src[k];
    double v;
    if (i >= 0)
      v = sig ? sig[i] : NAN;
    else if (i == HT_RUN_COL_TIME)
      v = ht_world_time(w);
    else if (i == HT_RUN_COL_POWER_SUM && sig)
      v = sig[c->i_fan] + sig[c->i_pump];
    else
      v = NAN;
    c->row[k] = v;
  }
}

/* Hands the row to sink j; 0 go on, nonzero stop. */
static int give(run_ctx* c, int j) {
  ht_sink* s = c->sinks[j];
  s->err[0] = '\0';
  const int rc = s->ops->row(s->content, c->row, s->err, sizeof s->err);
  if (rc < 0) {
    c->failed = 1;
    c->failed_sink = j;
    snprintf(c->err, sizeof c->err, "%s", s->err[0] ? s->err : ht_code_name(rc));
    return 1;
  }
  s->rows++;
  c->last_t[j] = c->row[0];
  if (rc > 0) {
    c->stopped = 1;
    return 1;
  }
  return 0;
}

/* ht_world_run's sample callback: the sinks due at this sample, then the
 * stop hook. */
static int on_sample(ht_world* w, void* user) {
  run_ctx* c = user;
  (void)w;
  c->samples++;
  int have_row = 0;
  for (int j = 0; j < c->n; ++j) {
    if (--c->next[j] > 0) continue;
    c->next[j] = c->every[j];
    if (!have_row) make_row(c), have_row = 1;
    if (give(c, j)) return 1;
  }
  if (c->spec->stop && c->spec->stop(c->spec->user)) {
    c->stopped = 1;
    return 1;
  }
  return 0;
}

/* The meta the sinks get: the front-end's (or none), with what the run knows. */
static void meta_of(const ht_run_spec* spec, const char* name, double duration_s,
                    double period_s, ht_run_meta* m) {
  if (spec->meta)
    *m = *spec->meta;
  else
    (void)ht_run_meta_inputs(m, NULL, NULL, NULL, NULL, 0, NULL, 0); /* no files: cannot fail */
  ht_printable(m->scenario, sizeof m->scenario, name ? name : "");
  m->duration_s = duration_s;
  m->period_s = period_s > 0 ? period_s : -1.0;
  if (!m->integrator[0] && spec->integrator)
    ht_printable(m->integrator, sizeof m->integrator, spec->integrator);
}

static int run_world(ht_world* w, double duration_s, double period_s, const ht_run_spec* spec,
                     ht_sink* const* sinks, int n, ht_run_result* r, double wall0,
                     const ht_config* cfg) {
  const char* where = spec->where ? spec->where : r->name;
  run_ctx c = {.w = w, .spec = spec, .sinks = sinks, .n = n, .failed_sink = -1};
  const char** names = NULL;
  const char** units = NULL;
  int* src = NULL;
  r->duration_s = duration_s;
  r->failed_sink = -1;
  c.ncol = ht_run_columns_of(w, &names, &units, &src, spec->warn, spec->user);
  const size_t nn = (size_t)(n > 0 ? n : 1);
  c.row = c.ncol > 0 ? malloc(sizeof(double) * (size_t)c.ncol) : NULL;
  c.next = malloc(sizeof(long) * nn);
  c.every = malloc(sizeof(long) * nn);
  c.last_t = malloc(sizeof(double) * nn);
  if (c.ncol < 0 || !c.row || !c.next || !c.every || !c.last_t) {
    ht_format_error(r->err, sizeof r->err, "%s: out of memory", where);
    r->status = HT_ENOMEM;
    goto done;
  }
  c.src = src;
  if (!r->meta.version[0]) meta_of(spec, r->name, duration_s, period_s, &r->meta);
  c.i_fan = ht_world_signal_index(w, "power_fan_W");
  c.i_pump = ht_world_signal_index(w, "power_pump_W");

  /* begin: a refusal ends the run before it starts, and the sinks begun so
   * far are ended with it (nothing of theirs is kept) */
  for (int j = 0; j < n; ++j) {
    ht_sink* s = sinks[j];
    c.every[j] = s->every > 0 ? s->every : (spec->every > 0 ? spec->every : 1);
    c.next[j] = 1; /* t = 0 */
    c.last_t[j] = -INFINITY;
    s->rows = 0;
    s->err[0] = '\0';
    const ht_run_columns cols = {.ncol = c.ncol,
                                 .names = names,
                                 .units = units,
                                 .scenario = r->name,
                                 .duration_s = duration_s,
                                 .period_s = period_s,
                                 .every = c.every[j],
                                 .meta = &r->meta,
                                 .config = cfg};
    const int rc = s->ops->begin ? s->ops->begin(s->content, &cols, s->err, sizeof s->err) : HT_OK;
    if (rc > 0) {
      if (spec->warn && s->err[0]) spec->warn(s->err, spec->user);
      s->err[0] = '\0';
    } else if (rc < 0) {
      ht_format_error(r->err, sizeof r->err, "%s", s->err[0] ? s->err : ht_code_name(rc));
      r->status = rc;
      r->failed_sink = j;
      for (int i = 0; i < j; ++i) {
        char e[64];
        if (sinks[i]->ops->end) sinks[i]->ops->end(sinks[i]->content, r, e, sizeof e);
      }
      goto done;
    }
  }

  r->started = 1;
  int rc = ht_world_run(w, duration_s, on_sample, &c);
  r->t_end_s = ht_world_time(w);
  r->samples = c.samples;
  /* the state the run ended in, for each sink that takes it and has not */
  if ((rc == HT_OK || c.stopped) && !c.failed) {
    const double tol = 1e-9 * fmax(1.0, fabs(r->t_end_s));
    int have_row = 0;
    for (int j = 0; j < n && !c.failed; ++j) {
      if (!sinks[j]->final_row || !(r->t_end_s - c.last_t[j] > tol)) continue;
      if (!have_row) make_row(&c), have_row = 1;
      give(&c, j);
    }
  }
  r->stopped = c.stopped && !c.failed;
  r->wall_s = ht_monotonic_s() - wall0;
  if (ht_world_get_metrics(w, &r->metrics) == HT_OK && ht_world_get_stats(w, &r->stats) == HT_OK)
    r->have_metrics = 1;
  if (rc != HT_OK) {
    /* the world's message names the time, the step size and the state
     * component; the rows up to the failure are kept */
    ht_format_error(r->err, sizeof r->err,
                    "%s: run failed at t = %g s: %s (%s); results up to t = %g s are kept", where,
                    r->t_end_s, ht_world_errmsg(w), ht_code_name(rc), r->t_end_s);
    r->status = rc;
  } else if (c.failed) {
    /* the sink's message says what failed and what its file keeps */
    ht_format_error(r->err, sizeof r->err, "%s (the run stopped at t = %g s)", c.err, r->t_end_s);
    r->status = HT_EFILE;
    r->failed_sink = c.failed_sink;
  }
  for (int j = 0; j < n; ++j) {
    ht_sink* s = sinks[j];
    if (!s->ops->end) continue;
    char e[sizeof s->err];
    e[0] = '\0';
    const int erc = s->ops->end(s->content, r, e, sizeof e);
    if (erc < 0 && j != r->failed_sink) {
      snprintf(s->err, sizeof s->err, "%s", e[0] ? e : ht_code_name(erc));
      if (r->status == HT_OK) {
        r->status = erc;
        r->failed_sink = j;
        snprintf(r->err, sizeof r->err, "%s", s->err);
      }
    }
  }

done:
  free(names), free(units), free(src);
  free(c.row), free(c.next), free(c.every), free(c.last_t);
  return r->status;
}

static void result_init(ht_run_result* r, const char* name) {
  memset(r, 0, sizeof *r);
  r->failed_sink = -1;
  snprintf(r->name, sizeof r->name, "%s", name ? name : "");
}

int ht_run_world(ht_world* w, double duration_s, double period_s, const ht_run_spec* spec,
                 ht_sink* const* sinks, int n, ht_run_result* r) {
  const ht_run_spec def = HT_RUN_SPEC_INIT;
  if (!spec) spec = &def;
  result_init(r, spec->name ? spec->name : spec->where);
  if (!w || n < 0 || (n > 0 && !sinks)) {
    ht_format_error(r->err, sizeof r->err, "ht_run_world: no world or no sinks");
    return r->status = HT_EINVAL;
  }
  return run_world(w, duration_s, period_s, spec, sinks, n, r, ht_monotonic_s(), NULL);
}

static double config_value(const ht_config* c, const char* key, double def) {
  double v;
  return ht_config_get(c, key, &v) == HT_OK ? v : def;
}

int ht_run_options_of(const ht_config* c, const char* integrator, ht_run_options* o, char* err,
                      size_t errlen) {
  ht_run_options_default(o);
  if (integrator && ht_integrator_from_name(integrator, &o->integrator) != HT_OK) {
    ht_format_error(err, errlen, "--integrator '%s': expected cvode, rkm or cpodes", integrator);
    return HT_EINVAL;
  }
  o->rtol = config_value(c, "rtol", o->rtol);
  o->atol_scale = config_value(c, "atol_scale", o->atol_scale);
  o->reinit_du_V = config_value(c, "reinit_du_V", o->reinit_du_V);
  return HT_OK;
}

void ht_run_meta_config(ht_run_meta* m, const ht_config* cfg, const ht_run_options* opts) {
  snprintf(m->integrator, sizeof m->integrator, "%s", ht_integrator_name(opts->integrator));
  m->rtol = opts->rtol;
  m->atol_scale = opts->atol_scale;
  char law[32] = "", sub[32] = "";
  ht_config_word(cfg, "control", law, sizeof law);
  if (strcmp(law, "pid") == 0) ht_config_word(cfg, "controller", sub, sizeof sub);
  ht_printable(m->controller, sizeof m->controller, sub[0] ? sub : law);
}

int ht_run_config(const ht_config* cfg, const ht_run_spec* spec, ht_sink* const* sinks, int n,
                  ht_run_result* r) {
  const ht_run_spec def = HT_RUN_SPEC_INIT;
  if (!spec) spec = &def;
  result_init(r, spec->name ? spec->name : cfg ? ht_config_name(cfg) : NULL);
  const char* where = spec->where ? spec->where : r->name;
  if (!cfg) {
    ht_format_error(r->err, sizeof r->err, "ht_run_config: no configuration");
    return r->status = HT_EINVAL;
  }
  ht_run_options opts;
  const int orc = ht_run_options_of(cfg, spec->integrator, &opts, r->err, sizeof r->err);
  if (orc != HT_OK) return r->status = orc;
  r->duration_s = config_value(cfg, "duration_s", 0.0);
  const double period_s = config_value(cfg, "period_s", 0.0);
  ht_world* w = ht_world_create();
  if (!w) {
    ht_format_error(r->err, sizeof r->err, "out of memory");
    return r->status = HT_ENOMEM;
  }
  /* the scenario's world with its law, designed now for lqi and mpc: the
   * stop hook stops the design too */
  char lerr[512] = "";
  const ht_design_options dopt = {.stop = spec->stop, .user = spec->user, .design = spec->design};
  int rc = ht_scenario_build(w, cfg, NULL, &dopt, lerr, sizeof lerr);
  if (rc != HT_OK) {
    ht_format_error(r->err, sizeof r->err, "%s: %s (%s)", where,
                    lerr[0] ? lerr : ht_world_errmsg(w), ht_code_name(rc));
    ht_world_free(&w);
    return r->status = rc;
  }
  const double wall0 = ht_monotonic_s();
  rc = ht_world_init(w, &opts);
  if (rc != HT_OK) {
    ht_format_error(r->err, sizeof r->err, "%s: initialization failed: %s (%s)", where,
                    ht_world_errmsg(w), ht_code_name(rc));
    ht_world_free(&w);
    return r->status = rc;
  }
  const double duration_s = r->duration_s;
  /* the outputs' header: the front-end's part and the run's */
  meta_of(spec, r->name, duration_s, period_s, &r->meta);
  ht_run_meta_config(&r->meta, cfg, &opts);
  rc = run_world(w, duration_s, period_s, spec, sinks, n, r, wall0, cfg);
  ht_world_free(&w);
  return rc;
}

/*------------------------------------------------------------- progress */

typedef struct progress_sink {
  ht_progress_fn fn;
  void* user;
  double interval_s, delay_s;
  double duration_s;
  double wall0, last;
  double t;
} progress_sink;

static int progress_begin(void* content, const ht_run_columns* c, char* err, size_t errlen) {
  (void)err, (void)errlen;
  progress_sink* p = content;
  p->duration_s = c->duration_s;
  p->wall0 = p->last = ht_monotonic_s();
  p->t = 0;
  return HT_OK;
}

static void progress_call(progress_sink* p, int final) {
  const double wall = ht_monotonic_s() - p->wall0;
  const double frac = p->duration_s > 0 ? p->t / p->duration_s : 1.0;
  p->fn(p->t, frac, wall > 0 ? p->t / wall : 0.0, final, p->user);
}

static int progress_row(void* content, const double* v, char* err, size_t errlen) {
  (void)err, (void)errlen;
  progress_sink* p = content;
  p->t = v[0];
  const double now = ht_monotonic_s();
  if (now - p->last > p->interval_s && now - p->wall0 >= p->delay_s) {
    p->last = now;
    progress_call(p, 0);
  }
  return HT_OK;
}

static int progress_end(void* content, const ht_run_result* r, char* err, size_t errlen) {
  (void)err, (void)errlen;
  progress_sink* p = content;
  if (r->started) p->t = r->t_end_s;
  progress_call(p, 1);
  return HT_OK;
}

static const ht_sink_ops k_progress_ops = {
    .begin = progress_begin, .row = progress_row, .end = progress_end, .free = free};

ht_sink* ht_sink_progress(ht_progress_fn fn, void* user, double interval_s, double delay_s) {
  if (!fn) return NULL;
  progress_sink* p = calloc(1, sizeof *p);
  if (!p) return NULL;
  *p = (progress_sink){.fn = fn, .user = user, .interval_s = interval_s, .delay_s = delay_s};
  ht_sink* s = ht_sink_create(&k_progress_ops, p, 256, 0);
  if (!s) free(p);
  return s;
}

/*------------------------------------------------------------- live samples */

typedef struct live_sink {
  ht_live_fn fn;
  void* user;
  ht_run_columns cols;
} live_sink;

static int live_begin(void* content, const ht_run_columns* c, char* err, size_t errlen) {
  (void)err, (void)errlen;
  live_sink* l = content;
  l->cols = *c; /* its strings live as long as the run */
  return HT_OK;
}

static int live_row(void* content, const double* v, char* err, size_t errlen) {
  (void)err, (void)errlen;
  live_sink* l = content;
  return l->fn(&l->cols, v, l->user) ? 1 : HT_OK;
}

static const ht_sink_ops k_live_ops = {.begin = live_begin, .row = live_row, .free = free};

ht_sink* ht_sink_live(ht_live_fn fn, void* user, long every) {
  if (!fn) return NULL;
  live_sink* l = calloc(1, sizeof *l);
  if (!l) return NULL;
  l->fn = fn;
  l->user = user;
  ht_sink* s = ht_sink_create(&k_live_ops, l, every > 0 ? every : 1, 0);
  if (!s) free(l);
  return s;
}

/*------------------------------------------------------------- metrics */

/* The metrics object; params: the "params" member's text, or NULL. */
static void write_metrics_json(FILE* f, const ht_run_result* r, const char* in,
                               const char* params) {
  const ht_metrics* m = &r->metrics;
  const ht_stats* s = &r->stats;
  const int have = r->have_metrics;
  if (!in) in = "";
  fprintf(f, "{\n%s  \"name\": ", in);
  ht_json_string(f, r->name);
  fprintf(f, ",\n%s  \"duration_s\": ", in);
  ht_json_number(f, r->duration_s);
  fprintf(f, ",\n%s  \"t_end_s\": ", in);
  ht_json_number(f, r->t_end_s);
#define NUMBER(k, unit, doc)                                                    \
  fprintf(f, ",\n%s  \"" #k "\": ", in);                                       \
  ht_json_number(f, have ? m->k : NAN);
  HT_RUN_METRICS(NUMBER)
#undef NUMBER
  /* the counts: ht_stats's, and ht_metrics's rotor flag */
  const struct {
    const char* k;
    long v;
  } n[] = {
#define COUNT(k, unit, doc) {#k, 0},
      HT_RUN_COUNTS(COUNT)
#undef COUNT
  };
  const long v[] = {s->steps,        s->rhs_evals,    s->jac_evals, s->events,
                    s->err_test_fails, s->nonlin_fails, s->reinits,   m->reversed};
  _Static_assert(sizeof n / sizeof n[0] == sizeof v / sizeof v[0], "HT_RUN_COUNTS and its values");
  for (size_t i = 0; i < sizeof n / sizeof n[0]; ++i) {
    if (have)
      fprintf(f, ",\n%s  \"%s\": %ld", in, n[i].k, v[i]);
    else
      fprintf(f, ",\n%s  \"%s\": null", in, n[i].k);
  }
  fprintf(f, ",\n%s  \"wall_s\": ", in);
  ht_json_number(f, r->wall_s);
  /* every number's unit */
  fprintf(f, ",\n%s  \"units\": {\"duration_s\": \"s\", \"t_end_s\": \"s\"", in);
#define UNIT(k, unit, doc) fprintf(f, ", \"" #k "\": \"" unit "\"");
  HT_RUN_METRICS(UNIT)
  HT_RUN_COUNTS(UNIT)
#undef UNIT
  fputs(", \"wall_s\": \"s\"}", f);
  if (r->meta.version[0]) {
    ht_meta_field mf[HT_RUN_META_NFIELDS];
    const int nf = ht_run_meta_fields(&r->meta, mf);
    fprintf(f, ",\n%s  \"meta\": {", in);
    for (int i = 0; i < nf; ++i) {
      fputs(i ? ", " : "", f);
      ht_json_string(f, mf[i].name);
      fputs(": ", f);
      if (mf[i].text)
        ht_json_string(f, mf[i].text);
      else
        ht_json_number(f, mf[i].num);
    }
    fputc('}', f);
  }
  if (params) fprintf(f, ",\n%s  \"params\": %s", in, params);
  fprintf(f, "\n%s}", in);
}

void ht_run_write_metrics_json(FILE* f, const ht_run_result* r, const char* in) {
  write_metrics_json(f, r, in, NULL);
}

typedef struct metrics_sink {
  char path[4096];
  char* params; /* the "params" object of this run (NULL: none)          */
} metrics_sink;

/* The keys whose values differ from the key table's defaults, as a JSON
 * object (malloc'd). */
static char* params_json(const ht_config* cfg) {
  char* buf = NULL;
  size_t len = 0;
  FILE* f = open_memstream(&buf, &len);
  if (!f) return NULL;
  fputc('{', f);
  int first = 1;
  for (int i = 0; i < ht_key_count(); ++i) {
    const ht_key_info* k = ht_key_at(i);
    double v;
    if (ht_config_get(cfg, k->name, &v) != HT_OK || v == k->def || (isnan(v) && isnan(k->def)))
      continue;
    fputs(first ? "" : ", ", f);
    first = 0;
    ht_json_string(f, k->name);
    fputs(": ", f);
    ht_json_number(f, v);
  }
  fputc('}', f);
  if (fclose(f) != 0) {
    free(buf);
    return NULL;
  }
  return buf;
}

static int metrics_begin(void* content, const ht_run_columns* c, char* err, size_t errlen) {
  metrics_sink* m = content;
  free(m->params);
  m->params = NULL;
  if (c->config && !(m->params = params_json(c->config))) {
    ht_format_error(err, errlen, "--metrics-json: out of memory");
    return HT_ENOMEM;
  }
  return HT_OK;
}

static void metrics_free(void* content) {
  metrics_sink* m = content;
  if (m) free(m->params);
  free(m);
}

static int metrics_row(void* content, const double* v, char* err, size_t errlen) {
  (void)content, (void)v, (void)err, (void)errlen;
  return HT_OK;
}

static int metrics_end(void* content, const ht_run_result* r, char* err, size_t errlen) {
  metrics_sink* m = content;
  if (!r->started) return HT_OK; /* nothing ran: nothing to write */
  ht_outfile o;
  int rc = ht_outfile_open(&o, m->path, "--metrics-json", NULL, HT_OUT_STREAM, err, errlen);
  if (rc != HT_OK) return rc;
  write_metrics_json(o.f, r, "", m->params);
  fputc('\n', o.f);
  return ht_outfile_commit(&o, err, errlen);
}

static const ht_sink_ops k_metrics_ops = {
    .begin = metrics_begin, .row = metrics_row, .end = metrics_end, .free = metrics_free};

ht_sink* ht_sink_metrics(const char* path) {
  if (!path || strlen(path) >= sizeof((metrics_sink*)0)->path) return NULL;
  metrics_sink* m = calloc(1, sizeof *m);
  if (!m) return NULL;
  snprintf(m->path, sizeof m->path, "%s", path);
  /* it takes no rows: one in a billion samples */
  ht_sink* s = ht_sink_create(&k_metrics_ops, m, 1000000000L, 0);
  if (!s) free(m);
  return s;
}
