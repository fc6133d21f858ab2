/* hy_hydraulics.c -- servo valve, motor line and motor (see hy_hydraulics.h). */
#include "hy_hydraulics.h"

#include <math.h>

double hy_valve_clamp_command(const hy_valve_params* v, double u_V) {
  if (!(u_V > 0.0)) return 0.0; /* also catches NaN */
  return u_V > v->u_max_V ? v->u_max_V : u_V;
}

double hy_valve_spool_target(const hy_valve_params* v, double u_V) {
  const double db = v->deadband_V;
  if (db > 0.0) {
    const double u = hy_valve_clamp_command(v, u_V) - db;
    return u > 0.0 ? v->x_max_m * u / (v->u_max_V - db) : 0.0;
  }
  return v->x_max_m * hy_valve_clamp_command(v, u_V) / v->u_max_V;
}

double hy_valve_spool_rate(const hy_valve_params* v, double x_m, double u_V) {
  if (v->tau_s <= 0.0) return 0.0;
  return (hy_valve_spool_target(v, u_V) - x_m) / v->tau_s;
}

double hy_valve_coefficient(const hy_valve_params* v) {
  return v->orifice_scale * v->Cd * v->w_m / sqrt(v->rho_kgm3);
}

double hy_valve_flow(const hy_valve_params* v, double x_m, double dp_Pa) {
  if (x_m <= 0.0) return 0.0;
  const double lam = v->dp_lam_Pa;
  return hy_valve_coefficient(v) * x_m * dp_Pa / sqrt(sqrt(dp_Pa * dp_Pa + lam * lam));
}

double hy_poppet_rate(const hy_poppet_params* p, double s, int command) {
  const double c = command ? 1.0 : 0.0;
  return (c - s) / (c > s ? p->tau_open_s : p->tau_close_s);
}

double hy_poppet_flow(const hy_poppet_params* p, double s, double dp_Pa) {
  if (s <= 0.0) return 0.0;
  if (s > 1.0) s = 1.0;
  const double lam = p->dp_lam_Pa;
  return p->K_open * s * dp_Pa / sqrt(sqrt(dp_Pa * dp_Pa + lam * lam));
}

double hy_motor_flow(const hy_motor_params* m, double omega_rad_s, double p_L_Pa) {
  return m->D_m3_rad * omega_rad_s + p_L_Pa / m->R_i_Pa_s_m3;
}

double hy_motor_makeup_flow(const hy_motor_params* m, double p_L_Pa) {
  return p_L_Pa < m->p_min_Pa ? (m->p_min_Pa - p_L_Pa) / m->R_cav_Pa_s_m3 : 0.0;
}

double hy_line_pressure_rate(const hy_motor_params* m, double Q_valve_m3s,
                             double omega_rad_s, double p_L_Pa) {
  const double net = Q_valve_m3s + hy_motor_makeup_flow(m, p_L_Pa) -
                     hy_motor_flow(m, omega_rad_s, p_L_Pa);
  return 2.0 * m->beta_Pa / m->V_t_m3 * net;
}

double hy_motor_torque(const hy_motor_params* m, double p_L_Pa) {
  return m->D_m3_rad * p_L_Pa;
}

double hy_power(double p_L_Pa, double Q_L_m3s) { return p_L_Pa * Q_L_m3s; }

void hy_port_pressures(double p_supply_Pa, double p_L_Pa, double* p_ms_Pa, double* p_mr_Pa) {
  *p_ms_Pa = 0.5 * (p_supply_Pa + p_L_Pa);
  *p_mr_Pa = 0.5 * (p_supply_Pa - p_L_Pa);
}
