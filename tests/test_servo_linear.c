/* test_servo_linear.c -- the linearized electro-hydraulic valve and motor of
 * hy_servo_linear.h against Frick (2007) Figures 4.1-4.3 and its M-file.
 *
 * A 10 V step at 13.79 MPa supply is integrated here with fixed-step RK4
 * (dt = 10 us, 5 s; the fastest pole, b_v/m_s = 4.8e4 1/s, gives
 * lambda dt = -0.48, well inside RK4's stability region).  Expected values are
 * computed in this file from the M-file's inch-pound numbers, independently of
 * the SI conversions in hy_servo_linear.c:
 *   x_ss = F_s/k_v = 0.25 (4 pi 1e-7) 1600^2 (0.394/0.0393) (10/4.3)^2 / 300 in
 *        = 3.69 mm (Figure 4.1);
 *   P_L  = kq x / (D_m^2/B_m + kc + Cim)  ->  P_A, P_B = (P_s +- P_L)/2,
 *          about 1,200 kPa above/below half supply (Figure 4.2);
 *   w    = D_m P_L / B_m  (Figure 4.3 plots 2.5 w: the M-file's factor).
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include "hy_servo_linear.h"

#define PI 3.14159265358979323846
#define IN_M 0.0254
#define LBF_N 4.4482216152605
#define PSI_PA 6894.757293168361

static double rel(double a, double b) { return fabs(a - b) / fabs(b); }

/* The M-file's steady state, in its own units (in, lbf, s, psi). */
typedef struct mfile_steady {
  double x_in, PL_psi, omega_rad_s, Fs_lbf;
} mfile_steady;

static mfile_steady mfile(void) {
  mfile_steady m;
  const double i = 10.0 / 4.3;
  m.Fs_lbf = 0.25 * 1600.0 * 1600.0 * 4.0 * PI * 1e-7 * (0.394 / 0.0393) * i * i;
  m.x_in = m.Fs_lbf / 300.0;
  const double kq = 0.07 * 0.61 * 1.963 * sqrt(2000.0 / 0.03251);
  const double kc = 0.07 * PI * 1.963 * 0.0002 * 0.0002 / (32.0 * 2e-6);
  const double Cim = 1.0 / 9506.97, Dm = 0.388 / (2.0 * PI), Bm = 0.47;
  m.PL_psi = kq * m.x_in / (Dm * Dm / Bm + kc + Cim);
  m.omega_rad_s = Dm * m.PL_psi / Bm;
  return m;
}

static void rk4(const hy_servo_linear_params* p, double* y, double u, double ps, double dt) {
  double k1[HY_SL_NSTATE], k2[HY_SL_NSTATE], k3[HY_SL_NSTATE], k4[HY_SL_NSTATE], t[HY_SL_NSTATE];
  assert_int_equal(hy_servo_linear_rates_v(p, y, u, ps, k1), 0);
  for (int i = 0; i < HY_SL_NSTATE; ++i) t[i] = y[i] + 0.5 * dt * k1[i];
  assert_int_equal(hy_servo_linear_rates_v(p, t, u, ps, k2), 0);
  for (int i = 0; i < HY_SL_NSTATE; ++i) t[i] = y[i] + 0.5 * dt * k2[i];
  assert_int_equal(hy_servo_linear_rates_v(p, t, u, ps, k3), 0);
  for (int i = 0; i < HY_SL_NSTATE; ++i) t[i] = y[i] + dt * k3[i];
  assert_int_equal(hy_servo_linear_rates_v(p, t, u, ps, k4), 0);
  for (int i = 0; i < HY_SL_NSTATE; ++i) y[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

/* 10 V step from rest; y holds the state at t_end; x_half the spool at 0.5 s. */
static void step_10V(const hy_servo_linear_params* p, double t_end, double* y, double* x_half,
                     double* i_tau) {
  const double dt = 1e-5, ps = 13.79e6;
  for (int i = 0; i < HY_SL_NSTATE; ++i) y[i] = 0.0;
  const long n = lround(t_end / dt), n_half = lround(0.5 / dt), n_tau = lround(0.02 / 4.3 / dt);
  for (long k = 1; k <= n; ++k) {
    rk4(p, y, 10.0, ps, dt);
    if (k == n_half && x_half) *x_half = y[1];
    if (k == n_tau && i_tau) *i_tau = y[0];
  }
}

static void test_parameters_table_4_1(void** st) {
  (void)st;
  hy_servo_linear_params p;
  hy_servo_linear_params_thesis(&p);
  /* Table 4.1 in its units, to its printed precision */
  assert_true(rel(p.k_v_N_m / 1e3, 52.5) < 0.005);         /* N/mm        */
  assert_true(rel(p.b_v_Ns_m / 1e3, 7.0) < 0.005);         /* N s/mm      */
  assert_true(rel(p.m_s_kg * 1e3, 146.0) < 1e-12);         /* g           */
  assert_true(rel(p.D_m_m3_rad * 1e6, 1.01) < 0.005);      /* cm^3/rad    */
  assert_true(rel(p.J_kgm2 * 1e4, 11.3) < 0.005);          /* kg cm^2     */
  assert_true(rel(p.R_i_Pa_s_m3 * 1e-10, 400.0) < 0.01);   /* N s/cm^5    */
  assert_true(rel(p.L_d_m * 1e3, 12.7) < 1e-9);            /* mm          */
  assert_true(rel(p.a_m * 1e2, 1.0) < 0.002);              /* cm          */
  assert_true(rel(p.l_g_m * 1e3, 1.0) < 0.003);            /* mm          */
  assert_true(rel(p.theta_j_rad, 1.2) < 0.005);            /* rad         */
  assert_true(rel(p.rho_kgm3, 900.0) < 0.001);             /* kg/m^3      */
  /* Motor damping multiplies rad/s and gives lbf in: 0.47 lbf in s */
  assert_true(rel(p.B_m_Nms_rad, 0.47 * LBF_N * IN_M) < 1e-12);
}

static void test_solenoid_circuit(void** st) {
  (void)st;
  hy_servo_linear_params p;
  hy_servo_linear_params_thesis(&p);
  double y[HY_SL_NSTATE], i_tau = 0.0;
  step_10V(&p, 0.05, y, NULL, &i_tau);
  /* eq. (2.1): i = (V/R)(1 - exp(-t R/L)); 63.2 % at t = L/R */
  const double i_ss = 10.0 / 4.3;
  assert_true(rel(i_tau, i_ss * (1.0 - exp(-1.0))) < 1e-3);
  assert_true(rel(y[0], i_ss * (1.0 - exp(-0.05 * 4.3 / 0.02))) < 1e-6);
  /* eq. (2.2) in SI equals the M-file's force in lbf times 4.448 N/lbf */
  const mfile_steady m = mfile();
  assert_true(rel(hy_servo_linear_solenoid_force(&p, i_ss), m.Fs_lbf * LBF_N) < 1e-9);
}

static void test_step_10V_figures(void** st) {
  (void)st;
  hy_servo_linear_params p;
  hy_servo_linear_params_thesis(&p);
  double y[HY_SL_NSTATE], x_half = 0.0;
  step_10V(&p, 5.0, y, &x_half, NULL);
  const mfile_steady m = mfile();
  const double ps = 13.79e6;
  double pA, pB;
  hy_servo_linear_port_pressures(&p, ps, y[3], &pA, &pB);
  const double rpm = y[4] * 60.0 / (2.0 * PI);
  print_message("10 V step at 5 s: x %.4f mm (Fig 4.1: 3.69), P_A - Ps/2 %+.1f kPa, "
                "P_B - Ps/2 %+.1f kPa (Fig 4.2: +-1200), speed %.1f rpm physical, "
                "%.1f rpm x2.5 (Fig 4.3: ~1016)\n",
                y[1] * 1e3, (pA - ps / 2) / 1e3, (pB - ps / 2) / 1e3, rpm, 2.5 * rpm);
  /* Figure 4.1: about 3.69 mm, reached quickly */
  assert_true(fabs(y[1] * 1e3 - 3.69) < 0.01);
  assert_true(rel(y[1], m.x_in * IN_M) < 1e-4);
  assert_true(x_half > 0.95 * y[1]);
  assert_true(fabs(y[2]) < 1e-9); /* spool at rest */
  /* Figure 4.2: about 1200 kPa above/below half the supply */
  assert_true(fabs((pA - ps / 2) / 1e3 - 1200.0) < 60.0);
  assert_true(fabs((ps / 2 - pB) / 1e3 - 1200.0) < 60.0);
  assert_true(pA / 1e3 < 8500.0 && pB / 1e3 > 5500.0); /* the figure's axis */
  /* ... and exactly the M-file's linear steady state (its 2000 psi supply is
   * 13.79 MPa; the steady P_L does not depend on P_s) */
  assert_true(rel(y[3], m.PL_psi * PSI_PA) < 1e-3);
  /* Figure 4.3 plots 2.5 times the speed.  The physics: w = D_m P_L / B_m */
  assert_true(rel(y[4], m.omega_rad_s) < 1e-3);
  /* the plotted 2.5 w is within 12 % of the text's 1016 rpm (we get ~1117) */
  assert_true(fabs(2.5 * rpm - 1016.0) < 0.12 * 1016.0);
  /* the closed-form equilibrium agrees with the integration */
  hy_servo_linear_state s;
  assert_int_equal(hy_servo_linear_steady(&p, 10.0, ps, &s), 0);
  assert_true(rel(s.x_m, y[1]) < 1e-6);
  assert_true(rel(s.p_L_Pa, y[3]) < 1e-4);
  assert_true(rel(s.omega_rad_s, y[4]) < 1e-4);
}

/* Steady spool displacement = F_s / k_v with the flow forces at their steady
 * values: with the thesis set (Appendix C model) the steady jet forces of the
 * two metering orifices cancel and the transient ones vanish with x' = 0, so
 * x = F_s/k_v; with both jets closing the valve (eq. 2.5 as printed) the
 * spring is stiffened by 2 C_d w cos(theta) (dP_1 + dP_2). */
static void test_steady_spool_flow_forces(void** st) {
  (void)st;
  const double ps = 13.79e6, i = 10.0 / 4.3;
  for (int mode = 0; mode < 2; ++mode) {
    hy_servo_linear_params p;
    hy_servo_linear_params_thesis(&p);
    p.flow_forces = mode ? HY_SL_FLOW_FORCES_CLOSE : HY_SL_FLOW_FORCES_OPPOSE;
    double y[HY_SL_NSTATE];
    step_10V(&p, 5.0, y, NULL, NULL);
    /* F_s from eq. (2.2), in this file's numbers */
    const double Fs = 0.25 * p.mu_H_m * p.a_m * 1600.0 * 1600.0 / p.l_g_m * i * i;
    /* the steady flow forces at the reached pressures, eq. (2.3) */
    const double dp = (ps - 0.0 - y[3]) / 2.0; /* P_s - P_A = P_B - P_T */
    const double kss = 2.0 * 0.61 * (1.963 * IN_M) * cos(69.0 * PI / 180.0) * dp;
    const double Fss_net = mode ? 2.0 * kss * y[1] : 0.0;
    assert_true(rel(y[1], (Fs - Fss_net) / p.k_v_N_m) < 1e-5);
    hy_servo_linear_forces f;
    const hy_servo_linear_state s = {y[0], y[1], y[2], y[3], y[4]};
    hy_servo_linear_forces_at(&p, &s, ps, &f);
    assert_true(rel(f.F_ss1, kss * y[1]) < 1e-9 && rel(f.F_ss2, kss * y[1]) < 1e-9);
    assert_true(fabs(f.F_tr1) < 1e-6 && fabs(f.F_tr2) < 1e-6);
    hy_servo_linear_state e;
    assert_int_equal(hy_servo_linear_steady(&p, 10.0, ps, &e), 0);
    assert_true(rel(e.x_m, y[1]) < 1e-6);
    if (mode) {
      print_message("both jets closing: x %.3f mm, P_L %.0f kPa\n", y[1] * 1e3, y[3] / 1e3);
      assert_true(y[1] < 1e-3); /* far below Figure 4.1's 3.69 mm */
    }
  }
}

/* Flow continuity at an arbitrary state: what the valve passes (eq. 2.7)
 * equals what the motor swallows, leaks and compresses (eqs. 2.6/2.33);
 * torque balance eq. (2.8). */
static void test_continuity_and_torque(void** st) {
  (void)st;
  hy_servo_linear_params p;
  hy_servo_linear_params_thesis(&p);
  const hy_servo_linear_state s = {1.7, 2.1e-3, 0.01, 3.0e6, 30.0};
  hy_servo_linear_state d;
  assert_int_equal(hy_servo_linear_rates(&p, &s, 7.0, 13.79e6, &d), 0);
  const double QL = p.K_q_m2_s * s.x_m - p.K_c_m5_Ns * s.p_L_Pa;
  const double out = p.D_m_m3_rad * s.omega_rad_s + s.p_L_Pa / p.R_i_Pa_s_m3 +
                     p.V_t_m3 / (4.0 * p.beta_e_Pa) * d.p_L_Pa;
  assert_true(rel(out, QL) < 1e-12);
  assert_true(rel(p.J_kgm2 * d.omega_rad_s, p.D_m_m3_rad * s.p_L_Pa - p.B_m_Nms_rad * s.omega_rad_s) <
              1e-12);
  assert_true(d.x_m == s.v_m_s);
  assert_true(rel(p.L_n_H * d.i_A, 7.0 - p.R_ohm * s.i_A) < 1e-12);
  assert_int_equal(hy_servo_linear_rates(&p, NULL, 7.0, 13.79e6, &d), -1);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_parameters_table_4_1),
      cmocka_unit_test(test_solenoid_circuit),
      cmocka_unit_test(test_step_10V_figures),
      cmocka_unit_test(test_steady_spool_flow_forces),
      cmocka_unit_test(test_continuity_and_torque),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
