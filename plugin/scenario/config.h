/* config.h -- the configuration (parameter set + scenario) behind ht_config.
 *
 * Every scalar is one documented key of the table in config.c; the enum below
 * indexes it.  Schedules (input steps) sit beside the scalars.  Internal to the
 * library: programs use the ht_config_* functions of hydrotherm.h.
 */
#ifndef HT_CONFIG_INTERNAL_H
#define HT_CONFIG_INTERNAL_H

#include "ht_base.h"
#include "hydrotherm/hydrotherm.h"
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
  char source[512];                  /* file it was loaded from (or "")       */
};

/* Parses a value text for key (numbers, or servo/poppet, pid/open_loop). */
int ht_config_parse_value(const char* key, const char* text, double* out, char* err,
                          size_t errlen);

/* ht_config_add_step with the on_base mark (see ht_schedule). */
int ht_config_add_step_on_base(ht_config* c, const char* input, double t_s, double value,
                               int on_base);

#ifdef __cplusplus
}
#endif
#endif
