/* hy_servo_linear.c -- linearized servo-solenoid valve and gear motor,
 * Frick (2007) eqs. (2.1)-(2.8) and (2.33), Appendix C.1-C.8.  See
 * hy_servo_linear.h.  Pure functions: no static state, no allocation.
 */
#include "hy_servo_linear.h"

#include <math.h>
#include <stddef.h>

#define SL_PI 3.14159265358979323846

/* Exact unit factors. */
#define IN_M 0.0254                 /* inch                                  */
#define LBF_N 4.4482216152605       /* pound-force                           */
#define LBM_KG 0.45359237           /* pound-mass                            */
#define PSI_PA (LBF_N / (IN_M * IN_M))

void hy_servo_linear_params_thesis(hy_servo_linear_params* p) {
  /* Solenoid (M-file "SOLENOID CONSTANTS"; Table 4.1 agrees): L = 0.02 H,
   * R = 4.3 ohm, N = 1600, a = 0.394 in = 1.0 cm, l_g = 0.0393 in = 1.0 mm. */
  p->L_n_H = 0.02;
  p->R_ohm = 4.3;
  p->N_turns = 1600.0;
  p->a_m = 0.394 * IN_M;
  p->l_g_m = 0.0393 * IN_M;
  /* Permeability.  The M-file uses mu = 4 pi 1e-7 "Henries/inch" with a and
   * l_g in inches, and reads the resulting force, 8.06 i^2, in lbf (it is
   * divided by the spring in lbf/in).  That is what gives Figure 4.1's
   * 3.69 mm (43.6 lbf / 300 lbf/in at i = 10 V / 4.3 ohm).  The same force in
   * SI is 8.06 * 4.448 N/A^2 i^2, i.e. an effective mu = 4 pi 1e-7 * 4.448 =
   * 5.59e-6 H/m with a and l_g in metres.  (Table 4.1's 4.9e-7 H/cm = 4.9e-5
   * H/m would give 1717 N and a 33 mm stroke; the physical mu_0 would give
   * 43.6 N and 0.83 mm.  Neither is Figure 4.1.) */
  p->mu_H_m = 4.0 * SL_PI * 1e-7 * LBF_N;
  /* Spool.  Mass: Table 4.1 prints "146 kg", which is grams (nomenclature:
   * "m_s g"; docs/design-notes.md); the M-file's 10 lbm is an estimate it never uses
   * consistently.  0.146 kg.  The spool is so overdamped (zeta ~ 40) that its
   * response is set by b_v/k_v = 0.13 s whatever the mass. */
  p->m_s_kg = 0.146;
  p->k_v_N_m = 300.0 * LBF_N / IN_M;  /* 300 lbf/in = 52.5 N/mm (Table 4.1)  */
  p->b_v_Ns_m = 40.0 * LBF_N / IN_M;  /* 40 lbf s/in = 7.0 N s/mm (Table 4.1) */
  /* Flow-force geometry from the M-file (the model behind Figures 4.1-4.3):
   * C_d 0.61, w 1.963 in^2/in, phi 69 deg, l 0.5 in = 12.7 mm, rho 0.03251
   * lbm/in^3 = 900 kg/m^3.  (Table 4.1 lists C_d 0.63 and w 3.62 cm^2/cm.) */
  p->Cd = 0.61;
  p->w_m = 1.963 * IN_M;
  p->theta_j_rad = 69.0 * SL_PI / 180.0;
  p->L_d_m = 0.5 * IN_M;
  p->rho_kgm3 = 0.03251 * LBM_KG / (IN_M * IN_M * IN_M);
  /* Appendix C's model reaches exactly F_s/k_v = 3.69 mm (Figure 4.1), so in
   * it the two steady jet forces cancel: they enter with opposite signs and
   * are equal for the symmetric valve.  Eq. (2.5) as printed subtracts both
   * (Merritt: both close the valve); with the M-file's C_d and w that adds
   * 2 x 709 lbf/in to the 300 lbf/in spring and the spool settles at 0.65 mm
   * -- which is the range of Figure 4.4's axis (0-0.7 mm), but not Figure 4.1.
   * The thesis set reproduces Figure 4.1; _CLOSE is the alternative. */
  p->flow_forces = HY_SL_FLOW_FORCES_OPPOSE;
  /* Valve coefficients: the M-file's "guesses", evaluated in its inch-pound
   * units and carried into SI unchanged:
   *   kq = 0.07 C_d w sqrt(P_s/rho) = 20.79 in^2/s  (P_s 2000 psi; rho in
   *        lbm/in^3 without g_c, so this is sqrt(386.09) = 19.65 times smaller
   *        than the same formula in consistent units -- docs/design-notes.md; it is the
   *        value that produced Figures 4.2-4.3),
   *   kc = 0.07 pi w c^2 / (32 mu) = 2.70e-4 in^5/(lbf s), c = 0.0002 in,
   *        mu = 2e-6 lbf s/in^2.
   * (Table 4.1's K_q 494.2 and K_c 0.011 have garbled units; with them the
   * load pressure would be 8.9 MPa, not Figure 4.2's 2.4 MPa.) */
  const double kq_in2_s = 0.07 * 0.61 * 1.963 * sqrt(2000.0 / 0.03251);
  const double kc_in5_lbfs = 0.07 * SL_PI * 1.963 * 0.0002 * 0.0002 / (32.0 * 2e-6);
  p->K_q_m2_s = kq_in2_s * IN_M * IN_M;
  p->K_c_m5_Ns = kc_in5_lbfs * IN_M * IN_M * IN_M * IN_M * IN_M / LBF_N;
  /* Motor (M-file): Cim = 1/9506.97 in^5/(lbf s), so R_i = 9506.97 lbf s/in^5
   * = 4.03e12 Pa s/m^3 (Table 4.1: 400 N s/cm^5); D_m = 0.388 in^3/rev =
   * 1.01 cm^3/rad (Table 4.1); J_m = 0.01 lbf in s^2 = 11.3 kg cm^2 (Table 4.1);
   * B_m = 0.47 lbf in s/rad = 0.0531 N m s/rad (it multiplies rad/s and gives
   * lbf in; Table 4.1's "0.82 N s/cm" is a mis-conversion, docs/design-notes.md). */
  p->R_i_Pa_s_m3 = 9506.97 * LBF_N / (IN_M * IN_M * IN_M * IN_M * IN_M);
  p->D_m_m3_rad = 0.388 / (2.0 * SL_PI) * IN_M * IN_M * IN_M;
  p->J_kgm2 = 0.01 * LBF_N * IN_M;
  p->B_m_Nms_rad = 0.47 * LBF_N * IN_M;
  p->T_L_Nm = 0.0;
  /* Line compliance: the Simulink motor block (Figure C.7) integrates
   * (4 beta / V_t)(Q_L - Cim P_L - D_m w), V_t = 2250 in^3, beta = 2.2e5 psi.
   * Eq. (2.33) prints the coefficient as V_t/(2 beta_e); the figures come from
   * C.7, so V_t/(4 beta_e) is used (Merritt's form with V_t the volume of both
   * lines).  It only sets the pressure time constant (~0.3 s), not the steady
   * state. */
  p->V_t_m3 = 2250.0 * IN_M * IN_M * IN_M;
  p->beta_e_Pa = 2.2e5 * PSI_PA;
  p->p_tank_Pa = 0.0; /* P_t = 0 (M-file, Table 4.1) */
}

void hy_servo_linear_port_pressures(const hy_servo_linear_params* p, double p_supply_Pa,
                                    double p_L_Pa, double* p_A_Pa, double* p_B_Pa) {
  const double mid = 0.5 * (p_supply_Pa + p->p_tank_Pa);
  *p_A_Pa = mid + 0.5 * p_L_Pa;
  *p_B_Pa = mid - 0.5 * p_L_Pa;
}

double hy_servo_linear_solenoid_force(const hy_servo_linear_params* p, double i_A) {
  return 0.25 * p->mu_H_m * p->a_m * p->N_turns * p->N_turns / p->l_g_m * i_A * i_A;
}

void hy_servo_linear_forces_at(const hy_servo_linear_params* p, const hy_servo_linear_state* s,
                               double p_supply_Pa, hy_servo_linear_forces* f) {
  double pA, pB;
  hy_servo_linear_port_pressures(p, p_supply_Pa, s->p_L_Pa, &pA, &pB);
  /* The M-file takes |dP| (Abs blocks of Figure C.3). */
  const double dp1 = fabs(p_supply_Pa - pA), dp2 = fabs(pB - p->p_tank_Pa);
  const double kss = 2.0 * p->Cd * p->w_m * cos(p->theta_j_rad);
  const double ktr = p->L_d_m * p->Cd * p->w_m;
  f->F_s = hy_servo_linear_solenoid_force(p, s->i_A);
  f->F_ss1 = kss * dp1 * s->x_m;
  f->F_ss2 = kss * dp2 * s->x_m;
  f->F_tr1 = ktr * sqrt(2.0 * p->rho_kgm3 * dp1) * s->v_m_s;
  f->F_tr2 = ktr * sqrt(2.0 * p->rho_kgm3 * dp2) * s->v_m_s;
  f->F_spring = p->k_v_N_m * s->x_m;
  f->F_damp = p->b_v_Ns_m * s->v_m_s;
  const double F_ss_net =
      (p->flow_forces == HY_SL_FLOW_FORCES_CLOSE) ? f->F_ss1 + f->F_ss2 : f->F_ss1 - f->F_ss2;
  f->F_net = f->F_s - F_ss_net + (f->F_tr1 - f->F_tr2) - f->F_spring - f->F_damp;
}

int hy_servo_linear_rates(const hy_servo_linear_params* p, const hy_servo_linear_state* s,
                          double u_V, double p_supply_Pa, hy_servo_linear_state* ds) {
  if (!p || !s || !ds) return -1;
  hy_servo_linear_forces f;
  hy_servo_linear_forces_at(p, s, p_supply_Pa, &f);
  const double Q_L = p->K_q_m2_s * s->x_m - p->K_c_m5_Ns * s->p_L_Pa;            /* (2.7) */
  ds->i_A = (u_V - p->R_ohm * s->i_A) / p->L_n_H;                                /* (2.1) */
  ds->x_m = s->v_m_s;
  ds->v_m_s = f.F_net / p->m_s_kg;                                               /* (2.5) */
  ds->p_L_Pa = 4.0 * p->beta_e_Pa / p->V_t_m3 *
               (Q_L - p->D_m_m3_rad * s->omega_rad_s - s->p_L_Pa / p->R_i_Pa_s_m3); /* (2.33) */
  ds->omega_rad_s =
      (p->D_m_m3_rad * s->p_L_Pa - p->B_m_Nms_rad * s->omega_rad_s - p->T_L_Nm) / p->J_kgm2; /* (2.8) */
  return 0;
}

int hy_servo_linear_rates_v(const hy_servo_linear_params* p, const double* y, double u_V,
                            double p_supply_Pa, double* dydt) {
  if (!y || !dydt) return -1;
  const hy_servo_linear_state s = {y[0], y[1], y[2], y[3], y[4]};
  hy_servo_linear_state d;
  const int rc = hy_servo_linear_rates(p, &s, u_V, p_supply_Pa, &d);
  if (rc != 0) return rc;
  dydt[0] = d.i_A;
  dydt[1] = d.x_m;
  dydt[2] = d.v_m_s;
  dydt[3] = d.p_L_Pa;
  dydt[4] = d.omega_rad_s;
  return 0;
}

int hy_servo_linear_steady(const hy_servo_linear_params* p, double u_V, double p_supply_Pa,
                           hy_servo_linear_state* s) {
  if (!p || !s) return -1;
  const double i = u_V / p->R_ohm;
  const double Fs = hy_servo_linear_solenoid_force(p, i);
  /* Line and motor at rest: K_q x = (K_c + 1/R_i + D_m^2/B_m) P_L - D_m T_L/B_m. */
  const double G = p->K_c_m5_Ns + 1.0 / p->R_i_Pa_s_m3 +
                   p->D_m_m3_rad * p->D_m_m3_rad / p->B_m_Nms_rad;
  double x = Fs / p->k_v_N_m, pL = 0.0;
  for (int it = 0; it < 200; ++it) {
    pL = (p->K_q_m2_s * x + p->D_m_m3_rad * p->T_L_Nm / p->B_m_Nms_rad) / G;
    hy_servo_linear_state t = {i, x, 0.0, pL, 0.0};
    hy_servo_linear_forces f;
    hy_servo_linear_forces_at(p, &t, p_supply_Pa, &f);
    /* F_ss is linear in x: F_ss,net = K x; solve k_v x + K x = F_s. */
    const double Fnet_ss =
        (p->flow_forces == HY_SL_FLOW_FORCES_CLOSE) ? f.F_ss1 + f.F_ss2 : f.F_ss1 - f.F_ss2;
    const double K = (x != 0.0) ? Fnet_ss / x : 0.0;
    const double xn = Fs / (p->k_v_N_m + K);
    const double dx = fabs(xn - x);
    x = xn;
    if (dx <= 1e-14 + 1e-12 * fabs(x)) {
      pL = (p->K_q_m2_s * x + p->D_m_m3_rad * p->T_L_Nm / p->B_m_Nms_rad) / G;
      s->i_A = i;
      s->x_m = x;
      s->v_m_s = 0.0;
      s->p_L_Pa = pL;
      s->omega_rad_s = (p->D_m_m3_rad * pL - p->T_L_Nm) / p->B_m_Nms_rad;
      return 0;
    }
  }
  return -1;
}
