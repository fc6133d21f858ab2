/* fmu_import_util.h -- what the two test importers (fmu_importer.c for FMI
 * 2.0, fmu3_importer.c for FMI 3.0) share: a failure that ends the test, an
 * attribute of one XML tag, and the unpacked FMU's model description read
 * into memory.  Header-only: each importer is one translation unit. */
#ifndef HT_FMU_IMPORT_UTIL_H
#define HT_FMU_IMPORT_UTIL_H

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* "FAIL: ..." on stdout, exit 1 */
static void die(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fputs("FAIL: ", stdout);
  vprintf(fmt, ap);
  fputc('\n', stdout);
  va_end(ap);
  exit(1);
}

/* attribute `key` of the tag starting at p (up to its '>') */
static int attr(const char* p, const char* key, char* out, size_t n) {
  const char* end = strchr(p, '>');
  char pat[64];
  snprintf(pat, sizeof pat, " %s=\"", key);
  const char* a = strstr(p, pat);
  if (!a || (end && a > end)) return -1;
  a += strlen(pat);
  const char* q = strchr(a, '"');
  if (!q || (size_t)(q - a) >= n) return -1;
  memcpy(out, a, (size_t)(q - a));
  out[q - a] = '\0';
  return 0;
}

/* dir/modelDescription.xml, NUL-terminated, in a buffer that lives as long
 * as the program (one FMU per importer); path gets the file's name */
static const char* read_model_description(const char* dir, char* path, size_t np) {
  snprintf(path, np, "%s/modelDescription.xml", dir);
  FILE* x = fopen(path, "rb");
  if (!x) die("%s: cannot open", path);
  static char xml[1 << 22];
  const size_t n = fread(xml, 1, sizeof xml - 1, x);
  fclose(x);
  xml[n] = '\0';
  return xml;
}

#endif
