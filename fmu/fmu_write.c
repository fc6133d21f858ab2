/* fmu_write.c -- `hydrotherm fmu`: the scenario's configuration, its world (for
 * the variables), the model description, and the archive: the runtime with
 * the project's shared libraries beside it, the scenario's files as
 * resources (hydrotherm_fmu.h). */
#define _GNU_SOURCE
#include <ctype.h>
#include <dlfcn.h>
#include <link.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmu_internal.h"
#include "hydrotherm/hydrotherm_config_yaml.h"
#include "hydrotherm/hydrotherm_control.h"
#include "hydrotherm/hydrotherm_files.h"
#include "hydrotherm/hydrotherm_fmu.h"
#include "hydrotherm/hydrotherm_run.h"

static int errf(char* err, size_t n, int code, const char* fmt, ...) {
  if (err && n) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(err, n, fmt, ap);
    va_end(ap);
  }
  return code;
}

/* A whole binary file. */
static int slurp(const char* path, unsigned char** buf, size_t* len, char* err, size_t errlen) {
  *buf = NULL;
  *len = 0;
  FILE* f = fopen(path, "rb");
  if (!f) return errf(err, errlen, HT_EFILE, "%s: cannot open it (%m)", path);
  unsigned char* b = NULL;
  size_t n = 0, cap = 0;
  for (;;) {
    if (n == cap) {
      cap = cap ? 2 * cap : 1 << 20;
      unsigned char* q = realloc(b, cap);
      if (!q) {
        free(b), fclose(f);
        return errf(err, errlen, HT_ENOMEM, "%s: out of memory", path);
      }
      b = q;
    }
    const size_t k = fread(b + n, 1, cap - n, f);
    n += k;
    if (k == 0) break;
  }
  const int bad = ferror(f);
  fclose(f);
  if (bad) {
    free(b);
    return errf(err, errlen, HT_EFILE, "%s: read failed", path);
  }
  *buf = b;
  *len = n;
  return HT_OK;
}

/* The project's shared objects loaded in this process: their paths. */
typedef struct found_libs {
  char hydrotherm[4096]; /* libhydrotherm.so.MAJOR */
  char cvode[4096];      /* libht_cvode.so          */
} found_libs;

static int find_lib(struct dl_phdr_info* info, size_t size, void* user) {
  (void)size;
  found_libs* f = user;
  const char* p = info->dlpi_name;
  if (!p || !p[0]) return 0;
  const char* base = strrchr(p, '/');
  base = base ? base + 1 : p;
  if (strncmp(base, "libhydrotherm.so", 16) == 0) snprintf(f->hydrotherm, sizeof f->hydrotherm, "%s", p);
  if (strcmp(base, "libht_cvode.so") == 0) snprintf(f->cvode, sizeof f->cvode, "%s", p);
  return 0;
}

/* The file name the runtime knows libhydrotherm by (its soname). */
static void soname_of(const char* path, char* out, size_t n) {
  const char* base = strrchr(path, '/');
  base = base ? base + 1 : path;
  /* libhydrotherm.so.0.1.0 -> libhydrotherm.so.0 */
  const size_t bl = strlen(base);
  const size_t k = bl < n ? bl : n - 1;
  memcpy(out, base, k);
  out[k] = '\0';
  char* so = strstr(out, ".so.");
  if (so) {
    char* dot = strchr(so + 4, '.');
    if (dot) *dot = '\0';
  }
}

static int check_identifier(const char* out, char* id, size_t n, char* err, size_t errlen) {
  if (!out || !ht_path_has_ext(out, "fmu"))
    return errf(err, errlen, HT_EINVAL, "--out '%s': expected NAME.fmu", out ? out : "");
  const char* base = strrchr(out, '/');
  base = base ? base + 1 : out;
  const size_t len = strlen(base) - 4;
  if (len == 0 || len >= n || len > 64)
    return errf(err, errlen, HT_EINVAL, "--out '%s': expected NAME.fmu, NAME of 1 to 64 characters", out);
  memcpy(id, base, len);
  id[len] = '\0';
  for (size_t i = 0; i < len; ++i)
    if (!(isalnum((unsigned char)id[i]) || id[i] == '_') || (i == 0 && isdigit((unsigned char)id[0])))
      return errf(err, errlen, HT_EINVAL,
                  "--out '%s': the model identifier '%s' must be a C identifier (letters, digits, "
                  "_; not starting with a digit): it names the shared object and its functions' file",
                  out, id);
  return HT_OK;
}

/* The --set values as an overlay the runtime loads after the scenario and
 * --params: "params:\n  KEY: VALUE\n" (each checked on a configuration). */
static int sets_overlay(const char* const* sets, int nsets, char** yaml, char* err, size_t errlen) {
  size_t cap = 32 + (size_t)nsets * 160;
  char* y = malloc(cap);
  if (!y) return errf(err, errlen, HT_ENOMEM, "out of memory");
  size_t n = (size_t)snprintf(y, cap, "params:\n");
  for (int i = 0; i < nsets; ++i) {
    const char* eq = strchr(sets[i], '=');
    if (!eq || eq == sets[i] || strlen(sets[i]) > 140) {
      free(y);
      return errf(err, errlen, HT_EINVAL, "--set '%s': expected KEY=VALUE", sets[i]);
    }
    const ht_key_info* k = NULL;
    char key[128];
    snprintf(key, sizeof key, "%.*s", (int)(eq - sets[i]), sets[i]);
    k = ht_key_find(key);
    if (!k) {
      free(y);
      return errf(err, errlen, HT_EINVAL, "--set '%s': no key '%s' (hydrotherm params)", sets[i], key);
    }
    for (const char* q = eq + 1; *q; ++q)
      if (!(isalnum((unsigned char)*q) || strchr("+-._", *q))) {
        free(y);
        return errf(err, errlen, HT_EINVAL, "--set '%s': expected a number or a word", sets[i]);
      }
    n += (size_t)snprintf(y + n, cap - n, "  %s: %s\n", k->name, eq + 1);
  }
  *yaml = y;
  return HT_OK;
}

/* Two FNV-1a hashes of the text as a GUID. */
static void guid_of(const char* text, size_t len, char* out, size_t n) {
  uint64_t h1 = 1469598103934665603ull, h2 = 1099511628211ull * 31;
  for (size_t i = 0; i < len; ++i) {
    h1 = (h1 ^ (unsigned char)text[i]) * 1099511628211ull;
    h2 = (h2 ^ (unsigned char)text[len - 1 - i]) * 1099511628211ull;
  }
  snprintf(out, n, "{%08x-%04x-%04x-%04x-%012llx}", (unsigned)(h1 >> 32), (unsigned)(h1 >> 16) & 0xFFFF,
           (unsigned)h1 & 0xFFFF, (unsigned)(h2 >> 48), (unsigned long long)(h2 & 0xFFFFFFFFFFFFull));
}

int ht_fmu_write(const ht_fmu_spec* s, char* err, size_t errlen) {
  if (!s) return errf(err, errlen, HT_EINVAL, "ht_fmu_write: no spec");
  if (s->fmi_version != 0 && s->fmi_version != 2 && s->fmi_version != 3)
    return errf(err, errlen, HT_EINVAL, "--fmi-version %d: expected 2 or 3", s->fmi_version);
  const int ver = s->fmi_version ? s->fmi_version : 2;
  const char* platform = ver == 3 ? "x86_64-linux" : "linux64";
  char id[80];
  int rc = check_identifier(s->out_path, id, sizeof id, err, errlen);
  if (rc != HT_OK) return rc;
  rc = ht_outfile_check(s->out_path, "--out", "fmu", 0, err, errlen);
  if (rc != HT_OK) return rc;

  /* the configuration as the runtime will make it: scenario, overlay, sets */
  char lerr[1024] = "";
  char* scen = NULL;
  char* params = NULL;
  char* sets = NULL;
  size_t scen_len = 0, params_len = 0;
  unsigned char *rt = NULL, *lib = NULL, *cv = NULL;
  size_t rt_len = 0, lib_len = 0, cv_len = 0;
  char* xml = NULL;
  size_t xml_len = 0;
  ht_world* w = NULL;
  ht_config* c = ht_config_create();
  if (!c) return errf(err, errlen, HT_ENOMEM, "out of memory");
  if (s->scenario_path) {
    if ((rc = ht_config_load_yaml(c, s->scenario_path, lerr, sizeof lerr)) != HT_OK) {
      errf(err, errlen, rc, "%s", lerr);
      goto done;
    }
    if ((rc = ht_input_read(s->scenario_path, "a scenario file", HT_INPUT_MAX_YAML, &scen, &scen_len,
                            lerr, sizeof lerr)) != HT_OK) {
      errf(err, errlen, rc, "%s", lerr);
      goto done;
    }
    if (strstr(scen, "params_file")) {
      rc = errf(err, errlen, HT_EINVAL,
                "%s: names a params_file, which the FMU does not carry: give the overlay with "
                "--params instead", s->scenario_path);
      goto done;
    }
  }
  if (s->params_path) {
    if ((rc = ht_config_load_params(c, s->params_path, lerr, sizeof lerr)) != HT_OK) {
      errf(err, errlen, rc, "--params: %s", lerr);
      goto done;
    }
    if ((rc = ht_input_read(s->params_path, "a parameter overlay", HT_INPUT_MAX_YAML, &params,
                            &params_len, lerr, sizeof lerr)) != HT_OK) {
      errf(err, errlen, rc, "--params: %s", lerr);
      goto done;
    }
    if (strstr(params, "params_file")) {
      rc = errf(err, errlen, HT_EINVAL,
                "--params %s: includes another overlay (params_file), which the FMU does not "
                "carry", s->params_path);
      goto done;
    }
  }
  for (int i = 0; i < s->nsets; ++i)
    if ((rc = ht_config_set_arg(c, s->sets[i], lerr, sizeof lerr)) != HT_OK) {
      errf(err, errlen, rc, "--set %s: %s", s->sets[i], lerr);
      goto done;
    }
  if ((rc = sets_overlay(s->sets, s->nsets, &sets, err, errlen)) != HT_OK) goto done;

  /* its world, initialized: the actuators and signals */
  ht_run_options o;
  if ((rc = ht_run_options_of(c, NULL, &o, err, errlen)) != HT_OK) goto done;
  if (!(w = ht_world_create())) {
    rc = errf(err, errlen, HT_ENOMEM, "out of memory");
    goto done;
  }
  const char* where = s->scenario_path ? s->scenario_path : "built-in Test 1";
  if ((rc = ht_scenario_build(w, c, NULL, NULL, lerr, sizeof lerr)) != HT_OK ||
      (rc = ht_world_init(w, &o)) != HT_OK) {
    errf(err, errlen, rc, "%s: %s", where, lerr[0] ? lerr : ht_world_errmsg(w));
    goto done;
  }
  /* the GUID: a hash of the description with a zero GUID */
  char guid[64];
  if ((rc = ht_fmu_model_description(c, w, ver, id, "{00000000-0000-0000-0000-000000000000}", &xml,
                                     &xml_len, err, errlen)) != HT_OK)
    goto done;
  guid_of(xml, xml_len, guid, sizeof guid);
  free(xml);
  xml = NULL;
  if ((rc = ht_fmu_model_description(c, w, ver, id, guid, &xml, &xml_len, err, errlen)) != HT_OK) goto done;

  /* the runtime and the project's libraries it needs */
  found_libs fl = {"", ""};
  dl_iterate_phdr(find_lib, &fl);
  char rt_path[4096 + 64];
  if (s->runtime_path) {
    snprintf(rt_path, sizeof rt_path, "%s", s->runtime_path);
  } else {
    if (!fl.hydrotherm[0]) {
      rc = errf(err, errlen, HT_ESTATE, "ht_fmu_write: libhydrotherm is not loaded from a file");
      goto done;
    }
    snprintf(rt_path, sizeof rt_path, "%s", fl.hydrotherm);
    char* slash = strrchr(rt_path, '/');
    snprintf(slash ? slash + 1 : rt_path, sizeof rt_path - (size_t)(slash ? slash + 1 - rt_path : 0),
             "%s/libhydrotherm_fmi%d.so", HT_FMU_RUNTIME_DIR, ver);
  }
  if (!fl.hydrotherm[0] || !fl.cvode[0]) {
    rc = errf(err, errlen, HT_ESTATE, "ht_fmu_write: cannot find libhydrotherm and libht_cvode among the loaded libraries");
    goto done;
  }
  if ((rc = slurp(rt_path, &rt, &rt_len, lerr, sizeof lerr)) != HT_OK ||
      (rc = slurp(fl.hydrotherm, &lib, &lib_len, lerr, sizeof lerr)) != HT_OK ||
      (rc = slurp(fl.cvode, &cv, &cv_len, lerr, sizeof lerr)) != HT_OK) {
    errf(err, errlen, rc, "the FMU's shared objects: %s", lerr);
    goto done;
  }
  if (ht_elf_set_origin_runpath(rt, rt_len) != HT_OK || ht_elf_set_origin_runpath(lib, lib_len) != HT_OK ||
      ht_elf_set_origin_runpath(cv, cv_len) != HT_OK) {
    rc = errf(err, errlen, HT_EINVAL, "%s, %s, %s: not 64-bit ELF shared objects with a RUNPATH",
              rt_path, fl.hydrotherm, fl.cvode);
    goto done;
  }

  /* the archive */
  ht_outfile out;
  if ((rc = ht_outfile_open(&out, s->out_path, "--out", "fmu", 0, err, errlen)) != HT_OK) goto done;
  ht_zip* z = ht_zip_open(out.f);
  if (!z) {
    ht_outfile_abort(&out);
    rc = errf(err, errlen, HT_ENOMEM, "out of memory");
    goto done;
  }
  char name[512], libname[256];
  soname_of(fl.hydrotherm, libname, sizeof libname);
  char guidtxt[96];
  const int gl = snprintf(guidtxt, sizeof guidtxt, "%s\n", guid);
  rc = ht_zip_add(z, "modelDescription.xml", xml, xml_len);
  snprintf(name, sizeof name, "binaries/%s/%s.so", platform, id);
  if (!rc) rc = ht_zip_add(z, name, rt, rt_len);
  snprintf(name, sizeof name, "binaries/%s/%s", platform, libname);
  if (!rc) rc = ht_zip_add(z, name, lib, lib_len);
  snprintf(name, sizeof name, "binaries/%s/libht_cvode.so", platform);
  if (!rc) rc = ht_zip_add(z, name, cv, cv_len);
  if (!rc && scen) rc = ht_zip_add(z, "resources/scenario.yaml", scen, scen_len);
  if (!rc && params) rc = ht_zip_add(z, "resources/params.yaml", params, params_len);
  if (!rc && s->nsets > 0) rc = ht_zip_add(z, "resources/set.yaml", sets, strlen(sets));
  if (!rc) rc = ht_zip_add(z, "resources/guid.txt", guidtxt, (size_t)gl);
  const int zrc = ht_zip_close(z);
  if (!rc) rc = zrc;
  if (rc != HT_OK) {
    ht_outfile_abort(&out);
    errf(err, errlen, rc, "--out %s: writing the archive failed", s->out_path);
    goto done;
  }
  rc = ht_outfile_commit(&out, err, errlen);

done:
  ht_world_free(&w);
  ht_config_free(&c);
  free(scen), free(params), free(sets), free(xml), free(rt), free(lib), free(cv);
  return rc;
}
