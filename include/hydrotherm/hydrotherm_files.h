/* hydrotherm_files.h -- the one set of rules for the files a run reads and
 * writes, and for the names that end up inside them.
 *
 * Every command and every front-end goes through these functions, so a rule
 * lives in one place:
 *
 *   Inputs (ht_input_open, ht_input_read, ht_input_getline).  A regular file
 *     only: a FIFO, a device, a socket or a directory is refused before it can
 *     block or stream without end (/dev/zero, a FIFO nobody writes).  A size
 *     limit per kind of file and a line-length limit; a NUL byte is refused
 *     with its line and column.  Each input opened here is noted, and an
 *     output that would replace a noted input is refused (ht_output_resolve
 *     asks ht_input_find).
 *
 *   Outputs (ht_outfile_*, and ht_results_open / ht_plot through the same
 *     ht_output_resolve and ht_output_temp).  A regular file is written under
 *     "NAME.tmp.PID.XXXXXX" beside it and renamed into place; every write is
 *     checked and a failed one (a full disk) is reported; a temporary file of
 *     a process that no longer runs (a killed run) is removed the next time
 *     the same output is written.  The extension must be one the caller
 *     allows.
 *
 *   Names (ht_name_check, ht_quote_*).  A name that becomes part of a file
 *     name, a generated script, a YAML file or a log header (a scenario's name,
 *     a measurement's name) is checked where it enters: 1..HT_NAME_MAX
 *     characters, letters, digits, space and _ - . + : ( ) [ ] , = @ %, not
 *     starting with a space, '.' or '-'.  Where it leaves it is quoted anyway
 *     (ht_quote_yaml, ht_quote_gnuplot, ht_json_string).
 *
 * All functions are safe to call from several threads.
 */
#ifndef HYDROTHERM_FILES_H
#define HYDROTHERM_FILES_H

#include <stddef.h>
#include <stdio.h>
#include <sys/types.h>

#include "hydrotherm/hydrotherm_base.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Size limits (bytes) of the kinds of input file. */
#define HT_INPUT_MAX_YAML (1L * 1024 * 1024)          /* scenario, overlay, targets, map */
#define HT_INPUT_MAX_CSV (2048L * 1024 * 1024)        /* series, replay logs, journals   */
#define HT_INPUT_MAX_LINE (1L * 1024 * 1024)          /* one line of a text input        */
#define HT_NAME_MAX 100                               /* characters of a checked name    */

/*------------------------------------------------------------------ inputs */

/* Opens `path` for reading: a regular file of at most max_bytes bytes (0: no
 * size limit).  `what` names the kind in messages ("a series CSV").  The file
 * is noted as an input of this process (ht_input_find).  NULL with one line in
 * err ("FILE: is a FIFO: expected a regular file (a series CSV)"). */
FILE* ht_input_open(const char* path, const char* what, long long max_bytes, char* err,
                    size_t errlen);

/* Reads the whole of a file opened as ht_input_open does into a new buffer
 * (NUL-terminated; free() it).  A NUL byte inside is refused with its line
 * and column.  HT_OK, or HT_EFILE / HT_EPARSE / HT_ENOMEM with err. */
int ht_input_read(const char* path, const char* what, long long max_bytes, char** buf,
                  size_t* len, char* err, size_t errlen);

/* One line of a text input (as getline, the newline kept): its length; 0 at
 * the end of the file; -1 with err when the line holds a NUL byte (its line
 * and column) or is longer than HT_INPUT_MAX_LINE, or the read failed.
 * *lineno counts the lines read. */
ssize_t ht_input_getline(FILE* f, const char* path, char** line, size_t* cap, long* lineno,
                         char* err, size_t errlen);

/* Notes a file read some other way as an input ("the replay log"); 0 ok, -1
 * when it does not exist. */
int ht_input_note(const char* path, const char* what);

/* When `path` names a noted input (the same inode): what it is and its name
 * as it was read, in what/n; 1.  Else 0. */
int ht_input_find(const char* path, char* what, size_t n);

/* Forgets every noted input (a long-lived front-end between runs). */
void ht_input_forget_all(void);

/*------------------------------------------------------------------ outputs */

/* How ht_outfile_open writes (flags; 0: a regular file only, under a
 * temporary name renamed into place at commit). */
enum {
  HT_OUT_STREAM = 1,  /* a FIFO or character device is written through       */
  HT_OUT_IN_PLACE = 2 /* a regular file is written under its own name as it
                         goes (a log read while it grows, kept by a kill):
                         the same checks, no temporary file, no rename       */
};

/* An output file written under a temporary name and renamed into place (or,
 * HT_OUT_IN_PLACE, under its own name). */
typedef struct ht_outfile {
  FILE* f;             /* open on the temporary file (or the stream)       */
  int stream;          /* a FIFO or character device: written through      */
  int failed;          /* a write failed (ht_outfile_printf returns -1)    */
  int in_place;        /* written under its own name (HT_OUT_IN_PLACE)     */
  char path[4096];     /* the file that is replaced (a symlink resolved)   */
  char tmp[4096 + 64]; /* the temporary name                               */
} ht_outfile;

/* Opens an output: ht_output_resolve's rules (no directory, no dangling link,
 * no input of this run; a FIFO or device only with HT_OUT_STREAM in flags), then the
 * extension: exts is a space-separated list ("csv mat", "yaml yml") one of
 * which a regular file's name must end in (NULL: any).  `what` names the
 * option in messages ("--out").  HT_OK, or HT_EINVAL / HT_EFILE with err. */
int ht_outfile_open(ht_outfile* o, const char* path, const char* what, const char* exts,
                    int flags, char* err, size_t errlen);

/* printf into the file; the first failed write sets o->failed.  0 or -1. */
int ht_outfile_printf(ht_outfile* o, const char* fmt, ...) __attribute__((format(printf, 2, 3)));

/* Flushes, checks, closes and renames into place.  HT_OK, or HT_EIO with err
 * (the temporary file is removed: the old file, if any, is left as it was). */
int ht_outfile_commit(ht_outfile* o, char* err, size_t errlen);

/* Closes and removes the temporary file. */
void ht_outfile_abort(ht_outfile* o);

/* Checks only: what ht_outfile_open would refuse (the path's extension and
 * its rules), without creating anything. */
int ht_outfile_check(const char* path, const char* what, const char* exts, int allow_stream,
                     char* err, size_t errlen);

/* Where output to path goes: HT_OK with *stream = 0 and target the regular
 * file to replace (path, or the file a symlink points at), or *stream = 1
 * (path is a FIFO or a character device, written through; only when
 * allow_stream).  HT_EINVAL with a message for a directory, a dangling
 * symlink, a block device, a socket, or a stream when !allow_stream;
 * HT_EFILE when the directory is missing or not writable; HT_EINVAL too
 * when the regular file is an input this process has read (ht_input_find). */
int ht_output_resolve(const char* path, int allow_stream, char* target, size_t n, int* stream,
                      char* err, size_t errlen);

/* Creates a new file from tmpl (a path ending in XXXXXX, replaced in place)
 * with the mode open(O_CREAT, 0666) gives under the process's umask, and
 * returns its descriptor (-1 and errno on failure).  Like mkstemp, but the
 * file gets the usual permissions without anyone touching the umask, which is
 * shared by every thread. */
int ht_file_create_temp(char* tmpl);

/* Creates the temporary file for the regular file `target` (a name from
 * ht_output_resolve): tmp receives "target.tmp.PID.XXXXXX"; temporaries of the
 * same target left by processes that no longer run are removed first.  The
 * descriptor (O_RDWR, close-on-exec), or -1 with errno. */
int ht_output_temp(const char* target, char* tmp, size_t n);

/* 1 when path ends in "." and one of the space-separated extensions exts
 * (case-insensitive; a bare extension like "dir/.csv" does not count). */
int ht_path_has_ext(const char* path, const char* exts);

/*------------------------------------------------------------------ names */

/* Checks a name that will reach a file name, a script, a YAML file or a log
 * header.  `what` names it in the message ("measurement name").  HT_OK, or
 * HT_EINVAL with "... : expected ..." in err. */
int ht_name_check(const char* what, const char* name, char* err, size_t errlen);

/* Replaces what ht_name_check refuses in a name derived from something else
 * (a file name, say): every character outside the set becomes '_', a refused
 * first character too (the length is left as it is; an empty name stays
 * empty). */
void ht_name_sanitize(char* name);

/* Writes s as a double-quoted YAML scalar (escapes \ " and control bytes). */
void ht_quote_yaml(FILE* f, const char* s);
/* Writes s as a single-quoted gnuplot string ('' for a quote; control bytes
 * become spaces, so no newline leaves the string). */
void ht_quote_gnuplot(FILE* f, const char* s);
/* Copies s into out with every byte outside 0x20..0x7e replaced by '?': for
 * one-line messages and comment lines. */
void ht_printable(char* out, size_t n, const char* s);

/*------------------------------------------------------------------ JSON */

/* The one JSON writer of the library and the program.  ht_json_string writes
 * s as a JSON string: \" \\ and \u00XX for control bytes (NULL: ""), other
 * bytes as they are.  ht_json_number writes v with the fewest significant
 * digits (at most 17) that read back as v, or null when v is not finite. */
void ht_json_string(FILE* f, const char* s);
void ht_json_number(FILE* f, double v);
/* Number members of an object, "name": v each (ht_json_number): `first`
 * before the first, `lead` before each other ("{", ", "). */
typedef struct ht_json_num {
  const char* name;
  double v;
} ht_json_num;
void ht_json_numbers(FILE* f, const char* first, const char* lead, const ht_json_num* d, size_t n);
/* An array of numbers: [v0, v1, ...]. */
void ht_json_array(FILE* f, const double* v, long n);

/* The one number format for what a machine reads back (JSON, a sweep's rows,
 * the header lines of a results file): a whole number below 1e15 as such
 * (8000, not 8e+03), else the fewest significant digits (1..17) that strtod
 * reads back as v (0.9, not 0.90000000000000002); "nan", "inf", "-inf".
 * Returns the length snprintf would; buf of 32 bytes always suffices. */
int ht_format_shortest(char* buf, size_t n, double v);

/* v rounded to 15 significant digits: a value computed as a + (b - a) * i / m
 * loses the last bits' noise (0.1 + 0.2 -> 0.3), so a grid of decimal
 * steps holds the decimals it was asked for. */
double ht_round_decimal(double v);

/*------------------------------------------------------------------ run meta */

/* What an output says about the run that made it: filled once
 * (ht_run_meta_inputs by the front-end, the rest by the run) and given to
 * every output, which writes the one field list of ht_run_meta_fields:
 *   - a results CSV and a bench log: '#' lines before the column names,
 *       # hydrotherm 0.9.0 results      (or: bench log)
 *       # version: 0.9.0
 *       # scenario_sha256: 3f0c...      (64 hex digits, as sha256sum prints)
 *       # rtol: 1e-06
 *     a text field as it is ("" leaves "# name:"), a number in
 *     ht_format_shortest; the --set arguments as one field `sets`, separated
 *     by spaces (a space inside one is written '?'), and their count `nsets`;
 *   - a MAT file: the struct `meta`, a text field as a char array, a number
 *     as a double;
 *   - the metrics JSON: the object "meta", numbers as numbers.
 * Every text is printable (bytes outside 0x20..0x7e as '?').  A number not
 * known is -1 (rtol, atol_scale, period_s, duration_s); a path not given is
 * "" with "" for its hash. */
typedef struct ht_run_meta {
  char kind[32];             /* "results", "bench log"                        */
  char version[32];          /* ht_version()                                  */
  char revision[64];         /* ht_revision()                                 */
  char scenario[128];        /* the scenario's name                           */
  char scenario_path[1024];  /* the scenario file ("": the built-in Test 1)   */
  char scenario_sha256[65];  /* its SHA-256, lower-case hex ("" without)      */
  char overlay_path[1024];   /* the parameter overlay (--params; "": none)    */
  char overlay_sha256[65];
  char sets[2048];           /* the --set arguments in order, space-separated */
  int nsets;
  char design_params_path[1024]; /* the law designed apart: --design-params   */
  char design_params_sha256[65]; /*   ("": none) and its SHA-256              */
  char design_sets[2048];    /* --design-set, as sets                         */
  int design_nsets;
  char integrator[16];       /* cvode | rkm | cpodes                          */
  double rtol, atol_scale;   /* the solver's tolerances                       */
  char controller[32];       /* the law: pid, lqi, mpc, open_loop, external   */
  double period_s;           /* controller period                             */
  double duration_s;         /* the time the run is asked to reach            */
  char date[32];             /* when the run started, UTC, ISO 8601 (Z)       */
} ht_run_meta;

/* One field: a text (text != NULL) or a number. */
typedef struct ht_meta_field {
  const char* name;
  const char* text;
  double num;
} ht_meta_field;
#define HT_RUN_META_NFIELDS 20

/* Clears m and fills what the front-end knows: kind ("results" when NULL),
 * the version, the revision, the date (now), the scenario file and the overlay
 * (each may be NULL) with their SHA-256 (ht_sha256_file), and the nsets --set
 * arguments.  HT_OK; HT_EFILE (a file cannot be read) or HT_EINVAL (the sets
 * do not fit) with err. */
int ht_run_meta_inputs(ht_run_meta* m, const char* kind, const char* scenario_path,
                       const char* overlay_path, const char* const* sets, int nsets, char* err,
                       size_t errlen);
/* Adds what the law was designed on when apart from the plant: the
 * --design-params overlay (NULL: none) with its SHA-256 and the nsets
 * --design-set arguments; the errors of ht_run_meta_inputs. */
int ht_run_meta_design(ht_run_meta* m, const char* params_path, const char* const* sets,
                       int nsets, char* err, size_t errlen);
/* The fields of m in their order (at most HT_RUN_META_NFIELDS, pointing into
 * m); returns their number. */
int ht_run_meta_fields(const ht_run_meta* m, ht_meta_field* f);
/* The '#' lines into buf (as snprintf: the length they need); written to a
 * stream by ht_run_meta_write (HT_OK, HT_EFILE). */
int ht_run_meta_format(const ht_run_meta* m, char* buf, size_t n);
int ht_run_meta_write(FILE* f, const ht_run_meta* m);

/* The SHA-256 of a regular file (read as ht_input_open does) as 64
 * lower-case hex digits.  HT_OK, or HT_EFILE with err. */
int ht_sha256_file(const char* path, char hex[65], char* err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
