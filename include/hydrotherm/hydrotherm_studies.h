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

#ifdef __cplusplus
}
#endif
#endif
