/* fmi2_cs.c -- the FMU's shared object: FMI 2.0 co-simulation on the library's
 * public API (hydrotherm_fmu.h's variables, the scenario's world).
 *
 * An instance holds the configuration of its resources (scenario, overlay,
 * --set values), the parameters the importer set, and one world built from
 * them.  fmi2DoStep writes the importer's actuator commands when they changed
 * (external_control) and runs the world to t + h: the world stops at the
 * controller's samples and the PWM edges inside the step by itself.
 *
 * FMU state.  An instance logs what it did to its world since t = 0: each
 * command write (time, vector), each environment input set (time, value)
 * and each run's end time.  That log, the
 * parameters and the inputs are the state: replaying the log on a world built
 * from the same parameters makes the same calls in the same order, so the
 * replayed world is the original bit for bit.  fmi2GetFMUstate also keeps a
 * copy of the world (ht_world_copy, cheap); a serialized state carries the log
 * only and is restored by the replay (it costs the simulated time again).
 *
 * Errors go to the logger callback; nothing here exits, and the library
 * throws nothing across its C API.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "fmi2.h"
#include "hydrotherm/hydrotherm_config_yaml.h"
#include "hydrotherm/hydrotherm_control.h"
#include "hydrotherm/hydrotherm_fmu.h"
#include "hydrotherm/hydrotherm_run.h"

/* fmi3_cs.c includes this file with its fmi2 functions hidden */
#ifndef HT_FMI2_EXPORT
#define HT_FMI2_EXPORT __attribute__((visibility("default")))
#endif
#define EXPORT HT_FMI2_EXPORT

typedef enum { S_INSTANTIATED, S_INIT, S_STEP, S_TERMINATED, S_ERROR } inst_state;

/* LOG_ENV + i: environment input i set (its value: one double) */
enum { LOG_RUN = 0, LOG_WRITE = 1, LOG_ENV = 2 };
static const char* const k_env[] = {
#define ENV_NAME(name, doc) name,
    HT_WORLD_ENVIRONMENT_LIST(ENV_NAME)
#undef ENV_NAME
};
#define NENV ((int)(sizeof k_env / sizeof k_env[0]))
typedef struct log_entry {
  int kind;
  double t;
  size_t u; /* LOG_WRITE: offset of its commands in the log's values; LOG_ENV: of its value */
} log_entry;
typedef struct run_log {
  log_entry* e;
  size_t n, cap;
  double* u;
  size_t nu, capu;
} run_log;

typedef struct inst {
  char name[256];
  fmi2CallbackLogger logger;
  fmi2ComponentEnvironment env;
  int logging;
  char res[4096];     /* the resources folder                              */
  ht_config* base;    /* the configuration of the resources                */
  int nk;             /* keys                                              */
  double* pval;       /* the parameters the importer set (per key) ...      */
  unsigned char* pset;/* ... and which                                     */
  int external;       /* the importer drives the actuators                 */
  int external0;      /* the resources' choice                             */
  int built_params;   /* the world was built with the parameters set       */
  ht_world* w;
  ht_fmu_var* v;
  int nv;
  int na, ns;
  double* u;          /* the inputs as set                                 */
  double* held;       /* the commands last written to the world            */
  double amb[NENV];   /* the environment inputs as set ...                  */
  double amb_held[NENV]; /* ... and as the world holds them                */
  double t;
  inst_state st;
  run_log log;
} inst;

/* An FMU state (fmi2FMUstate). */
typedef struct fmu_state {
  uint32_t magic;
  int nk, na;
  double* pval;
  unsigned char* pset;
  int external;
  double* u;
  double* held;
  double amb[NENV], amb_held[NENV];
  double t;
  inst_state st;
  run_log log;
  ht_world* w; /* a copy of the world, or NULL (a deserialized state)      */
} fmu_state;
#define STATE_MAGIC 0x48544653u

static void vsay(const inst* c, fmi2Status s, const char* cat, const char* fmt, va_list ap) {
  if (!c || !c->logger) return;
  if (s == fmi2OK && !c->logging) return;
  char msg[2048];
  vsnprintf(msg, sizeof msg, fmt, ap);
  c->logger(c->env, c->name, s, cat, "%s", msg);
}
/* An error, to the logger: fmi2Error. */
static fmi2Status FAIL(const inst* c, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
static fmi2Status FAIL(const inst* c, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vsay(c, fmi2Error, "logStatusError", fmt, ap);
  va_end(ap);
  return fmi2Error;
}

/*------------------------------------------------------------- the log */

static void log_free(run_log* l) {
  free(l->e), free(l->u);
  memset(l, 0, sizeof *l);
}

static int log_add(run_log* l, int kind, double t, const double* u, int na) {
  if (l->n == l->cap) {
    const size_t cap = l->cap ? 2 * l->cap : 256;
    log_entry* e = realloc(l->e, sizeof *e * cap);
    if (!e) return -1;
    l->e = e, l->cap = cap;
  }
  log_entry* e = &l->e[l->n];
  e->kind = kind;
  e->t = t;
  e->u = l->nu;
  if (kind >= LOG_WRITE) {
    if (kind >= LOG_ENV) na = 1;
    if (l->nu + (size_t)na > l->capu) {
      size_t cap = l->capu ? 2 * l->capu : 1024;
      while (cap < l->nu + (size_t)na) cap *= 2;
      double* q = realloc(l->u, sizeof *q * cap);
      if (!q) return -1;
      l->u = q, l->capu = cap;
    }
    memcpy(l->u + l->nu, u, sizeof *u * (size_t)na);
    l->nu += (size_t)na;
  }
  l->n++;
  return 0;
}

static int log_copy(run_log* dst, const run_log* src) {
  memset(dst, 0, sizeof *dst);
  if (src->n) {
    dst->e = malloc(sizeof *dst->e * src->n);
    if (!dst->e) return -1;
    memcpy(dst->e, src->e, sizeof *dst->e * src->n);
    dst->n = dst->cap = src->n;
  }
  if (src->nu) {
    dst->u = malloc(sizeof *dst->u * src->nu);
    if (!dst->u) {
      log_free(dst);
      return -1;
    }
    memcpy(dst->u, src->u, sizeof *dst->u * src->nu);
    dst->nu = dst->capu = src->nu;
  }
  return 0;
}

/*------------------------------------------------------------- the world */

static int file_exists(const char* p) {
  struct stat st;
  return stat(p, &st) == 0 && S_ISREG(st.st_mode);
}

/* The configuration of the resources, then the parameters in pval/pset. */
static ht_config* make_config(inst* c, const double* pval, const unsigned char* pset, int external) {
  char err[1024] = "";
  ht_config* cfg = ht_config_clone(c->base);
  if (!cfg) {
    FAIL(c, "out of memory");
    return NULL;
  }
  for (int i = 0; i < c->nk; ++i)
    if (pset[i] && ht_config_set(cfg, ht_key_at(i)->name, pval[i], err, sizeof err) != HT_OK) {
      FAIL(c, "parameter p.%s: %s", ht_key_at(i)->name, err);
      ht_config_free(&cfg);
      return NULL;
    }
  double control = 0;
  ht_config_get(cfg, "control", &control);
  if (external && control != 2 && ht_config_set(cfg, "control", 2, err, sizeof err) != HT_OK) {
    FAIL(c, "external_control: %s", err);
    ht_config_free(&cfg);
    return NULL;
  }
  if (!external && control == 2) {
    FAIL(c, "external_control = false: the scenario has control = external and no law of its own");
    ht_config_free(&cfg);
    return NULL;
  }
  return cfg;
}

/* A world built and initialized from the configuration cfg. */
static ht_world* make_world(inst* c, const ht_config* cfg) {
  char err[1024] = "";
  ht_run_options o;
  if (ht_run_options_of(cfg, NULL, &o, err, sizeof err) != HT_OK) {
    FAIL(c, "%s", err);
    return NULL;
  }
  ht_world* w = ht_world_create();
  if (!w) {
    FAIL(c, "out of memory");
    return NULL;
  }
  int rc = ht_scenario_build(w, cfg, NULL, NULL, err, sizeof err);
  if (rc == HT_OK) rc = ht_world_init(w, &o);
  if (rc != HT_OK) {
    FAIL(c, "the scenario's world: %s (%s)", err[0] ? err : ht_world_errmsg(w), ht_code_name(rc));
    ht_world_free(&w);
  }
  return w;
}

/* Rebuilds the instance's world from its parameters: the same variables
 * (names and references) as the resources' world, or an error. */
static int rebuild(inst* c) {
  ht_config* cfg = make_config(c, c->pval, c->pset, c->external);
  if (!cfg) return -1;
  ht_world* w = make_world(c, cfg);
  if (!w) {
    ht_config_free(&cfg);
    return -1;
  }
  ht_fmu_var* v = NULL;
  char err[512] = "";
  const int nv = ht_fmu_variables(cfg, w, &v, err, sizeof err);
  ht_config_free(&cfg);
  int same = nv == c->nv;
  for (int i = 0; same && i < nv; ++i)
    same = v[i].vr == c->v[i].vr && strcmp(v[i].name, c->v[i].name) == 0;
  free(v);
  if (nv < 0 || !same) {
    FAIL(c, "the parameters set change the model's variables (its components): %s",
         nv < 0 ? err : "export an FMU of that configuration instead");
    ht_world_free(&w);
    return -1;
  }
  ht_world_free(&c->w);
  c->w = w;
  c->built_params = 1;
  if (ht_world_read_actuators(w, c->held, c->na) != HT_OK && c->na > 0) return -1;
  return 0;
}

/*------------------------------------------------------------- variables */

static const ht_fmu_var* find_var(const inst* c, fmi2ValueReference vr) {
  /* in reference order: bisection */
  int lo = 0, hi = c->nv - 1;
  while (lo <= hi) {
    const int mid = (lo + hi) / 2;
    if (c->v[mid].vr == vr) return &c->v[mid];
    if (c->v[mid].vr < vr)
      lo = mid + 1;
    else
      hi = mid - 1;
  }
  return NULL;
}

/* Metric i of HT_FMU_METRIC_LIST. */
static double metric_value(const ht_metrics* m, int i) {
  int k = 0;
#define HT_FMU_METRIC_VALUE(name, unit, field, doc) \
  if (k++ == i) return m->field;
  HT_FMU_METRIC_LIST(HT_FMU_METRIC_VALUE)
#undef HT_FMU_METRIC_VALUE
  return NAN;
}

static double param_value(const inst* c, int key) {
  if (c->pset[key]) return c->pval[key];
  double v = NAN;
  ht_config_get(c->base, ht_key_at(key)->name, &v);
  return v;
}

/*------------------------------------------------------------- lifecycle */

/* "file:///a/b" or "file:/a/b" (percent-decoded) into a path. */
static int uri_path(const char* uri, char* out, size_t n) {
  if (!uri) return -1;
  const char* p = uri;
  if (strncmp(p, "file://", 7) == 0) {
    p += 7;
    if (strncmp(p, "localhost/", 10) == 0) p += 9;
  } else if (strncmp(p, "file:", 5) == 0) {
    p += 5;
  }
  if (p[0] != '/') return -1;
  size_t k = 0;
  for (; *p && k + 1 < n; ++p) {
    if (p[0] == '%' && p[1] && p[2]) {
      char hex[3] = {p[1], p[2], 0};
      out[k++] = (char)strtol(hex, NULL, 16);
      p += 2;
    } else {
      out[k++] = *p;
    }
  }
  out[k] = '\0';
  while (k > 1 && out[k - 1] == '/') out[--k] = '\0';
  return *p ? -1 : 0;
}

static void inst_free(inst* c) {
  if (!c) return;
  ht_world_free(&c->w);
  ht_config_free(&c->base);
  free(c->pval), free(c->pset), free(c->v), free(c->u), free(c->held);
  log_free(&c->log);
  free(c);
}

/* The resources' configuration, world and variables; the inputs at t = 0. */
static int inst_setup(inst* c) {
  char path[4200], err[1024] = "";
  ht_world_free(&c->w);
  free(c->v), free(c->u), free(c->held), free(c->pval), free(c->pset);
  c->v = NULL, c->u = c->held = c->pval = NULL, c->pset = NULL;
  log_free(&c->log);
  ht_config_free(&c->base);
  if (!(c->base = ht_config_create())) return FAIL(c, "out of memory"), -1;
  snprintf(path, sizeof path, "%s/scenario.yaml", c->res);
  if (file_exists(path) && ht_config_load_yaml(c->base, path, err, sizeof err) != HT_OK)
    return FAIL(c, "%s", err), -1;
  const char* overlays[] = {"params.yaml", "set.yaml"};
  for (int i = 0; i < 2; ++i) {
    snprintf(path, sizeof path, "%s/%s", c->res, overlays[i]);
    if (file_exists(path) && ht_config_load_params(c->base, path, err, sizeof err) != HT_OK)
      return FAIL(c, "%s", err), -1;
  }
  c->nk = ht_key_count();
  c->pval = calloc((size_t)c->nk, sizeof *c->pval);
  c->pset = calloc((size_t)c->nk, 1);
  if (!c->pval || !c->pset) return FAIL(c, "out of memory"), -1;
  double control = 0;
  ht_config_get(c->base, "control", &control);
  c->external = c->external0 = control == 2;
  if (!(c->w = make_world(c, c->base))) return -1;
  c->built_params = 0;
  c->nv = ht_fmu_variables(c->base, c->w, &c->v, err, sizeof err);
  if (c->nv < 0) return FAIL(c, "%s", err), -1;
  c->na = ht_world_actuator_count(c->w);
  c->ns = ht_world_signal_count(c->w);
  c->u = calloc((size_t)(c->na > 0 ? c->na : 1), sizeof *c->u);
  c->held = calloc((size_t)(c->na > 0 ? c->na : 1), sizeof *c->held);
  if (!c->u || !c->held) return FAIL(c, "out of memory"), -1;
  if (c->na > 0 && ht_world_read_actuators(c->w, c->held, c->na) != HT_OK)
    return FAIL(c, "%s", ht_world_errmsg(c->w)), -1;
  memcpy(c->u, c->held, sizeof *c->u * (size_t)c->na);
  for (int i = 0; i < NENV; ++i) {
    const int sig = ht_world_signal_index(c->w, k_env[i]);
    c->amb[i] = c->amb_held[i] = sig >= 0 ? ht_world_signal(c->w, sig) : NAN;
  }
  c->t = 0;
  c->st = S_INSTANTIATED;
  return 0;
}

EXPORT const char* fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char* fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean on, size_t n,
                                      const fmi2String cats[]) {
  (void)n, (void)cats;
  inst* c = comp;
  if (!c) return fmi2Error;
  c->logging = on != fmi2False;
  return fmi2OK;
}

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions* f,
                                     fmi2Boolean visible, fmi2Boolean logging) {
  (void)visible;
  inst* c = calloc(1, sizeof *c);
  if (!c) return NULL;
  snprintf(c->name, sizeof c->name, "%s", name ? name : "");
  if (f) c->logger = f->logger, c->env = f->componentEnvironment;
  c->logging = logging != fmi2False;
  if (!name || !name[0]) {
    FAIL(c, "fmi2Instantiate: an empty instance name");
    inst_free(c);
    return NULL;
  }
  if (type != fmi2CoSimulation) {
    FAIL(c, "fmi2Instantiate: this FMU is for co-simulation only (no model exchange)");
    inst_free(c);
    return NULL;
  }
  if (uri_path(resources, c->res, sizeof c->res) != 0) {
    FAIL(c, "fmi2Instantiate: fmuResourceLocation '%s': expected a file: URI of the resources folder",
         resources ? resources : "(null)");
    inst_free(c);
    return NULL;
  }
  char path[4200], have[128] = "";
  snprintf(path, sizeof path, "%s/guid.txt", c->res);
  FILE* g = fopen(path, "r");
  if (!g || !fgets(have, sizeof have, g)) {
    FAIL(c, "fmi2Instantiate: %s: cannot read it: not this FMU's resources folder", path);
    if (g) fclose(g);
    inst_free(c);
    return NULL;
  }
  fclose(g);
  have[strcspn(have, "\r\n")] = '\0';
  if (!guid || strcmp(guid, have) != 0) {
    FAIL(c, "fmi2Instantiate: GUID %s, but the resources are of %s", guid ? guid : "(null)", have);
    inst_free(c);
    return NULL;
  }
  if (inst_setup(c) != 0) {
    inst_free(c);
    return NULL;
  }
  return c;
}

EXPORT void fmi2FreeInstance(fmi2Component comp) { inst_free(comp); }

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean tolDefined, fmi2Real tol,
                                      fmi2Real start, fmi2Boolean stopDefined, fmi2Real stop) {
  (void)tolDefined, (void)tol, (void)stopDefined, (void)stop;
  inst* c = comp;
  if (!c) return fmi2Error;
  if (c->st != S_INSTANTIATED) return FAIL(c, "fmi2SetupExperiment: only after fmi2Instantiate");
  if (start != 0)
    return FAIL(c, "fmi2SetupExperiment: startTime = %g: the scenario starts at t = 0", start);
  return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
  inst* c = comp;
  if (!c) return fmi2Error;
  if (c->st != S_INSTANTIATED) return FAIL(c, "fmi2EnterInitializationMode: only after fmi2Instantiate");
  c->st = S_INIT;
  return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
  inst* c = comp;
  if (!c) return fmi2Error;
  if (c->st != S_INIT) return FAIL(c, "fmi2ExitInitializationMode: only in initialization mode");
  int any = c->external != c->external0;
  for (int i = 0; i < c->nk && !any; ++i) any = c->pset[i];
  if (any && rebuild(c) != 0) {
    c->st = S_ERROR;
    return fmi2Error;
  }
  c->st = S_STEP;
  return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component comp) {
  inst* c = comp;
  if (!c) return fmi2Error;
  if (c->st != S_STEP && c->st != S_ERROR) return FAIL(c, "fmi2Terminate: not in step mode");
  c->st = S_TERMINATED;
  return fmi2OK;
}

EXPORT fmi2Status fmi2Reset(fmi2Component comp) {
  inst* c = comp;
  if (!c) return fmi2Error;
  return inst_setup(c) == 0 ? fmi2OK : (c->st = S_ERROR, fmi2Error);
}

/*------------------------------------------------------------- get and set */

EXPORT fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                              fmi2Real value[]) {
  inst* c = comp;
  if (!c) return fmi2Error;
  if (n && (!vr || !value)) return FAIL(c, "fmi2GetReal: no arrays");
  ht_metrics m;
  int have_m = 0;
  for (size_t i = 0; i < n; ++i) {
    const ht_fmu_var* x = find_var(c, vr[i]);
    if (!x || x->boolean) return FAIL(c, "fmi2GetReal: no Real variable of value reference %u", vr[i]);
    switch (x->kind) {
    case HT_FMU_PARAM: value[i] = param_value(c, x->index); break;
    case HT_FMU_INPUT: value[i] = c->u[x->index]; break;
    case HT_FMU_ENV: value[i] = c->amb[x->index]; break;
    case HT_FMU_OUTPUT: value[i] = ht_world_signal(c->w, x->index); break;
    case HT_FMU_METRIC:
      if (!have_m && ht_world_get_metrics(c->w, &m) != HT_OK)
        return FAIL(c, "fmi2GetReal: %s", ht_world_errmsg(c->w));
      have_m = 1;
      value[i] = metric_value(&m, x->index);
      break;
    default: return FAIL(c, "fmi2GetReal: value reference %u", vr[i]);
    }
  }
  return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                              const fmi2Real value[]) {
  inst* c = comp;
  if (!c) return fmi2Error;
  if (n && (!vr || !value)) return FAIL(c, "fmi2SetReal: no arrays");
  if (c->st == S_TERMINATED || c->st == S_ERROR) return FAIL(c, "fmi2SetReal: the instance is terminated or failed");
  for (size_t i = 0; i < n; ++i) {
    const ht_fmu_var* x = find_var(c, vr[i]);
    if (!x || x->boolean) return FAIL(c, "fmi2SetReal: no Real variable of value reference %u", vr[i]);
    if (x->kind == HT_FMU_PARAM) {
      if (c->st == S_STEP)
        return FAIL(c, "fmi2SetReal: %s is a fixed parameter: set it before fmi2ExitInitializationMode", x->name);
      if (!(value[i] >= x->min && value[i] <= x->max))
        return FAIL(c, "fmi2SetReal: %s = %g is out of range: expected %g <= %s <= %g", x->name, value[i],
                    x->min, x->name, x->max);
      c->pval[x->index] = value[i];
      c->pset[x->index] = 1;
    } else if (x->kind == HT_FMU_INPUT || x->kind == HT_FMU_ENV) {
      if (!isfinite(value[i])) return FAIL(c, "fmi2SetReal: %s = %g: expected a finite value", x->name, value[i]);
      if (x->kind == HT_FMU_ENV && x->index == 0 && !(value[i] > 0))
        return FAIL(c, "fmi2SetReal: %s = %g: expected a temperature > 0 K", x->name, value[i]);
      (x->kind == HT_FMU_INPUT ? c->u : c->amb)[x->index] = value[i];
    } else {
      return FAIL(c, "fmi2SetReal: %s is an output", x->name);
    }
  }
  return fmi2OK;
}

EXPORT fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                 fmi2Boolean value[]) {
  inst* c = comp;
  if (!c) return fmi2Error;
  for (size_t i = 0; i < n; ++i) {
    const ht_fmu_var* x = find_var(c, vr[i]);
    if (!x || !x->boolean) return FAIL(c, "fmi2GetBoolean: no Boolean variable of value reference %u", vr[i]);
    value[i] = c->external ? fmi2True : fmi2False;
  }
  return fmi2OK;
}

EXPORT fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Boolean value[]) {
  inst* c = comp;
  if (!c) return fmi2Error;
  for (size_t i = 0; i < n; ++i) {
    const ht_fmu_var* x = find_var(c, vr[i]);
    if (!x || !x->boolean) return FAIL(c, "fmi2SetBoolean: no Boolean variable of value reference %u", vr[i]);
    if (c->st != S_INSTANTIATED && c->st != S_INIT)
      return FAIL(c, "fmi2SetBoolean: %s is a fixed parameter: set it before fmi2ExitInitializationMode", x->name);
    c->external = value[i] != fmi2False;
  }
  return fmi2OK;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                 fmi2Integer value[]) {
  (void)value;
  inst* c = comp;
  if (!c) return fmi2Error;
  return n ? FAIL(c, "fmi2GetInteger: the FMU has no Integer variables (value reference %u)", vr[0]) : fmi2OK;
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Integer value[]) {
  (void)value;
  inst* c = comp;
  if (!c) return fmi2Error;
  return n ? FAIL(c, "fmi2SetInteger: the FMU has no Integer variables (value reference %u)", vr[0]) : fmi2OK;
}
EXPORT fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                fmi2String value[]) {
  (void)value;
  inst* c = comp;
  if (!c) return fmi2Error;
  return n ? FAIL(c, "fmi2GetString: the FMU has no String variables (value reference %u)", vr[0]) : fmi2OK;
}
EXPORT fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t n,
                                const fmi2String value[]) {
  (void)value;
  inst* c = comp;
  if (!c) return fmi2Error;
  return n ? FAIL(c, "fmi2SetString: the FMU has no String variables (value reference %u)", vr[0]) : fmi2OK;
}

/*------------------------------------------------------------- stepping */

/* Writes the inputs that changed at the current time: the environment, and
 * the commands under external control. */
static int write_inputs(inst* c) {
  for (int i = 0; i < NENV; ++i) {
    if (c->amb[i] == c->amb_held[i] || isnan(c->amb[i])) continue;
    if (ht_world_set_environment(c->w, k_env[i], c->amb[i]) != HT_OK)
      return FAIL(c, "u.%s = %g at t = %.9g s: %s", k_env[i], c->amb[i], c->t, ht_world_errmsg(c->w)), -1;
    c->amb_held[i] = c->amb[i];
    if (log_add(&c->log, LOG_ENV + i, c->t, &c->amb[i], 1)) return FAIL(c, "out of memory"), -1;
  }
  if (!c->external || c->na == 0) return 0;
  if (memcmp(c->u, c->held, sizeof *c->u * (size_t)c->na) == 0) return 0;
  if (ht_world_write_actuators(c->w, c->u, c->na) != HT_OK)
    return FAIL(c, "writing the commands at t = %.9g s: %s", ht_world_time(c->w), ht_world_errmsg(c->w)), -1;
  memcpy(c->held, c->u, sizeof *c->u * (size_t)c->na);
  if (log_add(&c->log, LOG_WRITE, c->t, c->u, c->na)) return FAIL(c, "out of memory"), -1;
  return 0;
}

EXPORT fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior) {
  (void)noSetPrior;
  inst* c = comp;
  if (!c) return fmi2Error;
  if (c->st != S_STEP) return FAIL(c, "fmi2DoStep: not in step mode (call fmi2ExitInitializationMode)");
  if (!(fabs(t - c->t) <= 1e-9 * fmax(1.0, fabs(t))))
    return FAIL(c, "fmi2DoStep: currentCommunicationPoint = %.17g s, but the instance is at t = %.17g s", t, c->t);
  if (!(h >= 0) || !isfinite(h))
    return FAIL(c, "fmi2DoStep: communicationStepSize = %g: expected h >= 0", h);
  if (write_inputs(c)) {
    c->st = S_ERROR;
    return fmi2Error;
  }
  if (h == 0) return fmi2OK;
  const double t_end = c->t + h;
  if (log_add(&c->log, LOG_RUN, t_end, NULL, 0)) {
    c->st = S_ERROR;
    return FAIL(c, "out of memory");
  }
  const int rc = ht_world_run(c->w, t_end, NULL, NULL);
  if (rc != HT_OK) {
    c->st = S_ERROR;
    return FAIL(c, "fmi2DoStep from t = %.9g s to %.9g s: %s (%s)", c->t, t_end, ht_world_errmsg(c->w),
                ht_code_name(rc));
  }
  c->t = t_end;
  return fmi2OK;
}

EXPORT fmi2Status fmi2CancelStep(fmi2Component comp) {
  return FAIL((inst*)comp, "fmi2CancelStep: fmi2DoStep returns when the step is done (no asynchronous steps)");
}

EXPORT fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status* value) {
  inst* c = comp;
  if (!c) return fmi2Error;
  if (s == fmi2DoStepStatus) {
    *value = c->st == S_ERROR ? fmi2Error : fmi2OK;
    return fmi2OK;
  }
  return fmi2Discard;
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real* value) {
  inst* c = comp;
  if (!c) return fmi2Error;
  if (s == fmi2LastSuccessfulTime) {
    *value = c->t;
    return fmi2OK;
  }
  return fmi2Discard;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer* value) {
  (void)comp, (void)s, (void)value;
  return fmi2Discard;
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean* value) {
  inst* c = comp;
  if (!c) return fmi2Error;
  if (s == fmi2Terminated) {
    *value = fmi2False;
    return fmi2OK;
  }
  return fmi2Discard;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String* value) {
  (void)comp, (void)s, (void)value;
  return fmi2Discard;
}

EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                              size_t n, const fmi2Integer order[], const fmi2Real value[]) {
  (void)vr, (void)n, (void)order, (void)value;
  return FAIL((inst*)comp, "fmi2SetRealInputDerivatives: the FMU does not interpolate inputs (canInterpolateInputs = false)");
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[],
                                               size_t n, const fmi2Integer order[], fmi2Real value[]) {
  (void)vr, (void)n, (void)order, (void)value;
  return FAIL((inst*)comp, "fmi2GetRealOutputDerivatives: maxOutputDerivativeOrder = 0");
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference u[], size_t nu,
                                               const fmi2ValueReference k[], size_t nk,
                                               const fmi2Real dk[], fmi2Real du[]) {
  (void)u, (void)nu, (void)k, (void)nk, (void)dk, (void)du;
  return FAIL((inst*)comp, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative = false)");
}

/*------------------------------------------------------------- FMU state */

static void state_free(fmu_state* s) {
  if (!s) return;
  free(s->pval), free(s->pset), free(s->u), free(s->held);
  log_free(&s->log);
  ht_world_free(&s->w);
  free(s);
}

static fmu_state* state_new(int nk, int na) {
  fmu_state* s = calloc(1, sizeof *s);
  if (!s) return NULL;
  s->magic = STATE_MAGIC;
  s->nk = nk, s->na = na;
  s->pval = calloc((size_t)nk, sizeof *s->pval);
  s->pset = calloc((size_t)nk, 1);
  s->u = calloc((size_t)(na > 0 ? na : 1), sizeof *s->u);
  s->held = calloc((size_t)(na > 0 ? na : 1), sizeof *s->held);
  if (!s->pval || !s->pset || !s->u || !s->held) {
    state_free(s);
    return NULL;
  }
  return s;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate* out) {
  inst* c = comp;
  if (!c || !out) return fmi2Error;
  fmu_state* s = *out && ((fmu_state*)*out)->magic == STATE_MAGIC ? *out : NULL;
  if (s && (s->nk != c->nk || s->na != c->na)) return FAIL(c, "fmi2GetFMUstate: a state of another FMU");
  const int fresh = !s;
  if (fresh && !(s = state_new(c->nk, c->na))) return FAIL(c, "out of memory");
  memcpy(s->pval, c->pval, sizeof *s->pval * (size_t)c->nk);
  memcpy(s->pset, c->pset, (size_t)c->nk);
  memcpy(s->u, c->u, sizeof *s->u * (size_t)c->na);
  memcpy(s->held, c->held, sizeof *s->held * (size_t)c->na);
  memcpy(s->amb, c->amb, sizeof s->amb);
  memcpy(s->amb_held, c->amb_held, sizeof s->amb_held);
  s->external = c->external;
  s->t = c->t;
  s->st = c->st;
  log_free(&s->log);
  ht_world_free(&s->w);
  if (log_copy(&s->log, &c->log) || !(s->w = ht_world_create_like(c->w)) || ht_world_copy(s->w, c->w) != HT_OK) {
    const char* why = s->w ? ht_world_errmsg(s->w) : "out of memory";
    FAIL(c, "fmi2GetFMUstate: %s", why);
    if (fresh) state_free(s);
    return fmi2Error;
  }
  *out = s;
  return fmi2OK;
}

/* Replays log l on a world built from the state's parameters. */
static ht_world* replay(inst* c, const fmu_state* s) {
  ht_config* cfg = make_config(c, s->pval, s->pset, s->external);
  if (!cfg) return NULL;
  ht_world* w = make_world(c, cfg);
  ht_config_free(&cfg);
  if (!w) return NULL;
  for (size_t i = 0; i < s->log.n; ++i) {
    const log_entry* e = &s->log.e[i];
    const int rc = e->kind == LOG_WRITE ? ht_world_write_actuators(w, s->log.u + e->u, s->na)
                   : e->kind >= LOG_ENV ? ht_world_set_environment(w, k_env[e->kind - LOG_ENV], s->log.u[e->u])
                                        : ht_world_run(w, e->t, NULL, NULL);
    if (rc != HT_OK) {
      FAIL(c, "fmi2SetFMUstate: the replay to t = %.9g s failed: %s", e->t, ht_world_errmsg(w));
      ht_world_free(&w);
      return NULL;
    }
  }
  return w;
}

EXPORT fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state) {
  inst* c = comp;
  fmu_state* s = state;
  if (!c) return fmi2Error;
  if (!s || s->magic != STATE_MAGIC || s->nk != c->nk || s->na != c->na)
    return FAIL(c, "fmi2SetFMUstate: not a state of this FMU");
  run_log l;
  if (log_copy(&l, &s->log)) return FAIL(c, "out of memory");
  int same_params = s->external == c->external && memcmp(s->pset, c->pset, (size_t)c->nk) == 0;
  for (int i = 0; i < c->nk && same_params; ++i)
    same_params = !s->pset[i] || s->pval[i] == c->pval[i];
  /* the quick way: the world copy, onto a world of the same model */
  if (s->w && same_params && ht_world_copy(c->w, s->w) == HT_OK) {
    /* done */
  } else {
    ht_world* w = replay(c, s);
    if (!w) {
      log_free(&l);
      return fmi2Error;
    }
    ht_world_free(&c->w);
    c->w = w;
  }
  memcpy(c->pval, s->pval, sizeof *c->pval * (size_t)c->nk);
  memcpy(c->pset, s->pset, (size_t)c->nk);
  memcpy(c->u, s->u, sizeof *c->u * (size_t)c->na);
  memcpy(c->held, s->held, sizeof *c->held * (size_t)c->na);
  memcpy(c->amb, s->amb, sizeof c->amb);
  memcpy(c->amb_held, s->amb_held, sizeof c->amb_held);
  c->external = s->external;
  c->t = s->t;
  c->st = s->st == S_INSTANTIATED || s->st == S_INIT ? s->st : S_STEP;
  log_free(&c->log);
  c->log = l;
  return fmi2OK;
}

EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate* state) {
  (void)comp;
  if (!state) return fmi2OK;
  state_free(*state);
  *state = NULL;
  return fmi2OK;
}

/* The serialized form (this machine's byte order and doubles: an FMU for
 * x86_64-linux): "HTFMI2S1", nk, na, external, st, t, pset[nk], pval[nk],
 * u[na], held[na], env[NENV], amb_held[NENV], n, then per entry kind
 * (u32), t (double) and, for a write, its na commands, for an environment
 * input its value. */
static const char k_ser_magic[8] = {'H', 'T', 'F', 'M', 'I', '2', 'S', '1'};

typedef struct wbuf {
  fmi2Byte* p;
  size_t n, cap;
} wbuf;
static void put(wbuf* b, const void* v, size_t len) {
  if (b->p && b->n + len <= b->cap) memcpy(b->p + b->n, v, len);
  b->n += len;
}
static void put_u32(wbuf* b, uint32_t v) { put(b, &v, sizeof v); }

static size_t serialize(const fmu_state* s, fmi2Byte* out, size_t cap) {
  wbuf b = {out, 0, cap};
  put(&b, k_ser_magic, sizeof k_ser_magic);
  put_u32(&b, (uint32_t)s->nk);
  put_u32(&b, (uint32_t)s->na);
  put_u32(&b, (uint32_t)s->external);
  put_u32(&b, (uint32_t)s->st);
  put(&b, &s->t, sizeof s->t);
  put(&b, s->pset, (size_t)s->nk);
  put(&b, s->pval, sizeof *s->pval * (size_t)s->nk);
  put(&b, s->u, sizeof *s->u * (size_t)s->na);
  put(&b, s->held, sizeof *s->held * (size_t)s->na);
  put(&b, s->amb, sizeof s->amb);
  put(&b, s->amb_held, sizeof s->amb_held);
  put_u32(&b, (uint32_t)s->log.n);
  for (size_t i = 0; i < s->log.n; ++i) {
    put_u32(&b, (uint32_t)s->log.e[i].kind);
    put(&b, &s->log.e[i].t, sizeof(double));
    if (s->log.e[i].kind == LOG_WRITE) put(&b, s->log.u + s->log.e[i].u, sizeof(double) * (size_t)s->na);
    if (s->log.e[i].kind >= LOG_ENV) put(&b, s->log.u + s->log.e[i].u, sizeof(double));
  }
  return b.n;
}

EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t* size) {
  inst* c = comp;
  fmu_state* s = state;
  if (!c || !size) return fmi2Error;
  if (!s || s->magic != STATE_MAGIC) return FAIL(c, "fmi2SerializedFMUstateSize: not a state of this FMU");
  *size = serialize(s, NULL, 0);
  return fmi2OK;
}

EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte out[], size_t size) {
  inst* c = comp;
  fmu_state* s = state;
  if (!c) return fmi2Error;
  if (!s || s->magic != STATE_MAGIC) return FAIL(c, "fmi2SerializeFMUstate: not a state of this FMU");
  const size_t need = serialize(s, NULL, 0);
  if (!out || size < need)
    return FAIL(c, "fmi2SerializeFMUstate: %zu bytes given, %zu needed (fmi2SerializedFMUstateSize)", size, need);
  serialize(s, out, size);
  return fmi2OK;
}

typedef struct rbuf {
  const fmi2Byte* p;
  size_t n, at;
  int bad;
} rbuf;
static void get(rbuf* b, void* v, size_t len) {
  if (b->bad || b->n - b->at < len) {
    b->bad = 1;
    memset(v, 0, len);
    return;
  }
  memcpy(v, b->p + b->at, len);
  b->at += len;
}
static uint32_t get_u32(rbuf* b) {
  uint32_t v;
  get(b, &v, sizeof v);
  return v;
}

EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte in[], size_t size,
                                          fmi2FMUstate* out) {
  inst* c = comp;
  if (!c || !out) return fmi2Error;
  rbuf b = {in, size, 0, 0};
  char magic[8];
  get(&b, magic, sizeof magic);
  const uint32_t nk = get_u32(&b), na = get_u32(&b);
  if (b.bad || memcmp(magic, k_ser_magic, sizeof magic) != 0 || (int)nk != c->nk || (int)na != c->na)
    return FAIL(c, "fmi2DeSerializeFMUstate: not a serialized state of this FMU (%zu bytes)", size);
  fmu_state* s = state_new(c->nk, c->na);
  if (!s) return FAIL(c, "out of memory");
  s->external = (int)get_u32(&b);
  s->st = (inst_state)get_u32(&b);
  get(&b, &s->t, sizeof s->t);
  get(&b, s->pset, nk);
  get(&b, s->pval, sizeof *s->pval * nk);
  get(&b, s->u, sizeof *s->u * na);
  get(&b, s->held, sizeof *s->held * na);
  get(&b, s->amb, sizeof s->amb);
  get(&b, s->amb_held, sizeof s->amb_held);
  const uint32_t n = get_u32(&b);
  double* u = malloc(sizeof *u * (na ? na : 1));
  if (!u) {
    state_free(s);
    return FAIL(c, "out of memory");
  }
  for (uint32_t i = 0; i < n && !b.bad; ++i) {
    const uint32_t kind = get_u32(&b);
    double t;
    get(&b, &t, sizeof t);
    if (kind == LOG_WRITE) get(&b, u, sizeof *u * na);
    if (kind >= LOG_ENV) get(&b, u, sizeof *u);
    if (kind >= LOG_ENV + NENV) b.bad = 1;
    if (!b.bad && log_add(&s->log, (int)kind, t, u, (int)na)) b.bad = 1;
  }
  free(u);
  if (b.bad || b.at != size || s->st > S_ERROR) {
    state_free(s);
    return FAIL(c, "fmi2DeSerializeFMUstate: a truncated or damaged state (%zu bytes)", size);
  }
  *out = s;
  return fmi2OK;
}
