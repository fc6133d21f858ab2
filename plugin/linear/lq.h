/* lq.h -- what the linear-quadratic laws (LQI, lqi.c; MPC, mpc.c) share:
 * the linear model of the scenario's plant at its operating point, its
 * discretization, the Kalman estimator on the bench's sensors, the integral
 * augmentation and the one stage cost.  Internal to plugin/linear.
 *
 * Deviation variables throughout: x = state - x0, u = command - u0, and the
 * reference as r = T_ref - T_ref_offset_K.  Matrices are row-major. */
#ifndef HT_LQ_H
#define HT_LQ_H

#include "hydrotherm/hydrotherm_rig.h"
#include "schedule.h"
#include "hydrotherm/hydrotherm_control.h"

#ifdef __cplusplus
extern "C" {
#endif

#define HT_LQ_NY 4 /* the sensors: T_e, T_r, fan_rpm, pump_rpm */
#define HT_LQ_NU 2 /* u_fan_V, u_pump_V */
#define HT_LQ_NR 6 /* stage-cost residuals: error, integral, power, two commands, the pump's integral */
#define HT_LQ_MAXX 60
#define HT_LQ_NI 2 /* integral slots of a law's state: the error's, the pump's (ht_lq_ni) */
#define HT_LQ_MAXZ (HT_LQ_MAXX + HT_LQ_NI) /* the augmented state at most */
#define HT_LQ_NC 8 /* the model's outputs (rows of C, D) */
#define HT_LQ_MAXG 8 /* values per scheduling variable */

struct ht_lq_sched;
typedef struct ht_lq_model {
  int nx;                     /* kept states of the linear model            */
  double h;                   /* the controller period                      */
  double *A, *B, *Bq;         /* continuous: nx*nx, nx*2, nx (Q_in_W)        */
  double *C, *D;              /* outputs T_e, T_r, fan, pump, P_fan, P_pump and
                                 the sensed T_e, T_r (the thermocouples'
                                 lagged states when tau_thermocouple_s > 0,
                                 else rows 0, 1): HT_LQ_NC*nx, HT_LQ_NC*2   */
  double *x0;                 /* the operating point's states (nx)          */
  double *Ad, *Bd;            /* ZOH at h: nx*nx, nx*2                       */
  double *Cm, *Dm;            /* the sensors: 4*nx, 4*2                      */
  double *L;                  /* steady Kalman gain nx*4                     */
  double *Bqd;                /* ZOH at h of the heater column (nx)          */
  const ht_schedule* qs;      /* the heater power the law's inner law asks
                                 for (its Q_in schedule over Q_base; set by
                                 the law), a known input of the estimator's
                                 prediction; NULL: held at Q0_W            */
  double Q_base;
  double *dxr, dur[HT_LQ_NU]; /* steady deviation per kelvin of reference    */
  double u0[HT_LQ_NU], y0[HT_LQ_NY], Q0_W;
  double u_lo[HT_LQ_NU], u_hi[HT_LQ_NU];
  double T_off, T_amp, T_per;
  double w_e_K, w_i_Ks, w_P_W, w_u_V; /* the weights (keys lq_weight_*)     */
  double w_pump_rpms;         /* the pump integral's scale (0: none; ht_lq_ni) */
  int pump_int_off;           /* 1: no pump integral at this point: the
                                 commands' steady gains on T_e and on the
                                 pump speed are not independent (the fan
                                 without a steady gain, e.g. off under ram
                                 air), so two integrals could not both be
                                 driven to rest                              */
  ht_controller inner;        /* the scenario's built-in law: heater power,
                                 on poppet valves the PWM drive             */
  int inner_n;
  int poppet;                 /* poppet valves: the fan's command is its duty
                                 times u_full_V (0..u_full "V"), the pump's
                                 fixed (duty_pump)                          */
  int pump_duty;              /* poppet valves with lq_poppet_pump: the pump's
                                 command is its duty times u_full_V too (the
                                 model's last state its averaged speed)      */
  double u_full;
  double omega_fan_mean;      /* poppet valves: the fan's mean speed over the
                                 operating run, and its speed where the plant
                                 was linearized (rad/s; 0 on servo valves) */
  double omega_fan_lin;
  int no_gain;                /* set by a failed ht_lq_model_build (the rest
                                 is freed) whose operating point held the
                                 reference but gave the commands no steady
                                 gain on T_e: no design there, the fan
                                 without authority (e.g. a duty at the edge
                                 of the shortest pulse)                      */
} ht_lq_model;

/* design()'s code for the no_gain case; ht_lq_model_build returns HT_ESOLVER. */
enum { HT_LQ_ENOGAIN = -100 };

/* Builds the model of c (control = pid): the operating point
 * (the scenario at its constant reference and base inputs under its PID, at
 * rest), the linearization there, the ZOH model at period_s, the Kalman gain
 * and the reference feedforward.  who names the law in messages.  HT_OK, or a
 * code with err. */
int ht_lq_model_build(const ht_config* c, const char* who, const ht_design_options* o, ht_lq_model* m,
                      char* err, size_t errlen);
/* 1 when o's stop hook asks the design to end (o may be NULL). */
int ht_lq_stopped(const ht_design_options* o);
/* The LQI and the MPC with design options (ht_scenario_controller_design). */
int ht_lqi_create_opts(const ht_config* c, const ht_design_options* o, ht_controller* out, char* err,
                       size_t errlen);
int ht_mpc_create_opts(const ht_config* c, const ht_design_options* o, ht_controller* out, char* err,
                       size_t errlen);
void ht_lq_model_free(ht_lq_model* m);

/* Design and plant apart (ht_design_options.design): the configuration a
 * law of the run c is designed on, in *d (the caller frees it): NULL when o
 * names none (the law is designed on c), else a clone of o->design with c's
 * law keys (the one list of them: controller, control, period_s, T_ref_*,
 * lq_*, lqi_*, mpc_*).  HT_OK, HT_EINVAL (the valve types differ; err says so) or
 * HT_ENOMEM. */
int ht_lq_design_config(const ht_config* c, const ht_design_options* o, ht_config** d, char* err,
                        size_t errlen);
/* The run's part of a law designed on another configuration: m's built-in
 * law (the heater power it asks for, the PWM drive) made from the run's c in
 * place of the design's, and, when s is given, the schedules the law reads
 * its point and its known heater power off (s->qs, vs, Q_base, v_base; m's
 * Q_base).  HT_OK, HT_EINVAL (the built-in laws differ in state) or a code. */
int ht_lq_bind_run(ht_lq_model* m, struct ht_lq_sched* s, const ht_config* c, char* err, size_t errlen);

/* Gain scheduling (key lq_schedule): design points on the grid of the
 * scenario's distinct heater powers (Q_in_W and the values of its Q_in
 * schedule) times its distinct ram-air speeds (v_ram_ms and its v_ram
 * schedule); at a sample the point is read off the scenario's schedules at
 * t, the inputs a bench's controller knows there too (it commands the heater
 * power; the ram-air fan runs the test's schedule); not the measured state,
 * whose own dynamics the laws already model.  Bilinear weights on the grid. */
typedef struct ht_lq_sched {
  int nq, nv;                          /* grid (1 x 1: one point)            */
  double Qg[HT_LQ_MAXG], vg[HT_LQ_MAXG]; /* ascending                        */
  int base;                            /* the point of the base inputs       */
  ht_schedule qs, vs;                  /* the scenario's schedules           */
  double Q_base, v_base;
  const ht_design_options* design;     /* while designing: the stop hook
                                          (NULL after the create returns) */
} ht_lq_sched;
/* The grid of c (one point unless lq_schedule = 1): HT_OK or HT_EINVAL with err. */
int ht_lq_sched_init(const ht_config* c, const char* who, ht_lq_sched* s, char* err, size_t errlen);
static inline int ht_lq_sched_points(const ht_lq_sched* s) { return s->nq * s->nv; }
/* A clone of c with the base inputs of point i (index iq * nv + iv), or NULL. */
ht_config* ht_lq_sched_config(const ht_config* c, const ht_lq_sched* s, int i);
/* The per-point designs of a scheduled law (lqi.c, mpc.c), one place for both:
 * pts[i] = base at the base point and at a point whose operating point does
 * not hold the reference, else design_at(c, the clone at point i, base) -- a
 * new content that starts with its ht_lq_model, kept in pts[i] also when its
 * design failed (the owner's free releases it).  who names the law in errors. */
typedef void* (*ht_lq_point_design)(const ht_config* c, const ht_config* ci, const void* base,
                                    char* err, size_t errlen, int* rc);
int ht_lq_sched_design(const ht_config* c, const ht_lq_sched* s, const char* who, void* base,
                       void** pts, ht_lq_point_design design_at, void (*free_content)(void*),
                       char* err, size_t errlen);
/* The points at t and their weights (sum 1): the count (1..4). */
int ht_lq_sched_weights(const ht_lq_sched* s, double t, int* idx, double* w);
/* The first time after t at which a schedule the points are read off steps
 * (the Q_in or the ram-air schedule; the one place of the switch times), or
 * INFINITY: none left, or one point.  The points are constant on [t, that
 * time). */
double ht_lq_sched_next_switch(const ht_lq_sched* s, double t);

/* 1 if the operating point of m holds the reference (its engine within
 * 0.5 K of T_ref_offset_K); a point where the PID could not (the fan off and
 * the engine cold under ram air) is no design point: a scheduled law uses
 * the base point's design there. */
int ht_lq_holds_reference(const ht_lq_model* m);

/* The refusals the model-based laws share (control = pid):
 * HT_OK or HT_EINVAL with err. */
int ht_lq_check_config(const ht_config* c, const char* who, char* err, size_t errlen);

/* The inner (built-in) law at a sample, before the law's commands: servo
 * valves step it (its heater power); poppet valves nothing.  Then the law's
 * commands u (fan, pump) into a: servo the valve voltages, poppet the fan's
 * duty u[0]/u_full (with pump_duty the pump's u[1]/u_full too) through the
 * inner law's PWM drive with its heater power.
 * xin: the inner law's state. */
int ht_lq_inner_before(const ht_lq_model* m, double* xin, double t, const ht_sensors* s, ht_actuators* a);
int ht_lq_apply(const ht_lq_model* m, double* xin, double t, const double* u, ht_actuators* a);
/* A law's state begins with [xh nx][xi][xp][u_prev 2][inner]: the estimate, the
 * error integral, the pump's integral (0 unless ht_lq_ni is 2), the commands
 * of the last sample and the inner law's state. */
void ht_lq_reset(const ht_lq_model* m, double* x);
/* The end of a law's sample: the error integral grows by dxi (the law's
 * anti-windup: h e, or 0 while no command can take the integral's push),
 * the pump's integral by dxp (ht_lq_dxp; with ht_lq_ni 1 it stays 0), the
 * estimate xc is predicted to the next sample, the commands u are kept and
 * applied. */
int ht_lq_finish(const ht_lq_model* m, double* x, const double* xc, double dxi, double dxp,
                 const double* u, double t, ht_actuators* a);
/* The pump integral's increment at a sample: g h (pump_rpm - rpm0), rpm0 the
 * design's pump speed at the point(s) of t.  g = 0 while the engine is
 * colder than the reference by HT_LQ_PUMP_RAMP_K or more (the warm-up, where
 * the pump sits at its floor by design and an integral gathered there would
 * hold it high for as long after), rising linearly to 1 at the reference:
 * continuous in the error, so the integral does not hang on the sample at
 * which a slowly approaching engine first reads the reference (with a switch
 * there, the bench's 0.01 K register moved that sample by 1.8 s on Test 2,
 * a pump integral 380 rpm s apart and the bench's commands 0.017 V off the
 * simulation's: tests/cli_lq_modbus.sh); and 0 while the fan is held at its
 * floor (run = 0): then (ram air the design did not have, the fan off) the
 * pump has the authority and the error integral moves it. */
#define HT_LQ_PUMP_RAMP_K 0.2
static inline double ht_lq_dxp(const ht_lq_model* m, int run, double e, double pump_rpm, double rpm0) {
  const double g = e >= 0 ? 1.0 : e <= -HT_LQ_PUMP_RAMP_K ? 0.0 : 1.0 + e / HT_LQ_PUMP_RAMP_K;
  return run ? g * m->h * (pump_rpm - rpm0) : 0.0;
}
/* The same with the predicted estimate xn given (a scheduled law's blend). */
int ht_lq_finish_at(const ht_lq_model* m, double* x, const double* xn, double dxi, double dxp,
                    const double* u, double t, ht_actuators* a);
/* Anti-windup, one rule for both laws: command k is held when it sits at a
 * bound (at_bound[k]: -1 lower, +1 upper, 0 free) that an integral's term
 * push[k] (the command change it asks for, sign only) drives it further
 * into.  Returns the mask of held commands (bit k). */
int ht_lq_held(const int* at_bound, const double* push);
/* The mask of the commands with a range (lower < upper bound; not the
 * poppet laws' pump). */
int ht_lq_ranged(const ht_lq_model* m);
/* The inner law's events (the PWM edges), forwarded: ops of a law whose
 * content begins with its ht_lq_model. */
double ht_lq_law_next_event(const void* content, const double* x, double t);
void ht_lq_law_event(const void* content, double* x, double t, ht_actuators* a);
/* The laws' reference op: ht_lq_reference, the T_ref(t) their error integral
 * tracks (the scenario's, the built-in law's to the bit). */
double ht_lq_law_reference(const void* content, const double* x, double t);

/* Reference temperature at t. */
double ht_lq_reference(const ht_lq_model* m, double t);

/* ZOH discretization at step h of (A, [B Bq]): Ad (n*n), Bd (n*2), Bqd (n, or NULL). */
int ht_lq_discretize(const ht_lq_model* m, double h, double* Ad, double* Bd, double* Bqd);

/* The integrals of the augmented state: 1, the error's, or 2, also the
 * pump's: xp = the integral of its speed's deviation from the design's
 * (rpm s, the pump_rpm sensor), when the pump has a range and
 * lq_weight_pump_rpms > 0.  Without ram air the pump has almost no steady
 * gain on T_e (the heat leaves through the radiator at the rate the fan's
 * air sets), so with the error integral alone its steady level is wherever
 * that integral leaves it on a plant the law was not designed on (Test 1
 * with the radiator 30 % less effective: 8.9 V against the PID's 7.25 V);
 * its own integral holds it at the design's speed and leaves the steady work
 * to the fan.  A speed, not a command: on a plant whose valves pass twice
 * the flow the design's command would run the pump twice as fast. */
static inline int ht_lq_ni(const ht_lq_model* m) {
  return m->w_pump_rpms > 0 && m->u_hi[1] > m->u_lo[1] && !m->pump_int_off ? 2 : 1;
}
static inline int ht_lq_nz(const ht_lq_model* m) { return m->nx + ht_lq_ni(m); }
/* Offsets in a law's state [xh nx][xi][xp][u_prev 2][inner]: the commands of
 * the last sample, the inner law's state. */
static inline int ht_lq_off_u(const ht_lq_model* m) { return m->nx + HT_LQ_NI; }
static inline int ht_lq_off_inner(const ht_lq_model* m) { return m->nx + HT_LQ_NI + HT_LQ_NU; }

/* The integral augmentation at step h: z = [x; xi (; xp)], xi+ = xi + h (T_e - T_ref),
 * xp+ = xp + h (pump_rpm - its design value): Az (nz*nz), Bz (nz*2) from Ad,
 * Bd (nz = ht_lq_nz). */
void ht_lq_augment(const ht_lq_model* m, double h, const double* Ad, const double* Bd, double* Az,
                   double* Bz);

/* The stage cost |Sz z + Su u - se r|^2 per step on the augmented state: Sz
 * (6*nz), Su (6*2) and se (6: how the reference deviation enters each
 * residual); the sixth, xp / w_pump, is 0 unless ht_lq_ni is 2. */
void ht_lq_stage(const ht_lq_model* m, double* Sz, double* Su, double* se);

/* The LQ gain u = -K z for (Az, Bz) and the stage cost (Q = Sz'Sz, N =
 * Sz'Su, R = Su'Su), and the Riccati solution X (nz*nz; may be NULL). */
int ht_lq_gain(const ht_lq_model* m, const double* Az, const double* Bz, double* K, double* X);

/* The estimator: xc = xh + L (y - Cm xh - Dm du_prev) (the corrected estimate
 * from the sensors), and xh+ = Ad xc + Bd du + Bqd dQ (the prediction from
 * the sample at t to the next, dQ the heater power at t less Q0_W). */
void ht_lq_correct(const ht_lq_model* m, const double* xh, const double* u_prev, const ht_sensors* s,
                   double* xc);
void ht_lq_predict(const ht_lq_model* m, const double* xc, const double* u, double t, double* xh);

/* Dense helpers (row-major): C = A B; T = A'; X = A^-1 B (dgesv; 0 ok);
 * a zeroed array; the stabilizing DARE solution by doubling (0 ok);
 * Cholesky X = U'U in place (upper, dpotrf; 0 ok). */
void ht_lq_mm(int n, int k, int m, const double* A, const double* B, double* C);
void ht_lq_tr(int n, int m, const double* A, double* T);
int ht_lq_solve(int n, int m, const double* A, const double* B, double* X);
double* ht_lq_zeros(int n);
int ht_lq_dare(int n, int m, const double* A, const double* B, const double* Q, const double* R, double* X);

#ifdef __cplusplus
}
#endif
#endif
