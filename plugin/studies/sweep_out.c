/* sweep_out.c -- a sweep's table as a file (hydrotherm_studies.h, "sweep:
 * files"): the CSV of its rows in point order through the files module, or a
 * MAT file of the numbers through the results writer (plugin/output), with
 * the status as a number and no messages. */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_studies.h"
#include "hydrotherm/hydrotherm_files.h"   /* ht_outfile */
#include "hydrotherm/hydrotherm_results.h" /* ht_results */

#include <stdio.h>
#include <stdlib.h>

#include "ht_base.h"

static int write_csv(const ht_sweep* s, const char* path, const char* what, char* err,
                     size_t errlen) {
  ht_outfile f;
  int rc = ht_outfile_open(&f, path, what, "csv", HT_OUT_STREAM, err, errlen);
  if (rc != HT_OK) return rc;
  fputs(ht_sweep_header(s), f.f);
  for (long p = 0; p < ht_sweep_npoints(s); ++p)
    if (ht_sweep_row(s, p)) fputs(ht_sweep_row(s, p), f.f);
  return ht_outfile_commit(&f, err, errlen);
}

#define NCOL_MAX (1 + HT_SWEEP_MAX_KEYS + HT_SWEEP_MAX_METRICS + 1)

static int write_mat(const ht_sweep* s, const char* path, char* err, size_t errlen) {
  const ht_sweep_def* d = ht_sweep_definition(s);
  const int ncol = 1 + d->nk + d->nm + 1;
  const char* names[NCOL_MAX];
  const char* units[NCOL_MAX];
  int c = 0;
  names[c] = "point";
  units[c++] = "-";
  for (int k = 0; k < d->nk; ++k) {
    const ht_key_info* info = ht_key_find(d->key[k].name);
    names[c] = d->key[k].name;
    units[c++] = info ? info->unit : "-";
  }
  for (int j = 0; j < d->nm; ++j) {
    names[c] = ht_sweep_metric_name(d->metric[j]);
    units[c++] = "-";
  }
  names[c] = "status";
  units[c++] = "0 ok, 1 failed, 2 bad_value";
  const ht_results_spec rs = {ncol, names, units, "sweep"};
  ht_results* r = ht_results_open(path, &rs, err, errlen);
  if (!r) return HT_EFILE;
  double row[NCOL_MAX];
  for (long p = 0; p < ht_sweep_npoints(s); ++p) {
    const char* t = ht_sweep_row(s, p);
    if (!t) continue;
    for (int j = 0; j < ncol - 1; ++j) {
      char* end = NULL;
      row[j] = strtod(t, &end);
      t = end && *end == ',' ? end + 1 : end;
    }
    row[ncol - 1] = ht_sweep_row_status(s, p, NULL);
    if (ht_results_write_row(r, row) != HT_OK) {
      ht_format_error(err, errlen, "%s", ht_results_errmsg(r));
      ht_results_abort(&r);
      return HT_EFILE;
    }
  }
  return ht_results_close(&r, err, errlen) == HT_OK ? HT_OK : HT_EFILE;
}

int ht_sweep_write(const ht_sweep* s, const char* path, const char* what, char* err,
                   size_t errlen) {
  if (ht_results_format_of(path) == HT_RESULTS_MAT) return write_mat(s, path, err, errlen);
  return write_csv(s, path, what ? what : "--out", err, errlen);
}
