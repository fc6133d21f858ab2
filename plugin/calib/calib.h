/* calib.h -- the calibration (plugin/calib): targets file and fit, internal.
 *
 * A targets file becomes parameters (cparam), run groups (one scenario file
 * plus its set: overrides; measurements of one group share its runs) and
 * measurements (meas), each giving one residual or, for a time series, one
 * per compared sample at offsets off .. off + n - 1 of the residual vector.
 */
#ifndef HT_CALIB_INTERNAL_H
#define HT_CALIB_INTERNAL_H

#include <pthread.h>

#include "hydrotherm/hydrotherm_calib.h"
#include "hydrotherm/hydrotherm_config_yaml.h"

#define HT_CALIB_MAX_PARAMS 32
#define HT_CALIB_MAX_SERIES 1000000 /* compared samples of all series */
/* Entry limits of a measurement (targets.c): sigma above HT_CALIB_MIN_SIGMA,
 * and |target| / sigma (every series value too) below HT_CALIB_MAX_WEIGHTED,
 * so that each weighted residual squared, and their sum over at most
 * HT_CALIB_MAX_SERIES residuals, is finite for model values of the same
 * order. */
#define HT_CALIB_MIN_SIGMA 1e-150
#define HT_CALIB_MAX_WEIGHTED 1e150

typedef struct cparam {
  char name[64];       /* the parameter's name (= key unless it has only:)  */
  char key[64];        /* the configuration key it sets                     */
  int scoped;          /* only: given: it reaches those measurements' runs
                          only (there it wins over an unscoped parameter of
                          the same key, which those runs do not see), e.g.
                          one day's ambient; not written to the overlay     */
  char only[1024];     /* the only: measurement names, space-separated     */
  double lo, hi;
  int log_scale;
  double initial, value, se;
  double eval_min, eval_max;
} cparam;

typedef enum mkind { M_ESS, M_EMAX, M_PAVG, M_MEAN, M_MIN, M_MAX, M_DELAY, M_VALUE, M_LAG, M_SERIES } mkind;

typedef struct meas {
  char name[128];
  mkind kind;
  int group;        /* run group                                   */
  char signal[64];  /* signal of the run (kinds mean .. series)    */
  double t0, t1;    /* window (mean/min/max); value: t1            */
  double level;     /* delay_s: the level the signal rises to      */
  double sigma;
  int off, n;       /* residuals off .. off + n - 1                */
  double* t;        /* series: times of the samples (n)            */
  double* y;        /* the targets (n; a scalar: y[0])             */
  char source[512]; /* series: the CSV file                        */
  long dropped;     /* series: rows outside the window: (not compared) */
  int sig_line;     /* line of its signal: in the targets file       */
} meas;

typedef struct rgroup {
  char scenario[4096]; /* path as opened ("" = built-in Test 1)    */
  char sets[2048];     /* "k=v k=v" of set:, for equality           */
  ht_config* cfg;      /* scenario + set:, before the parameters    */
  double t_stop;       /* when no metric needs the whole run: the last time needed */
  int full;            /* a metric needs the whole run              */
  unsigned char pin[HT_CALIB_MAX_PARAMS]; /* 1: the group's set: names that
                          fitted key, so the run keeps the set: value
                          (the experiment's condition, e.g. its day's
                          ambient) and the parameter cannot reach it    */
  int lag;             /* 1: a lag measurement of Figure 3.6's set-up
                          (ht_lag_run), not a scenario run          */
  int pump;            /* lag: 0 fan, 1 pump                         */
  double offset_V, amp_V, freq_Hz;
} rgroup;

struct ht_calib {
  char path[4096];
  cparam p[HT_CALIB_MAX_PARAMS];
  int np;
  rgroup* g;
  int ng;
  meas* m;
  int nm;
  int nres;            /* residuals                                 */
  double fd_step;      /* forward-difference step in the solver's variables */
  char fixed[2048];    /* "k=v k=v" of the file's fixed: (chosen, not fitted) */
  /* results */
  int fitted;
  double* r_init;      /* model values at the start (nres)          */
  double* r_final;     /* and at the end                            */
  double* corr;        /* np x np                                   */
  char status[128];
  char groups[8][512]; /* unidentifiable groups                     */
  int ngroups;
  ht_calib_summary sum;
  char errmsg[6144];
  pthread_mutex_t mu;  /* counters and eval ranges while runs go on */
  /* run accounting and reuse (fit.c) */
  unsigned char* reach; /* ng x np: 0 where parameter j cannot change group g's
                           results (reach_of); 1 elsewhere                  */
  double* gcost;        /* per group: CPU s of its last run (longest first) */
  double* gcpu;         /* per group: CPU s of all its runs                 */
  long* gruns;          /* per group: its runs                              */
  long ph_evals[4], ph_runs[4], ph_reused[4]; /* per phase (fit.c: PH_*)     */
  double ph_cpu[4];
};

/* fit.c: runs the group's scenario with parameter values p (np), writes the
 * model values of the group's measurements into model[] (nres, only its
 * entries).  HT_OK or an error with a message in err. */
int ht_calib_run_group(ht_calib* c, int g, const double* p, double* model, char* err,
                       size_t errlen);

#endif
