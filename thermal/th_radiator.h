/* th_radiator.h -- cross-flow radiator heat-exchanger models of Frick (2007),
 * chapter 2: the effectiveness-NTU method, eqs. (2.9)-(2.16), and the Nusselt
 * differential cross-flow method, eqs. (2.17)-(2.32).
 *
 * Pure functions of (parameters, inputs) -> outputs: nothing is kept between
 * calls and nothing allocates.  SI units (m, m^2, kg/s, K, W, W/K, Pa).  The
 * hot fluid is the coolant (water, subscript h in the thesis), the cold fluid
 * is air (subscript c).  Both fluids are unmixed; the tubes are identical and
 * in parallel, so per-tube and whole-core dimensionless numbers are the same.
 *
 * Property fits (th_air_props, th_water_props) are documented where defined;
 * properties are evaluated at the inlet temperature of each stream (the
 * streams change by < 10 K in the thesis cases).
 */
#ifndef TH_RADIATOR_H
#define TH_RADIATOR_H

#ifdef __cplusplus
extern "C" {
#endif

/* Return codes (same values as the public HT_OK / HT_EINVAL / HT_ESOLVER). */
enum { TH_OK = 0, TH_EINVAL = -1, TH_ENOCONV = -5 };

/*------------------------------------------------------------------------------
 * Fluid properties
 *----------------------------------------------------------------------------*/
typedef struct th_fluid_props {
  double rho_kgm3;       /* density                                  */
  double cp_JkgK;        /* isobaric specific heat                   */
  double k_WmK;          /* thermal conductivity                     */
  double mu_Pas;         /* dynamic viscosity                        */
  double Pr;             /* Prandtl number mu cp / k                 */
} th_fluid_props;

/* Dry air as an ideal gas at pressure p_Pa; fits valid 250-400 K (within
 * 1 % of Incropera & DeWitt Table A.4). */
void th_air_props(double T_K, double p_Pa, th_fluid_props* out);

/* Liquid water at 1 atm; fits valid 273-373 K (within 1 % of Incropera &
 * DeWitt Table A.6). */
void th_water_props(double T_K, th_fluid_props* out);

/*------------------------------------------------------------------------------
 * Correlations (dimensionless)
 *----------------------------------------------------------------------------*/
/* Cross flow, both fluids unmixed, eq. (2.11): effectiveness from NTU and
 * C_r = C_min/C_max (0 < C_r <= 1).  C_r = 0 gives the limit 1 - exp(-NTU). */
double th_entu_crossflow_unmixed(double NTU, double Cr);

/* Average Nusselt number of laminar flow over a flat plate, eq. (2.15):
 * Nu_L = 0.664 Re_L^1/2 Pr^1/3. */
double th_nu_flat_plate_laminar(double Re_L, double Pr);

/* Sieder-Tate, eq. (2.16): Nu_D = 0.027 Re^4/5 Pr^1/3 (mu/mu_s)^0.14. */
double th_nu_sieder_tate(double Re_D, double Pr, double mu_over_mu_s);

/* Internal flow, the three regimes of the Nusselt method (D_over_L = D_h/L):
 * Re < 2100 Stephan, eq. (2.17); 2100 <= Re <= 4000 transitional, eq. (2.18);
 * Re > 4000 Gnielinski with the smooth-tube Petukhov friction factor, eq. (2.19). */
double th_nu_stephan(double Re_D, double Pr, double D_over_L);
double th_nu_transitional(double Re_D, double Pr, double D_over_L);
double th_nu_gnielinski(double Re_D, double Pr);
double th_nu_internal(double Re_D, double Pr, double D_over_L);

/* Colburn factor of a plate-fin surface from the flat plate, eq. (2.21):
 * j_h = (2/3) Re_Lf^-1/2; and h_a from j_h, eq. (2.20). */
double th_colburn_flat_plate(double Re_Lf);
double th_h_from_colburn(double j_h, double rho_kgm3, double V_ms, double cp_JkgK, double Pr);

/* Plate-fin efficiency, eq. (2.22): tanh(0.5 m b)/(0.5 m b), m = (2h/(k delta))^1/2.
 * Returns 1 when h = 0. */
double th_fin_efficiency_plate(double h_WmK2, double k_fin_WmK, double delta_fin_m, double b_m);

/* Overall surface efficiency, eq. (2.14): 1 - (A_f/A)(1 - eta_f). */
double th_surface_efficiency(double Af_over_A, double eta_fin);

/* Conduction resistance of a tube wall whose heat-flow area grows linearly
 * from A_in to A_out over the thickness t, eq. (2.24) integrated:
 * R = t ln(A_out/A_in) / (k (A_out - A_in))   (t/(k A) when A_out = A_in). */
double th_wall_resistance(double t_m, double k_WmK, double A_in_m2, double A_out_m2);

/* Nusselt's series for pure cross flow, both fluids unmixed (integral of
 * eqs. (2.28)-(2.29) by (2.30)-(2.31)):
 *   S = sum_{n>=0} a_n(xi) a_n(xi'),  a_n(x) = 1 - e^-x sum_{m=0}^{n} x^m/m!,
 *   P_h = (theta_1 - theta_2)/(theta_1 - theta'_1) = S / xi',
 *   P_c = (theta'_2 - theta'_1)/(theta_1 - theta'_1) = S / xi,
 * with xi = UA/C (coolant) and xi' = UA/C' (air).  The sum stops after the
 * first term below tol * (sum so far); *terms is the number of terms summed.
 * Returns TH_OK, TH_EINVAL (xi or xi' not positive and finite, tol <= 0) or
 * TH_ENOCONV (max_terms reached). */
int th_nusselt_series(double xi, double xi_air, double tol, int max_terms, double* P_h,
                      double* P_c, int* terms);

/*------------------------------------------------------------------------------
 * Radiator
 *----------------------------------------------------------------------------*/
/* Geometry and materials.  th_radiator_params_thesis fills Table 4.1 (and
 * says where each value comes from, or that it is an assumption). */
typedef struct th_radiator_params {
  /* core */
  double L_tube_m;          /* tube length, coolant direction                  */
  double depth_m;           /* core depth along the air flow (L of eq. 2.15)   */
  double L_fin_m;           /* fin length along the air flow (L_f, eq. 2.21)   */
  double A_front_m2;        /* frontal (face) area: air mass flow rho V A      */
  double sigma_air;         /* free-flow / frontal area: core speed V_a/sigma  */
  double p_air_Pa;          /* air pressure (for the air density)              */
  /* effectiveness-NTU, eqs. (2.13)-(2.14) */
  double A_air_m2;          /* A_c: total air-side (cold) surface              */
  double A_coolant_m2;      /* A_h: total coolant-side (hot) surface           */
  double eta0_air;          /* eta_o,c used when eta0_from_fins == 0           */
  double eta0_coolant;      /* eta_o,h                                         */
  int eta0_from_fins;       /* 1: air-side eta_o from eq. (2.14), fin length b/2 */
  double Rf_air_m2KW;       /* R''_f,c fouling, air side                       */
  double Rf_coolant_m2KW;   /* R''_f,h fouling, coolant side                   */
  double R_w_KW;            /* R_w wall resistance of eq. (2.13)               */
  /* Nusselt method, eqs. (2.17)-(2.25) */
  double n_tubes;           /* tubes in parallel                               */
  double A_tube_in_m2;      /* A_t,i: inner surface of one tube                */
  double A_tube_out_m2;     /* A_t,o: outer surface of one tube                */
  double A_fin_m2;          /* A_fin: fin surface of the whole core            */
  double D_h_m;             /* hydraulic diameter of a tube                    */
  double b_fin_m;           /* fin separation distance (fin span, eq. 2.22)    */
  double delta_fin_m;       /* fin thickness                                   */
  double k_fin_WmK;         /* fin conductivity                                */
  double k_tube_WmK;        /* tube-wall conductivity                          */
  double t_wall_m;          /* tube-wall thickness                             */
} th_radiator_params;

/* The operating point. */
typedef struct th_radiator_inputs {
  double T_coolant_in_K;    /* theta_1 = T_h,i                                 */
  double T_air_in_K;        /* theta'_1 = T_c,i                                */
  double m_coolant_kgs;     /* coolant mass flow through the core              */
  double V_air_ms;          /* air face velocity V_a                           */
} th_radiator_inputs;

/* The answer of either method. */
typedef struct th_radiator_out {
  double T_coolant_out_K;   /* mean coolant outlet temperature                 */
  double T_air_out_K;       /* mean air outlet temperature                     */
  double Q_W;               /* heat from coolant to air                        */
  double UA;                /* overall conductance, W/K                        */
  double eps;               /* effectiveness Q / Q_max                         */
  double NTU;               /* UA / C_min                                      */
  int terms;                /* series terms summed (Nusselt); 0 for e-NTU      */
  double C_coolant_WK;      /* coolant capacity rate m c_p                     */
  double C_air_WK;          /* air capacity rate                               */
  double h_air_WmK2;        /* air-side convection coefficient                 */
  double h_coolant_WmK2;    /* coolant-side convection coefficient             */
  double Re_air;            /* air Reynolds number on the core depth           */
  double Re_coolant;        /* coolant Reynolds number on D_h                  */
} th_radiator_out;

/* Fills Table 4.1's radiator (Frick 2007) with the assumptions documented
 * in th_radiator.c. */
void th_radiator_params_thesis(th_radiator_params* p);

/* 0 when p describes a radiator the models can use, else TH_EINVAL. */
int th_radiator_params_check(const th_radiator_params* p);

/* Effectiveness-NTU method, eqs. (2.9)-(2.16).  TH_OK or TH_EINVAL. */
int th_radiator_entu(const th_radiator_params* p, const th_radiator_inputs* in,
                     th_radiator_out* out);

/* Nusselt method, eqs. (2.17)-(2.32), series to relative tolerance tol
 * (e.g. 1e-12).  TH_OK, TH_EINVAL or TH_ENOCONV. */
int th_radiator_nusselt(const th_radiator_params* p, const th_radiator_inputs* in, double tol,
                        th_radiator_out* out);

/* Mean coolant temperature along the tube (Figure 4.6) by the Nusselt method:
 * the first x of a tube of length L is a radiator with xi x/L and the same xi',
 * so T(x) = theta_1 - (theta_1 - theta'_1) P_h(xi x/L, xi').  Writes n >= 2
 * points x_m[i] = L i/(n-1), T_K[i]; caller-owned arrays.  Returns as
 * th_radiator_nusselt; *max_terms_used (may be NULL) is the largest count. */
int th_radiator_nusselt_profile(const th_radiator_params* p, const th_radiator_inputs* in,
                                double tol, int n, double* x_m, double* T_K,
                                int* max_terms_used);

#ifdef __cplusplus
}
#endif
#endif
