/* io_modbus.c -- the Modbus/TCP bench I/O backend (libmodbus client) and
 * ht_io_open, which picks a backend from a URI.
 *
 * One read of the sensor block (input registers, split into requests of at
 * most 125) per sample, one write of the command block (holding registers,
 * the sequence number included) per sample.  Buffers are sized at open: the
 * per-sample calls do not allocate.  A failed request closes the link when
 * the socket is gone; the next read retries the connection with a delay that
 * doubles from backoff_min_s to backoff_max_s.  A read timeout flushes the
 * socket and keeps the link.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#ifdef HT_HAVE_MODBUS
#include <modbus.h>
#endif

/* io_replay.c */
int ht_replay_open_(const char* path, ht_io* io, char* err, size_t errlen);


void ht_io_options_default(ht_io_options* o) {
  memset(o, 0, sizeof *o);
  o->timeout_s = 0.5;
  o->backoff_min_s = 0.05;
  o->backoff_max_s = 2.0;
}

static double mono_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

#ifdef HT_HAVE_MODBUS

typedef struct mb_io {
  modbus_t* ctx;          /* libmodbus context (TCP client)                    */
  char host[128];
  int port;
  ht_regmap map;
  double timeout_s, backoff_min_s, backoff_max_s;
  uint16_t* in;           /* input-register image, by address                  */
  uint16_t* hold;         /* holding-register image, by address                */
  int in_lo, in_hi;       /* sensor block [in_lo, in_hi)                        */
  int cmd_lo, cmd_hi;     /* command block [cmd_lo, cmd_hi)                     */
  uint32_t seq;           /* last sequence number written                      */
  int lockstep;           /* seq advances on requested writes only             */
  int step_requested;     /* the next write is a step request                  */
  int seq_started;        /* seq follows the bench's step counter from the first read */
  int link_down;          /* the socket is closed                              */
  double next_retry_s;    /* monotonic time of the next connection attempt      */
  double backoff_s;       /* current delay                                      */
  double t0_s;            /* monotonic time at open                             */
  long step;              /* bench step counter from the last read (-1)         */
  int status;             /* bench status bits (-1)                             */
  int range_fault;        /* last read had a sensor out of range                */
  const char* range_name;
  char err[512];
} mb_io;

static const ht_io_ops k_mb_ops;

static int lost_errno(int e) {
  return e == ECONNRESET || e == EPIPE || e == EBADF || e == ENOTCONN || e == ECONNREFUSED ||
         e == ECONNABORTED || e == ENETUNREACH || e == EHOSTUNREACH;
}

static void drop_link(mb_io* m, const char* what, int e) {
  snprintf(m->err, sizeof m->err, "lost the link to %s:%d (%s: %s)", m->host, m->port, what,
           modbus_strerror(e));
  modbus_close(m->ctx);
  m->link_down = 1;
  m->backoff_s = m->backoff_min_s;
  m->next_retry_s = mono_s() + m->backoff_s;
}

static int try_connect(mb_io* m) {
  if (modbus_connect(m->ctx) == 0) {
    m->link_down = 0;
    m->backoff_s = m->backoff_min_s;
    return 0;
  }
  const int e = errno;
  modbus_close(m->ctx);
  snprintf(m->err, sizeof m->err, "cannot connect to %s:%d: %s (next try in %.2f s)", m->host,
           m->port, modbus_strerror(e), m->backoff_s);
  m->next_retry_s = mono_s() + m->backoff_s;
  m->backoff_s = fmin(2.0 * m->backoff_s, m->backoff_max_s);
  m->link_down = 1;
  return -1;
}

/* A request failed: a timeout keeps the link, anything else drops it. */
static int request_failed(mb_io* m, const char* what) {
  const int e = errno;
  if (e == ETIMEDOUT) {
    snprintf(m->err, sizeof m->err, "%s timed out after %.3f s", what, m->timeout_s);
    modbus_flush(m->ctx);
    return HT_EIO;
  }
  if (lost_errno(e) || e == 0)
    drop_link(m, what, e);
  else {
    /* a protocol error (bad data, exception) leaves the stream uncertain */
    snprintf(m->err, sizeof m->err, "%s failed: %s", what, modbus_strerror(e));
    modbus_flush(m->ctx);
  }
  return HT_EIO;
}

static int mb_read(void* content, double t_s, ht_sensors* s) {
  mb_io* m = content;
  (void)t_s;
  m->range_fault = 0;
  m->range_name = NULL;
  if (m->link_down) {
    if (mono_s() < m->next_retry_s) return HT_EIO; /* m->err still says why */
    if (try_connect(m)) return HT_EIO;
  }
  for (int a = m->in_lo; a < m->in_hi; a += 125) {
    const int n = m->in_hi - a < 125 ? m->in_hi - a : 125;
    if (modbus_read_input_registers(m->ctx, a, n, m->in + a) != n)
      return request_failed(m, "reading the sensors");
  }
  double* const field[HT_RS_NSENSORS] = {
      &s->t_s,          &s->T_engine_K,      &s->T_radiator_K,   &s->T_ambient_K,
      &s->fan_rpm,      &s->pump_rpm,        &s->coolant_kgs,    &s->p_fan_supply_Pa,
      &s->p_fan_return_Pa, &s->p_pump_supply_Pa, &s->p_pump_return_Pa, NULL, NULL};
  memset(s, 0, sizeof *s);
  for (int sig = 0; sig < HT_RS_NSENSORS; ++sig) {
    if (!m->map.e[sig].present) continue;
    int ok = 1;
    const double v = ht_regmap_decode(&m->map, sig, m->in, &ok);
    if (field[sig]) *field[sig] = ok ? v : NAN;
    if (!ok && !m->range_fault) {
      m->range_fault = 1;
      m->range_name = ht_reg_signal_name(sig);
    }
  }
  m->step = m->map.e[HT_RS_STEP].present ? (long)ht_regmap_decode(&m->map, HT_RS_STEP, m->in, NULL) : -1;
  m->status = m->map.e[HT_RS_STATUS].present ? (int)ht_regmap_decode(&m->map, HT_RS_STATUS, m->in, NULL) : -1;
  if (!m->seq_started) {
    m->seq = m->step >= 0 ? (uint32_t)m->step : 0;
    m->seq_started = 1;
  }
  return 0;
}

static int mb_write(void* content, double t_s, const ht_actuators* a) {
  mb_io* m = content;
  (void)t_s;
  if (m->link_down) return HT_EIO;
  const ht_regmap* map = &m->map;
  ht_regmap_encode(map, HT_RC_U_FAN, a->u_fan_V, m->hold);
  ht_regmap_encode(map, HT_RC_U_PUMP, a->u_pump_V, m->hold);
  ht_regmap_encode(map, HT_RC_Q_HEATER, a->Q_heater_W, m->hold);
  const int bits = (a->poppet[0] ? 1 : 0) | (a->poppet[1] ? 2 : 0) | (a->poppet[2] ? 4 : 0) |
                   (a->poppet[3] ? 8 : 0);
  ht_regmap_encode(map, HT_RC_POPPETS, bits, m->hold);
  ht_regmap_encode(map, HT_RC_DUTY_FAN, a->duty_fan, m->hold);
  ht_regmap_encode(map, HT_RC_DUTY_PUMP, a->duty_pump, m->hold);
  /* the sequence number is a heartbeat on every write; in lock-step it
   * advances on step requests only (the bench steps while it is ahead) */
  if (!m->lockstep || m->step_requested) m->seq++;
  m->step_requested = 0;
  ht_regmap_encode(map, HT_RC_SEQ, (double)m->seq, m->hold);
  const int n = m->cmd_hi - m->cmd_lo;
  if (n > 0 && modbus_write_registers(m->ctx, m->cmd_lo, n, m->hold + m->cmd_lo) != n)
    return request_failed(m, "writing the commands");
  return 0;
}

static int mb_now(void* content, double* t) {
  const mb_io* m = content;
  *t = mono_s() - m->t0_s;
  return 0;
}

static void mb_close(void* content) {
  mb_io* m = content;
  if (!m) return;
  if (m->ctx) {
    modbus_close(m->ctx);
    modbus_free(m->ctx);
  }
  free(m->in);
  free(m->hold);
  free(m);
}

static void mb_status(void* content, ht_io_status* st) {
  const mb_io* m = content;
  st->link_down = m->link_down;
  st->range_fault = m->range_fault ? m->range_name : NULL;
  st->bench_step = m->step;
  st->bench_status = m->status;
  st->errmsg = m->err;
}

static int mb_request_step(void* content) {
  mb_io* m = content;
  m->lockstep = 1;
  m->step_requested = 1;
  return 0;
}

static const ht_io_ops k_mb_ops = {mb_read, mb_write, mb_now, mb_close, mb_status, mb_request_step};

static int parse_hostport(const char* s, char* host, size_t hn, int* port) {
  const char* colon = strrchr(s, ':');
  if (!colon || colon == s || (size_t)(colon - s) >= hn) return -1;
  char* end = NULL;
  const long p = strtol(colon + 1, &end, 10);
  if (end == colon + 1 || *end || p < 1 || p > 65535) return -1;
  memcpy(host, s, (size_t)(colon - s));
  host[colon - s] = '\0';
  *port = (int)p;
  return 0;
}

static int modbus_open(const char* hostport, const ht_io_options* o, ht_io* io, char* err, size_t n) {
  ht_io_options def;
  if (!o) {
    ht_io_options_default(&def);
    o = &def;
  }
  mb_io* m = calloc(1, sizeof *m);
  if (!m) return HT_ENOMEM;
  if (parse_hostport(hostport, m->host, sizeof m->host, &m->port)) {
    snprintf(err, n, "io 'modbus-tcp://%s': expected modbus-tcp://HOST:PORT with a port 1-65535", hostport);
    free(m);
    return HT_EINVAL;
  }
  if (o->map)
    m->map = *o->map;
  else
    ht_regmap_default(&m->map);
  int rc = ht_regmap_check(&m->map, err, n);
  if (rc) {
    free(m);
    return rc;
  }
  m->timeout_s = o->timeout_s > 0 ? o->timeout_s : 0.5;
  m->backoff_min_s = o->backoff_min_s > 0 ? o->backoff_min_s : 0.05;
  m->backoff_max_s = o->backoff_max_s > 0 ? o->backoff_max_s : 2.0;
  m->backoff_s = m->backoff_min_s;
  m->step = -1;
  m->status = -1;
  m->in_lo = m->cmd_lo = 1 << 30;
  m->in_hi = m->cmd_hi = 0;
  for (int s = 0; s < HT_REG_NSIGNALS; ++s) {
    const ht_reg_entry* e = &m->map.e[s];
    if (!e->present || s == HT_RC_INJECT) continue;
    const int w = e->type >= HT_REG_U32 ? 2 : 1;
    int* lo = s < HT_RS_NSENSORS ? &m->in_lo : &m->cmd_lo;
    int* hi = s < HT_RS_NSENSORS ? &m->in_hi : &m->cmd_hi;
    if (e->addr < *lo) *lo = e->addr;
    if (e->addr + w > *hi) *hi = e->addr + w;
  }
  if (m->cmd_hi - m->cmd_lo > 123) {
    snprintf(err, n, "register map %s: the command block %d..%d is longer than one Modbus write (123)",
             m->map.source, m->cmd_lo, m->cmd_hi - 1);
    free(m);
    return HT_EINVAL;
  }
  m->in = calloc((size_t)ht_regmap_table_size(&m->map, HT_REG_INPUT) + 1, sizeof *m->in);
  m->hold = calloc((size_t)ht_regmap_table_size(&m->map, HT_REG_HOLDING) + 1, sizeof *m->hold);
  m->ctx = modbus_new_tcp(m->host, m->port);
  if (!m->in || !m->hold || !m->ctx) {
    snprintf(err, n, "io 'modbus-tcp://%s': cannot create the Modbus context: %s", hostport,
             modbus_strerror(errno));
    mb_close(m);
    return HT_ENOMEM;
  }
  const double to = m->timeout_s;
  modbus_set_response_timeout(m->ctx, (uint32_t)to, (uint32_t)((to - floor(to)) * 1e6));
  if (modbus_connect(m->ctx) != 0) {
    snprintf(err, n, "io 'modbus-tcp://%s': cannot connect: %s", hostport, modbus_strerror(errno));
    mb_close(m);
    return HT_EIO;
  }
  m->t0_s = mono_s();
  io->content = m;
  io->ops = &k_mb_ops;
  return HT_OK;
}

#else /* no libmodbus */

static int modbus_open(const char* hostport, const ht_io_options* o, ht_io* io, char* err, size_t n) {
  (void)o;
  (void)io;
  snprintf(err, n, "io 'modbus-tcp://%s': this build has no libmodbus", hostport);
  return HT_EINVAL;
}
#endif

int ht_io_open(const char* uri, const ht_io_options* o, ht_io* io, char* err, size_t n) {
  if (!uri || !io) return HT_EINVAL;
  io->content = NULL;
  io->ops = NULL;
  if (strncmp(uri, "modbus-tcp://", 13) == 0) return modbus_open(uri + 13, o, io, err, n);
  if (strncmp(uri, "replay:", 7) == 0) return ht_replay_open_(uri + 7, io, err, n);
  if (strcmp(uri, "sim") == 0) {
    snprintf(err, n, "io 'sim': the simulated plant is the default of 'hydrotherm run'; "
                     "bench needs modbus-tcp://HOST:PORT or replay:FILE.csv");
    return HT_EINVAL;
  }
  snprintf(err, n, "io '%s': expected modbus-tcp://HOST:PORT or replay:FILE.csv", uri);
  return HT_EINVAL;
}

void ht_io_close(ht_io* io) {
  if (!io) return;
  if (io->ops && io->ops->close) io->ops->close(io->content);
  io->content = NULL;
  io->ops = NULL;
}

void ht_io_get_status(const ht_io* io, ht_io_status* st) {
  st->link_down = 0;
  st->range_fault = NULL;
  st->bench_step = -1;
  st->bench_status = -1;
  st->errmsg = "";
  if (io && io->ops && io->ops->status) io->ops->status(io->content, st);
  if (!st->errmsg) st->errmsg = "";
}

/* The accessors below read the status op (kept for callers of the 0.1 API). */
const char* ht_io_errmsg(const ht_io* io) {
  ht_io_status st;
  ht_io_get_status(io, &st);
  return st.errmsg;
}

int ht_io_range_fault(const ht_io* io, const char** name) {
  ht_io_status st;
  ht_io_get_status(io, &st);
  if (!st.range_fault) return 0;
  if (name) *name = st.range_fault;
  return 1;
}

int ht_io_link_down(const ht_io* io) {
  ht_io_status st;
  ht_io_get_status(io, &st);
  return st.link_down;
}

long ht_io_bench_step(const ht_io* io) {
  ht_io_status st;
  ht_io_get_status(io, &st);
  return st.bench_step;
}

int ht_io_bench_status(const ht_io* io) {
  ht_io_status st;
  ht_io_get_status(io, &st);
  return st.bench_status;
}
