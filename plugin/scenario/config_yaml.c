/* config_yaml.c -- loads a YAML scenario file over an ht_config.
 *
 * The file is one YAML mapping (libyaml's document API).  Its keys are:
 *   - any key of the table (config_keys.def) with a scalar value, at top level
 *     or inside a `params:` mapping; an enumerated key (HT_CONFIG_ENUMS) takes
 *     a name or an integer code (valve: poppet, control: open_loop);
 *   - `name:` and `description:` strings;
 *   - `heat_disturbance:` windows {t_on_s, t_off_s, dQ_W}: the heater power is
 *     Q_in_W plus the dQ_W of every active window (schedule "Q_in_W");
 *   - `ram_air:` windows {t_on_s, t_off_s, v_kph | v_ms}: the ram-air speed is
 *     the window's speed while it is active, v_ram_ms otherwise ("v_ram_ms");
 *   - `commands:` steps {t_s, u_fan_V, u_pump_V} of the open-loop commands;
 *   - `ambient:` steps {t_s, T_K} of the ambient temperature ("T_amb_K");
 *   - `params_file: FILE` (top level): a parameter overlay (a YAML file of
 *     `params: {key: value}`, as ht_config_load_params loads), its path
 *     relative to this file's directory, loaded where the key appears: the
 *     keys before it are overridden by it, the keys after it and the
 *     `params:` mapping override it.  An overlay may include another; a file
 *     that includes itself (directly or through others) is refused, as is a
 *     chain deeper than HT_YAML_MAX_INCLUDES or a file that is not regular.
 * A window is active for t_on_s <= t < t_off_s; it becomes two steps.
 * A file larger than HT_YAML_MAX_BYTES, nested deeper than HT_YAML_MAX_DEPTH or
 * with more than HT_YAML_MAX_ANCHORS anchors or aliases is refused before it is
 * loaded (the depth and the anchors as soon as the parser reaches them).
 *
 * Invariants: every error is one line "FILE:LINE: key 'KEY': what, expected
 * what" in err, and the caller's configuration is unchanged on error (the file
 * is loaded into a clone that is copied back only on success).  A key may be
 * given once; a list given in the file replaces the schedule it defines.
 */
#include "config.h"
#include "ht_yaml.h"
#include "hydrotherm/hydrotherm_config_yaml.h"
#include "hydrotherm/hydrotherm_files.h"

#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <yaml.h>

#define HT_KPH_MS (1.0 / 3.6) /* m/s per km/h */

#define HT_YAML_MAX_INCLUDES 16

/* The files being loaded, innermost first (include loops). */
typedef struct yaml_chain {
  const char* path;
  dev_t dev;
  ino_t ino;
  int have_id; /* dev and ino are known (a file, not a buffer)    */
  int depth;
  const struct yaml_chain* up;
} yaml_chain;

typedef struct loader {
  const char* path;     /* file name used in messages                  */
  const yaml_chain* chain; /* this file and the ones including it      */
  int keep_name;        /* an overlay: the configuration keeps its name */
  yaml_document_t* doc; /* the parsed document                         */
  ht_config* c;         /* the clone being filled                      */
  char* err;            /* message buffer (may be NULL)                */
  size_t errlen;
  int seen_line[HT_NKEYS]; /* line where a key was given (0: not yet)     */
} loader;

/* Reports "FILE:LINE: key 'KEY': message" and returns HT_EPARSE. */
static int fail(loader* L, const yaml_node_t* at, const char* key, const char* fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int fail(loader* L, const yaml_node_t* at, const char* key, const char* fmt, ...) {
  if (!L->err || !L->errlen) return HT_EPARSE;
  int n;
  const unsigned long line = at ? (unsigned long)at->start_mark.line + 1 : 1;
  if (key)
    n = snprintf(L->err, L->errlen, "%s:%lu: key '%s': ", L->path, line, key);
  else
    n = snprintf(L->err, L->errlen, "%s:%lu: ", L->path, line);
  if (n >= 0 && (size_t)n < L->errlen) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(L->err + n, L->errlen - (size_t)n, fmt, ap);
    va_end(ap);
  }
  /* one line: YAML scalars may carry newlines into the message */
  for (char* p = L->err; *p; ++p)
    if (*p == '\n' || *p == '\r') *p = ' ';
  return HT_EPARSE;
}

static const char* scalar_text(const yaml_node_t* n) {
  return (n && n->type == YAML_SCALAR_NODE) ? (const char*)n->data.scalar.value : NULL;
}

static const char* node_kind(const yaml_node_t* n) {
  if (!n) return "nothing";
  switch (n->type) {
  case YAML_MAPPING_NODE: return "a mapping";
  case YAML_SEQUENCE_NODE: return "a list";
  default: return "a scalar";
  }
}

/* Parses a plain number; 0 on success. */
static int parse_number(const char* text, double* out) {
  if (!text || !*text) return -1;
  char* end = NULL;
  errno = 0;
  const double v = strtod(text, &end);
  while (end && (*end == ' ' || *end == '\t')) ++end;
  if (end == text || !end || *end != '\0' || errno == ERANGE || !isfinite(v)) return -1;
  *out = v;
  return 0;
}

/* A key of the table with its scalar value, checked against the key's range. */
static int set_key(loader* L, const yaml_node_t* knode, const yaml_node_t* vnode, int id) {
  const ht_key_info* k = ht_key_at(id);
  if (L->seen_line[id])
    return fail(L, knode, k->name, "given twice (first at line %d): expected one value",
                L->seen_line[id]);
  L->seen_line[id] = (int)knode->start_mark.line + 1;
  const char* text = scalar_text(vnode);
  const int is_enum = ht_key_enum_count(id) > 0;
  double v;
  char msg[512];
  if (!text || !*text) {
    if (is_enum) {
      ht_key_enum_expected(id, msg, sizeof msg);
      return fail(L, vnode, k->name, "got %s, expected %s", text ? "no value" : node_kind(vnode),
                  msg);
    }
    return fail(L, vnode, k->name, "got %s, expected a number in [%g, %g] %s",
                text ? "no value" : node_kind(vnode), k->min, k->max, k->unit);
  }
  if (ht_config_parse_value(k->name, text, &v, msg, sizeof msg) != HT_OK) {
    if (is_enum) {
      /* config.c says "KEY: 'TEXT' is not ...": drop the key prefix */
      const size_t kl = strlen(k->name);
      const char* m = (strncmp(msg, k->name, kl) == 0 && msg[kl] == ':') ? msg + kl + 2 : msg;
      return fail(L, vnode, k->name, "%s", m);
    }
    return fail(L, vnode, k->name, "'%s' is not a number: expected a number in [%g, %g] %s", text,
                k->min, k->max, k->unit);
  }
  if (!isfinite(v) || v < k->min || v > k->max)
    return fail(L, vnode, k->name, "%g is out of range: expected %g <= %s <= %g [%s]", v, k->min,
                k->name, k->max, k->unit);
  if (ht_config_set(L->c, k->name, v, msg, sizeof msg) != HT_OK)
    return fail(L, vnode, k->name, "%s", msg);
  return HT_OK;
}

/* Looks up the id of a table key by name, or -1. */
static int key_id(const char* name) {
  const ht_key_info* k = ht_key_find(name);
  if (!k) return -1;
  for (int i = 0; i < ht_key_count(); ++i)
    if (ht_key_at(i) == k) return i;
  return -1;
}

static int unknown_key(loader* L, const yaml_node_t* knode, const char* key, const char* extra) {
  const char* s[3];
  const int n = ht_key_suggest(key, s, 3);
  if (n == 0)
    return fail(L, knode, key, "unknown key: expected %sa parameter of 'hydrotherm params'",
                extra ? extra : "");
  if (n == 1) return fail(L, knode, key, "unknown key: did you mean '%s'?", s[0]);
  if (n == 2) return fail(L, knode, key, "unknown key: did you mean '%s' or '%s'?", s[0], s[1]);
  return fail(L, knode, key, "unknown key: did you mean '%s', '%s' or '%s'?", s[0], s[1], s[2]);
}

/*---------------------------------------------------------------- list items */

/* The fields of one list item ({t_on_s: ..., ...}), by name. */
typedef struct field {
  const char* name; /* field name                          */
  int required;     /* must be given                       */
  double lo, hi;    /* accepted range                      */
  const char* unit;
  int given; /* filled by read_item                 */
  double v;
} field;

static int read_item(loader* L, const char* list, const yaml_node_t* item, field* f, int nf,
                     const char* expect) {
  if (item->type != YAML_MAPPING_NODE)
    return fail(L, item, list, "an item is %s: expected a mapping like %s", node_kind(item),
                expect);
  for (yaml_node_pair_t* p = item->data.mapping.pairs.start; p < item->data.mapping.pairs.top;
       ++p) {
    const yaml_node_t* kn = yaml_document_get_node(L->doc, p->key);
    const yaml_node_t* vn = yaml_document_get_node(L->doc, p->value);
    const char* name = scalar_text(kn);
    int j = 0;
    while (name && j < nf && strcmp(f[j].name, name) != 0) ++j;
    if (!name || j == nf)
      return fail(L, kn, list, "unknown field '%s' in an item: expected %s",
                  name ? name : node_kind(kn), expect);
    if (f[j].given)
      return fail(L, kn, list, "field '%s' given twice in an item: expected %s", name, expect);
    double v;
    const char* text = scalar_text(vn);
    if (parse_number(text, &v) != 0)
      return fail(L, vn, list, "%s: '%s' is not a number: expected a number in [%g, %g] %s", name,
                  text ? text : node_kind(vn), f[j].lo, f[j].hi, f[j].unit);
    if (v < f[j].lo || v > f[j].hi)
      return fail(L, vn, list, "%s = %g is out of range: expected %g <= %s <= %g [%s]", name, v,
                  f[j].lo, name, f[j].hi, f[j].unit);
    f[j].given = 1;
    f[j].v = v;
  }
  for (int j = 0; j < nf; ++j)
    if (f[j].required && !f[j].given)
      return fail(L, item, list, "an item lacks '%s': expected %s", f[j].name, expect);
  return HT_OK;
}

static int add_step_on(loader* L, const yaml_node_t* at, const char* list, const char* input,
                       double t_s, double v, int on_base) {
  if (ht_config_add_step_on_base(L->c, input, t_s, v, on_base) != HT_OK)
    return fail(L, at, list, "too many steps of '%s': expected at most %d", input, HT_MAX_STEPS);
  return HT_OK;
}

static int add_step(loader* L, const yaml_node_t* at, const char* list, const char* input,
                    double t_s, double v) {
  if (ht_config_add_step(L->c, input, t_s, v) != HT_OK)
    return fail(L, at, list, "too many steps of '%s': expected at most %d", input, HT_MAX_STEPS);
  return HT_OK;
}

static int check_list(loader* L, const yaml_node_t* kn, const yaml_node_t* vn, const char* list,
                      const char* expect) {
  if (vn->type != YAML_SEQUENCE_NODE)
    return fail(L, vn, list, "got %s: expected a list of %s", node_kind(vn), expect);
  return HT_OK;
}

/* A window read from the file. */
typedef struct window {
  double t_on_s, t_off_s, value;
  const yaml_node_t* at;
} window;

#define HT_MAX_WINDOWS (HT_MAX_STEPS / 2)

/* Reads heat_disturbance or ram_air windows into w[], returns count or <0. */
static int read_windows(loader* L, const yaml_node_t* kn, const yaml_node_t* vn, const char* list,
                        window* w, int* nw) {
  const int heat = strcmp(list, "heat_disturbance") == 0;
  const char* expect = heat ? "{t_on_s: S, t_off_s: S, dQ_W: W}"
                            : "{t_on_s: S, t_off_s: S, v_kph: KPH} (or v_ms: M/S)";
  int rc = check_list(L, kn, vn, list, expect);
  if (rc) return rc;
  const ht_key_info* kq = ht_key_find("Q_in_W");
  const ht_key_info* kv = ht_key_find("v_ram_ms");
  *nw = 0;
  for (yaml_node_item_t* it = vn->data.sequence.items.start; it < vn->data.sequence.items.top;
       ++it) {
    const yaml_node_t* item = yaml_document_get_node(L->doc, *it);
    field f[4] = {{"t_on_s", 1, 0.0, 1e7, "s", 0, 0}, {"t_off_s", 1, 0.0, 1e7, "s", 0, 0}};
    int nf = 3;
    if (heat) {
      f[2] = (field){"dQ_W", 1, -kq->max, kq->max, "W", 0, 0};
    } else {
      f[2] = (field){"v_kph", 0, kv->min / HT_KPH_MS, kv->max / HT_KPH_MS, "km/h", 0, 0};
      f[3] = (field){"v_ms", 0, kv->min, kv->max, "m/s", 0, 0};
      nf = 4;
    }
    rc = read_item(L, list, item, f, nf, expect);
    if (rc) return rc;
    if (f[1].v <= f[0].v)
      return fail(L, item, list, "window t_on_s = %g, t_off_s = %g: expected t_off_s > t_on_s",
                  f[0].v, f[1].v);
    double value = f[2].v;
    if (!heat) {
      if (f[2].given == f[3].given)
        return fail(L, item, list, "a window gives %s: expected exactly one of v_kph or v_ms",
                    f[2].given ? "both v_kph and v_ms" : "neither v_kph nor v_ms");
      value = f[2].given ? f[2].v * HT_KPH_MS : f[3].v;
    }
    if (*nw >= HT_MAX_WINDOWS)
      return fail(L, item, list, "too many windows: expected at most %d", HT_MAX_WINDOWS);
    w[(*nw)++] = (window){f[0].v, f[1].v, value, item};
  }
  return HT_OK;
}

/* Turns windows into steps of `input`: base plus the active windows' values
 * (additive), or the active window's value (exclusive; overlaps refused). */
static int windows_to_steps(loader* L, const char* list, const char* input, const window* w, int nw,
                            double base, int additive, const ht_key_info* range) {
  if (nw == 0) return HT_OK;
  for (int i = 0; i < nw; ++i)
    for (int j = 0; j < i && !additive; ++j)
      if (w[i].t_on_s < w[j].t_off_s && w[j].t_on_s < w[i].t_off_s)
        return fail(L, w[i].at, list,
                    "window [%g, %g) s overlaps the one at line %lu: expected disjoint windows",
                    w[i].t_on_s, w[i].t_off_s, (unsigned long)w[j].at->start_mark.line + 1);
  double t[2 * HT_MAX_WINDOWS];
  const yaml_node_t* at[2 * HT_MAX_WINDOWS];
  int nt = 0;
  for (int i = 0; i < nw; ++i) {
    t[nt] = w[i].t_on_s;
    at[nt++] = w[i].at;
    t[nt] = w[i].t_off_s;
    at[nt++] = w[i].at;
  }
  for (int k = 0; k < nt; ++k) {
    double v = base;
    int on_base = 1; /* additive windows ride on the base; an exclusive one replaces it */
    for (int i = 0; i < nw; ++i)
      if (w[i].t_on_s <= t[k] && t[k] < w[i].t_off_s) {
        v = additive ? v + w[i].value : w[i].value;
        if (!additive) on_base = 0;
      }
    if (v < range->min || v > range->max)
      return fail(L, at[k], list,
                  "%s = %g at t = %g s is out of range: expected %g <= %s <= %g [%s]", input, v,
                  t[k], range->min, input, range->max, range->unit);
    const int rc = add_step_on(L, at[k], list, input, t[k], v, on_base);
    if (rc) return rc;
  }
  return HT_OK;
}

static int read_commands(loader* L, const yaml_node_t* kn, const yaml_node_t* vn) {
  const char* expect = "{t_s: S, u_fan_V: V, u_pump_V: V}";
  int rc = check_list(L, kn, vn, "commands", expect);
  if (rc) return rc;
  const ht_key_info* ku = ht_key_find("u_max_V");
  for (yaml_node_item_t* it = vn->data.sequence.items.start; it < vn->data.sequence.items.top;
       ++it) {
    const yaml_node_t* item = yaml_document_get_node(L->doc, *it);
    field f[3] = {{"t_s", 1, 0.0, 1e7, "s", 0, 0},
                  {"u_fan_V", 0, ku->min, ku->max, "V", 0, 0},
                  {"u_pump_V", 0, ku->min, ku->max, "V", 0, 0}};
    rc = read_item(L, "commands", item, f, 3, expect);
    if (rc) return rc;
    if (!f[1].given && !f[2].given)
      return fail(L, item, "commands", "a step gives no command: expected u_fan_V or u_pump_V");
    if (f[1].given && (rc = add_step(L, item, "commands", "u_fan_V", f[0].v, f[1].v))) return rc;
    if (f[2].given && (rc = add_step(L, item, "commands", "u_pump_V", f[0].v, f[2].v))) return rc;
  }
  return HT_OK;
}

static int read_ambient(loader* L, const yaml_node_t* kn, const yaml_node_t* vn) {
  const char* expect = "{t_s: S, T_K: K}";
  int rc = check_list(L, kn, vn, "ambient", expect);
  if (rc) return rc;
  const ht_key_info* ka = ht_key_find("T_amb_K");
  for (yaml_node_item_t* it = vn->data.sequence.items.start; it < vn->data.sequence.items.top;
       ++it) {
    const yaml_node_t* item = yaml_document_get_node(L->doc, *it);
    field f[2] = {{"t_s", 1, 0.0, 1e7, "s", 0, 0}, {"T_K", 1, ka->min, ka->max, "K", 0, 0}};
    rc = read_item(L, "ambient", item, f, 2, expect);
    if (rc) return rc;
    if ((rc = add_step(L, item, "ambient", "T_amb_K", f[0].v, f[1].v))) return rc;
  }
  return HT_OK;
}

/*----------------------------------------------------------------- the file */

static const char* const k_special[] = {"name",    "description", "params", "heat_disturbance",
                                        "ram_air", "commands",    "ambient", "params_file"};
enum { S_NAME, S_DESCRIPTION, S_PARAMS, S_HEAT, S_RAM, S_COMMANDS, S_AMBIENT, S_PARAMS_FILE, S_N };

static int load_path(ht_config* c, const char* path, int keep_name, const yaml_chain* up,
                     char* err, size_t errlen);

/* params_file: the overlay, loaded now over the configuration being filled. */
static int include_params(loader* L, const yaml_node_t* kn, const yaml_node_t* vn) {
  const char* text = scalar_text(vn);
  if (!text || !*text)
    return fail(L, vn, "params_file", "got %s: expected a file name", text ? "nothing" : node_kind(vn));
  char path[4096];
  const char* slash = strrchr(L->path, '/');
  int n;
  if (text[0] == '/' || !slash)
    n = snprintf(path, sizeof path, "%s", text);
  else
    n = snprintf(path, sizeof path, "%.*s/%s", (int)(slash - L->path), L->path, text);
  if (n < 0 || (size_t)n >= sizeof path)
    return fail(L, vn, "params_file", "path too long: expected at most %zu characters", sizeof path - 1);
  (void)kn;
  char sub[1024] = "";
  const int rc = load_path(L->c, path, 1, L->chain, sub, sizeof sub);
  if (rc != HT_OK) return fail(L, vn, "params_file", "%s", sub);
  return HT_OK;
}

static int read_string(loader* L, const yaml_node_t* kn, const yaml_node_t* vn, const char* key,
                       char* out, size_t outlen) {
  const char* text = scalar_text(vn);
  if (!text) return fail(L, vn, key, "got %s: expected a string", node_kind(vn));
  if (strlen(text) >= outlen)
    return fail(L, vn, key, "too long: expected at most %zu characters", outlen - 1);
  if (out) snprintf(out, outlen, "%s", text);
  return HT_OK;
}

/* Reads the mapping `map` of table keys (the root, or params:). */
static int read_keys(loader* L, const yaml_node_t* map, int top, const yaml_node_t** special) {
  for (yaml_node_pair_t* p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top; ++p) {
    const yaml_node_t* kn = yaml_document_get_node(L->doc, p->key);
    const yaml_node_t* vn = yaml_document_get_node(L->doc, p->value);
    const char* key = scalar_text(kn);
    if (!key) return fail(L, kn, "?", "a key is %s: expected a name", node_kind(kn));
    int s = S_N;
    if (top)
      for (s = 0; s < S_N && strcmp(k_special[s], key) != 0; ++s) {
      }
    if (s == S_PARAMS_FILE) {
      if (special[2 * s])
        return fail(L, kn, key, "given twice (first at line %lu): expected one value",
                    (unsigned long)special[2 * s]->start_mark.line + 1);
      special[2 * s] = kn;
      special[2 * s + 1] = vn;
      const int rc = include_params(L, kn, vn); /* where it appears */
      if (rc) return rc;
      continue;
    }
    if (s < S_N) {
      if (special[2 * s])
        return fail(L, kn, key, "given twice (first at line %lu): expected one value",
                    (unsigned long)special[2 * s]->start_mark.line + 1);
      special[2 * s] = kn;
      special[2 * s + 1] = vn;
      continue;
    }
    const int id = key_id(key);
    if (id < 0)
      return unknown_key(L, kn, key,
                         top ? "name, description, params, params_file, heat_disturbance, "
                               "ram_air, commands, ambient or "
                             : NULL);
    const int rc = set_key(L, kn, vn, id);
    if (rc) return rc;
  }
  return HT_OK;
}

/* Stem of a path: "dir/test01.yaml" -> "test01". */
static void path_stem(const char* path, char* out, size_t outlen) {
  const char* b = strrchr(path, '/');
  b = b ? b + 1 : path;
  const char* dot = strrchr(b, '.');
  size_t n = dot && dot != b ? (size_t)(dot - b) : strlen(b);
  if (n >= outlen) n = outlen - 1;
  memcpy(out, b, n);
  out[n] = '\0';
  /* the name reaches log headers and file names */
  ht_name_sanitize(out);
  if (out[0] == '\0') snprintf(out, outlen, "scenario");
}

static int load_document(loader* L, const yaml_node_t* root) {
  if (!root || (root->type == YAML_SCALAR_NODE && root->data.scalar.length == 0))
    return fail(L, root, NULL,
                "empty scenario: expected a mapping of keys (see 'hydrotherm params')");
  if (root->type != YAML_MAPPING_NODE)
    return fail(L, root, NULL, "the file is %s: expected a mapping of keys like 'duration_s: 2000'",
                node_kind(root));
  const yaml_node_t* special[2 * S_N] = {0};
  int rc = read_keys(L, root, 1, special);
  if (rc) return rc;

  const yaml_node_t* pv = special[2 * S_PARAMS + 1];
  if (pv) {
    if (pv->type != YAML_MAPPING_NODE)
      return fail(L, pv, "params", "got %s: expected a mapping of parameter: value", node_kind(pv));
    if ((rc = read_keys(L, pv, 0, special))) return rc;
  }
  if (special[2 * S_NAME] && (rc = read_string(L, special[2 * S_NAME], special[2 * S_NAME + 1],
                                               "name", L->c->name, sizeof L->c->name)))
    return rc;
  if (special[2 * S_NAME]) {
    char why[256];
    if (ht_name_check("the scenario's name", L->c->name, why, sizeof why) != HT_OK)
      return fail(L, special[2 * S_NAME + 1], "name", "%s", why);
  }
  if (!special[2 * S_NAME] && !L->keep_name) path_stem(L->path, L->c->name, sizeof L->c->name);
  char desc[1024];
  if (special[2 * S_DESCRIPTION] &&
      (rc = read_string(L, special[2 * S_DESCRIPTION], special[2 * S_DESCRIPTION + 1],
                        "description", desc, sizeof desc)))
    return rc;
  /* a scenario's description (a figure's title); an overlay's stays its own */
  if (special[2 * S_DESCRIPTION] && !L->keep_name)
    ht_printable(L->c->description, sizeof L->c->description, desc);
  else if (!L->keep_name)
    L->c->description[0] = '\0';

  /* Lists replace the schedules they define; windows use the final base values. */
  window w[HT_MAX_WINDOWS];
  int nw = 0;
  if (special[2 * S_HEAT]) {
    L->c->sched[HT_IN_Q_IN].n = 0;
    if ((rc = read_windows(L, special[2 * S_HEAT], special[2 * S_HEAT + 1], "heat_disturbance", w,
                           &nw)) ||
        (rc = windows_to_steps(L, "heat_disturbance", "Q_in_W", w, nw, L->c->v[K_Q_IN], 1,
                               ht_key_find("Q_in_W"))))
      return rc;
  }
  if (special[2 * S_RAM]) {
    L->c->sched[HT_IN_V_RAM].n = 0;
    if ((rc = read_windows(L, special[2 * S_RAM], special[2 * S_RAM + 1], "ram_air", w, &nw)) ||
        (rc = windows_to_steps(L, "ram_air", "v_ram_ms", w, nw, L->c->v[K_V_RAM], 0,
                               ht_key_find("v_ram_ms"))))
      return rc;
  }
  if (special[2 * S_COMMANDS]) {
    L->c->sched[HT_IN_U_FAN].n = 0;
    L->c->sched[HT_IN_U_PUMP].n = 0;
    if ((rc = read_commands(L, special[2 * S_COMMANDS], special[2 * S_COMMANDS + 1]))) return rc;
  }
  if (special[2 * S_AMBIENT]) {
    L->c->sched[HT_IN_T_AMB].n = 0;
    if ((rc = read_ambient(L, special[2 * S_AMBIENT], special[2 * S_AMBIENT + 1]))) return rc;
  }
  return HT_OK;
}

/* Reports a libyaml parser error as "FILE:LINE:COL: YAML syntax error: ...". */
static int syntax_error(loader* L, const yaml_parser_t* p) {
  const yaml_mark_t m = p->problem_mark;
  if (L->err && L->errlen)
    snprintf(L->err, L->errlen, "%s:%lu:%lu: YAML syntax error: %s%s%s", L->path,
             (unsigned long)m.line + 1, (unsigned long)m.column + 1,
             p->problem ? p->problem : "unreadable", p->context ? " " : "",
             p->context ? p->context : "");
  return HT_EPARSE;
}

/* The first "FILE:LINE: ... limit" message of check_structure. */
static int limit_error(loader* L, const yaml_event_t* ev, const char* what, int limit) {
  if (L->err && L->errlen)
    snprintf(L->err, L->errlen, "%s:%lu: %s: expected at most %d", L->path,
             (unsigned long)ev->start_mark.line + 1, what, limit);
  return HT_EPARSE;
}

/* A first pass over the events, before anything is loaded: refuses lists and
 * mappings nested deeper than HT_YAML_MAX_DEPTH as soon as the parser opens
 * one (libyaml's time grows with the square of the depth, and a scenario
 * needs 3 levels), and more than HT_YAML_MAX_ANCHORS anchors or aliases
 * (libyaml resolves each alias by a search through all anchors: 50 000 of
 * each in a 1 MB file took 12 s of CPU). */
static int check_structure(loader* L, const char* data, size_t len) {
  yaml_parser_t p;
  if (!yaml_parser_initialize(&p)) return fail(L, NULL, NULL, "cannot initialize the YAML parser");
  yaml_parser_set_input_string(&p, (const unsigned char*)data, len);
  int rc = HT_OK, depth = 0, anchors = 0, aliases = 0, done = 0;
  while (!done && rc == HT_OK) {
    yaml_event_t ev;
    if (!yaml_parser_parse(&p, &ev)) {
      rc = syntax_error(L, &p);
      break;
    }
    const yaml_char_t* anchor = NULL;
    switch (ev.type) {
    case YAML_MAPPING_START_EVENT:
      anchor = ev.data.mapping_start.anchor;
      if (++depth > HT_YAML_MAX_DEPTH)
        rc = limit_error(L, &ev, "lists and mappings nested too deep", HT_YAML_MAX_DEPTH);
      break;
    case YAML_SEQUENCE_START_EVENT:
      anchor = ev.data.sequence_start.anchor;
      if (++depth > HT_YAML_MAX_DEPTH)
        rc = limit_error(L, &ev, "lists and mappings nested too deep", HT_YAML_MAX_DEPTH);
      break;
    case YAML_MAPPING_END_EVENT:
    case YAML_SEQUENCE_END_EVENT: --depth; break;
    case YAML_SCALAR_EVENT: anchor = ev.data.scalar.anchor; break;
    case YAML_ALIAS_EVENT:
      if (++aliases > HT_YAML_MAX_ANCHORS)
        rc = limit_error(L, &ev, "too many aliases (*name)", HT_YAML_MAX_ANCHORS);
      break;
    case YAML_STREAM_END_EVENT: done = 1; break;
    default: break;
    }
    if (rc == HT_OK && anchor && ++anchors > HT_YAML_MAX_ANCHORS)
      rc = limit_error(L, &ev, "too many anchors (&name)", HT_YAML_MAX_ANCHORS);
    yaml_event_delete(&ev);
  }
  yaml_parser_delete(&p);
  return rc;
}

static int load_mem(ht_config* c, const char* name, const char* data, size_t len, int keep_name,
                    const yaml_chain* chain, char* err, size_t errlen) {
  if (err && errlen) err[0] = '\0';
  if (!c || !name || (!data && len)) {
    if (err && errlen) snprintf(err, errlen, "ht_config_load_yaml: no configuration or file");
    return HT_EINVAL;
  }
  const yaml_chain self = {.path = name, .depth = 1};
  loader L = {.path = name, .err = err, .errlen = errlen, .chain = chain ? chain : &self,
              .keep_name = keep_name};
  if (len > HT_YAML_MAX_BYTES)
    return fail(&L, NULL, NULL, "the file is larger than %d bytes: expected a scenario (a few kB)",
                HT_YAML_MAX_BYTES);
  int rc = check_structure(&L, data ? data : "", len);
  if (rc) return rc;
  ht_config* d = ht_config_clone(c);
  if (!d) return fail(&L, NULL, NULL, "out of memory");
  L.c = d;
  yaml_parser_t parser;
  yaml_document_t doc;
  if (!yaml_parser_initialize(&parser)) {
    rc = fail(&L, NULL, NULL, "cannot initialize the YAML parser");
  } else {
    yaml_parser_set_input_string(&parser, (const unsigned char*)(data ? data : ""), len);
    if (!yaml_parser_load(&parser, &doc)) {
      rc = syntax_error(&L, &parser);
    } else {
      L.doc = &doc;
      rc = load_document(&L, yaml_document_get_root_node(&doc));
      yaml_document_delete(&doc);
      if (rc == HT_OK) {
        /* a second document would be silently ignored: refuse it */
        yaml_document_t more;
        if (!yaml_parser_load(&parser, &more)) {
          rc = syntax_error(&L, &parser);
        } else {
          const yaml_node_t* r2 = yaml_document_get_root_node(&more);
          if (r2) rc = fail(&L, r2, NULL, "a second YAML document: expected one scenario per file");
          yaml_document_delete(&more);
        }
      }
    }
    yaml_parser_delete(&parser);
  }
  if (rc == HT_OK) {
    if (!keep_name) snprintf(d->source, sizeof d->source, "%s", name);
    memcpy(c, d, sizeof *c);
  }
  ht_config_free(&d);
  return rc;
}

int ht_config_load_yaml_mem(ht_config* c, const char* name, const char* data, size_t len,
                            char* err, size_t errlen) {
  return load_mem(c, name, data, len, 0, NULL, err, errlen);
}

/* Reads a whole file (ht_input_read: a regular file of at most
 * HT_YAML_MAX_BYTES, no NUL byte) into *buf; its device and inode in *st (for
 * include loops). */
static int read_file(const char* path, const char* what, char** buf, size_t* len,
                     struct stat* st, char* err, size_t errlen) {
  /* a file over the parser's limit is not read at all; the message is the
   * parser's (with its line) */
  struct stat pre;
  if (stat(path, &pre) == 0 && S_ISREG(pre.st_mode) && pre.st_size > HT_YAML_MAX_BYTES) {
    if (err && errlen)
      snprintf(err, errlen, "%s:1: the file is larger than %d bytes: expected a few kB", path,
               HT_YAML_MAX_BYTES);
    return HT_EPARSE;
  }
  const int rc = ht_input_read(path, what, HT_YAML_MAX_BYTES, buf, len, err, errlen);
  if (rc != HT_OK) return rc;
  if (stat(path, st) != 0) memset(st, 0, sizeof *st);
  return HT_OK;
}

/* "a.yaml -> b.yaml -> a.yaml" from the chain (outermost first) */
static void chain_text(const yaml_chain* ch, const char* last, char* out, size_t n) {
  const char* names[HT_YAML_MAX_INCLUDES + 2];
  int k = 0;
  for (; ch && k < HT_YAML_MAX_INCLUDES + 1; ch = ch->up) names[k++] = ch->path;
  size_t len = 0;
  out[0] = '\0';
  for (int i = k - 1; i >= 0 && len < n; --i)
    len += (size_t)snprintf(out + len, n - len, "%s -> ", names[i]);
  if (len < n) snprintf(out + len, n - len, "%s", last);
}

static int load_path(ht_config* c, const char* path, int keep_name, const yaml_chain* up,
                     char* err, size_t errlen) {
  if (err && errlen) err[0] = '\0';
  if (!c || !path) {
    if (err && errlen) snprintf(err, errlen, "ht_config_load_yaml: no configuration or path");
    return HT_EINVAL;
  }
  yaml_chain self = {.path = path, .up = up, .depth = up ? up->depth + 1 : 1};
  if (up) {
    /* an included file: a regular file (a FIFO would block), not one being loaded */
    struct stat st;
    if (stat(path, &st) != 0) {
      if (err && errlen) snprintf(err, errlen, "'%s': cannot open: %s", path, strerror(errno));
      return HT_EFILE;
    }
    if (!S_ISREG(st.st_mode)) {
      if (err && errlen) snprintf(err, errlen, "'%s': expected a regular file (a YAML overlay)", path);
      return HT_EFILE;
    }
    for (const yaml_chain* ch = up; ch; ch = ch->up)
      if (ch->have_id && ch->dev == st.st_dev && ch->ino == st.st_ino) {
        char loop[1024];
        chain_text(up, path, loop, sizeof loop);
        if (err && errlen)
          snprintf(err, errlen, "'%s' includes itself (%s): expected no include loop", path, loop);
        return HT_EPARSE;
      }
    if (self.depth > HT_YAML_MAX_INCLUDES) {
      if (err && errlen)
        snprintf(err, errlen, "'%s': more than %d files deep: expected a shorter include chain",
                 path, HT_YAML_MAX_INCLUDES);
      return HT_EPARSE;
    }
  }
  char* buf = NULL;
  size_t len = 0;
  struct stat st;
  memset(&st, 0, sizeof st);
  int rc = read_file(path,
                     up          ? "a params_file: overlay"
                     : keep_name ? "a YAML parameter overlay"
                                 : "a YAML scenario file",
                     &buf, &len, &st, err, errlen);
  if (rc != HT_OK) return rc;
  self.dev = st.st_dev;
  self.ino = st.st_ino;
  self.have_id = 1;
  rc = load_mem(c, path, buf, len, keep_name, &self, err, errlen);
  free(buf);
  return rc;
}

int ht_config_load_yaml(ht_config* c, const char* path, char* err, size_t errlen) {
  return load_path(c, path, 0, NULL, err, errlen);
}

int ht_config_load_params(ht_config* c, const char* path, char* err, size_t errlen) {
  return load_path(c, path, 1, NULL, err, errlen);
}

/*------------------------------------------ shared with other YAML files */

int ht_yaml_load_file(const char* path, yaml_document_t* doc, char* err, size_t errlen) {
  if (err && errlen) err[0] = '\0';
  char* buf = NULL;
  size_t len = 0;
  struct stat st;
  int rc = read_file(path, "a YAML file", &buf, &len, &st, err, errlen);
  if (rc != HT_OK) return rc;
  loader L = {.path = path, .err = err, .errlen = errlen};
  if (len > HT_YAML_MAX_BYTES) {
    free(buf);
    return fail(&L, NULL, NULL, "the file is larger than %d bytes: expected a few kB",
                HT_YAML_MAX_BYTES);
  }
  rc = check_structure(&L, buf, len);
  yaml_parser_t parser;
  if (rc == HT_OK && !yaml_parser_initialize(&parser))
    rc = fail(&L, NULL, NULL, "cannot initialize the YAML parser");
  else if (rc == HT_OK) {
    yaml_parser_set_input_string(&parser, (const unsigned char*)buf, len);
    if (!yaml_parser_load(&parser, doc)) {
      rc = syntax_error(&L, &parser);
    } else {
      yaml_document_t more;
      if (!yaml_parser_load(&parser, &more)) {
        rc = syntax_error(&L, &parser);
      } else {
        const yaml_node_t* r2 = yaml_document_get_root_node(&more);
        if (r2) rc = fail(&L, r2, NULL, "a second YAML document: expected one per file");
        yaml_document_delete(&more);
      }
      if (rc != HT_OK) yaml_document_delete(doc);
    }
    yaml_parser_delete(&parser);
  }
  free(buf);
  return rc;
}

int ht_yaml_error(const char* path, const yaml_node_t* at, const char* key, char* err,
                  size_t errlen, const char* fmt, ...) {
  char msg[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(msg, sizeof msg, fmt, ap);
  va_end(ap);
  loader L = {.path = path, .err = err, .errlen = errlen};
  return fail(&L, at, key, "%s", msg);
}

const char* ht_yaml_scalar(const yaml_node_t* n) { return scalar_text(n); }
const char* ht_yaml_kind(const yaml_node_t* n) { return node_kind(n); }
int ht_yaml_number(const char* text, double* out) { return parse_number(text, out); }

int ht_yaml_unknown_key(const char* path, const yaml_node_t* at, const char* key,
                        const char* extra, char* err, size_t errlen) {
  loader L = {.path = path, .err = err, .errlen = errlen};
  return unknown_key(&L, at, key, extra);
}
