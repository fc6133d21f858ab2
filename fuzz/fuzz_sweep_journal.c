/* fuzz_sweep_journal.c -- the row check of a sweep's journal
 * (ht_sweep_check_row, plugin/studies/sweep_row.c), as ht_sweep_resume and
 * `hydrotherm sweep --resume` read it.
 *
 * The sweep: 12 points of two keys (a 4 x 3 grid), metrics ess_K (a number)
 * and steps (a count).  The input is split at newlines into rows.
 * Properties: a refused row says why in one line naming its field; an
 * accepted row names a point of the grid, carries that point's values as the
 * sweep writes them and a known status, and is the row the sweep itself
 * writes for what it holds (it reads back to the same text). */
#include "fuzz_util.h"

#include "hydrotherm/hydrotherm_studies.h"

#include <math.h>

#define NK 2
#define NM 2
#define NP 12

static double g_val[NP * NK];

static const double* values(const void* user, long p) {
  (void)user;
  return g_val + p * NK;
}

/* The message field as the sweep writes it (csv_field in plugin/studies/sweep.c). */
static size_t write_field(char* out, size_t n, const char* s, size_t len) {
  size_t j = 0;
  int q = 0;
  for (size_t i = 0; i < len; ++i)
    if (s[i] == ',' || s[i] == '"') q = 1;
  if (q && j + 1 < n) out[j++] = '"';
  for (size_t i = 0; i < len && j + 3 < n; ++i) {
    if (s[i] == '"') out[j++] = '"';
    out[j++] = s[i];
  }
  if (q && j + 1 < n) out[j++] = '"';
  out[j] = '\0';
  return j;
}

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 8192) return 0;
  for (int p = 0; p < NP; ++p) {
    g_val[p * NK + 0] = 8000.0 + 1000.0 * (p / 3);
    g_val[p * NK + 1] = 0.5 + 0.15 * (p % 3); /* 0.5, 0.65, 0.8 */
  }
  static const int count[NM] = {0, 1};
  static const char* const names[] = {"point", "Q_in_W", "K_P", "ess_K", "steps", "status", "message"};
  const ht_sweep_rowspec spec = {NP, NK, NM, count, names, values, NULL};
  const char* s = (const char*)data;
  const char* end = s + size;
  while (s < end) {
    const char* nl = memchr(s, '\n', (size_t)(end - s));
    const size_t len = nl ? (size_t)(nl - s) : (size_t)(end - s);
    long p = -1;
    int st = -1;
    char err[512] = "";
    const int rc = ht_sweep_check_row(&spec, s, len, &p, &st, err, sizeof err);
    if (rc != HT_OK) {
      HT_FUZZ_CHECK(ht_fuzz_one_line(err), "refused without a one-line message: '%s'", err);
      HT_FUZZ_CHECK(strstr(err, "field ") == err, "message names no field: '%s'", err);
    } else {
      HT_FUZZ_CHECK(p >= 0 && p < NP, "accepted point %ld", p);
      HT_FUZZ_CHECK(st == HT_SWEEP_OK || st == HT_SWEEP_FAILED || st == HT_SWEEP_BAD_VALUE, "status %d", st);
      HT_FUZZ_CHECK(memchr(s, '\r', len) == NULL, "accepted a carriage return");
      /* the values are the point's, as written */
      char want[256], v0[64], v1[64];
      ht_sweep_fmt_double(v0, sizeof v0, g_val[p * NK]);
      ht_sweep_fmt_double(v1, sizeof v1, g_val[p * NK + 1]);
      const int w = snprintf(want, sizeof want, "%ld,%s,%s,", p, v0, v1);
      HT_FUZZ_CHECK(len >= (size_t)w && memcmp(s, want, (size_t)w) == 0, "point %ld's values", p);
      /* the message unquoted and written again gives the same field */
      const char* c = s;
      for (int f = 0; f < 1 + NK + NM + 1; ++f) c = memchr(c, ',', (size_t)(s + len - c)) + 1;
      const size_t mlen = (size_t)(s + len - c);
      char msg[8192], back[16384];
      size_t m = 0;
      if (mlen > 0 && c[0] == '"') {
        for (size_t i = 1; i + 1 < mlen; ++i) {
          msg[m++] = c[i];
          if (c[i] == '"') ++i; /* "" */
        }
      } else {
        memcpy(msg, c, mlen);
        m = mlen;
      }
      const size_t b = write_field(back, sizeof back, msg, m);
      /* a quoted field without comma or quote is also accepted; compare the
       * unquoted text then */
      const int plain_quoted = mlen >= 2 && c[0] == '"' && b == m;
      HT_FUZZ_CHECK(plain_quoted || (b == mlen && memcmp(back, c, mlen) == 0),
                    "message field does not read back: '%.*s'", (int)mlen, c);
      if (st == HT_SWEEP_OK) HT_FUZZ_CHECK(mlen == 0, "ok with a message");
    }
    s += len + (nl ? 1 : 0);
  }
  return 0;
}
