/* json.c -- the one JSON writer (hydrotherm_files.h): strings with their
 * escapes, numbers that read back as the same double, null for what JSON
 * cannot hold. */
#include <math.h>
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

void ht_json_number(FILE* f, double v) {
  if (!isfinite(v)) {
    fputs("null", f);
    return;
  }
  /* the fewest significant digits (15..17) that strtod reads back as v */
  char buf[40];
  for (int digits = 15; digits <= 17; ++digits) {
    snprintf(buf, sizeof buf, "%.*g", digits, v);
    if (digits == 17 || strtod(buf, NULL) == v) break;
  }
  fputs(buf, f);
}
