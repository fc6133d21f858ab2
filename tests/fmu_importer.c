/* fmu_importer.c -- a test importer of FMI 2.0 co-simulation FMUs: loads an
 * unpacked FMU's binaries/linux64/ID.so with dlopen (nothing of hydrotherm
 * is linked), finds the variables in modelDescription.xml, and runs it.
 *
 * usage: fmu_importer DIR MODE ...
 *   run H STOP OUT.csv       the scenario's law; OUT: t and every y.* output at
 *                            each communication point (%.17g); prints the
 *                            metrics at STOP
 *   save H T_SAVE STOP [ext] instance A to T_SAVE, its state serialized and
 *                            restored in instance B, both on to STOP: every
 *                            output equal bit for bit at every point; then A
 *                            rewound to the in-memory state taken at T_SAVE
 *                            and run again: equal to its first pass.  ext:
 *                            external_control, the valves driven by sines and
 *                            the environment stepped
 *   threads H STOP           two instances on two threads and one alone: the
 *                            same outputs bit for bit
 *   env H STOP               the environment inputs (u.T_amb_K, u.v_ram_ms) reach
 *                            the plant and hold
 *   errors                   errors reach the logger and return fmi2Error
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <math.h>
#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2.h"
#include "fmu_import_util.h"

typedef struct fmu {
#define HT_FMI2_PTR(name, ret, args) name##TYPE* name;
  HT_FMI2_FUNCTIONS(HT_FMI2_PTR)
#undef HT_FMI2_PTR
  void* so;
  char dir[4096], uri[4200], guid[128], id[128];
  int nv;
  char (*names)[128];
  unsigned* vr;
  int* is_output;
} fmu;

static int g_logged;
static int g_quiet;
static void logger(fmi2ComponentEnvironment env, fmi2String inst, fmi2Status s, fmi2String cat,
                   fmi2String fmt, ...) {
  (void)env;
  char msg[4096];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  __atomic_fetch_add(&g_logged, 1, __ATOMIC_SEQ_CST);
  if (!g_quiet) fprintf(stderr, "[%s] %s status %d: %s\n", inst, cat, (int)s, msg);
}
static const fmi2CallbackFunctions k_cb = {logger, calloc, free, NULL, NULL};

static void load(fmu* f, const char* dir) {
  memset(f, 0, sizeof *f);
  snprintf(f->dir, sizeof f->dir, "%s", dir);
  char path[4300];
  const char* xml = read_model_description(dir, path, sizeof path);
  const char* root = strstr(xml, "<fmiModelDescription");
  const char* cs = strstr(xml, "<CoSimulation");
  if (!root || !cs || attr(root, "guid", f->guid, sizeof f->guid) || attr(cs, "modelIdentifier", f->id, sizeof f->id))
    die("%s: no guid or modelIdentifier", path);
  for (const char* p = xml; (p = strstr(p, "<ScalarVariable")); ++p) f->nv++;
  f->names = calloc((size_t)f->nv, sizeof *f->names);
  f->vr = calloc((size_t)f->nv, sizeof *f->vr);
  f->is_output = calloc((size_t)f->nv, sizeof *f->is_output);
  int i = 0;
  for (const char* p = xml; (p = strstr(p, "<ScalarVariable")); ++p, ++i) {
    char v[64], c[64];
    if (attr(p, "name", f->names[i], sizeof f->names[i]) || attr(p, "valueReference", v, sizeof v) ||
        attr(p, "causality", c, sizeof c))
      die("ScalarVariable %d: no name, valueReference or causality", i + 1);
    f->vr[i] = (unsigned)strtoul(v, NULL, 10);
    f->is_output[i] = strcmp(c, "output") == 0;
  }
  snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, f->id);
  f->so = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  if (!f->so) die("dlopen %s: %s", path, dlerror());
#define HT_FMI2_SYM(name, ret, args)                              \
  *(void**)&f->name = dlsym(f->so, #name);                        \
  if (!f->name) die("%s: no function %s", path, #name);
  HT_FMI2_FUNCTIONS(HT_FMI2_SYM)
#undef HT_FMI2_SYM
  snprintf(f->uri, sizeof f->uri, "file://%s/resources", dir);
}

static unsigned vr_of(const fmu* f, const char* name) {
  for (int i = 0; i < f->nv; ++i)
    if (strcmp(f->names[i], name) == 0) return f->vr[i];
  die("no variable %s", name);
  return 0;
}

static void ok(fmi2Status s, const char* what) {
  if (s != fmi2OK) die("%s returned %d", what, (int)s);
}

static fmi2Component start(const fmu* f, const char* name, int external) {
  fmi2Component c = f->fmi2Instantiate(name, fmi2CoSimulation, f->guid, f->uri, &k_cb, fmi2False, fmi2False);
  if (!c) die("fmi2Instantiate %s failed", name);
  ok(f->fmi2SetupExperiment(c, fmi2False, 0, 0, fmi2False, 0), "fmi2SetupExperiment");
  ok(f->fmi2EnterInitializationMode(c), "fmi2EnterInitializationMode");
  if (external) {
    const fmi2ValueReference sw = vr_of(f, "external_control");
    const fmi2Boolean on = fmi2True;
    ok(f->fmi2SetBoolean(c, &sw, 1, &on), "fmi2SetBoolean external_control");
  }
  ok(f->fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode");
  return c;
}

/* every output's value into y (nout of them), in one call as a master reads
 * its outputs (the FMU works the metrics out once per call, not once per
 * metric) */
static int outputs(const fmu* f, fmi2Component c, double* y) {
  fmi2ValueReference vr[1024];
  int k = 0;
  for (int i = 0; i < f->nv; ++i)
    if (f->is_output[i]) {
      if (k == 1024) die("more than 1024 outputs");
      vr[k++] = f->vr[i];
    }
  ok(f->fmi2GetReal(c, vr, (size_t)k, y), "fmi2GetReal");
  return k;
}
static int nout(const fmu* f) {
  int k = 0;
  for (int i = 0; i < f->nv; ++i) k += f->is_output[i];
  return k;
}

/* the valves driven from outside (external mode) */
static void drive(const fmu* f, fmi2Component c, double t) {
  const fmi2ValueReference vr[2] = {vr_of(f, "u.u_fan_V"), vr_of(f, "u.u_pump_V")};
  const double u[2] = {5 + 3 * sin(0.011 * t), 4 + 2 * sin(0.017 * t + 1)};
  ok(f->fmi2SetReal(c, vr, 2, u), "fmi2SetReal inputs");
  /* the environment steps too */
  const fmi2ValueReference ve[2] = {vr_of(f, "u.T_amb_K"), vr_of(f, "u.v_ram_ms")};
  const double e[2] = {t < 50 ? 302 : 306, t < 80 ? 0 : 2.5};
  ok(f->fmi2SetReal(c, ve, 2, e), "fmi2SetReal environment");
}

/* steps from t to t_end by h (the last one shorter), checking each */
static double step_to(const fmu* f, fmi2Component c, double t, double t_end, double h, int external,
                      FILE* out, double* y, long* nsteps) {
  const int ny = nout(f);
  long k = 0;
  const double t0 = t;
  while (t < t_end - 1e-9) {
    if (external) drive(f, c, t);
    /* the importer's clock: t0 + k h, as a master keeps it */
    double tn = t0 + (double)(k + 1) * h;
    if (tn > t_end) tn = t_end;
    ok(f->fmi2DoStep(c, t, tn - t, fmi2True), "fmi2DoStep");
    t = tn;
    ++k;
    if (out || y) {
      double v[1024];
      outputs(f, c, v);
      if (out) {
        fprintf(out, "%.17g", t);
        for (int i = 0; i < ny; ++i) fprintf(out, ",%.17g", v[i]);
        fputc('\n', out);
      }
      if (y) memcpy(y + (size_t)(*nsteps + k - 1) * (size_t)ny, v, sizeof(double) * (size_t)ny);
    }
  }
  if (nsteps) *nsteps += k;
  return t;
}

static void print_metrics(const fmu* f, fmi2Component c) {
  const char* m[] = {"y.e_ss_K", "y.e_max_K", "y.P_avg_W"};
  for (int i = 0; i < 3; ++i) {
    const fmi2ValueReference vr = vr_of(f, m[i]);
    double v;
    ok(f->fmi2GetReal(c, &vr, 1, &v), "fmi2GetReal metric");
    printf("%s=%.17g\n", m[i] + 2, v);
  }
}

static void finish(const fmu* f, fmi2Component c) {
  ok(f->fmi2Terminate(c), "fmi2Terminate");
  f->fmi2FreeInstance(c);
}

static int cmd_run(const fmu* f, double h, double stop, const char* path) {
  FILE* out = fopen(path, "w");
  if (!out) die("%s: cannot write", path);
  fputs("time", out);
  for (int i = 0; i < f->nv; ++i)
    if (f->is_output[i]) fprintf(out, ",%s", f->names[i] + 2);
  fputc('\n', out);
  fmi2Component c = start(f, "run", 0);
  double v[1024];
  outputs(f, c, v);
  fprintf(out, "0");
  for (int i = 0; i < nout(f); ++i) fprintf(out, ",%.17g", v[i]);
  fputc('\n', out);
  step_to(f, c, 0, stop, h, 0, out, NULL, NULL);
  fclose(out);
  print_metrics(f, c);
  finish(f, c);
  return 0;
}

static void compare(const double* a, const double* b, long nsteps, int ny, const char* what) {
  for (long k = 0; k < nsteps; ++k)
    for (int i = 0; i < ny; ++i) {
      const double x = a[(size_t)k * (size_t)ny + (size_t)i], y = b[(size_t)k * (size_t)ny + (size_t)i];
      if (memcmp(&x, &y, sizeof x) != 0 && !(isnan(x) && isnan(y)))
        die("%s: step %ld, output %d: %.17g != %.17g", what, k + 1, i, x, y);
    }
}

static int cmd_save(const fmu* f, double h, double t_save, double stop, int ext) {
  const int ny = nout(f);
  const long nmax = (long)ceil((stop - t_save) / h) + 2;
  double* ya = malloc(sizeof(double) * (size_t)nmax * (size_t)ny);
  double* yb = malloc(sizeof(double) * (size_t)nmax * (size_t)ny);
  double* yc = malloc(sizeof(double) * (size_t)nmax * (size_t)ny);
  fmi2Component a = start(f, "A", ext);
  double t = step_to(f, a, 0, t_save, h, ext, NULL, NULL, NULL);
  fmi2FMUstate s = NULL, mem = NULL;
  ok(f->fmi2GetFMUstate(a, &s), "fmi2GetFMUstate");
  ok(f->fmi2GetFMUstate(a, &mem), "fmi2GetFMUstate");
  size_t size = 0;
  ok(f->fmi2SerializedFMUstateSize(a, s, &size), "fmi2SerializedFMUstateSize");
  fmi2Byte* bytes = malloc(size);
  ok(f->fmi2SerializeFMUstate(a, s, bytes, size), "fmi2SerializeFMUstate");
  ok(f->fmi2FreeFMUstate(a, &s), "fmi2FreeFMUstate");
  long na = 0, nb = 0, nc = 0;
  step_to(f, a, t, stop, h, ext, NULL, ya, &na);
  /* B: a fresh instance given the serialized state */
  fmi2Component b = start(f, "B", 0);
  fmi2FMUstate sb = NULL;
  ok(f->fmi2DeSerializeFMUstate(b, bytes, size, &sb), "fmi2DeSerializeFMUstate");
  ok(f->fmi2SetFMUstate(b, sb), "fmi2SetFMUstate (deserialized)");
  ok(f->fmi2FreeFMUstate(b, &sb), "fmi2FreeFMUstate");
  step_to(f, b, t, stop, h, ext, NULL, yb, &nb);
  if (na != nb) die("A took %ld steps, B %ld", na, nb);
  compare(ya, yb, na, ny, "serialized state restored in a second instance");
  printf("serialized state (%zu bytes) at t = %g s, restored in a second instance: %ld steps to %g s, "
         "%d outputs equal bit for bit\n", size, t, na, stop, ny);
  /* A rewound to the in-memory state */
  ok(f->fmi2SetFMUstate(a, mem), "fmi2SetFMUstate (in memory)");
  ok(f->fmi2FreeFMUstate(a, &mem), "fmi2FreeFMUstate");
  step_to(f, a, t, stop, h, ext, NULL, yc, &nc);
  compare(ya, yc, na, ny, "instance rewound to its in-memory state");
  printf("instance rewound to its state at t = %g s: %ld steps equal bit for bit\n", t, nc);
  finish(f, a);
  finish(f, b);
  free(bytes), free(ya), free(yb), free(yc);
  return 0;
}

typedef struct job {
  const fmu* f;
  double h, stop;
  double* y;
  long n;
  char name[16];
} job;

static void* run_job(void* p) {
  job* j = p;
  fmi2Component c = start(j->f, j->name, 0);
  step_to(j->f, c, 0, j->stop, j->h, 0, NULL, j->y, &j->n);
  finish(j->f, c);
  return NULL;
}

static int cmd_threads(const fmu* f, double h, double stop) {
  const int ny = nout(f);
  const long nmax = (long)ceil(stop / h) + 2;
  job j[3];
  pthread_t th[2];
  for (int i = 0; i < 3; ++i) {
    j[i] = (job){.f = f, .h = h, .stop = stop, .n = 0};
    snprintf(j[i].name, sizeof j[i].name, "T%d", i);
    j[i].y = malloc(sizeof(double) * (size_t)nmax * (size_t)ny);
  }
  for (int i = 0; i < 2; ++i)
    if (pthread_create(&th[i], NULL, run_job, &j[i])) die("pthread_create");
  for (int i = 0; i < 2; ++i) pthread_join(th[i], NULL);
  run_job(&j[2]);
  if (j[0].n != j[2].n || j[1].n != j[2].n) die("the instances took different numbers of steps");
  compare(j[0].y, j[2].y, j[2].n, ny, "thread 1 against the lone instance");
  compare(j[1].y, j[2].y, j[2].n, ny, "thread 2 against the lone instance");
  printf("two instances on two threads and one alone: %ld steps to %g s, %d outputs equal bit for bit\n",
         j[2].n, stop, ny);
  for (int i = 0; i < 3; ++i) free(j[i].y);
  return 0;
}

/* the environment inputs reach the plant: from STOP/2 on, T_amb 310 K and
 * ram air 3 m/s (the scenario's law in charge) */
static int cmd_env(const fmu* f, double h, double stop) {
  fmi2Component a = start(f, "base", 0), b = start(f, "env", 0);
  double t = step_to(f, a, 0, stop / 2, h, 0, NULL, NULL, NULL);
  step_to(f, b, 0, stop / 2, h, 0, NULL, NULL, NULL);
  const fmi2ValueReference ve[2] = {vr_of(f, "u.T_amb_K"), vr_of(f, "u.v_ram_ms")};
  const double e[2] = {310, 3};
  ok(f->fmi2SetReal(b, ve, 2, e), "fmi2SetReal environment");
  step_to(f, a, t, stop, h, 0, NULL, NULL, NULL);
  step_to(f, b, t, stop, h, 0, NULL, NULL, NULL);
  const fmi2ValueReference y[4] = {vr_of(f, "y.T_amb_K"), vr_of(f, "y.v_ram_ms"), vr_of(f, "y.Q_air_W"),
                                   vr_of(f, "y.T_radiator_K")};
  double ya[4], yb[4], back[2];
  ok(f->fmi2GetReal(a, y, 4, ya), "fmi2GetReal");
  ok(f->fmi2GetReal(b, y, 4, yb), "fmi2GetReal");
  ok(f->fmi2GetReal(b, ve, 2, back), "fmi2GetReal inputs");
  if (yb[0] != 310 || yb[1] != 3 || back[0] != 310 || back[1] != 3)
    die("the environment inputs do not hold: T_amb %g, v_ram %g", yb[0], yb[1]);
  if (ya[0] == 310 || !(fabs(yb[3] - ya[3]) > 0.1) || !(fabs(yb[2] - ya[2]) > 1))
    die("the environment did not reach the plant: T_radiator %g (base %g)", yb[3], ya[3]);
  printf("environment inputs: from t = %g s T_amb 310 K, ram air 3 m/s: y.T_amb_K %g, y.v_ram_ms %g; "
         "T_radiator %.6g K (base %.6g K), Q_air %.6g W (base %.6g W) at %g s\n",
         t, yb[0], yb[1], yb[3], ya[3], yb[2], ya[2], stop);
  finish(f, a);
  finish(f, b);
  return 0;
}

static void expect_error(fmi2Status s, const char* what) {
  const int before = g_logged;
  (void)before;
  if (s != fmi2Error) die("%s: expected fmi2Error, got %d", what, (int)s);
}

static int cmd_errors(const fmu* f) {
  g_quiet = 1;
  int logged = g_logged;
  if (f->fmi2Instantiate("bad", fmi2CoSimulation, "{not-the-guid}", f->uri, &k_cb, 0, 0))
    die("a wrong GUID was accepted");
  if (g_logged == logged) die("a wrong GUID was not logged");
  logged = g_logged;
  if (f->fmi2Instantiate("me", fmi2ModelExchange, f->guid, f->uri, &k_cb, 0, 0))
    die("model exchange was accepted");
  if (g_logged == logged) die("model exchange was not logged");
  fmi2Component c = f->fmi2Instantiate("e", fmi2CoSimulation, f->guid, f->uri, &k_cb, 0, 0);
  if (!c) die("fmi2Instantiate failed");
  ok(f->fmi2EnterInitializationMode(c), "fmi2EnterInitializationMode");
  /* a parameter out of its range */
  const fmi2ValueReference p = vr_of(f, "p.T_ref_offset_K");
  const double bad = 1e9;
  logged = g_logged;
  expect_error(f->fmi2SetReal(c, &p, 1, &bad), "a parameter out of range");
  if (g_logged == logged) die("a parameter out of range was not logged");
  const fmi2ValueReference y = vr_of(f, "y.T_engine_K");
  const double one = 1;
  expect_error(f->fmi2SetReal(c, &y, 1, &one), "setting an output");
  const fmi2ValueReference none = 123456789u;
  double v;
  expect_error(f->fmi2GetReal(c, &none, 1, &v), "an unknown value reference");
  ok(f->fmi2ExitInitializationMode(c), "fmi2ExitInitializationMode");
  logged = g_logged;
  expect_error(f->fmi2DoStep(c, 5.0, 0.01, fmi2True), "fmi2DoStep at the wrong time");
  if (g_logged == logged) die("fmi2DoStep at the wrong time was not logged");
  ok(f->fmi2DoStep(c, 0.0, 0.01, fmi2True), "fmi2DoStep");
  expect_error(f->fmi2SetReal(c, &p, 1, &one), "a fixed parameter after initialization");
  fmi2FMUstate s = NULL;
  expect_error(f->fmi2DeSerializeFMUstate(c, "garbage", 7, &s), "a damaged serialized state");
  finish(f, c);
  printf("errors: each reached the logger and returned fmi2Error (%d messages)\n", g_logged);
  return 0;
}

int main(int argc, char** argv) {
  if (argc < 3) die("usage: fmu_importer DIR run|save|threads|errors ...");
  static fmu f;
  load(&f, argv[1]);
  if (strcmp(f.fmi2GetVersion(), "2.0") != 0) die("fmi2GetVersion: %s", f.fmi2GetVersion());
  if (strcmp(f.fmi2GetTypesPlatform(), "default") != 0) die("fmi2GetTypesPlatform");
  int rc = 2;
  const char* m = argv[2];
  if (strcmp(m, "run") == 0 && argc == 6)
    rc = cmd_run(&f, atof(argv[3]), atof(argv[4]), argv[5]);
  else if (strcmp(m, "save") == 0 && (argc == 6 || argc == 7))
    rc = cmd_save(&f, atof(argv[3]), atof(argv[4]), atof(argv[5]), argc == 7 && strcmp(argv[6], "ext") == 0);
  else if (strcmp(m, "threads") == 0 && argc == 5)
    rc = cmd_threads(&f, atof(argv[3]), atof(argv[4]));
  else if (strcmp(m, "env") == 0 && argc == 5)
    rc = cmd_env(&f, atof(argv[3]), atof(argv[4]));
  else if (strcmp(m, "errors") == 0)
    rc = cmd_errors(&f);
  else
    die("usage: fmu_importer DIR run H STOP OUT | save H T_SAVE STOP [ext] | threads H STOP | errors");
  free(f.names), free(f.vr), free(f.is_output);
  dlclose(f.so);
  return rc;
}
