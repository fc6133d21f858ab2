/* ht_dl_call.h -- the body of a stub of plugin/dl/: the function of the same
 * name in LIB (an ht_dl_lib, opened at first use by plugin/base/dl.c),
 * called with the stub's arguments, or FAIL (the library's own failure
 * value) when the library cannot be loaded.  The stub has the library
 * header's prototype, so the compiler checks the pointer's type. */
#ifndef HT_DL_CALL_H
#define HT_DL_CALL_H

#include "ht_base.h"

#define HT_DL_CALL(LIB, NAME, FAIL, ...)                \
  do {                                                  \
    __typeof__(&NAME) f_;                               \
    void* p_ = ht_dl_sym(&(LIB), #NAME);                \
    if (!p_) return FAIL;                               \
    *(void**)&f_ = p_; /* POSIX: dlsym's functions */   \
    return f_(__VA_ARGS__);                             \
  } while (0)

/* the same for a function without a value */
#define HT_DL_CALL_VOID(LIB, NAME, ...)                 \
  do {                                                  \
    __typeof__(&NAME) f_;                               \
    void* p_ = ht_dl_sym(&(LIB), #NAME);                \
    if (!p_) return;                                    \
    *(void**)&f_ = p_;                                  \
    f_(__VA_ARGS__);                                    \
  } while (0)

#endif
