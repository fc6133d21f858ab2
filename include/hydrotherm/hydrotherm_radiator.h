/* hydrotherm_radiator.h -- Radiator heat-exchanger models: effectiveness-NTU and Nusselt cross-flow.
 * Included by hydrotherm.h (which a program includes).
 *
 * Steady heat exchange of the thesis radiator (Frick 2007, Table 4.1: a Ford
 * 6.8 L engine radiator, 0.686 m tubes, water coolant) at one operating point,
 * by the effectiveness-NTU method (eqs. 2.9-2.16, Figure 4.5 solid) or the
 * Nusselt differential cross-flow method (eqs. 2.17-2.32, Figure 4.5 dashed
 * and Figure 4.6).  SI units; no state, no allocation, thread-safe.
 */
#ifndef HYDROTHERM_RADIATOR_H
#define HYDROTHERM_RADIATOR_H

#include "hydrotherm/hydrotherm_base.h"

#ifdef __cplusplus
extern "C" {
#endif

/*------------------------------------------------------------------------------
 * Radiator heat exchanger
 *----------------------------------------------------------------------------*/
typedef enum ht_radiator_method {
  HT_RADIATOR_ENTU = 0,    /* effectiveness-NTU, cross flow, both unmixed     */
  HT_RADIATOR_NUSSELT = 1  /* Nusselt's series solution                       */
} ht_radiator_method;

/* The operating point. */
typedef struct ht_radiator_point_in {
  double air_speed_ms;     /* air face velocity V_a (>= 0)                    */
  double coolant_kgs;      /* coolant (water) mass flow (> 0)                 */
  double T_coolant_in_K;   /* coolant inlet, 273.15-373.15 K                  */
  double T_air_in_K;       /* air inlet, 250-400 K                            */
} ht_radiator_point_in;

/* What either method gives. */
typedef struct ht_radiator_point {
  double T_coolant_out_K;  /* mean coolant outlet temperature                 */
  double T_air_out_K;      /* mean air outlet temperature                     */
  double Q_W;              /* heat from the coolant to the air                */
  double UA_W_K;           /* overall conductance                             */
  double eps;              /* effectiveness Q / Q_max                         */
  double NTU;              /* UA / C_min                                      */
  int terms;               /* Nusselt series terms summed (0 for e-NTU)       */
  double h_air_W_m2K;      /* air-side convection coefficient                 */
  double h_coolant_W_m2K;  /* coolant-side convection coefficient             */
  double Re_air;           /* air Reynolds number on the core depth           */
  double Re_coolant;       /* coolant Reynolds number in one tube             */
} ht_radiator_point;

/* Relative tolerance at which the Nusselt series is truncated. */
#define HT_RADIATOR_SERIES_TOL 1e-12

/* "entu" / "nusselt" -> method; HT_OK or HT_EINVAL. */
int ht_radiator_method_parse(const char* name, ht_radiator_method* method);
const char* ht_radiator_method_name(ht_radiator_method method);

/* One operating point on the thesis radiator.  HT_OK; HT_EINVAL for a NULL
 * pointer, an unknown method or an input out of range; HT_ESOLVER if the
 * series did not converge. */
int ht_radiator_solve(ht_radiator_method method, const ht_radiator_point_in* in,
                      ht_radiator_point* out);

/* Mean coolant temperature along the tubes by the Nusselt method (Figure 4.6):
 * n >= 2 points, x_m[i] from 0 to the tube length, caller-owned arrays.
 * *terms (may be NULL) is the most series terms any point needed.  Returns
 * as ht_radiator_solve. */
int ht_radiator_profile(const ht_radiator_point_in* in, int n, double* x_m, double* T_K,
                        int* terms);

/* Tube length of the thesis radiator (m). */
double ht_radiator_tube_length_m(void);

#ifdef __cplusplus
}
#endif
#endif
