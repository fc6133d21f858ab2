/* io_replay.c -- the replay bench I/O backend: recorded sensor data from a CSV
 * file, for trying a controller offline.
 *
 * The file has a header line of column names; those that name ht_sensors
 * fields (t_s, T_engine_K, T_radiator_K, T_ambient_K, fan_rpm, pump_rpm,
 * coolant_kgs, p_fan_supply_Pa, ...) are read, others are ignored, lines
 * starting with '#' are skipped (so a bench log replays as it is).  A read at
 * time t returns the last row with t_s <= t (a step function; the first row
 * before it).  Commands are kept but go nowhere.  The whole file is read at
 * open; reads do not allocate.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

enum { NF = 11 };
static const char* const k_fields[NF] = {
    "t_s",        "T_engine_K",  "T_radiator_K",    "T_ambient_K",     "fan_rpm",        "pump_rpm",
    "coolant_kgs", "p_fan_supply_Pa", "p_fan_return_Pa", "p_pump_supply_Pa", "p_pump_return_Pa"};

typedef struct replay_io {
  double* v;          /* rows x NF values                                 */
  long rows;
  long cursor;        /* row of the last read                             */
  ht_actuators last;  /* last commands written                            */
  struct timespec t0;
  char err[256];
} replay_io;

static const ht_io_ops k_replay_ops;

static void to_sensors(const double* r, ht_sensors* s) {
  double* const f[NF] = {&s->t_s,         &s->T_engine_K,      &s->T_radiator_K,
                         &s->T_ambient_K, &s->fan_rpm,         &s->pump_rpm,
                         &s->coolant_kgs, &s->p_fan_supply_Pa, &s->p_fan_return_Pa,
                         &s->p_pump_supply_Pa, &s->p_pump_return_Pa};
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
  struct timespec n;
  clock_gettime(CLOCK_MONOTONIC, &n);
  *t = (double)(n.tv_sec - p->t0.tv_sec) + 1e-9 * (double)(n.tv_nsec - p->t0.tv_nsec);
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

static const ht_io_ops k_replay_ops = {replay_read, replay_write, replay_now, replay_close,
                                       replay_status, NULL};

int ht_replay_open_(const char* path, ht_io* io, char* err, size_t n) {
  FILE* f = fopen(path, "r");
  if (!f) {
    snprintf(err, n, "io 'replay:%s': cannot open the file", path);
    return HT_EFILE;
  }
  replay_io* p = calloc(1, sizeof *p);
  char* line = malloc(65536);
  int col[512]; /* field index per CSV column, or -1 */
  int ncol = 0, have_t = 0, rc = HT_OK;
  long cap = 0, lineno = 0;
  if (!p || !line) {
    rc = HT_ENOMEM;
    goto done;
  }
  while (fgets(line, 65536, f)) {
    ++lineno;
    if (line[0] == '#' || line[0] == '\n' || line[0] == '\r') continue;
    char* save = NULL;
    if (ncol == 0) { /* header */
      for (char* t = strtok_r(line, ",\r\n", &save); t && ncol < 512; t = strtok_r(NULL, ",\r\n", &save)) {
        col[ncol] = -1;
        for (int i = 0; i < NF; ++i)
          if (strcmp(t, k_fields[i]) == 0) col[ncol] = i;
        if (col[ncol] == 0) have_t = 1;
        ++ncol;
      }
      if (!have_t) {
        snprintf(err, n, "io 'replay:%s': line %ld: the header has no t_s column", path, lineno);
        rc = HT_EPARSE;
        goto done;
      }
      continue;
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
    memset(r, 0, sizeof(double) * NF);
    int c = 0;
    for (char* t = strtok_r(line, ",\r\n", &save); t && c < ncol; t = strtok_r(NULL, ",\r\n", &save), ++c) {
      if (col[c] < 0) continue;
      char* end = NULL;
      const double v = strtod(t, &end);
      if (end == t) {
        snprintf(err, n, "io 'replay:%s': line %ld: column %s: '%s' is not a number", path, lineno,
                 k_fields[col[c]], t);
        rc = HT_EPARSE;
        goto done;
      }
      r[col[c]] = v;
    }
    if (p->rows > 0 && r[0] < r[-NF]) {
      snprintf(err, n, "io 'replay:%s': line %ld: t_s goes back in time", path, lineno);
      rc = HT_EPARSE;
      goto done;
    }
    p->rows++;
  }
  if (p->rows == 0) {
    snprintf(err, n, "io 'replay:%s': no data rows", path);
    rc = HT_EPARSE;
  }
done:
  fclose(f);
  free(line);
  if (rc) {
    if (rc == HT_ENOMEM) snprintf(err, n, "io 'replay:%s': out of memory", path);
    replay_close(p);
    return rc;
  }
  clock_gettime(CLOCK_MONOTONIC, &p->t0);
  io->content = p;
  io->ops = &k_replay_ops;
  return HT_OK;
}
