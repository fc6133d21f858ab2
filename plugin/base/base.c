/* base.c -- return-code names and the error formatter (ht_base.h). */
#define _GNU_SOURCE /* O_CLOEXEC, getrandom */
#include "ht_base.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <time.h>
#include <unistd.h>

#include "hydrotherm/hydrotherm_base.h"

const char* ht_code_name(int code) {
  switch (code) {
    case HT_OK: return "HT_OK";
    case HT_EINVAL: return "HT_EINVAL";
    case HT_ENOMEM: return "HT_ENOMEM";
    case HT_ESTATE: return "HT_ESTATE";
    case HT_ENOTFOUND: return "HT_ENOTFOUND";
    case HT_ESOLVER: return "HT_ESOLVER";
    case HT_EIO: return "HT_EIO";
    case HT_EPARSE: return "HT_EPARSE";
    case HT_EFILE: return "HT_EFILE";
    default: return code > 0 ? "HT_INFO" : "HT_EUNKNOWN";
  }
}

void ht_format_error(char* err, size_t len, const char* fmt, ...) {
  if (!err || !len) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(err, len, fmt, ap);
  va_end(ap);
}

static double ts_seconds(clockid_t id) {
  struct timespec t;
  clock_gettime(id, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
double ht_monotonic_s(void) { return ts_seconds(CLOCK_MONOTONIC); }
double ht_thread_cpu_s(void) { return ts_seconds(CLOCK_THREAD_CPUTIME_ID); }

/* A temporary file as open(O_CREAT | O_EXCL, 0666) makes it: the kernel
 * applies the process's umask, so nobody has to read the umask (umask(0) +
 * umask(mask) would leave every other thread's files world-writable in
 * between). */
int ht_file_create_temp(char* tmpl) {
  static const char k_chars[] = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789";
  const size_t n = tmpl ? strlen(tmpl) : 0;
  if (n < 6 || strcmp(tmpl + n - 6, "XXXXXX") != 0) {
    errno = EINVAL;
    return -1;
  }
  for (unsigned attempt = 0; attempt < 100; ++attempt) {
    unsigned char r[6];
    if (getrandom(r, sizeof r, 0) != (ssize_t)sizeof r) { /* no entropy: time, pid, attempt */
      struct timespec t;
      clock_gettime(CLOCK_MONOTONIC, &t);
      uint64_t x = (uint64_t)t.tv_nsec * 0x9E3779B97F4A7C15ull ^ (uint64_t)getpid() << 20 ^ attempt;
      for (int i = 0; i < 6; ++i, x >>= 8) r[i] = (unsigned char)x;
    }
    for (int i = 0; i < 6; ++i) tmpl[n - 6 + i] = k_chars[r[i] % (sizeof k_chars - 1)];
    const int fd = open(tmpl, O_RDWR | O_CREAT | O_EXCL | O_CLOEXEC | O_NOCTTY, 0666);
    if (fd >= 0 || errno != EEXIST) return fd;
  }
  errno = EEXIST;
  return -1;
}

int ht_parse_number_list(const char* text, double* v, int max, double lo, int lo_open, double hi) {
  int n = 0;
  const char* p = text;
  while (*p) {
    char* end = NULL;
    const double x = strtod(p, &end);
    if (end == p || !(lo_open ? x > lo : x >= lo) || !(x <= hi) || n >= max) return HT_LIST_BAD;
    v[n++] = x;
    p = end;
    if (*p == ',')
      ++p;
    else if (*p)
      return HT_LIST_SEP;
  }
  return n > 0 ? n : HT_LIST_EMPTY;
}
