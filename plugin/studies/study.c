/* study.c -- what the studies share: the configuration order (defaults or a
 * copy of base, the study's set-up, the parameter overlay, the sets) and the
 * library's runner of one scenario (ht_run_config, metrics only). */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_studies.h"
#include "hydrotherm/hydrotherm_config_yaml.h"
#include "hydrotherm/hydrotherm_run.h" /* ht_run_config */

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
  /* the one run path, into no sinks: the metrics only */
  ht_run_spec spec = HT_RUN_SPEC_INIT;
  spec.where = yaml ? yaml : HT_BUILTIN_SCENARIO;
  spec.integrator = integrator;
  ht_run_result r;
  rc = ht_run_config(c, &spec, NULL, 0, &r);
  ht_config_free(&c);
  if (rc == HT_OK && !r.have_metrics) rc = HT_ESTATE;
  if (rc != HT_OK) {
    ht_format_error(err, errlen, "%s", r.err[0] ? r.err : ht_code_name(rc));
    return rc;
  }
  *m = r.metrics;
  return HT_OK;
}
