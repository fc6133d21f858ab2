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
 * backoff_max_s.  The response timeout covers a whole answer (libmodbus waits
 * for the rest of it within what is left; no byte timeout); sends and
 * connects are bounded by it too.  ht_io_write_confirmed writes a command set
 * and reads the command block back (FC03), with one retry on a new connection,
 * within a time budget: how the bench loop confirms its safe state.  The
 * address goes through ht_net_addr_parse (below: dotted-decimal IPv4 only,
 * [IPv6], IPv4-mapped used as IPv4); a host name is resolved with getaddrinfo
 * at open, and one that does not resolve is bad input.  A bench whose status
 * says its watchdog has tripped is reset at the first read of a run (a trip
 * left by an earlier controller) and is a fault after that.
 */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE /* inet_aton: to refuse what it would take */
#include "hydrotherm/hydrotherm_bench.h"

#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>

#ifdef HT_HAVE_MODBUS
#include <modbus.h>

#include "regmap_rule.h"
#endif

/* io_replay.c */
int ht_replay_open_(const char* path, const ht_regmap* map, ht_io* io, char* err, size_t errlen);

void ht_io_options_default(ht_io_options* o) {
  memset(o, 0, sizeof *o);
  o->timeout_s = 0.5;
  o->backoff_min_s = 0.05;
  o->backoff_max_s = 2.0;
}

/*------------------------------------------------------------ addresses
 * The one parser of network addresses: `--io modbus-tcp://HOST:PORT` and
 * `virtual-bench --listen [HOST:]PORT` (ht_net_addr_parse, hydrotherm_bench.h).
 * An IPv4 address is four decimal numbers 0-255 without leading zeros; what
 * inet_aton would also take (0127.0.0.1 as octal, 0x7f.0.0.1, 127.1,
 * 2130706433) is refused, never reinterpreted.  An IPv6 address goes in
 * brackets; an IPv4-mapped one ([::ffff:127.0.0.1]) is used as the IPv4
 * address it maps.  Anything else must be a host name (letters, digits, '-'
 * and '.'), resolved by the caller. */

static int dotted_quad(const char* h, size_t len) {
  int parts = 0;
  size_t i = 0;
  while (i < len) {
    size_t d = 0;
    unsigned v = 0;
    while (i + d < len && h[i + d] >= '0' && h[i + d] <= '9' && d < 4) {
      v = 10 * v + (unsigned)(h[i + d] - '0');
      ++d;
    }
    if (d == 0 || d > 3 || v > 255 || (d > 1 && h[i] == '0')) return 0;
    i += d;
    ++parts;
    if (i == len) break;
    if (h[i] != '.' || parts == 4) return 0;
    ++i;
    if (i == len) return 0; /* a trailing dot */
  }
  return parts == 4;
}

static const char k_expect_v4[] =
    "expected a dotted-decimal IPv4 address (four decimal numbers 0-255 without leading zeros, "
    "e.g. 127.0.0.1: no octal, hex or short forms), an [IPV6] address in brackets or a host name";

int ht_net_addr_parse(const char* s, int port_optional, ht_net_addr* a, char* err, size_t n) {
  if (!s || !a) return HT_EINVAL;
  memset(a, 0, sizeof *a);
  const char* h = s;
  size_t hl = 0;
  const char* ps = NULL;
  int bracket = 0;
  if (s[0] == '[') {
    const char* close = strchr(s, ']');
    if (!close || (close[1] != ':' && close[1] != '\0')) {
      snprintf(err, n, "'%s': expected [IPV6]:PORT (an IPv6 address in brackets, then ':' and a port 1-65535)", s);
      return HT_EINVAL;
    }
    h = s + 1;
    hl = (size_t)(close - h);
    ps = close[1] == ':' ? close + 2 : NULL;
    bracket = 1;
  } else {
    const char* colon = strchr(s, ':');
    if (colon && strchr(colon + 1, ':')) {
      snprintf(err, n, "'%s': an IPv6 address goes in brackets: [ADDR]:PORT", s);
      return HT_EINVAL;
    }
    if (colon) {
      hl = (size_t)(colon - s);
      ps = colon + 1;
    } else if (port_optional && *s && strspn(s, "0123456789") == strlen(s)) {
      ps = s; /* PORT alone */
      h = NULL;
    } else {
      hl = strlen(s);
    }
  }
  if (!ps) {
    snprintf(err, n, "'%s': expected %s with a port 1-65535", s,
             port_optional ? "[HOST:]PORT, HOST:PORT or [IPV6]:PORT" : "HOST:PORT or [IPV6]:PORT");
    return HT_EINVAL;
  }
  {
    size_t d = strspn(ps, "0123456789");
    long p = 0;
    if (d > 0 && d <= 5 && ps[d] == '\0') p = strtol(ps, NULL, 10);
    if (d == 0 || ps[d] != '\0' || d > 5 || p < 1 || p > 65535) {
      snprintf(err, n, "'%s': port '%s': expected a decimal number 1-65535", s, ps);
      return HT_EINVAL;
    }
    a->port = (int)p;
  }
  if (!h) { /* PORT alone: the loopback address */
    snprintf(a->host, sizeof a->host, "127.0.0.1");
    a->family = 4;
    a->numeric = 1;
    return HT_OK;
  }
  if (hl == 0 || hl >= sizeof a->host) {
    snprintf(err, n, "'%s': %s", s, hl ? "the host is too long" : "no host before the port");
    return HT_EINVAL;
  }
  char host[sizeof a->host];
  memcpy(host, h, hl);
  host[hl] = '\0';
  if (bracket) {
    struct in6_addr a6;
    if (strchr(host, '%') || inet_pton(AF_INET6, host, &a6) != 1) {
      snprintf(err, n, "'%s': '%s' is not an IPv6 address (expected e.g. [::1]:PORT)", s, host);
      return HT_EINVAL;
    }
    if (IN6_IS_ADDR_V4MAPPED(&a6)) {
      /* used as the IPv4 address it maps (an IPv6 socket with IPV6_V6ONLY
       * cannot bind it, and it reaches only IPv4 peers anyway) */
      const char* dot = strrchr(host, ':');
      if (dot && strchr(dot, '.') && !dotted_quad(dot + 1, strlen(dot + 1))) {
        snprintf(err, n, "'%s': the IPv4 part of '%s': %s", s, host, k_expect_v4);
        return HT_EINVAL;
      }
      struct in_addr a4;
      memcpy(&a4, a6.s6_addr + 12, 4);
      inet_ntop(AF_INET, &a4, a->host, sizeof a->host);
      a->family = 4;
      a->v4mapped = 1;
    } else {
      inet_ntop(AF_INET6, &a6, a->host, sizeof a->host);
      a->family = 6;
    }
    a->numeric = 1;
    return HT_OK;
  }
  struct in_addr a4;
  /* digits and dots, or anything inet_aton reads as a number (0x7f.1): an
   * IPv4 address, and then only in dotted decimal */
  if (strspn(host, "0123456789.") == hl || inet_aton(host, &a4)) {
    if (!dotted_quad(host, hl)) {
      snprintf(err, n, "'%s': %s", host, k_expect_v4);
      return HT_EINVAL;
    }
    inet_pton(AF_INET, host, &a4);
    inet_ntop(AF_INET, &a4, a->host, sizeof a->host);
    a->family = 4;
    a->numeric = 1;
    return HT_OK;
  }
  if (strspn(host, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-.") != hl ||
      host[0] == '-' || host[0] == '.') {
    snprintf(err, n, "'%s': %s", host, k_expect_v4);
    return HT_EINVAL;
  }
  memcpy(a->host, host, hl + 1);
  return HT_OK;
}

int ht_net_addr_format(const ht_net_addr* a, char* out, size_t n) {
  return snprintf(out, n, a->family == 6 ? "[%s]:%d" : "%s:%d", a->host, a->port);
}

#ifdef HT_HAVE_MODBUS

/* The unit id of every request (libmodbus's MODBUS_TCP_SLAVE). */
enum { MB_UNIT = MODBUS_TCP_SLAVE };

typedef struct mb_io {
  modbus_t* ctx;          /* libmodbus TCP context (client)                    */
  char host[256];         /* the address used (numeric, or a host name)        */
  char port_s[8];
  int port;
  int v6;                 /* host is a numeric IPv6 address                    */
  char peer[300];         /* the address connected to, numeric ("127.0.0.1:1502") */
  ht_regmap map;
  double timeout_s, backoff_min_s, backoff_max_s;
  double cur_timeout_s;   /* the response timeout in force (timeout_s, or less
                             within a bounded confirmation)                    */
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
  const int fd = modbus_get_socket(m->ctx);
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  /* a send never blocks longer than a response may take (a bench that stops
   * reading fills the socket buffer) */
  struct timeval tv = {(time_t)m->timeout_s, (suseconds_t)((m->timeout_s - floor(m->timeout_s)) * 1e6)};
  setsockopt(fd, SOL_SOCKET, SO_SNDTIMEO, &tv, sizeof tv);
  /* what is reported is the address connected to */
  struct sockaddr_storage ss;
  socklen_t sl = sizeof ss;
  char h[NI_MAXHOST], ps[NI_MAXSERV];
  if (getpeername(fd, (struct sockaddr*)&ss, &sl) == 0 &&
      getnameinfo((struct sockaddr*)&ss, sl, h, sizeof h, ps, sizeof ps, NI_NUMERICHOST | NI_NUMERICSERV) == 0)
    snprintf(m->peer, sizeof m->peer, ss.ss_family == AF_INET6 ? "[%s]:%s" : "%s:%s", h, ps);
  return 0;
}

/* The response timeout of the next transactions (the whole answer: libmodbus
 * waits for the rest of an answer within what is left of it; no per-byte
 * timeout), also the connect timeout. */
static void set_timeout(mb_io* m, double to) {
  if (to < 1e-3) to = 1e-3;
  m->cur_timeout_s = to;
  modbus_set_response_timeout(m->ctx, (uint32_t)to, (uint32_t)((to - floor(to)) * 1e6));
  modbus_set_byte_timeout(m->ctx, 0, 0);
}

static void link_lost(mb_io* m) {
  modbus_close(m->ctx);
  m->link_down = 1;
  m->backoff_s = m->backoff_min_s;
  m->next_retry_s = ht_monotonic_s() + m->backoff_s;
}

static void drop_link(mb_io* m, const char* what, int e) {
  snprintf(m->err, sizeof m->err, "lost the link to %s (%s: %s)", m->peer, what,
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
  snprintf(m->err, sizeof m->err, "cannot connect to %s: %s (next try in %.2f s)", m->peer,
           modbus_strerror(e), m->backoff_s);
  m->next_retry_s = ht_monotonic_s() + m->backoff_s;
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
  snprintf(m->err, sizeof m->err, "malformed response from %s (%s): %s; link closed", m->peer,
           what, why);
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
      snprintf(m->err, sizeof m->err, "%s timed out after %.3f s", what, m->cur_timeout_s);
    } else {
      const int ce = errno;
      link_lost(m);
      snprintf(m->err, sizeof m->err, "%s timed out after %.3f s; reconnecting to %s failed: %s",
               what, m->cur_timeout_s, m->peer, modbus_strerror(ce));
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
    if (ht_monotonic_s() < m->next_retry_s) return HT_EIO; /* m->err still says why */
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
  for (int sig = HT_REG_NSIGNALS; sig < ht_regmap_count(&m->map); ++sig) { /* a model's other sensors */
    const ht_reg_entry* e = &m->map.e[sig];
    int ok = 1;
    if (e->present && e->table == HT_REG_INPUT) (void)ht_regmap_decode(&m->map, sig, m->in, &ok);
    if (!ok && !m->range_fault) {
      m->range_fault = 1;
      m->range_name = ht_regmap_name(&m->map, sig);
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

/* The command block as the holding image has it, with the sequence number. */
static int write_block(mb_io* m) {
  const ht_regmap* map = &m->map;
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

/* The thesis struct into the named command registers (a model's other
 * channels keep what the image holds), then the block. */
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
  return write_block(m);
}

static int mb_sensor_vector(void* content, double* y, int ny) {
  const mb_io* m = content;
  return ht_regmap_read_vector(&m->map, m->in, y, ny, NULL) ? HT_EINVAL : 0;
}

/* The model's commands through the map (the duties, which no channel
 * drives, 0); a gets the named commands as the registers carry them. */
static int mb_write_vector(void* content, double t_s, const double* u, int nu, ht_actuators* a) {
  mb_io* m = content;
  (void)t_s;
  if (ht_regmap_write_vector(&m->map, u, nu, m->hold)) {
    snprintf(m->err, sizeof m->err, "%d commands for a register map bound to %d actuators (%s)", nu, m->map.nu,
             m->map.nu ? "another model" : "not bound to a model");
    return HT_EINVAL;
  }
  ht_regmap_encode(&m->map, HT_RC_DUTY_FAN, 0.0, m->hold);
  ht_regmap_encode(&m->map, HT_RC_DUTY_PUMP, 0.0, m->hold);
  if (a) {
    memset(a, 0, sizeof *a);
    a->u_fan_V = ht_regmap_decode(&m->map, HT_RC_U_FAN, m->hold, NULL);
    a->u_pump_V = ht_regmap_decode(&m->map, HT_RC_U_PUMP, m->hold, NULL);
    a->Q_heater_W = ht_regmap_decode(&m->map, HT_RC_Q_HEATER, m->hold, NULL);
    const int bits = (int)ht_regmap_decode(&m->map, HT_RC_POPPETS, m->hold, NULL);
    for (int i = 0; i < 4; ++i) a->poppet[i] = (bits >> i) & 1;
  }
  if (m->link_down) return HT_EIO;
  return write_block(m);
}

/* FC03 of the command block: the registers of every command signal must read
 * back as written (seq is left out: a PLC may keep its own). */
static int read_back(mb_io* m, char* why, size_t n) {
  const int lo = m->cmd_lo, cnt = m->cmd_hi - m->cmd_lo;
  if (cnt <= 0) return 0;
  uint8_t pdu[5], rsp[MODBUS_MAX_PDU_LENGTH];
  pdu[0] = 0x03;
  put16(pdu + 1, (unsigned)lo);
  put16(pdu + 3, (unsigned)cnt);
  if (transact(m, pdu, 5, rsp, 2 + 2 * (size_t)cnt, "reading the commands back")) {
    snprintf(why, n, "%s", m->err);
    return -1;
  }
  for (int sig = HT_RC_U_FAN; sig < ht_regmap_count(&m->map); ++sig) {
    const ht_reg_entry* e = &m->map.e[sig];
    if (!e->present || sig == HT_RC_SEQ || sig == HT_RC_INJECT || e->table != HT_REG_HOLDING) continue;
    const int w = e->type >= HT_REG_U32 ? 2 : 1;
    for (int j = 0; j < w; ++j) {
      const int ad = e->addr + j;
      const unsigned got = get16(rsp + 2 + 2 * (ad - lo));
      if (got != m->hold[ad]) {
        snprintf(why, n, "holding register %d (%s) reads back %u, written %u", ad, ht_regmap_name(&m->map, sig),
                 got, (unsigned)m->hold[ad]);
        return -1;
      }
    }
  }
  return 0;
}

/* Writes a and confirms it (ht_io_write_confirmed): at most two attempts,
 * the second on a new connection, each transaction (and connect) within what
 * is left of budget. */
static int mb_confirm(mb_io* m, double t, const ht_actuators* a, double budget, char* why, size_t n) {
  const double t_end = ht_monotonic_s() + budget;
  /* the struct reaches the named signals: a model's other commands go to
   * their channels' safe values (valves full on, heaters off) */
  for (int sig = HT_REG_NSIGNALS; sig < ht_regmap_count(&m->map); ++sig)
    if (isfinite(ht_regmap_channel_safe(&m->map, sig)))
      ht_regmap_encode(&m->map, sig, ht_regmap_channel_safe(&m->map, sig), m->hold);
  char msg[2][512] = {"", ""};
  int ok = 0, tries = 0;
  for (int attempt = 0; attempt < 2 && !ok; ++attempt) {
    double left = t_end - ht_monotonic_s();
    if (left < 2e-3) break;
    ++tries;
    set_timeout(m, fmin(m->timeout_s, left));
    if (attempt > 0 && !m->link_down) link_lost(m); /* the retry on a new connection */
    if (m->link_down && mb_connect(m) != 0) {
      snprintf(msg[attempt], sizeof msg[attempt], "cannot connect to %s: %s", m->peer, modbus_strerror(errno));
      link_lost(m);
      continue;
    }
    m->link_down = 0;
    if (mb_write(m, t, a) != 0) {
      snprintf(msg[attempt], sizeof msg[attempt], "%s", m->err);
      continue;
    }
    left = t_end - ht_monotonic_s();
    if (left < 2e-3) {
      snprintf(msg[attempt], sizeof msg[attempt], "no time left to read the commands back");
      continue;
    }
    set_timeout(m, fmin(m->timeout_s, left));
    if (read_back(m, msg[attempt], sizeof msg[attempt]) != 0) continue;
    ok = 1;
  }
  set_timeout(m, m->timeout_s);
  if (ok) {
    m->backoff_s = m->backoff_min_s;
    if (why && n) why[0] = '\0';
    return HT_WRITE_READ_BACK;
  }
  if (!m->link_down) link_lost(m); /* nothing on this connection can be trusted */
  if (why && n) {
    if (tries == 0)
      snprintf(why, n, "no time left within %.3f s", budget);
    else if (tries == 1)
      snprintf(why, n, "%s (no time left for a retry within %.3f s)", msg[0], budget);
    else
      snprintf(why, n, "%s; retried on a new connection: %s (within %.3f s)", msg[0], msg[1], budget);
  }
  snprintf(m->err, sizeof m->err, "%s", why && n ? why : "the write was not confirmed");
  return HT_WRITE_NOT_CONFIRMED;
}

static int mb_now(void* content, double* t) {
  const mb_io* m = content;
  *t = ht_monotonic_s() - m->t0_s;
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

static const ht_io_ops k_mb_ops = {.read_sensors = mb_read,
                                   .write_actuators = mb_write,
                                   .now = mb_now,
                                   .close = mb_close,
                                   .status = mb_status,
                                   .request_step = mb_request_step,
                                   .sensor_vector = mb_sensor_vector,
                                   .write_vector = mb_write_vector};

int ht_io_reset_watchdog(ht_io* io) {
  if (!io || io->ops != &k_mb_ops || !io->content) return HT_EINVAL;
  mb_io* m = io->content;
  if (m->link_down || !m->map.e[HT_RC_INJECT].present) return HT_EIO;
  return reset_watchdog(m) == HT_OK ? HT_OK : HT_EIO;
}

static int modbus_open(const char* hostport, const ht_io_options* o, ht_io* io, char* err, size_t n) {
  ht_io_options def;
  if (!o) {
    ht_io_options_default(&def);
    o = &def;
  }
  mb_io* m = calloc(1, sizeof *m);
  if (!m) return HT_ENOMEM;
  m->t_bench_last = NAN;
  ht_net_addr na;
  char perr[400];
  if (ht_net_addr_parse(hostport, 0, &na, perr, sizeof perr)) {
    snprintf(err, n, "io 'modbus-tcp://%s': %s", hostport, perr);
    free(m);
    return HT_EINVAL;
  }
  /* the address used: a numeric one normalized (an IPv4-mapped address as
   * the IPv4 address it maps), so libmodbus's getaddrinfo cannot read it
   * another way */
  snprintf(m->host, sizeof m->host, "%s", na.host);
  m->port = na.port;
  m->v6 = na.family == 6;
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
  for (int s = 0; s < ht_regmap_count(&m->map); ++s) {
    const ht_reg_entry* e = &m->map.e[s];
    if (!e->present || s == HT_RC_INJECT) continue;
    const int w = e->type >= HT_REG_U32 ? 2 : 1;
    int* lo = e->table == HT_REG_INPUT ? &m->in_lo : &m->cmd_lo;
    int* hi = e->table == HT_REG_INPUT ? &m->in_hi : &m->cmd_hi;
    if (e->addr < *lo) *lo = e->addr;
    if (e->addr + w > *hi) *hi = e->addr + w;
  }
  if (m->cmd_hi - m->cmd_lo > HT_REG_MAX_WRITE) {
    snprintf(err, n, "register map %s: the command block %d..%d is longer than one Modbus write (%d)",
             m->map.source, m->cmd_lo, m->cmd_hi - 1, HT_REG_MAX_WRITE);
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
  snprintf(m->peer, sizeof m->peer, m->v6 ? "[%s]:%d" : "%s:%d", m->host, m->port);
  set_timeout(m, m->timeout_s);
  modbus_set_error_recovery(m->ctx, MODBUS_ERROR_RECOVERY_NONE);
  if (mb_connect(m) != 0) {
    snprintf(err, n, "io 'modbus-tcp://%s': cannot connect to %s: %s", hostport, m->peer,
             modbus_strerror(errno));
    mb_close(m);
    return HT_EIO;
  }
  m->t0_s = ht_monotonic_s();
  io->content = m;
  io->ops = &k_mb_ops;
  return HT_OK;
}

#else /* no libmodbus */

static int modbus_open(const char* hostport, const ht_io_options* o, ht_io* io, char* err, size_t n) {
  (void)o;
  (void)io;
  ht_net_addr na;
  char perr[400];
  if (ht_net_addr_parse(hostport, 0, &na, perr, sizeof perr)) {
    snprintf(err, n, "io 'modbus-tcp://%s': %s", hostport, perr);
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

int ht_io_write_confirmed(ht_io* io, double t_s, const ht_actuators* a, double budget_s, char* why,
                          size_t n) {
  if (why && n) why[0] = '\0';
  if (!io || !io->ops || !io->ops->write_actuators || !a) {
    if (why && n) snprintf(why, n, "no backend to write to");
    return HT_WRITE_NOT_CONFIRMED;
  }
#ifdef HT_HAVE_MODBUS
  if (io->ops == &k_mb_ops) {
    mb_io* m = io->content;
    return mb_confirm(m, t_s, a, budget_s > 0 ? budget_s : 6.0 * m->timeout_s, why, n);
  }
#endif
  if (ht_io_link_down(io)) {
    if (why && n) snprintf(why, n, "the link is down: %s", ht_io_errmsg(io));
    return HT_WRITE_NOT_CONFIRMED;
  }
  if (io->ops->write_actuators(io->content, t_s, a) < 0) {
    const char* e = ht_io_errmsg(io);
    if (why && n) snprintf(why, n, "%s", *e ? e : "the write failed");
    return HT_WRITE_NOT_CONFIRMED;
  }
  if (why && n) snprintf(why, n, "written; this backend cannot read it back");
  return HT_WRITE_ACKED;
}

double ht_io_timeout_s(const ht_io* io) {
#ifdef HT_HAVE_MODBUS
  if (io && io->ops == &k_mb_ops) return ((const mb_io*)io->content)->timeout_s;
#endif
  (void)io;
  return 0.0;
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
