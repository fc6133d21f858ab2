/* fmu_vars.c -- the FMU's variables from the library's lists (the key table,
 * the actuator vector, the signals, HT_FMU_METRIC_LIST) and the
 * modelDescription.xml written from them (hydrotherm_fmu.h). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_internal.h"
#include "hydrotherm/hydrotherm_fmu.h"

static void errf(char* err, size_t n, const char* fmt, ...) {
  if (!err || !n) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(err, n, fmt, ap);
  va_end(ap);
}

int ht_fmu_key_is_switch(const ht_key_info* k) { return strcmp(k->name, "control") == 0; }

static const char* unit_or_null(const char* u) {
  return !u || !u[0] || strcmp(u, "-") == 0 ? NULL : u;
}

typedef struct metric_info {
  const char* name;
  const char* unit;
  const char* doc;
} metric_info;
static const metric_info k_metrics[] = {
#define HT_FMU_METRIC_INFO(name, unit, field, doc) {name, unit, doc},
    HT_FMU_METRIC_LIST(HT_FMU_METRIC_INFO)
#undef HT_FMU_METRIC_INFO
};
#define NMETRICS ((int)(sizeof k_metrics / sizeof k_metrics[0]))

double ht_fmu_metric_value(const ht_metrics* m, int i) {
  int k = 0;
#define HT_FMU_METRIC_VALUE(name, unit, field, doc) \
  if (k++ == i) return m->field;
  HT_FMU_METRIC_LIST(HT_FMU_METRIC_VALUE)
#undef HT_FMU_METRIC_VALUE
  return NAN;
}

int ht_fmu_variables(const ht_config* c, const ht_world* w, ht_fmu_var** out, char* err,
                     size_t errlen) {
  *out = NULL;
  if (!c || !w) {
    errf(err, errlen, "ht_fmu_variables: no configuration or no world");
    return HT_EINVAL;
  }
  const int nk = ht_key_count(), na = ht_world_actuator_count(w), ns = ht_world_signal_count(w);
  if (na < 0 || ns <= 0) {
    errf(err, errlen, "ht_fmu_variables: the world is not initialized");
    return HT_ESTATE;
  }
  static const char* const k_env[][2] = {
#define HT_FMU_ENV_INFO(name, doc) {name, doc},
      HT_WORLD_ENVIRONMENT_LIST(HT_FMU_ENV_INFO)
#undef HT_FMU_ENV_INFO
  };
  const int nenv = (int)(sizeof k_env / sizeof k_env[0]);
  const size_t cap = (size_t)(nk + na + ns + NMETRICS + 1 + nenv);
  ht_fmu_var* v = calloc(cap, sizeof *v);
  double* u0 = malloc(sizeof(double) * (size_t)(na > 0 ? na : 1));
  if (!v || !u0) {
    free(v), free(u0);
    errf(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  int n = 0;
  for (int i = 0; i < nk; ++i) {
    const ht_key_info* k = ht_key_at(i);
    if (ht_fmu_key_is_switch(k)) continue; /* external_control */
    ht_fmu_var* x = &v[n++];
    snprintf(x->name, sizeof x->name, "p.%s", k->name);
    x->vr = HT_FMU_VR_PARAM + (unsigned)i;
    x->kind = HT_FMU_PARAM;
    x->index = i;
    x->unit = unit_or_null(k->unit);
    if (ht_config_get(c, k->name, &x->start) != HT_OK) x->start = k->def;
    x->min = k->min;
    x->max = k->max;
    x->doc = k->doc;
  }
  if (ht_world_read_actuators(w, u0, na) != HT_OK && na > 0) {
    free(v), free(u0);
    errf(err, errlen, "ht_fmu_variables: %s", ht_world_errmsg(w));
    return HT_ESTATE;
  }
  for (int id = 0; id < na; ++id) {
    ht_channel_info ci;
    if (ht_world_actuator_info(w, id, &ci) != HT_OK) continue;
    ht_fmu_var* x = &v[n++];
    snprintf(x->name, sizeof x->name, "u.%s", ci.name);
    x->vr = HT_FMU_VR_INPUT + (unsigned)id;
    x->kind = HT_FMU_INPUT;
    x->index = id;
    x->unit = unit_or_null(ci.unit);
    x->start = u0[id];
    x->min = ci.lo;
    x->max = ci.hi;
    x->discrete = ci.kind == HT_ACTUATOR_COIL1 || ci.kind == HT_ACTUATOR_COIL2;
    x->doc = ci.kind == HT_ACTUATOR_COMMAND  ? "valve command (external_control = true)"
             : ci.kind == HT_ACTUATOR_HEATER ? "heater power (external_control = true)"
                                             : "solenoid output, >= 0.5 energized (external_control = true)";
  }
  free(u0);
  for (int i = 0; i < ns; ++i) {
    ht_fmu_var* x = &v[n++];
    snprintf(x->name, sizeof x->name, "y.%s", ht_world_signal_name(w, i));
    x->vr = HT_FMU_VR_OUTPUT + (unsigned)i;
    x->kind = HT_FMU_OUTPUT;
    x->index = i;
    x->unit = unit_or_null(ht_world_signal_unit(w, i));
    x->start = NAN;
    x->min = -INFINITY;
    x->max = INFINITY;
    x->doc = "world signal";
  }
  for (int i = 0; i < NMETRICS; ++i) {
    ht_fmu_var* x = &v[n++];
    snprintf(x->name, sizeof x->name, "y.%s", k_metrics[i].name);
    x->vr = HT_FMU_VR_METRIC + (unsigned)i;
    x->kind = HT_FMU_METRIC;
    x->index = i;
    x->unit = unit_or_null(k_metrics[i].unit);
    x->start = NAN;
    x->min = -INFINITY;
    x->max = INFINITY;
    x->discrete = 1;
    x->doc = k_metrics[i].doc;
  }
  double control = 0;
  ht_config_get(c, "control", &control);
  ht_fmu_var* x = &v[n++];
  snprintf(x->name, sizeof x->name, "external_control");
  x->vr = HT_FMU_VR_SWITCH;
  x->kind = HT_FMU_SWITCH;
  x->index = 0;
  x->boolean = 1;
  x->discrete = 1;
  x->start = control == 2 ? 1 : 0;
  x->min = 0;
  x->max = 1;
  x->doc = "true: the importer drives the actuators (u.*); false: the scenario's controller";
  for (int i = 0; i < nenv; ++i) {
    const int sig = ht_world_signal_index(w, k_env[i][0]);
    if (sig < 0) continue; /* a world without it */
    x = &v[n++];
    snprintf(x->name, sizeof x->name, "u.%s", k_env[i][0]);
    x->vr = HT_FMU_VR_ENV + (unsigned)i;
    x->kind = HT_FMU_ENV;
    x->index = i;
    x->unit = unit_or_null(ht_world_signal_unit(w, sig));
    x->start = ht_world_signal(w, sig);
    x->min = -INFINITY;
    x->max = INFINITY;
    x->doc = k_env[i][1];
  }
  *out = v;
  return n;
}

/*------------------------------------------------------------- XML */

typedef struct sbuf {
  char* p;
  size_t n, cap;
  int oom;
} sbuf;

static void sb_add(sbuf* b, const char* s, size_t len) {
  if (b->oom) return;
  if (b->n + len + 1 > b->cap) {
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < b->n + len + 1) cap *= 2;
    char* q = realloc(b->p, cap);
    if (!q) {
      b->oom = 1;
      return;
    }
    b->p = q, b->cap = cap;
  }
  memcpy(b->p + b->n, s, len);
  b->n += len;
  b->p[b->n] = '\0';
}

static void sb_printf(sbuf* b, const char* fmt, ...) __attribute__((format(printf, 2, 3)));
static void sb_printf(sbuf* b, const char* fmt, ...) {
  char tmp[1024];
  va_list ap;
  va_start(ap, fmt);
  int k = vsnprintf(tmp, sizeof tmp, fmt, ap);
  va_end(ap);
  if (k < 0) return;
  if ((size_t)k < sizeof tmp) {
    sb_add(b, tmp, (size_t)k);
    return;
  }
  char* big = malloc((size_t)k + 1);
  if (!big) {
    b->oom = 1;
    return;
  }
  va_start(ap, fmt);
  vsnprintf(big, (size_t)k + 1, fmt, ap);
  va_end(ap);
  sb_add(b, big, (size_t)k);
  free(big);
}

/* An attribute value, escaped. */
static void sb_esc(sbuf* b, const char* s) {
  for (; s && *s; ++s) {
    switch (*s) {
    case '&': sb_add(b, "&amp;", 5); break;
    case '<': sb_add(b, "&lt;", 4); break;
    case '>': sb_add(b, "&gt;", 4); break;
    case '"': sb_add(b, "&quot;", 6); break;
    case '\n': sb_add(b, " ", 1); break;
    default:
      if ((unsigned char)*s >= 0x20 || *s == '\t') sb_add(b, s, 1);
      break;
    }
  }
}

/* The number as xs:double reads it, round trip. */
static void sb_num(sbuf* b, double v) {
  if (isinf(v))
    sb_add(b, v > 0 ? "INF" : "-INF", v > 0 ? 3 : 4);
  else
    sb_printf(b, "%.17g", v);
}

static int unit_seen(const char** units, int n, const char* u) {
  for (int i = 0; i < n; ++i)
    if (strcmp(units[i], u) == 0) return 1;
  return 0;
}

int ht_fmu_model_description(const ht_config* c, const ht_world* w, int fmi_version, const char* id,
                             const char* guid, char** xml, size_t* len, char* err, size_t errlen) {
  *xml = NULL;
  *len = 0;
  const int v3 = fmi_version == 3;
  if (fmi_version != 2 && fmi_version != 3) {
    errf(err, errlen, "FMI version %d: expected 2 or 3", fmi_version);
    return HT_EINVAL;
  }
  ht_fmu_var* v = NULL;
  const int n = ht_fmu_variables(c, w, &v, err, errlen);
  if (n < 0) return n;
  const char** units = malloc(sizeof(char*) * (size_t)(n > 0 ? n : 1));
  if (!units) {
    free(v);
    errf(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  int nu = 0;
  for (int i = 0; i < n; ++i)
    if (v[i].unit && !unit_seen(units, nu, v[i].unit)) units[nu++] = v[i].unit;
  const char** u2 = realloc(units, sizeof(char*) * (size_t)(nu + 1));
  if (u2) units = u2;
  if (v3 && u2 && !unit_seen(units, nu, "s")) units[nu++] = "s"; /* time's */
  double dur = 0, period = 0;
  ht_config_get(c, "duration_s", &dur);
  ht_config_get(c, "period_s", &period);
  sbuf b = {0};
  sb_printf(&b, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
  sb_printf(&b, "<fmiModelDescription fmiVersion=\"%s\" modelName=\"", v3 ? "3.0" : "2.0");
  sb_esc(&b, ht_config_name(c) && ht_config_name(c)[0] ? ht_config_name(c) : id);
  sb_printf(&b, "\" %s=\"%s\" description=\"hydrotherm: the hydraulically actuated "
                "engine-cooling plant of Frick (Clemson, 2007)\" author=\"hydrotherm\" "
                "version=\"%s\" generationTool=\"hydrotherm %s (%s)\" "
                "variableNamingConvention=\"structured\"%s>\n",
            v3 ? "instantiationToken" : "guid", guid, ht_version(), ht_version(), ht_revision(),
            v3 ? "" : " numberOfEventIndicators=\"0\"");
  sb_printf(&b, "  <CoSimulation modelIdentifier=\"");
  sb_esc(&b, id);
  if (v3)
    sb_printf(&b, "\" needsExecutionTool=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" "
                  "canGetAndSetFMUState=\"true\" canSerializeFMUState=\"true\" "
                  "providesDirectionalDerivatives=\"false\" providesAdjointDerivatives=\"false\" "
                  "canHandleVariableCommunicationStepSize=\"true\" maxOutputDerivativeOrder=\"0\" "
                  "providesIntermediateUpdate=\"false\" canReturnEarlyAfterIntermediateUpdate=\"false\" "
                  "hasEventMode=\"false\"/>\n");
  else
    sb_printf(&b, "\" needsExecutionTool=\"false\" canHandleVariableCommunicationStepSize=\"true\" "
                  "canInterpolateInputs=\"false\" maxOutputDerivativeOrder=\"0\" "
                  "canRunAsynchronuously=\"false\" canBeInstantiatedOnlyOncePerProcess=\"false\" "
                  "canNotUseMemoryManagementFunctions=\"true\" canGetAndSetFMUstate=\"true\" "
                  "canSerializeFMUstate=\"true\" providesDirectionalDerivative=\"false\"/>\n");
  sb_printf(&b, "  <UnitDefinitions>\n");
  for (int i = 0; i < nu; ++i) {
    sb_printf(&b, "    <Unit name=\"");
    sb_esc(&b, units[i]);
    sb_printf(&b, "\"/>\n");
  }
  sb_printf(&b, "  </UnitDefinitions>\n");
  sb_printf(&b, "  <LogCategories>\n"
                "    <Category name=\"logStatusError\" description=\"errors\"/>\n"
                "    <Category name=\"logStatusWarning\" description=\"warnings\"/>\n"
                "    <Category name=\"logAll\" description=\"every message\"/>\n"
                "  </LogCategories>\n");
  sb_printf(&b, "  <DefaultExperiment startTime=\"0\" stopTime=\"");
  sb_num(&b, dur);
  sb_printf(&b, "\" stepSize=\"");
  sb_num(&b, period);
  sb_printf(&b, "\"/>\n  <ModelVariables>\n");
  /* FMI 3.0: the independent variable, time (value reference 0: no list's) */
  if (v3)
    sb_printf(&b, "    <Float64 name=\"time\" valueReference=\"0\" causality=\"independent\" "
                  "variability=\"continuous\" unit=\"s\" description=\"simulated time\"/>\n");
  for (int i = 0; i < n; ++i) {
    const ht_fmu_var* x = &v[i];
    const char* causality = x->kind == HT_FMU_PARAM || x->kind == HT_FMU_SWITCH ? "parameter"
                            : x->kind == HT_FMU_INPUT || x->kind == HT_FMU_ENV  ? "input"
                                                                                : "output";
    const char* variability = x->kind == HT_FMU_PARAM || x->kind == HT_FMU_SWITCH ? "fixed"
                              : x->discrete ? "discrete" : "continuous";
    const int has_start = x->kind == HT_FMU_PARAM || x->kind == HT_FMU_INPUT || x->kind == HT_FMU_ENV ||
                          x->kind == HT_FMU_SWITCH;
    if (v3)
      sb_printf(&b, "    <!-- %d --><%s name=\"", i + 2, x->boolean ? "Boolean" : "Float64");
    else
      sb_printf(&b, "    <!-- %d --><ScalarVariable name=\"", i + 1);
    sb_esc(&b, x->name);
    sb_printf(&b, "\" valueReference=\"%u\" causality=\"%s\" variability=\"%s\"", x->vr, causality,
              variability);
    if (x->kind == HT_FMU_PARAM || x->kind == HT_FMU_SWITCH) sb_printf(&b, " initial=\"exact\"");
    if (x->kind == HT_FMU_OUTPUT || x->kind == HT_FMU_METRIC) sb_printf(&b, " initial=\"calculated\"");
    sb_printf(&b, " description=\"");
    sb_esc(&b, x->doc);
    sb_printf(&b, "\"");
    if (!v3) sb_printf(&b, ">\n      <%s", x->boolean ? "Boolean" : "Real");
    if (x->boolean) {
      sb_printf(&b, " start=\"%s\"", x->start != 0 ? "true" : "false");
    } else {
      if (x->unit) {
        sb_printf(&b, " unit=\"");
        sb_esc(&b, x->unit);
        sb_printf(&b, "\"");
      }
      if (isfinite(x->min)) sb_printf(&b, " min=\""), sb_num(&b, x->min), sb_printf(&b, "\"");
      if (isfinite(x->max)) sb_printf(&b, " max=\""), sb_num(&b, x->max), sb_printf(&b, "\"");
      if (has_start) sb_printf(&b, " start=\""), sb_num(&b, x->start), sb_printf(&b, "\"");
    }
    sb_printf(&b, v3 ? "/>\n" : "/>\n    </ScalarVariable>\n");
  }
  sb_printf(&b, "  </ModelVariables>\n  <ModelStructure>\n");
  if (v3) {
    for (int i = 0; i < n; ++i)
      if (v[i].kind == HT_FMU_OUTPUT || v[i].kind == HT_FMU_METRIC)
        sb_printf(&b, "    <Output valueReference=\"%u\"/>\n", v[i].vr);
    for (int i = 0; i < n; ++i)
      if (v[i].kind == HT_FMU_OUTPUT || v[i].kind == HT_FMU_METRIC)
        sb_printf(&b, "    <InitialUnknown valueReference=\"%u\"/>\n", v[i].vr);
  } else {
    sb_printf(&b, "    <Outputs>\n");
    for (int i = 0; i < n; ++i)
      if (v[i].kind == HT_FMU_OUTPUT || v[i].kind == HT_FMU_METRIC)
        sb_printf(&b, "      <Unknown index=\"%d\"/>\n", i + 1);
    sb_printf(&b, "    </Outputs>\n    <InitialUnknowns>\n");
    for (int i = 0; i < n; ++i)
      if (v[i].kind == HT_FMU_OUTPUT || v[i].kind == HT_FMU_METRIC)
        sb_printf(&b, "      <Unknown index=\"%d\"/>\n", i + 1);
    sb_printf(&b, "    </InitialUnknowns>\n");
  }
  sb_printf(&b, "  </ModelStructure>\n</fmiModelDescription>\n");
  free(units);
  free(v);
  if (b.oom) {
    free(b.p);
    errf(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  *xml = b.p;
  *len = b.n;
  return HT_OK;
}
