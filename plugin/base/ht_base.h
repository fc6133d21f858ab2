/* ht_base.h -- what every part of the library may use: the error-message
 * formatter and the CPU clock its timings read.  Internal (programs see ht_code_name, ht_version and
 * ht_monotonic_s in hydrotherm_base.h, which base.c defines too). */
#ifndef HT_BASE_H
#define HT_BASE_H

#include <stddef.h>

#include "hydrotherm/hydrotherm_base.h" /* ht_monotonic_s */

#ifdef __cplusplus
extern "C" {
#endif

/* snprintf into a caller's error buffer (err may be NULL). */
void ht_format_error(char* err, size_t len, const char* fmt, ...) __attribute__((format(printf, 3, 4)));

/* A comma-separated list of numbers ("v1,v2,...", a trailing comma allowed)
 * into v[0..max): each one strtod reads and lo <= v <= hi (lo itself refused
 * when lo_open).  The count (>= 1), or HT_LIST_BAD (an entry that is no such
 * number, or more than max), HT_LIST_SEP (a number followed by something
 * other than ',') or HT_LIST_EMPTY: the caller words the message. */
enum { HT_LIST_BAD = -1, HT_LIST_SEP = -2, HT_LIST_EMPTY = -3 };
int ht_parse_number_list(const char* text, double* v, int max, double lo, int lo_open, double hi);

/* Seconds on the calling thread's CPU clock (wall time: ht_monotonic_s,
 * hydrotherm.h). */
double ht_thread_cpu_s(void);

/* A shared library opened at its first use (plugin/base/dl.c): its soname
 * (the build's, from CMake) and the feature that needs it, for the error.
 * Define one as {.soname = ..., .feature = ...}. */
typedef struct ht_dl_lib {
  const char* soname;
  const char* feature;
  int tried;
  void* handle;
} ht_dl_lib;

/* Nonzero when lib is loaded (opened now if it was not).  The first failure
 * prints one line on stderr: which library, which feature, dlerror's why. */
int ht_dl_open(ht_dl_lib* lib);

/* The function name of lib (opened at first use), NULL with the message of
 * ht_dl_open when the library or the function is missing. */
void* ht_dl_sym(ht_dl_lib* lib, const char* name);

#ifdef __cplusplus
}
#endif
#endif
