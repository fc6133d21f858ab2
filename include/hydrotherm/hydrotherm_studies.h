/* hydrotherm_studies.h -- the thesis studies as library functions: the
 * fan/pump inertia lag of Figure 3.6, the speed characterization of Figure 3.5,
 * and the campaign of Tables 4.3/4.4 with the thesis's measured values.
 *
 * Options and results are plain structs; each options struct has an _INIT
 * macro with the defaults (designated initializers), e.g.
 *     ht_lag_options o = HT_LAG_OPTIONS_INIT;  o.pump = 1;
 * Errors are one line in the caller's err buffer (errlen bytes); the functions
 * return HT_OK, HT_EINVAL / HT_EPARSE (bad input: nothing was run) or the code
 * of the failure.  Several runs go to worker threads (jobs); results are
 * handed to the progress callbacks in item order, one at a time, so what a
 * caller prints is the same for every jobs, bit for bit.  stop(user) is asked
 * between samples and items: nonzero stops (an interrupt).
 *
 * Every run is built from a configuration in this order: the defaults (or a
 * copy of base), the study's own set-up (for the campaign: the scenario file),
 * the parameter overlay params_path (a YAML file of `params: {key: value}`,
 * NULL: none), then the "key=value" overrides sets[0..nsets-1].
 */
#ifndef HYDROTHERM_STUDIES_H
#define HYDROTHERM_STUDIES_H

#include <stddef.h>
#include <stdio.h>

#include "hydrotherm/hydrotherm_config.h"
#include "hydrotherm/hydrotherm_world.h"

#ifdef __cplusplus
extern "C" {
#endif

/*------------------------------------------------ independent items on threads */
#define HT_MAX_JOBS 256
/* The machine's online cores (a default for jobs), 1..HT_MAX_JOBS. */
int ht_default_jobs(void);

/* What ht_pool_run does with items 0..n-1.  work(i) runs on a worker thread
 * and must touch only item i's data.  done(i) is called as each item
 * finishes, in completion order, and emit(i) in item order as soon as i and
 * every item before it are done; both one at a time (under the pool's lock).
 * Either returning nonzero stops handing out items (those running finish and
 * are not emitted).  next, when given, hands out the items instead of 0..n-1
 * in order (-1: no more; under the lock) and emit is not called.  stop, when
 * given, is asked before each item is handed out: nonzero stops. */
typedef struct ht_pool_ops {
  void (*work)(long i, void* ctx);
  int (*done)(long i, void* ctx);
  int (*emit)(long i, void* ctx);
  long (*next)(void* ctx);
  int (*stop)(void* ctx);
} ht_pool_ops;
/* Runs the items on `jobs` threads (1: on the calling thread).  Returns the
 * number emitted, -1 out of memory. */
long ht_pool_run(long n, int jobs, const ht_pool_ops* ops, void* ctx);

/*------------------------------------------------ lag (Figure 3.6) */
/* The thesis bench open loop (control = 1, servo valves unless valve=1 is
 * set), the chosen actuator's command offset + amp sin(2 pi f t), the other's
 * 0 V, supplies 6890 kPa (fan) and 3450 kPa (pump), no heat; the controller
 * period is 1/(1000 f).  After each period the Fourier coefficient of the
 * rotor speed at f is taken; at periodic steady state (two periods agree to
 * 1e-5) the lag of the fundamental behind the continuous sine is reported. */
typedef struct ht_lag_options {
  int pump;                /* 0 fan, 1 pump                                    */
  double offset_V, amp_V, freq_Hz;
  double t_max_s;          /* give up on periodic steady state here            */
  const ht_config* base;   /* start from a copy of it (NULL: the defaults)     */
  const char* params_path; /* parameter overlay after the set-up, or NULL      */
  const char* const* sets; /* "key=value", applied last                        */
  int nsets;
  const char* extra_key;   /* a further key = extra after the sets (sweeps)    */
  double extra;
  int (*stop)(void* user);
  void* user;
} ht_lag_options;
#define HT_LAG_OPTIONS_INIT \
  {.pump = 0, .offset_V = 5.0, .amp_V = 3.0, .freq_Hz = 1.0, .t_max_s = 600.0}
/* The same defaults from a call (for front-ends in languages without C's
 * designated initializers: C++, Python). */
void ht_lag_options_default(ht_lag_options* o);
/* The thesis's measured lags (Figure 3.6) [s]. */
#define HT_LAG_THESIS_FAN_S 0.23
#define HT_LAG_THESIS_PUMP_S 0.08

typedef struct ht_lag_result {
  double lag_s, phase_deg, amplitude_rpm, mean_rpm;
  double t_end_s; /* simulated time used                    */
  int periods;    /* periods run                            */
  int converged;  /* periodic steady state reached          */
} ht_lag_result;

/* Checks the options (commands inside 0..10 V, the keys and overrides) and
 * builds the configuration of a lag run; the caller frees it.  HT_OK or
 * HT_EINVAL / HT_EPARSE with err. */
int ht_lag_config(const ht_lag_options* o, ht_config** out, char* err, size_t errlen);
/* The operating point of the set-up's linear model (bode): the same set-up
 * with the command held at offset_V (no sine, amp_V, freq_Hz and t_max_s
 * unused) and no heat loss (Q_out_W = 0: the thermal side, which plays no
 * part in the rotors' response, comes to rest with the fan off), then
 * params_path, the sets and extra_key.  The caller frees it. */
int ht_lag_rest_config(const ht_lag_options* o, ht_config** out, char* err, size_t errlen);
/* One lag measurement.  HT_OK (r->converged says whether periodic steady
 * state was reached), HT_EINVAL (bad input, or t_max_s holds no complete
 * period), HT_ESOLVER etc. (the run failed), or HT_ESTATE when stop asked. */
int ht_lag_run(const ht_lag_options* o, ht_lag_result* r, char* err, size_t errlen);

enum { HT_LAG_SWEEP_J = 1, HT_LAG_SWEEP_FREQ = 2 };
#define HT_LAG_MAX_SWEEP 64
/* The default values of a sweep: J (the actuator's model inertia, 1e-3, 1e-2,
 * 0.05, the fan assembly 1/2 M R^2, 0.3 kg m^2) or f (0.1 ... 5 Hz).  Returns
 * their number (<= max), or a negative code with err. */
int ht_lag_sweep_defaults(const ht_lag_options* o, int what, double* values, int max, char* err,
                          size_t errlen);
/* One value of a sweep, as handed to the progress callback. */
typedef struct ht_lag_point {
  double value;        /* J [kg m^2] or f [Hz]                         */
  int status;          /* HT_OK or the code of ht_lag_run               */
  ht_lag_result r;
  char err[512];       /* the message when status != HT_OK             */
} ht_lag_point;
typedef struct ht_lag_sweep_options {
  ht_lag_options lag;  /* the run; a J sweep of the fan sets
                          fan_assembly_inertia = 0 before the sets       */
  int what;            /* HT_LAG_SWEEP_J or HT_LAG_SWEEP_FREQ           */
  const double* values;
  int nvalues;         /* 1..HT_LAG_MAX_SWEEP                            */
  int jobs;            /* threads (<= 1: the calling thread)             */
  /* in value order; nonzero stops the sweep */
  int (*progress)(const ht_lag_point* p, void* user);
  void* user;
} ht_lag_sweep_options;
#define HT_LAG_SWEEP_OPTIONS_INIT {.lag = HT_LAG_OPTIONS_INIT, .what = HT_LAG_SWEEP_J, .jobs = 1}
/* Runs the sweep; points[0..nvalues-1] get the results.  Returns the number
 * of points run and handed on, or HT_ENOMEM. */
int ht_lag_sweep(const ht_lag_sweep_options* o, ht_lag_point* points);
/* A sweep's values from the program's words: up to max positive numbers
 * separated by commas ("0.001,0.01,0.3"); opt names the option in err.
 * Returns their number, or HT_EINVAL with err. */
int ht_lag_parse_values(const char* opt, const char* text, double* values, int max, char* err, size_t errlen);
/* A sweep's CSV table: the header (J_kgm2 or freq_Hz, lag_s, phase_deg,
 * amplitude_rpm, mean_rpm) and one row per point, as they come. */
void ht_lag_csv_header(FILE* f, int what);
void ht_lag_csv_row(FILE* f, const ht_lag_point* p);

/* The study as a program runs it: one run, or a sweep of J or f.  Checked
 * first (ht_lag_study_check: the set-up and overrides; a sweep's default
 * values when it gives none), then run (ht_lag_study_run): one run's report
 * on out (the command, the lag, the amplitude, whether periodic steady state
 * was reached, the thesis's lag), or the sweep's table on out as its points
 * come (the command, then a row per value: lag_s, phase_deg, amplitude_rpm,
 * mean_rpm; '-' for a run that failed, "(not periodic yet)" for one that did
 * not reach periodic steady state) and its CSV on csv (ht_lag_csv_header and
 * _row); each failed point's message handed to error as it comes. */
typedef struct ht_lag_study {
  ht_lag_options lag;
  int what;                 /* 0: one run; HT_LAG_SWEEP_J or HT_LAG_SWEEP_FREQ */
  double values[HT_LAG_MAX_SWEEP]; /* a sweep's values (nvalues 0: the defaults) */
  int nvalues;
  int jobs;                 /* a sweep's threads                               */
  FILE* out;                /* the report or the table (NULL: none)            */
  FILE* csv;                /* a sweep's CSV table (NULL: none)                */
  void (*error)(int status, const char* msg, void* user);
  void* user;
} ht_lag_study;
typedef struct ht_lag_study_result {
  ht_lag_result one;        /* one run's result                                */
  int failed;               /* a sweep: a run failed or did not reach periodic
                               steady state                                    */
} ht_lag_study_result;
int ht_lag_study_check(ht_lag_study* s, char* err, size_t errlen);
/* HT_OK, or one run's code (err says why: nothing printed), or HT_ENOMEM. */
int ht_lag_study_run(const ht_lag_study* s, ht_lag_study_result* r, char* err, size_t errlen);

/*------------------------------------------------ frequency response (bode) */
/* One frequency of a linear model's response (hydrotherm_linear.h). */
typedef struct ht_bode_point {
  double freq_Hz;
  double magnitude;    /* |G(j w)|, output units per input unit              */
  double magnitude_dB; /* 20 log10 |G|                                       */
  double phase_deg;    /* arg G, unwrapped from the first frequency on       */
  double lag_s;        /* -phase / w                                         */
} ht_bode_point;
/* n frequencies log-spaced from a to b Hz (n = 1: a) into f. */
void ht_bode_freqs(double a_Hz, double b_Hz, int n, double* f);
/* The response of input iu on output iy of l at freq_Hz[0..n-1] into pts.
 * Returns the number of points computed: n, or fewer with err naming the
 * frequency where (j w I - A) is singular. */
struct ht_linear;
int ht_bode_response(const struct ht_linear* l, int iu, int iy, const double* freq_Hz, int n,
                     ht_bode_point* pts, char* err, size_t errlen);

/*------------------------------------------------ characterization (Figure 3.5) */
/* Steady speed against spool position x/x_max = i/(points-1) for each supply
 * pressure: open-loop runs (control = 1) with the actuator's command at
 * 10 V x/x_max, the other's at 0 V, no heat, a 10 ms period, each run until
 * the speed over the last second changed by less than 1e-4 rpm (at most
 * t_max_s).  The swept supply pressure is set after the sets. */
#define HT_CHAR_MAX_SUPPLY 16
#define HT_CHAR_MAX_POINTS 201
typedef struct ht_char_point {
  long i;            /* spool position index                              */
  int j;             /* supply pressure index                             */
  double x;          /* x/x_max                                           */
  double supply_Pa;
  double rpm;        /* speed at the end of the run                       */
  double p_load_Pa;  /* load pressure then                                */
  int steady;        /* settled within t_max_s                            */
  int status;        /* HT_OK or the code of the failure                  */
  const char* err;   /* its message (valid during the callback)           */
} ht_char_point;
typedef struct ht_char_options {
  int pump;                /* 0 fan, 1 pump                                    */
  const double* supply_Pa; /* NULL: fan 3450, 5170, 6890 kPa; pump 1720, 3450,
                              5170 kPa (Figure 3.5)                            */
  int nsupply;
  long points;             /* spool positions 0..1, 2..HT_CHAR_MAX_POINTS      */
  double t_max_s;          /* longest run per point (>= 3 s)                   */
  const ht_config* base;
  const char* params_path;
  const char* const* sets;
  int nsets;
  int jobs;
  /* in grid order (position i, pressure j); nonzero stops */
  int (*progress)(const ht_char_point* p, void* user);
  int (*stop)(void* user);
  void* user;
} ht_char_options;
#define HT_CHAR_OPTIONS_INIT {.pump = 0, .points = 11, .t_max_s = 300.0, .jobs = 1}
/* The supply pressures of o (its own or the defaults) into P; their number. */
int ht_char_supplies(const ht_char_options* o, double P[HT_CHAR_MAX_SUPPLY]);
/* Checks the options and the overrides; HT_OK or HT_EINVAL / HT_EPARSE with err. */
int ht_char_check(const ht_char_options* o, char* err, size_t errlen);
/* Runs the grid; points[i * nsupply + j] get the results (points x nsupply
 * entries).  Returns the number of points run and handed on, or a negative
 * code with err (bad options: nothing was run). */
long ht_characterize(const ht_char_options* o, ht_char_point* points, char* err, size_t errlen);
/* Supply pressures from the program's words: up to HT_CHAR_MAX_SUPPLY
 * pressures in kPa (0-100000), comma separated, into P in Pa.  Returns their
 * number, or HT_EINVAL with err. */
int ht_char_parse_supplies(const char* text, double P[HT_CHAR_MAX_SUPPLY], char* err, size_t errlen);
/* The grid of ht_characterize as a CSV table: x_over_xmax, then rpm_<P>kPa
 * and p_load_<P>kPa_Pa per supply pressure, one row per spool position. */
void ht_char_write_csv(FILE* f, const ht_char_options* o, const ht_char_point* points);
/* The study as a program runs it (after ht_char_check): the grid with its
 * table on out (the title, a column per supply pressure, a row per spool
 * position as it comes, a speed that did not settle marked '?'), stopping
 * after the row of the first point that failed or did not settle; each
 * failure's message handed to error (its status, NULL: none); then, when
 * the grid ran, the CSV on csv (ht_char_write_csv; NULL: none).  o's progress and user are the
 * study's own.  *failed says whether a point failed or did not settle.
 * Returns the points run, or a negative code with err. */
long ht_char_study(const ht_char_options* o, FILE* out, FILE* csv,
                   void (*error)(int status, const char* msg, void* user), void* user,
                   ht_char_point* points, int* failed, char* err, size_t errlen);

/*------------------------------------------------ campaign (Tables 4.3, 4.4) */
/* The thesis tests and the bench's measured results: tests 1-10 servo valves
 * (Table 4.3), 11-20 the same profiles on solenoid poppet valves (Table 4.4). */
#define HT_THESIS_TESTS 20
typedef struct ht_thesis_test {
  int no;        /* 1..20                                             */
  int poppet;    /* 0 servo valves (Table 4.3), 1 poppet (Table 4.4)  */
  int sine;      /* 1: 322 + 1.11 sin(2 pi t/300) K, 0: fixed 322 K   */
  double Q_kW;   /* base heat input                                   */
  int heat;      /* +4 kW heat disturbance                            */
  int ram;       /* 35 kph ram-air disturbance                        */
  double ess_K, emax_K, pavg_W; /* measured on the bench             */
} ht_thesis_test;
/* The 20 rows, in test order. */
const ht_thesis_test* ht_thesis_tests(void);
/* Test no (1..20), or NULL. */
const ht_thesis_test* ht_thesis_test_find(int no);
/* Parses a test list ("1-10", "2,4,6", "1-3,19"; NULL: by valves, "servo"
 * 1-10, "poppet" 11-20, "all" 1-20) into want[1..HT_THESIS_TESTS]. */
int ht_campaign_select(const char* tests, const char* valves, int want[HT_THESIS_TESTS + 1],
                       char* err, size_t errlen);

/* One test of a campaign. */
typedef struct ht_campaign_item {
  const ht_thesis_test* test;
  char yaml[4160];     /* examples_dir/testNN.yaml                         */
  int status;          /* HT_OK or the code of the failure                 */
  int have_metrics;
  ht_metrics metrics;
  double wall_s;
  char err[512];       /* the default runner's message on failure          */
} ht_campaign_item;
typedef struct ht_campaign_options {
  const char* examples_dir;     /* where testNN.yaml are (required)          */
  const int* want;              /* want[1..HT_THESIS_TESTS] (ht_campaign_select) */
  const char* params_path;
  const char* const* sets;
  int nsets;
  const char* integrator;       /* cvode (NULL) | rkm | cpodes               */
  int jobs;
  /* runs one test on a worker thread (item index k, the item to fill:
   * status, metrics, have_metrics, wall_s).  NULL: the library's runner
   * (the scenario's built-in law; no files). */
  void (*run)(long k, ht_campaign_item* item, void* user);
  /* in test order; nonzero stops */
  int (*progress)(long k, const ht_campaign_item* item, void* user);
  int (*stop)(void* user);
  void* user;
} ht_campaign_options;
#define HT_CAMPAIGN_OPTIONS_INIT {.examples_dir = NULL, .jobs = 1}
/* The tests wanted, in order, with their scenario paths: fills items (room for
 * HT_THESIS_TESTS) and returns their number, after loading every scenario
 * with the overlay and the sets; a negative code with err (bad input). */
int ht_campaign_prepare(const ht_campaign_options* o, ht_campaign_item* items, char* err,
                        size_t errlen);
/* Runs the n items of ht_campaign_prepare; returns the number handed on. */
long ht_campaign_run(const ht_campaign_options* o, ht_campaign_item* items, int n);

/* The library's runner of one scenario: the file, params_path, sets; built-in
 * law; run to duration_s; metrics.  HT_OK or a code with err. */
int ht_study_run_scenario(const char* yaml, const char* params_path, const char* const* sets,
                          int nsets, const char* integrator, ht_metrics* m, char* err,
                          size_t errlen);

/* The last two steps of a study's configuration, for callers that build runs
 * the same way: loads the overlay params_path (ht_config_load_params; NULL:
 * none) and then the "key=value" sets over c.  HT_OK or a code with err. */
int ht_study_overlay(ht_config* c, const char* params_path, const char* const* sets, int nsets,
                     char* err, size_t errlen);

/*================================================ sweep and tune */
/* Error convention of this section (the same as the rest of the studies):
 * a function returns HT_OK or a negative ht code (HT_EINVAL / HT_EPARSE bad
 * input: nothing was run; HT_EFILE a file could not be read; HT_ENOMEM;
 * HT_ESTATE stopped) and writes one line, without a newline, into the
 * caller's err (errlen bytes; err may be NULL).  Functions that count return
 * the count (>= 0) or such a code. */

/*------------------------------------------------ sweep: the definition */
/* Points in key space.  A grid: each key n values from a to b, equally
 * spaced, both included (n = 1: a); several keys give every combination, the
 * last key varying fastest.  Random: random_n points, each key drawn from its
 * distribution; lhs makes it a Latin hypercube (per key one point in each of
 * the random_n equiprobable strata).
 *
 * Random numbers (GSL).  One generator, gsl_rng_mt19937, seeded with
 * gsl_rng_set(r, seed) (seed 0..2^32-1; GSL takes 0 as its default seed 4357),
 * is drawn in this order: with lhs, first one permutation pi_k of 0..N-1 per
 * key k (in key order): pi_k[i] = i, then gsl_ran_shuffle(r, pi_k, N,
 * sizeof(long)); then for point p = 0..N-1 and key k = 0..nk-1 in turn one
 * u = gsl_rng_uniform_pos(r) (in (0, 1), 32 bits), with lhs replaced by
 * (pi_k[p] + u) / N.  u goes through the distribution's quantile function:
 * uniform gsl_cdf_flat_Pinv(u, a, b) = (1 - u) a + u b, normal
 * mu + gsl_cdf_gaussian_Pinv(u, sd), lognormal gsl_cdf_lognormal_Pinv(u, mu,
 * sd) (mu and sd of the log).  So without lhs point p's values depend on the
 * seed, p and the keys only (not on N, on the threads or on the MPI ranks):
 * every caller computes all points up front (ht_sweep_points). */
#define HT_SWEEP_MAX_KEYS 16
#define HT_SWEEP_MAX_METRICS 24
#define HT_SWEEP_MAX_POINTS 1000000L /* rows are kept in memory */
#define HT_SWEEP_ROW_MAX 4096        /* one row of text, with its newline */
#define HT_SWEEP_SEED_MAX 4294967295UL
enum { HT_SWEEP_GRID = 0, HT_SWEEP_NORMAL = 1, HT_SWEEP_UNIFORM = 2, HT_SWEEP_LOGNORMAL = 3 };
typedef struct ht_sweep_key {
  const char* name; /* the key table's name (ht_key_find)                  */
  int kind;         /* HT_SWEEP_GRID or a distribution                     */
  double a, b;      /* grid a..b; normal/lognormal mu, sd; uniform a, b    */
  long n;           /* grid values                                         */
} ht_sweep_key;
typedef struct ht_sweep_def {
  ht_sweep_key key[HT_SWEEP_MAX_KEYS];
  int nk;
  long random_n; /* > 0: random points (every key a distribution); 0: grid */
  int lhs;
  unsigned long seed;
  int metric[HT_SWEEP_MAX_METRICS]; /* indices into the metric table      */
  int nm;
} ht_sweep_def;
#define HT_SWEEP_DEFAULT_METRICS "ess_K,emax_K,pavg_W,t_reach_s,steps,rhs_evals,jac_evals"
#define HT_SWEEP_DEF_INIT {.seed = 1}

/* Adds a grid key from "KEY=A:B:N" (--vary) or a random key from "KEY=SPEC",
 * SPEC normal:MU:SD | uniform:A:B | lognormal:MU:SD (--dist); an unknown key
 * is named with the closest ones. */
int ht_sweep_add_vary(ht_sweep_def* d, const char* arg, char* err, size_t errlen);
int ht_sweep_add_dist(ht_sweep_def* d, const char* arg, char* err, size_t errlen);
/* "S", 0..HT_SWEEP_SEED_MAX, into d->seed. */
int ht_sweep_parse_seed(ht_sweep_def* d, const char* text, char* err, size_t errlen);
/* A comma separated list of metric names (NULL: the default) into d->metric. */
int ht_sweep_parse_metrics(ht_sweep_def* d, const char* list, char* err, size_t errlen);
/* The definition as a whole (grid or random, not both; random needs keys;
 * lhs needs random) and its number of points (<= HT_SWEEP_MAX_POINTS). */
long ht_sweep_count(const ht_sweep_def* d, char* err, size_t errlen);
/* The values of every point, val[p * nk + k] (room for count x nk). */
int ht_sweep_points(const ht_sweep_def* d, double* val, char* err, size_t errlen);

/* The metrics a row may carry: index 0..ht_sweep_metric_count()-1. */
int ht_sweep_metric_count(void);
const char* ht_sweep_metric_name(int i);
const char* ht_sweep_metric_doc(int i);
int ht_sweep_metric_is_count(int i); /* 1: an integer count, 0: a number */

/*------------------------------------------------ sweep: rows */
/* A row is  point,v_1..v_nk,m_1..m_nm,status,message  with point as %ld, the
 * values and numbers as ht_sweep_fmt_double prints them (nan for none), the
 * counts as %ld (nan for none), status ok | failed | bad_value, message empty
 * for ok, else a CSV field (quoted when it holds a comma or quote).  A failed
 * run's numbers are nan except t_end_s. */
enum { HT_SWEEP_OK = 0, HT_SWEEP_FAILED = 1, HT_SWEEP_BAD_VALUE = 2 };
/* ht_format_shortest (hydrotherm_files.h): the library's one number format. */
void ht_sweep_fmt_double(char* buf, size_t n, double v);
/* What a row must look like for one sweep (ht_sweep_check_row). */
typedef struct ht_sweep_rowspec {
  long npoints;
  int nk, nm;
  const int* metric_count;  /* nm: 1 when metric j is a count             */
  const char* const* names; /* 1 + nk + nm + 2 column names, for messages  */
  const double* (*values)(const void* user, long p); /* point p's nk values */
  const void* user;
} ht_sweep_rowspec;
/* Checks one row (len bytes, without its newline): HT_OK with *point and
 * *status (HT_SWEEP_*), or HT_EPARSE with err naming the field ("field 3
 * (ess_K): expected ..., got 'abc'").  Plain C, no other library call. */
int ht_sweep_check_row(const ht_sweep_rowspec* s, const char* line, size_t len, long* point,
                       int* status, char* err, size_t errlen);

/*------------------------------------------------ sweep: running */
/* Each point is a copy of base with the point's values set last
 * (ht_config_set: a refused value gives status bad_value), built with
 * ht_scenario_build (its own law; lqi and mpc are designed per point) and run
 * for duration_s with the rtol, atol_scale and reinit_du_V keys.  Points that
 * differ only in run data (the keys ht_world_run is given: duration_s) share
 * one compiled model: the first of such a group to run builds it and each
 * point's world is ht_world_create_like of it (share_model; a random sweep
 * shares only when every key is run data; at most 64 models are kept at
 * once).  The rows are the same bit for bit either way; the model is freed
 * once every point of its group has a row.  A point's row depends on the
 * point only. */
typedef struct ht_sweep_progress {
  long point;       /* the point just recorded                             */
  const char* row;  /* its row                                             */
  int status;       /* HT_SWEEP_*                                          */
  long have, npoints, run_now, todo, failed; /* counts so far              */
} ht_sweep_progress;
/* Per point, the sinks of its run besides the sweep's own (hydrotherm_run.h:
 * every point runs through ht_run_world, as `hydrotherm run` does).  Called
 * on the point's worker thread once its world is initialized; up to max
 * sinks into out, which the sweep frees after the run.  Returns their number
 * (0..max), or a negative code with err (the point fails, nothing is run).
 * A sink's failure fails the point with its message (the row says where the
 * run stopped). */
struct ht_sink;
#define HT_SWEEP_MAX_SINKS 8
typedef int (*ht_sweep_sinks_fn)(long p, const ht_config* c, void* user, struct ht_sink** out,
                                 int max, char* err, size_t errlen);
typedef struct ht_sweep_options {
  const ht_sweep_def* def;
  const ht_config* base;   /* the scenario (borrowed, only read)            */
  ht_integrator integrator;
  int share_model;         /* 1: points of one model share it (default)     */
  /* each point's results file: keep_dir/point_NNNNNN.<keep_ext> (csv (NULL)
   * or mat), the columns and rows of `hydrotherm run`'s (ht_sink_results);
   * NULL: none */
  const char* keep_dir;
  const char* keep_ext;
  ht_sweep_sinks_fn sinks; /* a program's own per-point sinks (NULL: none)   */
  void* sinks_user;
  /* as each point finishes (completion order; e.g. the journal), one at a
   * time under the sweep's lock */
  void (*recorded)(const ht_sweep_progress* p, void* user);
  /* in point order, as soon as a point and every one before it have rows;
   * nonzero stops */
  int (*progress)(const ht_sweep_progress* p, void* user);
  int (*stop)(void* user); /* asked between samples and points              */
  void* user;
  /* the configuration every point's law is designed on (borrowed; NULL:
   * each point's own): ht_design_options.design */
  const ht_config* design;
  /* what a point's results file (keep_dir, a program's sinks) says about
   * its run (borrowed; NULL: nothing of the files): the front-end's
   * ht_run_meta_inputs of the scenario, the overlay and the --set list; each
   * point adds its values to the sets and the configuration's part
   * (ht_run_meta_config) */
  const struct ht_run_meta* meta;
} ht_sweep_options;
#define HT_SWEEP_OPTIONS_INIT {.def = NULL, .integrator = HT_INTEGRATOR_CVODE, .share_model = 1}

typedef struct ht_sweep ht_sweep;
/* Checks the definition, computes the points and the header; nothing runs. */
int ht_sweep_create(const ht_sweep_options* o, ht_sweep** out, char* err, size_t errlen);
void ht_sweep_free(ht_sweep** s);
long ht_sweep_npoints(const ht_sweep* s);
const ht_sweep_def* ht_sweep_definition(const ht_sweep* s); /* its copy     */
const double* ht_sweep_values(const ht_sweep* s, long p); /* nk values     */
const char* ht_sweep_header(const ht_sweep* s);           /* with '\n'     */
const char* ht_sweep_row(const ht_sweep* s, long p);      /* NULL: none yet */
/* Point p's status (HT_SWEEP_*; -1: no row yet) and its message field
 * (through the end of the line). */
int ht_sweep_row_status(const ht_sweep* s, long p, const char** message);
/* Counts: rows held, rows recorded by this process's runs (ht_sweep_record),
 * rows not ok. */
void ht_sweep_counts(const ht_sweep* s, long* have, long* run_now, long* failed);
/* Models compiled so far (with share_model: one per group of points that
 * differ only in run data, as long as at most 64 are kept at once). */
long ht_sweep_models(const ht_sweep* s);
/* Reads the rows of a journal or finished CSV written for this sweep
 * (header checked, every row ht_sweep_check_row'd and against its point, a
 * point twice only with the same row; a last line without a newline is a row
 * cut by a kill and dropped: *keep is the length of the complete lines). */
int ht_sweep_resume(ht_sweep* s, const char* path, long long* keep, char* err, size_t errlen);
/* The points left, in point order: the rule every runner (threads, MPI
 * ranks) takes its next point by.  -1: none left, or stop asked. */
long ht_sweep_take(ht_sweep* s);
/* Runs point p into row (HT_SWEEP_ROW_MAX bytes).  HT_OK, or HT_ESTATE when
 * stopped (no row: the point is still missing). */
int ht_sweep_run_point(ht_sweep* s, long p, char* row);
/* Keeps row as point p's (a point run here or elsewhere); the recorded and
 * progress callbacks follow.  HT_OK; HT_EINVAL (p out of range or held). */
int ht_sweep_record(ht_sweep* s, long p, const char* row);
/* Takes, runs and records the points left on jobs threads.  Returns the
 * number run, or HT_ENOMEM. */
long ht_sweep_run(ht_sweep* s, int jobs);

/*------------------------------------------------ sweep: files */
/* The journal at path: each row recorded from now on is appended to it and
 * flushed (completion order, under the sweep's lock, before the recorded
 * callback), so a killed sweep keeps every finished point.  A new journal
 * (resumed 0) is written through the files module (the header and the rows
 * held; "part" names: OUT.part) and renamed into place before it is appended
 * to; a resumed one (ht_sweep_resume's file) is cut back to its keep bytes of
 * complete lines (the header written when nothing was kept).  HT_OK or a
 * code with err.  A failed append does not stop the sweep: the rows stay in
 * memory and ht_sweep_journal_close says so. */
int ht_sweep_journal_open(ht_sweep* s, const char* path, int resumed, long long keep, char* err,
                          size_t errlen);
/* Closes the journal (the sweep's free does too).  HT_OK, or HT_EFILE when
 * an append failed ("writing 'PATH' failed: the rows are kept in memory"). */
int ht_sweep_journal_close(ht_sweep* s, char* err, size_t errlen);
/* The table in point order (the rows held): path ending in .mat a MAT file
 * (ht_results: one column per field, status 0 ok, 1 failed, 2 bad_value, no
 * messages), else the CSV of the header and rows through the files module
 * (what names the file in messages, e.g. "--out"; a FIFO is written
 * through).  HT_OK or a code with err. */
int ht_sweep_write(const ht_sweep* s, const char* path, const char* what, char* err,
                   size_t errlen);

/*------------------------------------------------ tune */
/* A controller's three gains tuned over scenarios and plants for
 *     J = mean over the runs of  w_e e_ss_K + w_m e_max_K + w_p P_avg_W
 * (a failed run: J = HT_TUNE_FAILED_J).  The runs: every scenario, or with
 * plants every scenario on every plant (run s * nplants + p: scenario s on
 * plant p).  The gains: pid on servo valves K_P, K_I, K_D; pid on poppets
 * K_P_poppet, K_I_poppet, K_D_poppet; lqi and mpc lq_weight_e_K,
 * lq_weight_P_W, lq_weight_u_V; each searched as the log of its ratio to
 * the start (the first scenario's value) within a factor 10 either way by
 * NLopt's LN_BOBYQA (initial step 0.5, xtol_rel 1e-3).  One evaluation runs
 * the runs on jobs threads, each its own world: the gains are part of the
 * compiled model (the law), so every evaluation builds new models; J sums
 * the runs in run order, so it is the same for every jobs. */
#define HT_TUNE_MAX_SCEN 64 /* runs of one evaluation: scenarios x plants */
#define HT_TUNE_NP 3
#define HT_TUNE_FAILED_J 1e6
#define HT_TUNE_W_MAX 1e6
#define HT_TUNE_PLANT_MAX 1024 /* a plant's spec, bytes with its NUL */
typedef struct ht_tune_eval {
  int index;           /* 0: the start; 1.. the optimizer's evaluations      */
  double p[HT_TUNE_NP];
  double J;
  int failed_run;      /* the first run that failed, or -1                   */
  int code;            /* its code                                           */
  const char* err;     /* its message (valid during the callback)            */
} ht_tune_eval;
typedef struct ht_tune_options {
  const ht_config* const* scen; /* the scenarios, fully configured           */
  const char* const* names;     /* their names (files), for messages         */
  int nscen;                    /* 1..HT_TUNE_MAX_SCEN                       */
  double w_e, w_m, w_p;         /* 0..HT_TUNE_W_MAX                          */
  int max_evals;
  int jobs;
  int (*progress)(const ht_tune_eval* e, void* user); /* each evaluation     */
  int (*stop)(void* user);
  void* user;
  /* per scenario, the configuration its law is designed on (NULL, or an
   * entry NULL: the scenario's own, without the plant's changes):
   * ht_design_options.design, the law's keys (the gains tuned) staying the
   * run's, so the law is tuned over the runs' plants while designed on
   * these */
  const ht_config* const* design;
  /* the plants (ht_tune_plant_apply specs; nplants 0: none, each scenario
   * runs as it is): each a change of every scenario, applied after the
   * scenario's own configuration and before the gains.  Without design
   * options each run's law is designed on its scenario without the plant's
   * changes (designed on the defaults, run on the plants).  nscen x nplants
   * at most HT_TUNE_MAX_SCEN. */
  const char* const* plants;
  int nplants;
} ht_tune_options;
#define HT_TUNE_OPTIONS_INIT {.w_e = 1.0, .w_m = 0.0, .w_p = 0.002, .max_evals = 40, .jobs = 1}
typedef struct ht_tune_result {
  const char* keys[HT_TUNE_NP];
  double p0[HT_TUNE_NP], p[HT_TUNE_NP]; /* start and best                  */
  double J0, J;
  ht_metrics m0[HT_TUNE_MAX_SCEN], m[HT_TUNE_MAX_SCEN]; /* per run          */
  int evals;                            /* evaluations of J, the start's too */
  int nlopt_result;
} ht_tune_result;
/* "e=W,m=W,p=W", each key at most once, at least one, into w[3] (which keeps
 * the weights not given). */
int ht_tune_parse_weights(const char* s, double w[3], char* err, size_t errlen);
/* Applies a plant's spec to c.  The spec is items separated by commas (no
 * spaces): an item with '=' is KEY=VALUE (ht_config_set_arg), an item
 * without is a parameter overlay file ending in .yaml or .yml
 * (ht_config_load_params), at most one and first; so "FILE.yaml",
 * "eps=0.483,Q_in_W=18000" and "FILE.yaml,eps=0.483" (a file whose name
 * holds ',' or '=' cannot be named).  The items apply in order.  HT_OK, or a
 * code with err "plant 'SPEC': ..." naming the item, the key or the file. */
int ht_tune_plant_apply(ht_config* c, const char* spec, char* err, size_t errlen);
/* The runs of one evaluation: nscen x nplants (nplants 0: nscen). */
int ht_tune_nruns(const ht_tune_options* o);
/* Run i's name, for messages and tables: the scenario's name, with a plant
 * "NAME, plant SPEC". */
void ht_tune_run_name(const ht_tune_options* o, int i, char* buf, size_t n);
/* The gains tuned for scenario c and their values there. */
void ht_tune_keys(const ht_config* c, const char* keys[HT_TUNE_NP], double p[HT_TUNE_NP]);
/* Checks the options: the runs (scenarios x plants) at most
 * HT_TUNE_MAX_SCEN, every plant applies to every scenario, and the runs
 * agree on the valves and the gains' keys; the weights are in range; with
 * need_start, the start values are positive.  Nothing runs. */
int ht_tune_check(const ht_tune_options* o, int need_start, char* err, size_t errlen);
/* J with the gains p (NULL: each run's own); m the metrics, one per run
 * (ht_tune_nruns).  HT_OK, or the code of the first failed run with err. */
int ht_tune_evaluate(const ht_tune_options* o, const double* p, double* J, ht_metrics* m,
                     char* err, size_t errlen);
/* Tunes.  HT_OK, HT_ESTATE when stopped (r->evals says after how many), or
 * bad options. */
int ht_tune_run(const ht_tune_options* o, ht_tune_result* r, char* err, size_t errlen);
/* The tuned gains as a parameter overlay (`params: {key: value}`, each
 * value in the fewest digits that read back as it) under comment lines naming J's weights and value, the
 * scenarios and the plants (o->names and the specs, through ht_printable:
 * one line each), to f.  HT_OK, or HT_EFILE when a write failed. */
int ht_tune_write_overlay(const ht_tune_options* o, const ht_tune_result* r, FILE* f);

#ifdef __cplusplus
}
#endif
#endif
