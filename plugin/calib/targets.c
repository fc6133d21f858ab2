/* targets.c -- reads a calibration's targets file (docs/calibrate.md).
 *
 *   parameters:                      # keys of `hydrotherm params`
 *     k_v_m_per_rad: {lo: 0.01, hi: 0.1, initial: 0.03}
 *     C_engine_JK: {lo: 3e4, hi: 3e5, log: true}
 *   options: {fd_step: 1e-3}         # optional
 *   measurements:
 *     - {name: e_ss, scenario: test01.yaml, metric: ess_K, target: 0.15, sigma: 0.05}
 *     - {name: fan, scenario: s.yaml, metric: mean, signal: fan_rpm, window: [1500, 2000],
 *        target: 600, sigma: 20, set: {Q_in_W: 11290}}
 *     - {name: Te, scenario: s.yaml, series: log.csv, signal: T_engine_K, column: T_engine_K,
 *        window: [0, 300], stride: 10, sigma: 0.02}
 * Paths are relative to the targets file.  Errors go through the scenario
 * loader's helpers (ht_yaml.h): one line "FILE:LINE: key 'KEY': ...".
 */
#define _POSIX_C_SOURCE 200809L
#include "calib.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "ht_yaml.h"
#include "hydrotherm/hydrotherm_files.h"

typedef struct tl {
  const char* path;
  yaml_document_t* doc;
  ht_calib* c;
  char* err;
  size_t errlen;
  const yaml_node_t* fixed; /* the file's fixed: mapping, or NULL */
} tl;

#define FAIL(L, at, key, ...) ht_yaml_error((L)->path, (at), (key), (L)->err, (L)->errlen, __VA_ARGS__)

static const yaml_node_t* node(tl* L, int id) { return yaml_document_get_node(L->doc, id); }

/* Finds `key` in a mapping: the value node (and the key node in *kn), or NULL. */
static const yaml_node_t* get(tl* L, const yaml_node_t* map, const char* key,
                              const yaml_node_t** kn) {
  for (yaml_node_pair_t* p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top; ++p) {
    const char* k = ht_yaml_scalar(node(L, p->key));
    if (k && strcmp(k, key) == 0) {
      if (kn) *kn = node(L, p->key);
      return node(L, p->value);
    }
  }
  return NULL;
}

/* Every key of map is one of `allowed` (space separated) and given once. */
static int check_fields(tl* L, const yaml_node_t* map, const char* what, const char* allowed) {
  for (yaml_node_pair_t* p = map->data.mapping.pairs.start; p < map->data.mapping.pairs.top; ++p) {
    const yaml_node_t* kn = node(L, p->key);
    const char* k = ht_yaml_scalar(kn);
    if (!k) return FAIL(L, kn, what, "a key is %s: expected one of %s", ht_yaml_kind(kn), allowed);
    const size_t kl = strlen(k);
    int ok = 0;
    for (const char* a = allowed; *a;) {
      const char* e = strchr(a, ' ');
      const size_t al = e ? (size_t)(e - a) : strlen(a);
      if (al == kl && strncmp(a, k, kl) == 0) ok = 1;
      a += al + (e ? 1 : 0);
    }
    if (!ok) return FAIL(L, kn, what, "unknown field '%s': expected one of %s", k, allowed);
    for (yaml_node_pair_t* q = map->data.mapping.pairs.start; q < p; ++q) {
      const char* k2 = ht_yaml_scalar(node(L, q->key));
      if (k2 && strcmp(k2, k) == 0)
        return FAIL(L, kn, what, "field '%s' given twice (first at line %lu): expected one value",
                    k, (unsigned long)node(L, q->key)->start_mark.line + 1);
    }
  }
  return HT_OK;
}

/* A number field; *given = 0 when absent (required: an error). */
static int num(tl* L, const yaml_node_t* map, const char* what, const char* field, int required,
               double lo, double hi, double* out, int* given) {
  const yaml_node_t* kn = NULL;
  const yaml_node_t* v = get(L, map, field, &kn);
  if (given) *given = v != NULL;
  if (!v) {
    if (required) return FAIL(L, map, what, "lacks '%s': expected %s: a number", field, field);
    return HT_OK;
  }
  const char* text = ht_yaml_scalar(v);
  double x;
  if (ht_yaml_number(text, &x) != 0)
    return FAIL(L, v, what, "%s: '%s' is not a number: expected a number in [%g, %g]", field,
                text ? text : ht_yaml_kind(v), lo, hi);
  if (x < lo || x > hi)
    return FAIL(L, v, what, "%s = %g is out of range: expected %g <= %s <= %g", field, x, lo,
                field, hi);
  *out = x;
  return HT_OK;
}

static int str(tl* L, const yaml_node_t* map, const char* what, const char* field, int required,
               char* out, size_t n, const yaml_node_t** at) {
  const yaml_node_t* v = get(L, map, field, NULL);
  if (at) *at = v;
  if (!v) {
    if (required) return FAIL(L, map, what, "lacks '%s': expected %s: a name", field, field);
    return HT_OK;
  }
  const char* text = ht_yaml_scalar(v);
  if (!text || !*text)
    return FAIL(L, v, what, "%s: got %s: expected a name", field, text ? "nothing" : ht_yaml_kind(v));
  if (strlen(text) >= n)
    return FAIL(L, v, what, "%s: too long: expected at most %zu characters", field, n - 1);
  snprintf(out, n, "%s", text);
  return HT_OK;
}

/* A name that reaches a file name, a gnuplot script, the overlay or the
 * report (a measurement's, a parameter's, an only: entry, the file's name:):
 * ht_name_check where it enters, "FILE:LINE: key 'KEY': ..." when refused. */
static int name_ok(tl* L, const yaml_node_t* at, const char* key, const char* what,
                   const char* name) {
  char msg[512];
  if (ht_name_check(what, name, msg, sizeof msg) != HT_OK) return FAIL(L, at, key, "%s", msg);
  return HT_OK;
}

/* A path relative to the targets file. */
static void relative(const char* base, const char* p, char* out, size_t n) {
  const char* slash = strrchr(base, '/');
  if (p[0] == '/' || !slash)
    snprintf(out, n, "%s", p);
  else
    snprintf(out, n, "%.*s/%s", (int)(slash - base), base, p);
}

/*------------------------------------------------------------ parameters */

static int read_params(tl* L, const yaml_node_t* pv) {
  ht_calib* c = L->c;
  if (pv->type != YAML_MAPPING_NODE)
    return FAIL(L, pv, "parameters", "got %s: expected a mapping of KEY: {lo: .., hi: ..}",
                ht_yaml_kind(pv));
  for (yaml_node_pair_t* p = pv->data.mapping.pairs.start; p < pv->data.mapping.pairs.top; ++p) {
    const yaml_node_t* kn = node(L, p->key);
    const yaml_node_t* vn = node(L, p->value);
    const char* key = ht_yaml_scalar(kn);
    if (!key) return FAIL(L, kn, "parameters", "a key is %s: expected a parameter name", ht_yaml_kind(kn));
    int rc0 = name_ok(L, kn, "parameters", "parameter name", key);
    if (rc0) return rc0;
    /* NAME: {key: KEY, only: [measurement, ...], ...} fits KEY for those
     * measurements' runs alone (one experiment's own condition) */
    const yaml_node_t* keyn = vn->type == YAML_MAPPING_NODE ? get(L, vn, "key", NULL) : NULL;
    const yaml_node_t* onlyn = vn->type == YAML_MAPPING_NODE ? get(L, vn, "only", NULL) : NULL;
    if (keyn && !onlyn)
      return FAIL(L, keyn, key, "key: is given without only:, expected only: [measurement, ...] (a parameter "
                  "with its own name fits its key for those measurements alone)");
    const char* cfgkey = key;
    if (keyn && !(cfgkey = ht_yaml_scalar(keyn)))
      return FAIL(L, keyn, key, "key: is %s: expected a parameter key", ht_yaml_kind(keyn));
    const ht_key_info* k = ht_key_find(cfgkey);
    if (!k) return ht_yaml_unknown_key(L->path, keyn ? keyn : kn, cfgkey, NULL, L->err, L->errlen);
    if (strlen(key) >= sizeof c->p[0].name)
      return FAIL(L, kn, key, "name longer than %zu characters", sizeof c->p[0].name - 1);
    int id = 0;
    while (ht_key_at(id) != k) ++id;
    if (ht_key_enum_count(id) > 0)
      return FAIL(L, kn, key, "an enumerated key cannot be fitted: expected a continuous parameter");
    for (int i = 0; i < c->np; ++i)
      if (strcmp(c->p[i].name, key) == 0)
        return FAIL(L, kn, key, "given twice: expected each parameter once");
    if (c->np >= HT_CALIB_MAX_PARAMS)
      return FAIL(L, kn, key, "too many parameters: expected at most %d", HT_CALIB_MAX_PARAMS);
    if (vn->type != YAML_MAPPING_NODE)
      return FAIL(L, vn, key, "got %s: expected {lo: L, hi: H} (optional log: true, initial: V)",
                  ht_yaml_kind(vn));
    int rc = check_fields(L, vn, key, "lo hi log initial key only");
    if (rc) return rc;
    cparam* q = &c->p[c->np];
    memset(q, 0, sizeof *q);
    snprintf(q->name, sizeof q->name, "%s", key);
    snprintf(q->key, sizeof q->key, "%s", cfgkey);
    if (onlyn) {
      if (onlyn->type != YAML_SEQUENCE_NODE || onlyn->data.sequence.items.start == onlyn->data.sequence.items.top)
        return FAIL(L, onlyn, key, "only: is %s: expected a list of measurement names",
                    onlyn->type == YAML_SEQUENCE_NODE ? "empty" : ht_yaml_kind(onlyn));
      size_t len = 0;
      for (yaml_node_item_t* it = onlyn->data.sequence.items.start; it < onlyn->data.sequence.items.top; ++it) {
        const yaml_node_t* mn = node(L, *it);
        const char* mname = ht_yaml_scalar(mn);
        if (mname && (rc = name_ok(L, mn, "only", "measurement name", mname))) return rc;
        if (!mname || !mname[0] || strchr(mname, ' '))
          return FAIL(L, mn, key, "only: an entry is %s: expected a measurement name", mname ? "not one word" : ht_yaml_kind(mn));
        int w = snprintf(q->only + len, sizeof q->only - len, "%s%s", len ? " " : "", mname);
        if (w < 0 || (size_t)w >= sizeof q->only - len)
          return FAIL(L, onlyn, key, "only: too long a list: expected at most %zu characters", sizeof q->only - 1);
        len += (size_t)w;
      }
      q->scoped = 1;
    }
    for (int i = 0; i < c->np && !q->scoped; ++i)
      if (!c->p[i].scoped && !strcmp(c->p[i].key, cfgkey))
        return FAIL(L, kn, key, "sets the key of parameter '%s' as well: expected each key once "
                    "(or only: for a parameter of its own)", c->p[i].name);
    int given = 0;
    if ((rc = num(L, vn, key, "lo", 1, k->min, k->max, &q->lo, NULL)) ||
        (rc = num(L, vn, key, "hi", 1, k->min, k->max, &q->hi, NULL)))
      return rc;
    if (!(q->hi > q->lo))
      return FAIL(L, vn, key, "lo = %g, hi = %g: expected lo < hi", q->lo, q->hi);
    const yaml_node_t* lg = get(L, vn, "log", NULL);
    if (lg) {
      const char* t = ht_yaml_scalar(lg);
      if (t && (!strcmp(t, "true") || !strcmp(t, "yes") || !strcmp(t, "1")))
        q->log_scale = 1;
      else if (!t || (strcmp(t, "false") && strcmp(t, "no") && strcmp(t, "0")))
        return FAIL(L, lg, key, "log: '%s': expected true or false", t ? t : ht_yaml_kind(lg));
      if (q->log_scale && !(q->lo > 0))
        return FAIL(L, lg, key, "log: true with lo = %g: expected lo > 0", q->lo);
    }
    if ((rc = num(L, vn, key, "initial", 0, k->min, k->max, &q->initial, &given))) return rc;
    if (!given) {
      q->initial = k->def;
      if (!(q->initial > q->lo && q->initial < q->hi))
        q->initial = q->log_scale ? sqrt(q->lo * q->hi) : 0.5 * (q->lo + q->hi);
    } else if (!(q->initial > q->lo && q->initial < q->hi)) {
      return FAIL(L, get(L, vn, "initial", NULL), key,
                  "initial = %g: expected lo < initial < hi (%g, %g)", q->initial, q->lo, q->hi);
    }
    q->value = q->initial;
    q->se = NAN;
    q->eval_min = INFINITY;
    q->eval_max = -INFINITY;
    c->np++;
  }
  if (c->np == 0) return FAIL(L, pv, "parameters", "none given: expected at least one parameter");
  return HT_OK;
}

/*---------------------------------------------------------- run groups */

/* The group of (scenario, set:), made on first use. */
/* Appends the KEY=VALUE pairs of mapping `mv` (fixed: or set:) to sets. */
static int sets_of(tl* L, const yaml_node_t* mv, const char* what, char* sets, size_t n) {
  if (!mv) return HT_OK;
  if (mv->type != YAML_MAPPING_NODE)
    return FAIL(L, mv, what, "got %s: expected a mapping KEY: VALUE", ht_yaml_kind(mv));
  for (yaml_node_pair_t* p = mv->data.mapping.pairs.start; p < mv->data.mapping.pairs.top; ++p) {
    const char* k = ht_yaml_scalar(node(L, p->key));
    const char* v = ht_yaml_scalar(node(L, p->value));
    if (!k || !v)
      return FAIL(L, node(L, p->key), what, "an entry is not KEY: VALUE: expected scalars");
    const size_t len = strlen(sets);
    snprintf(sets + len, n - len, "%s%s=%s", len ? " " : "", k, v);
  }
  return HT_OK;
}

/* Applies the pairs of mapping `mv` to cfg: each a known key.  fixed: may not
 * name a fitted key (chosen or fitted, not both); a measurement's set: may: it
 * is that experiment's condition and pins the key for its runs (rgroup.pin). */
static int apply_sets(tl* L, const yaml_node_t* mv, int pins, ht_config* cfg) {
  if (!mv) return HT_OK;
  const ht_calib* c = L->c;
  char msg[1024];
  for (yaml_node_pair_t* p = mv->data.mapping.pairs.start; p < mv->data.mapping.pairs.top; ++p) {
    const yaml_node_t* kn = node(L, p->key);
    const char* k = ht_yaml_scalar(kn);
    const char* v = ht_yaml_scalar(node(L, p->value));
    if (!ht_key_find(k)) return ht_yaml_unknown_key(L->path, kn, k, NULL, L->err, L->errlen);
    for (int i = 0; i < c->np && !pins; ++i)
      if (!c->p[i].scoped && !strcmp(c->p[i].key, k))
        return FAIL(L, kn, k, "is a fitted parameter: expected it under parameters: or fixed:, "
                    "not both");
    char arg[512];
    snprintf(arg, sizeof arg, "%s=%s", k, v);
    if (ht_config_set_arg(cfg, arg, msg, sizeof msg) != HT_OK)
      return FAIL(L, node(L, p->value), k, "%s", msg);
  }
  return HT_OK;
}

static int group_of(tl* L, const yaml_node_t* item, const char* scen, const yaml_node_t* sv,
                    int lag, int* out) {
  ht_calib* c = L->c;
  char path[4096] = "";
  if (scen[0]) relative(L->path, scen, path, sizeof path);
  /* the file's fixed: values, then the measurement's set: (applied in this order) */
  char sets[2048] = "";
  int rc = sets_of(L, L->fixed, "fixed", sets, sizeof sets);
  if (!rc) rc = sets_of(L, sv, "set", sets, sizeof sets);
  if (rc) return rc;
  for (int g = 0; g < c->ng && !lag; ++g)
    if (!c->g[g].lag && !strcmp(c->g[g].scenario, path) && !strcmp(c->g[g].sets, sets)) {
      *out = g;
      return HT_OK;
    }
  rgroup* ng = realloc(c->g, (size_t)(c->ng + 1) * sizeof *ng);
  if (!ng) return FAIL(L, item, NULL, "out of memory");
  c->g = ng;
  rgroup* g = &c->g[c->ng];
  memset(g, 0, sizeof *g);
  snprintf(g->scenario, sizeof g->scenario, "%s", path);
  snprintf(g->sets, sizeof g->sets, "%s", sets);
  g->lag = lag;
  g->cfg = ht_config_create();
  if (!g->cfg) return FAIL(L, item, NULL, "out of memory");
  c->ng++;
  char msg[1024];
  if (path[0]) {
    rc = ht_config_load_yaml(g->cfg, path, msg, sizeof msg);
    if (rc != HT_OK) {
      /* the scenario's own one-line message, prefixed by where it was named */
      const yaml_node_t* sn = get(L, item, "scenario", NULL);
      FAIL(L, sn, "scenario", "%s", msg);
      return rc == HT_EFILE ? HT_EFILE : HT_EPARSE;
    }
  }
  if ((rc = apply_sets(L, L->fixed, 0, g->cfg)) || (rc = apply_sets(L, sv, 1, g->cfg))) return rc;
  for (int j = 0; j < c->np && sv; ++j) g->pin[j] = get(L, sv, c->p[j].key, NULL) != NULL;
  g->t_stop = 0;
  *out = c->ng - 1;
  return HT_OK;
}

/*------------------------------------------------------------- CSV logs */

/* Splits a CSV line in place into at most n fields; returns the count. */
static int split(char* line, char** f, int n) {
  int k = 0;
  char* s = line;
  while (k < n) {
    f[k++] = s;
    char* comma = strchr(s, ',');
    if (!comma) break;
    *comma = '\0';
    s = comma + 1;
  }
  for (int i = 0; i < k; ++i) { /* trim */
    while (isspace((unsigned char)*f[i])) ++f[i];
    char* e = f[i] + strlen(f[i]);
    while (e > f[i] && isspace((unsigned char)e[-1])) *--e = '\0';
  }
  return k;
}

#define MAX_COLS 512

/* Reads column `col` of the CSV at times in [t0, t1], every stride-th row.
 * The file goes through ht_input_open (a regular file of at most
 * HT_INPUT_MAX_CSV bytes: a FIFO or /dev/zero is refused before it blocks or
 * grows) and ht_input_getline (a NUL byte is refused with its line and
 * column).  A column name given twice is refused (naming both columns).
 * Without window: every row must lie inside the run [0, duration_s] (a row
 * outside is refused with its line and time); with window: the rows outside
 * it are the ones the window leaves out (m->dropped counts them). */
static int read_series(tl* L, const yaml_node_t* at, meas* m, const char* csv, const char* col,
                       long stride, int windowed, double dur) {
  char shown[256], scol[128], msg[1024];
  ht_printable(shown, sizeof shown, csv);
  ht_printable(scol, sizeof scol, col);
  FILE* f = ht_input_open(csv, "a series CSV", HT_INPUT_MAX_CSV, msg, sizeof msg);
  if (!f) {
    FAIL(L, at, "series", "%s", msg);
    return HT_EFILE;
  }
  char* line = NULL;
  size_t cap = 0;
  char* fld[MAX_COLS];
  int it = -1, iy = -1, ncol = 0;
  long lineno = 0, kept = 0, rows = 0, cap_n = 0;
  int rc = HT_OK;
  double tprev = -INFINITY;
  m->dropped = 0;
  for (;;) {
    const ssize_t len = ht_input_getline(f, csv, &line, &cap, &lineno, msg, sizeof msg);
    if (len < 0) {
      rc = FAIL(L, at, "series", "%s", msg);
      break;
    }
    if (len == 0) break;
    if (line[0] == '#' || line[0] == '\n' || line[0] == '\r') continue;
    const int nf = split(line, fld, MAX_COLS);
    if (it < 0) { /* the header */
      ncol = nf;
      for (int i = 0; i < nf && rc == HT_OK; ++i) {
        for (int j = 0; j < i; ++j)
          if (!strcmp(fld[i], fld[j])) {
            char nm[128];
            ht_printable(nm, sizeof nm, fld[i]);
            rc = FAIL(L, at, "series", "'%s' line %ld: column %d '%s' has the name of column %d: "
                      "expected each column name once", shown, lineno, i + 1, nm, j + 1);
            break;
          }
        if (!strcmp(fld[i], "t_s")) it = i;
        if (!strcmp(fld[i], col)) iy = i;
      }
      if (rc) break;
      if (it < 0) {
        rc = FAIL(L, at, "series", "'%s' line %ld: no column 't_s': expected a CSV with a t_s column",
                  shown, lineno);
        break;
      }
      if (iy < 0) {
        rc = FAIL(L, at, "series", "'%s': no column '%s': expected one of its header's names", shown,
                  scol);
        break;
      }
      continue;
    }
    if (nf != ncol) {
      rc = FAIL(L, at, "series", "'%s' line %ld: %d fields: expected %d as in the header", shown,
                lineno, nf, ncol);
      break;
    }
    double t, y;
    if (ht_yaml_number(fld[it], &t) != 0) {
      char v[64];
      ht_printable(v, sizeof v, fld[it]);
      rc = FAIL(L, at, "series", "'%s' line %ld: t_s '%s' is not a number: expected seconds", shown,
                lineno, v);
      break;
    }
    if (!(t > tprev)) {
      rc = FAIL(L, at, "series", "'%s' line %ld: t_s = %g after %g: expected increasing times",
                shown, lineno, t, tprev);
      break;
    }
    tprev = t;
    if (!windowed && (t < 0 || t > dur)) {
      rc = FAIL(L, at, "series", "'%s' line %ld: t_s = %g is outside the run [0, %g] s "
                "(duration_s): expected times inside it (set: {duration_s: ...}), or window: "
                "[t0, t1] to compare a part of the log", shown, lineno, t, dur);
      break;
    }
    if (t < m->t0 || t > m->t1) {
      ++m->dropped;
      continue;
    }
    if (ht_yaml_number(fld[iy], &y) != 0) continue; /* nan: a row without a reading */
    if (!(fabs(y) / m->sigma < HT_CALIB_MAX_WEIGHTED)) {
      rc = FAIL(L, at, "series", "'%s' line %ld: %s = %g with sigma %g: expected |value| / sigma "
                "below %g (a finite sum of squares)", shown, lineno, scol, y, m->sigma,
                HT_CALIB_MAX_WEIGHTED);
      break;
    }
    if (rows++ % stride) continue;
    if (kept >= HT_CALIB_MAX_SERIES) {
      rc = FAIL(L, at, "series", "'%s': more than %d samples: expected fewer (stride: N)", shown,
                HT_CALIB_MAX_SERIES);
      break;
    }
    if (kept == cap_n) {
      cap_n = cap_n ? 2 * cap_n : 256;
      double* nt = realloc(m->t, (size_t)cap_n * sizeof *nt);
      if (nt) m->t = nt;
      double* ny = nt ? realloc(m->y, (size_t)cap_n * sizeof *ny) : NULL;
      if (ny) m->y = ny;
      if (!nt || !ny) {
        rc = FAIL(L, at, "series", "out of memory");
        break;
      }
    }
    m->t[kept] = t;
    m->y[kept] = y;
    ++kept;
  }
  free(line);
  fclose(f);
  if (rc) return rc;
  if (it < 0) return FAIL(L, at, "series", "'%s' is empty: expected a header with t_s", shown);
  if (kept == 0)
    return FAIL(L, at, "series", "'%s': no sample of '%s' in [%g, %g] s: expected at least one",
                shown, scol, m->t0, m->t1);
  m->n = (int)kept;
  return HT_OK;
}

/*---------------------------------------------------------- measurements */

/* A target the weighted residual (model - target) / sigma can be formed of
 * and squared and summed without overflow: |target| / sigma below
 * HT_CALIB_MAX_WEIGHTED (sigma itself is above HT_CALIB_MIN_SIGMA). */
static int target_ok(tl* L, const yaml_node_t* at, const char* what, double y, double sigma) {
  if (fabs(y) / sigma < HT_CALIB_MAX_WEIGHTED) return HT_OK;
  return FAIL(L, at, what, "target %g with sigma %g: |target| / sigma = %g: expected below %g "
              "(a finite sum of squares)", y, sigma, fabs(y) / sigma, HT_CALIB_MAX_WEIGHTED);
}

static const char* const k_metrics[] = {"ess_K", "emax_K", "pavg_W", "mean", "min", "max", "delay_s",
                                        "value", "lag_s"};
#define N_METRICS 9

static int read_window(tl* L, const yaml_node_t* item, const char* what, double* t0, double* t1,
                       int* given) {
  const yaml_node_t* w = get(L, item, "window", NULL);
  *given = w != NULL;
  if (!w) return HT_OK;
  if (w->type != YAML_SEQUENCE_NODE || w->data.sequence.items.top - w->data.sequence.items.start != 2)
    return FAIL(L, w, what, "window: got %s: expected [t0, t1] in s", ht_yaml_kind(w));
  double v[2];
  for (int k = 0; k < 2; ++k) {
    const char* t = ht_yaml_scalar(node(L, w->data.sequence.items.start[k]));
    if (ht_yaml_number(t, &v[k]) != 0 || v[k] < 0)
      return FAIL(L, w, what, "window: '%s' is not a time: expected [t0, t1] in s, t0 >= 0",
                  t ? t : "a list");
  }
  if (!(v[1] >= v[0])) return FAIL(L, w, what, "window [%g, %g]: expected t0 <= t1", v[0], v[1]);
  *t0 = v[0];
  *t1 = v[1];
  return HT_OK;
}

static int read_measurement(tl* L, const yaml_node_t* item, int index) {
  ht_calib* c = L->c;
  char what[160];
  snprintf(what, sizeof what, "measurements[%d]", index);
  if (item->type != YAML_MAPPING_NODE)
    return FAIL(L, item, what, "got %s: expected a mapping {name, scenario, metric|series, ...}",
                ht_yaml_kind(item));
  int rc = check_fields(L, item, what,
                        "name scenario set metric signal window t target sigma series column stride "
                        "actuator offset_V amp_V freq_Hz level");
  if (rc) return rc;
  meas* nm = realloc(c->m, (size_t)(c->nm + 1) * sizeof *nm);
  if (!nm) return FAIL(L, item, what, "out of memory");
  c->m = nm;
  meas* m = &c->m[c->nm++];
  memset(m, 0, sizeof *m);
  if ((rc = str(L, item, what, "name", 0, m->name, sizeof m->name, NULL))) return rc;
  if (m->name[0] && (rc = name_ok(L, get(L, item, "name", NULL), "name", "measurement name", m->name)))
    return rc;
  if (!m->name[0]) snprintf(m->name, sizeof m->name, "m%d", index);
  snprintf(what, sizeof what, "%s", m->name);
  for (int i = 0; i < c->nm - 1; ++i)
    if (!strcmp(c->m[i].name, m->name))
      return FAIL(L, get(L, item, "name", NULL), what, "name given twice: expected unique names");
  char scen[4096] = "";
  if ((rc = str(L, item, what, "scenario", 0, scen, sizeof scen, NULL))) return rc;
  const yaml_node_t* mk0 = get(L, item, "metric", NULL);
  const int is_lag = mk0 && ht_yaml_scalar(mk0) && !strcmp(ht_yaml_scalar(mk0), "lag_s");
  if (is_lag && scen[0])
    return FAIL(L, get(L, item, "scenario", NULL), what,
                "metric lag_s runs Figure 3.6's set-up: expected no scenario: (set: only)");
  if ((rc = group_of(L, item, scen, get(L, item, "set", NULL), is_lag, &m->group))) return rc;
  rgroup* g = &c->g[m->group];
  double dur = 0;
  ht_config_get(g->cfg, "duration_s", &dur);

  const yaml_node_t* mk = get(L, item, "metric", NULL);
  const yaml_node_t* sk = get(L, item, "series", NULL);
  if (!!mk == !!sk)
    return FAIL(L, item, what, "%s: expected exactly one of metric: (ess_K, emax_K, pavg_W, mean, "
                "min, max, delay_s, value, lag_s) or series: LOG.csv", mk ? "both metric and series" : "neither metric nor series");
  if ((rc = num(L, item, what, "sigma", 1, 0, INFINITY, &m->sigma, NULL))) return rc;
  if (!(m->sigma > HT_CALIB_MIN_SIGMA))
    return FAIL(L, get(L, item, "sigma", NULL), what,
                "sigma = %g: expected sigma > %g (a standard uncertainty in the measurement's unit)",
                m->sigma, HT_CALIB_MIN_SIGMA);
  int have_sig = 0;
  const yaml_node_t* sigat = NULL;
  if ((rc = str(L, item, what, "signal", 0, m->signal, sizeof m->signal, &sigat))) return rc;
  have_sig = m->signal[0] != 0;
  int wgiven = 0;
  m->t0 = 0;
  m->t1 = dur;
  if ((rc = read_window(L, item, what, &m->t0, &m->t1, &wgiven))) return rc;
  if (m->t1 > dur)
    return FAIL(L, get(L, item, "window", NULL), what,
                "window ends at %g s after the run (duration_s %g): expected t1 <= duration_s",
                m->t1, dur);

  if (mk) {
    const char* t = ht_yaml_scalar(mk);
    int k = 0;
    while (t && k < N_METRICS && strcmp(t, k_metrics[k])) ++k;
    if (!t || k == N_METRICS)
      return FAIL(L, mk, what,
                  "metric '%s': expected ess_K, emax_K, pavg_W, mean, min, max, delay_s, value or lag_s",
                  t ? t : ht_yaml_kind(mk));
    m->kind = (mkind)k;
    const int lagf = get(L, item, "actuator", NULL) || get(L, item, "offset_V", NULL) ||
                     get(L, item, "amp_V", NULL) || get(L, item, "freq_Hz", NULL);
    if (m->kind != M_LAG && lagf)
      return FAIL(L, item, what, "actuator/offset_V/amp_V/freq_Hz belong to metric lag_s: expected "
                  "them only there");
    if (m->kind == M_LAG) {
      char act[16] = "";
      if ((rc = str(L, item, what, "actuator", 1, act, sizeof act, NULL))) return rc;
      if (strcmp(act, "fan") && strcmp(act, "pump"))
        return FAIL(L, get(L, item, "actuator", NULL), what, "actuator '%s': expected fan or pump", act);
      g->pump = !strcmp(act, "pump");
      g->offset_V = 5.0, g->amp_V = 3.0, g->freq_Hz = 1.0; /* Figure 3.6 */
      if ((rc = num(L, item, what, "offset_V", 0, 0, 10, &g->offset_V, NULL)) ||
          (rc = num(L, item, what, "amp_V", 0, 0, 10, &g->amp_V, NULL)) ||
          (rc = num(L, item, what, "freq_Hz", 0, 1e-3, 100, &g->freq_Hz, NULL)))
        return rc;
      if (have_sig || wgiven || get(L, item, "t", NULL))
        return FAIL(L, item, what, "metric lag_s is of the rotor speed: expected no signal:, window: or t:");
      m->n = 1;
      m->y = malloc(sizeof *m->y);
      if (!m->y) return FAIL(L, item, what, "out of memory");
      if ((rc = num(L, item, what, "target", 1, 0, 1e3, &m->y[0], NULL)) ||
          (rc = target_ok(L, get(L, item, "target", NULL), what, m->y[0], m->sigma)))
        return rc;
      m->off = c->nres;
      c->nres += 1;
      return HT_OK;
    }
    if (get(L, item, "column", NULL) || get(L, item, "stride", NULL))
      return FAIL(L, item, what, "column:/stride: belong to a series: expected them with series:");
    if (m->kind >= M_MEAN && !have_sig)
      return FAIL(L, item, what, "metric %s lacks 'signal': expected signal: NAME (e.g. fan_rpm)", t);
    if (m->kind < M_MEAN && (have_sig || wgiven))
      return FAIL(L, item, what, "metric %s is of the whole run: expected no signal: or window:", t);
    if ((m->kind == M_DELAY) != (get(L, item, "level", NULL) != NULL))
      return FAIL(L, m->kind == M_DELAY ? item : get(L, item, "level", NULL), what,
                  m->kind == M_DELAY ? "metric delay_s lacks 'level': expected level: X (the signal's "
                                       "value, e.g. 20 for fan_rpm)"
                                     : "level: belongs to metric delay_s: expected it only there");
    if (m->kind == M_DELAY) {
      if (wgiven || get(L, item, "t", NULL))
        return FAIL(L, item, what, "metric delay_s runs from the reach of the reference to the "
                    "signal's rise: expected no window: or t:");
      if ((rc = num(L, item, what, "level", 1, -INFINITY, INFINITY, &m->level, NULL))) return rc;
    } else if (m->kind == M_VALUE) {
      int tg = 0;
      if (wgiven) return FAIL(L, item, what, "metric value takes t: T, expected no window:");
      if ((rc = num(L, item, what, "t", 1, 0, dur, &m->t1, &tg))) return rc;
      m->t0 = m->t1;
    } else if (get(L, item, "t", NULL)) {
      return FAIL(L, item, what, "t: belongs to metric value: expected window: [t0, t1]");
    }
    m->n = 1;
    m->y = malloc(sizeof *m->y);
    if (!m->y) return FAIL(L, item, what, "out of memory");
    if ((rc = num(L, item, what, "target", 1, -INFINITY, INFINITY, &m->y[0], NULL))) return rc;
    if ((rc = target_ok(L, get(L, item, "target", NULL), what, m->y[0], m->sigma))) return rc;
    if (m->kind < M_MEAN || m->kind == M_DELAY) /* delay_s: the reach is known at the end */
      g->full = 1;
    else if (m->t1 > g->t_stop)
      g->t_stop = m->t1;
  } else {
    m->kind = M_SERIES;
    if (!have_sig) return FAIL(L, item, what, "series lacks 'signal': expected signal: NAME");
    if (get(L, item, "target", NULL) || get(L, item, "t", NULL))
      return FAIL(L, item, what, "a series is its own target: expected no target: or t:");
    char csv[512], col[64];
    snprintf(col, sizeof col, "%s", m->signal);
    if ((rc = str(L, item, what, "series", 1, csv, sizeof csv, NULL)) ||
        (rc = str(L, item, what, "column", 0, col, sizeof col, NULL)))
      return rc;
    relative(L->path, csv, m->source, sizeof m->source);
    double stride = 1;
    if ((rc = num(L, item, what, "stride", 0, 1, 1e9, &stride, NULL))) return rc;
    if (stride != floor(stride))
      return FAIL(L, get(L, item, "stride", NULL), what, "stride %g: expected a whole number", stride);
    if (!wgiven) m->t1 = dur;
    if ((rc = read_series(L, sk, m, m->source, col, (long)stride, wgiven, dur))) return rc;
    if (m->t[m->n - 1] > dur)
      return FAIL(L, sk, what, "'%s' runs to %g s, past the run (duration_s %g): expected window: "
                  "[t0, t1] with t1 <= duration_s", m->source, m->t[m->n - 1], dur);
    if (m->t[m->n - 1] > g->t_stop) g->t_stop = m->t[m->n - 1];
  }
  /* the signal must exist: a scratch world of the group's scenario is not
   * cheap enough here, so names are checked against the first run (fit.c) */
  m->sig_line = sigat ? (int)sigat->start_mark.line + 1 : 0;
  m->off = c->nres;
  c->nres += m->n;
  if (c->nres > HT_CALIB_MAX_SERIES)
    return FAIL(L, item, what, "more than %d residuals: expected fewer (stride: N)", HT_CALIB_MAX_SERIES);
  return HT_OK;
}

/*------------------------------------------------- scoped parameters */

/* A parameter with only: reaches the run groups of its measurements and no
 * other; there an unscoped parameter of the same key is pinned out (the
 * scoped one wins).  A group whose measurements are partly in the list would
 * need two values at once and is refused, as are two scoped parameters of
 * one key on one group. */
static int resolve_scopes(tl* L, const yaml_node_t* pv) {
  ht_calib* c = L->c;
  for (int j = 0; j < c->np; ++j) {
    cparam* q = &c->p[j];
    if (!q->scoped) continue;
    const yaml_node_t* at = NULL;
    for (yaml_node_pair_t* p = pv->data.mapping.pairs.start; p < pv->data.mapping.pairs.top; ++p) {
      const char* nm = ht_yaml_scalar(node(L, p->key));
      if (nm && !strcmp(nm, q->name)) at = get(L, node(L, p->value), "only", NULL);
    }
    /* in[g]: the group reaches a listed measurement; listed[k]: measurement k is listed */
    unsigned char* in = calloc((size_t)(c->ng + c->nm) + 1, 1);
    if (!in) return FAIL(L, at, q->name, "out of memory");
    unsigned char* listed = in + c->ng;
    char buf[sizeof q->only];
    snprintf(buf, sizeof buf, "%s", q->only);
    char* save = NULL;
    for (char* t = strtok_r(buf, " ", &save); t; t = strtok_r(NULL, " ", &save)) {
      int found = -1;
      for (int k = 0; k < c->nm && found < 0; ++k)
        if (!strcmp(c->m[k].name, t)) found = k;
      if (found < 0) {
        free(in);
        return FAIL(L, at, q->name, "only: no measurement named '%s': expected names from measurements:", t);
      }
      listed[found] = 1;
      in[c->m[found].group] = 1;
    }
    for (int k = 0; k < c->nm; ++k) {
      const meas* m = &c->m[k];
      if (!in[m->group] || listed[k]) continue;
      free(in);
      return FAIL(L, at, q->name, "only: '%s' shares its runs (same scenario and set:) with a listed "
                  "measurement but is not listed: expected all of that run's measurements or none", m->name);
    }
    for (int g = 0; g < c->ng; ++g) {
      if (!in[g]) {
        c->g[g].pin[j] = 1; /* out of scope: the run does not see it */
        continue;
      }
      for (int i = 0; i < c->np; ++i) {
        if (i == j || strcmp(c->p[i].key, q->key)) continue;
        if (c->p[i].scoped && !c->g[g].pin[i] && i < j) {
          free(in);
          return FAIL(L, at, q->name, "reaches a run that parameter '%s' (key %s) reaches too: "
                      "expected one parameter per key on a run", c->p[i].name, q->key);
        }
        if (!c->p[i].scoped) c->g[g].pin[i] = 1; /* the scoped one wins there */
      }
    }
    free(in);
  }
  return HT_OK;
}

/*------------------------------------------------------------- the file */

static int load_doc(tl* L, const yaml_node_t* root) {
  if (!root || root->type != YAML_MAPPING_NODE)
    return FAIL(L, root, NULL, "the file is %s: expected a mapping with parameters: and measurements:",
                root ? ht_yaml_kind(root) : "empty");
  int rc = check_fields(L, root, "targets", "name description parameters fixed options measurements");
  if (rc) return rc;
  const yaml_node_t* nv = get(L, root, "name", NULL);
  if (nv) {
    const char* t = ht_yaml_scalar(nv);
    if (!t) return FAIL(L, nv, "name", "got %s: expected a name", ht_yaml_kind(nv));
    if ((rc = name_ok(L, nv, "name", "targets name", t))) return rc;
  }
  const yaml_node_t* pv = get(L, root, "parameters", NULL);
  const yaml_node_t* mv = get(L, root, "measurements", NULL);
  if (!pv) return FAIL(L, root, "parameters", "missing: expected parameters: {KEY: {lo: L, hi: H}}");
  if (!mv) return FAIL(L, root, "measurements", "missing: expected measurements: [ ... ]");
  if ((rc = read_params(L, pv))) return rc;
  /* fixed: values chosen, not fitted: applied to every run before its set:,
   * and written into the overlay beside the fitted ones */
  L->fixed = get(L, root, "fixed", NULL);
  if (L->fixed) {
    char tmp[2048] = "";
    if ((rc = sets_of(L, L->fixed, "fixed", tmp, sizeof tmp))) return rc;
    ht_config* scratch = ht_config_create();
    if (!scratch) return FAIL(L, L->fixed, "fixed", "out of memory");
    rc = apply_sets(L, L->fixed, 0, scratch);
    ht_config_free(&scratch);
    if (rc) return rc;
    snprintf(L->c->fixed, sizeof L->c->fixed, "%s", tmp);
  }
  const yaml_node_t* ov = get(L, root, "options", NULL);
  if (ov) {
    if (ov->type != YAML_MAPPING_NODE)
      return FAIL(L, ov, "options", "got %s: expected {fd_step: H}", ht_yaml_kind(ov));
    if ((rc = check_fields(L, ov, "options", "fd_step")) ||
        (rc = num(L, ov, "options", "fd_step", 0, 1e-9, 0.5, &L->c->fd_step, NULL)))
      return rc;
  }
  if (mv->type != YAML_SEQUENCE_NODE)
    return FAIL(L, mv, "measurements", "got %s: expected a list of measurements", ht_yaml_kind(mv));
  int k = 0;
  for (yaml_node_item_t* it = mv->data.sequence.items.start; it < mv->data.sequence.items.top; ++it)
    if ((rc = read_measurement(L, node(L, *it), k++))) return rc;
  if (k == 0) return FAIL(L, mv, "measurements", "empty: expected at least one measurement");
  if ((rc = resolve_scopes(L, pv))) return rc;
  if (L->c->nres < L->c->np)
    return FAIL(L, mv, "measurements", "%d residuals for %d parameters: expected at least as many "
                "residuals as parameters", L->c->nres, L->c->np);
  return HT_OK;
}

int ht_calib_load(const char* path, ht_calib** out, char* err, size_t errlen) {
  if (err && errlen) err[0] = '\0';
  if (!path || !out) return HT_EINVAL;
  *out = NULL;
  ht_calib* c = calloc(1, sizeof *c);
  if (!c) return HT_ENOMEM;
  snprintf(c->path, sizeof c->path, "%s", path);
  c->fd_step = 1e-3;
  pthread_mutex_init(&c->mu, NULL);
  yaml_document_t doc;
  int rc = ht_yaml_load_file(path, &doc, err, errlen);
  if (rc != HT_OK) {
    ht_calib_free(&c);
    return rc;
  }
  tl L = {.path = path, .doc = &doc, .c = c, .err = err, .errlen = errlen};
  rc = load_doc(&L, yaml_document_get_root_node(&doc));
  yaml_document_delete(&doc);
  if (rc != HT_OK) {
    ht_calib_free(&c);
    return rc;
  }
  *out = c;
  return HT_OK;
}

void ht_calib_free(ht_calib** cp) {
  if (!cp || !*cp) return;
  ht_calib* c = *cp;
  for (int g = 0; g < c->ng; ++g) ht_config_free(&c->g[g].cfg);
  for (int k = 0; k < c->nm; ++k) free(c->m[k].t), free(c->m[k].y);
  free(c->g);
  free(c->m);
  free(c->r_init);
  free(c->r_final);
  free(c->corr);
  free(c->reach), free(c->gcost), free(c->gcpu), free(c->gruns);
  pthread_mutex_destroy(&c->mu);
  free(c);
  *cp = NULL;
}
