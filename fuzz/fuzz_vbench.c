/* fuzz_vbench.c -- the virtual bench's Modbus request policy (vb_serve and
 * vb_watchdog of plugin/io/virtual_bench.c, built without the plant and the
 * network server: HT_VBENCH_POLICY_ONLY), on the default register map.
 *
 * The input is a sequence of records, each one request:
 *   byte 0   bits 0-1 the client id (0-3); bit 2: that client disconnects
 *            before this request; bits 3-7: time advance, in 1/16 of the
 *            watchdog time (so 17 and more let an armed watchdog trip)
 *   byte 1   PDU length L (1-253; cut to what the input has left)
 *   L bytes  the PDU (function code and data); the MBAP header is added
 * Answers go to a socketpair that is drained after each request.
 *
 * Properties, against a model kept here from the requests alone:
 *   - every command register decodes inside the map's range (half a count of
 *     rounding), inject carries only its defined bits and never the reset bit;
 *   - the command block changes only by an accepted command write, by the
 *     owning client (or the first one, who then owns it); the owner is the
 *     model's owner;
 *   - the watchdog trips exactly when the model says (armed, no command for
 *     more than the watchdog time), a tripped watchdog stays tripped until a
 *     write of inject with the reset bit, and then holds the safe state (no
 *     commands to the plant) until the next command write;
 *   - while tripped, no commands go to the plant;
 *   - an answer, when one is sent, carries the request's transaction id. */
#include "fuzz_util.h"

#define HT_VBENCH_POLICY_ONLY 1
#ifndef HT_HAVE_MODBUS
#define HT_HAVE_MODBUS 1
#endif
#include "virtual_bench.c"

#include <fcntl.h>
#include <math.h>
#include <sys/socket.h>

#define NCLIENT 4

static int pair[2] = {-1, -1};

/* Drains the answer side; returns the bytes read (the first 8 in head). */
static size_t drain(uint8_t* head) {
  uint8_t buf[4096];
  size_t total = 0;
  for (;;) {
    const ssize_t r = recv(pair[1], buf, sizeof buf, 0);
    if (r <= 0) break;
    for (ssize_t i = 0; i < r && total + (size_t)i < 8; ++i) head[total + (size_t)i] = buf[i];
    total += (size_t)r;
  }
  return total;
}

static void check_ranges(const vb_policy* p) {
  for (int sig = HT_RS_NSENSORS; sig < HT_REG_NSIGNALS; ++sig) {
    const ht_reg_entry* e = &p->map->e[sig];
    if (!e->present) continue;
    const double v = ht_regmap_decode(p->map, sig, p->hold, NULL);
    const double tol = 0.5 * fabs(e->scale) * (1 + 1e-9);
    HT_FUZZ_CHECK(v >= e->lo - tol && v <= e->hi + tol, "%s = %g outside [%g, %g]",
                  ht_reg_signal_name(sig), v, e->lo, e->hi);
    if (sig == HT_RC_INJECT)
      HT_FUZZ_CHECK(((unsigned)v & ~3u) == 0, "inject holds 0x%x", (unsigned)v);
  }
}

/* Whether the request writes inject with the reset bit set. */
static int writes_reset(const vb_policy* p, const uint8_t* pdu, size_t pn) {
  if (p->inj < 0 || pn < 1) return 0;
  int addr = -1, qty = 0;
  size_t off = 0;
  if (pdu[0] == 6 && pn == 5) {
    addr = (int)get16(pdu + 1);
    qty = 1;
    off = 3;
  } else if (pdu[0] == 16 && pn >= 6) {
    addr = (int)get16(pdu + 1);
    qty = (int)get16(pdu + 3);
    off = 6;
  } else if (pdu[0] == 23 && pn >= 10) {
    addr = (int)get16(pdu + 5);
    qty = (int)get16(pdu + 7);
    off = 10;
  }
  if (addr < 0 || p->inj < addr || p->inj >= addr + qty) return 0;
  const size_t at = off + 2 * (size_t)(p->inj - addr);
  if (at + 2 > pn) return 0;
  return (get16(pdu + at) & HT_BENCH_INJECT_RESET) != 0;
}

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 65536) return 0;
  if (pair[0] < 0) {
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, pair) != 0) abort();
    fcntl(pair[1], F_SETFL, fcntl(pair[1], F_GETFL) | O_NONBLOCK);
    const int big = 1 << 20;
    setsockopt(pair[0], SOL_SOCKET, SO_SNDBUF, &big, sizeof big);
    setsockopt(pair[1], SOL_SOCKET, SO_RCVBUF, &big, sizeof big);
  }
  static ht_regmap map;
  static int have_map = 0;
  if (!have_map) {
    ht_regmap_default(&map);
    have_map = 1;
  }
  const double wd_s = 1.0;
  ht_actuators safe;
  memset(&safe, 0, sizeof safe);
  safe.u_fan_V = 10.0;
  vb_policy p;
  if (vb_policy_init(&p, &map, wd_s, 50, &safe) != HT_OK) abort();
  HT_FUZZ_CHECK(p.cmd_hi > p.cmd_lo, "default map has no command block");
  const int blk = p.cmd_hi - p.cmd_lo;
  uint16_t before[64];
  HT_FUZZ_CHECK(blk <= 64, "command block of %d registers", blk);

  /* the model */
  long owner = -1;
  int tripped = 0, armed = 0;
  double last_cmd = 0, now = 0;
  uint16_t tid = 0;

  size_t i = 0;
  while (i + 2 <= size) {
    const uint8_t a = data[i];
    size_t L = data[i + 1];
    i += 2;
    if (L == 0) L = 1;
    if (L > 253) L = 253;
    if (L > size - i) L = size - i;
    if (L == 0) break;
    const long client = a & 3;
    if (a & 4) {
      vb_client_gone(&p, client);
      if (owner == client) owner = -1;
    }
    now += (double)(a >> 3) * wd_s / 16.0;

    /* the watchdog, as the server checks it between requests */
    const int due = armed && !tripped && now - last_cmd > wd_s;
    const int fired = vb_watchdog(&p, now);
    HT_FUZZ_CHECK(fired == due, "watchdog fired %d, model %d (now %g, last %g)", fired, due, now,
                  last_cmd);
    if (fired) tripped = 1;
    HT_FUZZ_CHECK(p.tripped == tripped, "tripped %d, model %d", p.tripped, tripped);

    uint8_t q[ADU_MAX];
    ++tid;
    put16(q, tid);
    put16(q + 2, 0);
    put16(q + 4, (unsigned)L + 1);
    q[6] = 0xff;
    memcpy(q + 7, data + i, L);
    memcpy(before, p.hold + p.cmd_lo, sizeof *before * (size_t)blk);
    const int reset_req = writes_reset(&p, data + i, L);
    const long owner_before = p.owner;

    int cmd = 0;
    const int sent = vb_serve(&p, client, pair[0], q, 7 + L, now, &cmd);
    i += L;
    uint8_t head[8] = {0};
    const size_t got = drain(head);
    HT_FUZZ_CHECK(sent == 0, "answer not sent");
    if (got >= 2) HT_FUZZ_CHECK(get16(head) == tid, "answer tid %u for %u", get16(head), tid);
    const int refused = got >= 8 && (head[7] & 0x80);
    if (refused) HT_FUZZ_CHECK(!cmd, "command accepted but an exception answered");

    check_ranges(&p);
    const int changed = memcmp(before, p.hold + p.cmd_lo, sizeof *before * (size_t)blk) != 0;
    if (changed) HT_FUZZ_CHECK(cmd, "command block changed by a request not accepted as a command");
    if (cmd) {
      HT_FUZZ_CHECK(owner_before < 0 || owner_before == client,
                    "client %ld wrote the command block owned by %ld", client, owner_before);
      owner = client;
    }
    HT_FUZZ_CHECK(p.owner == owner, "owner %ld, model %ld", p.owner, owner);

    if (tripped && !p.tripped) {
      HT_FUZZ_CHECK(reset_req, "watchdog cleared by a request that is no reset write");
      HT_FUZZ_CHECK(!p.armed, "reset re-armed the watchdog");
      tripped = 0;
      armed = 0;
    }
    HT_FUZZ_CHECK(p.tripped == tripped, "tripped %d, model %d after a request", p.tripped, tripped);
    if (cmd && !tripped) {
      armed = 1;
      last_cmd = now;
    }
    HT_FUZZ_CHECK(p.armed == armed, "armed %d, model %d", p.armed, armed);
    if (tripped) HT_FUZZ_CHECK(!p.cmd_due, "commands for the plant while tripped");
    if (p.cmd_due) {
      HT_FUZZ_CHECK(cmd, "commands for the plant without a command write");
      /* the plant gets exactly the registers' commands */
      ht_actuators want = p.cmd;
      read_commands(&p);
      HT_FUZZ_CHECK(memcmp(&want, &p.cmd, sizeof want) == 0, "commands differ from the registers");
      p.cmd_due = 0;
    }
  }
  vb_policy_free(&p);
  return 0;
}
