/* io_modbus.c -- the Modbus/TCP bench I/O backend (a libmodbus client) and
 * ht_io_open, which picks a backend from a URI.
 *
 * One read of the sensor block (input registers, split into requests of at
 * most 125) per sample, one write of the command block (holding registers,
 * the sequence number included) per sample.  Buffers are sized at open: the
 * per-sample calls do not allocate.
 *
 * libmodbus (a TCP context from modbus_new_tcp_pi) connects, reconnects and
 * carries every request.  Its high-level calls accept some malformed answers
 * (libmodbus 3.1.6 takes an MBAP length of 65535, or an FC16 echo naming
 * another address), so each request goes out with modbus_send_raw_request and
 * its answer comes back raw from modbus_receive_confirmation, and this file
 * checks the answer whole before it is used: the MBAP header (transaction id,
 * protocol 0, unit id, a length that is that of the answer received), the
 * function code, the byte count, the echo of a write (address and quantity).
 * A malformed answer is a fault and closes the link (the stream cannot be
 * trusted after it); so is bench time that goes backwards.  An exception
 * answer is a fault and keeps the link.  A timeout is a fault; the connection
 * is closed and opened again at once (libmodbus sends every raw request with
 * transaction id 0, so a late answer on the old connection could not be told
 * from the next one), and the link stays up if that succeeds.  A lost link is
 * retried by the next read with a delay that doubles from backoff_min_s to
 * backoff_max_s.  The host is resolved with getaddrinfo at open (names,
 * [IPv6]); a name that does not resolve is bad input.  A bench whose status
 * says its watchdog has tripped is reset at the first read of a run (a trip
 * left by an earlier controller) and is a fault after that.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm.h"

#include <errno.h>
#include <math.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

#ifdef HT_HAVE_MODBUS
#include <modbus.h>
#endif

/* io_replay.c */
int ht_replay_open_(const char* path, const ht_regmap* map, ht_io* io, char* err, size_t errlen);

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

/* HOST:PORT or [IPV6]:PORT */
static int parse_hostport(const char* s, char* host, size_t hn, int* port) {
  const char* colon;
  const char* h = s;
  size_t len;
  if (s[0] == '[') {
    const char* close = strchr(s, ']');
    if (!close || close[1] != ':') return -1;
    h = s + 1;
    len = (size_t)(close - h);
    colon = close + 1;
  } else {
    colon = strrchr(s, ':');
    if (!colon) return -1;
    len = (size_t)(colon - s);
    if (memchr(s, ':', len)) return -1; /* IPv6 without brackets */
  }
  if (len == 0 || len >= hn) return -1;
  char* end = NULL;
  const long p = strtol(colon + 1, &end, 10);
  if (end == colon + 1 || *end || p < 1 || p > 65535) return -1;
  memcpy(host, h, len);
  host[len] = '\0';
  *port = (int)p;
  return 0;
}

#ifdef HT_HAVE_MODBUS

/* The unit id of every request (libmodbus's MODBUS_TCP_SLAVE). */
enum { MB_UNIT = MODBUS_TCP_SLAVE };

typedef struct mb_io {
  modbus_t* ctx;          /* libmodbus TCP context (client)                    */
  char host[128];
  char port_s[8];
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
  double t_bench_last;    /* bench time of the last read (NAN: none)            */
  int wrote;              /* a command write has succeeded on this backend      */
  char err[512];
} mb_io;

static const ht_io_ops k_mb_ops;

/* Connects the context (libmodbus tries every address the host resolves to,
 * each within the response timeout).  0, or -1 with errno. */
static int mb_connect(mb_io* m) {
  if (modbus_connect(m->ctx) != 0) {
    const int e = errno;
    modbus_close(m->ctx);
    errno = e;
    return -1;
  }
  /* libmodbus sets TCP_NODELAY on IPv4 sockets only */
  const int one = 1;
  setsockopt(modbus_get_socket(m->ctx), IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return 0;
}

static void link_lost(mb_io* m) {
  modbus_close(m->ctx);
  m->link_down = 1;
  m->backoff_s = m->backoff_min_s;
  m->next_retry_s = mono_s() + m->backoff_s;
}

static void drop_link(mb_io* m, const char* what, int e) {
  snprintf(m->err, sizeof m->err, "lost the link to %s:%d (%s: %s)", m->host, m->port, what,
           e ? modbus_strerror(e) : "connection closed");
  link_lost(m);
}

static int try_connect(mb_io* m) {
  if (mb_connect(m) == 0) {
    m->link_down = 0;
    m->backoff_s = m->backoff_min_s;
    return 0;
  }
  const int e = errno;
  snprintf(m->err, sizeof m->err, "cannot connect to %s:%d: %s (next try in %.2f s)", m->host,
           m->port, modbus_strerror(e), m->backoff_s);
  m->next_retry_s = mono_s() + m->backoff_s;
  m->backoff_s = fmin(2.0 * m->backoff_s, m->backoff_max_s);
  m->link_down = 1;
  return -1;
}

static unsigned get16(const uint8_t* p) { return (unsigned)p[0] << 8 | p[1]; }
static void put16(uint8_t* p, unsigned v) {
  p[0] = (uint8_t)(v >> 8);
  p[1] = (uint8_t)v;
}

static const char* exception_name(int c) {
  switch (c) {
  case 1: return "illegal function";
  case 2: return "illegal data address";
  case 3: return "illegal data value";
  case 4: return "server device failure";
  case 6: return "server busy (another client controls the bench?)";
  default: return "exception";
  }
}

/* A malformed response: a fault, and the stream is closed. */
static int malformed(mb_io* m, const char* what, const char* why) {
  link_lost(m);
  snprintf(m->err, sizeof m->err, "malformed response from %s:%d (%s): %s; link closed", m->host,
           m->port, what, why);
  return HT_EIO;
}

/* One request/response through libmodbus.  pdu (pn bytes: function code and
 * data) is sent with modbus_send_raw_request; the answer, received with
 * modbus_receive_confirmation, is checked here.  For a read (function 03 or
 * 04) the byte count must be rbytes; the answer's PDU lands in rsp (rn bytes:
 * the length this request's answer has).  HT_OK or HT_EIO with m->err. */
static int transact(mb_io* m, const uint8_t* pdu, size_t pn, uint8_t* rsp, size_t rn, const char* what) {
  uint8_t raw[MODBUS_MAX_PDU_LENGTH + 1];
  raw[0] = MB_UNIT;
  memcpy(raw + 1, pdu, pn);
  if (modbus_send_raw_request(m->ctx, raw, (int)(pn + 1)) != (int)(7 + pn)) {
    drop_link(m, what, errno == EMBBADDATA ? EPIPE : errno);
    return HT_EIO;
  }
  uint8_t adu[MODBUS_TCP_MAX_ADU_LENGTH];
  const int len = modbus_receive_confirmation(m->ctx, adu);
  if (len < 0) {
    const int e = errno;
    if (e == EMBBADDATA) return malformed(m, what, "more data than a Modbus/TCP frame holds");
    if (e != ETIMEDOUT) {
      drop_link(m, what, e);
      return HT_EIO;
    }
    /* what came late, or half of it, must not be read as the next answer:
     * a new connection */
    modbus_close(m->ctx);
    if (mb_connect(m) == 0) {
      snprintf(m->err, sizeof m->err, "%s timed out after %.3f s", what, m->timeout_s);
    } else {
      const int ce = errno;
      link_lost(m);
      snprintf(m->err, sizeof m->err, "%s timed out after %.3f s; reconnecting to %s:%d failed: %s",
               what, m->timeout_s, m->host, m->port, modbus_strerror(ce));
    }
    return HT_EIO;
  }
  char why[160];
  /* libmodbus read the header, the function code and what the function
   * code and byte count say follows: at least 8 bytes */
  if (len < 8) return malformed(m, what, "a frame shorter than an MBAP header and a function code");
  const unsigned tid = get16(adu), proto = get16(adu + 2), mlen = get16(adu + 4), unit = adu[6];
  const uint8_t* body = adu + 7;
  const size_t bn = (size_t)len - 7;
  if (tid != 0) { /* the id libmodbus sends raw requests with */
    snprintf(why, sizeof why, "transaction id %u, expected 0", tid);
    return malformed(m, what, why);
  }
  if (proto != 0) {
    snprintf(why, sizeof why, "protocol id %u, expected 0", proto);
    return malformed(m, what, why);
  }
  if (unit != MB_UNIT) {
    snprintf(why, sizeof why, "unit id %u, expected %u", unit, (unsigned)MB_UNIT);
    return malformed(m, what, why);
  }
  if (body[0] == (pdu[0] | 0x80) && bn == 2 && mlen == 3) {
    snprintf(m->err, sizeof m->err, "%s: the bench answered exception %u (%s)", what, body[1],
             exception_name(body[1]));
    return HT_EIO;
  }
  if (body[0] != pdu[0]) {
    snprintf(why, sizeof why, "function code 0x%02x, expected 0x%02x", body[0], pdu[0]);
    return malformed(m, what, why);
  }
  if ((pdu[0] == 0x03 || pdu[0] == 0x04) && (bn < 2 || body[1] != rn - 2)) {
    snprintf(why, sizeof why, "byte count %u, expected %zu", bn < 2 ? 0u : body[1], rn - 2);
    return malformed(m, what, why);
  }
  if (mlen != bn + 1) {
    snprintf(why, sizeof why, "MBAP length %u, expected %zu for this answer", mlen, bn + 1);
    return malformed(m, what, why);
  }
  if (bn != rn) {
    snprintf(why, sizeof why, "%zu bytes of PDU, expected %zu", bn, rn);
    return malformed(m, what, why);
  }
  memcpy(rsp, body, rn);
  return HT_OK;
}

static int read_inputs(mb_io* m, int addr, int n) {
  uint8_t pdu[5], rsp[MODBUS_MAX_PDU_LENGTH];
  pdu[0] = 0x04;
  put16(pdu + 1, (unsigned)addr);
  put16(pdu + 3, (unsigned)n);
  if (transact(m, pdu, 5, rsp, 2 + 2 * (size_t)n, "reading the sensors")) return HT_EIO;
  for (int i = 0; i < n; ++i) m->in[addr + i] = (uint16_t)get16(rsp + 2 + 2 * i);
  return HT_OK;
}

static int write_holding(mb_io* m, int addr, int n) {
  uint8_t pdu[MODBUS_MAX_PDU_LENGTH], rsp[5];
  pdu[0] = 0x10;
  put16(pdu + 1, (unsigned)addr);
  put16(pdu + 3, (unsigned)n);
  pdu[5] = (uint8_t)(2 * n);
  for (int i = 0; i < n; ++i) put16(pdu + 6 + 2 * i, m->hold[addr + i]);
  const char* what = "writing the commands";
  if (transact(m, pdu, 6 + 2 * (size_t)n, rsp, 5, what)) return HT_EIO;
  if (get16(rsp + 1) != (unsigned)addr || get16(rsp + 3) != (unsigned)n) {
    char why[128];
    snprintf(why, sizeof why, "the write echo says address %u, %u registers; written: %d, %d",
             get16(rsp + 1), get16(rsp + 3), addr, n);
    return malformed(m, what, why);
  }
  return HT_OK;
}

/* Sets bit 15 of inject (the virtual bench's watchdog reset), keeping the
 * other bits as they are. */
static int reset_watchdog(mb_io* m) {
  const ht_reg_entry* e = &m->map.e[HT_RC_INJECT];
  if (e->type != HT_REG_U16 && e->type != HT_REG_S16) return HT_EINVAL;
  uint8_t pdu[5], rsp[5];
  pdu[0] = 0x03;
  put16(pdu + 1, (unsigned)e->addr);
  put16(pdu + 3, 1);
  const char* what = "resetting the bench's watchdog";
  if (transact(m, pdu, 5, rsp, 4, what)) return HT_EIO;
  const unsigned cur = get16(rsp + 2);
  pdu[0] = 0x06;
  put16(pdu + 3, (cur | HT_BENCH_INJECT_RESET) & 0xFFFFu);
  if (transact(m, pdu, 5, rsp, 5, what)) return HT_EIO;
  if (memcmp(rsp, pdu, 5) != 0) return malformed(m, what, "the write echo differs from the request");
  return HT_OK;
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
    if (read_inputs(m, a, n)) return HT_EIO;
  }
  double* const field[HT_RS_NSENSORS] = {
#define HT_RS_FIELD(f, id, unit, doc) &s->f,
      HT_SENSOR_LIST(HT_RS_FIELD)
#undef HT_RS_FIELD
      NULL, NULL}; /* step, status: not sensors */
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
  if (m->status >= 0 && (m->status & HT_BENCH_STATUS_WATCHDOG)) {
    /* a watchdog tripped before this run began (a previous controller left):
     * starting a run is the operator's reset; one that trips during the run
     * is a fault -- the bench holds its safe state whatever is written */
    if (!m->wrote && m->map.e[HT_RC_INJECT].present && reset_watchdog(m) == HT_OK) {
      m->status &= ~HT_BENCH_STATUS_WATCHDOG;
    } else {
      if (m->link_down) return HT_EIO;
      snprintf(m->err, sizeof m->err, "the bench's watchdog has tripped: it holds its safe state "
                                      "(status bit 0)");
      return HT_EIO;
    }
  }
  if (m->map.e[HT_RS_T_S].present) {
    const double tb = s->t_s, prev = m->t_bench_last;
    m->t_bench_last = tb;
    if (tb < prev) { /* NaN compares false */
      snprintf(m->err, sizeof m->err, "bench time went backwards: %.3f s after %.3f s", tb, prev);
      return HT_EIO;
    }
  }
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
  if (n > 0 && write_holding(m, m->cmd_lo, n)) return HT_EIO;
  m->wrote = 1;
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

static int modbus_open(const char* hostport, const ht_io_options* o, ht_io* io, char* err, size_t n) {
  ht_io_options def;
  if (!o) {
    ht_io_options_default(&def);
    o = &def;
  }
  mb_io* m = calloc(1, sizeof *m);
  if (!m) return HT_ENOMEM;
  m->t_bench_last = NAN;
  if (parse_hostport(hostport, m->host, sizeof m->host, &m->port)) {
    snprintf(err, n, "io 'modbus-tcp://%s': expected modbus-tcp://HOST:PORT or "
                     "modbus-tcp://[IPV6]:PORT with a port 1-65535", hostport);
    free(m);
    return HT_EINVAL;
  }
  snprintf(m->port_s, sizeof m->port_s, "%d", m->port);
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
  /* resolved here, as libmodbus will at each connect, so that a name that
   * does not resolve is bad input with its own message */
  struct addrinfo hints, *res = NULL;
  memset(&hints, 0, sizeof hints);
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV | AI_ADDRCONFIG;
  const int gr = getaddrinfo(m->host, m->port_s, &hints, &res);
  if (gr) {
    snprintf(err, n, "io 'modbus-tcp://%s': host '%s' does not resolve: %s", hostport, m->host,
             gai_strerror(gr));
    free(m);
    return HT_EINVAL;
  }
  freeaddrinfo(res);
  m->in = calloc((size_t)ht_regmap_table_size(&m->map, HT_REG_INPUT) + 1, sizeof *m->in);
  m->hold = calloc((size_t)ht_regmap_table_size(&m->map, HT_REG_HOLDING) + 1, sizeof *m->hold);
  m->ctx = modbus_new_tcp_pi(m->host, m->port_s);
  if (!m->in || !m->hold || !m->ctx) {
    snprintf(err, n, "io 'modbus-tcp://%s': cannot create the Modbus context: %s", hostport,
             modbus_strerror(errno));
    mb_close(m);
    return HT_ENOMEM;
  }
  /* the whole answer within timeout_s (no separate per-byte timeout) */
  const double to = m->timeout_s;
  modbus_set_response_timeout(m->ctx, (uint32_t)to, (uint32_t)((to - floor(to)) * 1e6));
  modbus_set_byte_timeout(m->ctx, 0, 0);
  modbus_set_error_recovery(m->ctx, MODBUS_ERROR_RECOVERY_NONE);
  if (mb_connect(m) != 0) {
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
  char host[128];
  int port = 0;
  if (parse_hostport(hostport, host, sizeof host, &port)) {
    snprintf(err, n, "io 'modbus-tcp://%s': expected modbus-tcp://HOST:PORT or "
                     "modbus-tcp://[IPV6]:PORT with a port 1-65535", hostport);
    return HT_EINVAL;
  }
  snprintf(err, n, "io 'modbus-tcp://%s': this build has no libmodbus (the Modbus backend is not built)",
           hostport);
  return HT_EINVAL;
}
#endif

int ht_io_open(const char* uri, const ht_io_options* o, ht_io* io, char* err, size_t n) {
  if (!uri || !io) return HT_EINVAL;
  io->content = NULL;
  io->ops = NULL;
  if (strncmp(uri, "modbus-tcp://", 13) == 0) return modbus_open(uri + 13, o, io, err, n);
  if (strncmp(uri, "replay:", 7) == 0) return ht_replay_open_(uri + 7, o ? o->map : NULL, io, err, n);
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
