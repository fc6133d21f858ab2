/* hydrotherm_results.h -- Result files: CSV, MAT (libmatio) and plots (gnuplot).
 * Included by hydrotherm.h (which a program includes).
 *
 * A results writer (ht_results) takes one row of doubles per sample under a
 * fixed list of named columns with units.  The format follows the file name:
 *   - ".mat": MAT v5 (MATLAB, Octave, scipy.io.loadmat) through libmatio: one
 *     double column vector (rows x 1) per column under the column's name, a
 *     struct `units` whose fields are the column names holding unit strings,
 *     and a struct `meta`: the fields of the run's ht_run_meta (text as char
 *     arrays, numbers as doubles; ht_results_set_meta), else scenario and
 *     version; then rows (a double) and format.  Uncompressed unless the
 *     writer is told ht_results_set_compress (zlib: Test 1's file is 30 MB
 *     instead of 56 MB, and takes several times the simulation to write).
 *     Uncompressed, the columns are laid out in the file for the rows
 *     ht_results_reserve announced (4096 without), and every 4096 rows go
 *     with one pwrite(2) per column into their places (a longer file is laid
 *     out anew, data moved in the file; at close the layout is fitted to the
 *     rows written, which moves nothing when the announcement was right);
 *     `units` and `meta` are written by libmatio into a second temporary file
 *     and appended.  Every write is checked, and the sizes of the variables
 *     must add up to the file's size.  Compressed, rows are buffered in
 *     memory and the file is written by libmatio at close and read back
 *     (libmatio does not report failed writes) and compared with the rows;
 *   - anything else: CSV: the '#' lines of the run's meta, a header line of
 *     the column names, then one line per row.  Numbers are printed with 10 significant digits, the same text as
 *     printf("%.10g") (correctly rounded, ties to even; "nan", "inf" and
 *     "-inf" as printf spells them) but formatted without printf; rows are
 *     buffered (1 MiB) and written with write(2), every write checked.
 * Where the data go (ht_output_resolve):
 *   - a new path or a regular file: a temporary file beside it
 *     (path.tmp.PID.XXXXXX, ht_output_temp), renamed into place by ht_results_close, so a reader
 *     never sees half a file and a refused or aborted writer leaves what was
 *     there;
 *   - a symlink to a regular file: followed; the file it points at is
 *     replaced (the link stays).  A symlink to nothing is refused;
 *   - a FIFO or a character device (/dev/null, /dev/stdout on a pipe): a CSV
 *     is written straight through, as it goes; a MAT file is refused;
 *   - a directory, a block device or a socket: refused.
 * When a CSV write fails (a full disk, a file size limit) the file keeps the
 * header and every complete row written before the failure (a regular file is
 * cut back to the end of the last complete row) and is still renamed into
 * place; the message says how many rows it holds.  A MAT file that fails is
 * not put in place.
 *
 * ht_plot draws a results CSV or a bench log with gnuplot (gnuplot-nox): a
 * run's figure (ht_plot_run: the panels of Frick (2007), Figures 4.10 and
 * 4.13, and the valves and heater), the campaign summary bar chart, or any
 * CSV's curves.  The gnuplot script is kept beside the figure (fig.png -> fig.gp) so
 * it can be edited and re-run with `gnuplot fig.gp`.
 */
#ifndef HYDROTHERM_RESULTS_H
#define HYDROTHERM_RESULTS_H

#include <stddef.h>

#include "hydrotherm/hydrotherm_base.h"
#include "hydrotherm/hydrotherm_files.h"

#ifdef __cplusplus
extern "C" {
#endif

/*------------------------------------------------------------------------------
 * Results files
 *----------------------------------------------------------------------------*/
typedef struct ht_results ht_results; /* an open results file (opaque)        */

typedef enum ht_results_format {
  HT_RESULTS_CSV = 0, /* comma-separated text, header line of column names     */
  HT_RESULTS_MAT = 1  /* MAT v5 through libmatio                               */
} ht_results_format;

/* The format a path gets: HT_RESULTS_MAT for a ".mat" ending (any case),
 * HT_RESULTS_CSV otherwise. */
ht_results_format ht_results_format_of(const char* path);

/* Nonzero when MAT files can be written: built with libmatio, and libmatio
 * loads (it is opened at the first call; when it does not, one line on
 * stderr says which library and why). */
int ht_results_have_mat(void);

/* Describes the file: ncol columns, names[i] and units[i] (units may be NULL,
 * or hold NULL entries: "-").  scenario is written into the MAT meta struct
 * (may be NULL).  The strings are copied. */
typedef struct ht_results_spec {
  int ncol;                  /* number of columns                            */
  const char* const* names;  /* column names (MAT: valid variable names)     */
  const char* const* units;  /* unit per column, or NULL                     */
  const char* scenario;      /* scenario name for the meta struct, or NULL   */
} ht_results_spec;

/* v as printf("%.10g", v) prints it, formatted without printf; buf holds at
 * least 32 characters.  Returns the length. */
int ht_results_format_double(char* buf, double v);

/* Opens a writer on a temporary file next to path (path.tmp.PID.XXXXXX, ht_output_temp), or on
 * path itself when it is a FIFO or a character device (CSV only).  Returns
 * NULL with a message in err when ht_output_resolve refuses the path, the
 * directory is not writable, a name is not a valid MAT variable name, MAT
 * support is missing, or memory ran out. */
ht_results* ht_results_open(const char* path, const ht_results_spec* spec, char* err,
                            size_t errlen);

/* The run's description (hydrotherm_files.h), copied: a CSV's '#' lines
 * before the column names, the fields of the MAT meta struct (without it: no
 * '#' lines, meta holds scenario and version).  Before the first row: HT_OK;
 * HT_EINVAL after it. */
int ht_results_set_meta(ht_results* r, const ht_run_meta* meta);

/* Appends one row of ncol values.  HT_OK, or HT_EFILE (a write failed) /
 * HT_ENOMEM (MAT buffer), with a message in ht_results_errmsg. */
int ht_results_write_row(ht_results* r, const double* row);

/* MAT: allocates room for rows rows up front (the run's expected length),
 * so the columns are not copied as they grow.  HT_OK (also for CSV, where it
 * does nothing) or HT_ENOMEM. */
int ht_results_reserve(ht_results* r, long rows);

/* MAT: compress the variables with zlib (on nonzero); call before close.
 * HT_OK; HT_EINVAL for a CSV writer. */
int ht_results_set_compress(ht_results* r, int on);

/* Rows written so far. */
long ht_results_rows(const ht_results* r);

/* CSV: writes out the buffered rows; HT_OK, or HT_EFILE after a failed write
 * (message in ht_results_errmsg).  MAT: nothing to do (HT_OK). */
int ht_results_flush(ht_results* r);

/* CSV: complete rows known to be in the file (after ht_results_flush: all of
 * them, or those kept after a failed write).  MAT: 0 (written at close). */
long ht_results_rows_saved(const ht_results* r);
const char* ht_results_errmsg(const ht_results* r);

/* Finishes the file (MAT: writes it and reads it back), renames it into
 * place, frees the writer and NULLs *r.  HT_OK, or HT_EFILE with a message in
 * err: a CSV whose write failed keeps its complete rows and is renamed into
 * place all the same (the message says how many); a MAT file that failed is
 * removed. */
int ht_results_close(ht_results** r, char* err, size_t errlen);

/* Drops the temporary file without renaming; frees and NULLs *r. */
void ht_results_abort(ht_results** r);

/*------------------------------------------------------------------------------
 * Plots
 *----------------------------------------------------------------------------*/
typedef enum ht_plot_kind {
  /* The panels of a run (ht_plot_panel_at: Figure 4.10's four and the valves
   * and heater), from a results CSV or a bench log: see ht_plot_run. */
  HT_PLOT_RUN = 0,
  /* Campaign summary: grouped bars of e_ss, e_max and P_avg, model against the
   * thesis, from a CSV with the columns test, ess_K, emax_K, pavg_W,
   * ess_K_thesis, emax_K_thesis, pavg_W_thesis (one row per test). */
  HT_PLOT_SUMMARY = 1,
  /* Curves against the CSV's first column (log x for J_kgm2 and freq_Hz), one
   * panel per group of columns sharing the name before their first '_'
   * (`lag --sweep-J|--sweep-freq --csv`, `characterize --csv`). */
  HT_PLOT_CURVES = 2
} ht_plot_kind;

/* Writes the gnuplot script beside out_path (its extension replaced by .gp)
 * and runs gnuplot on it ($HT_GNUPLOT, else `gnuplot` on the PATH).  The
 * terminal follows out_path's extension: .png pngcairo, .svg svg, .pdf
 * pdfcairo.  HT_OK; HT_EINVAL (unknown extension, missing columns),
 * HT_EFILE (unreadable CSV, script not writable), HT_ENOTFOUND (gnuplot is not
 * installed) or HT_EIO (gnuplot failed; its first error line is in err). */
int ht_plot(const char* csv_path, const char* out_path, ht_plot_kind kind, char* err,
            size_t errlen);

/*------------------------------------------------------------------------------
 * The figure of a run: its panels, one table
 *
 * A run's figure is a column of panels against time, each from a results
 * CSV's or a bench log's columns by name.  The table is the library's one
 * list of panels and traces: gnuplot draws it (ht_plot_run) and so does the
 * Python package (hydrotherm.plot, matplotlib).  The rules both follow:
 *   - a trace is drawn when its columns are in the file (a LINE whose column
 *     is missing is column_a - column_b when those two are there);
 *   - a panel with alt traces draws them in place of its other left-axis
 *     traces when one of their columns holds a nonzero value (a poppet run's
 *     duties instead of its servo commands), with ylabel_alt on its axis;
 *   - a panel with no trace to draw is left out;
 *   - the disturbance windows are shaded across every panel (ht_plot_run);
 *   - the ranges leave the legend a strip free of data: an axis from 0 (and
 *     every right axis but a y2_celsius one) spans 0 to 1.3 x its largest
 *     value, the legend at the top right; a y_error axis spans -1.22 m to
 *     1.1 m, m = max(e_max, e_ss, 0.1 K) when e_max is known (the warm-up off
 *     scale); any other spans its data's range widened by 0.1 of it above and
 *     0.22 below; those two with the legend at the bottom right.
 * Labels are gnuplot enhanced text: X_{ab} a subscript, nothing else.
 *----------------------------------------------------------------------------*/
typedef enum ht_plot_trace_kind {
  HT_PLOT_LINE = 0, /* column against t_s                                      */
  HT_PLOT_FILL = 1, /* the area between column and column_b                    */
  HT_PLOT_ESS = 2,  /* column (0 when NULL) +- e_ss, the largest |T_e - T_ref|
                       over the last quarter of the file's time (ht_metrics'
                       ess_K), shaded                                          */
  HT_PLOT_MEAN = 3  /* the running mean of column from the first row (its last
                       value is the run's average: pavg_W of power_W)         */
} ht_plot_trace_kind;

typedef struct ht_plot_trace {
  int kind;              /* ht_plot_trace_kind                                 */
  const char* column;    /* the column (NULL: none, HT_PLOT_ESS only)          */
  const char* column_a;  /* LINE: column_a - column_b stands in for a missing  */
  const char* column_b;  /*   column (e_K); FILL: column_b is the other edge   */
  const char* label;     /* the legend's text                                  */
  const char* color;     /* "#rrggbb"                                          */
  double width;          /* line width in points (FILL: 0)                     */
  int dashed;            /* 1: a dashed line                                   */
  int right;             /* 1: on the panel's right axis                       */
  int alt;               /* 1: an alternative left-axis trace (see above)      */
  double scale;          /* the values are multiplied by it (W -> kW: 1e-3)    */
} ht_plot_trace;

typedef struct ht_plot_panel {
  const char* title;      /* "Temperatures"                                     */
  const char* ylabel;     /* the left axis                                      */
  const char* ylabel_alt; /* the left axis when the alt traces are drawn, or NULL */
  const char* y2label;    /* the right axis, or NULL (none)                     */
  int y2_celsius;         /* 1: the right axis is the left one in degrees C     */
  int y_from_zero;        /* 1: the left axis starts at 0 (see the ranges)      */
  int y_error;            /* 1: a tracking error's axis (see the ranges)        */
  int ntraces;
  const ht_plot_trace* traces;
} ht_plot_panel;

/* The legend's strip of the ranges above. */
#define HT_PLOT_FROM_ZERO_TOP 1.3 /* an axis from 0: to 1.3 x its largest value */
#define HT_PLOT_STRIP_ABOVE 0.1   /* the others: 0.1 x the span above the data */
#define HT_PLOT_STRIP_BELOW 0.22  /*   and 0.22 x below it                    */

/* The panels in figure order (temperatures, tracking error, speeds, valves
 * and heater, hydraulic power); i outside 0..count-1: NULL. */
int ht_plot_panel_count(void);
const ht_plot_panel* ht_plot_panel_at(int i);

/* A shaded window of the figure: [t_on_s, t_off_s) and what it is. */
typedef struct ht_plot_window {
  double t_on_s, t_off_s;
  char label[64];
} ht_plot_window;

/* The window label of an input away from its base value: "heat +4 kW"
 * (Q_in_W), "ram air 9.72 m/s" (v_ram_ms), "ambient 310 K" (T_amb_K,
 * T_ambient_K), else "NAME = VALUE".  Returns out. */
char* ht_plot_window_label(char* out, size_t n, const char* input, double value, double base);

/* The input columns whose windows ht_plot_run shades when it is given none:
 * Q_in_W, v_ram_ms, T_amb_K, T_ambient_K (a bench log's); NULL past them. */
const char* ht_plot_window_input(int i);

/* The windows of a logged input column: the stretches of rows in which v
 * differs from its first value v[0] (NaN rows are skipped), each as a window
 * labelled by ht_plot_window_label; the last lasts to t[n-1].  Returns how
 * many there are, fills up to max (out may be NULL). */
int ht_plot_windows_of(const char* input, const double* t, const double* v, long n,
                       ht_plot_window* out, int max);

/* e_ss and e_max of a tracking error e(t) (n samples): the largest |e| over
 * the last quarter of the time span and after e first reaches 0 (T_e reaches
 * T_ref), as ht_metrics' ess_K and emax_K; NaN when there is none. */
void ht_plot_error_stats(const double* t, const double* e, long n, double* ess, double* emax);

/* What a run's figure says beyond its data.  Every field may be NULL/0. */
typedef struct ht_plot_info {
  const char* scenario;  /* the title: the scenario's name and description,
                            when the CSV has no '# scenario:' header line
                            (else the CSV's file name)                      */
  const char* description; /* added to the title when the CSV's header has
                            no '# description:' line                       */
  const char* params;    /* the parameter set (overlay file, --set list), when
                            the CSV has no '# parameter set:' line (or
                            '# params:' / '# overlay:' and '# set:')        */
  const ht_plot_window* windows; /* the windows to shade (the scenario's     */
  int nwindows;          /*   schedule); have_windows 0: those of the CSV's
                              Q_in_W, v_ram_ms and T_amb_K / T_ambient_K
                              columns (ht_plot_windows_of)                  */
  int have_windows;
} ht_plot_info;

/* Draws the figure of a run from a results CSV or a bench log: any number of
 * '#' lines before the column header (their '# key: value' lines give the
 * title and the parameter set), '#' lines after it are skipped; one panel per
 * ht_plot_panel_at that its columns can draw, stacked on one time axis, the
 * temperatures also in degrees C on the right, the heater power in kW on the
 * valves' right axis, the windows shaded across all panels and labelled in
 * the first, the legends inside their boxes.  Rows past 60 000 are thinned
 * (every N-th row).  Returns as ht_plot (HT_EINVAL: no t_s or T_engine_K
 * column). */
int ht_plot_run(const char* csv_path, const char* out_path, const ht_plot_info* info, char* err,
                size_t errlen);

/* The one gnuplot runner: ht_plot draws through it, and so does every other
 * figure (a sweep's, a program's own).  ht_plot_draw writes out_path's script
 * (its extension replaced by .gp) beside it through the files module: a
 * header of '#' comment lines (every byte outside 0x20..0x7e as '?'), `set
 * terminal` for the extension, `set output ht_out` (the figure's base name
 * unless gnuplot is given another), then what body writes.  It runs gnuplot in
 * the figure's directory with ht_out set to a temporary name, checks the
 * figure is complete and renames it into place; gnuplot's first error line is
 * the message when it fails.  A figure or CSV name with a control byte (a
 * newline) is refused (HT_EINVAL): gnuplot could not be given it intact.
 * body must write every string through ht_quote_gnuplot (hydrotherm_files.h);
 * it returns HT_OK or an error code with err (nothing is drawn).  Returns as
 * ht_plot does. */
typedef struct ht_plot_script {
  const char* csv;         /* the CSV the script reads, or NULL                  */
  const char* who;         /* the header's "(...)": what wrote it (NULL: ht_plot) */
  const char* about;       /* comment lines after the header ('\n'-separated), or NULL */
  const char* terminal[3]; /* gnuplot terminal for .png, .svg and .pdf (NULL: refused) */
  /* data: the CSV's name as the script refers to it (its base name when it
   * sits beside the figure, else its absolute path; "" without a CSV) */
  int (*body)(FILE* g, const char* data, void* ctx, char* err, size_t errlen);
  void* ctx;
} ht_plot_script;
int ht_plot_draw(const char* out_path, const ht_plot_script* s, char* err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
