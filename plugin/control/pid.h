/* pid.h -- the thesis's discrete PID law (eq. 2.37, Figure D.2) as a pure function.
 *
 * u_fan  = clamp(K_f,fan  (I + K_P e + K_D d), u_min_fan,  u_max)
 * u_pump = clamp(K_f,pump (I + K_P e + K_D d), u_min_pump, u_max)
 * with e = error_scale (T_engine - T_ref), I the integral of K_I e held in
 * [int_min, int_max] (the lower bound is the thesis's anti-windup), and d the
 * derivative of e through the unity-gain low pass a/(s + a): with f a first-order
 * lag of e, d = a (e - f).  Figure D.2's block after du/dt is 0.6/(0.6 s + 0.6)
 * = 1/(s + 1), so the bench's a is 1 rad/s (deriv_pole_rad_s).  The state (I, f) is the caller's: nothing is hidden.
 */
#ifndef HT_PID_H
#define HT_PID_H

#include "hydrotherm/hydrotherm_controller.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct ht_pid_state {
  double integ;      /* integrator I (V before the intensity factor)   */
  double filt;       /* low-passed error f (error units)               */
  int started;       /* 0 until the first sample has initialized filt  */
} ht_pid_state;

typedef struct ht_pid_out {
  double e;          /* scaled error                                   */
  double deriv;      /* filtered derivative d                          */
  double raw;        /* I + K_P e + K_D d, before intensity and clamps */
  double u_fan_V;
  double u_pump_V;
} ht_pid_out;

/* Reference temperature at time t. */
double ht_pid_reference(const ht_controller_params* p, double t_s);

/* One sample: updates st with error T_engine - T_ref measured at this sample
 * and returns the commands to hold until the next one. */
void ht_pid_step(const ht_controller_params* p, ht_pid_state* st, double T_engine_K,
                 double T_ref_K, ht_pid_out* out);

#ifdef __cplusplus
}
#endif
#endif
