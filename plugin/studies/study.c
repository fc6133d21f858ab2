/* study.c -- what the studies share: the configuration order (defaults or a
 * copy of base, the study's set-up, the parameter overlay, the sets) and the
 * library's runner of one scenario. */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_studies.h"
#include "hydrotherm/hydrotherm_config_yaml.h"
#include "hydrotherm/hydrotherm_control.h" /* ht_scenario_build */

#include <stdio.h>
#include <string.h>

#include "ht_base.h"

int ht_study_overlay(ht_config* c, const char* params_path, const char* const* sets, int nsets,
                     char* err, size_t errlen) {
  char e[1024];
  if (params_path) {
    const int rc = ht_config_load_params(c, params_path, e, sizeof e);
    if (rc != HT_OK) {
      ht_format_error(err, errlen, "--params: %s", e);
      return rc;
    }
  }
  for (int i = 0; i < nsets; ++i) {
    const int rc = ht_config_set_arg(c, sets[i], e, sizeof e);
    if (rc != HT_OK) {
      ht_format_error(err, errlen, "--set %s: %s", sets[i], e);
      return rc;
    }
  }
  return HT_OK;
}

int ht_study_run_scenario(const char* yaml, const char* params_path, const char* const* sets,
                          int nsets, const char* integrator, ht_metrics* m, char* err,
                          size_t errlen) {
  char e[1024];
  ht_run_options o;
  ht_run_options_default(&o);
  if (integrator && ht_integrator_from_name(integrator, &o.integrator) != HT_OK) {
    ht_format_error(err, errlen, "--integrator '%s': expected cvode, rkm or cpodes", integrator);
    return HT_EINVAL;
  }
  ht_config* c = ht_config_create();
  if (!c) return HT_ENOMEM;
  int rc = HT_OK;
  if (yaml && (rc = ht_config_load_yaml(c, yaml, e, sizeof e)) != HT_OK)
    ht_format_error(err, errlen, "%s", e);
  if (rc == HT_OK) rc = ht_study_overlay(c, params_path, sets, nsets, err, errlen);
  if (rc != HT_OK) {
    ht_config_free(&c);
    return rc;
  }
  double v, duration = 0;
  if (ht_config_get(c, "rtol", &v) == HT_OK) o.rtol = v;
  if (ht_config_get(c, "atol_scale", &v) == HT_OK) o.atol_scale = v;
  if (ht_config_get(c, "reinit_du_V", &v) == HT_OK) o.reinit_du_V = v;
  ht_config_get(c, "duration_s", &duration);
  ht_world* w = ht_world_create();
  char berr[512] = "";
  rc = w ? ht_scenario_build(w, c, NULL, NULL, berr, sizeof berr) : HT_ENOMEM; /* with the scenario's law */
  if (rc == HT_OK) rc = ht_world_init(w, &o);
  if (rc == HT_OK) rc = ht_world_run(w, duration, NULL, NULL);
  if (rc == HT_OK) rc = ht_world_get_metrics(w, m);
  if (rc != HT_OK)
    ht_format_error(err, errlen, "%s: %s: %s", yaml ? yaml : "built-in Test 1", ht_code_name(rc),
                    w ? ht_world_errmsg(w) : "out of memory");
  ht_world_free(&w);
  ht_config_free(&c);
  return rc;
}

