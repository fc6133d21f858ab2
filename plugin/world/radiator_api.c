/* radiator_api.c -- the public radiator C API (hydrotherm_radiator.h) over the
 * pure models of thermal/th_radiator.h, on the Table 4.1 radiator. */
#include "hydrotherm/hydrotherm_radiator.h"
#include "th_radiator.h"

#include <stddef.h>
#include <string.h>

int ht_radiator_method_parse(const char* name, ht_radiator_method* method) {
  if (!name || !method) return HT_EINVAL;
  if (strcmp(name, "entu") == 0) {
    *method = HT_RADIATOR_ENTU;
    return HT_OK;
  }
  if (strcmp(name, "nusselt") == 0) {
    *method = HT_RADIATOR_NUSSELT;
    return HT_OK;
  }
  return HT_EINVAL;
}

const char* ht_radiator_method_name(ht_radiator_method method) {
  switch (method) {
    case HT_RADIATOR_ENTU: return "entu";
    case HT_RADIATOR_NUSSELT: return "nusselt";
  }
  return "unknown";
}

static int to_code(int th_rc) {
  if (th_rc == TH_OK) return HT_OK;
  if (th_rc == TH_ENOCONV) return HT_ESOLVER;
  return HT_EINVAL;
}

static void to_inputs(const ht_radiator_point_in* in, th_radiator_inputs* t) {
  t->T_coolant_in_K = in->T_coolant_in_K;
  t->T_air_in_K = in->T_air_in_K;
  t->m_coolant_kgs = in->coolant_kgs;
  t->V_air_ms = in->air_speed_ms;
}

int ht_radiator_solve(ht_radiator_method method, const ht_radiator_point_in* in,
                      ht_radiator_point* out) {
  if (!in || !out) return HT_EINVAL;
  th_radiator_params p;
  th_radiator_params_thesis(&p);
  th_radiator_inputs t;
  to_inputs(in, &t);
  th_radiator_out o;
  int rc;
  if (method == HT_RADIATOR_ENTU)
    rc = th_radiator_entu(&p, &t, &o);
  else if (method == HT_RADIATOR_NUSSELT)
    rc = th_radiator_nusselt(&p, &t, HT_RADIATOR_SERIES_TOL, &o);
  else
    return HT_EINVAL;
  if (rc != TH_OK) return to_code(rc);
  out->T_coolant_out_K = o.T_coolant_out_K;
  out->T_air_out_K = o.T_air_out_K;
  out->Q_W = o.Q_W;
  out->UA_W_K = o.UA;
  out->eps = o.eps;
  out->NTU = o.NTU;
  out->terms = o.terms;
  out->h_air_W_m2K = o.h_air_WmK2;
  out->h_coolant_W_m2K = o.h_coolant_WmK2;
  out->Re_air = o.Re_air;
  out->Re_coolant = o.Re_coolant;
  return HT_OK;
}

int ht_radiator_profile(const ht_radiator_point_in* in, int n, double* x_m, double* T_K,
                        int* terms) {
  if (!in) return HT_EINVAL;
  th_radiator_params p;
  th_radiator_params_thesis(&p);
  th_radiator_inputs t;
  to_inputs(in, &t);
  return to_code(
      th_radiator_nusselt_profile(&p, &t, HT_RADIATOR_SERIES_TOL, n, x_m, T_K, terms));
}

double ht_radiator_tube_length_m(void) {
  th_radiator_params p;
  th_radiator_params_thesis(&p);
  return p.L_tube_m;
}
