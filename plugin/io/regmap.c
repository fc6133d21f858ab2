/* regmap.c -- the Modbus register map: which register carries which signal,
 * with scaling, valid range and 32-bit word order (docs/register-map.md).
 *
 * One rule makes every map (regmap_model.c applies it to a model): the named
 * signals (the thesis bench's binding, HT_SENSOR_BINDING_LIST and
 * HT_ACTUATOR_BINDING_LIST of hydrotherm_world.h, and the bench's own
 * counters) in the order of ht_reg_signal, each table from address 0, inject
 * at HT_REG_INJECT_ADDR; a model's other channels after them.  A signal that
 * is a channel is scaled by its kind (k_wire, one line per kind); the bench's
 * own signals by k_own.  The built-in map is the rule on the thesis bench.
 *
 * Invariants a checked map keeps: sensors live in input registers, commands
 * in holding registers (a channel entry: its table says which vector); no
 * two signals share a register; every command range [lo, hi] lies inside the
 * physical range of the command (a bound channel: its channel's range) and
 * encodes without clamping into its register type; the fault-injection
 * register lies outside the block of command registers a controller writes.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm_bench.h"
#include "hydrotherm/hydrotherm_files.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>

#include "regmap_rule.h"

static const char* const k_names[HT_REG_NSIGNALS] = {
#define HT_RS_NAME(field, id, unit, doc) #field,
    HT_SENSOR_LIST(HT_RS_NAME)
#undef HT_RS_NAME
    "step",       "status",          "u_fan_V",          "u_pump_V",
    "Q_heater_W",  "poppets",         "duty_fan",        "duty_pump",        "seq",
    "inject"};

/*------------------------------------------------------------ the rule
 * How a channel kind goes on the wire: register type, SI units per count and
 * the valid range of a reading (sensors) or the range a command is written
 * in (actuators).  One line per kind: the thesis bench's named signals (by
 * their kinds in the binding lists of hydrotherm_world.h) and a model's other
 * channels take their scaling from here.  A kind without a line (load
 * pressure, valve flow: no sensor on the bench) is not carried. */
static const wire k_wire[] = {
    {1, HT_SENSOR_TEMPERATURE, HT_REG_U16, 0.01, 250, 450},
    {1, HT_SENSOR_AMBIENT, HT_REG_U16, 0.01, 250, 350},
    {1, HT_SENSOR_SPEED, HT_REG_U16, 0.1, 0, 5000},
    {1, HT_SENSOR_COOLANT_FLOW, HT_REG_U16, 0.001, 0, 50},
    {1, HT_SENSOR_PRESSURE_SUPPLY, HT_REG_U16, 1000, 0, 40e6},
    {1, HT_SENSOR_PRESSURE_RETURN, HT_REG_U16, 1000, 0, 40e6},
    {0, HT_ACTUATOR_COMMAND, HT_REG_U16, 0.001, 0, 10},
    {0, HT_ACTUATOR_HEATER, HT_REG_U16, 1, 0, 60000},
    {0, HT_ACTUATOR_COIL1, HT_REG_U16, 1, 0, 1},
    {0, HT_ACTUATOR_COIL2, HT_REG_U16, 1, 0, 1},
};

const wire* ht_regmap_wire_(int sensor, int kind) {
  for (size_t i = 0; i < sizeof k_wire / sizeof k_wire[0]; ++i)
    if (k_wire[i].sensor == sensor && k_wire[i].kind == kind) return &k_wire[i];
  return NULL;
}

/* The bench's own signals (its clock and counters, the poppets' bits, the
 * PWM drive's duties, fault injection): no channel of a model. */
static const struct own {
  int sig;
  ht_reg_type type;
  double scale, lo, hi;
} k_own[] = {
    {HT_RS_T_S, HT_REG_U32, 0.001, 0, 4294967.0},        {HT_RS_STEP, HT_REG_U32, 1, 0, 4294967295.0},
    {HT_RS_STATUS, HT_REG_U16, 1, 0, 65535},             {HT_RC_POPPETS, HT_REG_U16, 1, 0, 15},
    {HT_RC_DUTY_FAN, HT_REG_U16, 0.0001, 0, 1},          {HT_RC_DUTY_PUMP, HT_REG_U16, 0.0001, 0, 1},
    {HT_RC_SEQ, HT_REG_U32, 1, 0, 4294967295.0},         {HT_RC_INJECT, HT_REG_U16, 1, 0, 65535},
};


int ht_regmap_is_sensor_(const ht_regmap* m, int sig) {
  return sig < HT_REG_NSIGNALS ? sig < HT_RS_NSENSORS : m->e[sig].table == HT_REG_INPUT;
}

/* The kind and role of a named signal through the thesis binding (-1: the
 * bench's own signal). */
int ht_regmap_named_kind_(int sig, int* role) {
  const char* nm = k_names[sig];
  *role = -1;
  if (sig < HT_RS_NSENSORS) {
#define HT_K(field, kind, r)      \
  if (strcmp(nm, #field) == 0) {  \
    *role = r;                    \
    return kind;                  \
  }
    HT_SENSOR_BINDING_LIST(HT_K)
  } else {
    HT_ACTUATOR_BINDING_LIST(HT_K)
#undef HT_K
  }
  return -1;
}

/* Physical range of each command: a map may narrow it, never widen it (a
 * bound channel command: its channel's range; not bound: any). */
static void physical_range(const ht_regmap* m, int sig, double* lo, double* hi) {
  if (sig >= HT_REG_NSIGNALS) {
    const struct ht_reg_channel* c = &m->channel[sig - HT_REG_NSIGNALS];
    *lo = c->kind >= 0 ? c->lo : -INFINITY;
    *hi = c->kind >= 0 ? c->hi : INFINITY;
    return;
  }
  switch (sig) {
  case HT_RC_U_FAN:
  case HT_RC_U_PUMP: *lo = 0; *hi = 10; break;
  case HT_RC_Q_HEATER: *lo = 0; *hi = 1e6; break;
  case HT_RC_POPPETS: *lo = 0; *hi = 15; break;
  case HT_RC_INJECT: *lo = 0; *hi = 65535; break;
  case HT_RC_DUTY_FAN:
  case HT_RC_DUTY_PUMP: *lo = 0; *hi = 1; break;
  default: *lo = -INFINITY; *hi = INFINITY; break;
  }
}

const char* ht_reg_signal_name(int sig) {
  return sig >= 0 && sig < HT_REG_NSIGNALS ? k_names[sig] : "?";
}

int ht_regmap_count(const ht_regmap* m) { return HT_REG_NSIGNALS + (m ? m->n_channels : 0); }

const char* ht_regmap_name(const ht_regmap* m, int sig) {
  if (m && sig >= HT_REG_NSIGNALS && sig < ht_regmap_count(m)) return m->channel[sig - HT_REG_NSIGNALS].name;
  return ht_reg_signal_name(sig);
}

void ht_regmap_put_(ht_regmap* m, int sig, ht_reg_table t, int addr, ht_reg_type type, double scale,
                double offset, double lo, double hi) {
  m->e[sig] = (ht_reg_entry){1, t, addr, type, scale, offset, lo, hi, -1};
}


/* The built-in layout: every named signal in the order of ht_reg_signal,
 * each table from address 0 on (sensors: t_s, HT_SENSOR_LIST's, step,
 * status; commands: u_fan_V, u_pump_V, Q_heater_W, poppets, the duties,
 * seq), inject at HT_REG_INJECT_ADDR; scaled by its kind (k_wire) or as the
 * bench's own (k_own). */
void ht_regmap_default(ht_regmap* m) {
  memset(m, 0, sizeof *m);
  for (int i = 0; i < HT_REG_MAX_ENTRIES; ++i) m->e[i].chan = -1;
  for (int i = 0; i < 4; ++i) m->coil[i] = -1;
  int next[2] = {0, 0};
  for (int sig = 0; sig < HT_REG_NSIGNALS; ++sig) {
    const int sensor = sig < HT_RS_NSENSORS;
    const ht_reg_table t = sensor ? HT_REG_INPUT : HT_REG_HOLDING;
    int role;
    const wire* w = ht_regmap_wire_(sensor, ht_regmap_named_kind_(sig, &role));
    ht_reg_type type = HT_REG_U16;
    double scale = 1, lo = 0, hi = 0;
    if (w) {
      type = w->type, scale = w->scale, lo = w->lo, hi = w->hi;
    } else {
      for (size_t i = 0; i < sizeof k_own / sizeof k_own[0]; ++i)
        if (k_own[i].sig == sig) type = k_own[i].type, scale = k_own[i].scale, lo = k_own[i].lo, hi = k_own[i].hi;
    }
    const int addr = sig == HT_RC_INJECT ? HT_REG_INJECT_ADDR : next[t];
    ht_regmap_put_(m, sig, t, addr, type, scale, 0, lo, hi);
    if (sig != HT_RC_INJECT) next[t] += ht_regmap_width_(type);
  }
  snprintf(m->source, sizeof m->source, "built-in");
}

int ht_regmap_width_(ht_reg_type t) { return t >= HT_REG_U32 ? 2 : 1; }

static void type_range(ht_reg_type t, double* lo, double* hi) {
  switch (t) {
  case HT_REG_U16: *lo = 0; *hi = 65535; break;
  case HT_REG_S16: *lo = -32768; *hi = 32767; break;
  case HT_REG_U32: *lo = 0; *hi = 4294967295.0; break;
  default: *lo = -2147483648.0; *hi = 2147483647.0; break;
  }
}

/* Raw counts of the full scale: the highest raw value of the type. */
static double full_scale_raw(ht_reg_type t) {
  double lo, hi;
  type_range(t, &lo, &hi);
  return hi;
}

int ht_regmap_table_size(const ht_regmap* m, ht_reg_table t) {
  int n = 0;
  for (int s = 0; s < ht_regmap_count(m); ++s) {
    const ht_reg_entry* e = &m->e[s];
    if (e->present && e->table == t && e->addr + ht_regmap_width_(e->type) > n) n = e->addr + ht_regmap_width_(e->type);
  }
  return n;
}

int ht_regmap_check(const ht_regmap* m, char* err, size_t n) {
  static const int required[] = {HT_RS_T_ENGINE, HT_RC_U_FAN, HT_RC_U_PUMP, HT_RC_Q_HEATER};
  for (size_t i = 0; i < sizeof required / sizeof required[0]; ++i)
    if (!m->e[required[i]].present) {
      snprintf(err, n, "register map %s: signal %s is required", m->source, k_names[required[i]]);
      return HT_EINVAL;
    }
  if (m->n_channels < 0 || m->n_channels > HT_REG_MAX_CHANNELS) {
    snprintf(err, n, "register map %s: %d channels: expected 0..%d", m->source, m->n_channels, HT_REG_MAX_CHANNELS);
    return HT_EINVAL;
  }
  int cmd_lo = 1 << 30, cmd_hi = -1; /* block of command registers a controller writes */
  for (int s = 0; s < ht_regmap_count(m); ++s) {
    const ht_reg_entry* e = &m->e[s];
    if (!e->present) continue;
    const char* nm = ht_regmap_name(m, s);
    if (s < HT_REG_NSIGNALS && e->table != (ht_regmap_is_sensor_(m, s) ? HT_REG_INPUT : HT_REG_HOLDING)) {
      snprintf(err, n, "register map %s: %s must be in the %s registers", m->source, nm,
               ht_regmap_is_sensor_(m, s) ? "input" : "holding");
      return HT_EINVAL;
    }
    if (e->addr < 0 || e->addr + ht_regmap_width_(e->type) - 1 > HT_REG_MAX_ADDR) {
      snprintf(err, n, "register map %s: %s at address %d: expected 0..%d", m->source, nm, e->addr,
               HT_REG_MAX_ADDR);
      return HT_EINVAL;
    }
    if (!(e->scale != 0) || !isfinite(e->scale) || !isfinite(e->offset) || !(e->lo <= e->hi)) {
      snprintf(err, n, "register map %s: %s: expected a nonzero finite scale and min <= max",
               m->source, nm);
      return HT_EINVAL;
    }
    for (int o = 0; o < s; ++o) {
      const ht_reg_entry* f = &m->e[o];
      if (!f->present || f->table != e->table) continue;
      if (e->addr < f->addr + ht_regmap_width_(f->type) && f->addr < e->addr + ht_regmap_width_(e->type)) {
        snprintf(err, n, "register map %s: %s and %s overlap at %s register %d", m->source, nm,
                 ht_regmap_name(m, o), e->table == HT_REG_INPUT ? "input" : "holding", e->addr);
        return HT_EINVAL;
      }
    }
    if (ht_regmap_is_sensor_(m, s)) continue;
    double plo, phi, tlo, thi;
    physical_range(m, s, &plo, &phi);
    if (e->lo < plo || e->hi > phi) {
      snprintf(err, n,
               "register map %s: %s range [%g, %g] would write outside the command's range [%g, %g]",
               m->source, nm, e->lo, e->hi, plo, phi);
      return HT_EINVAL;
    }
    type_range(e->type, &tlo, &thi);
    const double r1 = (e->lo - e->offset) / e->scale, r2 = (e->hi - e->offset) / e->scale;
    const double rlo = fmin(r1, r2), rhi = fmax(r1, r2);
    if (rlo < tlo - 0.5 || rhi > thi + 0.5) {
      snprintf(err, n,
               "register map %s: %s range [%g, %g] needs raw counts [%.0f, %.0f], outside the "
               "register type's [%.0f, %.0f]",
               m->source, nm, e->lo, e->hi, rlo, rhi, tlo, thi);
      return HT_EINVAL;
    }
    if (s != HT_RC_INJECT) {
      if (e->addr < cmd_lo) cmd_lo = e->addr;
      if (e->addr + ht_regmap_width_(e->type) - 1 > cmd_hi) cmd_hi = e->addr + ht_regmap_width_(e->type) - 1;
    }
  }
  const ht_reg_entry* inj = &m->e[HT_RC_INJECT];
  if (inj->present && inj->addr <= cmd_hi && inj->addr >= cmd_lo) {
    snprintf(err, n,
             "register map %s: inject (holding %d) lies inside the command block %d..%d that a "
             "controller writes in one request",
             m->source, inj->addr, cmd_lo, cmd_hi);
    return HT_EINVAL;
  }
  return HT_OK;
}

static void put_raw(const ht_regmap* m, const ht_reg_entry* e, double raw, uint16_t* regs) {
  switch (e->type) {
  case HT_REG_U16: regs[e->addr] = (uint16_t)raw; break;
  case HT_REG_S16: regs[e->addr] = (uint16_t)(int16_t)raw; break;
  default: {
    const uint32_t v = e->type == HT_REG_U32 ? (uint32_t)raw : (uint32_t)(int32_t)raw;
    const uint16_t hiw = (uint16_t)(v >> 16), low = (uint16_t)(v & 0xFFFFu);
    regs[e->addr] = m->low_word_first ? low : hiw;
    regs[e->addr + 1] = m->low_word_first ? hiw : low;
    break;
  }
  }
}

static double get_raw(const ht_regmap* m, const ht_reg_entry* e, const uint16_t* regs) {
  switch (e->type) {
  case HT_REG_U16: return regs[e->addr];
  case HT_REG_S16: return (int16_t)regs[e->addr];
  default: {
    const uint16_t a = regs[e->addr], b = regs[e->addr + 1];
    const uint32_t v = m->low_word_first ? ((uint32_t)b << 16 | a) : ((uint32_t)a << 16 | b);
    return e->type == HT_REG_U32 ? (double)v : (double)(int32_t)v;
  }
  }
}

int ht_regmap_encode(const ht_regmap* m, int sig, double v, uint16_t* regs) {
  if (sig < 0 || sig >= ht_regmap_count(m) || !m->e[sig].present) return 0;
  const ht_reg_entry* e = &m->e[sig];
  int clamped = 0;
  if (!ht_regmap_is_sensor_(m, sig)) {
    if (!(v >= e->lo)) { /* NaN too */
      v = e->lo;
      clamped = 1;
    } else if (v > e->hi) {
      v = e->hi;
      clamped = 1;
    }
  }
  double lo, hi;
  type_range(e->type, &lo, &hi);
  double raw = nearbyint((v - e->offset) / e->scale);
  if (!(raw >= lo)) {
    raw = lo;
    clamped = 1;
  } else if (raw > hi) {
    raw = hi;
    clamped = 1;
  }
  put_raw(m, e, raw, regs);
  return clamped;
}

void ht_regmap_encode_full_scale(const ht_regmap* m, int sig, uint16_t* regs) {
  if (sig < 0 || sig >= ht_regmap_count(m) || !m->e[sig].present) return;
  put_raw(m, &m->e[sig], full_scale_raw(m->e[sig].type), regs);
}

double ht_regmap_decode(const ht_regmap* m, int sig, const uint16_t* regs, int* ok) {
  if (sig < 0 || sig >= ht_regmap_count(m) || !m->e[sig].present) {
    if (ok) *ok = 1;
    return 0.0;
  }
  const ht_reg_entry* e = &m->e[sig];
  const double raw = get_raw(m, e, regs);
  const double v = e->offset + e->scale * raw;
  /* full scale means an open or saturated sensor for measured signals; the
   * counters (step, status, seq, bits) use their whole range */
  const int counter = sig == HT_RS_STEP || sig == HT_RS_STATUS || sig == HT_RS_T_S || !ht_regmap_is_sensor_(m, sig);
  if (ok) *ok = counter ? 1 : (raw != full_scale_raw(e->type) && v >= e->lo && v <= e->hi);
  return v;
}

/*------------------------------------------------------------- map files */

static int parse_num(const char* s, double* out) {
  char* end = NULL;
  const double v = strtod(s, &end);
  if (end == s || *end) return -1;
  *out = v;
  return 0;
}

int ht_regmap_load(ht_regmap* m, const char* path, char* err, size_t n) {
  ht_regmap_default(m);
  const int rc = ht_regmap_load_(m, path, NULL, NULL, err, n);
  return rc ? rc : ht_regmap_check(m, err, n);
}

int ht_regmap_load_(ht_regmap* m, const char* path, int (*is_channel)(const void* ctx, const char* name),
                    const void* ctx, char* err, size_t n) {
  char why[1024];
  FILE* f = ht_input_open(path, "a register map", HT_INPUT_MAX_YAML, why, sizeof why);
  if (!f) {
    snprintf(err, n, "register map %s", why);
    return HT_EFILE;
  }
  snprintf(m->source, sizeof m->source, "%s", path);
  char* line = NULL;
  size_t line_cap = 0;
  long lineno_l = 0;
  int lineno = 0, rc = HT_OK;
  ssize_t got;
  while ((got = ht_input_getline(f, path, &line, &line_cap, &lineno_l, err, n)) != 0) {
    if (got < 0) {
      rc = HT_EPARSE;
      break;
    }
    lineno = (int)lineno_l;
    char* hash = strchr(line, '#');
    if (hash) *hash = '\0';
    char* tok[9];
    int nt = 0;
    char* save = NULL;
    for (char* t = strtok_r(line, " \t\r\n", &save); t && nt < 9; t = strtok_r(NULL, " \t\r\n", &save))
      tok[nt++] = t;
    if (nt == 0) continue;
    if (strcmp(tok[0], "word_order") == 0) {
      if (nt == 2 && strcmp(tok[1], "high_first") == 0)
        m->low_word_first = 0;
      else if (nt == 2 && strcmp(tok[1], "low_first") == 0)
        m->low_word_first = 1;
      else {
        snprintf(err, n, "%s:%d: word_order: expected high_first or low_first", path, lineno);
        rc = HT_EPARSE;
        break;
      }
      continue;
    }
    int sig = -1;
    for (int s = 0; s < ht_regmap_count(m); ++s)
      if (strcmp(tok[0], ht_regmap_name(m, s)) == 0) sig = s;
    /* a channel of the model the map does not place yet: a new entry (its
     * table says which vector; ht_regmap_bind checks it is there) */
    if (sig < 0 && is_channel && is_channel(ctx, tok[0]) &&
        m->n_channels < HT_REG_MAX_CHANNELS && strlen(tok[0]) < sizeof m->channel[0].name) {
      sig = HT_REG_NSIGNALS + m->n_channels++;
      snprintf(m->channel[sig - HT_REG_NSIGNALS].name, sizeof m->channel[0].name, "%s", tok[0]);
      m->e[sig] = (ht_reg_entry){0, HT_REG_INPUT, 0, HT_REG_U16, 1, 0, 0, 0, -1};
    }
    if (sig < 0) {
      snprintf(err, n, "%s:%d: unknown signal '%s' (see docs/register-map.md)", path, lineno, tok[0]);
      rc = HT_EPARSE;
      break;
    }
    if (nt == 2 && strcmp(tok[1], "none") == 0) {
      m->e[sig].present = 0;
      continue;
    }
    if (nt != 8) {
      snprintf(err, n, "%s:%d: %s: expected 'SIGNAL TABLE ADDR TYPE SCALE OFFSET MIN MAX' or 'SIGNAL none'",
               path, lineno, tok[0]);
      rc = HT_EPARSE;
      break;
    }
    ht_reg_entry e = {1, HT_REG_INPUT, 0, HT_REG_U16, 1, 0, 0, 0, -1};
    double addr;
    if (strcmp(tok[1], "input") == 0)
      e.table = HT_REG_INPUT;
    else if (strcmp(tok[1], "holding") == 0)
      e.table = HT_REG_HOLDING;
    else {
      snprintf(err, n, "%s:%d: %s: table '%s': expected input or holding", path, lineno, tok[0], tok[1]);
      rc = HT_EPARSE;
      break;
    }
    static const char* const types[] = {"u16", "s16", "u32", "s32"};
    int type = -1;
    for (int t = 0; t < 4; ++t)
      if (strcasecmp(tok[3], types[t]) == 0) type = t;
    if (parse_num(tok[2], &addr) || addr != floor(addr) || type < 0 || parse_num(tok[4], &e.scale) ||
        parse_num(tok[5], &e.offset) || parse_num(tok[6], &e.lo) || parse_num(tok[7], &e.hi)) {
      snprintf(err, n, "%s:%d: %s: expected an integer address, type u16|s16|u32|s32 and numbers",
               path, lineno, tok[0]);
      rc = HT_EPARSE;
      break;
    }
    e.addr = (int)fmax(-1, fmin(addr, 1e6));
    e.type = (ht_reg_type)type;
    m->e[sig] = e;
  }
  fclose(f);
  free(line);
  return rc;
}

/*------------------------------------------------------------ vectors */

int ht_regmap_read_vector(const ht_regmap* m, const uint16_t* in, double* y, int ny, int* bad) {
  if (bad) *bad = -1;
  if (!m || !in || !y || ny != m->ny || ny <= 0) return HT_EINVAL;
  for (int i = 0; i < ny; ++i) y[i] = NAN;
  for (int sig = 0; sig < ht_regmap_count(m); ++sig) {
    const ht_reg_entry* e = &m->e[sig];
    if (!e->present || e->chan < 0 || e->chan >= ny || !ht_regmap_is_sensor_(m, sig)) continue;
    int ok = 1;
    const double v = ht_regmap_decode(m, sig, in, &ok);
    y[e->chan] = ok ? v : NAN;
    if (!ok && bad && *bad < 0) *bad = sig;
  }
  return HT_OK;
}

int ht_regmap_write_vector(const ht_regmap* m, const double* u, int nu, uint16_t* hold) {
  if (!m || !u || !hold || nu != m->nu || nu <= 0) return HT_EINVAL;
  for (int sig = HT_RS_NSENSORS; sig < ht_regmap_count(m); ++sig) {
    const ht_reg_entry* e = &m->e[sig];
    if (e->present && e->chan >= 0 && e->chan < nu && !ht_regmap_is_sensor_(m, sig)) ht_regmap_encode(m, sig, u[e->chan], hold);
  }
  if (m->e[HT_RC_POPPETS].present) {
    int bits = 0;
    for (int i = 0; i < 4; ++i)
      if (m->coil[i] >= 0 && m->coil[i] < nu && u[m->coil[i]] >= 0.5) bits |= 1 << i;
    ht_regmap_encode(m, HT_RC_POPPETS, bits, hold);
  }
  return HT_OK;
}

int ht_regmap_commands_vector(const ht_regmap* m, const uint16_t* hold, double* u, int nu) {
  if (!m || !u || !hold || nu != m->nu || nu <= 0) return HT_EINVAL;
  for (int sig = HT_RS_NSENSORS; sig < ht_regmap_count(m); ++sig) {
    const ht_reg_entry* e = &m->e[sig];
    if (e->present && e->chan >= 0 && e->chan < nu && !ht_regmap_is_sensor_(m, sig)) u[e->chan] = ht_regmap_decode(m, sig, hold, NULL);
  }
  if (m->e[HT_RC_POPPETS].present) {
    const int bits = (int)ht_regmap_decode(m, HT_RC_POPPETS, hold, NULL);
    for (int i = 0; i < 4; ++i)
      if (m->coil[i] >= 0 && m->coil[i] < nu) u[m->coil[i]] = (bits >> i) & 1;
  }
  return HT_OK;
}

double ht_regmap_channel_safe(const ht_regmap* m, int sig) {
  if (!m || sig < HT_REG_NSIGNALS || sig >= ht_regmap_count(m) || !m->e[sig].present || ht_regmap_is_sensor_(m, sig))
    return NAN;
  const ht_reg_entry* e = &m->e[sig];
  return m->channel[sig - HT_REG_NSIGNALS].kind == HT_ACTUATOR_HEATER ? fmax(e->lo, 0.0) : e->hi;
}
