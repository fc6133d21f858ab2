/* hydrotherm_config_yaml.h -- scenario files and parameter overlays (YAML, libyaml;
 * plugin/scenario/config_yaml.c): in libhydrotherm, not in libhydrotherm_core */
#ifndef HYDROTHERM_CONFIG_YAML_H
#define HYDROTHERM_CONFIG_YAML_H

#include <stddef.h>

#include "hydrotherm/hydrotherm_config.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Loads a YAML scenario file over c.  On failure err holds one line naming
 * the file, line, key and what was expected. */
int ht_config_load_yaml(ht_config* c, const char* path, char* err, size_t errlen);
/* Loads a parameter overlay over c: a YAML file of `params: {key: value}`
 * (any scenario key may be given), as ht_config_load_yaml, but c keeps its
 * name (the scenario's).  A scenario's `params_file: FILE` loads one too. */
int ht_config_load_params(ht_config* c, const char* path, char* err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif /* HYDROTHERM_CONFIG_YAML_H */
