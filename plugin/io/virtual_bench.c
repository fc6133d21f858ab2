/* virtual_bench.c -- a Modbus/TCP server that runs the simulated plant behind
 * the register map, so the real-bench path is tested end to end on loopback.
 *
 * The plant is the thesis bench (ht_bench_build) with control = external:
 * commands written to the holding registers are handed to the plant with
 * ht_world_set_actuators, which applies them at the plant's current time; the
 * input registers show ht_world_get_sensors after every step.  A command
 * written after the controller saw the sensors at t_k acts from t_k, as in the
 * in-process simulation (docs/register-map.md).
 *
 * The protocol engine is libmodbus; the server around it is this file's: one
 * poll() over the listening sockets (bound through getaddrinfo) and every
 * connection, non-blocking sockets, a frame buffer per connection, so no
 * client can hold up another.  Bytes are gathered until the MBAP header's
 * length says a whole request is there; the request is checked against the
 * policy below and then answered by libmodbus on that connection's socket
 * (modbus_set_socket, then modbus_reply on the register mapping, a
 * modbus_mapping_t, or modbus_reply_exception for a refused request).  A
 * connection that stays silent for idle_timeout_s, or leaves a request
 * incomplete for frame_timeout_s, is closed; when every slot is taken, the
 * least recently active connection that does not control the bench makes
 * room.
 *
 * Writes are checked whole before libmodbus stores anything
 * (docs/register-map.md, "Who may write what"): the command block is written
 * in one request, by one controlling client (the first whose command write
 * was accepted), with every value inside the map's range (otherwise
 * exception 02, 03 or 06).  Only an accepted command write feeds the watchdog
 * and reaches the plant.  A tripped watchdog holds the safe state until a
 * reset (bit 15 of `inject`) followed by a new command write.  Without
 * libmodbus (HT_HAVE_MODBUS undefined) the virtual bench is not built and
 * says so.
 *
 * The request policy is world-free and socket-free apart from the socket
 * libmodbus answers on (vb_policy, vb_serve, vb_watchdog below): one complete
 * request from a client id at a time, applied to the register images and the
 * owner/watchdog state; what reaches the plant is left to the caller
 * (vb_policy.cmd_due, and vb_watchdog's return).  fuzz/fuzz_vbench.c builds
 * this file with HT_VBENCH_POLICY_ONLY, which leaves out the plant and the
 * network server.
 *
 * Real time: ht_world_step on absolute CLOCK_MONOTONIC deadlines, requests
 * served in between.  Lock-step: the plant advances one period each time the
 * sequence register passes the step counter (the controller's command write is
 * its step request).
 *
 * The end: a signal (*stop) at once; with once or t_end_s, when the
 * controller has gone: a client has controlled the bench and no client has
 * been connected since for the bench client's longest wait between two
 * connection attempts (ht_io_options.backoff_max_s, 2 s), so a controller
 * that reconnects after a timeout or a lost link carries on; a client still
 * connected holds the server up.  At t_end_s the plant stops advancing and
 * the server goes on answering, so the controller's last safe-state write
 * and its read-back are served; nobody in control then: it stops at once.
 */
#ifndef _GNU_SOURCE /* fuzz/fuzz_vbench.c includes this file after _GNU_SOURCE */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE
#endif
#include "hydrotherm/hydrotherm_bench.h"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#ifdef HT_HAVE_MODBUS
#include <modbus.h>
#endif

#ifndef HT_VBENCH_POLICY_ONLY
#include "realtime.h"

void ht_vbench_options_default(ht_vbench_options* o) {
  memset(o, 0, sizeof *o);
  o->host = "127.0.0.1";
  o->port = 1502;
  o->watchdog_periods = 50;
  ht_actuators_safe_default(&o->safe);
  o->open_tc_at_s = -1.0;
  o->idle_timeout_s = 30.0;
  o->frame_timeout_s = 1.0;
  o->cpu = -1;
}

#ifndef HT_HAVE_MODBUS
int ht_virtual_bench_run(const ht_config* c, const ht_vbench_options* o, char* err, size_t n) {
  (void)c;
  (void)o;
  snprintf(err, n, "virtual bench: this build has no libmodbus (the virtual bench is not built)");
  return HT_EINVAL;
}
#endif
#endif

#ifdef HT_HAVE_MODBUS

enum {
  MAX_CLIENTS = 16,
  MAX_LISTEN = 8,
  ADU_MAX = MODBUS_TCP_MAX_ADU_LENGTH, /* MBAP 7 + PDU 253                        */
  EX_FUNCTION = 1, EX_ADDRESS = 2, EX_VALUE = 3, EX_BUSY = 6
};

/* The request policy's state: the register images and who controls them. */
typedef struct vb_policy {
  const ht_regmap* map;
  modbus_t* ctx;          /* libmodbus TCP context: answers on a client's socket */
  modbus_mapping_t* mb;   /* the register images libmodbus serves               */
  uint16_t* hold;         /* holding registers, by address (mb->tab_registers)  */
  uint16_t* in;           /* input registers (mb->tab_input_registers)          */
  uint16_t* img;          /* scratch: the holding registers after a write       */
  int hold_n, in_n;
  int cmd_lo, cmd_hi;     /* command block [cmd_lo, cmd_hi) (inject excluded)   */
  int inj;                /* address of inject, -1 if the map has none          */
  double wd_s;            /* watchdog time                                      */
  long wd_periods;        /* the same in periods (for the message)              */
  ht_actuators safe;      /* the safe state (for the message)                   */
  int tripped;            /* watchdog state                                     */
  int armed;              /* a command has been applied since start or reset    */
  double last_cmd_s;      /* time of the last applied command                   */
  long owner;             /* client id of the controlling client (-1)           */
  ht_actuators cmd;       /* commands from the registers                        */
  int cmd_due;            /* cmd is to be handed to the plant (set by vb_serve) */
  void (*note)(void* user, const char* what); /* a line for the log, or NULL   */
  void* user;
} vb_policy;

/* Sets up p for map (checked); the images and the scratch are allocated, the
 * libmodbus context only answers on sockets it is given.  HT_OK or HT_ENOMEM;
 * vb_policy_free in both cases. */
static int vb_policy_init(vb_policy* p, const ht_regmap* map, double wd_s, long wd_periods,
                          const ht_actuators* safe) {
  memset(p, 0, sizeof *p);
  p->map = map;
  p->owner = -1;
  p->wd_s = wd_s;
  p->wd_periods = wd_periods;
  if (safe) p->safe = *safe;
  p->hold_n = ht_regmap_table_size(map, HT_REG_HOLDING);
  p->in_n = ht_regmap_table_size(map, HT_REG_INPUT);
  /* one spare register in each table, as the images always had */
  p->mb = modbus_mapping_new(0, 0, p->hold_n + 1, p->in_n + 1);
  p->img = calloc((size_t)p->hold_n + 1, sizeof *p->img);
  /* only to reply on the sockets given: never connects or listens */
  p->ctx = modbus_new_tcp(NULL, 0);
  if (p->mb) {
    p->hold = p->mb->tab_registers;
    p->in = p->mb->tab_input_registers;
  }
  /* never slept on: serve_request refuses what modbus_reply would answer with
   * a sleep and a flush; should it ever, 1 ms, not 0.5 s */
  if (p->ctx) modbus_set_response_timeout(p->ctx, 0, 1000);
  p->cmd_lo = 1 << 30;
  p->cmd_hi = 0;
  p->inj = map->e[HT_RC_INJECT].present ? map->e[HT_RC_INJECT].addr : -1;
  for (int s = HT_RS_NSENSORS; s < ht_regmap_count(map); ++s) {
    const ht_reg_entry* e = &map->e[s];
    if (!e->present || s == HT_RC_INJECT || e->table != HT_REG_HOLDING) continue;
    const int w = e->type >= HT_REG_U32 ? 2 : 1;
    if (e->addr < p->cmd_lo) p->cmd_lo = e->addr;
    if (e->addr + w > p->cmd_hi) p->cmd_hi = e->addr + w;
  }
  return p->mb && p->img && p->ctx ? HT_OK : HT_ENOMEM;
}

static void vb_policy_free(vb_policy* p) {
  if (p->mb) modbus_mapping_free(p->mb);
  if (p->ctx) {
    modbus_set_socket(p->ctx, -1);
    modbus_free(p->ctx);
  }
  free(p->img);
  p->mb = NULL;
  p->ctx = NULL;
  p->img = p->hold = p->in = NULL;
}

/* A client is gone: it controls nothing any more. */
static void vb_client_gone(vb_policy* p, long client) {
  if (client == p->owner) p->owner = -1;
}

static void vb_note(const vb_policy* p, const char* what) {
  if (p->note) p->note(p->user, what);
}

#ifndef HT_VBENCH_POLICY_ONLY
typedef struct conn {
  int fd;
  long id;                /* unique per connection (ownership)                 */
  uint8_t buf[2 * ADU_MAX];
  size_t len;             /* bytes of an incomplete request                    */
  double t_active;        /* last complete request, or the accept              */
  double t_partial;       /* first byte of the incomplete request (-1: none)   */
} conn;

typedef struct vbench {
  const ht_vbench_options* o;
  const ht_regmap* map;   /* bound to w                                         */
  ht_world* w;
  int own_w;              /* w was built here (from the configuration)          */
  double* y;              /* the sensor vector, map->ny                         */
  double* u;              /* the actuator vector, map->nu                       */
  vb_policy p;            /* the register images, the owner, the watchdog       */
  double period_s;
  long k;                 /* periods advanced                                   */
} vbench;

static void vmsg(const vbench* b, const char* what) {
  if (!b->o->msg) return;
  fprintf(b->o->msg, "hydrotherm: virtual-bench: t = %.3f s: %s\n", ht_world_time(b->w), what);
  fflush(b->o->msg);
}

static void vmsg_cb(void* user, const char* what) { vmsg((const vbench*)user, what); }

/* Input registers from the plant's sensor vector through the map (a named
 * signal whose role the plant does not bind reads 0, as its ht_sensors
 * field does), the bench's clock and counters, and the injected faults. */
static void publish(vbench* b) {
  uint16_t* R = b->p.in;
  const ht_regmap* m = b->map;
  ht_world_read_sensors(b->w, b->y, m->ny);
  for (int sig = 0; sig < ht_regmap_count(m); ++sig) {
    const ht_reg_entry* e = &m->e[sig];
    if (!e->present || e->table != HT_REG_INPUT) continue;
    double v = e->chan >= 0 ? b->y[e->chan] : 0.0;
    if (sig == HT_RS_T_S) v = ht_world_time(b->w); /* the bench's clock */
    if (sig == HT_RS_STEP) v = (double)b->k;
    if (sig == HT_RS_STATUS)
      v = (double)((b->p.tripped ? HT_BENCH_STATUS_WATCHDOG : 0) | (b->o->lockstep ? HT_BENCH_STATUS_LOCKSTEP : 0));
    ht_regmap_encode(m, sig, v, R);
  }
  int inject = 0;
  if (m->e[HT_RC_INJECT].present)
    inject = (int)ht_regmap_decode(m, HT_RC_INJECT, b->p.hold, NULL);
  if (b->o->open_tc_at_s >= 0 && ht_world_time(b->w) >= b->o->open_tc_at_s - 1e-9)
    inject |= HT_BENCH_INJECT_OPEN_TC_ENGINE;
  if (inject & HT_BENCH_INJECT_OPEN_TC_ENGINE) ht_regmap_encode_full_scale(m, HT_RS_T_ENGINE, R);
  if (inject & HT_BENCH_INJECT_OPEN_TC_RADIATOR) ht_regmap_encode_full_scale(m, HT_RS_T_RADIATOR, R);
}
#endif

static void read_commands(vb_policy* b) {
  const uint16_t* H = b->hold;
  const ht_regmap* m = b->map;
  ht_actuators a;
  memset(&a, 0, sizeof a);
  a.u_fan_V = ht_regmap_decode(m, HT_RC_U_FAN, H, NULL);
  a.u_pump_V = ht_regmap_decode(m, HT_RC_U_PUMP, H, NULL);
  a.Q_heater_W = ht_regmap_decode(m, HT_RC_Q_HEATER, H, NULL);
  const int bits = (int)ht_regmap_decode(m, HT_RC_POPPETS, H, NULL);
  for (int i = 0; i < 4; ++i) a.poppet[i] = (bits >> i) & 1;
  a.duty_fan = ht_regmap_decode(m, HT_RC_DUTY_FAN, H, NULL);
  a.duty_pump = ht_regmap_decode(m, HT_RC_DUTY_PUMP, H, NULL);
  b->cmd = a;
}

#ifndef HT_VBENCH_POLICY_ONLY
static int step(vbench* b, char* err, size_t n) {
  const int rc = ht_world_step(b->w);
  if (rc) {
    snprintf(err, n, "virtual bench: the plant failed at t = %.6g s: %s", ht_world_time(b->w),
             ht_world_errmsg(b->w));
    return rc;
  }
  b->k++;
  publish(b);
  if (b->o->on_step) {
    ht_sensors s;
    ht_world_get_sensors(b->w, &s);
    s.t_s = ht_world_time(b->w);
    const ht_bench_period bp = {.t_s = s.t_s, .T_ref_K = NAN, .s = &s, .a = b->p.tripped ? &b->o->safe : &b->p.cmd,
                                .faulted = b->p.tripped, .bench_status = b->p.tripped ? HT_BENCH_STATUS_WATCHDOG : 0};
    b->o->on_step(&bp, b->o->step_user);
  }
  return HT_OK;
}

/* Commands to the plant: the held vector with the channels the map carries
 * replaced by the registers' (the watchdog's safe state: the struct's named
 * signals, every other channel command at its safe value). */
static void apply_commands(vbench* b, const ht_actuators* safe) {
  const ht_regmap* m = b->map;
  if (safe) {
    ht_world_set_actuators(b->w, safe);
    if (m->n_channels == 0) return;
    ht_world_read_actuators(b->w, b->u, m->nu);
    for (int sig = HT_REG_NSIGNALS; sig < ht_regmap_count(m); ++sig)
      if (m->e[sig].chan >= 0 && isfinite(ht_regmap_channel_safe(m, sig)))
        b->u[m->e[sig].chan] = ht_regmap_channel_safe(m, sig);
  } else {
    ht_world_read_actuators(b->w, b->u, m->nu);
    ht_regmap_commands_vector(m, b->p.hold, b->u, m->nu);
  }
  ht_world_write_actuators(b->w, b->u, m->nu);
}

static int build(const ht_config* c, vbench* b, char* err, size_t n) {
  if (b->o->plant) {
    b->w = b->o->plant;
    b->period_s = b->o->plant_period_s;
    if (!(b->period_s > 0)) {
      snprintf(err, n, "virtual bench: a plant given needs its period (plant_period_s > 0)");
      return HT_EINVAL;
    }
    return HT_OK;
  }
  if (!c) return HT_EINVAL;
  b->own_w = 1;
  ht_config* cc = ht_config_clone(c);
  if (!cc) return HT_ENOMEM;
  int rc = ht_config_set(cc, "control", 2, err, n);
  b->w = rc ? NULL : ht_world_create();
  if (!rc && !b->w) rc = HT_ENOMEM;
  if (!rc && (rc = ht_bench_build(b->w, cc, NULL)) != 0)
    snprintf(err, n, "virtual bench: %s", ht_world_errmsg(b->w));
  double v;
  ht_run_options ro;
  ht_run_options_default(&ro);
  if (ht_config_get(cc, "rtol", &v) == HT_OK) ro.rtol = v;
  if (ht_config_get(cc, "atol_scale", &v) == HT_OK) ro.atol_scale = v;
  if (ht_config_get(cc, "reinit_du_V", &v) == HT_OK) ro.reinit_du_V = v;
  if (ht_config_get(cc, "period_s", &v) == HT_OK) b->period_s = v;
  ht_config_free(&cc);
  /* before any command: valves closed, heaters off */
  ht_actuators idle;
  memset(&idle, 0, sizeof idle);
  if (!rc) rc = ht_world_set_actuators(b->w, &idle);
  if (!rc && (rc = ht_world_init(b->w, &ro)) != 0)
    snprintf(err, n, "virtual bench: %s", ht_world_errmsg(b->w));
  return rc;
}
#endif

/*------------------------------------------------------------ requests */

static unsigned get16(const uint8_t* p) { return (unsigned)p[0] << 8 | p[1]; }
static void put16(uint8_t* p, unsigned v) {
  p[0] = (uint8_t)(v >> 8);
  p[1] = (uint8_t)v;
}

/* The value a command register set decodes to lies in the map's range (half a
 * count of rounding allowed); bit fields carry only their defined bits. */
static int command_in_range(const vb_policy* b, int sig, const uint16_t* regs) {
  const ht_reg_entry* e = &b->map->e[sig];
  if (!e->present) return 1;
  const double v = ht_regmap_decode(b->map, sig, regs, NULL);
  const double tol = 0.5 * fabs(e->scale) * (1 + 1e-9);
  if (!(v >= e->lo - tol && v <= e->hi + tol)) return 0;
  if (sig == HT_RC_INJECT)
    return ((unsigned)v & ~(unsigned)(HT_BENCH_INJECT_OPEN_TC_ENGINE | HT_BENCH_INJECT_OPEN_TC_RADIATOR |
                                      HT_BENCH_INJECT_RESET)) == 0;
  return 1;
}

/* The policy for a write of qty registers from addr (big-endian values in
 * data) by client c.  Returns 0 (accepted) or a Modbus exception code; nothing
 * is stored here.  On acceptance b->img holds the holding registers as they
 * are to be after the write (the reset bit of inject cleared: it is not
 * stored), *block is 1 for a write of the command block and *reset 1 for a
 * watchdog reset. */
static int check_write(vb_policy* b, long client, int addr, int qty, const uint8_t* data,
                       int* block, int* reset) {
  *block = *reset = 0;
  const int end = addr + qty;
  if (addr < 0 || qty < 1 || end > b->hold_n) return EX_ADDRESS;
  const int has_block = b->cmd_hi > b->cmd_lo;
  const int touches_block = has_block && addr < b->cmd_hi && b->cmd_lo < end;
  const int touches_inj = b->inj >= 0 && addr <= b->inj && b->inj < end;
  if (touches_block) {
    /* the whole block in one request; besides it, only inject */
    if (addr > b->cmd_lo || end < b->cmd_hi) return EX_ADDRESS;
    for (int a = addr; a < end; ++a)
      if ((a < b->cmd_lo || a >= b->cmd_hi) && a != b->inj) return EX_ADDRESS;
    if (b->owner >= 0 && b->owner != client) return EX_BUSY;
  } else if (!(touches_inj && qty == 1)) {
    return EX_ADDRESS; /* unmapped registers, or inject with unmapped ones */
  }
  /* the values are checked on a copy of the image */
  uint16_t* img = b->img;
  memcpy(img, b->hold, sizeof *img * (size_t)b->hold_n);
  for (int a = 0; a < qty; ++a) img[addr + a] = (uint16_t)get16(data + 2 * a);
  for (int sig = HT_RS_NSENSORS; sig < ht_regmap_count(b->map); ++sig) {
    const ht_reg_entry* e = &b->map->e[sig];
    if (!e->present || e->table != HT_REG_HOLDING) continue;
    const int w = e->type >= HT_REG_U32 ? 2 : 1;
    if (e->addr + w <= addr || e->addr >= end) continue;
    if (!command_in_range(b, sig, img)) return EX_VALUE;
  }
  if (touches_inj) {
    const unsigned v = (unsigned)ht_regmap_decode(b->map, HT_RC_INJECT, img, NULL);
    if (v & HT_BENCH_INJECT_RESET) {
      if (b->owner >= 0 && b->owner != client) return EX_BUSY;
      *reset = 1;
      ht_regmap_encode(b->map, HT_RC_INJECT, (double)(v & ~(unsigned)HT_BENCH_INJECT_RESET), img);
    }
  }
  *block = touches_block;
  return 0;
}

/* Serves one request (a whole ADU of len bytes in q) from client on socket fd.  The
 * policy looks at the request; libmodbus answers it: modbus_reply_exception
 * for a refused one, modbus_reply on the register mapping for an accepted
 * one (which for a write stores it).  The checks here cover every case in
 * which modbus_reply would answer an exception itself, so it never does (its
 * "illegal number of values" answers sleep and flush the socket).  Returns 0,
 * or -1 when the answer could not be sent.  *cmd is 1 after an accepted write
 * of the command block. */
static int serve_request(vb_policy* b, long client, int fd, uint8_t* q, size_t len, int* cmd) {
  *cmd = 0;
  const uint8_t* pdu = q + 7;
  const size_t pn = len - 7;
  const uint8_t fc = pdu[0];
  int ex = 0, waddr = 0, wqty = 0;
  size_t woff = 0; /* offset of the values to write in the PDU */
  switch (fc) {
  case MODBUS_FC_READ_HOLDING_REGISTERS:
  case MODBUS_FC_READ_INPUT_REGISTERS: {
    if (pn != 5) {
      ex = EX_VALUE;
      break;
    }
    const int addr = (int)get16(pdu + 1), qty = (int)get16(pdu + 3);
    const int tn = fc == MODBUS_FC_READ_HOLDING_REGISTERS ? b->hold_n : b->in_n;
    if (qty < 1 || qty > MODBUS_MAX_READ_REGISTERS) ex = EX_VALUE;
    else if (addr + qty > tn) ex = EX_ADDRESS;
    break;
  }
  case MODBUS_FC_WRITE_SINGLE_REGISTER:
    if (pn != 5) {
      ex = EX_VALUE;
      break;
    }
    waddr = (int)get16(pdu + 1);
    wqty = 1;
    woff = 3;
    break;
  case MODBUS_FC_WRITE_MULTIPLE_REGISTERS: {
    const int qty = pn >= 6 ? (int)get16(pdu + 3) : 0;
    if (pn < 6 || qty < 1 || qty > MODBUS_MAX_WRITE_REGISTERS || pdu[5] != 2 * qty ||
        pn != 6 + 2 * (size_t)qty) {
      ex = EX_VALUE;
      break;
    }
    waddr = (int)get16(pdu + 1);
    wqty = qty;
    woff = 6;
    break;
  }
  case MODBUS_FC_WRITE_AND_READ_REGISTERS: {
    const int rqty = pn >= 10 ? (int)get16(pdu + 3) : 0, qty = pn >= 10 ? (int)get16(pdu + 7) : 0;
    if (pn < 10 || rqty < 1 || rqty > MODBUS_MAX_WR_READ_REGISTERS || qty < 1 ||
        qty > MODBUS_MAX_WR_WRITE_REGISTERS || pdu[9] != 2 * qty || pn != 10 + 2 * (size_t)qty) {
      ex = EX_VALUE;
      break;
    }
    if ((int)get16(pdu + 1) + rqty > b->hold_n) { /* checked before the write is done */
      ex = EX_ADDRESS;
      break;
    }
    waddr = (int)get16(pdu + 5);
    wqty = qty;
    woff = 10;
    break;
  }
  default: ex = EX_FUNCTION; break; /* coils, mask writes, ...: not served */
  }
  int block = 0, reset = 0;
  if (!ex && wqty) ex = check_write(b, client, waddr, wqty, pdu + woff, &block, &reset);
  modbus_set_socket(b->ctx, fd);
  if (ex) return modbus_reply_exception(b->ctx, q, (unsigned)ex) < 0 ? -1 : 0;
  /* what libmodbus stores is what the policy accepted (the reset bit cleared);
   * a single-register write keeps its request, which is also its echo */
  if (wqty && fc != MODBUS_FC_WRITE_SINGLE_REGISTER)
    for (int i = 0; i < wqty; ++i) put16(q + 7 + woff + 2 * (size_t)i, b->img[waddr + i]);
  const int sent = modbus_reply(b->ctx, q, (int)len, b->mb);
  if (wqty) {
    memcpy(b->hold + waddr, b->img + waddr, sizeof *b->hold * (size_t)wqty);
    if (reset && b->tripped) {
      b->tripped = 0;
      b->armed = 0; /* safe state held until the next command write */
      vb_note(b, "watchdog reset: safe state held until the next command write");
    }
    if (block) {
      *cmd = 1;
      if (b->owner < 0) b->owner = client;
    }
  }
  return sent < 0 ? -1 : 0;
}

/* The entry point of the policy: one complete Modbus/TCP request (MBAP +
 * PDU, len = 6 + the MBAP length, at most ADU_MAX bytes, q writable) from
 * client at time now (s, any monotonic clock), answered on socket fd.  An
 * accepted write of the command block feeds the watchdog and, unless it has
 * tripped, reads the commands into p->cmd and sets p->cmd_due (the caller
 * hands p->cmd to the plant and clears it).  Returns 0, or -1 when the answer
 * could not be sent; *cmd is 1 after an accepted write of the command block. */
static int vb_serve(vb_policy* p, long client, int fd, uint8_t* q, size_t len, double now, int* cmd) {
  const int sent = serve_request(p, client, fd, q, len, cmd);
  if (*cmd && !p->tripped) {
    p->last_cmd_s = now;
    p->armed = 1;
    read_commands(p);
    p->cmd_due = 1;
  }
  return sent;
}

/* The watchdog at time now: trips when no command was applied for wd_s since
 * the last one.  Returns 1 when it trips now (the caller puts the plant in the
 * safe state), 0 otherwise. */
static int vb_watchdog(vb_policy* p, double now) {
  if (!(p->armed && !p->tripped && now - p->last_cmd_s > p->wd_s)) return 0;
  p->tripped = 1;
  p->cmd_due = 0;
  char tail[240];
  snprintf(tail, sizeof tail,
           "watchdog tripped: no command for %ld periods (%.3f s): safe state (fan %g V, pump %g V, "
           "heaters %g W) until a reset",
           p->wd_periods, p->wd_s, p->safe.u_fan_V, p->safe.u_pump_V, p->safe.Q_heater_W);
  vb_note(p, tail);
  return 1;
}

#ifndef HT_VBENCH_POLICY_ONLY

/*------------------------------------------------------------ listening */

static int is_loopback(const struct sockaddr* sa) {
  if (sa->sa_family == AF_INET)
    return (ntohl(((const struct sockaddr_in*)sa)->sin_addr.s_addr) >> 24) == 127;
  if (sa->sa_family == AF_INET6) {
    const struct in6_addr* a = &((const struct sockaddr_in6*)sa)->sin6_addr;
    if (IN6_IS_ADDR_LOOPBACK(a)) return 1;
    if (IN6_IS_ADDR_V4MAPPED(a)) return a->s6_addr[12] == 127;
  }
  return 0;
}

static void addr_text(const struct sockaddr* sa, socklen_t sl, char* out, size_t n) {
  char h[NI_MAXHOST], p[NI_MAXSERV];
  if (getnameinfo(sa, sl, h, sizeof h, p, sizeof p, NI_NUMERICHOST | NI_NUMERICSERV)) {
    snprintf(out, n, "?");
    return;
  }
  snprintf(out, n, sa->sa_family == AF_INET6 ? "[%s]:%s" : "%s:%s", h, p);
}

/* Resolves and binds; fills fds (nfd) and the text of what was bound. */
static int listen_all(const ht_vbench_options* o, int* fds, int* nfd, char* bound, size_t bn,
                      char* err, size_t n) {
  const char* host0 = o->host && *o->host ? o->host : "127.0.0.1";
  const int port = o->port > 0 ? o->port : 1502;
  if (port > 65535) {
    snprintf(err, n, "virtual bench: port %d: expected 1-65535", port);
    return HT_EINVAL;
  }
  /* the one address parser of --io and --listen (io_modbus.c): dotted
   * decimal only, IPv6 in brackets, an IPv4-mapped address as IPv4 */
  char spec[300], perr[400];
  snprintf(spec, sizeof spec, host0[0] != '[' && strchr(host0, ':') ? "[%s]:%d" : "%s:%d", host0, port);
  ht_net_addr na;
  if (ht_net_addr_parse(spec, 0, &na, perr, sizeof perr)) {
    snprintf(err, n, "virtual bench: listen address %s", perr);
    return HT_EINVAL;
  }
  const char* host = na.host;
  char ps[16];
  snprintf(ps, sizeof ps, "%d", port);
  struct addrinfo hints, *res = NULL;
  memset(&hints, 0, sizeof hints);
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  hints.ai_flags = AI_NUMERICSERV;
  const int gr = getaddrinfo(host, ps, &hints, &res);
  if (gr) {
    snprintf(err, n, "virtual bench: listen address '%s' does not resolve: %s", host0, gai_strerror(gr));
    return HT_EINVAL;
  }
  int rc = HT_OK;
  for (const struct addrinfo* ai = res; ai; ai = ai->ai_next)
    if (!o->allow_remote && !is_loopback(ai->ai_addr)) {
      char t[128];
      addr_text(ai->ai_addr, ai->ai_addrlen, t, sizeof t);
      snprintf(err, n, "virtual bench: listen address '%s' is %s, not loopback: "
                       "--allow-remote is needed to serve other hosts", host0, t);
      rc = HT_EINVAL;
      break;
    }
  *nfd = 0;
  size_t off = 0;
  bound[0] = '\0';
  int last_errno = 0;
  for (const struct addrinfo* ai = res; ai && rc == HT_OK && *nfd < MAX_LISTEN; ai = ai->ai_next) {
    char t[128];
    addr_text(ai->ai_addr, ai->ai_addrlen, t, sizeof t);
    if (strstr(bound, t)) continue; /* the same address twice */
    const int fd = socket(ai->ai_family, ai->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, ai->ai_protocol);
    if (fd < 0) {
      last_errno = errno;
      continue;
    }
    const int one = 1;
    setsockopt(fd, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    if (ai->ai_family == AF_INET6) setsockopt(fd, IPPROTO_IPV6, IPV6_V6ONLY, &one, sizeof one);
    if (bind(fd, ai->ai_addr, ai->ai_addrlen) || listen(fd, 64)) {
      last_errno = errno;
      close(fd);
      snprintf(err, n, "virtual bench: cannot listen on %s: %s", t, strerror(last_errno));
      if (last_errno == EADDRNOTAVAIL || last_errno == EAFNOSUPPORT) continue; /* try the others */
      rc = HT_EIO;
      break;
    }
    fds[(*nfd)++] = fd;
    if (off < bn) off += (size_t)snprintf(bound + off, bn - off, "%s%s", off ? ", " : "", t);
  }
  freeaddrinfo(res);
  if (rc == HT_OK && *nfd == 0) {
    if (!err[0])
      snprintf(err, n, "virtual bench: cannot listen on '%s': %s", host0, strerror(last_errno));
    rc = HT_EIO;
  }
  if (rc)
    for (int i = 0; i < *nfd; ++i) close(fds[i]);
  if (rc) *nfd = 0;
  return rc;
}

/*------------------------------------------------------------ the server */

static void drop(vbench* b, conn* cs, int* nc, int i) {
  close(cs[i].fd);
  vb_client_gone(&b->p, cs[i].id);
  cs[i] = cs[--*nc];
}

/* Reads what a connection has, serves every complete request in it.
 * Returns 0 to keep the connection, -1 to close it. */
static int serve_conn(vbench* b, conn* c, double now, int* cmd) {
  *cmd = 0;
  const ssize_t r = recv(c->fd, c->buf + c->len, sizeof c->buf - c->len, 0);
  if (r == 0) return -1;
  if (r < 0) return errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR ? 0 : -1;
  if (c->len == 0) c->t_partial = now;
  c->len += (size_t)r;
  while (c->len >= 7) {
    const unsigned proto = get16(c->buf + 2), ml = get16(c->buf + 4);
    if (proto != 0 || ml < 2 || ml > ADU_MAX - 6) return -1; /* not Modbus/TCP: no way to resync */
    const size_t fl = 6 + ml;
    if (c->len < fl) break;
    int applied = 0;
    const int sent = vb_serve(&b->p, c->id, c->fd, c->buf, fl, now, &applied);
    if (applied) *cmd = 1;
    if (sent) return -1; /* not reading its answers */
    memmove(c->buf, c->buf + fl, c->len - fl);
    c->len -= fl;
    c->t_active = now;
    c->t_partial = now;
  }
  if (c->len == 0) c->t_partial = -1;
  return 0;
}

static void vbench_free(vbench* b) {
  vb_policy_free(&b->p);
  if (b->own_w) ht_world_free(&b->w);
  free(b->y);
  free(b->u);
  free((void*)b->map);
  b->map = NULL;
}

/* the plant has reached the end the options give (t_end_s > 0) */
static int past_end(const vbench* b) {
  return b->o->t_end_s > 0 && ht_world_time(b->w) >= b->o->t_end_s - 1e-9;
}

int ht_virtual_bench_run(const ht_config* c, const ht_vbench_options* o, char* err, size_t n) {
  ht_vbench_options def;
  if (!o) {
    ht_vbench_options_default(&def);
    o = &def;
  }
  if (!c && !o->plant) return HT_EINVAL;
  if (err && n) err[0] = '\0';
  int rc = o->map ? ht_regmap_check(o->map, err, n) : HT_OK;
  if (rc) return rc;
  /* listening first (a client may connect while the plant is built) */
  int lfd[MAX_LISTEN], nl = 0;
  char bound[512];
  if ((rc = listen_all(o, lfd, &nl, bound, sizeof bound, err, n)) != 0) return rc;
  vbench b;
  memset(&b, 0, sizeof b);
  b.o = o;
  rc = build(c, &b, err, n);
  /* the map, bound to the plant: the one given, or the model's own */
  ht_regmap* map = rc ? NULL : malloc(sizeof *map);
  b.map = map;
  if (!rc && !map) rc = HT_ENOMEM;
  if (!rc) {
    if (o->map) {
      *map = *o->map;
      rc = ht_regmap_bind(map, b.w, err, n);
    } else {
      rc = ht_regmap_of_world(map, b.w, err, n);
    }
  }
  if (!rc) {
    b.y = calloc((size_t)map->ny + 1, sizeof *b.y);
    b.u = calloc((size_t)map->nu + 1, sizeof *b.u);
    if (!b.y || !b.u) rc = HT_ENOMEM;
  }
  const long wd = o->watchdog_periods > 0 ? o->watchdog_periods : 50;
  if (!rc) rc = vb_policy_init(&b.p, map, 0, wd, &o->safe);
  b.p.note = vmsg_cb;
  b.p.user = &b;
  if (rc) {
    if (rc == HT_ENOMEM) snprintf(err, n, "virtual bench: out of memory");
    for (int i = 0; i < nl; ++i) close(lfd[i]);
    vbench_free(&b);
    return rc;
  }
  publish(&b);
  const double wd_s = (double)wd * b.period_s;
  b.p.wd_s = wd_s;
  const double idle_s = o->idle_timeout_s > 0 ? o->idle_timeout_s : 30.0;
  const double frame_s = o->frame_timeout_s > 0 ? o->frame_timeout_s : 1.0;
  /* the plant built, before the first request; a view's threads (started
   * by the caller before) keep their normal priority */
  ht_realtime_request("virtual-bench", o->rt_priority, o->lock_memory, o->cpu, !o->lockstep, o->msg, NULL, NULL,
                      NULL);
  if (o->msg) {
    fprintf(o->msg, "hydrotherm: virtual-bench: listening on %s (%s, period %g s, watchdog %ld periods)\n",
            bound, o->lockstep ? "lock-step" : "real time", b.period_s, wd);
    fflush(o->msg);
  }
  conn cs[MAX_CLIENTS];
  int nc = 0;
  long next_id = 0;
  const double t0 = ht_monotonic_s();
  double deadline = t0 + b.period_s;
  const int until_gone = o->once || o->t_end_s > 0;
  ht_io_options client;
  ht_io_options_default(&client);
  const double gone_s = client.backoff_max_s; /* a reconnecting controller is back by then */
  int ended = 0;          /* the plant has reached t_end_s                        */
  int controlled = 0;     /* a client has controlled the bench                   */
  double gone_at = -1;    /* since when nobody is connected after a controller (-1) */
  const char* why = "a signal";
  rc = HT_OK;
  while (!(o->stop && *o->stop)) {
    double now = ht_monotonic_s();
    if (!ended && past_end(&b)) {
      ended = 1;
      if (b.p.owner < 0) {
        why = "t_end reached, nobody in control";
        break;
      }
      vmsg(&b, "t_end reached: the plant stops; serving until the controller has gone");
    }
    if (b.p.owner >= 0 || nc > 0) {
      controlled |= b.p.owner >= 0;
      gone_at = -1;
    } else if (controlled && gone_at < 0) {
      gone_at = now;
    }
    if (until_gone && gone_at >= 0 && now - gone_at >= gone_s) {
      why = "the controller has gone";
      break;
    }
    double wait = 0.05;
    if (!o->lockstep && !ended) wait = fmin(wait, fmax(0, deadline - now));
    if (until_gone && gone_at >= 0) wait = fmin(wait, fmax(0, gone_s - (now - gone_at)));
    if (b.p.armed && !b.p.tripped) wait = fmin(wait, fmax(0, wd_s - (now - b.p.last_cmd_s)));
    for (int i = 0; i < nc; ++i) {
      wait = fmin(wait, fmax(0, idle_s - (now - cs[i].t_active)));
      if (cs[i].t_partial >= 0) wait = fmin(wait, fmax(0, frame_s - (now - cs[i].t_partial)));
    }
    struct pollfd pf[MAX_LISTEN + MAX_CLIENTS];
    for (int i = 0; i < nl; ++i) pf[i] = (struct pollfd){lfd[i], POLLIN, 0};
    for (int i = 0; i < nc; ++i) pf[nl + i] = (struct pollfd){cs[i].fd, POLLIN, 0};
    const int np = poll(pf, (nfds_t)(nl + nc), (int)ceil(wait * 1e3));
    if (np < 0 && errno != EINTR) {
      snprintf(err, n, "virtual bench: poll: %s", strerror(errno));
      rc = HT_EIO;
      break;
    }
    now = ht_monotonic_s();
    /* the connections that were polled; new ones are served next round */
    const int polled = nc;
    int order[MAX_CLIENTS];
    long ids[MAX_CLIENTS];
    for (int i = 0; i < polled; ++i) {
      order[i] = pf[nl + i].revents;
      ids[i] = cs[i].id;
    }
    for (int p = 0; p < polled && np > 0 && rc == HT_OK; ++p) {
      if (!(order[p] & (POLLIN | POLLERR | POLLHUP))) continue;
      int i = 0;
      while (i < nc && cs[i].id != ids[p]) ++i;
      if (i == nc) continue;
      int cmd = 0;
      if (serve_conn(&b, &cs[i], now, &cmd)) {
        drop(&b, cs, &nc, i);
        continue;
      }
      if (!cmd) {
        publish(&b);
        continue;
      }
      /* an accepted command write fed the watchdog; the commands go to the
       * plant -- unless the watchdog has tripped (safe state until a reset) */
      if (b.p.cmd_due) {
        b.p.cmd_due = 0;
        apply_commands(&b, NULL);
      }
      if (o->lockstep && !ended && map->e[HT_RC_SEQ].present) {
        const double seq = ht_regmap_decode(map, HT_RC_SEQ, b.p.hold, NULL);
        for (int guard = 0; (double)b.k < seq && guard < 1000 && rc == HT_OK; ++guard)
          rc = step(&b, err, n);
      }
      publish(&b);
    }
    if (rc) break;
    for (int l = 0; l < nl && np > 0; ++l) {
      if (!(pf[l].revents & POLLIN)) continue;
      for (int guard = 0; guard < MAX_CLIENTS; ++guard) {
        const int fd = accept(lfd[l], NULL, NULL);
        if (fd < 0) break;
        fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) | O_NONBLOCK);
        fcntl(fd, F_SETFD, FD_CLOEXEC);
        if (nc == MAX_CLIENTS) { /* make room: the least recently active non-controller */
          int victim = -1;
          for (int i = 0; i < nc; ++i)
            if (cs[i].id != b.p.owner && (victim < 0 || cs[i].t_active < cs[victim].t_active)) victim = i;
          if (victim < 0) {
            close(fd);
            continue;
          }
          drop(&b, cs, &nc, victim);
        }
        const int one = 1;
        setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
        conn* nw = &cs[nc++];
        nw->fd = fd;
        nw->id = next_id++;
        nw->len = 0;
        nw->t_active = now;
        nw->t_partial = -1;
      }
    }
    /* per-connection timeouts */
    for (int i = 0; i < nc; ++i)
      if (now - cs[i].t_active > idle_s || (cs[i].t_partial >= 0 && now - cs[i].t_partial > frame_s)) {
        drop(&b, cs, &nc, i);
        --i;
      }
    if (vb_watchdog(&b.p, now)) {
      apply_commands(&b, &o->safe);
      publish(&b);
    }
    if (!o->lockstep && !ended && now >= deadline) {
      /* catch up at most a few periods, then re-anchor to the wall clock;
       * never past t_end (a late wake-up caught up beyond it by a period) */
      for (int guard = 0; now >= deadline && guard < 5 && rc == HT_OK && !past_end(&b); ++guard) {
        rc = step(&b, err, n);
        deadline += b.period_s;
      }
      if (now >= deadline) deadline = now + b.period_s;
    }
    if (rc) break;
  }
  for (int i = 0; i < nc; ++i) close(cs[i].fd);
  for (int i = 0; i < nl; ++i) close(lfd[i]);
  if (o->msg) {
    fprintf(o->msg, "hydrotherm: virtual-bench: stopped at t = %.3f s after %ld periods (%s)\n",
            ht_world_time(b.w), b.k, rc ? "a failure" : why);
    fflush(o->msg);
  }
  vbench_free(&b);
  return rc;
}
#endif /* HT_VBENCH_POLICY_ONLY */
#endif /* HT_HAVE_MODBUS */
