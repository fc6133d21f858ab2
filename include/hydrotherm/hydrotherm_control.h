/* hydrotherm_control.h -- model-based control laws.  The LQI law: LQR with integral action on the
 * engine-temperature error, both valve commands, the hydraulic power in the
 * cost, and a steady-state Kalman filter on the bench's sensors, designed on
 * the linear model of the scenario's plant (hydrotherm_linear.h).  It is an
 * ht_controller, so it runs in `run` (ht_world_set_controller) and on a bench
 * (ht_bench_options.controller).  The MPC (ht_mpc_create) is the same kind of
 * object on the same model. */
#ifndef HYDROTHERM_CONTROL_H
#define HYDROTHERM_CONTROL_H

#include "hydrotherm/hydrotherm_config.h"
#include "hydrotherm/hydrotherm_world.h"
#include "hydrotherm/hydrotherm_linear.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The scenario's control law: the LQI for controller = lqi, the MPC for
 * controller = mpc (servo valves: both valve commands; poppet valves: the
 * fan's duty through the PWM drive), else ht_bench_controller_create's.  HT_OK, HT_EINVAL (err says why),
 * HT_ESOLVER (no operating point or the Riccati equation failed). */
int ht_scenario_controller_create(const ht_config* c, ht_controller* out, char* err, size_t errlen);

/* What a design may be told.  stop(user) is asked between the controller
 * samples of the design's runs of the plant (the operating point, the
 * poppet valves' averaged runs) and between the points of a schedule:
 * nonzero ends the design with HT_ESTATE and "design interrupted" in err
 * (an interrupted program: the CLI passes its signal flag).  stop NULL:
 * never stopped. */
typedef struct ht_design_options {
  int (*stop)(void* user);
  void* user;
  /* The configuration the law is designed on (borrowed; NULL: the run's
   * own).  Its plant, base inputs and schedules make the operating point and
   * the linear model; the law itself stays the run's: the keys that choose
   * and tune it (controller, control, period_s, T_ref_*, lq_*, mpc_*) are
   * taken from the run's configuration, and so are the heater power the law
   * asks for (its built-in law's Q_in schedule) and, on poppet valves, the
   * PWM drive.  Its valve type must be the run's (HT_EINVAL otherwise).
   * The PID is designed on nothing and ignores it. */
  const ht_config* design;
} ht_design_options;

/* ht_scenario_controller_create with design options (o NULL: none).  Also
 * HT_ESTATE when o->stop ended the design.  The model-based laws need
 * period_s >= HT_LQ_PERIOD_MIN_S (HT_EINVAL otherwise): their operating
 * point is a run of the plant to rest at that period (about 5 s of design at
 * 1e-3 s, 0.5 s at the default 10 ms), and the thesis's controller ran at
 * 10 ms. */
#define HT_LQ_PERIOD_MIN_S 1e-3
int ht_scenario_controller_design(const ht_config* c, const ht_design_options* o,
                                  ht_controller* out, char* err, size_t errlen);

/* The scenario's world: the thesis bench (ht_bench_build) with the law the
 * scenario names (controller: pid, lqi or mpc; designed now, with o's stop
 * hook) in charge unless the controller is external (control = 2).  The
 * world owns the law.  Every front-end builds a scenario's world with this
 * one call (ht_bench_build refuses a scenario that names lqi or mpc rather
 * than running the PID in its place).  io: as in ht_controller_add.  HT_OK,
 * or a code with err (and ht_world_errmsg) saying why. */
int ht_scenario_build(ht_world* w, const ht_config* c, const ht_io* io, const ht_design_options* o,
                      char* err, size_t errlen);

/* The LQI law for c (designed now: a run of the plant to its operating point
 * and a linearization there; about a second). */
int ht_lqi_create(const ht_config* c, ht_controller* out, char* err, size_t errlen);

/* The MPC law for c (controller = mpc): a constrained finite-horizon LQ
 * controller on the LQI's linear model, estimator and integral augmentation,
 * solved as a bound-constrained QP every mpc_step_s (keys mpc_*, lq_weight_*;
 * designed now, like the LQI). */
int ht_mpc_create(const ht_config* c, ht_controller* out, char* err, size_t errlen);

/* Stability margins of the scenario's control loops (servo valves): the
 * law the scenario names (controller = pid, lqi or mpc; designed as `run`
 * designs it, with o's design configuration) on the linear model of its plant
 * at its operating point (the PID's at rest at the constant reference, the
 * one the LQI and the MPC are designed at), sampled at period_s, broken at
 * the fan's valve and at the pump's with the other loop closed, and both
 * delayed together (as command_delay_s delays them).  Each law as its linear
 * part: the PID without its clamps and anti-windup (a command at a clamp at
 * the operating point gives its loop no gain), the LQI's estimator, gain and
 * integral, the MPC as its unconstrained LQ gain on its prediction grid,
 * moved every mpc_step_s and held, on the same estimator (ht_sampled_loop's
 * hold).  The base point of a scheduled law.  The design and the analysis
 * leave command_delay_s out (the delay margin is what it may be).  HT_OK, or
 * a code with err. */
typedef struct ht_law_margins {
  int law;                /* 0 pid, 1 lqi, 2 mpc                              */
  double T_s;             /* the rate the loop is analysed at (period_s, or the
                             MPC's step)                                      */
  double u0_V[2];         /* the commands at the operating point (fan, pump)  */
  ht_margins valve[2];    /* broken at the fan's valve, at the pump's         */
  ht_margins both;        /* both delayed together                            */
} ht_law_margins;
int ht_scenario_margins(const ht_config* c, const ht_design_options* o, ht_law_margins* out, char* err,
                        size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
