/* cli.h -- shared pieces of the hydrotherm command-line program.
 *
 * The program uses only the public API (hydrotherm/hydrotherm.h).  Each
 * subcommand is a function cmd_<name>(argc, argv) returning the exit status:
 * CLI_OK (0) success, CLI_FAILED (1) a run failed, CLI_BADINPUT (2) bad input
 * (options, scenario file, parameter values, output path).  Messages go to
 * stderr as one line "hydrotherm: ..."; nothing else calls exit().
 */
#ifndef HT_CLI_H
#define HT_CLI_H

#include <stddef.h>
#include <stdio.h>

#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_studies.h"
#include "cli_opts.h"

enum { CLI_OK = 0, CLI_FAILED = 1, CLI_BADINPUT = 2 };

/* One-line error "hydrotherm: ..." on stderr. */
void cli_error(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
/* A duration for progress lines: "1h02m", "3m05s", "12s" ("?" when not known). */
void cli_format_duration(char* buf, size_t n, double s);

/* Parses a positive integer option value; 0 ok, reports and returns -1. */
int cli_parse_count(const char* opt, const char* text, long lo, long hi, long* out);

/* Nonzero once SIGINT, SIGTERM, SIGHUP, SIGPIPE, SIGALRM or SIGUSR1 arrived
 * (main.c installs the one policy for every command): the run stops and
 * keeps its data.  cli_signal_name: " by SIGHUP" (or "" before a signal). */
int cli_interrupted(void);
const char* cli_signal_name(void);

/* What one scenario run is asked to do. */
typedef struct cli_run_spec {
  const char* yaml_path;   /* scenario file, or NULL for built-in Test 1   */
  const char* params_path; /* parameter overlay after the file, or NULL    */
  const char* const* sets; /* "key=value" overrides, applied in order      */
  int nsets;
  const char* csv_path;   /* results CSV (written via temp + rename), or NULL */
  const char* mat_path;   /* results MAT file (same columns), or NULL     */
  const char* plot_path;  /* the run's figure from the CSV, or NULL       */
  const char* integrator; /* "cvode" | "rkm" | "cpodes", NULL: default     */
  long every;             /* write every n-th controller sample (>= 1)    */
  int quiet;              /* no progress line                             */
  const char* label;      /* prefix of the progress line (may be NULL)    */
  int compress;           /* MAT: zlib (--compress)                       */
  int force;              /* write results over the size limit (--force)  */
  const ht_config* cfg;   /* the configuration already built from the above
                             (make it once: cli_run_make_config), or NULL */
  const char* metrics_path; /* the metrics JSON (--metrics-json), or NULL */
  const ht_config* design; /* the configuration the law is designed on
                             (cli_design_config), or NULL: cfg's */
  const cli_design_opts* design_opts; /* the words it came from, for the
                             outputs' header (NULL: none)                 */
  struct cli_view* view;  /* a started live console (run --view), or NULL   */
  const char* set_opt;    /* the options sets and params_path came from, in
                             errors (NULL: "--set", "--params")             */
  const char* params_opt;
} cli_run_spec;

/* What it gave. */
typedef struct cli_run_result {
  char name[128];    /* scenario name                                */
  double duration_s; /* simulated time asked for                     */
  double t_end_s;    /* simulated time reached                       */
  long rows;         /* CSV rows in the file (after a failed write: the
                        complete rows it keeps)                      */
  long rows_mat;     /* MAT rows in the file (0 when it failed)      */
  int saved[2];      /* the CSV, the MAT file is in place            */
  ht_metrics metrics;
  ht_stats stats;
  double wall_s;    /* wall time of init + run                      */
  int have_metrics; /* metrics and stats are valid                  */
  int plotted;      /* the figure was drawn                         */
  ht_run_result run; /* what the library's run gave                  */
} cli_run_result;

/* Runs one scenario end to end: parse, one library call (ht_run_config into
 * the results, progress and metrics sinks), print.  Returns CLI_OK, CLI_FAILED (solver failure or
 * interrupted: the CSV keeps what was computed) or CLI_BADINPUT (nothing is
 * written).  Errors are printed. */
int cli_run_scenario(const cli_run_spec* spec, cli_run_result* res);

/* Builds the configuration of a spec (scenario, overlay, --set in order);
 * CLI_OK, or CLI_BADINPUT / CLI_FAILED (reported). */
int cli_run_make_config(const cli_run_spec* spec, ht_config** out);

/* What a run's parameters are, for a log header or a figure's title:
 * "thesis bench", then " + --params FILE" and " + --set k=v k=v" as given. */
void cli_param_set(char* out, size_t n, const char* params_path, const char* const* sets,
                   int nsets);

/* Checks "key=value" overrides against a scratch configuration; reports. */
int cli_check_sets(const char* const* sets, int nsets);


/* Writes the metrics of a run as one JSON object (`--metrics-json`). */
void cli_write_metrics_json(FILE* f, const cli_run_result* r, const char* indent);

/* An output file written under a temporary name next to its target and
 * renamed into place by cli_file_commit, so a reader never sees half a file
 * (the library's ht_outfile: hydrotherm_files.h has the rules). */
typedef ht_outfile cli_file;
/* 0 ok; reports and returns -1 (ht_outfile_open: the directory is missing or
 * not writable, the path is a directory, a dangling symlink or an input of
 * this run).  A FIFO or character device is written through. */
int cli_file_open(cli_file* a, const char* path);
/* The same with the option's name for messages and the extensions a regular
 * file must end in ("csv", "yaml yml"; NULL: any). */
int cli_file_open_as(cli_file* a, const char* path, const char* what, const char* exts);
/* Closes and renames; 0 ok, reports and returns -1 (a write failed). */
int cli_file_commit(cli_file* a);
/* Closes and removes the temporary file. */
void cli_file_abort(cli_file* a);

/* 0 when path names a figure ht_plot can draw (.png, .svg, .pdf; no control
 * byte in the name) in a writable directory, and its script FIG.gp can be
 * written beside it; reports and returns -1. */
int cli_check_figure_path(const char* path);
/* The outputs of a study that writes a CSV and may draw its curves (lag,
 * characterize, bode), checked before any run and after the inputs are
 * loaded: --plot needs --csv, the figure (cli_check_figure_path), then the
 * CSV opened into cf ("csv").  0 ok; reports (one line) and returns -1 with
 * nothing created. */
int cli_curves_outputs(const char* cmd, const char* csv, const char* plot, cli_file* cf);
/* Their --plot option (target: a const char*). */
#define CLI_CURVES_PLOT_OPT(var)                                                                \
  {.name = "--plot", .kind = CLI_STR, .target = (var), .arg = "FIG",                            \
   .help = "with --csv: draw its curves to FIG.png|svg|pdf (gnuplot; the script is kept as "   \
           "FIG.gp) (default: no figure)"}
/* An output directory (campaign --out/--plot, calibrate --plot): an existing
 * directory, or a new one in a writable directory, made here (*made = 1).
 * 0 ok; reports (`opt 'DIR': ...`) and returns -1, nothing made. */
int cli_out_dir(const char* opt, const char* dir, int* made);

/* 0 when path can take an output file (ht_output_resolve: a new or regular
 * file in a writable directory, a symlink to one, or with allow_stream a FIFO
 * or character device); reports, -1. */
int cli_output_ok(const char* path, int allow_stream);

/* 0 when the directory of path exists and is writable; reports, -1. */
int cli_dir_writable(const char* path);

/* Subcommands: each is listed in the command table of main.c. */
int cmd_run(int argc, char** argv);
int cmd_campaign(int argc, char** argv);
int cmd_params(int argc, char** argv);
int cmd_plot(int argc, char** argv);
/* Draws a CSV's curves against its first column (lag sweeps, characterize);
 * prints what it wrote, 0 ok, else one error line and 1. */
int cli_plot_curves(const char* csv, const char* fig);
int cli_radiator(int argc, char** argv);
int cli_bench(int argc, char** argv);
int cli_virtual_bench(int argc, char** argv);
int cmd_lag(int argc, char** argv);
int cmd_characterize(int argc, char** argv);
int cmd_sweep(int argc, char** argv);
int cmd_calibrate(int argc, char** argv);

/*------------------------------------------------ independent runs in parallel */
#define CLI_MAX_JOBS HT_MAX_JOBS
/* The machine's online cores (the --jobs default), 1..CLI_MAX_JOBS. */
int cli_default_jobs(void);
/* Parses a --jobs value (1..CLI_MAX_JOBS); 0 ok, reports and returns -1. */
int cli_parse_jobs(const char* text, int* jobs);

/* What cli_pool_run does with items 0..n-1.  work(i) runs on a worker thread
 * and must touch only item i's data.  done(i) is called as each item
 * finishes, in completion order, and emit(i) in item order as soon as i and
 * every item before it are done; both one at a time (under the pool's lock).
 * Either returning nonzero stops handing out items (those running finish and
 * are not emitted).  next, when given, hands out the items instead of 0..n-1
 * in order (-1: no more; under the lock) and emit is not called. */
typedef struct cli_pool_ops {
  void (*work)(long i, void* ctx);
  int (*done)(long i, void* ctx);
  int (*emit)(long i, void* ctx);
  long (*next)(void* ctx);
} cli_pool_ops;
/* Runs the items on `jobs` threads (1: on the calling thread); an interrupt
 * (SIGINT/SIGTERM) stops handing out items.  Returns the number emitted. */
long cli_pool_run(long n, int jobs, const cli_pool_ops* ops, void* ctx);
/* A studies' stop hook: cli_interrupted(). */
int cli_stop(void* user);
/* The exit status of a library code: HT_OK 0; bad input (HT_EINVAL, HT_EPARSE,
 * HT_EFILE, HT_ENOTFOUND) 2; anything else 1. */
int cli_status_of(int code);
/* A study's failed point (its status and message, NULL: none): the message
 * on stderr; *(int*)bad set when the status is bad input. */
void cli_study_error(int status, const char* msg, void* bad);
/* Silences cli_error (MPI ranks other than 0 report through rank 0). */
void cli_error_mute(int mute);

/* linearize / bode: where the operating point is and what the model holds. */
struct ht_linear;
typedef struct cli_lin_spec {
  const char* yaml_path;   /* scenario, or NULL (built-in Test 1)            */
  const char* params_path; /* --params overlay, or NULL                      */
  const char** sets;       /* --set overrides                                */
  int nsets;
  int steady;              /* --steady: open loop to rest                    */
  int have_at_time;
  double at_time_s;        /* --at-time                                      */
  double t_max_s;          /* --steady gives up here                         */
  const char* inputs[64];
  int ninputs;             /* 0: the default inputs                          */
  const char* outputs[64];
  int noutputs;            /* 0: the default outputs                         */
  cli_design_opts design;  /* --design-params, --design-set: the law that runs
                              the plant to --at-time designed apart          */
} cli_lin_spec;
/* Builds the scenario, finds the operating point, linearizes (reported). */
int cli_lin_point(const cli_lin_spec* s, struct ht_linear* L);
/* The operating-point options linearize and bode share (at_time_s starts as
 * NAN: cli_lin_finish sets have_at_time and 0). */
#define CLI_LIN_POINT_OPTS(s)                                                                   \
  {.name = "--at-time", .kind = CLI_NUM, .target = &(s)->at_time_s, .arg = "S", .lo = 0,        \
   .hi = INFINITY, .help = "linearize at time S of the scenario's run (default: 0)"},           \
  {.name = "--steady", .kind = CLI_FLAG, .target = &(s)->steady,                                \
   .help = "run it open loop (control=1, its fixed commands) until the plant is at rest (the "  \
           "integrator to rest) and linearize there"},                                         \
  {.name = "--t-max", .kind = CLI_NUM, .target = &(s)->t_max_s, .arg = "S", .lo = 1e-9,         \
   .hi = INFINITY, .help = "--steady gives up after S s (default: 20000)"}
void cli_lin_finish(cli_lin_spec* s);
int cmd_linearize(int argc, char** argv);
int cmd_bode(int argc, char** argv);
int cmd_margins(int argc, char** argv); /* cli_margins.c */

#endif
