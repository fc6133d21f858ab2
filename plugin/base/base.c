/* base.c -- version, return-code names and the error formatter (ht_base.h). */
#include "ht_base.h"

#include <stdarg.h>
#include <stdio.h>

#include "hydrotherm/hydrotherm.h"

const char* ht_version(void) { return HT_VERSION_STRING; }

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
