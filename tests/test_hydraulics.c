/* test_hydraulics.c -- the valve, motor-line and motor models of hy_hydraulics.h
 * against eqs. (2.33)-(2.34) of Frick (2007) and the Appendix C M-file.
 *
 * Every expected value is computed here from the physics (or from the M-file's
 * own inch-pound numbers), never copied from the code under test:
 *   - the orifice law Q = K x sqrt(dp) far from dp = 0, its odd symmetry, and the
 *     laminar region near 0 (slope K x / sqrt(dp_lam), Lipschitz-continuous);
 *   - command clamping, the spool lag, a blocked motor's pressure rate
 *     2 beta / V_t * Q, the make-up flow below p_min;
 *   - the steady state of an 8 V step (M-file model: J w' = D p_L - B w,
 *     Q_valve(p_L) = D w + p_L / R_i) solved by bisection, in SI from the
 *     config defaults and in inch-pound units from the M-file's constants.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>

#include <cmocka.h>

#include "hy_hydraulics.h"
#include "hydrotherm/hydrotherm.h"

#define PI 3.14159265358979323846
#define RPM_PER_RAD_S (60.0 / (2.0 * PI))

/* Exact unit factors, written out here (not taken from config_keys.def). */
#define IN_M 0.0254                  /* m per inch (exact)                      */
#define LBM_KG 0.45359237            /* kg per lbm (exact)                      */
#define G_N 9.80665                  /* standard gravity, m/s^2 (exact)         */
#define LBF_N (LBM_KG * G_N)         /* N per lbf                               */
#define PSI_PA (LBF_N / (IN_M * IN_M))
#define IN3_M3 (IN_M * IN_M * IN_M)
#define LBFIN_NM (LBF_N * IN_M)

/*------------------------------------------------------------------------------
 * helpers
 *----------------------------------------------------------------------------*/
static double cfg(const ht_config* c, const char* key) {
  double v = NAN;
  assert_int_equal(ht_config_get(c, key, &v), HT_OK);
  return v;
}

static double rel(double a, double b) { return fabs(a - b) / fabs(b); }

/* Valve and motor parameters of one circuit from the configuration defaults. */
static hy_valve_params valve_from(const ht_config* c) {
  hy_valve_params v;
  v.x_max_m = cfg(c, "x_max_m");
  v.u_max_V = cfg(c, "u_max_V");
  v.Cd = cfg(c, "Cd");
  v.w_m = cfg(c, "w_m");
  v.rho_kgm3 = cfg(c, "rho_oil_kgm3");
  v.orifice_scale = cfg(c, "orifice_scale");
  v.dp_lam_Pa = cfg(c, "dp_lam_Pa");
  v.tau_s = cfg(c, "tau_valve_s");
  v.deadband_V = cfg(c, "valve_deadband_V");
  return v;
}

static hy_motor_params motor_from(const ht_config* c, int fan) {
  hy_motor_params m;
  m.D_m3_rad = cfg(c, fan ? "D_fan_m3_rad" : "D_pump_m3_rad");
  m.R_i_Pa_s_m3 = cfg(c, "R_i_Pa_s_m3");
  m.V_t_m3 = cfg(c, fan ? "V_t_fan_m3" : "V_t_pump_m3");
  m.beta_Pa = cfg(c, "beta_Pa");
  m.p_min_Pa = cfg(c, "p_min_Pa");
  m.R_cav_Pa_s_m3 = cfg(c, "R_cav_Pa_s_m3");
  return m;
}

/* A valve with round numbers for the law tests. */
static hy_valve_params test_valve(void) {
  hy_valve_params v = {.x_max_m = 3e-3, .u_max_V = 10.0, .Cd = 0.63, .w_m = 0.036,
                       .rho_kgm3 = 900.0, .orifice_scale = 0.05, .dp_lam_Pa = 1e4,
                       .tau_s = 0.0};
  return v;
}

/* K of Q = K x sqrt(dp), written from eq. (2.34) in consistent units. */
static double K_expected(const hy_valve_params* v) {
  return v->orifice_scale * v->Cd * v->w_m * sqrt(1.0 / v->rho_kgm3);
}

/* Bisection for the root of f on [lo, hi] where f(lo) > 0 > f(hi). */
typedef double (*fn1)(double p, const void* ctx);
static double bisect(fn1 f, const void* ctx, double lo, double hi) {
  assert_true(f(lo, ctx) > 0.0);
  assert_true(f(hi, ctx) < 0.0);
  for (int i = 0; i < 200 && hi - lo > 1e-15 * fabs(hi); ++i) {
    const double mid = 0.5 * (lo + hi);
    if (f(mid, ctx) > 0.0)
      lo = mid;
    else
      hi = mid;
  }
  return 0.5 * (lo + hi);
}

/*------------------------------------------------------------------------------
 * valve law, eq. (2.34)
 *----------------------------------------------------------------------------*/
static void test_coefficient(void** st) {
  (void)st;
  const hy_valve_params v = test_valve();
  assert_true(rel(hy_valve_coefficient(&v), K_expected(&v)) < 1e-14);
}

/* The command deadband: the spool stays shut up to it, then opens linearly to
 * x_max at the full command; without one the stroke is x_max u / u_max. */
static void test_spool_deadband(void** st) {
  (void)st;
  hy_valve_params v = test_valve();
  assert_true(rel(hy_valve_spool_target(&v, 5.5), v.x_max_m * 0.55) < 1e-14);
  v.deadband_V = 1.0;
  assert_true(hy_valve_spool_target(&v, 0.5) == 0.0);
  assert_true(hy_valve_spool_target(&v, 1.0) == 0.0);
  assert_true(rel(hy_valve_spool_target(&v, 5.5), v.x_max_m * 4.5 / 9.0) < 1e-14);
  assert_true(rel(hy_valve_spool_target(&v, 10.0), v.x_max_m) < 1e-14);
  assert_true(rel(hy_valve_spool_target(&v, 12.0), v.x_max_m) < 1e-14);
}

/* Far from dp = 0 the flow is the ideal orifice K x sqrt(dp).  The laminar
 * region changes it by a relative (dp_lam/dp)^2 / 4 at most. */
static void test_flow_far_from_zero(void** st) {
  (void)st;
  const hy_valve_params v = test_valve();
  const double K = K_expected(&v);
  const double xs[] = {0.3e-3, 1.5e-3, 3e-3};
  const double dps[] = {1e6, 3.5e6, 6.895e6, 2e7};
  for (size_t i = 0; i < 3; ++i)
    for (size_t j = 0; j < 4; ++j) {
      const double ideal = K * xs[i] * sqrt(dps[j]);
      const double bound = 0.25 * pow(v.dp_lam_Pa / dps[j], 2) + 1e-14;
      assert_true(rel(hy_valve_flow(&v, xs[i], dps[j]), ideal) <= bound);
    }
  /* flow doubles with x, and grows with sqrt(dp): 4x the drop gives 2x flow */
  const double q1 = hy_valve_flow(&v, 1e-3, 2e6);
  assert_true(rel(hy_valve_flow(&v, 2e-3, 2e6), 2.0 * q1) < 1e-14);
  assert_true(rel(hy_valve_flow(&v, 1e-3, 8e6), 2.0 * q1) < 1e-5);
}

/* Flow reverses with the sign of dp: Q(-dp) = -Q(dp). */
static void test_flow_odd(void** st) {
  (void)st;
  const hy_valve_params v = test_valve();
  const double dps[] = {1e-3, 1.0, 1e2, 5e3, 1e4, 3e4, 1e6, 7e6};
  for (size_t j = 0; j < sizeof dps / sizeof dps[0]; ++j) {
    const double qp = hy_valve_flow(&v, 2e-3, dps[j]);
    const double qn = hy_valve_flow(&v, 2e-3, -dps[j]);
    assert_true(qp > 0.0);
    assert_true(qn < 0.0);
    assert_true(fabs(qp + qn) <= 1e-15 * fabs(qp));
  }
  /* far from zero the reverse flow is the ideal orifice with the sign flipped */
  const double K = K_expected(&v);
  assert_true(rel(hy_valve_flow(&v, 2e-3, -5e6), -K * 2e-3 * sqrt(5e6)) < 1e-6);
}

/* Near dp = 0 the law is linear with slope K x / sqrt(dp_lam) (the laminar
 * region), continuous through 0 and never steeper than that slope. */
static void test_flow_laminar_region(void** st) {
  (void)st;
  const hy_valve_params v = test_valve();
  const double x = 2e-3;
  const double slope = K_expected(&v) * x / sqrt(v.dp_lam_Pa);
  assert_true(hy_valve_flow(&v, x, 0.0) == 0.0);
  const double dps[] = {1e-6, 1e-2, 1.0, 10.0};
  for (size_t j = 0; j < 4; ++j) {
    /* Q = slope dp (1 + (dp/lam)^2)^(-1/4): relative deviation (dp/lam)^2 / 4 */
    const double bound = 0.25 * pow(dps[j] / v.dp_lam_Pa, 2) + 1e-13;
    assert_true(rel(hy_valve_flow(&v, x, dps[j]) / dps[j], slope) <= bound);
    assert_true(rel(hy_valve_flow(&v, x, -dps[j]) / -dps[j], slope) <= bound);
  }
  /* continuity and monotonicity on a grid through 0, with the Lipschitz bound */
  const double h = v.dp_lam_Pa / 500.0;
  double prev = hy_valve_flow(&v, x, -5.0 * v.dp_lam_Pa);
  for (int k = -2499; k <= 2500; ++k) {
    const double q = hy_valve_flow(&v, x, k * h);
    assert_true(q > prev);
    assert_true(q - prev <= slope * h * (1.0 + 1e-12));
    prev = q;
  }
  /* the regularization really is laminar-sized: at dp = lam the flow is the
   * ideal orifice times 2^(-1/4) */
  assert_true(rel(hy_valve_flow(&v, x, v.dp_lam_Pa),
                  K_expected(&v) * x * sqrt(v.dp_lam_Pa) * pow(2.0, -0.25)) < 1e-13);
}

static void test_flow_closed(void** st) {
  (void)st;
  const hy_valve_params v = test_valve();
  const double dps[] = {-7e6, -1.0, 0.0, 1.0, 7e6};
  for (size_t j = 0; j < 5; ++j) {
    assert_true(hy_valve_flow(&v, 0.0, dps[j]) == 0.0);
    assert_true(hy_valve_flow(&v, -1e-4, dps[j]) == 0.0);
  }
  /* a 0 V command shuts the valve */
  assert_true(hy_valve_flow(&v, hy_valve_spool_target(&v, 0.0), 7e6) == 0.0);
}

/*------------------------------------------------------------------------------
 * command and spool
 *----------------------------------------------------------------------------*/
static void test_command_clamp(void** st) {
  (void)st;
  const hy_valve_params v = test_valve();
  assert_true(hy_valve_clamp_command(&v, -3.0) == 0.0);
  assert_true(hy_valve_clamp_command(&v, 0.0) == 0.0);
  assert_true(hy_valve_clamp_command(&v, 4.25) == 4.25);
  assert_true(hy_valve_clamp_command(&v, 10.0) == 10.0);
  assert_true(hy_valve_clamp_command(&v, 10.5) == 10.0);
  assert_true(hy_valve_clamp_command(&v, INFINITY) == 10.0);
  assert_true(hy_valve_clamp_command(&v, -INFINITY) == 0.0);
  assert_true(hy_valve_clamp_command(&v, NAN) == 0.0);
  /* spool proportional to the command (ch. 2: 10 V opens fully) */
  assert_true(rel(hy_valve_spool_target(&v, 8.0), 0.8 * v.x_max_m) < 1e-15);
  assert_true(hy_valve_spool_target(&v, 20.0) == v.x_max_m);
  assert_true(hy_valve_spool_target(&v, NAN) == 0.0);
  assert_true(hy_valve_spool_target(&v, -1.0) == 0.0);
}

/* First-order spool lag x' = (x_target - x) / tau: the rate, and the response
 * to a 10 V step integrated (RK4) to t = tau, which must be x_max (1 - 1/e). */
static void test_spool_lag(void** st) {
  (void)st;
  hy_valve_params v = test_valve();
  v.tau_s = 0.02;
  assert_true(rel(hy_valve_spool_rate(&v, 0.0, 10.0), v.x_max_m / v.tau_s) < 1e-14);
  assert_true(rel(hy_valve_spool_rate(&v, v.x_max_m, 5.0), -0.5 * v.x_max_m / v.tau_s) < 1e-14);
  assert_true(hy_valve_spool_rate(&v, 0.4 * v.x_max_m, 4.0) == 0.0);
  assert_true(rel(hy_valve_spool_rate(&v, v.x_max_m, NAN), -v.x_max_m / v.tau_s) < 1e-14);
  double x = 0.0;
  const int n = 1000;
  const double h = v.tau_s / n;
  for (int k = 0; k < n; ++k) {
    const double k1 = hy_valve_spool_rate(&v, x, 10.0);
    const double k2 = hy_valve_spool_rate(&v, x + 0.5 * h * k1, 10.0);
    const double k3 = hy_valve_spool_rate(&v, x + 0.5 * h * k2, 10.0);
    const double k4 = hy_valve_spool_rate(&v, x + h * k3, 10.0);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  assert_true(rel(x, v.x_max_m * (1.0 - exp(-1.0))) < 1e-10);
  /* no lag: the spool state does not move (it is the target itself) */
  v.tau_s = 0.0;
  assert_true(hy_valve_spool_rate(&v, 0.0, 10.0) == 0.0);
}

/*------------------------------------------------------------------------------
 * motor line, eq. (2.33)
 *----------------------------------------------------------------------------*/
/* Blocked motor (omega = 0) with negligible leakage: all valve flow compresses
 * the line, dp_L/dt = 2 beta / V_t * Q. */
static void test_blocked_motor_rate(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  for (int fan = 0; fan <= 1; ++fan) {
    hy_motor_params m = motor_from(c, fan);
    m.R_i_Pa_s_m3 = 1e30;
    const double beta = cfg(c, "beta_Pa");
    const double Vt = cfg(c, fan ? "V_t_fan_m3" : "V_t_pump_m3");
    const double qs[] = {-2e-4, 0.0, 1e-6, 3e-4};
    const double ps[] = {0.0, 1e6, 5e6};
    for (size_t i = 0; i < 4; ++i)
      for (size_t j = 0; j < 3; ++j) {
        const double expect = 2.0 * beta / Vt * qs[i];
        const double got = hy_line_pressure_rate(&m, qs[i], 0.0, ps[j]);
        assert_true(fabs(got - expect) <= 1e-12 * fabs(expect) + 1e-12);
      }
    /* with the motor turning, D omega leaves the line; with leakage, p_L/R_i */
    m.R_i_Pa_s_m3 = 4e12;
    const double Q = 2e-4, w = 50.0, p = 2e6;
    const double expect = 2.0 * beta / Vt * (Q - m.D_m3_rad * w - p / m.R_i_Pa_s_m3);
    assert_true(rel(hy_line_pressure_rate(&m, Q, w, p), expect) < 1e-12);
    assert_true(rel(hy_motor_flow(&m, w, p), m.D_m3_rad * w + p / 4e12) < 1e-14);
  }
  ht_config_free(&c);
  assert_null(c);
}

/* Below p_min the anti-cavitation make-up flows in: (p_min - p_L) / R_cav. */
static void test_makeup_flow(void** st) {
  (void)st;
  hy_motor_params m = {.D_m3_rad = 1.85e-6, .R_i_Pa_s_m3 = 1e30, .V_t_m3 = 0.037,
                       .beta_Pa = 6.9e8, .p_min_Pa = -1e5, .R_cav_Pa_s_m3 = 1e8};
  assert_true(hy_motor_makeup_flow(&m, 0.0) == 0.0);
  assert_true(hy_motor_makeup_flow(&m, 3e6) == 0.0);
  assert_true(hy_motor_makeup_flow(&m, m.p_min_Pa) == 0.0);
  assert_true(rel(hy_motor_makeup_flow(&m, -3e5), 2e5 / 1e8) < 1e-14);
  /* continuous at p_min */
  assert_true(hy_motor_makeup_flow(&m, m.p_min_Pa - 1e-3) < 1e-3 / 1e8 * 1.0001);
  /* a shut valve and a coasting motor pump the line down; the make-up flow
   * then pushes p_L back up toward p_min */
  const double below = -2e5;
  const double rate = hy_line_pressure_rate(&m, 0.0, 0.0, below);
  assert_true(rel(rate, 2.0 * m.beta_Pa / m.V_t_m3 * (m.p_min_Pa - below) / m.R_cav_Pa_s_m3) <
              1e-12);
  assert_true(rate > 0.0);
  /* coasting motor (omega > 0, no valve flow): the rest point is where the
   * make-up supplies D omega: p_L = p_min - R_cav D omega */
  const double w = 100.0;
  const double p_eq = m.p_min_Pa - m.R_cav_Pa_s_m3 * m.D_m3_rad * w;
  assert_true(fabs(hy_line_pressure_rate(&m, 0.0, w, p_eq)) <
              1e-9 * 2.0 * m.beta_Pa / m.V_t_m3 * m.D_m3_rad * w);
}

static void test_torque_power_ports(void** st) {
  (void)st;
  const hy_motor_params m = {.D_m3_rad = 1.85e-6};
  assert_true(rel(hy_motor_torque(&m, 2.86e6), 1.85e-6 * 2.86e6) < 1e-14);
  assert_true(rel(hy_power(2.86e6, 1e-4), 286.0) < 1e-14);
  double ms, mr;
  hy_port_pressures(6.895e6, 2.86e6, &ms, &mr);
  assert_true(rel(ms + mr, 6.895e6) < 1e-14); /* ports add to supply */
  assert_true(rel(ms - mr, 2.86e6) < 1e-14);  /* and differ by the load */
}

/*------------------------------------------------------------------------------
 * steady state of the 8 V step (Figures 4.7, 4.8)
 *----------------------------------------------------------------------------*/
/* Steady state of the M-file model: J w' = D p_L - B w - T_L (T_L = 0) gives
 * w = D p_L / B; the line at rest gives Q_valve(p_L) = D w + p_L / R_i =
 * (D^2/B + 1/R_i) p_L.  The residual below is Q_valve - (D^2/B + 1/R_i) p_L. */
typedef struct ss_ctx {
  double K;       /* Q = K x sqrt(p_s - p_L) (ideal orifice)          */
  double x, ps;   /* spool, supply                                    */
  double G;       /* D^2 / B + 1 / R_i                                */
  const hy_valve_params* v; /* non-NULL: use the model's hy_valve_flow */
} ss_ctx;

static double ss_residual(double p, const void* vctx) {
  const ss_ctx* c = vctx;
  const double q = c->v ? hy_valve_flow(c->v, c->x, c->ps - p) : c->K * c->x * sqrt(c->ps - p);
  return q - c->G * p;
}

typedef struct ss_result {
  double p_L;     /* load pressure (Pa or psi)   */
  double omega;   /* motor speed (rad/s)         */
} ss_result;

/* SI, from the configuration defaults; model != 0 uses hy_valve_flow with the
 * valve parameters of the config (regularized root), else the ideal orifice. */
static ss_result steady_si(const ht_config* c, int fan, int model, double u_V) {
  const double D = cfg(c, fan ? "D_fan_m3_rad" : "D_pump_m3_rad");
  const double B = cfg(c, fan ? "B_fan_Nms_rad" : "B_pump_Nms_rad");
  const double Ri = cfg(c, "R_i_Pa_s_m3");
  const hy_valve_params v = valve_from(c);
  ss_ctx k = {.K = cfg(c, "orifice_scale") * cfg(c, "Cd") * cfg(c, "w_m") /
                   sqrt(cfg(c, "rho_oil_kgm3")),
              .x = cfg(c, "x_max_m") * u_V / 10.0,
              .ps = cfg(c, fan ? "p_supply_fan_Pa" : "p_supply_pump_Pa"),
              .G = D * D / B + 1.0 / Ri,
              .v = model ? &v : NULL};
  if (model) assert_true(rel(hy_valve_spool_target(&v, u_V), k.x) < 1e-15);
  ss_result r;
  r.p_L = bisect(ss_residual, &k, 0.0, k.ps);
  r.omega = D * r.p_L / B;
  if (model) {
    /* it is a rest point of the model's line equation */
    hy_motor_params m = motor_from(c, fan);
    const double q = hy_valve_flow(&v, k.x, k.ps - r.p_L);
    assert_true(fabs(hy_line_pressure_rate(&m, q, r.omega, r.p_L)) <
                1e-9 * 2.0 * m.beta_Pa / m.V_t_m3 * q);
  }
  return r;
}

/* Inch-pound, straight from the Appendix C nonlinear M-file:
 *   Q = Cd*w*sqrt((Ps-PL)/rho)*xv,  xv = 0.8*xv_max (8 V), Cim = 1/9506.97,
 *   Dm_f = 0.711/(2 pi), Bm_f = 0.47, Ps_f = 1000;  Dm_p = 0.388/(2 pi),
 *   Bm_p = 0.084, Ps_p = 500;  Cd = 0.63, w = 3.35*0.425, rho = 0.03251. */
static ss_result steady_mfile(int fan) {
  const double xv_max = 0.11811, Cd = 0.63, w = 3.35 * 0.425, rho = 0.03251;
  const double Cim = 1.0 / 9506.97;
  const double Dm = fan ? 0.711 / (2.0 * PI) : 0.388 / (2.0 * PI);
  const double Bm = fan ? 0.47 : 0.084;
  const double Ps = fan ? 1000.0 : 500.0;
  ss_ctx k = {.K = Cd * w * sqrt(1.0 / rho), .x = 0.8 * xv_max, .ps = Ps,
              .G = Dm * Dm / Bm + Cim, .v = NULL};
  ss_result r;
  r.p_L = bisect(ss_residual, &k, 0.0, Ps);
  r.omega = Dm * r.p_L / Bm; /* in^3/rad * psi / (lbf.in.s/rad) = 1/s */
  return r;
}

/* Figures 4.7/4.8: fan ~955 rpm at ~2.86 MPa, pump ~1290 rpm at ~1.27 MPa (2 %). */
static void test_steady_state_8V(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  const ss_result fan = steady_si(c, 1, 1, 8.0);
  const ss_result pump = steady_si(c, 0, 1, 8.0);
  print_message("8 V step, model: fan %.2f rpm at %.4f MPa, pump %.2f rpm at %.4f MPa\n",
                fan.omega * RPM_PER_RAD_S, fan.p_L * 1e-6, pump.omega * RPM_PER_RAD_S,
                pump.p_L * 1e-6);
  assert_true(rel(fan.omega * RPM_PER_RAD_S, 955.0) < 0.02);
  assert_true(rel(fan.p_L, 2.86e6) < 0.02);
  assert_true(rel(pump.omega * RPM_PER_RAD_S, 1290.0) < 0.02);
  assert_true(rel(pump.p_L, 1.27e6) < 0.02);
  /* the regularized root changes the steady state by about (lam/dp)^2/4 only */
  const ss_result fan_i = steady_si(c, 1, 0, 8.0);
  const ss_result pump_i = steady_si(c, 0, 0, 8.0);
  assert_true(rel(fan.p_L, fan_i.p_L) < 0.25 * pow(1e4 / (6.895e6 - 2.86e6), 2) * 2);
  assert_true(rel(pump.p_L, pump_i.p_L) < 0.25 * pow(1e4 / (3.447e6 - 1.27e6), 2) * 2);
  ht_config_free(&c);
}

/* The same steady state computed from the M-file's inch-pound constants must
 * equal the SI one from config_keys.def to 1e-6: this checks the conversion of
 * every default that enters it (supply, displacement, damping, leakage, stroke,
 * Cd, w, rho and the orifice calibration). */
static void test_steady_state_units(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  int bad = 0;
  for (int fan = 1; fan >= 0; --fan) {
    const ss_result si = steady_si(c, fan, 0, 8.0);
    const ss_result ip = steady_mfile(fan);
    const double dp = rel(si.p_L, ip.p_L * PSI_PA), dw = rel(si.omega, ip.omega);
    print_message("%s: M-file %.3f rpm at %.2f psi (%.6f MPa); SI %.3f rpm at %.6f MPa; "
                  "rel. diff p %.2e, omega %.2e\n",
                  fan ? "fan" : "pump", ip.omega * RPM_PER_RAD_S, ip.p_L, ip.p_L * PSI_PA * 1e-6,
                  si.omega * RPM_PER_RAD_S, si.p_L * 1e-6, dp, dw);
    bad += !(dp < 1e-6 && dw < 1e-6);
  }
  /* The orifice coefficient that reproduces the M-file in SI, K = Cd w / sqrt(rho g_c)
   * with rho = 0.03251 lbm/in^3 and g_c = g_n / (1 in): */
  const double rho_M = 0.03251 * LBM_KG / IN3_M3, g_c = G_N / IN_M;
  const double K_M = cfg(c, "Cd") * cfg(c, "w_m") / sqrt(rho_M * g_c);
  const double K_cfg = cfg(c, "orifice_scale") * cfg(c, "Cd") * cfg(c, "w_m") /
                       sqrt(cfg(c, "rho_oil_kgm3"));
  print_message("orifice coefficient K: config %.9e, M-file %.9e m^2/(s Pa^0.5) "
                "(rel. diff %.2e); orifice_scale reproducing the M-file with rho_oil = %g: "
                "%.12f\n",
                K_cfg, K_M, rel(K_cfg, K_M), cfg(c, "rho_oil_kgm3"),
                sqrt(cfg(c, "rho_oil_kgm3") / (rho_M * g_c)));
  const int K_ok = rel(K_cfg, K_M) < 1e-6;
  ht_config_free(&c);
  assert_int_equal(bad, 0);
  assert_true(K_ok);
}

/* The individual conversions of the hydraulic defaults against the M-file's
 * inch-pound numbers (exact factors), so a failure above can be located. */
static void test_hydraulic_defaults_vs_mfile(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  const double tol = 1e-9;
  assert_true(rel(cfg(c, "p_supply_fan_Pa"), 1000.0 * PSI_PA) < tol);
  assert_true(rel(cfg(c, "p_supply_pump_Pa"), 500.0 * PSI_PA) < tol);
  assert_true(rel(cfg(c, "D_fan_m3_rad"), 0.711 / (2 * PI) * IN3_M3) < tol);
  assert_true(rel(cfg(c, "D_pump_m3_rad"), 0.388 / (2 * PI) * IN3_M3) < tol);
  assert_true(rel(cfg(c, "B_fan_Nms_rad"), 0.47 * LBFIN_NM) < tol);
  assert_true(rel(cfg(c, "B_pump_Nms_rad"), 0.084 * LBFIN_NM) < tol);
  assert_true(rel(cfg(c, "J_fan_kgm2"), 0.001 * LBFIN_NM) < tol);
  assert_true(rel(cfg(c, "J_pump_kgm2"), 0.0008 * LBFIN_NM) < tol);
  assert_true(rel(cfg(c, "V_t_fan_m3"), 2250.0 * IN3_M3) < tol);
  assert_true(rel(cfg(c, "V_t_pump_m3"), 7300.0 * IN3_M3) < tol);
  assert_true(rel(cfg(c, "beta_Pa"), 1e5 * PSI_PA) < tol);
  /* Cim = 1/9506.97 in^5/(lbf.s) = in^3/s per psi */
  assert_true(rel(cfg(c, "R_i_Pa_s_m3"), 9506.97 * PSI_PA / IN3_M3) < tol);
  assert_true(rel(cfg(c, "x_max_m"), 0.11811 * IN_M) < tol);
  assert_true(rel(cfg(c, "w_m"), 3.35 * 0.425 * IN_M) < tol);
  assert_true(rel(cfg(c, "Cd"), 0.63) < tol);
  ht_config_free(&c);
}

/* Table 4.2's SI values in the ideal orifice law (no calibration)
 * drive the fan near 2280 rpm with p_L almost at supply. */
static void test_uncalibrated_orifice(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  assert_non_null(c);
  assert_int_equal(ht_config_set(c, "orifice_scale", 1.0, NULL, 0), HT_OK);
  const ss_result fan = steady_si(c, 1, 1, 8.0);
  print_message("uncalibrated orifice: fan %.1f rpm at %.3f MPa\n", fan.omega * RPM_PER_RAD_S,
                fan.p_L * 1e-6);
  assert_true(rel(fan.omega * RPM_PER_RAD_S, 2280.0) < 0.02);
  assert_true(fan.p_L > 0.9 * cfg(c, "p_supply_fan_Pa"));
  ht_config_free(&c);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_coefficient),
      cmocka_unit_test(test_spool_deadband),
      cmocka_unit_test(test_flow_far_from_zero),
      cmocka_unit_test(test_flow_odd),
      cmocka_unit_test(test_flow_laminar_region),
      cmocka_unit_test(test_flow_closed),
      cmocka_unit_test(test_command_clamp),
      cmocka_unit_test(test_spool_lag),
      cmocka_unit_test(test_blocked_motor_rate),
      cmocka_unit_test(test_makeup_flow),
      cmocka_unit_test(test_torque_power_ports),
      cmocka_unit_test(test_steady_state_8V),
      cmocka_unit_test(test_hydraulic_defaults_vs_mfile),
      cmocka_unit_test(test_steady_state_units),
      cmocka_unit_test(test_uncalibrated_orifice),
  };
  return cmocka_run_group_tests_name("hydraulics", tests, NULL, NULL);
}
