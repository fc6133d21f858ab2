/* meta.c -- what a run's outputs say about the run (hydrotherm_files.h,
 * "Run meta"): the inputs with their SHA-256, the version, the date; one field
 * list that every output writes (a CSV's and a bench log's '#' lines, a MAT
 * file's meta struct, the metrics JSON's "meta" object).
 *
 * SHA-256 is FIPS 180-4, written out here (the library links no crypto
 * library); tests/cli_outputs.sh checks it against sha256sum.
 */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "ht_base.h" /* ht_format_error */
#include "hydrotherm/hydrotherm_files.h"

/*------------------------------------------------------------ SHA-256 */

typedef struct sha256 {
  uint32_t h[8];
  uint64_t bytes;
  unsigned char block[64];
  size_t fill;
} sha256;

static const uint32_t k_sha[64] = {
    0x428a2f98, 0x71374491, 0xb5c0fbcf, 0xe9b5dba5, 0x3956c25b, 0x59f111f1, 0x923f82a4, 0xab1c5ed5,
    0xd807aa98, 0x12835b01, 0x243185be, 0x550c7dc3, 0x72be5d74, 0x80deb1fe, 0x9bdc06a7, 0xc19bf174,
    0xe49b69c1, 0xefbe4786, 0x0fc19dc6, 0x240ca1cc, 0x2de92c6f, 0x4a7484aa, 0x5cb0a9dc, 0x76f988da,
    0x983e5152, 0xa831c66d, 0xb00327c8, 0xbf597fc7, 0xc6e00bf3, 0xd5a79147, 0x06ca6351, 0x14292967,
    0x27b70a85, 0x2e1b2138, 0x4d2c6dfc, 0x53380d13, 0x650a7354, 0x766a0abb, 0x81c2c92e, 0x92722c85,
    0xa2bfe8a1, 0xa81a664b, 0xc24b8b70, 0xc76c51a3, 0xd192e819, 0xd6990624, 0xf40e3585, 0x106aa070,
    0x19a4c116, 0x1e376c08, 0x2748774c, 0x34b0bcb5, 0x391c0cb3, 0x4ed8aa4a, 0x5b9cca4f, 0x682e6ff3,
    0x748f82ee, 0x78a5636f, 0x84c87814, 0x8cc70208, 0x90befffa, 0xa4506ceb, 0xbef9a3f7, 0xc67178f2};

#define ROR(x, n) (((x) >> (n)) | ((x) << (32 - (n))))

static void sha_block(sha256* s, const unsigned char* p) {
  uint32_t w[64];
  for (int i = 0; i < 16; ++i)
    w[i] = (uint32_t)p[4 * i] << 24 | (uint32_t)p[4 * i + 1] << 16 | (uint32_t)p[4 * i + 2] << 8 |
           (uint32_t)p[4 * i + 3];
  for (int i = 16; i < 64; ++i) {
    const uint32_t s0 = ROR(w[i - 15], 7) ^ ROR(w[i - 15], 18) ^ (w[i - 15] >> 3);
    const uint32_t s1 = ROR(w[i - 2], 17) ^ ROR(w[i - 2], 19) ^ (w[i - 2] >> 10);
    w[i] = w[i - 16] + s0 + w[i - 7] + s1;
  }
  uint32_t a = s->h[0], b = s->h[1], c = s->h[2], d = s->h[3], e = s->h[4], f = s->h[5],
           g = s->h[6], h = s->h[7];
  for (int i = 0; i < 64; ++i) {
    const uint32_t t1 = h + (ROR(e, 6) ^ ROR(e, 11) ^ ROR(e, 25)) + ((e & f) ^ (~e & g)) + k_sha[i] + w[i];
    const uint32_t t2 = (ROR(a, 2) ^ ROR(a, 13) ^ ROR(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
    h = g, g = f, f = e, e = d + t1, d = c, c = b, b = a, a = t1 + t2;
  }
  s->h[0] += a, s->h[1] += b, s->h[2] += c, s->h[3] += d;
  s->h[4] += e, s->h[5] += f, s->h[6] += g, s->h[7] += h;
}

static void sha_init(sha256* s) {
  static const uint32_t h0[8] = {0x6a09e667, 0xbb67ae85, 0x3c6ef372, 0xa54ff53a,
                                 0x510e527f, 0x9b05688c, 0x1f83d9ab, 0x5be0cd19};
  memcpy(s->h, h0, sizeof h0);
  s->bytes = 0;
  s->fill = 0;
}

static void sha_add(sha256* s, const unsigned char* p, size_t n) {
  s->bytes += n;
  while (n > 0) {
    const size_t k = 64 - s->fill < n ? 64 - s->fill : n;
    memcpy(s->block + s->fill, p, k);
    s->fill += k, p += k, n -= k;
    if (s->fill == 64) sha_block(s, s->block), s->fill = 0;
  }
}

static void sha_hex(sha256* s, char hex[65]) {
  const uint64_t bits = s->bytes * 8;
  const unsigned char one = 0x80, zero = 0;
  sha_add(s, &one, 1);
  while (s->fill != 56) sha_add(s, &zero, 1);
  unsigned char len[8];
  for (int i = 0; i < 8; ++i) len[i] = (unsigned char)(bits >> (56 - 8 * i));
  sha_add(s, len, 8);
  for (int i = 0; i < 8; ++i) snprintf(hex + 8 * i, 9, "%08x", s->h[i]);
}

int ht_sha256_file(const char* path, char hex[65], char* err, size_t errlen) {
  hex[0] = '\0';
  FILE* f = ht_input_open(path, "an input file", 0, err, errlen);
  if (!f) return HT_EFILE;
  sha256 s;
  sha_init(&s);
  unsigned char buf[65536];
  size_t k;
  while ((k = fread(buf, 1, sizeof buf, f)) > 0) sha_add(&s, buf, k);
  const int bad = ferror(f);
  fclose(f);
  if (bad) {
    ht_format_error(err, errlen, "%s: read failed: %s", path, strerror(errno));
    return HT_EFILE;
  }
  sha_hex(&s, hex);
  return HT_OK;
}

/*------------------------------------------------------------ the meta */

/* A file's path and SHA-256 (nothing for NULL or ""). */
static int meta_file(char* path, size_t n, char hex[65], const char* p, char* err, size_t errlen) {
  if (!p || !*p) return HT_OK;
  ht_printable(path, n, p);
  return ht_sha256_file(p, hex, err, errlen) == HT_OK ? HT_OK : HT_EFILE;
}

/* The nsets arguments, space-separated, into out (n bytes); opt names them. */
static int meta_sets(char* out, size_t n, const char* const* sets, int nsets, const char* opt,
                     char* err, size_t errlen) {
  size_t len = 0;
  out[0] = '\0';
  for (int i = 0; i < nsets; ++i) {
    char one[2048];
    ht_printable(one, sizeof one, sets[i] ? sets[i] : "");
    for (char* p = one; *p; ++p)
      if (*p == ' ') *p = '?'; /* the list is space-separated */
    const size_t k = strlen(one);
    if (len + k + 2 > n) {
      ht_format_error(err, errlen, "%s: %d settings of %zu characters in all: at most %zu fit "
                      "the header of the outputs", opt, nsets, len + k, n - 1);
      return HT_EINVAL;
    }
    if (len) out[len++] = ' ';
    memcpy(out + len, one, k + 1);
    len += k;
  }
  return HT_OK;
}

int ht_run_meta_inputs(ht_run_meta* m, const char* kind, const char* scenario_path,
                       const char* overlay_path, const char* const* sets, int nsets, char* err,
                       size_t errlen) {
  memset(m, 0, sizeof *m);
  ht_printable(m->kind, sizeof m->kind, kind ? kind : "results");
  ht_printable(m->version, sizeof m->version, ht_version());
  ht_printable(m->revision, sizeof m->revision, ht_revision());
  m->rtol = m->atol_scale = m->period_s = m->duration_s = -1.0;
  const time_t now = time(NULL);
  struct tm tm;
  if (gmtime_r(&now, &tm)) strftime(m->date, sizeof m->date, "%Y-%m-%dT%H:%M:%SZ", &tm);
  int rc = meta_file(m->scenario_path, sizeof m->scenario_path, m->scenario_sha256,
                     scenario_path, err, errlen);
  if (rc == HT_OK)
    rc = meta_file(m->overlay_path, sizeof m->overlay_path, m->overlay_sha256, overlay_path, err,
                   errlen);
  if (rc == HT_OK) rc = meta_sets(m->sets, sizeof m->sets, sets, nsets, "--set", err, errlen);
  if (rc != HT_OK) return rc;
  m->nsets = nsets;
  return HT_OK;
}

int ht_run_meta_design(ht_run_meta* m, const char* params_path, const char* const* sets,
                       int nsets, char* err, size_t errlen) {
  m->design_params_path[0] = m->design_params_sha256[0] = '\0';
  m->design_nsets = 0;
  int rc = meta_file(m->design_params_path, sizeof m->design_params_path,
                     m->design_params_sha256, params_path, err, errlen);
  if (rc == HT_OK)
    rc = meta_sets(m->design_sets, sizeof m->design_sets, sets, nsets, "--design-set", err,
                   errlen);
  if (rc != HT_OK) return rc;
  m->design_nsets = nsets;
  return HT_OK;
}

int ht_run_meta_fields(const ht_run_meta* m, ht_meta_field* f) {
  int n = 0;
#define TEXT(k, v) f[n++] = (ht_meta_field){.name = k, .text = v}
#define NUM(k, v) f[n++] = (ht_meta_field){.name = k, .num = v}
  TEXT("version", m->version);
  TEXT("revision", m->revision);
  TEXT("scenario", m->scenario);
  TEXT("scenario_path", m->scenario_path);
  TEXT("scenario_sha256", m->scenario_sha256);
  TEXT("overlay_path", m->overlay_path);
  TEXT("overlay_sha256", m->overlay_sha256);
  TEXT("sets", m->sets);
  NUM("nsets", (double)m->nsets);
  TEXT("design_params_path", m->design_params_path);
  TEXT("design_params_sha256", m->design_params_sha256);
  TEXT("design_sets", m->design_sets);
  NUM("design_nsets", (double)m->design_nsets);
  TEXT("integrator", m->integrator);
  NUM("rtol", m->rtol);
  NUM("atol_scale", m->atol_scale);
  TEXT("controller", m->controller);
  NUM("period_s", m->period_s);
  NUM("duration_s", m->duration_s);
  TEXT("date", m->date);
#undef TEXT
#undef NUM
  return n;
}

int ht_run_meta_format(const ht_run_meta* m, char* buf, size_t n) {
  ht_meta_field f[HT_RUN_META_NFIELDS];
  const int nf = ht_run_meta_fields(m, f);
  size_t len = 0;
#define PUT(...)                                                                    \
  do {                                                                              \
    const int k_ = snprintf(buf + (len < n ? len : n), len < n ? n - len : 0, __VA_ARGS__); \
    if (k_ > 0) len += (size_t)k_;                                                  \
  } while (0)
  PUT("# hydrotherm %s %s\n", m->version, m->kind);
  for (int i = 0; i < nf; ++i) {
    if (f[i].text) {
      PUT("# %s:%s%s\n", f[i].name, f[i].text[0] ? " " : "", f[i].text);
    } else {
      char num[40];
      ht_format_shortest(num, sizeof num, f[i].num);
      PUT("# %s: %s\n", f[i].name, num);
    }
  }
#undef PUT
  return (int)len;
}

int ht_run_meta_write(FILE* out, const ht_run_meta* m) {
  char buf[sizeof(ht_run_meta) + 1024]; /* every text and the names, numbers */
  const int k = ht_run_meta_format(m, buf, sizeof buf);
  if (k < 0 || (size_t)k >= sizeof buf) return HT_EINVAL;
  return fputs(buf, out) < 0 ? HT_EFILE : HT_OK;
}
