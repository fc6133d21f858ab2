/* results.c -- results files: CSV written as it goes, MAT v5 (libmatio)
 * buffered and written at close; both under a temporary name renamed into
 * place at close (hydrotherm_results.h).
 *
 * Invariants: a writer owns copies of its column names and units; the target
 * file is touched only by the final rename, so an aborted or failed writer
 * leaves whatever was there before (or nothing).
 */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ht_base.h" /* ht_format_error */
#include "hydrotherm/hydrotherm.h"

#ifdef HT_HAVE_MATIO
#include <matio.h>
#endif

struct ht_results {
  ht_results_format fmt;
  int ncol;
  char** names;       /* ncol column names (owned)                          */
  char** units;       /* ncol unit strings (owned)                          */
  char* scenario;     /* meta.scenario (owned, may be NULL)                 */
  char path[4096];    /* final name                                         */
  char tmp[4096 + 16];/* temporary name                                     */
  FILE* f;            /* CSV: open on tmp                                   */
  double** cols;      /* MAT: ncol column buffers                           */
  long cap;           /* MAT: rows allocated per column                     */
  long rows;          /* rows written                                       */
  char errmsg[512];
};


static char* dup_str(const char* s) {
  const size_t n = strlen(s) + 1;
  char* d = malloc(n);
  if (d) memcpy(d, s, n);
  return d;
}

ht_results_format ht_results_format_of(const char* path) {
  const size_t n = path ? strlen(path) : 0;
  return (n >= 4 && strcasecmp(path + n - 4, ".mat") == 0) ? HT_RESULTS_MAT : HT_RESULTS_CSV;
}

int ht_results_have_mat(void) {
#ifdef HT_HAVE_MATIO
  return 1;
#else
  return 0;
#endif
}

/* MATLAB variable and field names: a letter, then letters, digits, '_';
 * at most 63 characters. */
static int valid_mat_name(const char* s) {
  if (!s || !isalpha((unsigned char)s[0]) || strlen(s) > 63) return 0;
  for (; *s; ++s)
    if (!isalnum((unsigned char)*s) && *s != '_') return 0;
  return 1;
}

/* Writes v with 10 significant digits, as "%.10g" would but several times
 * faster (a results file has millions of values); the last digit may differ
 * from printf's by one where two roundings meet.  Returns the length. */
static int format_double(char* buf, size_t n, double v) {
  static const double k_pow10[] = {1e0, 1e1, 1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                   1e8, 1e9, 1e10, 1e11, 1e12, 1e13, 1e14, 1e15};
  const double a = fabs(v);
  if (v == 0.0) return snprintf(buf, n, "0");
  if (!isfinite(v) || a < 1e-4 || a >= 1e10) return snprintf(buf, n, "%.10g", v);
  int e = (int)floor(log10(a));
  const int k = 9 - e; /* scale to a 10-digit integer */
  long long m = llround(k >= 0 ? a * k_pow10[k] : a / k_pow10[-k]);
  if (m >= 10000000000LL) { /* rounded up to 11 digits */
    m /= 10;
    ++e;
  } else if (m < 1000000000LL) { /* log10 rounded up */
    m = llround(k + 1 >= 0 ? a * k_pow10[k + 1] : a / k_pow10[-(k + 1)]);
    --e;
  }
  char d[11];
  for (int i = 9; i >= 0; --i) {
    d[i] = (char)('0' + m % 10);
    m /= 10;
  }
  int nd = 10;
  while (nd > 1 && d[nd - 1] == '0') --nd; /* significant digits left */
  char* p = buf;
  if (v < 0) *p++ = '-';
  if (e >= 0) {
    for (int i = 0; i <= e; ++i) *p++ = i < nd ? d[i] : '0';
    if (nd > e + 1) {
      *p++ = '.';
      for (int i = e + 1; i < nd; ++i) *p++ = d[i];
    }
  } else {
    *p++ = '0';
    *p++ = '.';
    for (int i = 0; i < -e - 1; ++i) *p++ = '0';
    for (int i = 0; i < nd; ++i) *p++ = d[i];
  }
  *p = '\0';
  return (int)(p - buf);
}

static void free_writer(ht_results* r) {
  if (!r) return;
  for (int i = 0; i < r->ncol; ++i) {
    if (r->names) free(r->names[i]);
    if (r->units) free(r->units[i]);
    if (r->cols) free(r->cols[i]);
  }
  free(r->names);
  free(r->units);
  free(r->cols);
  free(r->scenario);
  free(r);
}

ht_results* ht_results_open(const char* path, const ht_results_spec* spec, char* err,
                            size_t errlen) {
  if (!path || !*path || !spec || spec->ncol <= 0 || !spec->names) {
    ht_format_error(err, errlen, "results file: expected a path and at least one column");
    return NULL;
  }
  ht_results* r = calloc(1, sizeof *r);
  if (!r) {
    ht_format_error(err, errlen, "out of memory");
    return NULL;
  }
  r->fmt = ht_results_format_of(path);
  if (strlen(path) >= sizeof r->path) {
    ht_format_error(err, errlen, "results file '%s': path too long", path);
    free(r);
    return NULL;
  }
  if (r->fmt == HT_RESULTS_MAT && !ht_results_have_mat()) {
    ht_format_error(err, errlen, "results file '%s': this build has no MAT support (libmatio)", path);
    free(r);
    return NULL;
  }
  r->ncol = spec->ncol;
  r->names = calloc((size_t)r->ncol, sizeof(char*));
  r->units = calloc((size_t)r->ncol, sizeof(char*));
  if (r->fmt == HT_RESULTS_MAT) r->cols = calloc((size_t)r->ncol, sizeof(double*));
  int ok = r->names && r->units && (r->fmt != HT_RESULTS_MAT || r->cols);
  for (int i = 0; ok && i < r->ncol; ++i) {
    const char* u = spec->units && spec->units[i] ? spec->units[i] : "-";
    r->names[i] = dup_str(spec->names[i] ? spec->names[i] : "");
    r->units[i] = dup_str(u);
    ok = r->names[i] && r->units[i];
  }
  if (ok && spec->scenario) ok = (r->scenario = dup_str(spec->scenario)) != NULL;
  if (!ok) {
    ht_format_error(err, errlen, "out of memory");
    free_writer(r);
    return NULL;
  }
  if (r->fmt == HT_RESULTS_MAT) {
    for (int i = 0; i < r->ncol; ++i) {
      if (!valid_mat_name(r->names[i])) {
        ht_format_error(err, errlen,
                "results file '%s': column '%s' is not a valid MAT variable name (a letter, "
                "then letters, digits or '_', at most 63)",
                path, r->names[i]);
        free_writer(r);
        return NULL;
      }
      for (int j = 0; j < i; ++j)
        if (strcmp(r->names[i], r->names[j]) == 0) {
          ht_format_error(err, errlen, "results file '%s': column '%s' appears twice", path,
                  r->names[i]);
          free_writer(r);
          return NULL;
        }
    }
  }
  snprintf(r->path, sizeof r->path, "%s", path);
  snprintf(r->tmp, sizeof r->tmp, "%s.tmp.XXXXXX", path);
  const int fd = mkstemp(r->tmp);
  if (fd < 0) {
    ht_format_error(err, errlen, "cannot create '%s': %s", path, strerror(errno));
    free_writer(r);
    return NULL;
  }
  /* mkstemp makes the file 0600; give it the mode fopen would have */
  const mode_t mask = umask(0);
  umask(mask);
  (void)fchmod(fd, 0666 & ~mask);
  if (r->fmt == HT_RESULTS_CSV) {
    r->f = fdopen(fd, "w");
    if (!r->f) {
      ht_format_error(err, errlen, "cannot create '%s': %s", path, strerror(errno));
      close(fd);
      unlink(r->tmp);
      free_writer(r);
      return NULL;
    }
    setvbuf(r->f, NULL, _IOFBF, 1 << 16);
    for (int i = 0; i < r->ncol; ++i) fprintf(r->f, "%s%s", i ? "," : "", r->names[i]);
    fputc('\n', r->f);
  } else {
    close(fd); /* matio writes the file at close, under the temporary name */
  }
  return r;
}

int ht_results_write_row(ht_results* r, const double* row) {
  if (!r || !row) return HT_EINVAL;
  if (r->fmt == HT_RESULTS_CSV) {
    char buf[32];
    for (int k = 0; k < r->ncol; ++k) {
      const int n = format_double(buf, sizeof buf, row[k]);
      if (k) fputc(',', r->f);
      fwrite(buf, 1, (size_t)n, r->f);
    }
    fputc('\n', r->f);
    if (ferror(r->f)) {
      ht_format_error(r->errmsg, sizeof r->errmsg, "writing '%s' failed: %s", r->path, strerror(errno));
      return HT_EFILE;
    }
  } else {
    if (r->rows == r->cap) {
      const long cap = r->cap ? 2 * r->cap : 4096;
      for (int k = 0; k < r->ncol; ++k) {
        double* p = realloc(r->cols[k], sizeof(double) * (size_t)cap);
        if (!p) {
          ht_format_error(r->errmsg, sizeof r->errmsg, "'%s': out of memory after %ld rows", r->path,
                   r->rows);
          return HT_ENOMEM;
        }
        r->cols[k] = p;
      }
      r->cap = cap;
    }
    for (int k = 0; k < r->ncol; ++k) r->cols[k][r->rows] = row[k];
  }
  r->rows++;
  return HT_OK;
}

long ht_results_rows(const ht_results* r) { return r ? r->rows : 0; }

const char* ht_results_errmsg(const ht_results* r) { return r ? r->errmsg : ""; }

#ifdef HT_HAVE_MATIO
/* A 1 x n char array, stored as MATLAB does (UTF-16 code units; these
 * strings are ASCII).  8-bit char data inside compressed structs does not read
 * back with libmatio 1.5.23. */
static matvar_t* mat_string(const char* name, const char* s) {
  const size_t n = strlen(s);
  unsigned short* w = malloc(sizeof(unsigned short) * (n ? n : 1));
  if (!w) return NULL;
  for (size_t i = 0; i < n; ++i) w[i] = (unsigned char)s[i];
  size_t dims[2] = {1, n};
  /* opt 0: matio copies the data */
  matvar_t* v = Mat_VarCreate(name, MAT_C_CHAR, MAT_T_UINT16, 2, dims, w, 0);
  free(w);
  return v;
}

/* A struct whose fields are names[i] holding strings values[i]. */
static matvar_t* mat_string_struct(const char* name, int n, char* const* names,
                                   const char* const* values) {
  size_t dims[2] = {1, 1};
  matvar_t* st = Mat_VarCreateStruct(name, 2, dims, (const char**)names, (unsigned)n);
  if (!st) return NULL;
  for (int i = 0; i < n; ++i) {
    matvar_t* v = mat_string(names[i], values[i]);
    if (!v) {
      Mat_VarFree(st);
      return NULL;
    }
    Mat_VarSetStructFieldByIndex(st, (size_t)i, 0, v); /* the struct owns v */
  }
  return st;
}

static int write_mat(ht_results* r) {
  mat_t* mat = Mat_CreateVer(r->tmp, NULL, MAT_FT_MAT5);
  if (!mat) {
    ht_format_error(r->errmsg, sizeof r->errmsg, "cannot create MAT file '%s'", r->tmp);
    return HT_EFILE;
  }
  int bad = 0;
  static const double k_empty = 0.0;
  for (int k = 0; k < r->ncol && !bad; ++k) {
    size_t dims[2] = {(size_t)r->rows, 1};
    matvar_t* v = Mat_VarCreate(r->names[k], MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                r->rows ? (void*)r->cols[k] : (void*)&k_empty,
                                MAT_F_DONT_COPY_DATA);
    bad = !v || Mat_VarWrite(mat, v, MAT_COMPRESSION_ZLIB) != 0;
    if (v) Mat_VarFree(v);
  }
  if (!bad) {
    matvar_t* u = mat_string_struct("units", r->ncol, r->names, (const char* const*)r->units);
    bad = !u || Mat_VarWrite(mat, u, MAT_COMPRESSION_ZLIB) != 0;
    if (u) Mat_VarFree(u);
  }
  if (!bad) {
    char rows[32];
    snprintf(rows, sizeof rows, "%ld", r->rows);
    char* fields[] = {"scenario", "version", "rows", "format"};
    const char* values[] = {r->scenario ? r->scenario : "", ht_version(), rows,
                            "one double column vector per column; units in struct units"};
    matvar_t* m = mat_string_struct("meta", 4, fields, values);
    bad = !m || Mat_VarWrite(mat, m, MAT_COMPRESSION_ZLIB) != 0;
    if (m) Mat_VarFree(m);
  }
  if (Mat_Close(mat) != 0) bad = 1;
  if (bad) {
    ht_format_error(r->errmsg, sizeof r->errmsg, "writing MAT file '%s' failed", r->path);
    return HT_EFILE;
  }
  return HT_OK;
}
#endif

int ht_results_close(ht_results** rp, char* err, size_t errlen) {
  if (!rp || !*rp) return HT_EINVAL;
  ht_results* r = *rp;
  int rc = HT_OK;
  if (r->fmt == HT_RESULTS_CSV) {
    const int bad = ferror(r->f);
    const int closed = fclose(r->f);
    r->f = NULL;
    if (bad || closed != 0) {
      ht_format_error(r->errmsg, sizeof r->errmsg, "writing '%s' failed: %s", r->path, strerror(errno));
      rc = HT_EFILE;
    }
  } else {
#ifdef HT_HAVE_MATIO
    rc = write_mat(r);
#else
    rc = HT_EFILE;
#endif
  }
  if (rc == HT_OK && rename(r->tmp, r->path) != 0) {
    ht_format_error(r->errmsg, sizeof r->errmsg, "cannot rename '%s' to '%s': %s", r->tmp, r->path,
             strerror(errno));
    rc = HT_EFILE;
  }
  if (rc != HT_OK) {
    ht_format_error(err, errlen, "%s", r->errmsg);
    unlink(r->tmp);
  }
  free_writer(r);
  *rp = NULL;
  return rc;
}

void ht_results_abort(ht_results** rp) {
  if (!rp || !*rp) return;
  ht_results* r = *rp;
  if (r->f) fclose(r->f);
  unlink(r->tmp);
  free_writer(r);
  *rp = NULL;
}
