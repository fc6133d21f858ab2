/* fuzz_util.h -- helpers shared by the libFuzzer targets of fuzz/.
 *
 * The targets check properties, not only the absence of crashes: a failed
 * call leaves its output unchanged and says why in one line.  A violated
 * property aborts (libFuzzer records the input as a crash).
 */
#ifndef HT_FUZZ_UTIL_H
#define HT_FUZZ_UTIL_H

#define _GNU_SOURCE
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#define HT_FUZZ_CHECK(cond, ...)                                          \
  do {                                                                    \
    if (!(cond)) {                                                        \
      fprintf(stderr, "fuzz property violated: %s: ", #cond);             \
      fprintf(stderr, __VA_ARGS__);                                       \
      fprintf(stderr, "\n");                                              \
      abort();                                                            \
    }                                                                     \
  } while (0)

/* A message is one non-empty line. */
static inline int ht_fuzz_one_line(const char* s) {
  return s && s[0] && !strchr(s, '\n') && !strchr(s, '\r');
}

/* Puts data in this process's scratch file and returns its path (the readers
 * under test take a path): a memfd opened through /proc/self/fd (no disk), or
 * a file in TMPDIR where memfd_create is missing. */
static inline const char* ht_fuzz_scratch(const char* tag, const uint8_t* data, size_t size) {
  static char path[256];
  static int fd = -2;
  if (fd == -2) {
    fd = memfd_create(tag, 0);
    if (fd >= 0) snprintf(path, sizeof path, "/proc/self/fd/%d", fd);
  }
  if (fd >= 0) {
    if (ftruncate(fd, 0) != 0 || pwrite(fd, data, size, 0) != (ssize_t)size) abort();
    return path;
  }
  const char* dir = getenv("TMPDIR");
  snprintf(path, sizeof path, "%s/ht_fuzz_%s_%ld", dir && *dir ? dir : "/tmp", tag,
           (long)getpid());
  FILE* f = fopen(path, "wb");
  if (!f) abort();
  if (size && fwrite(data, 1, size, f) != size) abort();
  if (fclose(f) != 0) abort();
  return path;
}

#endif
