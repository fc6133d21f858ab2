/* results.c -- results files: CSV written as it goes (own number formatting,
 * a 1 MiB buffer, write(2) checked), MAT v5 (libmatio) buffered, written at
 * close and read back; both under a temporary name renamed into place at
 * close, or a CSV straight through to a FIFO or character device
 * (hydrotherm_results.h).
 *
 * Invariants: a writer owns copies of its column names and units; the buffer
 * holds complete rows only; a regular target is touched only by the final
 * rename, so an aborted or refused writer leaves whatever was there before (or
 * nothing), and a CSV whose write failed holds complete rows only.
 */
#define _GNU_SOURCE /* O_CLOEXEC, realpath */
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <fcntl.h>
#include <limits.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include "ht_base.h" /* ht_format_error */
#include "hydrotherm/hydrotherm_results.h"

#ifdef HT_HAVE_MATIO
#include <matio.h>
#endif

struct ht_results {
  ht_results_format fmt;
  int ncol;
  char** names;       /* ncol column names (owned)                          */
  char** units;       /* ncol unit strings (owned)                          */
  char* scenario;     /* meta.scenario (owned, may be NULL)                 */
  int compress;       /* MAT: zlib (ht_results_set_compress)                */
  int stream;         /* CSV written straight to a FIFO or character device */
  char path[4096];    /* final name (a symlink resolved to its target)      */
  char tmp[4096 + 64];/* temporary name (unused when streaming)             */
  int fd;             /* CSV: open on tmp or the stream; -1 when closed     */
  char* buf;          /* CSV: complete rows not yet written                 */
  size_t len, cap;    /* CSV: bytes in buf, its size                        */
  long buf_rows;      /* CSV: data rows in buf (the header is not one)      */
  size_t rowmax;      /* CSV: the longest a row can be                      */
  off_t on_disk;      /* CSV: bytes written                                 */
  long rows_on_disk;  /* CSV: complete rows written                         */
  int failed;         /* CSV: a write failed; later rows are refused        */
  double* last;       /* CSV: last value of each column ...                 */
  char (*last_txt)[32]; /* ... and its text                                 */
  unsigned char* last_len;
  double** cols;      /* MAT: ncol columns of cap_rows, cols[k] = store + k*cap_rows */
  double* store;      /* MAT: one mapping holding every column              */
  size_t store_bytes; /* its size                                           */
  long cap_rows;      /* MAT: rows allocated per column                     */
  long rows;          /* rows written                                       */
  int has_meta;       /* meta is the run's                                  */
  size_t header_len;  /* CSV: bytes of the '#' lines and the column names   */
  long header_lines;  /* CSV: their lines                                   */
  ht_run_meta meta;   /* the spec's meta (copied)                           */
  /* MAT written as it goes (uncompressed): the columns laid out in the file
   * for file_rows rows, chunk_rows rows per column buffered in chunk */
  int mat_mode;       /* 0 not decided, 1 in memory (compressed), 2 streamed */
  int mfd;            /* streamed: the temporary file                       */
  long hint_rows;     /* ht_results_reserve                                 */
  long file_rows;     /* rows the file is laid out for                      */
  long flushed;       /* rows in the file                                   */
  double* chunk;      /* ncol x MAT_CHUNK rows, column by column            */
  int chunk_fill;     /* rows in chunk                                      */
  char errmsg[640];
};

/* Rows per column written with one pwrite (32 KiB). */
#define MAT_CHUNK 4096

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

#ifndef HT_HAVE_MATIO
int ht_results_have_mat(void) { return 0; }
#endif
/* with libmatio: plugin/dl/matio.c, nonzero when it loads */

/* MATLAB variable and field names: a letter, then letters, digits, '_';
 * at most 63 characters. */
static int valid_mat_name(const char* s) {
  if (!s || !isalpha((unsigned char)s[0]) || strlen(s) > 63) return 0;
  for (; *s; ++s)
    if (!isalnum((unsigned char)*s) && *s != '_') return 0;
  return 1;
}

/* Powers of ten that are exact doubles. */
static const double k_pow10[] = {1e0,  1e1,  1e2,  1e3,  1e4,  1e5,  1e6,  1e7,
                                 1e8,  1e9,  1e10, 1e11, 1e12, 1e13, 1e14, 1e15,
                                 1e16, 1e17, 1e18, 1e19, 1e20, 1e21, 1e22};

/* 10^-13 ... 10^10 (nearest doubles below 1), to pick the exponent */
static const double k_pow10_signed[] = {1e-13, 1e-12, 1e-11, 1e-10, 1e-9, 1e-8, 1e-7, 1e-6,
                                        1e-5,  1e-4,  1e-3,  1e-2,  1e-1, 1e0,  1e1,  1e2,
                                        1e3,   1e4,   1e5,   1e6,   1e7,  1e8,  1e9,  1e10};

static const char k_digits2[] =
    "00010203040506070809101112131415161718192021222324252627282930313233343536373839"
    "40414243444546474849505152535455565758596061626364656667686970717273747576777879"
    "8081828384858687888990919293949596979899";

/* a * 10^k (0 <= k <= 22, 10^k exact) rounded to the nearest integer, ties
 * to even, exactly: the product is rounded once to x, and where x lies within
 * 1e-6 of a half the exact residual a*10^k - x (fma) decides. */
static long long scaled_round(double a, int k) {
  const double p = k_pow10[k];
  const double x = a * p;
  long long m = (long long)x; /* floor: x > 0 */
  const double frac = x - (double)m; /* exact: x < 2^35 */
  if (fabs(frac - 0.5) > 1e-6) return frac > 0.5 ? m + 1 : m;
  const double res = fma(a, p, -x); /* a*p = x + res exactly */
  const double d = 0.5 - frac;      /* exact */
  if (res > d || (res == d && (m & 1))) ++m;
  return m;
}

int ht_results_format_double(char* buf, double v) {
  const double a = fabs(v);
  if (v == 0.0) {
    if (signbit(v)) {
      memcpy(buf, "-0", 3);
      return 2;
    }
    memcpy(buf, "0", 2);
    return 1;
  }
  if (!(a >= 1e-12 && a < 1e10)) return snprintf(buf, 32, "%.10g", v); /* nan, inf too */
  /* decimal exponent e = floor(log10(a)): floor(be * log10(2)) from the
   * binary exponent, or one more; then the rounded 10-digit mantissa m must
   * lie in [1e9, 1e10) (it leaves only where a rounds up to a power of ten) */
  uint64_t bits;
  memcpy(&bits, &a, sizeof bits);
  const int be = (int)((bits >> 52) & 0x7ff) - 1023; /* a = 1.f * 2^be (normal) */
  int e = (be * 78913) >> 18;                        /* floor(be * log10(2)) */
  if (a >= k_pow10_signed[e + 1 + 13]) ++e;
  long long m = 0;
  for (int it = 0;; ++it) {
    if (9 - e < 0 || 9 - e > 22 || it == 3) return snprintf(buf, 32, "%.10g", v);
    m = scaled_round(a, 9 - e);
    if (m >= 10000000000LL)
      ++e;
    else if (m < 1000000000LL)
      --e;
    else
      break;
  }
  char d[32]; /* the 10 digits, then room for the fixed-size copies below */
  int nd = 10; /* significant digits left once %g's trailing zeros go */
  {
    const uint32_t hi = (uint32_t)(m / 100000), lo = (uint32_t)(m % 100000);
    const uint32_t h1 = hi / 10000, h2 = hi % 10000, l1 = lo / 10000, l2 = lo % 10000;
    d[0] = (char)('0' + h1);
    memcpy(d + 1, k_digits2 + 2 * (h2 / 100), 2);
    memcpy(d + 3, k_digits2 + 2 * (h2 % 100), 2);
    d[5] = (char)('0' + l1);
    memcpy(d + 6, k_digits2 + 2 * (l2 / 100), 2);
    memcpy(d + 8, k_digits2 + 2 * (l2 % 100), 2);
    if (l2 % 10 == 0)
      while (nd > 1 && d[nd - 1] == '0') --nd;
  }
  /* buf has 32 bytes and the text at most 17: digits are moved in fixed
   * 16-byte copies (no library call) and the end is set by the count */
  char* p = buf;
  if (v < 0) *p++ = '-';
  if (e < -4) { /* %g's exponent form: d.ddde-XX */
    memcpy(p + 1, d, 16);
    p[0] = d[0];
    p[1] = '.';
    p += nd > 1 ? nd + 1 : 1;
    const int x = -e;
    p[0] = 'e';
    p[1] = '-';
    p[2] = (char)('0' + x / 10);
    p[3] = (char)('0' + x % 10);
    p += 4;
  } else if (e >= 0) {
    memcpy(p, d, 16);
    p += e + 1;
    if (nd > e + 1) {
      memcpy(p + 1, d + e + 1, 16);
      p[0] = '.';
      p += nd - e;
    }
  } else {
    memcpy(p, "0.000000", 8);
    p += 1 - e; /* "0." and -e-1 zeros */
    memcpy(p, d, 16);
    p += nd;
  }
  *p = '\0';
  return (int)(p - buf);
}

static void free_writer(ht_results* r) {
  if (!r) return;
  for (int i = 0; i < r->ncol; ++i) {
    if (r->names) free(r->names[i]);
    if (r->units) free(r->units[i]);
  }
  free(r->names);
  free(r->units);
  free(r->cols);
  if (r->store) munmap(r->store, r->store_bytes);
  free(r->scenario);
  free(r->buf);
  free(r->last);
  free(r->last_txt);
  free(r->last_len);
  free(r->chunk);
  if (r->mfd >= 0) close(r->mfd);
  free(r);
}

/*------------------------------------------------------------ output paths */

/*------------------------------------------------------------ the writer */

/* The CSV's header into the empty buffer: the meta's '#' lines, the column
 * names. */
static int csv_header(ht_results* r) {
  size_t need = 2 + (r->has_meta ? (size_t)ht_run_meta_format(&r->meta, NULL, 0) : 0);
  for (int i = 0; i < r->ncol; ++i) need += strlen(r->names[i]) + 1;
  if (need > r->cap) {
    char* b = realloc(r->buf, need + 32);
    if (!b) return HT_ENOMEM;
    r->buf = b;
    r->cap = need;
  }
  char* p = r->buf;
  if (r->has_meta) p += ht_run_meta_format(&r->meta, p, r->cap);
  for (int i = 0; i < r->ncol; ++i) {
    if (i) *p++ = ',';
    const size_t k = strlen(r->names[i]);
    memcpy(p, r->names[i], k);
    p += k;
  }
  *p++ = '\n';
  r->len = r->header_len = (size_t)(p - r->buf);
  r->header_lines = 0;
  for (size_t i = 0; i < r->len; ++i) r->header_lines += r->buf[i] == '\n';
  return HT_OK;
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
  r->fd = -1;
  r->mfd = -1;
  r->fmt = ht_results_format_of(path);
  if (ht_output_resolve(path, r->fmt == HT_RESULTS_CSV, r->path, sizeof r->path, &r->stream, err,
                        errlen) != HT_OK) {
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
  int ok = r->names && r->units;
  if (r->fmt == HT_RESULTS_MAT) {
    ok = ok && (r->cols = calloc((size_t)r->ncol, sizeof(double*))) != NULL;
  } else {
    r->last = malloc(sizeof(double) * (size_t)r->ncol);
    r->last_txt = malloc(sizeof r->last_txt[0] * (size_t)r->ncol);
    r->last_len = calloc((size_t)r->ncol, 1);
    ok = ok && r->last && r->last_txt && r->last_len;
  }
  for (int i = 0; ok && i < r->ncol; ++i) {
    const char* u = spec->units && spec->units[i] ? spec->units[i] : "-";
    r->names[i] = dup_str(spec->names[i] ? spec->names[i] : "");
    r->units[i] = dup_str(u);
    ok = r->names[i] && r->units[i];
  }
  if (ok && spec->scenario) ok = (r->scenario = dup_str(spec->scenario)) != NULL;
  size_t header = 1;
  for (int i = 0; ok && i < r->ncol; ++i) header += strlen(r->names[i]) + 1;
  if (ok && r->fmt == HT_RESULTS_CSV) {
    /* a value is at most 24 characters ("-1.234567891e-308"), plus its comma */
    r->rowmax = 25 * (size_t)r->ncol + 1;
    r->cap = (size_t)1 << 20;
    if (r->cap < 4 * r->rowmax) r->cap = 4 * r->rowmax;
    if (r->cap < header) r->cap = header;
    ok = (r->buf = malloc(r->cap + 32)) != NULL; /* +32: a value is copied as 32 bytes */
  }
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
  if (r->stream) {
    /* a FIFO or a character device: written through, as it goes */
    r->fd = open(r->path, O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (r->fd < 0) {
      ht_format_error(err, errlen, "cannot open '%s': %s", path, strerror(errno));
      free_writer(r);
      return NULL;
    }
  } else {
    const int fd = ht_output_temp(r->path, r->tmp, sizeof r->tmp);
    if (fd < 0) {
      ht_format_error(err, errlen, "cannot create '%s': %s", path, strerror(errno));
      free_writer(r);
      return NULL;
    }
    if (r->fmt == HT_RESULTS_CSV)
      r->fd = fd;
    else
      close(fd); /* matio writes the file at close, under the temporary name */
  }
  if (r->fmt == HT_RESULTS_CSV) {
    if (csv_header(r) != HT_OK) {
      ht_format_error(err, errlen, "out of memory");
      ht_results_abort(&r);
      return NULL;
    }
  }
  return r;
}

int ht_results_set_meta(ht_results* r, const ht_run_meta* meta) {
  if (!r || !meta || r->rows > 0 || r->on_disk > 0) return HT_EINVAL;
  r->meta = *meta;
  r->has_meta = 1;
  return r->fmt == HT_RESULTS_CSV ? csv_header(r) : HT_OK;
}

/* Writes the buffer out.  On a failure the file keeps only complete rows
 * (a regular file is cut back to the end of the last complete one), later
 * rows are refused and the message says how many rows the file holds. */
static int csv_flush(ht_results* r) {
  if (r->failed) return HT_EFILE;
  size_t done = 0;
  while (done < r->len) {
    const ssize_t k = write(r->fd, r->buf + done, r->len - done);
    if (k > 0) {
      done += (size_t)k;
      continue;
    }
    if (k < 0 && errno == EINTR) continue;
    const int e = k < 0 ? errno : ENOSPC;
    /* complete rows among what did get out */
    size_t keep = 0;
    long rows = 0;
    for (size_t i = 0; i < done; ++i)
      if (r->buf[i] == '\n') {
        keep = i + 1;
        ++rows;
      }
    const int header_out = r->on_disk > 0 || keep >= r->header_len;
    if (r->on_disk == 0) rows = rows > r->header_lines ? rows - r->header_lines : 0; /* the header */
    if (!header_out) keep = 0; /* a part of the header is no file */
    r->rows_on_disk += rows;
    r->failed = 1;
    if (!r->stream) {
      const int cut = ftruncate(r->fd, r->on_disk + (off_t)keep);
      r->on_disk += (off_t)keep;
      if (!header_out)
        ht_format_error(r->errmsg, sizeof r->errmsg, "writing '%s' failed: %s; nothing was written",
                        r->path, strerror(e));
      else
        ht_format_error(r->errmsg, sizeof r->errmsg,
                        "writing '%s' failed: %s; it keeps the header and the first %ld complete "
                        "rows%s",
                        r->path, strerror(e), r->rows_on_disk,
                        cut == 0 ? "" : " (and part of the next: it could not be cut back)");
    } else {
      r->on_disk += (off_t)done;
      ht_format_error(r->errmsg, sizeof r->errmsg,
                      "writing '%s' failed: %s; %ld complete rows reached it%s", r->path,
                      strerror(e), r->rows_on_disk,
                      done > keep ? ", then part of the next" : "");
    }
    r->len = 0;
    r->buf_rows = 0;
    return HT_EFILE;
  }
  r->rows_on_disk += r->buf_rows;
  r->on_disk += (off_t)r->len;
  r->len = 0;
  r->buf_rows = 0;
  return HT_OK;
}

/* MAT: room for cap rows in every column.  The columns live in one anonymous
 * mapping, asked for transparent huge pages: a full Test 1 is 56 MB, and
 * faulting it in 4 kB pages cost about a tenth of the run. */
static int mat_grow(ht_results* r, long cap) {
  if (cap <= r->cap_rows) return HT_OK;
  const size_t bytes = sizeof(double) * (size_t)cap * (size_t)r->ncol;
  void* m = mmap(NULL, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  if (m == MAP_FAILED) return HT_ENOMEM;
#ifdef MADV_HUGEPAGE
  (void)madvise(m, bytes, MADV_HUGEPAGE);
#endif
  double* store = m;
  for (int k = 0; k < r->ncol; ++k) {
    if (r->rows > 0) memcpy(store + (size_t)k * (size_t)cap, r->cols[k], sizeof(double) * (size_t)r->rows);
    r->cols[k] = store + (size_t)k * (size_t)cap;
  }
  if (r->store) munmap(r->store, r->store_bytes);
  r->store = store;
  r->store_bytes = bytes;
  r->cap_rows = cap;
  return HT_OK;
}

/*------------------------------------------------------------ MAT, streamed
 *
 * A MAT v5 file is a 128-byte header, then one element per variable.  A
 * column of R doubles is the element
 *   miMATRIX tag (14, bytes), array flags (miUINT32: mxDOUBLE_CLASS, 0),
 *   dimensions (miINT32: R, 1), name (miINT8, padded to 8), real part
 *   (miDOUBLE, 8 R bytes)
 * so with R known every column has its place, and a block of rows is one
 * pwrite per column.  The header and the structs after the columns come from
 * libmatio (a second file, appended), in the byte order it writes: ours. */

static size_t mat_name_bytes(const char* name) { return 8 + ((strlen(name) + 7) & ~(size_t)7); }

/* Bytes of column k's element before its data, and its whole size. */
static size_t mat_col_head(const ht_results* r, int k) { return 8 + 16 + 16 + mat_name_bytes(r->names[k]) + 8; }
static off_t mat_col_start(const ht_results* r, int k, long rows) {
  off_t o = 128;
  for (int j = 0; j < k; ++j) o += (off_t)(mat_col_head(r, j) + 8 * (size_t)rows);
  return o;
}

static int pwrite_all(int fd, const void* p, size_t n, off_t at) {
  const char* c = p;
  while (n > 0) {
    const ssize_t k = pwrite(fd, c, n, at);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) {
      if (k == 0) errno = ENOSPC;
      return -1;
    }
    c += k, n -= (size_t)k, at += k;
  }
  return 0;
}

static int pread_all(int fd, void* p, size_t n, off_t at) {
  char* c = p;
  while (n > 0) {
    const ssize_t k = pread(fd, c, n, at);
    if (k < 0 && errno == EINTR) continue;
    if (k <= 0) return -1;
    c += k, n -= (size_t)k, at += k;
  }
  return 0;
}

static int mat_fail(ht_results* r, const char* what) {
  const int e = errno;
  r->failed = 1;
  ht_format_error(r->errmsg, sizeof r->errmsg,
                  "writing MAT file '%s' failed (%s): %s; no MAT file is written", r->path, what,
                  strerror(e));
  return HT_EFILE;
}

/* Column k's element head for rows rows, written at its place. */
static int mat_write_head(ht_results* r, int k, long rows) {
  unsigned char h[8 + 16 + 16 + 8 + 64 + 8];
  const size_t nb = mat_name_bytes(r->names[k]), len = strlen(r->names[k]);
  const size_t head = mat_col_head(r, k);
  uint32_t w[10];
  w[0] = 14;                                       /* miMATRIX */
  w[1] = (uint32_t)(head - 8 + 8 * (size_t)rows);
  w[2] = 6, w[3] = 8, w[4] = 6, w[5] = 0;          /* miUINT32: mxDOUBLE_CLASS */
  w[6] = 5, w[7] = 8, w[8] = (uint32_t)rows, w[9] = 1; /* miINT32 dims */
  memcpy(h, w, 40);
  const uint32_t nt[2] = {1, (uint32_t)len}; /* miINT8 */
  memcpy(h + 40, nt, 8);
  memset(h + 48, 0, nb - 8);
  memcpy(h + 48, r->names[k], len);
  const uint32_t dt[2] = {9, (uint32_t)(8 * (size_t)rows)}; /* miDOUBLE */
  memcpy(h + 40 + nb, dt, 8);
  return pwrite_all(r->mfd, h, head, mat_col_start(r, k, rows));
}

/* Lays the file out for rows rows: the rows in the file move to their new
 * places (every column moves the same way, so the order of the columns, and
 * of the pieces of one, keeps a move from overwriting data not yet moved),
 * the heads are rewritten and the file cut to its end. */
static int mat_layout(ht_results* r, long rows) {
  if (rows == r->file_rows && r->flushed > 0) return HT_OK;
  const int grow = rows > r->file_rows;
  const size_t piece = 1 << 20;
  char* buf = r->flushed > 0 ? malloc(piece) : NULL;
  if (r->flushed > 0 && !buf) return mat_fail(r, "out of memory");
  for (int i = 0; i < r->ncol && r->flushed > 0; ++i) {
    const int k = grow ? r->ncol - 1 - i : i;
    const off_t from = mat_col_start(r, k, r->file_rows) + (off_t)mat_col_head(r, k);
    const off_t to = mat_col_start(r, k, rows) + (off_t)mat_col_head(r, k);
    if (from == to) continue;
    const size_t n = 8 * (size_t)r->flushed;
    for (size_t done = 0; done < n;) {
      const size_t m = n - done < piece ? n - done : piece;
      const size_t at = grow ? n - done - m : done; /* growing: from the end */
      if (pread_all(r->mfd, buf, m, from + (off_t)at) != 0 ||
          pwrite_all(r->mfd, buf, m, to + (off_t)at) != 0) {
        free(buf);
        return mat_fail(r, "moving a column");
      }
      done += m;
    }
  }
  free(buf);
  r->file_rows = rows;
  for (int k = 0; k < r->ncol; ++k)
    if (mat_write_head(r, k, rows) != 0) return mat_fail(r, "a column's head");
  if (ftruncate(r->mfd, mat_col_start(r, r->ncol, rows)) != 0) return mat_fail(r, "its size");
  return HT_OK;
}

/* The chunk's rows into the file; at_end: laid out for exactly the rows. */
static int mat_flush(ht_results* r, int at_end) {
  if (r->failed) return HT_EFILE;
  if (r->chunk_fill == 0) return HT_OK;
  const long need = r->flushed + r->chunk_fill;
  if (need > r->file_rows || r->flushed == 0) {
    long cap = r->file_rows > 0 ? 2 * r->file_rows : (r->hint_rows > 0 ? r->hint_rows : MAT_CHUNK);
    if (cap < need || at_end) cap = need;
    if (mat_layout(r, cap) != HT_OK) return HT_EFILE;
  }
  for (int k = 0; k < r->ncol; ++k) {
    const off_t at = mat_col_start(r, k, r->file_rows) + (off_t)mat_col_head(r, k) +
                     8 * (off_t)r->flushed;
    if (pwrite_all(r->mfd, r->chunk + (size_t)k * MAT_CHUNK, 8 * (size_t)r->chunk_fill, at) != 0)
      return mat_fail(r, "a block of rows");
  }
  r->flushed = need;
  r->chunk_fill = 0;
  return HT_OK;
}

/* At the first row: streamed unless compressed. */
static int mat_decide(ht_results* r) {
  if (r->compress) {
    r->mat_mode = 1;
    if (r->hint_rows > 0) (void)mat_grow(r, r->hint_rows);
    return HT_OK;
  }
  r->chunk = malloc(sizeof(double) * MAT_CHUNK * (size_t)r->ncol);
  if (!r->chunk) {
    ht_format_error(r->errmsg, sizeof r->errmsg, "'%s': out of memory", r->path);
    return HT_ENOMEM;
  }
  r->mfd = open(r->tmp, O_RDWR | O_CLOEXEC);
  if (r->mfd < 0) {
    free(r->chunk);
    r->chunk = NULL;
    ht_format_error(r->errmsg, sizeof r->errmsg, "cannot open '%s': %s", r->tmp, strerror(errno));
    return HT_EFILE;
  }
  r->mat_mode = 2;
  return HT_OK;
}

int ht_results_write_row(ht_results* r, const double* row) {
  if (!r || !row) return HT_EINVAL;
  if (r->fmt == HT_RESULTS_CSV) {
    if (r->failed) return HT_EFILE;
    if (r->cap - r->len < r->rowmax && csv_flush(r) != HT_OK) return HT_EFILE;
    char* p = r->buf + r->len;
    for (int k = 0; k < r->ncol; ++k) {
      if (k) *p++ = ',';
      /* a column that repeats its value reuses its text (set points, heat
       * input, zeros before the fan starts) */
      if (r->rows > 0 && memcmp(&row[k], &r->last[k], sizeof(double)) == 0) {
        memcpy(p, r->last_txt[k], 32); /* fixed size: two moves, not a call */
      } else {
        r->last[k] = row[k];
        r->last_len[k] = (unsigned char)ht_results_format_double(p, row[k]);
        memcpy(r->last_txt[k], p, 32);
      }
      p += r->last_len[k];
    }
    *p++ = '\n';
    r->len = (size_t)(p - r->buf);
    r->buf_rows++;
  } else {
    if (!r->mat_mode && mat_decide(r) != HT_OK) return HT_ENOMEM;
    if (r->mat_mode == 2) {
      if (r->failed) return HT_EFILE;
      double* c = r->chunk + r->chunk_fill;
      for (int k = 0; k < r->ncol; ++k, c += MAT_CHUNK) *c = row[k];
      if (++r->chunk_fill == MAT_CHUNK && mat_flush(r, 0) != HT_OK) {
        r->rows++; /* the row was taken; the file failed */
        return HT_EFILE;
      }
    } else {
      if (r->rows == r->cap_rows && mat_grow(r, r->cap_rows ? 2 * r->cap_rows : 4096) != HT_OK) {
        ht_format_error(r->errmsg, sizeof r->errmsg, "'%s': out of memory after %ld rows",
                        r->path, r->rows);
        return HT_ENOMEM;
      }
      for (int k = 0; k < r->ncol; ++k) r->cols[k][r->rows] = row[k];
    }
  }
  r->rows++;
  return HT_OK;
}

int ht_results_flush(ht_results* r) {
  if (!r) return HT_EINVAL;
  if (r->fmt != HT_RESULTS_CSV) return HT_OK;
  return csv_flush(r);
}

int ht_results_reserve(ht_results* r, long rows) {
  if (!r || rows < 0) return HT_EINVAL;
  if (r->fmt != HT_RESULTS_MAT) return HT_OK;
  if (r->rows == 0) r->hint_rows = rows; /* the layout, decided at the first row */
  if (r->mat_mode != 1 || rows <= r->cap_rows) return HT_OK;
  return mat_grow(r, rows); /* on failure the columns so far stay valid */
}

int ht_results_set_compress(ht_results* r, int on) {
  if (!r || r->fmt != HT_RESULTS_MAT || r->rows > 0) return HT_EINVAL;
  r->compress = on != 0;
  return HT_OK;
}

long ht_results_rows(const ht_results* r) { return r ? r->rows : 0; }

long ht_results_rows_saved(const ht_results* r) {
  return (r && r->fmt == HT_RESULTS_CSV) ? r->rows_on_disk : 0;
}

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

/* The fields of the meta struct: the run's meta (or scenario and version),
 * rows, format. */
#define MAT_META_MAX (HT_RUN_META_NFIELDS + 4)
static int mat_meta_fields(const ht_results* r, ht_meta_field* f) {
  int n = 0;
  if (r->has_meta) {
    n = ht_run_meta_fields(&r->meta, f);
  } else {
    f[n++] = (ht_meta_field){.name = "scenario", .text = r->scenario ? r->scenario : ""};
    f[n++] = (ht_meta_field){.name = "version", .text = ht_version()};
  }
  f[n++] = (ht_meta_field){.name = "rows", .num = (double)r->rows};
  f[n++] = (ht_meta_field){.name = "format",
                           .text = "one double column vector per column; units in struct units"};
  return n;
}

static matvar_t* mat_double(const char* name, double x) {
  size_t dims[2] = {1, 1};
  return Mat_VarCreate(name, MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims, &x, 0);
}

static matvar_t* mat_meta_struct(int n, const ht_meta_field* f) {
  const char* names[MAT_META_MAX];
  for (int i = 0; i < n; ++i) names[i] = f[i].name;
  size_t dims[2] = {1, 1};
  matvar_t* st = Mat_VarCreateStruct("meta", 2, dims, names, (unsigned)n);
  if (!st) return NULL;
  for (int i = 0; i < n; ++i) {
    matvar_t* v = f[i].text ? mat_string(f[i].name, f[i].text) : mat_double(f[i].name, f[i].num);
    if (!v) {
      Mat_VarFree(st);
      return NULL;
    }
    Mat_VarSetStructFieldByIndex(st, (size_t)i, 0, v);
  }
  return st;
}

/* The string s is a 1 x n char array holding text. */
static int mat_string_is(const matvar_t* v, const char* text) {
  const size_t n = strlen(text);
  if (!v || v->class_type != MAT_C_CHAR || v->rank != 2 || v->dims[0] * v->dims[1] != n) return 0;
  if (n == 0) return 1;
  if (!v->data) return 0;
  if (v->data_type == MAT_T_UINT16 || v->data_type == MAT_T_UTF16) {
    const unsigned short* w = v->data;
    for (size_t i = 0; i < n; ++i)
      if (w[i] != (unsigned char)text[i]) return 0;
    return 1;
  }
  return memcmp(v->data, text, n) == 0;
}

static int mat_meta_is(matvar_t* st, int n, const ht_meta_field* f) {
  if (!st || !st->name || strcmp(st->name, "meta") != 0 || st->class_type != MAT_C_STRUCT ||
      (int)Mat_VarGetNumberOfFields(st) != n)
    return 0;
  for (int i = 0; i < n; ++i) {
    const matvar_t* v = Mat_VarGetStructFieldByName(st, f[i].name, 0);
    if (f[i].text) {
      if (!mat_string_is(v, f[i].text)) return 0;
    } else if (!v || v->class_type != MAT_C_DOUBLE || !v->data ||
               memcmp(v->data, &f[i].num, sizeof(double)) != 0) {
      return 0;
    }
  }
  return 1;
}

static int mat_struct_is(matvar_t* st, const char* name, int n, char* const* fields,
                         const char* const* values) {
  if (!st || !st->name || strcmp(st->name, name) != 0 || st->class_type != MAT_C_STRUCT ||
      (int)Mat_VarGetNumberOfFields(st) != n)
    return 0;
  for (int i = 0; i < n; ++i)
    if (!mat_string_is(Mat_VarGetStructFieldByName(st, fields[i], 0), values[i])) return 0;
  return 1;
}

/* The top-level elements of a MAT v5 file (a 128-byte header, then tag
 * (type, bytes) + data, one per variable) must be n and end exactly at the
 * end of the file: a write that failed part way leaves a shorter file. */
static int mat_layout_ok(const char* path, int n) {
  FILE* f = fopen(path, "rb");
  if (!f) return 0;
  struct stat st;
  int ok = fstat(fileno(f), &st) == 0 && st.st_size >= 128;
  long long off = 128;
  for (int i = 0; ok && i < n; ++i) {
    uint32_t tag[2];
    ok = fseeko(f, (off_t)off, SEEK_SET) == 0 && fread(tag, sizeof tag, 1, f) == 1;
    if (ok) off += 8 + (long long)tag[1];
    ok = ok && off <= (long long)st.st_size;
  }
  fclose(f);
  return ok && off == (long long)st.st_size;
}

/* libmatio does not report failed writes (a full disk gives a truncated
 * file and success), so the file is read back and compared with what is in
 * memory: every column bit for bit, the units and the meta strings. */
static int verify_mat(ht_results* r, int nmeta, const ht_meta_field* mf) {
  mat_t* mat = Mat_Open(r->tmp, MAT_ACC_RDONLY);
  if (!mat) return 0;
  int ok = 1;
  for (int k = 0; k < r->ncol && ok; ++k) {
    matvar_t* v = Mat_VarReadNext(mat);
    ok = v && v->name && strcmp(v->name, r->names[k]) == 0 && v->class_type == MAT_C_DOUBLE &&
         v->rank == 2 && v->dims[0] == (size_t)r->rows && v->dims[1] == 1 &&
         (r->rows == 0 ||
          (v->data && memcmp(v->data, r->cols[k], sizeof(double) * (size_t)r->rows) == 0));
    if (v) Mat_VarFree(v);
  }
  if (ok) {
    matvar_t* u = Mat_VarReadNext(mat);
    ok = mat_struct_is(u, "units", r->ncol, r->names, (const char* const*)r->units);
    if (u) Mat_VarFree(u);
  }
  if (ok) {
    matvar_t* m = Mat_VarReadNext(mat);
    ok = mat_meta_is(m, nmeta, mf);
    if (m) Mat_VarFree(m);
  }
  Mat_Close(mat);
  return ok;
}

/* The streamed file completed: the last rows, the layout fitted to the rows,
 * then libmatio's header and structs (written to a second temporary file)
 * copied in. */
static int write_mat_streamed(ht_results* r) {
  if (mat_flush(r, 1) != HT_OK || mat_layout(r, r->rows) != HT_OK) return HT_EFILE;
  char tail[sizeof r->tmp];
  const int tfd = ht_output_temp(r->path, tail, sizeof tail);
  if (tfd < 0) return mat_fail(r, "a temporary file");
  close(tfd);
  int bad = 0;
  mat_t* mat = Mat_CreateVer(tail, NULL, MAT_FT_MAT5);
  if (!mat) bad = 1;
  if (!bad) {
    matvar_t* u = mat_string_struct("units", r->ncol, r->names, (const char* const*)r->units);
    bad = !u || Mat_VarWrite(mat, u, MAT_COMPRESSION_NONE) != 0;
    if (u) Mat_VarFree(u);
  }
  ht_meta_field mf[MAT_META_MAX];
  const int nmeta = mat_meta_fields(r, mf);
  if (!bad) {
    matvar_t* m = mat_meta_struct(nmeta, mf);
    bad = !m || Mat_VarWrite(mat, m, MAT_COMPRESSION_NONE) != 0;
    if (m) Mat_VarFree(m);
  }
  if (mat && Mat_Close(mat) != 0) bad = 1;
  const off_t end = mat_col_start(r, r->ncol, r->rows);
  char* buf = NULL;
  struct stat st;
  const int t = bad ? -1 : open(tail, O_RDONLY | O_CLOEXEC);
  bad = t < 0 || fstat(t, &st) != 0 || st.st_size < 128 ||
        !(buf = malloc((size_t)st.st_size)) || pread_all(t, buf, (size_t)st.st_size, 0) != 0;
  if (t >= 0) close(t);
  unlink(tail);
  if (bad) {
    free(buf);
    errno = errno ? errno : EIO;
    return mat_fail(r, "the units and meta structs");
  }
  bad = pwrite_all(r->mfd, buf, 128, 0) != 0 ||
        pwrite_all(r->mfd, buf + 128, (size_t)st.st_size - 128, end) != 0;
  free(buf);
  if (bad) return mat_fail(r, "the units and meta structs");
  const int c = close(r->mfd);
  r->mfd = -1;
  if (c != 0) return mat_fail(r, "closing it");
  if (!mat_layout_ok(r->tmp, r->ncol + 2)) {
    ht_format_error(r->errmsg, sizeof r->errmsg,
                    "writing MAT file '%s' failed: it did not read back complete; no MAT file is "
                    "written", r->path);
    return HT_EFILE;
  }
  return HT_OK;
}

static int write_mat(ht_results* r) {
  if (!r->mat_mode && mat_decide(r) != HT_OK) return HT_EFILE;
  if (r->mat_mode == 2) return write_mat_streamed(r);
  const enum matio_compression z = r->compress ? MAT_COMPRESSION_ZLIB : MAT_COMPRESSION_NONE;
  mat_t* mat = Mat_CreateVer(r->tmp, NULL, MAT_FT_MAT5);
  if (!mat) {
    ht_format_error(r->errmsg, sizeof r->errmsg, "cannot create MAT file '%s': %s", r->tmp,
                    strerror(errno));
    return HT_EFILE;
  }
  int bad = 0;
  static const double k_empty = 0.0;
  for (int k = 0; k < r->ncol && !bad; ++k) {
    size_t dims[2] = {(size_t)r->rows, 1};
    matvar_t* v = Mat_VarCreate(r->names[k], MAT_C_DOUBLE, MAT_T_DOUBLE, 2, dims,
                                r->rows ? (void*)r->cols[k] : (void*)&k_empty,
                                MAT_F_DONT_COPY_DATA);
    bad = !v || Mat_VarWrite(mat, v, z) != 0;
    if (v) Mat_VarFree(v);
  }
  if (!bad) {
    matvar_t* u = mat_string_struct("units", r->ncol, r->names, (const char* const*)r->units);
    bad = !u || Mat_VarWrite(mat, u, z) != 0;
    if (u) Mat_VarFree(u);
  }
  ht_meta_field mf[MAT_META_MAX];
  const int nmeta = mat_meta_fields(r, mf);
  if (!bad) {
    matvar_t* m = mat_meta_struct(nmeta, mf);
    bad = !m || Mat_VarWrite(mat, m, z) != 0;
    if (m) Mat_VarFree(m);
  }
  if (Mat_Close(mat) != 0) bad = 1;
  /* uncompressed: the layout must account for every byte of the file;
   * compressed: also read back (a zlib stream can be cut anywhere) */
  if (!bad && (!mat_layout_ok(r->tmp, r->ncol + 2) ||
               (r->compress && !verify_mat(r, nmeta, mf)))) {
    struct stat st;
    const long long size = stat(r->tmp, &st) == 0 ? (long long)st.st_size : -1;
    ht_format_error(r->errmsg, sizeof r->errmsg,
                    "writing MAT file '%s' failed: it did not read back complete (%lld bytes "
                    "reached the disk: full, or over a file size limit?); no MAT file is written",
                    r->path, size);
    return HT_EFILE;
  }
  if (bad) {
    ht_format_error(r->errmsg, sizeof r->errmsg,
                    "writing MAT file '%s' failed; no MAT file is written", r->path);
    return HT_EFILE;
  }
  return HT_OK;
}
#endif

int ht_results_close(ht_results** rp, char* err, size_t errlen) {
  if (!rp || !*rp) return HT_EINVAL;
  ht_results* r = *rp;
  int rc = HT_OK, keep = 0;
  if (r->fmt == HT_RESULTS_CSV) {
    rc = csv_flush(r);
    /* a regular file keeps its complete rows even when a write failed */
    keep = r->on_disk > 0;
    if (r->fd >= 0 && close(r->fd) != 0 && rc == HT_OK) {
      ht_format_error(r->errmsg, sizeof r->errmsg, "writing '%s' failed: %s", r->path,
                      strerror(errno));
      rc = HT_EFILE;
      keep = 0;
    }
    r->fd = -1;
  } else {
#ifdef HT_HAVE_MATIO
    rc = write_mat(r);
#else
    rc = HT_EFILE;
#endif
    keep = rc == HT_OK;
  }
  if (!r->stream) {
    if (keep && rename(r->tmp, r->path) != 0) {
      ht_format_error(r->errmsg, sizeof r->errmsg, "cannot rename '%s' to '%s': %s", r->tmp,
                      r->path, strerror(errno));
      rc = HT_EFILE;
      keep = 0;
    }
    if (!keep) unlink(r->tmp);
  }
  if (rc != HT_OK) ht_format_error(err, errlen, "%s", r->errmsg);
  free_writer(r);
  *rp = NULL;
  return rc;
}

void ht_results_abort(ht_results** rp) {
  if (!rp || !*rp) return;
  ht_results* r = *rp;
  if (r->fd >= 0) close(r->fd);
  if (!r->stream) unlink(r->tmp);
  free_writer(r);
  *rp = NULL;
}
