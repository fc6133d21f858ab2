/* fmu3_importer.c -- a test importer of FMI 3.0 co-simulation FMUs: loads an
 * unpacked FMU's binaries/x86_64-linux/ID.so with dlopen (nothing of
 * hydrotherm is linked) and runs it as fmu_importer.c runs an FMI 2.0 one.
 *
 * usage: fmu3_importer DIR MODE ...
 *   run H STOP OUT.csv     the scenario's law; OUT: t and every output at each
 *                          communication point (%.17g); the metrics at STOP
 *   save H T_SAVE STOP     a state serialized at T_SAVE and restored in a second
 *                          instance: every output equal bit for bit to STOP
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3.h"
#include "fmu_import_util.h"

typedef struct fmu {
#define HT_FMI3_PTR(name, ret, args) name##TYPE* name;
  HT_FMI3_FUNCTIONS(HT_FMI3_PTR)
#undef HT_FMI3_PTR
  void* so;
  char res[4200], token[128], id[128];
  int nv;
  char (*names)[128];
  unsigned* vr;
  int* is_output;
} fmu;


static void logmsg(fmi3InstanceEnvironment env, fmi3Status s, fmi3String cat, fmi3String msg) {
  (void)env;
  fprintf(stderr, "%s status %d: %s\n", cat, (int)s, msg);
}

static void load(fmu* f, const char* dir) {
  memset(f, 0, sizeof *f);
  char path[4300];
  const char* xml = read_model_description(dir, path, sizeof path);
  const char* root = strstr(xml, "<fmiModelDescription");
  const char* cs = strstr(xml, "<CoSimulation");
  if (!root || !cs || attr(root, "instantiationToken", f->token, sizeof f->token) ||
      attr(cs, "modelIdentifier", f->id, sizeof f->id))
    die("%s: no instantiationToken or modelIdentifier", path);
  const char* mv = strstr(xml, "<ModelVariables>");
  const char* mve = strstr(xml, "</ModelVariables>");
  if (!mv || !mve) die("no ModelVariables");
  for (const char* p = mv; p < mve && (p = strstr(p, " valueReference=\"")) && p < mve; ++p) f->nv++;
  f->names = calloc((size_t)f->nv, sizeof *f->names);
  f->vr = calloc((size_t)f->nv, sizeof *f->vr);
  f->is_output = calloc((size_t)f->nv, sizeof *f->is_output);
  int i = 0;
  for (const char* p = mv + 1; i < f->nv && (p = strchr(p, '<')) && p < mve; ++p) {
    if (strncmp(p, "<Float64 ", 9) != 0 && strncmp(p, "<Boolean ", 9) != 0) continue;
    char v[64], c[64];
    if (attr(p, "name", f->names[i], sizeof f->names[i]) || attr(p, "valueReference", v, sizeof v) ||
        attr(p, "causality", c, sizeof c))
      die("variable %d: no name, valueReference or causality", i + 1);
    f->vr[i] = (unsigned)strtoul(v, NULL, 10);
    f->is_output[i] = strcmp(c, "output") == 0;
    ++i;
  }
  f->nv = i;
  snprintf(path, sizeof path, "%s/binaries/x86_64-linux/%s.so", dir, f->id);
  f->so = dlopen(path, RTLD_NOW | RTLD_LOCAL);
  if (!f->so) die("dlopen %s: %s", path, dlerror());
#define HT_FMI3_SYM(name, ret, args)       \
  *(void**)&f->name = dlsym(f->so, #name); \
  if (!f->name) die("%s: no function %s", path, #name);
  HT_FMI3_FUNCTIONS(HT_FMI3_SYM)
#undef HT_FMI3_SYM
  snprintf(f->res, sizeof f->res, "%s/resources/", dir);
}

static unsigned vr_of(const fmu* f, const char* name) {
  for (int i = 0; i < f->nv; ++i)
    if (strcmp(f->names[i], name) == 0) return f->vr[i];
  die("no variable %s", name);
  return 0;
}
static void ok(fmi3Status s, const char* what) {
  if (s != fmi3OK) die("%s returned %d", what, (int)s);
}
static int nout(const fmu* f) {
  int k = 0;
  for (int i = 0; i < f->nv; ++i) k += f->is_output[i];
  return k;
}
/* every output's value into y, in one call (the metrics worked out once) */
static void outputs(const fmu* f, fmi3Instance c, double* y) {
  fmi3ValueReference vr[1024];
  size_t k = 0;
  for (int i = 0; i < f->nv; ++i)
    if (f->is_output[i]) {
      if (k == 1024) die("more than 1024 outputs");
      vr[k++] = f->vr[i];
    }
  ok(f->fmi3GetFloat64(c, vr, k, y, k), "fmi3GetFloat64");
}

static fmi3Instance start(const fmu* f, const char* name) {
  fmi3Instance c = f->fmi3InstantiateCoSimulation(name, f->token, f->res, false, false, false, false,
                                                  NULL, 0, NULL, logmsg, NULL);
  if (!c) die("fmi3InstantiateCoSimulation %s failed", name);
  ok(f->fmi3EnterInitializationMode(c, false, 0, 0, false, 0), "fmi3EnterInitializationMode");
  ok(f->fmi3ExitInitializationMode(c), "fmi3ExitInitializationMode");
  return c;
}

static double step_to(const fmu* f, fmi3Instance c, double t, double t_end, double h, FILE* out,
                      double* y, long* nsteps) {
  const int ny = nout(f);
  const double t0 = t;
  long k = 0;
  while (t < t_end - 1e-9) {
    double tn = t0 + (double)(k + 1) * h;
    if (tn > t_end) tn = t_end;
    fmi3Boolean ev = true, term = true, early = true;
    double last = -1;
    ok(f->fmi3DoStep(c, t, tn - t, true, &ev, &term, &early, &last), "fmi3DoStep");
    if (ev || term || early || !(fabs(last - tn) <= 1e-9 * fmax(1.0, tn))) die("fmi3DoStep's flags: event %d terminate %d early %d last %g", ev, term, early, last);
    t = tn;
    ++k;
    double v[1024];
    outputs(f, c, v);
    if (out) {
      fprintf(out, "%.17g", t);
      for (int i = 0; i < ny; ++i) fprintf(out, ",%.17g", v[i]);
      fputc('\n', out);
    }
    if (y) memcpy(y + (size_t)(*nsteps + k - 1) * (size_t)ny, v, sizeof(double) * (size_t)ny);
  }
  if (nsteps) *nsteps += k;
  return t;
}

int main(int argc, char** argv) {
  if (argc < 3) die("usage: fmu3_importer DIR run|save ...");
  static fmu f;
  load(&f, argv[1]);
  if (strcmp(f.fmi3GetVersion(), "3.0") != 0) die("fmi3GetVersion: %s", f.fmi3GetVersion());
  const int ny = nout(&f);
  if (strcmp(argv[2], "run") == 0 && argc == 6) {
    const double h = atof(argv[3]), stop = atof(argv[4]);
    FILE* out = fopen(argv[5], "w");
    if (!out) die("%s: cannot write", argv[5]);
    fputs("time", out);
    for (int i = 0; i < f.nv; ++i)
      if (f.is_output[i]) fprintf(out, ",%s", f.names[i] + 2);
    fputc('\n', out);
    fmi3Instance c = start(&f, "run");
    step_to(&f, c, 0, stop, h, out, NULL, NULL);
    fclose(out);
    const char* m[] = {"y.e_ss_K", "y.e_max_K", "y.P_avg_W"};
    for (int i = 0; i < 3; ++i) {
      const fmi3ValueReference vr = vr_of(&f, m[i]);
      double v;
      ok(f.fmi3GetFloat64(c, &vr, 1, &v, 1), "fmi3GetFloat64");
      printf("%s=%.17g\n", m[i] + 2, v);
    }
    ok(f.fmi3Terminate(c), "fmi3Terminate");
    f.fmi3FreeInstance(c);
  } else if (strcmp(argv[2], "save") == 0 && argc == 6) {
    const double h = atof(argv[3]), t_save = atof(argv[4]), stop = atof(argv[5]);
    const long nmax = (long)ceil((stop - t_save) / h) + 2;
    double* ya = malloc(sizeof(double) * (size_t)nmax * (size_t)ny);
    double* yb = malloc(sizeof(double) * (size_t)nmax * (size_t)ny);
    fmi3Instance a = start(&f, "A");
    const double t = step_to(&f, a, 0, t_save, h, NULL, NULL, NULL);
    fmi3FMUState s = NULL;
    ok(f.fmi3GetFMUState(a, &s), "fmi3GetFMUState");
    size_t size = 0;
    ok(f.fmi3SerializedFMUStateSize(a, s, &size), "fmi3SerializedFMUStateSize");
    fmi3Byte* bytes = malloc(size);
    ok(f.fmi3SerializeFMUState(a, s, bytes, size), "fmi3SerializeFMUState");
    ok(f.fmi3FreeFMUState(a, &s), "fmi3FreeFMUState");
    long na = 0, nb = 0;
    step_to(&f, a, t, stop, h, NULL, ya, &na);
    fmi3Instance b = start(&f, "B");
    fmi3FMUState sb = NULL;
    ok(f.fmi3DeserializeFMUState(b, bytes, size, &sb), "fmi3DeserializeFMUState");
    ok(f.fmi3SetFMUState(b, sb), "fmi3SetFMUState");
    ok(f.fmi3FreeFMUState(b, &sb), "fmi3FreeFMUState");
    step_to(&f, b, t, stop, h, NULL, yb, &nb);
    if (na != nb || memcmp(ya, yb, sizeof(double) * (size_t)na * (size_t)ny) != 0)
      die("the restored instance differs from the first");
    printf("FMI 3.0: serialized state (%zu bytes) at t = %g s, restored in a second instance: %ld steps "
           "to %g s, %d outputs equal bit for bit\n", size, t, na, stop, ny);
    ok(f.fmi3Terminate(a), "fmi3Terminate");
    ok(f.fmi3Terminate(b), "fmi3Terminate");
    f.fmi3FreeInstance(a);
    f.fmi3FreeInstance(b);
    free(bytes), free(ya), free(yb);
  } else {
    die("usage: fmu3_importer DIR run H STOP OUT | save H T_SAVE STOP");
  }
  free(f.names), free(f.vr), free(f.is_output);
  dlclose(f.so);
  return 0;
}
