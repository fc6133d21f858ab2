/* sweep_row.c -- the text of a sweep's rows (hydrotherm_studies.h, "sweep:
 * rows"): the number format and the check of a row read back from a journal
 * or a finished CSV.  Plain C calling only the base layer's number format
 * (plugin/base/json.c), so that fuzz/ builds the two alone (fuzz_sweep_journal.c). */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_files.h" /* ht_format_shortest */
#include "hydrotherm/hydrotherm_studies.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

void ht_sweep_fmt_double(char* buf, size_t n, double v) { (void)ht_format_shortest(buf, n, v); }

/* The field [f, f + n) for a message: at most 40 bytes, bytes outside
 * 0x20..0x7e as '?'. */
static void shown(char* out, size_t cap, const char* f, size_t n) {
  size_t j = 0;
  for (size_t i = 0; i < n && i < 40 && j + 1 < cap; ++i)
    out[j++] = (f[i] >= 0x20 && f[i] <= 0x7e) ? f[i] : '?';
  if (n > 40 && j + 4 < cap) out[j++] = '.', out[j++] = '.', out[j++] = '.';
  out[j] = '\0';
}

static int bad(const ht_sweep_rowspec* s, int field, const char* f, size_t n, const char* expected,
               char* err, size_t errlen) {
  char v[64];
  shown(v, sizeof v, f, n);
  const int ncol = 1 + s->nk + s->nm + 2;
  if (err && errlen > 0)
    snprintf(err, errlen, "field %d (%s): expected %s, got '%s'", field + 1,
           field < ncol && s->names ? s->names[field] : "?", expected, v);
  return HT_EPARSE;
}

/* 1 when [f, f + n) is the canonical text of a number (swj_fmt_double). */
static int canonical_number(const char* f, size_t n) {
  char buf[64], txt[64];
  if (n == 0 || n >= sizeof txt || memchr(f, '\0', n)) return 0;
  memcpy(txt, f, n);
  txt[n] = '\0';
  char* end = NULL;
  const double v = strtod(txt, &end);
  if (*end) return 0;
  ht_sweep_fmt_double(buf, sizeof buf, v);
  return strcmp(buf, txt) == 0;
}

/* 1 when [f, f + n) is a count as %ld, or "nan". */
static int canonical_count(const char* f, size_t n) {
  char buf[32], txt[32];
  if (n == 3 && !memcmp(f, "nan", 3)) return 1;
  if (n == 0 || n >= sizeof txt || memchr(f, '\0', n)) return 0;
  memcpy(txt, f, n);
  txt[n] = '\0';
  char* end = NULL;
  errno = 0;
  const long v = strtol(txt, &end, 10);
  if (*end || errno == ERANGE) return 0;
  snprintf(buf, sizeof buf, "%ld", v);
  return strcmp(buf, txt) == 0;
}

int ht_sweep_check_row(const ht_sweep_rowspec* s, const char* line, size_t len, long* point, int* status,
                  char* err, size_t errlen) {
  const int nfix = 1 + s->nk + s->nm + 1; /* fields before the message */
  const char* p = line;
  const char* end = line + len;
  long pt = -1;
  for (int i = 0; i < nfix; ++i) {
    const char* c = memchr(p, ',', (size_t)(end - p));
    if (!c) {
      char what[96];
      snprintf(what, sizeof what, "%d fields (%d found)", nfix + 1, i + 1);
      return bad(s, i, p, (size_t)(end - p), what, err, errlen);
    }
    const size_t n = (size_t)(c - p);
    if (i == 0) {
      char txt[32], buf[32];
      char* e = NULL;
      if (n == 0 || n >= sizeof txt || memchr(p, '\0', n))
        return bad(s, i, p, n, "a point index", err, errlen);
      memcpy(txt, p, n);
      txt[n] = '\0';
      errno = 0;
      pt = strtol(txt, &e, 10);
      snprintf(buf, sizeof buf, "%ld", pt);
      if (*e || errno == ERANGE || strcmp(buf, txt) || pt < 0 || pt >= s->npoints) {
        char what[64];
        snprintf(what, sizeof what, "a point index 0..%ld", s->npoints - 1);
        return bad(s, i, p, n, what, err, errlen);
      }
    } else if (i <= s->nk) {
      char want[64];
      const double* v = s->values(s->user, pt);
      ht_sweep_fmt_double(want, sizeof want, v[i - 1]);
      if (strlen(want) != n || memcmp(want, p, n) != 0) {
        char what[192];
        snprintf(what, sizeof what,
                 "%s, point %ld's value (a row with other values than this sweep's is another "
                 "sweep's: other --vary, --dist, --seed?)", want, pt);
        return bad(s, i, p, n, what, err, errlen);
      }
    } else if (i <= s->nk + s->nm) {
      const int j = i - 1 - s->nk;
      if (s->metric_count[j] ? !canonical_count(p, n) : !canonical_number(p, n))
        return bad(s, i, p, n,
                   s->metric_count[j] ? "a count (an integer) or nan"
                                      : "a number as the sweep writes it (finite, nan, inf, -inf)",
                   err, errlen);
    } else {
      if (n == 2 && !memcmp(p, "ok", 2)) *status = HT_SWEEP_OK;
      else if (n == 6 && !memcmp(p, "failed", 6)) *status = HT_SWEEP_FAILED;
      else if (n == 9 && !memcmp(p, "bad_value", 9)) *status = HT_SWEEP_BAD_VALUE;
      else return bad(s, i, p, n, "ok, failed or bad_value", err, errlen);
    }
    p = c + 1;
  }
  /* the message: the rest of the line */
  const size_t n = (size_t)(end - p);
  if (n > 0 && p[0] == '"') {
    size_t i = 1;
    for (;;) {
      if (i >= n) return bad(s, nfix, p, n, "a closing quote", err, errlen);
      if (p[i] == '"') {
        if (i + 1 < n && p[i + 1] == '"') {
          i += 2;
          continue;
        }
        if (i + 1 != n) return bad(s, nfix, p, n, "nothing after the closing quote", err, errlen);
        break;
      }
      if (p[i] == '\n' || p[i] == '\r' || p[i] == '\0')
        return bad(s, nfix, p, n, "no line break or NUL", err, errlen);
      ++i;
    }
  } else {
    for (size_t i = 0; i < n; ++i)
      if (p[i] == '"' || p[i] == ',' || p[i] == '\n' || p[i] == '\r' || p[i] == '\0')
        return bad(s, nfix, p, n, "a message without comma or quote, or a quoted one", err, errlen);
  }
  if (*status == HT_SWEEP_OK && n != 0)
    return bad(s, nfix, p, n, "no message after status ok", err, errlen);
  *point = pt;
  return HT_OK;
}
