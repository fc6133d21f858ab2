/* hydrotherm_base.h -- the version and the return codes (plugin/base).
 * Every other header includes it; hydrotherm.h includes them all */
#ifndef HYDROTHERM_BASE_H
#define HYDROTHERM_BASE_H

#include <stddef.h>


#ifdef __cplusplus
extern "C" {
#endif

/* The version, "MAJOR.MINOR.PATCH" (the top CMakeLists.txt's
 * project(VERSION), the one place it is written), and the git revision the
 * library was built from (`git describe --always --dirty`, "unknown" when the
 * sources are not a git checkout of their own).  `hydrotherm --version`
 * prints both. */
const char* ht_version(void);
const char* ht_revision(void);
/* Seconds on CLOCK_MONOTONIC: the one clock of wall-time measurements (the
 * difference of two calls; the library's timings and the program's progress
 * lines read it). */
double ht_monotonic_s(void);

/*------------------------------------------------------------------------------
 * Return codes
 *
 * The one error convention of the library.  A call that can fail returns
 * HT_OK or one of the negative codes below; a call that counts or finds
 * returns the count or index (>= 0) or such a code.  Its message is one line
 * without a newline, naming the file, line, key or value and what was
 * expected, and it goes to one of two places:
 *   - the caller's (char* err, size_t errlen), for a call that works on what
 *     it is handed (configurations, files, studies, runs, fits, designs);
 *   - the object's own *_errmsg (ht_world_errmsg, ht_results_errmsg,
 *     ht_sink_errmsg, ...), for a call on an object that outlives it; the
 *     message stays until the next failing call on that object.
 * A constructor returns NULL on failure: with its message in err when it
 * takes one, else only when memory ran out.  Nothing in the library exits,
 * prints or throws across the C boundary.
 *----------------------------------------------------------------------------*/
enum {
  HT_OK = 0,
  HT_EINVAL = -1,    /* a bad argument or parameter value                   */
  HT_ENOMEM = -2,    /* out of memory                                       */
  HT_ESTATE = -3,    /* called in the wrong order (e.g. add after init)     */
  HT_ENOTFOUND = -4, /* no such name (signal, parameter, component)         */
  HT_ESOLVER = -5,   /* the integrator failed                               */
  HT_EIO = -6,       /* a bench I/O backend failed (timeout, lost link)     */
  HT_EPARSE = -7,    /* a scenario or map file could not be read            */
  HT_EFILE = -8      /* a file could not be opened or written               */
};
const char* ht_code_name(int code);

#ifdef __cplusplus
}
#endif

#endif /* HYDROTHERM_BASE_H */
