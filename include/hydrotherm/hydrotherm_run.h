/* hydrotherm_run.h -- one run of a scenario into sinks: the run path every
 * front-end takes (`hydrotherm run`, the campaign, a Python or FMU front-end).
 * Included by hydrotherm.h.
 *
 * A run hands rows to sinks.  A row is one sample of the world under a fixed
 * list of columns, the same for every run (ht_run_columns_of): t_s,
 * T_engine_K, T_radiator_K, T_ref_K, fan_rpm, pump_rpm, p_load_fan_Pa,
 * p_load_pump_Pa, q_fan_m3s, q_pump_m3s, power_W (power_fan_W + power_pump_W
 * when the world has no power_W), u_fan_V, u_pump_V, Q_in_W, then every other
 * signal of the world in its order.
 *
 * A sink is a content pointer and an ops table:
 *   begin(columns)  once, before the first row; may refuse the run (nothing
 *                   is written then) or warn (a positive return: the message
 *                   goes to the run's warn hook and the run goes on);
 *   row(values)     one row of ncol doubles; a negative return stops the
 *                   run at this row with the sink's message, a positive one
 *                   stops it as the stop hook does (no error);
 *   end(result)     once, after the last row, whatever happened (a sink whose
 *                   begin failed gets no end); its error is the sink's own
 *                   (ht_sink_errmsg) and also fails the run.
 * Each sink takes every n-th controller sample (its own `every`, or the run's)
 * counted from t = 0, and, with final_row set, the state the run ended in when
 * that is not the last row it took (a run shorter than a period, a duration
 * that is not a multiple of it, `every`, a stop between taken samples).  Rows
 * = ceil(samples / every) + (1 when the final state is new).
 *
 * Threads and ownership.  ht_run_* call begin, row and end on the calling
 * thread (the simulation's), in sink order.  A CSV results sink
 * (ht_sink_results) formats on its own writer thread: row() copies the values
 * into a fixed block of a bounded queue (it waits when the queue is full, so
 * memory stays bounded); the writer thread formats the rows and writes them
 * (so does an uncompressed MAT sink; a compressed one copies a row into its
 * columns in memory in row() unless told to use the thread too).  A failed write on the writer thread stops the run at the next row
 * with the writer's message; every row queued before end() is written, so an
 * interrupted run keeps its rows.  A sink is created by its ht_sink_* function
 * and freed by ht_sink_free; a run borrows it.  One sink serves one run at a
 * time; runs on separate worlds, with their own sinks, may go on in parallel.
 */
#ifndef HYDROTHERM_RUN_H
#define HYDROTHERM_RUN_H

#include <stddef.h>
#include <stdio.h>

#include "hydrotherm/hydrotherm_base.h"
#include "hydrotherm/hydrotherm_config.h"
#include "hydrotherm/hydrotherm_files.h" /* ht_run_meta */
#include "hydrotherm/hydrotherm_world.h"

#ifdef __cplusplus
extern "C" {
#endif

/*------------------------------------------------------------------------------
 * What a sink is told
 *----------------------------------------------------------------------------*/
typedef struct ht_run_columns {
  int ncol;                  /* number of columns                            */
  const char* const* names;  /* column names (ncol)                          */
  const char* const* units;  /* column units (ncol)                          */
  const char* scenario;      /* the scenario's name (or NULL)                */
  double duration_s;         /* the time the run is asked to reach           */
  double period_s;           /* controller period (0: not known)             */
  long every;                /* this sink takes every n-th sample            */
  const ht_run_meta* meta;   /* what the outputs say about the run (never
                                NULL; valid during the run)                  */
  const ht_config* config;   /* the run's configuration, or NULL (ht_run_world);
                                valid during the run                          */
} ht_run_columns;

/* What a run gave; handed to every sink's end. */
typedef struct ht_run_result {
  int status;            /* HT_OK, or the code of the first failure          */
  int started;           /* nonzero once the world was running: a failure
                            before (0) wrote nothing                          */
  int stopped;           /* the stop hook ended the run (status stays HT_OK) */
  int failed_sink;       /* the sink whose row or end failed first (-1: none) */
  double duration_s;     /* simulated time asked for                         */
  double t_end_s;        /* simulated time reached                           */
  double wall_s;         /* wall time of init + run (ht_monotonic_s)         */
  long samples;          /* controller samples seen (t = 0 included)         */
  int have_metrics;      /* metrics and stats are valid                      */
  ht_metrics metrics;
  ht_stats stats;
  char name[128];        /* the scenario's name                              */
  char err[1024];        /* one line on failure ("" otherwise)               */
  ht_run_meta meta;      /* what the outputs said about the run              */
} ht_run_result;

/*------------------------------------------------------------------------------
 * Sinks
 *----------------------------------------------------------------------------*/
/* The callbacks of a sink: HT_OK (0), a positive code (begin: a warning in
 * err, the run goes on; row: stop without an error) or a negative code with
 * the message in err. */
typedef struct ht_sink_ops {
  int (*begin)(void* content, const ht_run_columns* c, char* err, size_t errlen);
  int (*row)(void* content, const double* values, char* err, size_t errlen);
  int (*end)(void* content, const ht_run_result* r, char* err, size_t errlen);
  void (*free)(void* content); /* frees content (NULL: nothing to free)     */
} ht_sink_ops;

typedef struct ht_sink ht_sink;

/* A sink of the caller's own: ops (static, borrowed) on content (owned by
 * the sink once ops->free is given).  every: the samples it takes (0: the
 * run's); final_row: it also takes the end state.  NULL: out of memory. */
ht_sink* ht_sink_create(const ht_sink_ops* ops, void* content, long every, int final_row);
/* Frees the sink and its content; NULLs *s. */
void ht_sink_free(ht_sink** s);
/* The sink's last error ("" none) and the rows it took. */
const char* ht_sink_errmsg(const ht_sink* s);
long ht_sink_rows(const ht_sink* s);

/* A results file, CSV or MAT by its name (ht_results_format_of), through the
 * ht_results writer (hydrotherm_results.h: its contract on temporary files,
 * streams and complete rows holds).  The file is opened at begin, which also
 * refuses a file that would pass 2 GB (rows x columns x 11 bytes for a CSV,
 * 8 for a MAT) naming the --every that fits, or with force warns about it. */
typedef struct ht_sink_results_options {
  int compress;   /* MAT: zlib                                              */
  int force;      /* write over the size limit (a warning)                  */
  int threaded;   /* 1: rows go through a writer thread; 0: written in row;
                     HT_SINK_THREAD_AUTO (the default): a CSV and an
                     uncompressed MAT file on a writer thread (formatting,
                     and the MAT file's transposing and pwrite, are what a
                     row costs), a compressed MAT file in row (its row is a
                     copy into the columns in memory, no dearer than the copy
                     into the queue)                                        */
  long every;     /* 0: the run's                                           */
} ht_sink_results_options;
#define HT_SINK_THREAD_AUTO (-1)
#define HT_SINK_RESULTS_OPTIONS_INIT                                                         \
  {.compress = 0, .force = 0, .threaded = HT_SINK_THREAD_AUTO, .every = 0}
ht_sink* ht_sink_results(const char* path, const ht_sink_results_options* o);
/* After end: the complete rows the file holds (a CSV whose write failed: those
 * it keeps; a MAT file that failed: 0) and whether it is in place. */
long ht_sink_results_saved(const ht_sink* s);
int ht_sink_results_in_place(const ht_sink* s);
/* The size limit of ht_sink_results, in bytes. */
#define HT_RESULTS_LIMIT_BYTES 2e9

/* Progress: fn(t_s, fraction of duration_s, real-time factor, final, user)
 * on the simulation thread, at most every interval_s of wall time, once the run
 * has taken delay_s; and once with final = 1 at the end.  It samples every
 * 256th controller sample. */
typedef void (*ht_progress_fn)(double t_s, double fraction, double rtf, int final, void* user);
ht_sink* ht_sink_progress(ht_progress_fn fn, void* user, double interval_s, double delay_s);

/* The live samples (a bench view, a Python front-end): fn(columns, values,
 * user) on the simulation thread for every n-th sample.  Its cost is the
 * run's: fn must return quickly (copy the values into a buffer the viewer
 * reads at its own pace and drop what it cannot show; never block on I/O or
 * a lock the viewer holds for long).  values are valid during the call only.
 * Nonzero from fn stops the run (as the stop hook does, without an error). */
typedef int (*ht_live_fn)(const ht_run_columns* c, const double* values, void* user);
ht_sink* ht_sink_live(ht_live_fn fn, void* user, long every);

/* The metrics at the end: written as the JSON object of
 * ht_run_write_metrics_json to path (through ht_outfile: renamed into place),
 * whatever the run's status, with "meta" (the run's ht_run_meta) and
 * "params" (the keys whose values differ from the defaults of the key table,
 * ht_key_at, name: value) when the run had a configuration. */
ht_sink* ht_sink_metrics(const char* path);

/* The run's metrics, the one list: X(name, unit, description) for the
 * numbers of ht_metrics, then the solver counts of ht_stats and the rotor
 * flag (integers).  The metrics JSON, the Python package's Metrics.units and
 * docs/outputs.md are made from it. */
#define HT_RUN_METRICS(X)                                                              \
  X(ess_K, "K", "steady-state error: max |T_e - T_ref| over the last quarter")        \
  X(emax_K, "K", "max |T_e - T_ref| after T_e first reaches T_ref")                   \
  X(pavg_W, "W", "average hydraulic power, (1/T) integral of P_L Q_L dt")            \
  X(t_reach_s, "s", "when T_e first reached T_ref (-1: never)")                       \
  X(E_in_J, "J", "heat input, integral of Q_in dt")                                   \
  X(E_air_J, "J", "heat to the air, integral")                                        \
  X(E_out_J, "J", "heat out, integral of Q_out dt")                                   \
  X(E_stored_J, "J", "change of sum C T over the run")
#define HT_RUN_COUNTS(X)                                                               \
  X(steps, "-", "integrator steps")                                                   \
  X(rhs_evals, "-", "right-hand-side evaluations")                                    \
  X(jac_evals, "-", "Jacobian evaluations")                                           \
  X(events, "-", "discontinuities handled (valve switches, input steps)")             \
  X(err_test_fails, "-", "error-test failures")                                       \
  X(nonlin_fails, "-", "nonlinear-solver failures")                                   \
  X(reinits, "-", "integrator restarts")                                              \
  X(reversed, "-", "1: a rotor turned backwards at a sample")

/* The metrics object: name, duration_s, t_end_s, the HT_RUN_METRICS (null
 * where there are no metrics), the HT_RUN_COUNTS, wall_s, then "units" (every
 * number's unit, from the lists) and "meta" (r->meta's fields); indent before
 * every line but the first. */
void ht_run_write_metrics_json(FILE* f, const ht_run_result* r, const char* indent);

/*------------------------------------------------------------------------------
 * Runs
 *----------------------------------------------------------------------------*/
typedef struct ht_run_spec {
  const char* name;          /* the scenario's name (NULL: ht_config_name)   */
  const char* where;         /* what messages name ("built-in Test 1", a path) */
  const char* integrator;    /* cvode (NULL) | rkm | cpodes                   */
  long every;                /* sinks take every n-th sample (default 1)      */
  int (*stop)(void* user);   /* polled at every sample; nonzero stops (results
                                so far are kept, status HT_OK, stopped = 1)  */
  void (*warn)(const char* msg, void* user); /* warnings (NULL: dropped)      */
  void* user;
  const ht_config* design;   /* the configuration the law is designed on (NULL:
                                the run's own; ht_design_options.design)   */
  const ht_run_meta* meta;   /* the front-end's part of the outputs' header
                                (ht_run_meta_inputs: the files, --set; NULL:
                                none); the run fills in the rest (scenario,
                                integrator, tolerances, controller, period,
                                duration) and hands it to every sink           */
} ht_run_spec;
#define HT_RUN_SPEC_INIT {.where = NULL, .integrator = NULL, .every = 1}

/* The columns of a world (the list above): names and units point into the
 * world or static strings; src[k] is the signal index or one of
 * HT_RUN_COL_*.  Returns ncol, or a negative code (out of memory). *names,
 * *units and *src are malloc'd (free them).  A column the world cannot give
 * is NaN, and warn (may be NULL) is told. */
enum { HT_RUN_COL_TIME = -1, HT_RUN_COL_POWER_SUM = -2, HT_RUN_COL_NAN = -3 };
int ht_run_columns_of(const ht_world* w, const char*** names, const char*** units, int** src,
                      void (*warn)(const char* msg, void* user), void* user);

/* The run options of scenario c: the defaults, then its keys rtol,
 * atol_scale and reinit_du_V, and integrator (cvode (NULL) | rkm | cpodes).
 * HT_OK, or HT_EINVAL with err (an unknown integrator). */
int ht_run_options_of(const ht_config* c, const char* integrator, ht_run_options* o, char* err,
                      size_t errlen);

/* The run's part of an outputs' header that the configuration and the run
 * options give: the integrator, the tolerances and the law's name (what
 * ht_run_config adds to the front-end's ht_run_meta; a study running a world
 * of c through ht_run_world adds it so). */
void ht_run_meta_config(ht_run_meta* m, const ht_config* c, const ht_run_options* opts);

/* Runs scenario c to its duration_s: the world of ht_scenario_build (the law
 * the scenario names, designed now; the stop hook also ends a design), the
 * run options from its keys rtol, atol_scale and reinit_du_V and the spec's
 * integrator, then ht_world_init and ht_world_run into the n sinks.  Returns
 * r->status: HT_OK (also when stopped), or the first failure with r->err
 * naming it (the sink's own message and the time the run stopped at, the
 * solver's time, step and component).  r->started says whether anything ran
 * (a failure before: bad input, nothing written). */
int ht_run_config(const ht_config* c, const ht_run_spec* spec, ht_sink* const* sinks, int n,
                  ht_run_result* r);

/* The same on a world the caller built and initialized (ht_world_init): runs
 * it from its current time to duration_s.  The world is the caller's. */
int ht_run_world(ht_world* w, double duration_s, double period_s, const ht_run_spec* spec,
                 ht_sink* const* sinks, int n, ht_run_result* r);

/*------------------------------------------------------------------------------
 * A run's figure
 *----------------------------------------------------------------------------*/
/* The disturbance windows of scenario c (ht_config_disturbances) as a
 * figure's shaded windows, labelled by ht_plot_window_label.  Returns how many
 * there are; fills up to n. */
struct ht_plot_window; /* hydrotherm_results.h */
int ht_run_plot_windows(const ht_config* c, struct ht_plot_window* out, int n);

/* ht_plot_run with what scenario c knows: its name and description for the
 * title (when the CSV's header has none), its disturbance windows shaded
 * (c NULL: those of the CSV's columns); params: the parameter set shown
 * ("thesis bench + --params fit.yaml + --set K_P=2"), or NULL. */
int ht_run_plot(const char* csv_path, const char* out_path, const ht_config* c,
                const char* params, char* err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
