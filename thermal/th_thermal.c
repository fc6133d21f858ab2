/* th_thermal.c -- flow maps and heat flows of the two-node model (th_thermal.h). */
#include "th_thermal.h"

#include <math.h>

/* 1 US gallon per minute in m^3/s. */
#define TH_GPM_M3S (3.785411784e-3 / 60.0)
#define TH_RPM_PER_RAD_S (60.0 / 6.28318530717958647692) /* M_PI is not ISO C */

double th_air_speed(const th_air_params* a, double omega_fan_rad_s, double v_ram_ms) {
  const double w = omega_fan_rad_s > 0.0 ? omega_fan_rad_s : 0.0;
  const double v = a->k_v_m_per_rad * w + (1.0 - a->ram_loss) * v_ram_ms;
  return v > 0.0 ? v : 0.0;
}

double th_air_mass_flow(const th_air_params* a, double omega_fan_rad_s, double v_ram_ms) {
  return a->rho_air_kgm3 * a->A_front_m2 * th_air_speed(a, omega_fan_rad_s, v_ram_ms);
}

double th_coolant_mass_flow(const th_coolant_params* c, double omega_pump_rad_s) {
  const double gpm = c->gpm_per_rpm * omega_pump_rad_s * TH_RPM_PER_RAD_S + c->gpm_offset;
  return gpm > 0.0 ? c->rho_w_kgm3 * gpm * TH_GPM_M3S : 0.0;
}

double th_coolant_heat(double m_c_kgs, double c_c_JkgK, double T_hot_K, double T_cold_K) {
  return m_c_kgs * c_c_JkgK * (T_hot_K - T_cold_K);
}

double th_air_heat(double eps, double m_a_kgs, double c_a_JkgK, double T_r_K, double T_amb_K) {
  return eps * m_a_kgs * c_a_JkgK * (T_r_K - T_amb_K);
}

double th_air_heat_inlet(double eps, double m_a_kgs, double c_a_JkgK, double m_c_kgs, double c_c_JkgK,
                         double T_in_K, double T_amb_K) {
  return eps * fmin(m_a_kgs * c_a_JkgK, m_c_kgs * c_c_JkgK) * (T_in_K - T_amb_K);
}
