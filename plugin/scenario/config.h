/* config.h -- the configuration (parameter set + scenario) behind ht_config.
 *
 * Every scalar is one documented key of the table in config.c; the enum below
 * indexes it.  Schedules (input steps) sit beside the scalars.  Internal to the
 * library: programs use the ht_config_* functions of hydrotherm.h.
 */
#ifndef HT_CONFIG_INTERNAL_H
#define HT_CONFIG_INTERNAL_H

#include "ht_base.h"
#include "hydrotherm/hydrotherm_config.h"
#include "schedule.h"

#ifdef __cplusplus
extern "C" {
#endif

/* X-macro of the keys: X(ID, name, unit, default, min, max, source, doc) */
#include "config_keys.def"

typedef enum ht_key_id {
#define HT_KEY(id, name, unit, def, lo, hi, src, doc) id,
  HT_CONFIG_KEYS(HT_KEY)
#undef HT_KEY
  HT_NKEYS
} ht_key_id;

struct ht_config {
  double v[HT_NKEYS];                /* scalar values, SI                     */
  unsigned char set_by_user[HT_NKEYS];/* 1 where a file or --set gave it     */
  ht_schedule sched[HT_NINPUTS];     /* step schedules of the inputs          */
  char name[128];                    /* scenario name                         */
  char description[512];             /* the file's description: ("" none)     */
  char source[512];                  /* file it was loaded from (or "")       */
};

/* Parses a value text for key: a number, or for an enumerated key
 * (HT_CONFIG_ENUMS in config_keys.def) one of its names or an integer code. */
int ht_config_parse_value(const char* key, const char* text, double* out, char* err,
                          size_t errlen);

/* Enumerated keys (HT_CONFIG_ENUMS): the number of codes of key id (0 if the
 * key is not an enumeration), the name of a code, and the "expected" text of
 * messages ("servo or poppet (or 0 or 1)"). */
int ht_key_enum_count(int id);
int ht_key_enum_name(int id, int code, char* out, size_t n);
int ht_key_enum_expected(int id, char* out, size_t n);

/* ht_config_load_yaml from a buffer: name is used in messages and as the
 * scenario's default name. */
int ht_config_load_yaml_mem(ht_config* c, const char* name, const char* data, size_t len,
                            char* err, size_t errlen);

/* Limits of a scenario file (config_yaml.c): its size in bytes, the nesting
 * depth of its lists and mappings (a scenario needs 3), and the number of
 * anchors and of aliases (each). */
#define HT_YAML_MAX_BYTES (1024 * 1024)
#define HT_YAML_MAX_DEPTH 32
#define HT_YAML_MAX_ANCHORS 256

/* ht_config_add_step with the on_base mark (see ht_schedule). */
int ht_config_add_step_on_base(ht_config* c, const char* input, double t_s, double value,
                               int on_base);

#ifdef __cplusplus
}
#endif
#endif
