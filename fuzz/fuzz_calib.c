/* fuzz_calib.c -- the calibration's targets-file reader and its series
 * reader (ht_calib_load, plugin/calib/targets.c), through scratch files.
 *
 * The first byte chooses what the rest is:
 *   even: a targets file (the scenario-free measurements run the built-in
 *         Test 1: no scenario file is read);
 *   odd:  a series CSV, named by a fixed targets file (bit 1: with a
 *         window: [0, 50]; bits 2-3: the stride).
 * Properties: a refused file says why in one line "FILE:LINE: ..." and gives
 * no calibration; an accepted one has 1..32 parameters inside their bounds,
 * checked names (ht_name_check) for every measurement and scoped parameter,
 * sigma above HT_CALIB_MIN_SIGMA and |target| / sigma below
 * HT_CALIB_MAX_WEIGHTED for every target, series times increasing inside
 * the window and the run, and at least as many residuals as parameters. */
#include "fuzz_util.h"

#include "calib.h"
#include "config.h"
#include "hydrotherm/hydrotherm_files.h"

#include <math.h>

static const char* targets_scratch(const char* text) {
  static char path[64];
  static int fd = -1;
  if (fd < 0) {
    fd = memfd_create("calib_targets", 0);
    if (fd < 0) abort();
    snprintf(path, sizeof path, "/proc/self/fd/%d", fd);
  }
  const size_t n = strlen(text);
  if (ftruncate(fd, 0) != 0 || pwrite(fd, text, n, 0) != (ssize_t)n) abort();
  return path;
}

static void check_accepted(const ht_calib* c) {
  HT_FUZZ_CHECK(c->np >= 1 && c->np <= HT_CALIB_MAX_PARAMS, "%d parameters", c->np);
  HT_FUZZ_CHECK(c->nm >= 1 && c->nres >= c->np, "%d measurements, %d residuals", c->nm, c->nres);
  char err[512];
  for (int j = 0; j < c->np; ++j) {
    const cparam* q = &c->p[j];
    HT_FUZZ_CHECK(isfinite(q->lo) && isfinite(q->hi) && q->lo < q->hi, "%s [%g, %g]", q->name,
                  q->lo, q->hi);
    HT_FUZZ_CHECK(q->initial > q->lo && q->initial < q->hi, "%s initial %g", q->name, q->initial);
    HT_FUZZ_CHECK(ht_name_check("p", q->name, err, sizeof err) == HT_OK, "%s", err);
  }
  int off = 0;
  for (int i = 0; i < c->nm; ++i) {
    const meas* m = &c->m[i];
    HT_FUZZ_CHECK(ht_name_check("m", m->name, err, sizeof err) == HT_OK, "%s", err);
    HT_FUZZ_CHECK(m->sigma > HT_CALIB_MIN_SIGMA && isfinite(m->sigma), "sigma %g", m->sigma);
    HT_FUZZ_CHECK(m->off == off && m->n >= 1, "residuals %d..+%d at %d", m->off, m->n, off);
    off += m->n;
    for (int k = 0; k < m->n; ++k)
      HT_FUZZ_CHECK(fabs(m->y[k]) / m->sigma < HT_CALIB_MAX_WEIGHTED, "target %g sigma %g",
                    m->y[k], m->sigma);
    if (m->kind != M_SERIES) continue;
    double dur = 0;
    ht_config_get(c->g[m->group].cfg, "duration_s", &dur);
    for (int k = 0; k < m->n; ++k) {
      HT_FUZZ_CHECK(m->t[k] >= m->t0 && m->t[k] <= m->t1 && m->t[k] <= dur, "t %g outside [%g, %g]",
                    m->t[k], m->t0, m->t1);
      if (k) HT_FUZZ_CHECK(m->t[k] > m->t[k - 1], "t %g after %g", m->t[k], m->t[k - 1]);
    }
  }
  HT_FUZZ_CHECK(off == c->nres, "%d residuals counted, %d held", off, c->nres);
}

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 1 || size > 262144) return 0;
  const uint8_t mode = data[0];
  const char* path;
  if (!(mode & 1)) {
    path = ht_fuzz_scratch("calib", data + 1, size - 1);
  } else {
    const char* csv = ht_fuzz_scratch("calib", data + 1, size - 1);
    char text[1024];
    snprintf(text, sizeof text,
             "parameters:\n  C_engine_JK: {lo: 30000, hi: 300000, log: true}\n"
             "measurements:\n  - {name: Te, set: {duration_s: 100}, series: %s, signal: T_engine_K,"
             " sigma: 0.01, stride: %d%s}\n",
             csv, 1 + ((mode >> 2) & 3), (mode & 2) ? ", window: [0, 50]" : "");
    path = targets_scratch(text);
  }
  char err[2048] = "";
  ht_calib* c = NULL;
  const int rc = ht_calib_load(path, &c, err, sizeof err);
  if (rc != HT_OK) {
    HT_FUZZ_CHECK(c == NULL, "refused but gave a calibration");
    HT_FUZZ_CHECK(ht_fuzz_one_line(err), "message '%s'", err);
    HT_FUZZ_CHECK(strncmp(err, path, strlen(path)) == 0, "message '%s' does not name %s", err, path);
    return 0;
  }
  check_accepted(c);
  ht_calib_free(&c);
  return 0;
}
