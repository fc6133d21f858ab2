/* io_replay.c -- the replay bench I/O backend: recorded sensor data from a CSV
 * file, for trying a controller offline.
 *
 * The file has a header line of column names; those that name ht_sensors
 * fields (t_s, T_engine_K, T_radiator_K, T_ambient_K, fan_rpm, pump_rpm,
 * coolant_kgs, p_fan_supply_Pa, ...) are read, others are ignored, lines
 * starting with '#' are skipped (so a bench log replays as it is).  t_s and
 * T_engine_K are required; a sensor column the file does not have reads NaN.
 * Every row has the header's number of fields; every field read is a whole,
 * finite number (or "nan": a period without a reading) inside the valid range
 * the register map gives its signal -- otherwise the file is refused at open,
 * naming file, line and column (docs/register-map.md, "Replay files").  A read at
 * time t returns the last row with t_s <= t (a step function; the first row
 * before it).  Commands are kept but go nowhere.  The whole file is read at
 * open; reads do not allocate.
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

/* the sensors of HT_SENSOR_LIST, in its order */
#define HT_COUNT(f, id, unit, doc) +1
enum { NF = 0 HT_SENSOR_LIST(HT_COUNT) };
#undef HT_COUNT
static const char* const k_fields[NF] = {
#define HT_NAME(f, id, unit, doc) #f,
    HT_SENSOR_LIST(HT_NAME)
#undef HT_NAME
};

typedef struct replay_io {
  double* v;          /* rows x NF values                                 */
  long rows;
  long cursor;        /* row of the last read                             */
  ht_actuators last;  /* last commands written                            */
  double t0_s;        /* opened at (ht_monotonic_s)                       */
  char err[256];
} replay_io;

static const ht_io_ops k_replay_ops;

static void to_sensors(const double* r, ht_sensors* s) {
  double* const f[NF] = {
#define HT_FIELD(fl, id, unit, doc) &s->fl,
      HT_SENSOR_LIST(HT_FIELD)
#undef HT_FIELD
  };
  for (int i = 0; i < NF; ++i) *f[i] = r[i];
}

static int replay_read(void* content, double t_s, ht_sensors* s) {
  replay_io* p = content;
  if (p->cursor > 0 && p->v[p->cursor * NF] > t_s) p->cursor = 0; /* time went back */
  /* a row counts as reached within rounding of its printed time */
  const double tol = 1e-9 * (fabs(t_s) > 1.0 ? fabs(t_s) : 1.0);
  while (p->cursor + 1 < p->rows && p->v[(p->cursor + 1) * NF] <= t_s + tol) p->cursor++;
  to_sensors(p->v + p->cursor * NF, s);
  return 0;
}

static int replay_write(void* content, double t_s, const ht_actuators* a) {
  replay_io* p = content;
  (void)t_s;
  p->last = *a;
  return 0;
}

static int replay_now(void* content, double* t) {
  const replay_io* p = content;
  *t = ht_monotonic_s() - p->t0_s;
  return 0;
}

static void replay_close(void* content) {
  replay_io* p = content;
  if (!p) return;
  free(p->v);
  free(p);
}

static void replay_status(void* content, ht_io_status* st) {
  const replay_io* p = content;
  st->errmsg = p->err;
}

/* Splits line at commas in place (empty fields kept); strips the line end.
 * Returns the number of fields (up to max). */
static int split_fields(char* line, char** f, int max) {
  line[strcspn(line, "\r\n")] = '\0';
  int nf = 0;
  for (char* p = line;; ++p) {
    if (nf < max) f[nf] = p;
    ++nf;
    p = strchr(p, ',');
    if (!p) break;
    *p = '\0';
  }
  return nf;
}

/* A field as a number: the whole field, finite, or the word nan (a period
 * without a reading in a bench log).  0 ok, -1 not a number. */
static int field_number(const char* t, double* out) {
  while (*t == ' ' || *t == '\t') ++t;
  if (!*t) return -1;
  char* end = NULL;
  errno = 0;
  const double v = strtod(t, &end);
  while (*end == ' ' || *end == '\t') ++end;
  if (end == t || *end) return -1;
  if (isnan(v)) {
    if (strncasecmp(t, "nan", 3) != 0 || (t[3] && t[3] != ' ' && t[3] != '\t')) return -1;
  } else if (!isfinite(v) || (errno == ERANGE && fabs(v) > 1)) {
    return -1;
  }
  *out = v;
  return 0;
}

static const ht_io_ops k_replay_ops = {.read_sensors = replay_read,
                                       .write_actuators = replay_write,
                                       .now = replay_now,
                                       .close = replay_close,
                                       .status = replay_status};

int ht_replay_open_(const char* path, const ht_regmap* map, ht_io* io, char* err, size_t n) {
  char why[1024];
  FILE* f = ht_input_open(path, "a replay log", HT_INPUT_MAX_CSV, why, sizeof why);
  if (!f) {
    snprintf(err, n, "io 'replay:%s': %s", path, why);
    return HT_EFILE;
  }
  ht_regmap defmap;
  if (!map) {
    ht_regmap_default(&defmap);
    map = &defmap;
  }
  enum { MAXCOL = 512 };
  replay_io* p = calloc(1, sizeof *p);
  char* line = NULL;
  size_t line_cap = 0;
  ssize_t got;
  char** fld = malloc(sizeof *fld * MAXCOL);
  int col[MAXCOL]; /* field index per CSV column, or -1 */
  int ncol = 0, rc = HT_OK;
  long cap = 0, lineno = 0;
  if (!p || !fld) {
    rc = HT_ENOMEM;
    goto done;
  }
  while ((got = ht_input_getline(f, path, &line, &line_cap, &lineno, err, n)) != 0) {
    if (got < 0) {
      rc = HT_EPARSE;
      goto done;
    }
    if (line[0] == '#' || line[0] == '\n' || line[0] == '\r') continue;
    const int nf = split_fields(line, fld, MAXCOL);
    if (nf > MAXCOL) {
      snprintf(err, n, "%s:%ld: %d columns, at most %d", path, lineno, nf, MAXCOL);
      rc = HT_EPARSE;
      goto done;
    }
    if (ncol == 0) { /* header */
      int seen[NF] = {0};
      for (int c = 0; c < nf; ++c) {
        col[c] = -1;
        for (int i = 0; i < NF; ++i)
          if (strcmp(fld[c], k_fields[i]) == 0) col[c] = i;
        if (col[c] >= 0 && seen[col[c]]++) {
          snprintf(err, n, "%s:%ld: column %d: %s appears twice in the header", path, lineno, c + 1,
                   fld[c]);
          rc = HT_EPARSE;
          goto done;
        }
      }
      ncol = nf;
      for (int i = 0; i < 2 && !rc; ++i) /* t_s and T_engine_K */
        if (!seen[i]) {
          snprintf(err, n, "%s:%ld: the header has no %s column", path, lineno, k_fields[i]);
          rc = HT_EPARSE;
        }
      if (rc) goto done;
      continue;
    }
    if (nf != ncol) {
      snprintf(err, n, "%s:%ld: %d fields, the header has %d columns", path, lineno, nf, ncol);
      rc = HT_EPARSE;
      goto done;
    }
    if (p->rows == cap) {
      cap = cap ? 2 * cap : 1024;
      double* nv = realloc(p->v, sizeof(double) * NF * (size_t)cap);
      if (!nv) {
        rc = HT_ENOMEM;
        goto done;
      }
      p->v = nv;
    }
    double* r = p->v + p->rows * NF;
    for (int i = 0; i < NF; ++i) r[i] = NAN; /* a column the file does not have: no reading */
    for (int c = 0; c < ncol; ++c) {
      if (col[c] < 0) continue;
      const int sig = col[c]; /* k_fields are the first NF register-map sensors */
      const char* name = k_fields[sig];
      double v;
      if (field_number(fld[c], &v)) {
        snprintf(err, n, "%s:%ld: column %d (%s): '%s' is not a finite number", path, lineno, c + 1,
                 name, fld[c]);
        rc = HT_EPARSE;
        goto done;
      }
      const ht_reg_entry* e = &map->e[sig];
      const int bad = sig == 0 ? !isfinite(v) || v < 0
                               : e->present && !isnan(v) && (v < e->lo || v > e->hi);
      if (bad) {
        if (sig == 0)
          snprintf(err, n, "%s:%ld: column %d (t_s): '%s': expected a finite time >= 0", path, lineno,
                   c + 1, fld[c]);
        else
          snprintf(err, n, "%s:%ld: column %d (%s): %s is outside the valid range [%g, %g] of the "
                           "register map (%s)", path, lineno, c + 1, name, fld[c], e->lo, e->hi,
                   map->source);
        rc = HT_EPARSE;
        goto done;
      }
      r[sig] = v;
    }
    if (p->rows > 0 && r[0] < r[-NF]) {
      snprintf(err, n, "%s:%ld: t_s goes back in time", path, lineno);
      rc = HT_EPARSE;
      goto done;
    }
    p->rows++;
  }
  if (ncol == 0) {
    snprintf(err, n, "%s: no header line", path);
    rc = HT_EPARSE;
  } else if (p->rows == 0) {
    snprintf(err, n, "%s: no data rows", path);
    rc = HT_EPARSE;
  }
done:
  fclose(f);
  free(line);
  free(fld);
  if (rc) {
    if (rc == HT_ENOMEM) snprintf(err, n, "io 'replay:%s': out of memory", path);
    replay_close(p);
    return rc;
  }
  p->t0_s = ht_monotonic_s();
  io->content = p;
  io->ops = &k_replay_ops;
  return HT_OK;
}
