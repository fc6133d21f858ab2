/* th_radiator.c -- effectiveness-NTU and Nusselt cross-flow radiator models
 * (Frick 2007, eqs. 2.9-2.32).  See th_radiator.h.
 *
 * Invariants: every function is pure (no static state, no allocation); the
 * energy balance C_h (T_h,i - T_h,o) = C_c (T_c,o - T_c,i) = Q holds exactly
 * for both methods (the outlets are computed from Q).
 */
#include "th_radiator.h"

#include <math.h>
#include <stddef.h>


static int finite_pos(double v) { return isfinite(v) && v > 0.0; }
static int finite_nonneg(double v) { return isfinite(v) && v >= 0.0; }

/*------------------------------------------------------------------------------
 * Properties
 *----------------------------------------------------------------------------*/
void th_air_props(double T_K, double p_Pa, th_fluid_props* o) {
  /* Ideal gas, R = 287.05 J/(kg K). */
  o->rho_kgm3 = p_Pa / (287.05 * T_K);
  /* Quadratic through Incropera Table A.4 (1007 J/kgK at 300 K, 1014 at 400 K). */
  o->cp_JkgK = 1030.5 - 0.19975 * T_K + 3.9734e-4 * T_K * T_K;
  /* Sutherland's laws: viscosity (mu0 1.716e-5 Pa s, S 110.4 K) and
   * conductivity (k0 0.0241 W/mK, S 194 K), both referred to 273.15 K. */
  const double r = T_K / 273.15;
  o->mu_Pas = 1.716e-5 * r * sqrt(r) * (273.15 + 110.4) / (T_K + 110.4);
  o->k_WmK = 0.0241 * r * sqrt(r) * (273.15 + 194.0) / (T_K + 194.0);
  o->Pr = o->mu_Pas * o->cp_JkgK / o->k_WmK;
}

void th_water_props(double T_K, th_fluid_props* o) {
  const double t = T_K - 273.15; /* deg C, for Kell's formula only */
  /* Density: Kell (1975), 0-150 C. */
  o->rho_kgm3 = (999.83952 + 16.945176 * t - 7.9870401e-3 * t * t - 46.170461e-6 * t * t * t +
                 105.56302e-9 * t * t * t * t - 280.54253e-12 * t * t * t * t * t) /
                (1.0 + 16.879850e-3 * t);
  /* Specific heat: cubic in T (4179 J/kgK at 300 K, 4206 at 360 K). */
  o->cp_JkgK = 8958.9 - 40.535 * T_K + 0.11243 * T_K * T_K - 1.014e-4 * T_K * T_K * T_K;
  /* Conductivity: Ramires et al. (1995) quadratic in T/298.15. */
  const double tau = T_K / 298.15;
  o->k_WmK = 0.6065 * (-1.48445 + 4.12292 * tau - 1.63866 * tau * tau);
  /* Viscosity: Vogel form 2.414e-5 * 10^(247.8 / (T - 140)). */
  o->mu_Pas = 2.414e-5 * pow(10.0, 247.8 / (T_K - 140.0));
  o->Pr = o->mu_Pas * o->cp_JkgK / o->k_WmK;
}

/*------------------------------------------------------------------------------
 * Correlations
 *----------------------------------------------------------------------------*/
double th_entu_crossflow_unmixed(double NTU, double Cr) {
  if (!(NTU > 0.0)) return 0.0;
  /* eq. (2.11): 1 - exp[(1/Cr) NTU^0.22 (exp(-Cr NTU^0.78) - 1)]; expm1 keeps the
   * Cr -> 0 limit 1 - exp(-NTU) accurate. */
  const double n22 = pow(NTU, 0.22), n78 = pow(NTU, 0.78);
  const double inner = (Cr > 0.0) ? expm1(-Cr * n78) / Cr : -n78;
  return -expm1(n22 * inner);
}

double th_nu_flat_plate_laminar(double Re_L, double Pr) {
  return 0.664 * sqrt(Re_L) * cbrt(Pr);
}

double th_nu_sieder_tate(double Re_D, double Pr, double mu_over_mu_s) {
  return 0.027 * pow(Re_D, 0.8) * cbrt(Pr) * pow(mu_over_mu_s, 0.14);
}

double th_nu_stephan(double Re_D, double Pr, double D_over_L) {
  /* eq. (2.17), Stephan (in Hausen 1983), thermally and hydrodynamically
   * developing laminar flow. */
  const double gz = Re_D * Pr * D_over_L;
  return 3.66 + 0.0677 * pow(gz, 1.33) / (1.0 + 0.1 * Pr * pow(Re_D * D_over_L, 0.83));
}

double th_nu_transitional(double Re_D, double Pr, double D_over_L) {
  /* eq. (2.18) as printed in the thesis: 0.0235 (Re^0.8 - 230)(1.8 Pr^0.3 - 0.8)
   * (1 + (D/L)^0.89).  (Hausen's original has the exponent 2/3 on D/L; with the
   * thesis radiator D/L = 0.006 the two differ by 2 % in Nu.) */
  return 0.0235 * (pow(Re_D, 0.8) - 230.0) * (1.8 * pow(Pr, 0.3) - 0.8) *
         (1.0 + pow(D_over_L, 0.89));
}

double th_nu_gnielinski(double Re_D, double Pr) {
  /* eq. (2.19); f = (0.79 ln Re - 1.64)^-2, smooth tubes (Petukhov). */
  const double a = 0.79 * log(Re_D) - 1.64;
  const double f8 = 1.0 / (a * a) / 8.0;
  return f8 * (Re_D - 1000.0) * Pr / (1.0 + 12.7 * sqrt(f8) * (pow(Pr, 2.0 / 3.0) - 1.0));
}

double th_nu_internal(double Re_D, double Pr, double D_over_L) {
  if (Re_D < 2100.0) return th_nu_stephan(Re_D, Pr, D_over_L);
  if (Re_D <= 4000.0) return th_nu_transitional(Re_D, Pr, D_over_L);
  return th_nu_gnielinski(Re_D, Pr);
}

double th_colburn_flat_plate(double Re_Lf) { return (2.0 / 3.0) / sqrt(Re_Lf); }

double th_h_from_colburn(double j_h, double rho_kgm3, double V_ms, double cp_JkgK, double Pr) {
  /* eq. (2.20): j_h = h / (rho V c_p) * Pr^(2/3). */
  return j_h * rho_kgm3 * V_ms * cp_JkgK / pow(Pr, 2.0 / 3.0);
}

double th_fin_efficiency_plate(double h_WmK2, double k_fin_WmK, double delta_fin_m, double b_m) {
  if (!(h_WmK2 > 0.0)) return 1.0;
  const double m = sqrt(2.0 * h_WmK2 / (k_fin_WmK * delta_fin_m));
  const double z = 0.5 * m * b_m;
  return z > 0.0 ? tanh(z) / z : 1.0;
}

double th_surface_efficiency(double Af_over_A, double eta_fin) {
  return 1.0 - Af_over_A * (1.0 - eta_fin);
}

double th_wall_resistance(double t_m, double k_WmK, double A_in_m2, double A_out_m2) {
  const double d = A_out_m2 - A_in_m2;
  if (fabs(d) <= 1e-9 * A_in_m2) return t_m / (k_WmK * A_in_m2);
  return t_m * log(A_out_m2 / A_in_m2) / (k_WmK * d);
}

/* a_n(x) = 1 - e^-x sum_{m=0}^{n} x^m/m! = P(N > n) for N ~ Poisson(x).  Below
 * the mode it is 1 - (the CDF); above it the tail is summed directly so that
 * small values keep their relative accuracy.  Terms are built in log space
 * (running log n!) so that large x does not underflow e^-x. */
static double poisson_tail(int n, double x) {
  const double lx = log(x);
  double lfact = 0.0; /* log m! */
  if ((double)(n + 1) < x) {
    double cdf = 0.0;
    for (int m = 0; m <= n; ++m) {
      if (m > 0) lfact += log((double)m);
      cdf += exp(-x + m * lx - lfact);
    }
    return cdf < 1.0 ? 1.0 - cdf : 0.0;
  }
  for (int m = 2; m <= n + 1; ++m) lfact += log((double)m);
  double p = exp(-x + (n + 1) * lx - lfact); /* P(N = n+1) */
  double tail = 0.0;
  for (int m = n + 1; m < n + 2000; ++m) {
    tail += p;
    p *= x / (double)(m + 1);
    if (p <= 1e-17 * tail) break;
  }
  return tail;
}

int th_nusselt_series(double xi, double xi_air, double tol, int max_terms, double* P_h,
                      double* P_c, int* terms) {
  if (!finite_pos(xi) || !finite_pos(xi_air) || !finite_pos(tol) || max_terms < 1)
    return TH_EINVAL;
  /* The terms are products of two sequences decreasing in n, so they decrease:
   * the first term below tol * sum bounds everything after it. */
  double sum = 0.0;
  int n = 0, rc = TH_ENOCONV;
  for (; n < max_terms; ++n) {
    const double t = poisson_tail(n, xi) * poisson_tail(n, xi_air);
    sum += t;
    if (t <= tol * sum) {
      ++n;
      rc = TH_OK;
      break;
    }
  }
  *P_h = sum / xi_air;
  *P_c = sum / xi;
  *terms = n;
  return rc;
}

/*------------------------------------------------------------------------------
 * Parameters
 *----------------------------------------------------------------------------*/
void th_radiator_params_thesis(th_radiator_params* p) {
  /* Table 4.1 of Frick (2007) unless said otherwise; radiator of a Ford 6.8 L
   * engine (Remark #2). */
  /* Tube length: the thesis evaluates eq. (2.16) at "L/2 or 34.3 cm" (p. 17),
   * and Figure 4.6 runs 0-0.7 m along the radiator. */
  p->L_tube_m = 0.686;
  /* Core depth: Table 4.1 L = L_f = 5.72 cm. */
  p->depth_m = 0.0572;
  p->L_fin_m = 0.0572;
  /* Frontal area: the thesis's nonlinear-model M-file (Appendix C), A_r = 4.1 ft^2
   * (Table 4.1 does not give it). */
  p->A_front_m2 = 4.1 * 0.3048 * 0.3048;
  /* Free-flow area ratio -- ASSUMPTION, the thesis is silent.  The Reynolds
   * numbers of eqs. (2.15)/(2.21) use the speed in the core, V_a / sigma.
   * With the face velocity (sigma = 1) both methods give only 6-7 K at
   * 4 m/s.  sigma = 0.45 is chosen so that the two methods' coolant drops at
   * V_a = 4 m/s (8.4 K e-NTU, 9.8 K Nusselt) average the thesis's ~9 K
   * (Figure 4.5, p. 41); it puts the trailing-edge Reynolds number at 4 m/s
   * at 33,000, near the thesis's "approximately 40,000" (p. 16), which the
   * face velocity (15,000) cannot reach. */
  p->sigma_air = 0.45;
  p->p_air_Pa = 101325.0;
  /* e-NTU areas and efficiencies: Table 4.1 A_c 12.06 m^2, A_h 5.96 m^2,
   * eta_o,c = eta_o,h = 0.5 (given in the table; eq. 2.14 is available with
   * eta0_from_fins = 1). */
  p->A_air_m2 = 12.06;
  p->A_coolant_m2 = 5.96;
  p->eta0_air = 0.5;
  p->eta0_coolant = 0.5;
  p->eta0_from_fins = 0;
  /* Fouling: the values of R''_f,c and R''_f,h are lost from the table's text;
   * ASSUMPTION 0 (clean surfaces).  R_w = 0 (Table 4.1). */
  p->Rf_air_m2KW = 0.0;
  p->Rf_coolant_m2KW = 0.0;
  p->R_w_KW = 0.0;
  /* Nusselt method.  Table 4.1 A_t,i 0.079 m^2, A_t,o 0.080 m^2 are read as per
   * tube (0.079 m^2 / 0.686 m = 11.5 cm inner perimeter: a flat tube 5.55 cm x
   * 2.07 mm, whose hydraulic diameter is the table's D_h = 4 mm -- consistent).
   * ASSUMPTION: the number of tubes is A_h / A_t,i = 75.4, so that the tubes
   * carry the e-NTU coolant area. */
  p->A_tube_in_m2 = 0.079;
  p->A_tube_out_m2 = 0.080;
  p->n_tubes = 5.96 / 0.079;
  /* A_fin = 0.7 m^2 (Table 4.1), read as the fin area of the whole core:
   * (A_t,o n + A_fin) = 6.7 m^2 is then close to eta_o A_c = 6.0 m^2 of e-NTU. */
  p->A_fin_m2 = 0.7;
  p->D_h_m = 0.004;
  p->b_fin_m = 0.0095;       /* b = 9.5 mm, Table 4.1                        */
  /* Fin thickness: not given -- ASSUMPTION 0.1 mm (typical automotive fin
   * stock); eq. (2.22) gives eta_f ~ 0.95 with it. */
  p->delta_fin_m = 1.0e-4;
  p->k_fin_WmK = 200.0;      /* k_f, Table 4.1                              */
  p->k_tube_WmK = 100.0;     /* k_t, Table 4.1                              */
  /* Wall thickness: not given -- derived from the areas: a rectangular tube's
   * outer perimeter exceeds the inner by 8 t, so t = (A_t,o - A_t,i)/(8 L) =
   * 0.18 mm. */
  p->t_wall_m = (0.080 - 0.079) / (8.0 * 0.686);
}

int th_radiator_params_check(const th_radiator_params* p) {
  if (!p) return TH_EINVAL;
  const double pos[] = {p->L_tube_m,    p->depth_m,       p->L_fin_m,      p->A_front_m2,
                        p->sigma_air,   p->p_air_Pa,      p->A_air_m2,     p->A_coolant_m2,
                        p->eta0_air,    p->eta0_coolant,  p->n_tubes,      p->A_tube_in_m2,
                        p->A_tube_out_m2, p->D_h_m,       p->b_fin_m,      p->delta_fin_m,
                        p->k_fin_WmK,   p->k_tube_WmK,    p->t_wall_m};
  for (size_t i = 0; i < sizeof pos / sizeof pos[0]; ++i)
    if (!finite_pos(pos[i])) return TH_EINVAL;
  if (!finite_nonneg(p->A_fin_m2) || !finite_nonneg(p->Rf_air_m2KW) ||
      !finite_nonneg(p->Rf_coolant_m2KW) || !finite_nonneg(p->R_w_KW))
    return TH_EINVAL;
  if (p->sigma_air > 1.0 || p->eta0_air > 1.0 || p->eta0_coolant > 1.0) return TH_EINVAL;
  return TH_OK;
}

static int inputs_check(const th_radiator_inputs* in) {
  if (!in) return TH_EINVAL;
  /* Property fits: air 250-400 K, water 273-373 K (liquid). */
  if (!(in->T_coolant_in_K >= 273.15 && in->T_coolant_in_K <= 373.15)) return TH_EINVAL;
  if (!(in->T_air_in_K >= 250.0 && in->T_air_in_K <= 400.0)) return TH_EINVAL;
  if (!finite_pos(in->m_coolant_kgs) || !finite_nonneg(in->V_air_ms)) return TH_EINVAL;
  return TH_OK;
}

/* What both methods share: capacity rates and Reynolds numbers. */
typedef struct th_streams {
  th_fluid_props air, water;
  double C_h, C_c;         /* capacity rates, W/K              */
  double V_core;           /* air speed in the core, m/s       */
  double Re_air_depth;     /* rho V_core depth / mu            */
  double Re_air_fin;       /* rho V_core L_f / mu              */
  double Re_coolant;       /* per tube, on D_h                 */
} th_streams;

static void streams(const th_radiator_params* p, const th_radiator_inputs* in, th_streams* s) {
  th_air_props(in->T_air_in_K, p->p_air_Pa, &s->air);
  th_water_props(in->T_coolant_in_K, &s->water);
  s->C_h = in->m_coolant_kgs * s->water.cp_JkgK;
  s->C_c = s->air.rho_kgm3 * in->V_air_ms * p->A_front_m2 * s->air.cp_JkgK;
  s->V_core = in->V_air_ms / p->sigma_air;
  s->Re_air_depth = s->air.rho_kgm3 * s->V_core * p->depth_m / s->air.mu_Pas;
  s->Re_air_fin = s->air.rho_kgm3 * s->V_core * p->L_fin_m / s->air.mu_Pas;
  /* One tube: flow area D_h P / 4 with P = A_t,i / L; Re = m_t D_h / (A mu). */
  const double m_t = in->m_coolant_kgs / p->n_tubes;
  const double A_flow = p->D_h_m * p->A_tube_in_m2 / (4.0 * p->L_tube_m);
  s->Re_coolant = m_t * p->D_h_m / (A_flow * s->water.mu_Pas);
}

/* Fills the outlets from Q and the capacity rates. */
static void finish(const th_radiator_inputs* in, const th_streams* s, double UA, double Q,
                   th_radiator_out* o) {
  const double Cmin = fmin(s->C_h, s->C_c);
  const double dT = in->T_coolant_in_K - in->T_air_in_K;
  o->UA = UA;
  o->Q_W = Q;
  o->C_coolant_WK = s->C_h;
  o->C_air_WK = s->C_c;
  o->T_coolant_out_K = in->T_coolant_in_K - Q / s->C_h;
  o->T_air_out_K = in->T_air_in_K + Q / s->C_c;
  o->NTU = UA / Cmin;
  o->eps = (dT != 0.0) ? Q / (Cmin * dT) : 0.0;
}

/* No air flow: nothing is transferred.  The air "outlet" is reported at the
 * air inlet temperature (there is no air). */
static void no_air(const th_radiator_inputs* in, const th_streams* s, th_radiator_out* o) {
  o->UA = 0.0;
  o->Q_W = 0.0;
  o->C_coolant_WK = s->C_h;
  o->C_air_WK = 0.0;
  o->T_coolant_out_K = in->T_coolant_in_K;
  o->T_air_out_K = in->T_air_in_K;
  o->NTU = 0.0;
  o->eps = 0.0;
  o->h_air_WmK2 = 0.0;
  o->Re_air = 0.0;
}

int th_radiator_entu(const th_radiator_params* p, const th_radiator_inputs* in,
                     th_radiator_out* o) {
  if (th_radiator_params_check(p) != TH_OK || inputs_check(in) != TH_OK || !o) return TH_EINVAL;
  th_streams s;
  streams(p, in, &s);
  o->terms = 0;
  o->Re_coolant = s.Re_coolant;

  /* Coolant side, eq. (2.16).  The viscosity ratio needs the wall
   * temperature; it is estimated from the resistance split at the inlet
   * temperatures (one pass; mu/mu_s enters to the power 0.14). */
  const double hc0 = th_nu_sieder_tate(s.Re_coolant, s.water.Pr, 1.0) * s.water.k_WmK / p->D_h_m;
  o->h_coolant_WmK2 = hc0;
  if (!(in->V_air_ms > 0.0)) {
    no_air(in, &s, o);
    return TH_OK;
  }
  /* Air side, eq. (2.15) on the core depth. */
  const double ha = th_nu_flat_plate_laminar(s.Re_air_depth, s.air.Pr) * s.air.k_WmK / p->depth_m;
  double eta0a = p->eta0_air;
  if (p->eta0_from_fins) {
    /* eq. (2.14), straight fin of length b/2 from each tube (eta_f = tanh(mL)/mL). */
    const double eta_f = th_fin_efficiency_plate(ha, p->k_fin_WmK, p->delta_fin_m, p->b_fin_m);
    eta0a = th_surface_efficiency(p->A_fin_m2 / p->A_air_m2, eta_f);
  }
  const double eta0h = p->eta0_coolant;
  const double Ra = 1.0 / (eta0a * ha * p->A_air_m2) + p->Rf_air_m2KW / (eta0a * p->A_air_m2);
  double Rh = 1.0 / (eta0h * hc0 * p->A_coolant_m2);
  const double Rrest = p->R_w_KW + p->Rf_coolant_m2KW / (eta0h * p->A_coolant_m2);
  double T_s = in->T_coolant_in_K -
               (in->T_coolant_in_K - in->T_air_in_K) * Rh / (Rh + Rrest + Ra);
  T_s = fmin(fmax(T_s, 273.15), 373.15);
  th_fluid_props ws;
  th_water_props(T_s, &ws);
  const double hc = th_nu_sieder_tate(s.Re_coolant, s.water.Pr, s.water.mu_Pas / ws.mu_Pas) *
                    s.water.k_WmK / p->D_h_m;
  Rh = 1.0 / (eta0h * hc * p->A_coolant_m2);
  /* eq. (2.13) */
  const double UA = 1.0 / (Ra + Rrest + Rh);
  const double Cmin = fmin(s.C_h, s.C_c), Cmax = fmax(s.C_h, s.C_c);
  /* eqs. (2.9)-(2.12) */
  const double eps = th_entu_crossflow_unmixed(UA / Cmin, Cmin / Cmax);
  const double Q = eps * Cmin * (in->T_coolant_in_K - in->T_air_in_K);
  o->h_air_WmK2 = ha;
  o->h_coolant_WmK2 = hc;
  o->Re_air = s.Re_air_depth;
  finish(in, &s, UA, Q, o);
  return TH_OK;
}

/* Nusselt-method conductance, eqs. (2.17)-(2.25). */
static double nusselt_UA(const th_radiator_params* p, const th_streams* s, double* ha_out,
                         double* hc_out) {
  const double hc =
      th_nu_internal(s->Re_coolant, s->water.Pr, p->D_h_m / p->L_tube_m) * s->water.k_WmK / p->D_h_m;
  const double jh = th_colburn_flat_plate(s->Re_air_fin);
  const double ha = th_h_from_colburn(jh, s->air.rho_kgm3, s->V_core, s->air.cp_JkgK, s->air.Pr);
  const double eta_f = th_fin_efficiency_plate(ha, p->k_fin_WmK, p->delta_fin_m, p->b_fin_m);
  const double A_fin_t = p->A_fin_m2 / p->n_tubes;
  const double R_t = 1.0 / (hc * p->A_tube_in_m2) +
                     th_wall_resistance(p->t_wall_m, p->k_tube_WmK, p->A_tube_in_m2, p->A_tube_out_m2) +
                     1.0 / (ha * (p->A_tube_out_m2 + eta_f * A_fin_t));
  *ha_out = ha;
  *hc_out = hc;
  return p->n_tubes / R_t;
}

int th_radiator_nusselt(const th_radiator_params* p, const th_radiator_inputs* in, double tol,
                        th_radiator_out* o) {
  if (th_radiator_params_check(p) != TH_OK || inputs_check(in) != TH_OK || !o ||
      !finite_pos(tol))
    return TH_EINVAL;
  th_streams s;
  streams(p, in, &s);
  o->terms = 0;
  o->Re_coolant = s.Re_coolant;
  if (!(in->V_air_ms > 0.0)) {
    o->h_coolant_WmK2 =
        th_nu_internal(s.Re_coolant, s.water.Pr, p->D_h_m / p->L_tube_m) * s.water.k_WmK / p->D_h_m;
    no_air(in, &s, o);
    return TH_OK;
  }
  double ha, hc;
  const double UA = nusselt_UA(p, &s, &ha, &hc);
  double P_h, P_c;
  int terms;
  const int rc = th_nusselt_series(UA / s.C_h, UA / s.C_c, tol, 100000, &P_h, &P_c, &terms);
  if (rc != TH_OK) return rc;
  const double Q = s.C_h * P_h * (in->T_coolant_in_K - in->T_air_in_K);
  o->terms = terms;
  o->h_air_WmK2 = ha;
  o->h_coolant_WmK2 = hc;
  o->Re_air = s.Re_air_depth;
  finish(in, &s, UA, Q, o);
  return TH_OK;
}

int th_radiator_nusselt_profile(const th_radiator_params* p, const th_radiator_inputs* in,
                                double tol, int n, double* x_m, double* T_K,
                                int* max_terms_used) {
  if (n < 2 || !x_m || !T_K) return TH_EINVAL;
  th_radiator_out o;
  const int rc = th_radiator_nusselt(p, in, tol, &o);
  if (rc != TH_OK) return rc;
  int most = o.terms;
  const double dT = in->T_coolant_in_K - in->T_air_in_K;
  for (int i = 0; i < n; ++i) {
    const double f = (double)i / (double)(n - 1);
    x_m[i] = p->L_tube_m * f;
    T_K[i] = in->T_coolant_in_K;
    if (i == 0 || o.UA <= 0.0) continue;
    double P_h, P_c;
    int terms;
    const int r = th_nusselt_series(o.UA / o.C_coolant_WK * f, o.UA / o.C_air_WK, tol, 100000,
                                    &P_h, &P_c, &terms);
    if (r != TH_OK) return r;
    if (terms > most) most = terms;
    T_K[i] = in->T_coolant_in_K - P_h * dT;
  }
  if (max_terms_used) *max_terms_used = most;
  return TH_OK;
}
