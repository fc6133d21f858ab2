/* yardstick.h -- the thesis bench's reduced plant in plain C, integrated by CVODE.
 *
 * A benchmark yardstick, kept in bench/ only: the same hydraulic and thermal C
 * functions (hy_*, th_*) as the Simbody-backed plant, the rotor equation
 *   J domega/dt = D_m p_L - B_m omega - T_L
 * written out in C instead of Simbody bodies and forces, the same PID
 * (ht_pid_step), the same sample schedule and the same restart rule as
 * plugin/world.cpp.  What the Simbody run costs beyond this is the price of the
 * Simbody layer.
 *
 * State (YD_NY = 7), SI units:
 *   y[0] omega_fan   rad/s    y[1] omega_pump  rad/s
 *   y[2] p_L fan     Pa       y[3] p_L pump    Pa
 *   y[4] T_engine    K        y[5] T_radiator  K
 *   y[6] E_hyd       J        (integral of the hydraulic power, for P_avg)
 * The rotor angles play no part in the equations and are left out.
 *
 * Supported: the rigid-hub, no-spool-lag servo plant under the PID or the
 * open-loop schedule (every thesis scenario).  yd_create refuses the rest.
 */
#ifndef HT_BENCH_YARDSTICK_H
#define HT_BENCH_YARDSTICK_H

#include <stddef.h>

#include "rig.h"
#include "hy_hydraulics.h"
#include "pid.h"
#include "th_thermal.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { YD_OMEGA_FAN, YD_OMEGA_PUMP, YD_P_FAN, YD_P_PUMP, YD_T_ENGINE, YD_T_RADIATOR, YD_E_HYD, YD_NY };

/* Constant after yd_create: everything the right-hand side and the sampler read. */
typedef struct yd_model {
  hy_valve_params valve[2];      /* fan, pump valves                             */
  hy_motor_params motor[2];      /* fan, pump motor lines                        */
  double p_supply_Pa[2];         /* supply pressures                             */
  double J_kgm2[2];              /* rotor inertias                               */
  double B_Nms_rad[2];           /* rotor damping                                */
  double T_load_Nm[2];           /* constant load torques                        */
  double C_engine_JK;            /* engine heat capacity                         */
  double C_radiator_JK;          /* radiator heat capacity                       */
  double c_coolant_JkgK;         /* coolant specific heat                        */
  th_coolant_params coolant;     /* pump speed -> coolant mass flow              */
  th_air_params air;             /* fan speed (+ ram) -> air mass flow           */
  double eps;                    /* radiator effectiveness                       */
  int radiator_inlet;            /* radiator_method 3: eps on the coolant inlet  */
  double c_air_JkgK;             /* air specific heat                            */
  double Q_out_W;                /* constant loss from the radiator              */
  double UA_out_WK;              /* conductance of that loss to the cell air      */
  double Q_heater0_W;            /* heater default (the heat input's Q0)         */
  double heater_eta;             /* share of it that reaches the engine          */
  ht_controller_params ctl;      /* controller (ht_bench_controller_params)      */
  ht_schedule sched[HT_NINPUTS]; /* input schedules as ht_bench_build makes them */
  double rtol;                   /* relative tolerance                           */
  double atol[YD_NY];            /* absolute tolerances (world.cpp's, scaled)    */
  double reinit_du_V;            /* restart when a command jumps more than this  */
  long jac_every_steps;          /* CVODE steps between Jacobian updates (as the
                                    world: ht_run_options_default; 0 CVODE's own) */
  double y0[YD_NY];              /* initial state                                */
} yd_model;

/* Inputs held between samples. */
typedef struct yd_inputs {
  double u_V[2];                 /* fan, pump valve commands                     */
  double Q_in_W;                 /* heater power                                 */
  double v_ram_ms;               /* ram-air speed                                */
  double T_amb_K;                /* ambient temperature                          */
} yd_inputs;

typedef struct yd_stats {
  long steps;                    /* CVODE steps                                  */
  long rhs_evals;                /* all RHS calls (solver + Jacobian DQ)         */
  long rhs_evals_jac;            /* of which for difference-quotient Jacobians   */
  long jac_evals;                /* Jacobian evaluations                         */
  long err_test_fails;           /* local error test failures                    */
  long nonlin_fails;             /* nonlinear convergence failures               */
  long events;                   /* controller samples                           */
  long reinits;                  /* CVODE restarts                               */
} yd_stats;

typedef struct yd_plant yd_plant; /* model + run data (opaque)                  */

/* Reads the plant from a configuration exactly as ht_bench_build does.
 * Returns NULL with a message in err for an unsupported configuration. */
yd_plant* yd_create(const ht_config* c, char* err, size_t errlen);
void yd_free(yd_plant** p);

/* Called after every sample (and once at t = 0); nonzero stops the run. */
typedef int (*yd_sample_fn)(const yd_plant* p, void* user);

/* Runs from the current time to t_end_s: the first call takes the sample at
 * t = 0 and creates CVODE.  0 ok, <0 solver failure (message in yd_errmsg). */
int yd_run(yd_plant* p, double t_end_s, yd_sample_fn fn, void* user);

double yd_time(const yd_plant* p);
const double* yd_state(const yd_plant* p);    /* YD_NY values at yd_time      */
const yd_inputs* yd_get_inputs(const yd_plant* p);
const yd_model* yd_get_model(const yd_plant* p);
void yd_get_stats(const yd_plant* p, yd_stats* s);
const char* yd_errmsg(const yd_plant* p);

/* The right-hand side alone (ht_cv_rhs_fn shape; user is the yd_plant), for
 * timing it in isolation.  Counts its calls. */
int yd_rhs(double t, const double* y, double* ydot, void* user);
long yd_rhs_calls(const yd_plant* p);

#ifdef __cplusplus
}
#endif
#endif
