/* fmi3_cs.c -- the FMU's shared object for FMI 3.0 co-simulation: the same
 * instance, stepping, log and state as FMI 2.0 (fmi2_cs.c, included here
 * with its fmi2* functions hidden), behind the FMI 3.0 functions.  No event
 * mode, no clocks, no intermediate update: a step returns when it is done.
 * Float64 variables are FMI 2.0's Real ones, the Boolean external_control its
 * Boolean; the value references are the same. */
#define HT_FMI2_EXPORT __attribute__((visibility("hidden")))
#include "fmi2_cs.c"

#include "fmi3.h"

#define EXPORT3 __attribute__((visibility("default")))

typedef struct inst3 {
  fmi2Component c;
  fmi3LogMessageCallback log;
  fmi3InstanceEnvironment env;
} inst3;

/* FMI 2.0's logger onto FMI 3.0's (the status codes are the same numbers). */
static void log3(fmi2ComponentEnvironment env, fmi2String name, fmi2Status s, fmi2String cat,
                 fmi2String fmt, ...) {
  (void)name;
  const inst3* w = env;
  if (!w || !w->log) return;
  char msg[2048];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  w->log(w->env, (fmi3Status)s, cat, msg);
}

static fmi3Status st3(fmi2Status s) { return s == fmi2Pending ? fmi3Error : (fmi3Status)s; }
static fmi2Component C(fmi3Instance i) { return i ? ((inst3*)i)->c : NULL; }
static fmi3Status no(fmi3Instance i, const char* what) {
  return st3(FAIL(C(i), "%s: not provided by this FMU (co-simulation without event mode, clocks "
                        "or derivatives)", what));
}

EXPORT3 const char* fmi3GetVersion(void) { return "3.0"; }

EXPORT3 fmi3Status fmi3SetDebugLogging(fmi3Instance i, fmi3Boolean on, size_t n, const fmi3String cats[]) {
  return st3(fmi2SetDebugLogging(C(i), on, n, cats));
}

EXPORT3 fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resourcePath, fmi3Boolean visible,
    fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback update) {
  (void)earlyReturnAllowed, (void)required, (void)update;
  inst3* w = calloc(1, sizeof *w);
  if (!w) return NULL;
  w->log = logMessage;
  w->env = env;
  if (eventModeUsed || nRequired > 0) {
    if (logMessage)
      logMessage(env, fmi3Error, "logStatusError",
                 "fmi3InstantiateCoSimulation: this FMU has no event mode and no intermediate variables");
    free(w);
    return NULL;
  }
  /* the resource folder's path as the file: URI FMI 2.0 takes ('%' and
   * bytes outside the printable ASCII escaped) */
  char uri[4200];
  size_t k = (size_t)snprintf(uri, sizeof uri, "file://");
  for (const char* p = resourcePath ? resourcePath : ""; *p && k + 4 < sizeof uri; ++p) {
    const unsigned char b = (unsigned char)*p;
    if (b == '%' || b <= 0x20 || b >= 0x7f)
      k += (size_t)snprintf(uri + k, sizeof uri - k, "%%%02X", b);
    else
      uri[k++] = (char)b;
  }
  uri[k] = '\0';
  const fmi2CallbackFunctions cb = {log3, NULL, NULL, NULL, w};
  w->c = fmi2Instantiate(name, fmi2CoSimulation, token, uri, &cb, visible, logging);
  if (!w->c) {
    free(w);
    return NULL;
  }
  return w;
}

EXPORT3 fmi3Instance fmi3InstantiateModelExchange(fmi3String name, fmi3String token, fmi3String res,
                                                  fmi3Boolean visible, fmi3Boolean logging,
                                                  fmi3InstanceEnvironment env, fmi3LogMessageCallback log) {
  (void)name, (void)token, (void)res, (void)visible, (void)logging;
  if (log) log(env, fmi3Error, "logStatusError", "fmi3InstantiateModelExchange: this FMU is for co-simulation only");
  return NULL;
}

EXPORT3 fmi3Instance fmi3InstantiateScheduledExecution(
    fmi3String name, fmi3String token, fmi3String res, fmi3Boolean visible, fmi3Boolean logging,
    fmi3InstanceEnvironment env, fmi3LogMessageCallback log, fmi3ClockUpdateCallback clock,
    fmi3LockPreemptionCallback lock, fmi3UnlockPreemptionCallback unlock) {
  (void)name, (void)token, (void)res, (void)visible, (void)logging, (void)clock, (void)lock, (void)unlock;
  if (log) log(env, fmi3Error, "logStatusError", "fmi3InstantiateScheduledExecution: this FMU is for co-simulation only");
  return NULL;
}

EXPORT3 void fmi3FreeInstance(fmi3Instance i) {
  if (!i) return;
  fmi2FreeInstance(C(i));
  free(i);
}

EXPORT3 fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDefined, fmi3Float64 tol,
                                               fmi3Float64 start, fmi3Boolean stopDefined, fmi3Float64 stop) {
  const fmi2Status s = fmi2SetupExperiment(C(i), tolDefined, tol, start, stopDefined, stop);
  return s != fmi2OK ? st3(s) : st3(fmi2EnterInitializationMode(C(i)));
}
EXPORT3 fmi3Status fmi3ExitInitializationMode(fmi3Instance i) { return st3(fmi2ExitInitializationMode(C(i))); }
EXPORT3 fmi3Status fmi3EnterEventMode(fmi3Instance i) { return no(i, "fmi3EnterEventMode"); }
EXPORT3 fmi3Status fmi3Terminate(fmi3Instance i) { return st3(fmi2Terminate(C(i))); }
EXPORT3 fmi3Status fmi3Reset(fmi3Instance i) { return st3(fmi2Reset(C(i))); }

/*------------------------------------------------------------- get and set */

EXPORT3 fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Float64 v[], size_t nv) {
  if (nv != nvr) return st3(FAIL(C(i), "fmi3GetFloat64: %zu values for %zu scalars", nv, nvr));
  return st3(fmi2GetReal(C(i), vr, nvr, v));
}
EXPORT3 fmi3Status fmi3SetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Float64 v[], size_t nv) {
  if (nv != nvr) return st3(FAIL(C(i), "fmi3SetFloat64: %zu values for %zu scalars", nv, nvr));
  return st3(fmi2SetReal(C(i), vr, nvr, v));
}
EXPORT3 fmi3Status fmi3GetBoolean(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                  fmi3Boolean v[], size_t nv) {
  if (nv != nvr) return st3(FAIL(C(i), "fmi3GetBoolean: %zu values for %zu scalars", nv, nvr));
  for (size_t k = 0; k < nvr; ++k) {
    fmi2Boolean b = fmi2False;
    const fmi2Status s = fmi2GetBoolean(C(i), &vr[k], 1, &b);
    if (s != fmi2OK) return st3(s);
    v[k] = b != fmi2False;
  }
  return fmi3OK;
}
EXPORT3 fmi3Status fmi3SetBoolean(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                  const fmi3Boolean v[], size_t nv) {
  if (nv != nvr) return st3(FAIL(C(i), "fmi3SetBoolean: %zu values for %zu scalars", nv, nvr));
  for (size_t k = 0; k < nvr; ++k) {
    const fmi2Boolean b = v[k] ? fmi2True : fmi2False;
    const fmi2Status s = fmi2SetBoolean(C(i), &vr[k], 1, &b);
    if (s != fmi2OK) return st3(s);
  }
  return fmi3OK;
}

/* the types this FMU has no variables of */
#define HT_FMI3_NONE(T, CT)                                                                        \
  EXPORT3 fmi3Status fmi3Get##T(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, CT v[], \
                                size_t nv) {                                                       \
    (void)v, (void)nv;                                                                             \
    return nvr ? st3(FAIL(C(i), "fmi3Get" #T ": no " #T " variable (value reference %u)", vr[0]))  \
               : fmi3OK;                                                                           \
  }                                                                                                \
  EXPORT3 fmi3Status fmi3Set##T(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,         \
                                const CT v[], size_t nv) {                                         \
    (void)v, (void)nv;                                                                             \
    return nvr ? st3(FAIL(C(i), "fmi3Set" #T ": no " #T " variable (value reference %u)", vr[0]))  \
               : fmi3OK;                                                                           \
  }
HT_FMI3_NONE(Float32, fmi3Float32)
HT_FMI3_NONE(Int8, fmi3Int8)
HT_FMI3_NONE(UInt8, fmi3UInt8)
HT_FMI3_NONE(Int16, fmi3Int16)
HT_FMI3_NONE(UInt16, fmi3UInt16)
HT_FMI3_NONE(Int32, fmi3Int32)
HT_FMI3_NONE(UInt32, fmi3UInt32)
HT_FMI3_NONE(Int64, fmi3Int64)
HT_FMI3_NONE(UInt64, fmi3UInt64)
HT_FMI3_NONE(String, fmi3String)
#undef HT_FMI3_NONE

EXPORT3 fmi3Status fmi3GetBinary(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                 size_t sizes[], fmi3Binary v[], size_t nv) {
  (void)vr, (void)sizes, (void)v, (void)nv;
  return nvr ? no(i, "fmi3GetBinary") : fmi3OK;
}
EXPORT3 fmi3Status fmi3SetBinary(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                 const size_t sizes[], const fmi3Binary v[], size_t nv) {
  (void)vr, (void)sizes, (void)v, (void)nv;
  return nvr ? no(i, "fmi3SetBinary") : fmi3OK;
}
EXPORT3 fmi3Status fmi3GetClock(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, fmi3Clock v[]) {
  (void)vr, (void)v;
  return nvr ? no(i, "fmi3GetClock") : fmi3OK;
}
EXPORT3 fmi3Status fmi3SetClock(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock v[]) {
  (void)vr, (void)v;
  return nvr ? no(i, "fmi3SetClock") : fmi3OK;
}

EXPORT3 fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance i, fmi3ValueReference vr, size_t* n) {
  (void)vr, (void)n;
  return no(i, "fmi3GetNumberOfVariableDependencies");
}
EXPORT3 fmi3Status fmi3GetVariableDependencies(fmi3Instance i, fmi3ValueReference dep, size_t ed[],
                                               fmi3ValueReference ind[], size_t ei[],
                                               fmi3DependencyKind kinds[], size_t n) {
  (void)dep, (void)ed, (void)ind, (void)ei, (void)kinds, (void)n;
  return no(i, "fmi3GetVariableDependencies");
}

/*------------------------------------------------------------- FMU state */

EXPORT3 fmi3Status fmi3GetFMUState(fmi3Instance i, fmi3FMUState* s) { return st3(fmi2GetFMUstate(C(i), s)); }
EXPORT3 fmi3Status fmi3SetFMUState(fmi3Instance i, fmi3FMUState s) { return st3(fmi2SetFMUstate(C(i), s)); }
EXPORT3 fmi3Status fmi3FreeFMUState(fmi3Instance i, fmi3FMUState* s) { return st3(fmi2FreeFMUstate(C(i), s)); }
EXPORT3 fmi3Status fmi3SerializedFMUStateSize(fmi3Instance i, fmi3FMUState s, size_t* n) {
  return st3(fmi2SerializedFMUstateSize(C(i), s, n));
}
EXPORT3 fmi3Status fmi3SerializeFMUState(fmi3Instance i, fmi3FMUState s, fmi3Byte out[], size_t n) {
  return st3(fmi2SerializeFMUstate(C(i), s, (fmi2Byte*)out, n));
}
EXPORT3 fmi3Status fmi3DeserializeFMUState(fmi3Instance i, const fmi3Byte in[], size_t n, fmi3FMUState* s) {
  return st3(fmi2DeSerializeFMUstate(C(i), (const fmi2Byte*)in, n, s));
}

/*------------------------------------------------------------- what is not here */

EXPORT3 fmi3Status fmi3GetDirectionalDerivative(fmi3Instance i, const fmi3ValueReference u[], size_t nu,
                                                const fmi3ValueReference k[], size_t nk,
                                                const fmi3Float64 seed[], size_t ns,
                                                fmi3Float64 sens[], size_t nsens) {
  (void)u, (void)nu, (void)k, (void)nk, (void)seed, (void)ns, (void)sens, (void)nsens;
  return no(i, "fmi3GetDirectionalDerivative");
}
EXPORT3 fmi3Status fmi3GetAdjointDerivative(fmi3Instance i, const fmi3ValueReference u[], size_t nu,
                                            const fmi3ValueReference k[], size_t nk,
                                            const fmi3Float64 seed[], size_t ns, fmi3Float64 sens[],
                                            size_t nsens) {
  (void)u, (void)nu, (void)k, (void)nk, (void)seed, (void)ns, (void)sens, (void)nsens;
  return no(i, "fmi3GetAdjointDerivative");
}
EXPORT3 fmi3Status fmi3EnterConfigurationMode(fmi3Instance i) { return no(i, "fmi3EnterConfigurationMode"); }
EXPORT3 fmi3Status fmi3ExitConfigurationMode(fmi3Instance i) { return no(i, "fmi3ExitConfigurationMode"); }
EXPORT3 fmi3Status fmi3GetIntervalDecimal(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                          fmi3Float64 iv[], fmi3IntervalQualifier q[]) {
  (void)vr, (void)n, (void)iv, (void)q;
  return no(i, "fmi3GetIntervalDecimal");
}
EXPORT3 fmi3Status fmi3GetIntervalFraction(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                           fmi3UInt64 c[], fmi3UInt64 r[], fmi3IntervalQualifier q[]) {
  (void)vr, (void)n, (void)c, (void)r, (void)q;
  return no(i, "fmi3GetIntervalFraction");
}
EXPORT3 fmi3Status fmi3GetShiftDecimal(fmi3Instance i, const fmi3ValueReference vr[], size_t n, fmi3Float64 s[]) {
  (void)vr, (void)n, (void)s;
  return no(i, "fmi3GetShiftDecimal");
}
EXPORT3 fmi3Status fmi3GetShiftFraction(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                        fmi3UInt64 c[], fmi3UInt64 r[]) {
  (void)vr, (void)n, (void)c, (void)r;
  return no(i, "fmi3GetShiftFraction");
}
EXPORT3 fmi3Status fmi3SetIntervalDecimal(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                          const fmi3Float64 iv[]) {
  (void)vr, (void)n, (void)iv;
  return no(i, "fmi3SetIntervalDecimal");
}
EXPORT3 fmi3Status fmi3SetIntervalFraction(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                           const fmi3UInt64 c[], const fmi3UInt64 r[]) {
  (void)vr, (void)n, (void)c, (void)r;
  return no(i, "fmi3SetIntervalFraction");
}
EXPORT3 fmi3Status fmi3SetShiftDecimal(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                       const fmi3Float64 s[]) {
  (void)vr, (void)n, (void)s;
  return no(i, "fmi3SetShiftDecimal");
}
EXPORT3 fmi3Status fmi3SetShiftFraction(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                        const fmi3UInt64 c[], const fmi3UInt64 r[]) {
  (void)vr, (void)n, (void)c, (void)r;
  return no(i, "fmi3SetShiftFraction");
}
EXPORT3 fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance i) { return no(i, "fmi3EvaluateDiscreteStates"); }
EXPORT3 fmi3Status fmi3UpdateDiscreteStates(fmi3Instance i, fmi3Boolean* a, fmi3Boolean* b, fmi3Boolean* c,
                                            fmi3Boolean* d, fmi3Boolean* e, fmi3Float64* t) {
  (void)a, (void)b, (void)c, (void)d, (void)e, (void)t;
  return no(i, "fmi3UpdateDiscreteStates");
}
EXPORT3 fmi3Status fmi3EnterStepMode(fmi3Instance i) { return no(i, "fmi3EnterStepMode (no event mode)"); }
EXPORT3 fmi3Status fmi3GetOutputDerivatives(fmi3Instance i, const fmi3ValueReference vr[], size_t nvr,
                                            const fmi3Int32 orders[], fmi3Float64 v[], size_t nv) {
  (void)vr, (void)nvr, (void)orders, (void)v, (void)nv;
  return no(i, "fmi3GetOutputDerivatives");
}

EXPORT3 fmi3Status fmi3DoStep(fmi3Instance i, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                              fmi3Boolean* eventHandlingNeeded, fmi3Boolean* terminateSimulation,
                              fmi3Boolean* earlyReturn, fmi3Float64* lastSuccessfulTime) {
  const fmi2Status s = fmi2DoStep(C(i), t, h, noSetPrior);
  if (eventHandlingNeeded) *eventHandlingNeeded = false;
  if (terminateSimulation) *terminateSimulation = false;
  if (earlyReturn) *earlyReturn = false;
  if (lastSuccessfulTime && i) *lastSuccessfulTime = ((inst*)C(i))->t;
  return st3(s);
}
