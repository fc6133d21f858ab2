/* cli_sweep_journal.h -- the rows of a sweep's journal (FILE.part) and of its
 * finished CSV, written by cli_sweep.c and read back by --resume.  Plain C
 * with no library calls, so that fuzz/ can build it (fuzz_sweep_journal.c).
 *
 * A row is  point,v_1..v_nk,m_1..m_nm,status,message  with
 *   point    the index 0..npoints-1, as %ld;
 *   v_k      the point's value of key k, exactly as swj_fmt_double prints it
 *            (the values of the grid point or random point the row claims);
 *   m_j      a metric: a count as %ld, or a number as swj_fmt_double prints
 *            it (finite; "nan" for no value, "inf" / "-inf"); a count is
 *            "nan" when the run gave none;
 *   status   ok, failed or bad_value;
 *   message  empty for ok; a CSV field: unquoted (no comma, quote or line
 *            break), or quoted with "" for a quote and nothing after the
 *            closing quote.
 */
#ifndef HT_CLI_SWEEP_JOURNAL_H
#define HT_CLI_SWEEP_JOURNAL_H

#include <stddef.h>

/* What a row must look like for one sweep. */
typedef struct swj_spec {
  long npoints;
  int nk, nm;
  const int* metric_count;      /* nm: 1 when metric j is a count (%ld)      */
  const char* const* names;     /* 1 + nk + nm + 2 column names, for messages */
  /* the nk values of point p */
  const double* (*values)(const void* user, long p);
  const void* user;
} swj_spec;

/* Whole numbers below 1e15 as %.0f, else the shortest %.Ng (N = 1..17) that
 * reads back to v; "nan", "inf", "-inf". */
void swj_fmt_double(char* buf, size_t n, double v);

enum { SWJ_OK = 0, SWJ_FAILED = 1, SWJ_BAD_VALUE = 2 };

/* Checks one row (len bytes, without its newline).  0 with *point and
 * *status (SWJ_*), or -1 with one line in err naming the field and what was
 * expected ("field 3 (ess_K): expected a number ..., got 'abc'"). */
int swj_check_row(const swj_spec* s, const char* line, size_t len, long* point, int* status,
                  char* err, size_t errlen);

#endif
