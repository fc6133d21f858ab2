/* hydrotherm_control.h -- model-based control laws.  The LQI law: LQR with integral action on the
 * engine-temperature error, both valve commands, the hydraulic power in the
 * cost, and a steady-state Kalman filter on the bench's sensors, designed on
 * the linear model of the scenario's plant (hydrotherm_linear.h).  It is an
 * ht_controller, so it runs in `run` (ht_world_set_controller) and on a bench
 * (ht_bench_options.controller).  The MPC (ht_mpc_create) is the same kind of
 * object on the same model. */
#ifndef HYDROTHERM_CONTROL_H
#define HYDROTHERM_CONTROL_H

#include "hydrotherm/hydrotherm.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The scenario's control law: the LQI for controller = lqi, the MPC for
 * controller = mpc (servo valves: both valve commands; poppet valves: the
 * fan's duty through the PWM drive), else ht_bench_controller_create's.  HT_OK, HT_EINVAL (err says why),
 * HT_ESOLVER (no operating point or the Riccati equation failed). */
int ht_scenario_controller_create(const ht_config* c, ht_controller* out, char* err, size_t errlen);

/* The LQI law for c (designed now: a run of the plant to its operating point
 * and a linearization there; about a second). */
int ht_lqi_create(const ht_config* c, ht_controller* out, char* err, size_t errlen);

/* The MPC law for c (controller = mpc): a constrained finite-horizon LQ
 * controller on the LQI's linear model, estimator and integral augmentation,
 * solved as a bound-constrained QP every mpc_step_s (keys mpc_*, lq_weight_*;
 * designed now, like the LQI). */
int ht_mpc_create(const ht_config* c, ht_controller* out, char* err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
