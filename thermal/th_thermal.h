/* th_thermal.h -- lumped engine/radiator thermal model and the flow maps that
 * couple it to the fan and pump rotors.
 *
 * Pure functions of (parameters, state, inputs); SI units (K, W, J/K, kg/s,
 * m/s, rad/s).  Equation numbers are those of Frick (2007).
 *
 * The two-node model, eqs. (2.35)-(2.36):
 *   C_e dT_e/dt = Q_in - m_c c_c (T_e - T_r)
 *   C_r dT_r/dt = -Q_out + m_c c_c (T_e - T_r) - eps m_a c_a (T_r - T_amb)
 * with m_c = f(omega_pump) (Appendix E.2) and m_a = f(omega_fan) (Appendix E.1).
 */
#ifndef TH_THERMAL_H
#define TH_THERMAL_H

#ifdef __cplusplus
extern "C" {
#endif

/* Air through the radiator: v = k_v omega_fan + k_ram v_ram, m_a = rho_a A v,
 * with k_ram = 1 - ram_loss.
 *
 * The fan and the ram air push the same air through the core in series: the
 * ram pressure (a share of 1/2 rho v_ram^2) and the fan's pressure rise together
 * overcome the core's resistance (~ 1/2 rho K v^2).  Pressures add, velocities
 * do not, so a ram speed v_ram raises the face velocity by less than v_ram:
 * with the fan stopped v = sqrt(eta/K) v_ram, and with the fan running the
 * increase per unit of ram speed is smaller still (the fan's curve gives up
 * pressure as the flow through it rises).  k_ram is that effective coupling,
 * one constant for the operating range.  ram_loss = 0 (a zeroed struct, and
 * the thesis's M-file) adds ram air one for one. */
typedef struct th_air_params {
  double k_v_m_per_rad;  /* air speed per fan speed (0.2 m/s per rev/s, Fig. C.13) */
  double rho_air_kgm3;   /* air density                                           */
  double A_front_m2;     /* radiator frontal area                                 */
  double ram_loss;       /* 1 - k_ram: share of the ram speed not seen at the face */
} th_air_params;

/* Coolant through the loop: linear regression of Appendix E.2 in gpm against rpm,
 * clipped at zero: m_c = rho_w * max(0, a rpm + b) [gpm -> m^3/s]. */
typedef struct th_coolant_params {
  double gpm_per_rpm;    /* slope of the regression (0.01124 gpm/rpm)   */
  double gpm_offset;     /* intercept (-1.67494 gpm)                    */
  double rho_w_kgm3;     /* coolant density                             */
} th_coolant_params;

/* Heat flows of the two-node model, all in W, signs as named. */
typedef struct th_heat_flows {
  double Q_coolant_W;    /* engine -> radiator by the coolant, m_c c_c (T_e - T_r) */
  double Q_air_W;        /* radiator -> air, eps m_a c_a (T_r - T_amb)             */
} th_heat_flows;

/* Air speed through the core (m/s).  Negative fan speed blows no air. */
double th_air_speed(const th_air_params* a, double omega_fan_rad_s, double v_ram_ms);

/* Air mass flow (kg/s). */
double th_air_mass_flow(const th_air_params* a, double omega_fan_rad_s, double v_ram_ms);

/* Coolant mass flow (kg/s), clipped at zero. */
double th_coolant_mass_flow(const th_coolant_params* c, double omega_pump_rad_s);

/* Coolant heat transport from a hot node to a cold one: m_c c_c (T_hot - T_cold). */
double th_coolant_heat(double m_c_kgs, double c_c_JkgK, double T_hot_K, double T_cold_K);

/* Radiator-to-air heat with constant effectiveness on the radiator node,
 * eps m_a c_a (T_r - T_amb) (radiator_method 0). */
double th_air_heat(double eps, double m_a_kgs, double c_a_JkgK, double T_r_K, double T_amb_K);

/* Eq. (2.36) as printed (radiator_method 3, docs/physics.md): eps on the
 * coolant's inlet temperature, with eq. (2.9)'s C_min,
 * eps min(m_a c_a, m_c c_c) (T_in - T_amb). */
double th_air_heat_inlet(double eps, double m_a_kgs, double c_a_JkgK, double m_c_kgs, double c_c_JkgK,
                         double T_in_K, double T_amb_K);

#ifdef __cplusplus
}
#endif
#endif
