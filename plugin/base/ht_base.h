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

/* Seconds on the calling thread's CPU clock (wall time: ht_monotonic_s,
 * hydrotherm.h). */
double ht_thread_cpu_s(void);

#ifdef __cplusplus
}
#endif
#endif
