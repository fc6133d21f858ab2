/* fuzz_scenario.c -- the YAML scenario loader (ht_config_load_yaml_mem, the
 * in-memory entry point of ht_config_load_yaml).
 *
 * Properties: a refused file leaves the configuration byte for byte as it was
 * and the message is one line "NAME:LINE: ..."; an accepted one leaves every
 * key inside its documented range, enumerations at integer codes, and
 * schedules sorted in time, and loading the same file again over the result
 * changes nothing (a file says what it sets, whatever came before). */
#include "fuzz_util.h"

#include "config.h"

#include <math.h>

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static ht_config* base;
  if (!base) base = ht_config_create();
  ht_config* c = ht_config_clone(base);
  char err[1024];
  const int rc = ht_config_load_yaml_mem(c, "fuzz.yaml", (const char*)data, size, err, sizeof err);
  if (rc != HT_OK) {
    HT_FUZZ_CHECK(memcmp(c, base, sizeof *c) == 0, "refused but changed (%s)", err);
    HT_FUZZ_CHECK(ht_fuzz_one_line(err), "message '%s'", err);
    HT_FUZZ_CHECK(strncmp(err, "fuzz.yaml:", 10) == 0, "message '%s'", err);
  } else {
    for (int i = 0; i < ht_key_count(); ++i) {
      const ht_key_info* k = ht_key_at(i);
      HT_FUZZ_CHECK(isfinite(c->v[i]) && c->v[i] >= k->min && c->v[i] <= k->max, "%s = %g",
                    k->name, c->v[i]);
      if (ht_key_enum_count(i))
        HT_FUZZ_CHECK(c->v[i] == floor(c->v[i]), "%s = %g", k->name, c->v[i]);
    }
    for (int s = 0; s < HT_NINPUTS; ++s) {
      const ht_schedule* sc = &c->sched[s];
      HT_FUZZ_CHECK(sc->n >= 0 && sc->n <= HT_MAX_STEPS, "%d steps", sc->n);
      for (int j = 1; j < sc->n; ++j)
        HT_FUZZ_CHECK(sc->step[j - 1].t_s < sc->step[j].t_s, "schedule %d unsorted", s);
    }
    ht_config* again = ht_config_clone(c);
    HT_FUZZ_CHECK(ht_config_load_yaml_mem(again, "fuzz.yaml", (const char*)data, size, err,
                                          sizeof err) == HT_OK,
                  "accepted once, refused over its own result: %s", err);
    HT_FUZZ_CHECK(memcmp(again->v, c->v, sizeof c->v) == 0, "a second load changed a value");
    HT_FUZZ_CHECK(memcmp(again->sched, c->sched, sizeof c->sched) == 0,
                  "a second load changed a schedule");
    ht_config_free(&again);
  }
  ht_config_free(&c);
  return 0;
}
