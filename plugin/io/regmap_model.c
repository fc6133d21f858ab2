/* regmap_model.c -- the register map of a model: its channels placed by
 * the rule of regmap.c (regmap_rule.h), and a map bound to a model (each
 * entry's channel id), docs/register-map.md.
 *
 * The rule: a channel the thesis bench's binding names is carried by its
 * named signal at the built-in register; every other channel of a kind the
 * bench carries goes after the named signals under its own name, sensors
 * from the first free input register on, commands in holding registers
 * from HT_REG_CHANNEL_CMD_LO on (after seq: the command block a controller
 * writes in one request); inject stays at HT_REG_INJECT_ADDR while the
 * commands end before it and otherwise follows the last of them, outside the
 * block either way.  The thesis bench
 * binds every named signal and has no other channel of a carried kind, so
 * its map is the built-in map, entry for entry (tests/test_bench_roles.c).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "regmap_rule.h"

/* Sensor (input) or actuator channel id of name in w, -1 if none. */
static int channel_id(const ht_world* w, int sensor, const char* name) {
  return sensor ? ht_world_sensor_index(w, name) : ht_world_actuator_index(w, name);
}

int ht_regmap_bind(ht_regmap* m, const ht_world* w, char* err, size_t n) {
  if (!m || !w) return HT_EINVAL;
  for (int i = 0; i < 4; ++i) m->coil[i] = -1;
  for (int sig = 0; sig < ht_regmap_count(m); ++sig) {
    ht_reg_entry* e = &m->e[sig];
    e->chan = -1;
    const int sensor = ht_regmap_is_sensor_(m, sig);
    if (sig >= HT_REG_NSIGNALS) {
      struct ht_reg_channel* c = &m->channel[sig - HT_REG_NSIGNALS];
      c->kind = -1;
      if (!e->present) continue;
      e->chan = channel_id(w, sensor, c->name);
      ht_channel_info in;
      if (e->chan < 0 || (sensor ? ht_world_sensor_info(w, e->chan, &in) : ht_world_actuator_info(w, e->chan, &in))) {
        snprintf(err, n, "register map %s: %s: the model has no %s of that name", m->source, c->name,
                 sensor ? "sensor" : "actuator");
        return HT_EINVAL;
      }
      c->kind = in.kind;
      c->lo = in.lo;
      c->hi = in.hi;
      continue;
    }
    int role;
    const int kind = ht_regmap_named_kind_(sig, &role);
    if (kind < 0) continue;
    e->chan = sensor ? ht_world_sensor_role(w, (ht_sensor_kind)kind, (ht_role)role)
                     : ht_world_actuator_role(w, (ht_actuator_kind)kind, (ht_role)role);
  }
  /* the poppets' bits: the coils of the binding, poppet[0..3] */
  int k = 0;
#define HT_C(field, kind, role)                                                                       \
  if (kind == HT_ACTUATOR_COIL1 || kind == HT_ACTUATOR_COIL2) {                                       \
    if (k < 4) m->coil[k] = ht_world_actuator_role(w, (ht_actuator_kind)(kind), (ht_role)(role));     \
    ++k;                                                                                              \
  }
  HT_ACTUATOR_BINDING_LIST(HT_C)
#undef HT_C
  m->ny = ht_world_sensor_count(w);
  m->nu = ht_world_actuator_count(w);
  return ht_regmap_check(m, err, n);
}

/* Is actuator (sensor) id carried by an entry of m already? */
static int carried(const ht_regmap* m, int sensor, int id) {
  for (int sig = 0; sig < ht_regmap_count(m); ++sig)
    if (m->e[sig].present && ht_regmap_is_sensor_(m, sig) == sensor && m->e[sig].chan == id) return 1;
  if (!sensor && m->e[HT_RC_POPPETS].present)
    for (int i = 0; i < 4; ++i)
      if (m->coil[i] == id) return 1;
  return 0;
}

int ht_regmap_of_world(ht_regmap* m, const ht_world* w, char* err, size_t n) {
  if (!m || !w) return HT_EINVAL;
  ht_regmap_default(m);
  int rc = ht_regmap_bind(m, w, err, n);
  if (rc && rc != HT_EINVAL) return rc;
  /* a named signal whose role the model does not bind is left out */
  for (int sig = 0; sig < HT_REG_NSIGNALS; ++sig) {
    int role;
    if (ht_regmap_named_kind_(sig, &role) >= 0 && m->e[sig].chan < 0) m->e[sig].present = 0;
  }
  if (m->coil[0] < 0 && m->coil[1] < 0 && m->coil[2] < 0 && m->coil[3] < 0) m->e[HT_RC_POPPETS].present = 0;
  /* the other channels of the kinds the bench carries, after the named ones */
  int next_in = ht_regmap_table_size(m, HT_REG_INPUT), next_cmd = HT_REG_CHANNEL_CMD_LO;
  for (int sensor = 1; sensor >= 0; --sensor) {
    const int count = sensor ? ht_world_sensor_count(w) : ht_world_actuator_count(w);
    for (int id = 0; id < count; ++id) {
      ht_channel_info in;
      if (sensor ? ht_world_sensor_info(w, id, &in) : ht_world_actuator_info(w, id, &in)) continue;
      const wire* wr = ht_regmap_wire_(sensor, in.kind);
      if (!wr || carried(m, sensor, id)) continue;
      int* next = sensor ? &next_in : &next_cmd;
      if (m->n_channels == HT_REG_MAX_CHANNELS) {
        snprintf(err, n, "the model's map: no room for channel %s: a map carries at most %d channels besides the "
                         "named signals",
                 in.name, HT_REG_MAX_CHANNELS);
        return HT_EINVAL;
      }
      if (!sensor && *next + ht_regmap_width_(wr->type) > HT_REG_MAX_WRITE) {
        snprintf(err, n, "the model's map: no room for command %s: the command block (holding 0..%d) would be "
                         "longer than one Modbus write (%d registers)",
                 in.name, *next + ht_regmap_width_(wr->type) - 1, HT_REG_MAX_WRITE);
        return HT_EINVAL;
      }
      const int sig = HT_REG_NSIGNALS + m->n_channels++;
      struct ht_reg_channel* c = &m->channel[sig - HT_REG_NSIGNALS];
      snprintf(c->name, sizeof c->name, "%s", in.name);
      /* a command is written within its channel's range */
      const double lo = sensor ? wr->lo : fmax(wr->lo, in.lo), hi = sensor ? wr->hi : fmin(wr->hi, in.hi);
      ht_regmap_put_(m, sig, sensor ? HT_REG_INPUT : HT_REG_HOLDING, *next, wr->type, wr->scale, 0, lo, hi);
      *next += ht_regmap_width_(wr->type);
    }
  }
  /* commands past inject's place: inject follows the block */
  if (next_cmd > HT_REG_INJECT_ADDR) m->e[HT_RC_INJECT].addr = next_cmd;
  return ht_regmap_bind(m, w, err, n);
}

static int model_channel(const void* ctx, const char* name) {
  const ht_world* w = ctx;
  return ht_world_sensor_index(w, name) >= 0 || ht_world_actuator_index(w, name) >= 0;
}

int ht_regmap_load_world(ht_regmap* m, const char* path, const ht_world* w, char* err, size_t n) {
  if (!w) return ht_regmap_load(m, path, err, n);
  int rc = ht_regmap_of_world(m, w, err, n);
  if (!rc) rc = ht_regmap_load_(m, path, model_channel, w, err, n);
  return rc ? rc : ht_regmap_bind(m, w, err, n);
}
