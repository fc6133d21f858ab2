/* lag.c -- the time lag of a rotor's speed behind a sinusoidal valve command
 * (Frick 2007, Figure 3.6: 3 sin(2 pi t) + 5 V, fan at 6890 kPa, pump at
 * 3450 kPa; measured lags 0.23 s fan, 0.08 s pump).
 *
 * Method.  The thesis bench (servo valves unless valve=1 is set) runs open loop
 * (control = 1): the chosen actuator's command is offset + amplitude sin(2 pi f t),
 * the other actuator's command is 0.  The controller period is h = 1/(n f) with
 * n = 1000 samples per period of the sine, so every period holds an integer
 * number of samples.  After each complete period the Fourier coefficient of the
 * rotor speed at f,
 *     c = (2/n) sum_k rpm(t_k) exp(-i 2 pi f t_k),
 * is taken over that period (exact for the fundamental of a periodic signal
 * sampled n times per period).  The run is at periodic steady state when c
 * and the mean speed of two consecutive periods agree to 1e-5 of |c| + mean
 * (the integrator's own error is about 1e-6 of the speed); it is abandoned at
 * t_max_s.  The input's fundamental is -i A, so the phase lag is
 * phi = -pi/2 - arg(c), wrapped into (-90, 270] degrees; the command is held
 * over each sample (zero-order hold), whose fundamental lags the continuous
 * sine by exactly pi f h, and that half sample is removed, so the lag is the
 * plant's lag behind the continuous sine: lag_s = phi/(2 pi f).  The speed
 * amplitude is |c|.
 */
#define _POSIX_C_SOURCE 200809L
#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hydrotherm/hydrotherm_studies.h"
#include "hydrotherm/hydrotherm_rig.h"
#include "ht_base.h"
#include "text_table.h"

#define LAG_SAMPLES_PER_PERIOD 1000
#define LAG_PI 3.14159265358979323846

/* Accumulates one period of samples and tests convergence. */
typedef struct lag_acc {
  int sig;                 /* signal index of the rotor speed        */
  int n;                   /* samples per period                     */
  double w;                /* 2 pi f                                 */
  long k;                  /* samples seen in the current period     */
  double re, im, sum;      /* running sums of the current period     */
  double c_re, c_im, mean; /* last complete period                   */
  int have;                /* periods completed                      */
  int converged;
  int interrupted;
  int (*stop)(void* user);
  void* user;
} lag_acc;

static int lag_sample(ht_world* w, void* user) {
  lag_acc* a = user;
  if (a->stop && a->stop(a->user)) {
    a->interrupted = 1;
    return 1;
  }
  const double t = ht_world_time(w);
  const double y = ht_world_signal(w, a->sig);
  /* sample k of a period is at t = (m n + k) h: the last sample of a period is
   * the first of the next, so a period holds samples 0..n-1 */
  if (a->k == a->n) {
    const double re = 2.0 * a->re / a->n, im = 2.0 * a->im / a->n, mean = a->sum / a->n;
    if (a->have > 0) {
      const double dc = hypot(re - a->c_re, im - a->c_im), c = hypot(re, im);
      /* CVODE's error (rtol 1e-6 of the speed) bounds what can be asked for */
      const double tol = 1e-5 * (c + fabs(mean)) + 1e-9;
      if (a->have >= 3 && dc <= tol && fabs(mean - a->mean) <= tol) a->converged = 1;
    }
    a->c_re = re;
    a->c_im = im;
    a->mean = mean;
    a->have++;
    a->k = 0;
    a->re = a->im = a->sum = 0.0;
    if (a->converged) return 1;
  }
  a->re += y * cos(a->w * t);
  a->im -= y * sin(a->w * t);
  a->sum += y;
  a->k++;
  return 0;
}

void ht_lag_options_default(ht_lag_options* o) {
  const ht_lag_options d = HT_LAG_OPTIONS_INIT;
  *o = d;
}

/* The Figure 3.6 set-up over c: open loop, the supplies, no heat, the
 * actuator's command at offset_V (with sine: + amp_V sin(2 pi f t), the
 * controller period 1/(LAG_SAMPLES_PER_PERIOD f) and duration t_max_s; without:
 * held, and no heat loss either, Q_out_W = 0), the other's at 0 V. */
static int lag_setup(const ht_lag_options* s, int sine, ht_config* c, char* err, size_t errlen) {
  char e[512];
  struct {
    const char* k;
    double v;
  } base[] = {
      {"control", 1.0},
      {"p_supply_fan_Pa", 6890e3},  /* Figure 3.6a */
      {"p_supply_pump_Pa", 3450e3}, /* Figure 3.6b */
      {"Q_in_W", 0.0},              /* no heat: the thermal side plays no part */
      {s->pump ? "u_pump0_V" : "u_fan0_V", s->offset_V},
      {s->pump ? "u_fan0_V" : "u_pump0_V", 0.0},
      /* held: the thermal side comes to rest with the fan off too */
      {sine ? NULL : "Q_out_W", 0.0},
      {sine ? "period_s" : NULL, sine ? 1.0 / (s->freq_Hz * LAG_SAMPLES_PER_PERIOD) : 0.0},
      {sine ? "u_sine_freq_Hz" : NULL, s->freq_Hz},
      {sine ? (s->pump ? "u_pump_amp_V" : "u_fan_amp_V") : NULL, s->amp_V},
      {sine ? "duration_s" : NULL, s->t_max_s},
  };
  for (size_t i = 0; i < sizeof base / sizeof base[0]; ++i)
    if (base[i].k && ht_config_set(c, base[i].k, base[i].v, e, sizeof e) != HT_OK) {
      ht_format_error(err, errlen, "lag: %s = %g: %s", base[i].k, base[i].v, e);
      return HT_EINVAL;
    }
  return HT_OK;
}

/* The set-up, then the overlay and the sets (and extra_key). */
static int lag_build(const ht_lag_options* s, int sine, ht_config** out, char* err, size_t errlen) {
  char e[512];
  ht_config* c = s->base ? ht_config_clone(s->base) : ht_config_create();
  if (!c) {
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  int rc = lag_setup(s, sine, c, err, errlen);
  if (rc == HT_OK) rc = ht_study_overlay(c, s->params_path, s->sets, s->nsets, err, errlen);
  if (rc == HT_OK && s->extra_key && ht_config_set(c, s->extra_key, s->extra, e, sizeof e) != HT_OK) {
    ht_format_error(err, errlen, "lag: %s = %g: %s", s->extra_key, s->extra, e);
    rc = HT_EINVAL;
  }
  if (rc != HT_OK) {
    ht_config_free(&c);
    return rc;
  }
  *out = c;
  return HT_OK;
}

int ht_lag_config(const ht_lag_options* s, ht_config** out, char* err, size_t errlen) {
  *out = NULL;
  if (!(s->freq_Hz > 0) || !(s->t_max_s > 0)) {
    ht_format_error(err, errlen, "lag: the frequency and t_max must be positive");
    return HT_EINVAL;
  }
  if (s->offset_V - s->amp_V < 0.0) {
    ht_format_error(err, errlen,
                    "lag: offset %g V - amplitude %g V is below 0 V: the valve would clip the sine",
                    s->offset_V, s->amp_V);
    return HT_EINVAL;
  }
  if (s->offset_V + s->amp_V > 10.0) {
    ht_format_error(err, errlen,
                    "lag: offset %g V + amplitude %g V is above 10 V: the valve would clip the sine",
                    s->offset_V, s->amp_V);
    return HT_EINVAL;
  }
  return lag_build(s, 1, out, err, errlen);
}

int ht_lag_rest_config(const ht_lag_options* s, ht_config** out, char* err, size_t errlen) {
  *out = NULL;
  if (!(s->offset_V >= 0.0 && s->offset_V <= 10.0)) {
    ht_format_error(err, errlen, "lag: offset %g V: expected 0 to 10 V", s->offset_V);
    return HT_EINVAL;
  }
  return lag_build(s, 0, out, err, errlen);
}

int ht_lag_run(const ht_lag_options* s, ht_lag_result* r, char* err, size_t errlen) {
  memset(r, 0, sizeof *r);
  ht_config* c = NULL;
  int rc = ht_lag_config(s, &c, err, errlen);
  if (rc != HT_OK) return rc;
  double h = 0;
  ht_config_get(c, "period_s", &h);
  ht_world* w = ht_world_create();
  if (!w) {
    ht_config_free(&c);
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  rc = ht_bench_build(w, c, NULL);
  ht_run_options o;
  ht_run_options_default(&o);
  double v;
  if (ht_config_get(c, "rtol", &v) == HT_OK) o.rtol = v;
  if (ht_config_get(c, "atol_scale", &v) == HT_OK) o.atol_scale = v;
  /* restart CVODE at every sample: carried across the small command steps of
   * the sine without a restart, BDF's history delays their effect by about
   * half a sample (measured: the lag came out h/2 = 0.5 ms long) */
  o.reinit_du_V = 0.0;
  if (rc == HT_OK) rc = ht_world_init(w, &o);
  lag_acc a = {.stop = s->stop, .user = s->user};
  a.sig = ht_world_sensor_signal(w, ht_world_sensor_role(w, HT_SENSOR_SPEED, s->pump ? HT_ROLE_PUMP : HT_ROLE_FAN));
  a.n = LAG_SAMPLES_PER_PERIOD;
  a.w = 2.0 * LAG_PI * s->freq_Hz;
  if (rc == HT_OK && a.sig < 0) rc = HT_ENOTFOUND;
  if (rc == HT_OK) rc = ht_world_run(w, s->t_max_s, lag_sample, &a);
  if (rc != HT_OK) {
    ht_format_error(err, errlen, "lag: %s: %s", ht_code_name(rc), ht_world_errmsg(w));
    ht_world_free(&w);
    ht_config_free(&c);
    return rc == HT_EINVAL ? HT_EINVAL : (rc == HT_OK ? HT_ESOLVER : rc);
  }
  double phi = -0.5 * LAG_PI - atan2(a.c_im, a.c_re) - LAG_PI * s->freq_Hz * h;
  while (phi <= -0.5 * LAG_PI) phi += 2.0 * LAG_PI;
  while (phi > 1.5 * LAG_PI) phi -= 2.0 * LAG_PI;
  r->phase_deg = phi * 180.0 / LAG_PI;
  r->lag_s = phi / a.w;
  r->amplitude_rpm = hypot(a.c_re, a.c_im);
  r->mean_rpm = a.mean;
  r->t_end_s = ht_world_time(w);
  r->periods = a.have;
  r->converged = a.converged;
  ht_world_free(&w);
  ht_config_free(&c);
  if (a.interrupted) {
    ht_format_error(err, errlen, "lag: interrupted");
    return HT_ESTATE;
  }
  if (a.have < 1) {
    ht_format_error(err, errlen, "lag: --t-max %g s holds no complete period of the sine",
                    s->t_max_s);
    return HT_EINVAL;
  }
  return HT_OK;
}

int ht_lag_sweep_defaults(const ht_lag_options* o, int what, double* values, int max, char* err,
                          size_t errlen) {
  double d[6];
  if (what == HT_LAG_SWEEP_J) {
    ht_config* c = NULL;
    const int rc = ht_lag_config(o, &c, err, errlen);
    if (rc != HT_OK) return rc;
    double J0 = 0, M = 0, R = 0;
    ht_config_get(c, o->pump ? "J_pump_kgm2" : "J_fan_kgm2", &J0);
    ht_config_get(c, "M_fan_kg", &M);
    ht_config_get(c, "R_fan_m", &R);
    ht_config_free(&c);
    const double j[] = {J0, 1e-3, 1e-2, 0.05, 0.5 * M * R * R, 0.3};
    memcpy(d, j, sizeof d);
  } else if (what == HT_LAG_SWEEP_FREQ) {
    const double f[] = {0.1, 0.2, 0.5, 1.0, 2.0, 5.0};
    memcpy(d, f, sizeof d);
  } else {
    ht_format_error(err, errlen, "lag: unknown sweep %d", what);
    return HT_EINVAL;
  }
  const int n = max < 6 ? max : 6;
  for (int i = 0; i < n; ++i) values[i] = d[i];
  return n;
}

/* A sweep's runs, one pool item per value. */
typedef struct lag_sweep {
  const ht_lag_sweep_options* o;
  const char* const* sets; /* the options' sets, after fan_assembly_inertia=0 for a fan J sweep */
  int nsets;
  ht_lag_point* p;
} lag_sweep;

static void lag_sweep_work(long i, void* ctx) {
  lag_sweep* sw = ctx;
  ht_lag_options si = sw->o->lag;
  si.sets = sw->sets;
  si.nsets = sw->nsets;
  if (sw->o->what == HT_LAG_SWEEP_FREQ) {
    si.freq_Hz = sw->o->values[i];
  } else {
    si.extra_key = si.pump ? "J_pump_kgm2" : "J_fan_kgm2";
    si.extra = sw->o->values[i];
  }
  ht_lag_point* p = &sw->p[i];
  memset(p, 0, sizeof *p);
  p->value = sw->o->values[i];
  p->status = ht_lag_run(&si, &p->r, p->err, sizeof p->err);
}

static int lag_sweep_emit(long i, void* ctx) {
  lag_sweep* sw = ctx;
  return sw->o->progress ? sw->o->progress(&sw->p[i], sw->o->user) : 0;
}

static int lag_sweep_stop(void* ctx) {
  const lag_sweep* sw = ctx;
  return sw->o->lag.stop ? sw->o->lag.stop(sw->o->lag.user) : 0;
}

int ht_lag_sweep(const ht_lag_sweep_options* o, ht_lag_point* points) {
  if (o->nvalues < 0 || o->nvalues > HT_LAG_MAX_SWEEP) return HT_EINVAL;
  const char** sets = malloc(sizeof(char*) * (size_t)(o->lag.nsets + 1));
  if (!sets) return HT_ENOMEM;
  int n = 0;
  /* the sweep sets the fan's J: the assembly switch would override it */
  if (o->what == HT_LAG_SWEEP_J && !o->lag.pump) sets[n++] = "fan_assembly_inertia=0";
  for (int i = 0; i < o->lag.nsets; ++i) sets[n++] = o->lag.sets[i];
  lag_sweep sw = {.o = o, .sets = sets, .nsets = n, .p = points};
  ht_pool_ops ops = {.work = lag_sweep_work, .emit = lag_sweep_emit, .stop = lag_sweep_stop};
  const long done = ht_pool_run(o->nvalues, o->jobs, &ops, &sw);
  free(sets);
  return done < 0 ? HT_ENOMEM : (int)done;
}

int ht_lag_parse_values(const char* opt, const char* text, double* v, int max, char* err, size_t errlen) {
  const int n = ht_parse_number_list(text, v, max, 0.0, 1, DBL_MAX); /* positive and finite */
  if (n == HT_LIST_BAD)
    ht_format_error(err, errlen, "%s '%s': expected up to %d positive numbers separated by commas", opt, text,
                    max);
  else if (n == HT_LIST_SEP)
    ht_format_error(err, errlen, "%s '%s': expected numbers separated by commas", opt, text);
  else if (n == HT_LIST_EMPTY)
    ht_format_error(err, errlen, "%s: no values", opt);
  return n > 0 ? n : HT_EINVAL;
}

void ht_lag_csv_header(FILE* f, int what) {
  fprintf(f, "%s,lag_s,phase_deg,amplitude_rpm,mean_rpm\n", what == HT_LAG_SWEEP_J ? "J_kgm2" : "freq_Hz");
}

void ht_lag_csv_row(FILE* f, const ht_lag_point* p) {
  const ht_lag_result* r = &p->r;
  fprintf(f, "%.9g,%.9g,%.9g,%.9g,%.9g\n", p->value, r->lag_s, r->phase_deg, r->amplitude_rpm, r->mean_rpm);
}

/*------------------------------------------------ the study as a program runs it */

int ht_lag_study_check(ht_lag_study* s, char* err, size_t errlen) {
  ht_config* c = NULL;
  const int rc = ht_lag_config(&s->lag, &c, err, errlen);
  ht_config_free(&c);
  if (rc != HT_OK) return rc;
  if (s->what && s->nvalues == 0) {
    const int n = ht_lag_sweep_defaults(&s->lag, s->what, s->values, HT_LAG_MAX_SWEEP, err, errlen);
    if (n < 0) return n;
    s->nvalues = n;
  }
  return HT_OK;
}

static const char* lag_name(const ht_lag_options* o) { return o->pump ? "pump" : "fan"; }

static void lag_report(FILE* f, const ht_lag_options* o, const ht_lag_result* r) {
  if (!f) return;
  const char* name = lag_name(o);
  fprintf(f, "%s: command %g + %g sin(2 pi %g t) V\n", name, o->offset_V, o->amp_V, o->freq_Hz);
  fprintf(f, "  lag        %.4f s  (%.2f deg)\n", r->lag_s, r->phase_deg);
  fprintf(f, "  amplitude  %.2f rpm about a mean of %.2f rpm\n", r->amplitude_rpm, r->mean_rpm);
  fprintf(f, "  periodic steady state %s after %d periods (%.1f s)\n", r->converged ? "reached" : "NOT reached",
          r->periods, r->t_end_s);
  fprintf(f, "  thesis (Figure 3.6): %s lag %.2f s\n", name, o->pump ? HT_LAG_THESIS_PUMP_S : HT_LAG_THESIS_FAN_S);
}

/* A sweep's printing, in value order. */
typedef struct lag_table {
  const ht_lag_study* s;
  ht_text_table t;
  int failed;
} lag_table;

static int lag_table_row(const ht_lag_point* p, void* user) {
  lag_table* w = user;
  const ht_lag_study* s = w->s;
  if (p->status != HT_OK && s->error) s->error(p->status, p->err, s->user);
  ht_text_cell(&w->t, p->value, NULL);
  if (p->status != HT_OK) {
    w->failed = 1;
    for (int i = 1; i < w->t.ncols; ++i) ht_text_blank(&w->t);
    ht_text_end(&w->t, "");
    return s->lag.stop ? s->lag.stop(s->lag.user) : 0;
  }
  const ht_lag_result* r = &p->r;
  ht_text_cell(&w->t, r->lag_s, NULL);
  ht_text_cell(&w->t, r->phase_deg, NULL);
  ht_text_cell(&w->t, r->amplitude_rpm, NULL);
  ht_text_cell(&w->t, r->mean_rpm, NULL);
  ht_text_end(&w->t, r->converged ? "" : "  (not periodic yet)");
  if (!r->converged) w->failed = 1;
  if (s->csv) ht_lag_csv_row(s->csv, p);
  return 0;
}

int ht_lag_study_run(const ht_lag_study* s, ht_lag_study_result* r, char* err, size_t errlen) {
  memset(r, 0, sizeof *r);
  if (!s->what) {
    const int rc = ht_lag_run(&s->lag, &r->one, err, errlen);
    if (rc == HT_OK) lag_report(s->out, &s->lag, &r->one);
    return rc;
  }
  const int J = s->what == HT_LAG_SWEEP_J;
  if (s->out) fprintf(s->out, "%s: command %g + %g sin(2 pi f t) V%s\n", lag_name(&s->lag), s->lag.offset_V,
                      s->lag.amp_V, J ? "" : ", f swept");
  const ht_text_col cols[] = {{J ? "J_kgm2" : "freq_Hz", 12, 6, 'g'}, {"lag_s", 10, 4, 'f'},
                              {"phase_deg", 10, 2, 'f'},              {"amplitude_rpm", 14, 2, 'f'},
                              {"mean_rpm", 10, 2, 'f'}};
  lag_table w = {.s = s, .t = {.f = s->out, .sep = " ", .cols = cols, .ncols = 5}};
  ht_text_header(&w.t);
  if (s->csv) ht_lag_csv_header(s->csv, s->what);
  ht_lag_point* points = calloc(HT_LAG_MAX_SWEEP, sizeof *points);
  ht_lag_sweep_options o = HT_LAG_SWEEP_OPTIONS_INIT;
  o.lag = s->lag;
  o.what = s->what;
  o.values = s->values;
  o.nvalues = s->nvalues;
  o.jobs = s->jobs;
  o.progress = lag_table_row;
  o.user = &w;
  const int done = points ? ht_lag_sweep(&o, points) : HT_ENOMEM;
  free(points);
  r->failed = w.failed;
  if (done < 0) {
    ht_format_error(err, errlen, "out of memory");
    r->failed = 1;
    return done;
  }
  return HT_OK;
}
