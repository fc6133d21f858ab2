/* ht_test.h -- helpers shared by the cmocka plant tests (include after
 * <cmocka.h>): read and set configuration keys, read a world's signals,
 * failing the test with a message where the library refuses. */
#ifndef HT_TEST_H
#define HT_TEST_H

#include <math.h>

#include "hydrotherm/hydrotherm.h"

#define HT_TEST_PI 3.14159265358979323846
#define RPM (60.0 / (2.0 * HT_TEST_PI)) /* rpm per rad/s */

static inline double key(const ht_config* c, const char* k) {
  double v = NAN;
  assert_int_equal(ht_config_get(c, k, &v), HT_OK);
  return v;
}

static inline void set(ht_config* c, const char* k, double v) {
  char err[256];
  if (ht_config_set(c, k, v, err, sizeof err) != HT_OK) fail_msg("%s", err);
}

static inline double sig(const ht_world* w, const char* name) {
  double v = NAN;
  if (ht_world_get(w, name, &v) != HT_OK) fail_msg("no signal %s", name);
  return v;
}

/* A program's own law for the tests: a proportional fan command on the
 * engine temperature with a fixed pump command, 12 kW asked of the heaters.
 * Its one state double counts its samples. */
typedef struct p_law {
  double T_set_K, gain_V_K, u_pump_V;
} p_law;

static inline int p_size(const void* c) {
  (void)c;
  return 1;
}
static inline void p_reset(const void* c, double* x) {
  (void)c;
  x[0] = 0;
}
static inline int p_step(const void* content, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  const p_law* p = content;
  (void)t;
  a->u_fan_V = p->gain_V_K * (s->T_engine_K - p->T_set_K);
  a->u_pump_V = p->u_pump_V;
  a->Q_heater_W = 12000.0;
  x[0] += 1;
  return 0;
}

#endif
