/* characterize.c -- steady-state actuator speed against spool position
 * x/x_max for several supply pressures (Frick 2007, Figure 3.5: fan at 3450,
 * 5170, 6890 kPa; pump at 1720, 3450, 5170 kPa).
 *
 * Each point is an open-loop run of the thesis bench (control = 1, servo valves
 * unless valve=1 is set) with the actuator's command held at 10 V x/x_max and
 * the other actuator's at 0 V, integrated until the speed over the last second
 * changed by less than 1e-4 rpm (at most t_max_s).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "hydrotherm/hydrotherm_studies.h"
#include "hydrotherm/hydrotherm_rig.h"
#include "ht_base.h"
#include "text_table.h"

typedef struct char_acc {
  int sig, sig_p;
  double t_check, last, rpm, pL;
  int steady, interrupted;
  int (*stop)(void* user);
  void* user;
} char_acc;

static int char_sample(ht_world* w, void* user) {
  char_acc* a = user;
  if (a->stop && a->stop(a->user)) {
    a->interrupted = 1;
    return 1;
  }
  const double t = ht_world_time(w);
  if (t + 1e-9 < a->t_check) return 0;
  const double y = ht_world_signal(w, a->sig);
  a->t_check = t + 1.0;
  if (t >= 2.0 && fabs(y - a->last) < 1e-4) a->steady = 1;
  a->last = y;
  a->rpm = y;
  a->pL = ht_world_signal(w, a->sig_p);
  return a->steady;
}

int ht_char_supplies(const ht_char_options* o, double P[HT_CHAR_MAX_SUPPLY]) {
  static const double fan[] = {3450e3, 5170e3, 6890e3}, pump[] = {1720e3, 3450e3, 5170e3};
  const double* src = o->supply_Pa ? o->supply_Pa : o->pump ? pump : fan;
  int n = o->supply_Pa ? o->nsupply : 3;
  if (n > HT_CHAR_MAX_SUPPLY) n = HT_CHAR_MAX_SUPPLY;
  for (int j = 0; j < n; ++j) P[j] = src[j];
  return n;
}

/* The configuration of one point; HT_OK or a code with err. */
static int char_config(const ht_char_options* o, double p_supply_Pa, double frac, ht_config** out,
                       char* err, size_t errlen) {
  char e[512];
  ht_config* c = o->base ? ht_config_clone(o->base) : ht_config_create();
  *out = NULL;
  if (!c) {
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  const int pump = o->pump;
  struct {
    const char* k;
    double v;
  } base[] = {{"control", 1.0},
              {"period_s", 0.01},
              {"Q_in_W", 0.0},
              {pump ? "u_pump0_V" : "u_fan0_V", 10.0 * frac},
              {pump ? "u_fan0_V" : "u_pump0_V", 0.0},
              {"duration_s", o->t_max_s}};
  int rc = HT_OK;
  for (size_t i = 0; i < sizeof base / sizeof base[0] && rc == HT_OK; ++i)
    if (ht_config_set(c, base[i].k, base[i].v, e, sizeof e) != HT_OK) {
      ht_format_error(err, errlen, "characterize: %s = %g: %s", base[i].k, base[i].v, e);
      rc = HT_EINVAL;
    }
  if (rc == HT_OK) rc = ht_study_overlay(c, o->params_path, o->sets, o->nsets, err, errlen);
  /* the supply pressure is the swept variable: it goes last */
  if (rc == HT_OK &&
      ht_config_set(c, pump ? "p_supply_pump_Pa" : "p_supply_fan_Pa", p_supply_Pa, e, sizeof e) !=
          HT_OK) {
    ht_format_error(err, errlen, "--supply-kPa %g: %s", p_supply_Pa / 1e3, e);
    rc = HT_EINVAL;
  }
  if (rc != HT_OK) {
    ht_config_free(&c);
    return rc;
  }
  *out = c;
  return HT_OK;
}

int ht_char_check(const ht_char_options* o, char* err, size_t errlen) {
  if (o->points < 2 || o->points > HT_CHAR_MAX_POINTS) {
    ht_format_error(err, errlen, "characterize: points %ld: expected 2..%d", o->points,
                    HT_CHAR_MAX_POINTS);
    return HT_EINVAL;
  }
  if (!(o->t_max_s >= 3.0)) {
    ht_format_error(err, errlen, "characterize: t_max %g s: expected at least 3 s", o->t_max_s);
    return HT_EINVAL;
  }
  if (o->supply_Pa && (o->nsupply < 1 || o->nsupply > HT_CHAR_MAX_SUPPLY)) {
    ht_format_error(err, errlen, "characterize: expected 1..%d supply pressures", HT_CHAR_MAX_SUPPLY);
    return HT_EINVAL;
  }
  ht_config* c = NULL;
  /* the keys and overrides, once, with a pressure that every range admits */
  double P[HT_CHAR_MAX_SUPPLY];
  const int np = ht_char_supplies(o, P);
  int rc = HT_OK;
  for (int j = 0; j < np && rc == HT_OK; ++j) {
    rc = char_config(o, P[j], 1.0, &c, err, errlen);
    ht_config_free(&c);
  }
  return rc;
}

/* Steady speed [rpm] and load pressure [Pa] at one point. */
static int char_point(const ht_char_options* o, ht_char_point* p, char* err, size_t errlen) {
  ht_config* c = NULL;
  int rc = char_config(o, p->supply_Pa, p->x, &c, err, errlen);
  if (rc != HT_OK) return rc;
  ht_world* w = ht_world_create();
  rc = w ? ht_bench_build(w, c, NULL) : HT_ENOMEM;
  if (rc == HT_OK) rc = ht_world_init(w, NULL);
  char_acc a = {.stop = o->stop, .user = o->user, .last = -1.0};
  const ht_role role = o->pump ? HT_ROLE_PUMP : HT_ROLE_FAN;
  a.sig = ht_world_sensor_signal(w, ht_world_sensor_role(w, HT_SENSOR_SPEED, role));
  a.sig_p = ht_world_sensor_signal(w, ht_world_sensor_role(w, HT_SENSOR_PRESSURE_LOAD, role));
  if (rc == HT_OK && (a.sig < 0 || a.sig_p < 0)) rc = HT_ENOTFOUND;
  if (rc == HT_OK) rc = ht_world_run(w, o->t_max_s, char_sample, &a);
  if (rc != HT_OK) {
    ht_format_error(err, errlen, "characterize: %s: %s", ht_code_name(rc),
                    w ? ht_world_errmsg(w) : "no memory");
    if (rc == HT_EINVAL) rc = HT_ESOLVER; /* a run that fails is not bad input here */
  }
  p->rpm = a.rpm;
  p->p_load_Pa = a.pL;
  p->steady = a.steady;
  ht_world_free(&w);
  ht_config_free(&c);
  if (rc == HT_OK && a.interrupted) {
    ht_format_error(err, errlen, "characterize: interrupted");
    rc = HT_ESTATE;
  }
  return rc;
}

typedef struct char_grid {
  const ht_char_options* o;
  int np;
  double P[HT_CHAR_MAX_SUPPLY];
  ht_char_point* p;
  char (*err)[512];
} char_grid;

static void char_work(long k, void* ctx) {
  char_grid* g = ctx;
  ht_char_point* p = &g->p[k];
  memset(p, 0, sizeof *p);
  p->i = k / g->np;
  p->j = (int)(k % g->np);
  p->x = (double)p->i / (double)(g->o->points - 1);
  p->supply_Pa = g->P[p->j];
  g->err[k][0] = '\0';
  p->status = char_point(g->o, p, g->err[k], sizeof g->err[k]);
}

static int char_emit(long k, void* ctx) {
  char_grid* g = ctx;
  g->p[k].err = g->err[k];
  const int stop = g->o->progress ? g->o->progress(&g->p[k], g->o->user) : 0;
  g->p[k].err = NULL;
  return stop;
}

static int char_stop(void* ctx) {
  const char_grid* g = ctx;
  return g->o->stop ? g->o->stop(g->o->user) : 0;
}

long ht_characterize(const ht_char_options* o, ht_char_point* points, char* err, size_t errlen) {
  int rc = ht_char_check(o, err, errlen);
  if (rc != HT_OK) return rc;
  char_grid g = {.o = o, .p = points};
  g.np = ht_char_supplies(o, g.P);
  const long n = o->points * g.np;
  g.err = calloc((size_t)n, sizeof *g.err);
  if (!g.err) {
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  ht_pool_ops ops = {.work = char_work, .emit = char_emit, .stop = char_stop};
  const long done = ht_pool_run(n, o->jobs, &ops, &g);
  free(g.err);
  if (done < 0) {
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  return done;
}

int ht_char_parse_supplies(const char* text, double P[HT_CHAR_MAX_SUPPLY], char* err, size_t errlen) {
  const int np = ht_parse_number_list(text, P, HT_CHAR_MAX_SUPPLY, 0.0, 0, 1e5); /* kPa */
  if (np == HT_LIST_EMPTY) {
    ht_format_error(err, errlen, "--supply-kPa: no pressures");
    return HT_EINVAL;
  }
  if (np < 0) {
    ht_format_error(err, errlen,
                    "--supply-kPa '%s': expected up to %d pressures in kPa (0-100000), comma separated", text,
                    HT_CHAR_MAX_SUPPLY);
    return HT_EINVAL;
  }
  for (int j = 0; j < np; ++j) P[j] *= 1e3;
  return np;
}

void ht_char_write_csv(FILE* f, const ht_char_options* o, const ht_char_point* grid) {
  double P[HT_CHAR_MAX_SUPPLY];
  const int np = ht_char_supplies(o, P);
  fprintf(f, "x_over_xmax");
  for (int j = 0; j < np; ++j) fprintf(f, ",rpm_%.0fkPa", P[j] / 1e3);
  for (int j = 0; j < np; ++j) fprintf(f, ",p_load_%.0fkPa_Pa", P[j] / 1e3);
  fputc('\n', f);
  for (long i = 0; i < o->points; ++i) {
    fprintf(f, "%.6g", (double)i / (double)(o->points - 1));
    for (int j = 0; j < np; ++j) fprintf(f, ",%.9g", grid[i * np + j].rpm);
    for (int j = 0; j < np; ++j) fprintf(f, ",%.9g", grid[i * np + j].p_load_Pa);
    fputc('\n', f);
  }
}

/*------------------------------------------------ the study as a program runs it */

/* The table, row by row, in grid order; stops after the row of the first
 * point that failed or did not settle. */
typedef struct char_table {
  ht_text_table t;
  int np;
  int failed;
  void (*error)(int status, const char* msg, void* user);
  void* user;
  const ht_char_options* o; /* the caller's (its stop and user)           */
} char_table;

static int char_table_stop(void* user) {
  const char_table* g = user;
  return g->o->stop ? g->o->stop(g->o->user) : 0;
}

static int char_table_point(const ht_char_point* p, void* user) {
  char_table* g = user;
  if (p->j == 0) ht_text_cell(&g->t, p->x, NULL);
  if (p->status != HT_OK) {
    g->failed = 1;
    ht_text_end(&g->t, "");
    if (g->error) g->error(p->status, p->err && *p->err ? p->err : NULL, g->user);
    return 1;
  }
  if (!p->steady) g->failed = 1;
  ht_text_cell(&g->t, p->rpm, p->steady ? "" : "?");
  if (p->j + 1 < g->np) return 0;
  ht_text_end(&g->t, "");
  return g->failed;
}

long ht_char_study(const ht_char_options* o, FILE* out, FILE* csv,
                   void (*error)(int status, const char* msg, void* user), void* user, ht_char_point* points,
                   int* failed, char* err, size_t errlen) {
  double P[HT_CHAR_MAX_SUPPLY];
  const int np = ht_char_supplies(o, P);
  char names[HT_CHAR_MAX_SUPPLY][32];
  ht_text_col cols[1 + HT_CHAR_MAX_SUPPLY] = {{"x/x_max", 8, 3, 'f'}};
  for (int j = 0; j < np; ++j) {
    snprintf(names[j], sizeof names[j], "%.0f kPa", P[j] / 1e3);
    cols[1 + j] = (ht_text_col){names[j], 10, 1, 'f'};
  }
  char_table g = {.t = {.f = out, .sep = "  ", .cols = cols, .ncols = 1 + np}, .np = np, .error = error,
                  .user = user, .o = o};
  if (out)
    fprintf(out, "%s steady-state speed [rpm] against spool position (Figure 3.5%s)\n", o->pump ? "pump" : "fan",
            o->pump ? "b" : "a");
  ht_text_header(&g.t);
  ht_char_options co = *o;
  co.progress = char_table_point;
  co.stop = char_table_stop;
  co.user = &g;
  const long done = ht_characterize(&co, points, err, errlen);
  if (done < 0) g.failed = 1;
  if (csv && done >= 0) ht_char_write_csv(csv, o, points);
  *failed = g.failed;
  return done;
}
