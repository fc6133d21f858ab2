/* config.c -- the documented key table and the ht_config object.
 *
 * The table in config_keys.def is the single source of every parameter's name,
 * unit, default, range and thesis source: --set, scenario files, `hydrotherm
 * params` and the generated reference page all read it.
 */
#include "config.h"

#include <ctype.h>
#include <stdarg.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

static const ht_key_info k_keys[HT_NKEYS] = {
#define HT_KEY(id, name, unit, def, lo, hi, src, doc) {name, unit, def, lo, hi, src, doc},
    HT_CONFIG_KEYS(HT_KEY)
#undef HT_KEY
};

int ht_key_count(void) { return HT_NKEYS; }

const ht_key_info* ht_key_at(int i) { return (i >= 0 && i < HT_NKEYS) ? &k_keys[i] : NULL; }

static int key_index(const char* name) {
  for (int i = 0; i < HT_NKEYS; ++i)
    if (strcmp(k_keys[i].name, name) == 0) return i;
  return -1;
}

const ht_key_info* ht_key_find(const char* name) {
  const int i = name ? key_index(name) : -1;
  return i < 0 ? NULL : &k_keys[i];
}

/* Levenshtein distance, case-insensitive, for "did you mean". */
static int edit_distance(const char* a, const char* b) {
  const size_t la = strlen(a), lb = strlen(b);
  if (la > 63 || lb > 63) return 99;
  int prev[64], cur[64];
  for (size_t j = 0; j <= lb; ++j) prev[j] = (int)j;
  for (size_t i = 1; i <= la; ++i) {
    cur[0] = (int)i;
    for (size_t j = 1; j <= lb; ++j) {
      const int sub = tolower((unsigned char)a[i - 1]) != tolower((unsigned char)b[j - 1]);
      int best = prev[j - 1] + sub;
      if (prev[j] + 1 < best) best = prev[j] + 1;
      if (cur[j - 1] + 1 < best) best = cur[j - 1] + 1;
      cur[j] = best;
    }
    memcpy(prev, cur, sizeof(int) * (lb + 1));
  }
  return prev[lb];
}

int ht_key_suggest(const char* name, const char** out, int n) {
  int dist[HT_NKEYS], order[HT_NKEYS];
  /* a name is never closer than its length difference (less the substring
   * bonus below), so keys beyond the limit need no distance computed */
  const int far = (int)strlen(name) / 2 + 2 + 3;
  for (int i = 0; i < HT_NKEYS; ++i) {
    const int dl = (int)strlen(name) - (int)strlen(k_keys[i].name);
    dist[i] = (dl > far || -dl > far) ? 99 : edit_distance(name, k_keys[i].name);
    /* a shared prefix or substring counts as close */
    if (strstr(k_keys[i].name, name) || strstr(name, k_keys[i].name)) dist[i] -= 3;
    order[i] = i;
  }
  for (int i = 1; i < HT_NKEYS; ++i) /* insertion sort by distance */
    for (int j = i; j > 0 && dist[order[j]] < dist[order[j - 1]]; --j) {
      const int t = order[j];
      order[j] = order[j - 1];
      order[j - 1] = t;
    }
  /* only names about as close as the closest one: within the best distance
   * + 1, and within half the name's length + 2 at all */
  int m = 0;
  int limit = (int)strlen(name) / 2 + 2;
  if (HT_NKEYS > 0 && dist[order[0]] + 1 < limit) limit = dist[order[0]] + 1;
  for (int i = 0; i < HT_NKEYS && m < n; ++i)
    if (dist[order[i]] <= limit) out[m++] = k_keys[order[i]].name;
  return m;
}

ht_config* ht_config_create(void) {
  ht_config* c = calloc(1, sizeof *c);
  if (!c) return NULL;
  for (int i = 0; i < HT_NKEYS; ++i) c->v[i] = k_keys[i].def;
  snprintf(c->name, sizeof c->name, "%s", HT_BUILTIN_SCENARIO);
  snprintf(c->description, sizeof c->description, "%s",
           "the built-in Test 1 (Table 4.3 test 1: fixed 322 K, 12 kW, no disturbance)");
  return c;
}

ht_config* ht_config_clone(const ht_config* c) {
  ht_config* d = malloc(sizeof *d);
  if (d) memcpy(d, c, sizeof *d);
  return d;
}

void ht_config_free(ht_config** c) {
  if (!c) return;
  free(*c);
  *c = NULL;
}

static void unknown_key_err(const char* key, char* err, size_t errlen) {
  const char* s[3];
  const int n = ht_key_suggest(key, s, 3);
  if (n == 0)
    ht_format_error(err, errlen, "unknown key '%s' (see 'hydrotherm params')", key);
  else if (n == 1)
    ht_format_error(err, errlen, "unknown key '%s'; did you mean '%s'?", key, s[0]);
  else if (n == 2)
    ht_format_error(err, errlen, "unknown key '%s'; did you mean '%s' or '%s'?", key, s[0], s[1]);
  else
    ht_format_error(err, errlen, "unknown key '%s'; did you mean '%s', '%s' or '%s'?", key, s[0], s[1],
            s[2]);
}

/*------------------------------------------------------- enumerated keys */

typedef struct enum_info {
  int id;            /* key id                                  */
  const char* noun;  /* "valve type", for messages              */
  const char* names; /* "servo poppet", aliases after '|'       */
} enum_info;

static const enum_info k_enums[] = {
#define HT_ENUM(id, noun, names) {id, noun, names},
    HT_CONFIG_ENUMS(HT_ENUM)
#undef HT_ENUM
};

static const enum_info* enum_of(int id) {
  for (size_t i = 0; i < sizeof k_enums / sizeof k_enums[0]; ++i)
    if (k_enums[i].id == id) return &k_enums[i];
  return NULL;
}

int ht_key_enum_count(int id) {
  const enum_info* e = enum_of(id);
  if (!e) return 0;
  int n = 1;
  for (const char* p = e->names; *p; ++p) n += *p == ' ';
  return n;
}

/* Length of the name (or alias) at p: up to the next ' ', '|' or the end. */
static size_t word_len(const char* p) { return strcspn(p, " |"); }

int ht_key_enum_name(int id, int code, char* out, size_t n) {
  const enum_info* e = enum_of(id);
  if (!e || code < 0 || code >= ht_key_enum_count(id)) return HT_ENOTFOUND;
  const char* p = e->names;
  for (int k = 0; k < code; ++k) p = strchr(p, ' ') + 1;
  snprintf(out, n, "%.*s", (int)word_len(p), p);
  return HT_OK;
}

int ht_config_word(const ht_config* c, const char* key, char* out, size_t n) {
  const int id = key ? key_index(key) : -1;
  if (!c || id < 0 || !out || !n) return HT_ENOTFOUND;
  const double v = c->v[id];
  if (ht_key_enum_count(id) > 0 && v == floor(v) &&
      ht_key_enum_name(id, (int)v, out, n) == HT_OK)
    return HT_OK;
  snprintf(out, n, "%.17g", v);
  return HT_OK;
}

/* Code of a name or alias of an enumerated key (case-insensitive), or -1. */
static int enum_code(const enum_info* e, const char* text) {
  const size_t tl = strlen(text);
  int code = 0;
  for (const char* p = e->names; *p;) {
    const size_t l = word_len(p);
    if (l == tl && strncasecmp(p, text, l) == 0) return code;
    p += l;
    if (*p == ' ') ++code;
    if (*p) ++p;
  }
  return -1;
}

/* "servo or poppet (or 0 or 1)" / "pid, open_loop or external (or 0, 1 or 2)" */
static void enum_expected(int id, char* out, size_t n) {
  const int m = ht_key_enum_count(id);
  char names[256] = "", codes[64] = "", w[64];
  for (int k = 0; k < m; ++k) {
    const char* sep = k == 0 ? "" : k == m - 1 ? " or " : ", ";
    ht_key_enum_name(id, k, w, sizeof w);
    snprintf(names + strlen(names), sizeof names - strlen(names), "%s%s", sep, w);
    snprintf(codes + strlen(codes), sizeof codes - strlen(codes), "%s%d", sep, k);
  }
  snprintf(out, n, "%s (or %s)", names, codes);
}

int ht_key_enum_expected(int id, char* out, size_t n) {
  if (!enum_of(id)) return HT_ENOTFOUND;
  enum_expected(id, out, n);
  return HT_OK;
}

/* The one message for a bad value of an enumerated key. */
static int enum_err(int id, const char* text, char* err, size_t errlen) {
  char ex[320];
  enum_expected(id, ex, sizeof ex);
  ht_format_error(err, errlen, "%s: '%s' is not a %s: expected %s", k_keys[id].name, text,
                  enum_of(id)->noun, ex);
  return HT_EINVAL;
}

/* An enumerated key's value is an integer code in its range. */
static int enum_value_ok(int id, double v) {
  return isfinite(v) && v == floor(v) && v >= 0.0 && v < (double)ht_key_enum_count(id);
}

int ht_config_set(ht_config* c, const char* key, double value, char* err, size_t errlen) {
  const int i = key_index(key);
  if (i < 0) {
    unknown_key_err(key, err, errlen);
    return HT_ENOTFOUND;
  }
  const ht_key_info* k = &k_keys[i];
  if (!isfinite(value) || value < k->min || value > k->max) {
    ht_format_error(err, errlen, "%s = %g is out of range: expected %g <= %s <= %g [%s]", key, value,
            k->min, key, k->max, k->unit);
    return HT_EINVAL;
  }
  if (enum_of(i) && !enum_value_ok(i, value)) {
    char text[64];
    snprintf(text, sizeof text, "%.15g", value);
    return enum_err(i, text, err, errlen);
  }
  /* disturbance windows ride on the base value: move their steps with it */
  const int in = i == K_Q_IN ? HT_IN_Q_IN : i == K_V_RAM ? HT_IN_V_RAM : -1;
  if (in >= 0) {
    ht_schedule* s = &c->sched[in];
    for (int j = 0; j < s->n; ++j)
      if (s->on_base[j]) s->step[j].value += value - c->v[i];
  }
  c->v[i] = value;
  c->set_by_user[i] = 1;
  return HT_OK;
}

int ht_config_get(const ht_config* c, const char* key, double* value) {
  const int i = key_index(key);
  if (i < 0) return HT_ENOTFOUND;
  *value = c->v[i];
  return HT_OK;
}

int ht_config_parse_value(const char* key, const char* text, double* out, char* err,
                          size_t errlen) {
  const int id = key_index(key);
  const enum_info* e = id >= 0 ? enum_of(id) : NULL;
  if (e) {
    const int code = enum_code(e, text);
    if (code >= 0) {
      *out = code;
      return HT_OK;
    }
  }
  char* end = NULL;
  errno = 0;
  const double v = strtod(text, &end);
  while (end && isspace((unsigned char)*end)) ++end;
  const int bad = end == text || !end || *end != '\0' || errno == ERANGE;
  if (e && (bad || !enum_value_ok(id, v))) return enum_err(id, text, err, errlen);
  if (bad) {
    ht_format_error(err, errlen, "%s: '%s' is not a number", key, text);
    return HT_EINVAL;
  }
  *out = v;
  return HT_OK;
}

int ht_config_set_arg(ht_config* c, const char* arg, char* err, size_t errlen) {
  const char* eq = strchr(arg, '=');
  if (!eq || eq == arg) {
    ht_format_error(err, errlen, "--set '%s': expected key=value", arg);
    return HT_EINVAL;
  }
  char key[128];
  const size_t n = (size_t)(eq - arg);
  if (n >= sizeof key) {
    ht_format_error(err, errlen, "--set '%s': key too long", arg);
    return HT_EINVAL;
  }
  memcpy(key, arg, n);
  key[n] = '\0';
  if (key_index(key) < 0) {
    unknown_key_err(key, err, errlen);
    return HT_ENOTFOUND;
  }
  double v;
  int rc = ht_config_parse_value(key, eq + 1, &v, err, errlen);
  if (rc) return rc;
  return ht_config_set(c, key, v, err, errlen);
}

const char* ht_config_name(const ht_config* c) { return c->name; }
const char* ht_config_description(const ht_config* c) { return c->description; }

int ht_config_disturbances(const ht_config* c, ht_disturbance* out, int n) {
  static const struct {
    int input, key;
  } k_dist[] = {{HT_IN_Q_IN, K_Q_IN}, {HT_IN_V_RAM, K_V_RAM}, {HT_IN_T_AMB, K_T_AMB}};
  const double end = c->v[K_DURATION];
  int count = 0;
  for (size_t d = 0; d < sizeof k_dist / sizeof k_dist[0]; ++d) {
    const ht_schedule* s = &c->sched[k_dist[d].input];
    const double base = c->v[k_dist[d].key];
    /* the value holds from one step to the next; a window is a stretch
     * (one or more steps at one value) off the base value */
    for (int k = 0; k < s->n; ++k) {
      const double v = s->step[k].value, t0 = s->step[k].t_s;
      if (v == base || t0 >= end) continue;
      int j = k + 1;
      while (j < s->n && s->step[j].value == v) ++j;
      const double t1 = j < s->n && s->step[j].t_s < end ? s->step[j].t_s : end;
      if (out && count < n)
        out[count] = (ht_disturbance){.input = ht_input_name(k_dist[d].input),
                                      .t_on_s = t0, .t_off_s = t1, .value = v, .base = base};
      ++count;
      k = j - 1;
    }
  }
  return count;
}

int ht_config_schedule(const ht_config* c, const char* input, ht_step* out, int n) {
  const int i = ht_input_index(input);
  if (i < 0) return HT_ENOTFOUND;
  const ht_schedule* s = &c->sched[i];
  for (int k = 0; k < s->n && k < n; ++k) out[k] = s->step[k];
  return s->n;
}

int ht_config_add_step_on_base(ht_config* c, const char* input, double t_s, double value,
                               int on_base) {
  const int i = ht_input_index(input);
  if (i < 0) return HT_ENOTFOUND;
  ht_schedule* s = &c->sched[i];
  if (s->n >= HT_MAX_STEPS || !isfinite(t_s) || !isfinite(value) || t_s < 0.0) return HT_EINVAL;
  /* keep the schedule sorted by time; a step at the same time replaces */
  int k = s->n;
  while (k > 0 && s->step[k - 1].t_s > t_s) --k;
  if (k > 0 && s->step[k - 1].t_s == t_s) {
    s->step[k - 1].value = value;
    s->on_base[k - 1] = (unsigned char)(on_base != 0);
    return HT_OK;
  }
  memmove(&s->step[k + 1], &s->step[k], sizeof(ht_step) * (size_t)(s->n - k));
  memmove(&s->on_base[k + 1], &s->on_base[k], (size_t)(s->n - k));
  s->step[k].t_s = t_s;
  s->step[k].value = value;
  s->on_base[k] = (unsigned char)(on_base != 0);
  s->n++;
  return HT_OK;
}

int ht_config_add_step(ht_config* c, const char* input, double t_s, double value) {
  return ht_config_add_step_on_base(c, input, t_s, value, 0);
}

