/* pid.c -- discrete PID of eq. (2.37) with the thesis's filters and clamps. */
#include "pid.h"

#include <math.h>

#define HT_TWO_PI 6.28318530717958647692

double ht_pid_reference(const ht_controller_params* p, double t_s) {
  return p->T_ref_offset_K + p->T_ref_amplitude_K * sin(HT_TWO_PI * t_s / p->T_ref_period_s);
}

static double clamp(double x, double lo, double hi) { return x < lo ? lo : (x > hi ? hi : x); }

void ht_pid_step(const ht_controller_params* p, ht_pid_state* st, double T_engine_K,
                 double T_ref_K, ht_pid_out* out) {
  const double dt = p->period_s;
  const double e = p->error_scale * (T_engine_K - T_ref_K);
  if (!st->started) {
    st->filt = e; /* no derivative kick at the first sample */
    st->started = 1;
  }
  /* derivative through a/(s+a): exact discretization of the lag f' = a (e - f) */
  const double a = p->deriv_pole_rad_s;
  const double d = a * (e - st->filt);
  st->filt += (1.0 - exp(-a * dt)) * (e - st->filt);
  /* forward-Euler integrator with saturation (anti-windup) */
  st->integ = clamp(st->integ + p->K_I * e * dt, p->int_min, p->int_max);
  const double raw = st->integ + p->K_P * e + p->K_D * d;
  out->e = e;
  out->deriv = d;
  out->raw = raw;
  out->u_fan_V = clamp(p->K_f_fan * raw, p->u_min_fan_V, p->u_max_V);
  out->u_pump_V = clamp(p->K_f_pump * raw, p->u_min_pump_V, p->u_max_V);
}
