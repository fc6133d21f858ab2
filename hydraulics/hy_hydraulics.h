/* hy_hydraulics.h -- valve, motor-line and power models of one hydraulic circuit.
 *
 * Pure functions of (parameters, state, inputs): no state is kept here and nothing
 * allocates.  SI units throughout (Pa, m^3/s, m, rad/s, N.m, W).  Equation numbers
 * are those of Frick (2007).
 *
 * One circuit is: a supply at p_supply_Pa, a flow-control valve (servo-solenoid
 * proportional spool, eq. 2.34), a motor line whose load pressure p_L obeys the
 * continuity equation (2.33), and a fixed-displacement gear motor (torque D_m p_L).
 */
#ifndef HY_HYDRAULICS_H
#define HY_HYDRAULICS_H

#ifdef __cplusplus
extern "C" {
#endif

/* Servo-solenoid proportional valve (reduced model: spool follows the command). */
typedef struct hy_valve_params {
  double x_max_m;        /* spool displacement at the full 10 V command          */
  double u_max_V;        /* command that opens the valve fully (10 V)            */
  double Cd;             /* discharge coefficient                                */
  double w_m;            /* orifice area gradient (m^2 of port per m of stroke)  */
  double rho_kgm3;       /* oil density                                          */
  double orifice_scale;  /* multiplies the ideal orifice law; 1/sqrt(386.09)
                            reproduces the thesis M-file (see params.c)          */
  double dp_lam_Pa;      /* pressure scale of the laminar region near dp = 0     */
  double tau_s;          /* first-order spool lag; 0: spool follows at once      */
  double deadband_V;     /* command below which the spool does not move; above
                            it the stroke is x_max (u - deadband)/(u_max -
                            deadband), so u_max still opens it fully (0: none) */
} hy_valve_params;

/* Motor line and gear motor, eqs. (2.33) and (2.8). */
typedef struct hy_motor_params {
  double D_m3_rad;       /* motor displacement per radian                        */
  double R_i_Pa_s_m3;    /* internal leakage resistance (leak flow = p_L / R_i)  */
  double V_t_m3;         /* total compressed volume of the line                  */
  double beta_Pa;        /* effective bulk modulus                               */
  double p_min_Pa;       /* floor of p_L (cavitation / anti-cavitation valve)    */
  double R_cav_Pa_s_m3;  /* resistance of the make-up flow below p_min_Pa        */
} hy_motor_params;

/* Solenoid poppet (cartridge) valve: on/off, with finite opening and closing
 * times.  Its opening s in [0, 1] follows the solenoid command c in {0, 1}
 * with first-order lags: ds/dt = (c - s) / tau_open (opening) or
 * (c - s) / tau_close (closing); a pulse much shorter than tau_open hardly
 * opens it (the thesis's shortest detectable pulse). */
typedef struct hy_poppet_params {
  double K_open;         /* Q = K_open s sqrt(dp) when open (m^3/s/sqrt(Pa))     */
  double tau_open_s;     /* opening time constant                                 */
  double tau_close_s;    /* closing time constant                                 */
  double dp_lam_Pa;      /* laminar region of the root                            */
} hy_poppet_params;

double hy_poppet_rate(const hy_poppet_params* p, double s, int command);
double hy_poppet_flow(const hy_poppet_params* p, double s, double dp_Pa);

/* Clamp a command to [0, u_max]; NaN becomes 0 (valve shut). */
double hy_valve_clamp_command(const hy_valve_params* v, double u_V);

/* Spool position the command asks for: x_max * clamp(u)/u_max. */
double hy_valve_spool_target(const hy_valve_params* v, double u_V);

/* Rate of the spool state under the optional first-order lag
 * (returns 0 where tau_s == 0: then x is the target itself). */
double hy_valve_spool_rate(const hy_valve_params* v, double x_m, double u_V);

/* Orifice coefficient K such that Q = K x sqrt(dp) far from dp = 0:
 * K = orifice_scale * Cd * w / sqrt(rho). */
double hy_valve_coefficient(const hy_valve_params* v);

/* Valve flow to the motor, eq. (2.34), for a spool at x_m and a drop dp_Pa
 * (p_supply - p_L).  The root is regularized: Q = K x dp / (dp^2 + dp_lam^2)^(1/4),
 * which is smooth, odd in dp (flow reverses with the sign of dp), linear for
 * |dp| << dp_lam and equal to K x sqrt(|dp|) sign(dp) for |dp| >> dp_lam.
 * Negative x is treated as closed. */
double hy_valve_flow(const hy_valve_params* v, double x_m, double dp_Pa);

/* Flow the motor line swallows at speed omega and load pressure p_L, eq. (2.33)
 * without the compression term: D_m omega + p_L / R_i. */
double hy_motor_flow(const hy_motor_params* m, double omega_rad_s, double p_L_Pa);

/* Make-up flow into the line when p_L falls below p_min_Pa (0 above it). */
double hy_motor_makeup_flow(const hy_motor_params* m, double p_L_Pa);

/* Load-pressure rate, eq. (2.33) solved for dp_L/dt:
 * (2 beta / V_t) (Q_valve + Q_makeup - D_m omega - p_L / R_i). */
double hy_line_pressure_rate(const hy_motor_params* m, double Q_valve_m3s,
                             double omega_rad_s, double p_L_Pa);

/* Motor torque on the rotor, D_m p_L (eq. 2.8). */
double hy_motor_torque(const hy_motor_params* m, double p_L_Pa);

/* Hydraulic power drawn by the circuit, P_L Q_L (Table 4.3's P_avg integrand),
 * with Q_L the valve flow into the motor line. */
double hy_power(double p_L_Pa, double Q_L_m3s);

/* Motor supply and return pressures of a symmetric valve:
 * p_ms = (p_s + p_L)/2, p_mr = (p_s - p_L)/2 (Appendix C M-file). */
void hy_port_pressures(double p_supply_Pa, double p_L_Pa, double* p_ms_Pa, double* p_mr_Pa);

#ifdef __cplusplus
}
#endif
#endif
