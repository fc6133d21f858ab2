/* hy_servo_linear.h -- the linearized electro-hydraulic model of Frick (2007),
 * chapter 2 and Appendix C.1-C.8: a servo-solenoid valve with solenoid and
 * spool dynamics driving a gear motor.
 *
 *   solenoid   L_n di/dt = u - R i                                    (2.1)
 *              F_s = (mu a N^2 / (4 l_g)) i^2                          (2.2)
 *   flow force F_ss,k = 2 C_d w cos(theta_j) |dP_k| x                  (2.3)
 *              F_tr,k = L_d C_d w sqrt(2 rho |dP_k|) dx/dt             (2.4)
 *   spool      m_s x'' = F_s - F_ss,net + (F_tr1 - F_tr2) - k_v x - b_v x'   (2.5)
 *   valve      Q_L = K_q x - K_c P_L                                   (2.7)
 *   line       Q_L = D_m w + P_L / R_i + (V_t / (4 beta_e)) dP_L/dt    (2.6)+(2.33)
 *   motor      J dw/dt = D_m P_L - B_m w - T_L                         (2.8)
 *
 * with dP_1 = P_s - P_A (fluid leaving the supply chamber to port A) and
 * dP_2 = P_B - P_T (port B to tank), P_A = (P_s + P_T + P_L)/2 and
 * P_B = (P_s + P_T - P_L)/2 (the symmetric valve of the M-file's plots).
 *
 * F_ss,net is F_ss1 - F_ss2 (HY_SL_FLOW_FORCES_OPPOSE, Appendix C's model,
 * which is what Figure 4.1 shows) or F_ss1 + F_ss2 (HY_SL_FLOW_FORCES_CLOSE,
 * eq. 2.5 as printed: both jets close the valve, Merritt 1967).  See
 * hy_servo_linear.c for why the thesis parameter set uses the first.
 *
 * Pure functions, no allocation, SI units (A, V, m, m/s, Pa, rad/s, N, N.m).
 * The motor angle is not a state here (the M-file's motor spring G is 0).
 */
#ifndef HY_SERVO_LINEAR_H
#define HY_SERVO_LINEAR_H

#ifdef __cplusplus
extern "C" {
#endif

enum { HY_SL_FLOW_FORCES_OPPOSE = 0, HY_SL_FLOW_FORCES_CLOSE = 1 };

typedef struct hy_servo_linear_params {
  /* solenoid, eqs. (2.1)-(2.2) */
  double L_n_H;          /* coil inductance                                    */
  double R_ohm;          /* coil resistance                                    */
  double N_turns;        /* coil turns                                         */
  double mu_H_m;         /* armature permeability (effective, see the .c)      */
  double a_m;            /* contact length                                     */
  double l_g_m;          /* reluctance gap                                     */
  /* spool, eqs. (2.3)-(2.5) */
  double m_s_kg;         /* spool mass                                         */
  double k_v_N_m;        /* centring spring                                    */
  double b_v_Ns_m;       /* spool damping                                      */
  double Cd;             /* discharge coefficient in the flow forces           */
  double w_m;            /* orifice area gradient (m^2 per m of stroke)        */
  double theta_j_rad;    /* jet angle                                          */
  double L_d_m;          /* damping length between the lands                   */
  double rho_kgm3;       /* oil density                                        */
  int flow_forces;       /* HY_SL_FLOW_FORCES_OPPOSE or _CLOSE                 */
  /* valve flow, eq. (2.7) */
  double K_q_m2_s;       /* flow gain (m^3/s per m of spool)                   */
  double K_c_m5_Ns;      /* flow-pressure coefficient (m^3/s per Pa)           */
  /* motor line and motor, eqs. (2.6), (2.33), (2.8) */
  double R_i_Pa_s_m3;    /* internal leakage resistance                        */
  double V_t_m3;         /* total compressed volume of both motor lines        */
  double beta_e_Pa;      /* effective bulk modulus                             */
  double D_m_m3_rad;     /* motor displacement per radian                      */
  double J_kgm2;         /* motor + load inertia                               */
  double B_m_Nms_rad;    /* motor viscous damping                              */
  double T_L_Nm;         /* constant load torque                               */
  double p_tank_Pa;      /* tank (return) pressure P_T                         */
} hy_servo_linear_params;

/* The five states, in this order (HY_SL_NSTATE doubles). */
typedef struct hy_servo_linear_state {
  double i_A;            /* solenoid current                                   */
  double x_m;            /* spool displacement                                 */
  double v_m_s;          /* spool velocity                                     */
  double p_L_Pa;         /* load pressure P_A - P_B                            */
  double omega_rad_s;    /* motor speed                                        */
} hy_servo_linear_state;
#define HY_SL_NSTATE 5

/* Forces on the spool at a state (all N, magnitudes as eqs. 2.2-2.4). */
typedef struct hy_servo_linear_forces {
  double F_s;            /* solenoid                                           */
  double F_ss1, F_ss2;   /* steady flow forces, P->A and B->T                  */
  double F_tr1, F_tr2;   /* transient flow forces                              */
  double F_spring;       /* k_v x                                              */
  double F_damp;         /* b_v x'                                             */
  double F_net;          /* m_s x''                                            */
} hy_servo_linear_forces;

/* Table 4.1 and the linearized-model M-file (Appendix C) in SI; the
 * conversions are explained in hy_servo_linear.c.  The thesis ran it at a
 * supply of 2000 psi = HY_SL_THESIS_SUPPLY_PA and a 10 V step. */
#define HY_SL_THESIS_SUPPLY_PA (2000.0 * 6894.757293168361)
void hy_servo_linear_params_thesis(hy_servo_linear_params* p);

/* Motor supply and return pressures P_A, P_B for a load pressure. */
void hy_servo_linear_port_pressures(const hy_servo_linear_params* p, double p_supply_Pa,
                                    double p_L_Pa, double* p_A_Pa, double* p_B_Pa);

/* Solenoid force, eq. (2.2). */
double hy_servo_linear_solenoid_force(const hy_servo_linear_params* p, double i_A);

/* All spool forces at a state. */
void hy_servo_linear_forces_at(const hy_servo_linear_params* p, const hy_servo_linear_state* s,
                               double p_supply_Pa, hy_servo_linear_forces* f);

/* Time derivatives of the state for coil voltage u_V and supply p_supply_Pa.
 * Returns 0, or -1 for a NULL argument. */
int hy_servo_linear_rates(const hy_servo_linear_params* p, const hy_servo_linear_state* s,
                          double u_V, double p_supply_Pa, hy_servo_linear_state* ds);

/* The same on arrays of HY_SL_NSTATE doubles (for an integrator's state vector). */
int hy_servo_linear_rates_v(const hy_servo_linear_params* p, const double* y, double u_V,
                            double p_supply_Pa, double* dydt);

/* Equilibrium for a constant voltage (i = u/R, x' = 0, all rates 0), by
 * fixed-point iteration on the flow-force stiffness.  Returns 0, or -1 when
 * it does not converge in 200 iterations. */
int hy_servo_linear_steady(const hy_servo_linear_params* p, double u_V, double p_supply_Pa,
                           hy_servo_linear_state* s);

#ifdef __cplusplus
}
#endif
#endif
