/* hydrotherm_config.h -- the thesis bench's parameters and scenarios (plugin/scenario):
 * the key table, ht_config, --set.  Scenario files: hydrotherm_config_yaml.h */
#ifndef HYDROTHERM_CONFIG_H
#define HYDROTHERM_CONFIG_H

#include <stddef.h>

#include "hydrotherm/hydrotherm_base.h"
#include "hydrotherm/hydrotherm_controller.h" /* ht_step */

#ifdef __cplusplus
extern "C" {
#endif

/*------------------------------------------------------------------------------
 * The thesis bench: parameters, scenarios, and the assembly.
 *----------------------------------------------------------------------------*/

/* One documented configuration key (a parameter or a scalar scenario key). */
typedef struct ht_key_info {
  const char* name;         /* key, as in --set and scenario files            */
  const char* unit;         /* SI unit ("-" for none)                          */
  double def;               /* default of the thesis-bench set                 */
  double min, max;          /* physical range accepted                         */
  const char* source;       /* where the value comes from in the thesis        */
  const char* doc;          /* one-line meaning                                */
} ht_key_info;

int ht_key_count(void);
const ht_key_info* ht_key_at(int i);
const ht_key_info* ht_key_find(const char* name);
/* Up to n names closest to `name` (edit distance), for "did you mean". */
int ht_key_suggest(const char* name, const char** out, int n);

typedef struct ht_config ht_config; /* parameter values + scenario (opaque) */

/* The name of the built-in scenario (ht_config_create's, no file): what
 * `run`, `sweep` and the results' "# scenario:" line call it. */
#define HT_BUILTIN_SCENARIO "built-in Test 1"
ht_config* ht_config_create(void);           /* thesis-bench defaults, named HT_BUILTIN_SCENARIO */
ht_config* ht_config_clone(const ht_config* c);
void ht_config_free(ht_config** c);
/* Sets a scalar key; refuses unknown keys and values outside the range, with
 * a message in err (err may be NULL). */
int ht_config_set(ht_config* c, const char* key, double value, char* err, size_t errlen);
int ht_config_get(const ht_config* c, const char* key, double* value);
/* Parses "key=value" as given to --set. */
int ht_config_set_arg(ht_config* c, const char* arg, char* err, size_t errlen);
const char* ht_config_name(const ht_config* c);
/* The value of key as a word: an enumerated key's name for its code
 * ("poppet", "lqi"), else the number.  HT_OK, or HT_ENOTFOUND (no such key). */
int ht_config_word(const ht_config* c, const char* key, char* out, size_t n);
/* The scenario file's `description:`, printable ("" when it has none; the
 * built-in defaults: "the built-in Test 1 (...)"). */
const char* ht_config_description(const ht_config* c);
/* Input step schedules of the scenario: "Q_in_W", "v_ram_ms", "T_amb_K",
 * "u_fan_V", "u_pump_V". Returns the number of steps, fills up to n. */
int ht_config_schedule(const ht_config* c, const char* input, ht_step* out, int n);
int ht_config_add_step(ht_config* c, const char* input, double t_s, double value);

/* A disturbance window: a stretch of the run in which an input of the plant's
 * surroundings (the heater power Q_in_W, the ram-air speed v_ram_ms, the
 * ambient temperature T_amb_K) holds a value other than its key's (the
 * scenario's heat_disturbance, ram_air and ambient lists, added steps). */
typedef struct ht_disturbance {
  const char* input;      /* "Q_in_W", "v_ram_ms" or "T_amb_K" (static)      */
  double t_on_s, t_off_s; /* [t_on_s, t_off_s); t_off_s = duration_s when it
                             lasts to the end                                */
  double value, base;     /* the input's value in the window and its key's   */
} ht_disturbance;
/* The scenario's disturbance windows from its schedules, by input (Q_in_W,
 * v_ram_ms, T_amb_K) and in time order, those that start before duration_s.
 * Returns how many there are; fills up to n (out may be NULL). */
int ht_config_disturbances(const ht_config* c, ht_disturbance* out, int n);

#ifdef __cplusplus
}
#endif

#endif /* HYDROTHERM_CONFIG_H */
