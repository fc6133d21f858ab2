/* json.c -- the one JSON writer (hydrotherm_files.h): strings with their
 * escapes, numbers that read back as the same double, null for what JSON
 * cannot hold. */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>

#include "hydrotherm/hydrotherm_files.h"

void ht_json_string(FILE* f, const char* s) {
  fputc('"', f);
  for (; s && *s; ++s) {
    const unsigned char ch = (unsigned char)*s;
    if (ch == '"' || ch == '\\')
      fprintf(f, "\\%c", ch);
    else if (ch < 0x20 || ch == 0x7f)
      fprintf(f, "\\u%04x", ch);
    else
      fputc(ch, f);
  }
  fputc('"', f);
}

int ht_format_shortest(char* buf, size_t n, double v) {
  if (isnan(v)) return snprintf(buf, n, "nan");
  if (isinf(v)) return snprintf(buf, n, v > 0 ? "inf" : "-inf");
  if (v == floor(v) && fabs(v) < 1e15) /* whole numbers as such: 8000, not 8e+03 */
    return snprintf(buf, n, "%.0f", v);
  int len = 0;
  for (int p = 1; p <= 17; ++p) {
    len = snprintf(buf, n, "%.*g", p, v);
    if (strtod(buf, NULL) == v) break;
  }
  return len;
}

double ht_round_decimal(double v) {
  if (!isfinite(v) || v == 0.0) return v;
  char buf[40];
  snprintf(buf, sizeof buf, "%.15g", v);
  return strtod(buf, NULL);
}

void ht_json_number(FILE* f, double v) {
  if (!isfinite(v)) {
    fputs("null", f);
    return;
  }
  char buf[40];
  ht_format_shortest(buf, sizeof buf, v);
  fputs(buf, f);
}

void ht_json_numbers(FILE* f, const char* first, const char* lead, const ht_json_num* d, size_t n) {
  for (size_t i = 0; i < n; ++i) {
    fputs(i ? lead : first, f);
    ht_json_string(f, d[i].name);
    fputs(": ", f);
    ht_json_number(f, d[i].v);
  }
}

void ht_json_array(FILE* f, const double* v, long n) {
  fputc('[', f);
  for (long i = 0; i < n; ++i) {
    if (i) fputs(", ", f);
    ht_json_number(f, v[i]);
  }
  fputc(']', f);
}
