/* test_bench_hostile.c -- `hydrotherm bench` (the program, $HT_CLI) against a
 * hostile Modbus/TCP bench on 127.0.0.1, written here on raw sockets: it
 * answers correctly for a while (so the controller writes its own, unsafe
 * commands: Test 1 starts with fan 0 V, pump 1.63 V, heaters 12 kW), then
 *   - its read answers go bad: a wrong transaction id, a wrong protocol id,
 *     an MBAP length of 65535, a wrong byte count, the connection closed in
 *     the middle of an answer (writes and read-backs are still answered):
 *     the last command write the bench received is the safe state
 *     (docs/register-map.md: fan, pump 10 V = 10000 counts, heaters 0 W,
 *     poppets 15, duties 10000), stderr says it was confirmed, exit 1;
 *   - it never answers a write: the run ends within the documented bound,
 *     exit 1, and stderr and the log say "safe state NOT confirmed" and claim
 *     nothing else (no "written and confirmed", no "held");
 *   - every answer 0.45 s late (inside the 0.5 s timeout, far beyond the
 *     10 ms period): the run ends within the bound with the safe state
 *     written and confirmed, exit 1;
 *   - every answer one byte per 0.3 s (each byte inside the timeout, the
 *     whole answer not): the run ends within the bound, the safe state was
 *     sent (and is reported NOT confirmed), exit 1.
 * The bound (README, docs/register-map.md): a wall-clock run ends within
 * duration + give_up + 10 x timeout.  And the address parser shared by --io
 * and --listen (ht_net_addr_parse): octal, hex and short IPv4 forms refused,
 * IPv4-mapped accepted as the IPv4 address, ports 1-65535.
 * Every wait is bounded: the bench thread stops by itself after 40 s, a
 * program that has not ended after 30 s is killed (and the test fails).
 */
#define _GNU_SOURCE
#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <setjmp.h>
#include <signal.h>
#include <spawn.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "hydrotherm/hydrotherm.h"

extern char** environ;

enum mode { BAD_TID, BAD_PROTO, LEN_65535, BAD_BYTECOUNT, CLOSE_MID, NO_WRITE, SLOW, DRIP };
static const char* const k_mode_name[] = {"bad transaction id", "bad protocol id", "MBAP length 65535",
                                          "bad byte count", "closed mid-frame", "never answers writes",
                                          "0.45 s slow", "one byte per 0.3 s"};

#define MAX_WRITES 100000
typedef struct bench {
  enum mode mode;
  int good_reads;           /* read answers served correctly before the mode starts */
  int lfd, port;
  pthread_t th;
  volatile int stop;
  uint16_t hold[32];
  int reads;
  uint32_t ms;
  int nwrites;              /* command-block writes received (answered or not) */
  uint16_t first[8], last[8];
  int nconn;
} bench;

static double mono_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void nap(double s) {
  struct timespec t = {(time_t)s, (long)((s - (double)(time_t)s) * 1e9)};
  while (nanosleep(&t, &t) == EINTR) {
  }
}

static unsigned get16(const uint8_t* p) { return (unsigned)p[0] << 8 | p[1]; }
static void put16(uint8_t* p, unsigned v) {
  p[0] = (uint8_t)(v >> 8);
  p[1] = (uint8_t)v;
}

/* n bytes within 2 s (0), or the peer closed / stop (-1) */
static int recv_n(bench* b, int fd, uint8_t* p, size_t n) {
  size_t got = 0;
  const double end = mono_s() + 2.0;
  while (got < n) {
    if (b->stop || mono_s() > end) return -1;
    struct pollfd pf = {fd, POLLIN, 0};
    if (poll(&pf, 1, 50) <= 0) continue;
    const ssize_t k = recv(fd, p + got, n - got, 0);
    if (k <= 0) return -1;
    got += (size_t)k;
  }
  return 0;
}

/* The client has closed (or sent something) on fd within s seconds. */
static int peer_moved(int fd, double s) {
  struct pollfd pf = {fd, POLLIN, 0};
  return poll(&pf, 1, (int)(s * 1e3)) > 0;
}

/* Sends an answer the way the mode says; -1 when the connection is done. */
static int answer(bench* b, int fd, const uint8_t* r, size_t n, int hostile) {
  if (hostile && b->mode == SLOW) nap(0.45);
  if (hostile && b->mode == DRIP) {
    for (size_t i = 0; i < n; ++i) {
      if (send(fd, r + i, 1, MSG_NOSIGNAL) != 1) return -1;
      if (i + 1 < n && peer_moved(fd, 0.3)) return -1; /* gave up on it: closed */
    }
    return 0;
  }
  if (hostile && b->mode == CLOSE_MID) {
    send(fd, r, n / 2, MSG_NOSIGNAL);
    return -1;
  }
  return send(fd, r, n, MSG_NOSIGNAL) == (ssize_t)n ? 0 : -1;
}

static void serve(bench* b, int fd) {
  for (;;) {
    uint8_t q[300], r[300];
    if (recv_n(b, fd, q, 7)) return;
    const unsigned len = get16(q + 4);
    if (len < 2 || len > 254 || recv_n(b, fd, q + 7, len - 1)) return;
    const uint8_t fc = q[7];
    const unsigned addr = get16(q + 8), qty = get16(q + 10);
    memcpy(r, q, 7);
    uint8_t* pdu = r + 7;
    size_t pn;
    int hostile = b->reads >= b->good_reads && b->mode != NO_WRITE;
    if (fc == 0x04) {
      uint16_t in[32];
      memset(in, 0, sizeof in);
      b->ms += 10;
      in[0] = (uint16_t)(b->ms >> 16);
      in[1] = (uint16_t)b->ms;
      in[2] = in[3] = in[4] = 30000; /* 300 K */
      in[13] = (uint16_t)b->reads;
      b->reads++;
      pdu[0] = fc;
      pdu[1] = (uint8_t)(2 * qty);
      for (unsigned i = 0; i < qty; ++i) put16(pdu + 2 + 2 * i, addr + i < 32 ? in[addr + i] : 0);
      pn = 2 + 2 * qty;
      put16(r + 4, (unsigned)pn + 1);
      if (hostile && b->mode == BAD_TID) put16(r, get16(q) + 1);
      if (hostile && b->mode == BAD_PROTO) put16(r + 2, 1);
      if (hostile && b->mode == LEN_65535) put16(r + 4, 65535);
      if (hostile && b->mode == BAD_BYTECOUNT) pdu[1] = (uint8_t)(2 * qty - 2);
    } else if (fc == 0x10 || fc == 0x06) {
      if (fc == 0x10) {
        for (unsigned i = 0; i < qty && addr + i < 32; ++i) b->hold[addr + i] = (uint16_t)get16(q + 13 + 2 * i);
        if (addr == 0 && qty >= 6) {
          if (b->nwrites == 0) memcpy(b->first, b->hold, sizeof b->first);
          memcpy(b->last, b->hold, sizeof b->last);
          b->nwrites++;
        }
      }
      memcpy(pdu, q + 7, 5);
      pn = 5;
      put16(r + 4, (unsigned)pn + 1);
      if (b->mode == NO_WRITE) continue; /* never answered */
    } else if (fc == 0x03) {
      pdu[0] = fc;
      pdu[1] = (uint8_t)(2 * qty);
      for (unsigned i = 0; i < qty; ++i) put16(pdu + 2 + 2 * i, addr + i < 32 ? b->hold[addr + i] : 0);
      pn = 2 + 2 * qty;
      put16(r + 4, (unsigned)pn + 1);
    } else {
      pdu[0] = (uint8_t)(fc | 0x80);
      pdu[1] = 1;
      pn = 2;
      put16(r + 4, 3);
    }
    /* malformed modes spoil read answers only; slow and drip spoil all */
    const int spoil = hostile && (fc == 0x04 || b->mode == SLOW || b->mode == DRIP);
    if (answer(b, fd, r, 7 + pn, spoil)) return;
  }
}

static void* bench_main(void* arg) {
  bench* b = arg;
  const double end = mono_s() + 40;
  while (!b->stop && mono_s() < end) {
    struct pollfd pf = {b->lfd, POLLIN, 0};
    if (poll(&pf, 1, 50) != 1) continue;
    const int fd = accept(b->lfd, NULL, NULL);
    if (fd < 0) continue;
    b->nconn++;
    serve(b, fd);
    close(fd);
  }
  return NULL;
}

static void bench_start(bench* b, enum mode m, int good_reads) {
  memset(b, 0, sizeof *b);
  b->mode = m;
  b->good_reads = good_reads;
  b->lfd = socket(AF_INET, SOCK_STREAM, 0);
  assert_true(b->lfd >= 0);
  struct sockaddr_in a;
  memset(&a, 0, sizeof a);
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t l = sizeof a;
  assert_int_equal(bind(b->lfd, (struct sockaddr*)&a, sizeof a), 0); /* port 0: a free one */
  getsockname(b->lfd, (struct sockaddr*)&a, &l);
  b->port = ntohs(a.sin_port);
  assert_int_equal(listen(b->lfd, 8), 0);
  assert_int_equal(pthread_create(&b->th, NULL, bench_main, b), 0);
}

static void bench_stop(bench* b) {
  b->stop = 1;
  pthread_join(b->th, NULL);
  close(b->lfd);
}

/* The safe state in the built-in map's counts: fan, pump 10 V, heaters 0 W,
 * poppets 0b1111, duties 1. */
static const uint16_t k_safe[6] = {10000, 10000, 0, 15, 10000, 10000};

static int is_safe(const uint16_t* h) { return memcmp(h, k_safe, sizeof k_safe) == 0; }

static char* slurp(const char* path) {
  FILE* f = fopen(path, "r");
  if (!f) return strdup("");
  static char buf[1 << 20];
  const size_t n = fread(buf, 1, sizeof buf - 1, f);
  fclose(f);
  buf[n] = '\0';
  return strdup(buf);
}

typedef struct run {
  int status;      /* exit status, or -1 when killed at the deadline */
  double wall_s;
  char* err;       /* stderr */
  char* log;       /* --out */
} run;

static const double k_duration = 2, k_give_up = 1, k_timeout = 0.5;

/* hydrotherm bench test01 --duration 2 --give-up 1 against port; 30 s at most */
static void run_bench(int port, run* out) {
  const char* cli = getenv("HT_CLI");
  if (!cli) skip();
  char uri[64], dur[16], gu[16], to[16], errp[] = "/tmp/ht_hostile_err_XXXXXX", logp[] = "/tmp/ht_hostile_log_XXXXXX.csv";
  close(mkstemp(errp));
  close(mkstemps(logp, 4));
  snprintf(uri, sizeof uri, "modbus-tcp://127.0.0.1:%d", port);
  snprintf(dur, sizeof dur, "%g", k_duration);
  snprintf(gu, sizeof gu, "%g", k_give_up);
  snprintf(to, sizeof to, "%g", k_timeout);
  char* argv[] = {(char*)cli, "bench", "examples/thesis/test01.yaml", "--io", uri, "--duration", dur,
                  "--give-up", gu, "--timeout", to, "--out", logp, NULL};
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, errp, O_WRONLY | O_TRUNC, 0);
  pid_t pid;
  const double t0 = mono_s();
  assert_int_equal(posix_spawn(&pid, cli, &fa, NULL, argv, environ), 0);
  posix_spawn_file_actions_destroy(&fa);
  int st = 0;
  out->status = -1;
  for (;;) {
    const pid_t w = waitpid(pid, &st, WNOHANG);
    if (w == pid) {
      out->status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      break;
    }
    if (mono_s() - t0 > 30) {
      kill(pid, SIGKILL);
      waitpid(pid, &st, 0);
      break;
    }
    nap(0.01);
  }
  out->wall_s = mono_s() - t0;
  out->err = slurp(errp);
  out->log = slurp(logp);
  unlink(errp);
  unlink(logp);
}

static void run_free(run* r) {
  free(r->err);
  free(r->log);
}

/* the documented bound of a wall-clock run, and 1 s for the program to start */
static double bound_s(void) { return k_duration + k_give_up + 10 * k_timeout + 1.0; }

static void show(const bench* b, const run* r) {
  print_message("%s: exit %d after %.2f s (bound %.2f s), %d command writes received, %d connections, "
                "first fan/pump/heater %u/%u/%u, last %u/%u/%u\n  stderr: %s",
                k_mode_name[b->mode], r->status, r->wall_s, bound_s(), b->nwrites, b->nconn, b->first[0],
                b->first[1], b->first[2], b->last[0], b->last[1], b->last[2], r->err);
}

/* Read answers go bad after 20 good periods; writes still work. */
static void malformed_reads(enum mode m) {
  bench b;
  bench_start(&b, m, 20);
  run r;
  run_bench(b.port, &r);
  bench_stop(&b);
  show(&b, &r);
  assert_true(b.nwrites >= 2);
  assert_false(is_safe(b.first)); /* the controller's own commands came first */
  assert_true(is_safe(b.last));   /* what the bench was left with */
  assert_int_equal(r.status, 1);
  assert_non_null(strstr(r.err, "safe state written and confirmed (read back)"));
  assert_null(strstr(r.err, "NOT confirmed"));
  assert_non_null(strstr(r.log, "# safe state written and confirmed (read back) at t_s="));
  assert_true(r.wall_s < bound_s());
  run_free(&r);
}

static void test_bad_transaction_id(void** st) {
  (void)st;
  malformed_reads(BAD_TID);
}
static void test_bad_protocol_id(void** st) {
  (void)st;
  malformed_reads(BAD_PROTO);
}
static void test_mbap_length_65535(void** st) {
  (void)st;
  malformed_reads(LEN_65535);
}
static void test_bad_byte_count(void** st) {
  (void)st;
  malformed_reads(BAD_BYTECOUNT);
}
static void test_closed_mid_frame(void** st) {
  (void)st;
  malformed_reads(CLOSE_MID);
}

/* Nothing may claim a safe state that was not confirmed. */
static void assert_no_claim(const run* r) {
  assert_non_null(strstr(r->err, "safe state NOT confirmed"));
  assert_null(strstr(r->err, "written and confirmed"));
  assert_null(strstr(r->err, "held"));
  assert_null(strstr(r->err, "safe state written"));
  assert_non_null(strstr(r->log, "# safe state NOT confirmed at t_s="));
  assert_null(strstr(r->log, "written and confirmed"));
}

static void test_never_answers_writes(void** st) {
  (void)st;
  bench b;
  bench_start(&b, NO_WRITE, 0);
  run r;
  run_bench(b.port, &r);
  bench_stop(&b);
  show(&b, &r);
  assert_int_equal(r.status, 1);
  assert_true(b.nwrites >= 2);
  assert_true(is_safe(b.last)); /* the safe state was sent, though never acknowledged */
  assert_no_claim(&r);
  assert_true(r.wall_s < bound_s());
  run_free(&r);
}

static void test_slow_bench(void** st) {
  (void)st;
  bench b;
  bench_start(&b, SLOW, 20);
  run r;
  run_bench(b.port, &r);
  bench_stop(&b);
  show(&b, &r);
  assert_int_equal(r.status, 1);
  assert_false(is_safe(b.first));
  assert_true(is_safe(b.last));
  /* 0.45 s is inside the timeout: the write and its read-back are answered */
  assert_non_null(strstr(r.err, "safe state written and confirmed (read back)"));
  assert_true(r.wall_s < bound_s());
  run_free(&r);
}

static void test_byte_drip(void** st) {
  (void)st;
  bench b;
  bench_start(&b, DRIP, 20);
  run r;
  run_bench(b.port, &r);
  bench_stop(&b);
  show(&b, &r);
  assert_int_equal(r.status, 1);
  assert_false(is_safe(b.first));
  assert_true(is_safe(b.last));
  assert_no_claim(&r);
  assert_true(r.wall_s < bound_s());
  run_free(&r);
}

/* ht_net_addr_parse: the one parser of --io and --listen */
static void refused(const char* s, int port_optional, const char* says) {
  ht_net_addr a;
  char err[512] = "";
  const int rc = ht_net_addr_parse(s, port_optional, &a, err, sizeof err);
  print_message("'%s': %d %s\n", s, rc, err);
  assert_int_equal(rc, HT_EINVAL);
  assert_non_null(strstr(err, says));
}

static void accepted(const char* s, int port_optional, const char* host, int port, int family, int mapped) {
  ht_net_addr a;
  char err[512] = "";
  const int rc = ht_net_addr_parse(s, port_optional, &a, err, sizeof err);
  if (rc) fail_msg("'%s': %s", s, err);
  assert_string_equal(a.host, host);
  assert_int_equal(a.port, port);
  assert_int_equal(a.family, family);
  assert_int_equal(a.v4mapped, mapped);
}

static void test_address_parser(void** st) {
  (void)st;
  const char* v4 = "expected a dotted-decimal IPv4 address";
  refused("0127.0.0.1:1502", 0, "'0127.0.0.1': ");
  refused("0127.0.0.1:1502", 0, v4);
  refused("127.0.0.01:1502", 0, v4);
  refused("0x7f.0.0.1:1502", 0, v4);
  refused("0x7f000001:1502", 0, v4);
  refused("127.1:1502", 0, v4);
  refused("127.0.1:1502", 0, v4);
  refused("2130706433:1502", 0, v4);
  refused("256.0.0.1:1502", 0, v4);
  refused("127.0.0.1.:1502", 0, v4);
  refused("1.2.3.4.5:1502", 0, v4);
  refused("127.0.0.1:0", 0, "port '0': expected a decimal number 1-65535");
  refused("127.0.0.1:65536", 0, "port '65536'");
  refused("127.0.0.1:+1", 0, "port '+1'");
  refused("127.0.0.1:0x10", 0, "port '0x10'");
  refused("127.0.0.1:", 0, "port ''");
  refused("127.0.0.1", 0, "expected HOST:PORT");
  refused("1502", 0, "expected HOST:PORT");
  refused("::1:1502", 0, "an IPv6 address goes in brackets");
  refused("[::1]", 0, "expected HOST:PORT");
  refused("[::g]:1502", 0, "is not an IPv6 address");
  refused("[::ffff:0127.0.0.1]:1502", 0, "is not an IPv6 address");
  refused("[127.0.0.1]:1502", 0, "is not an IPv6 address");
  refused("bad_name:1502", 0, v4);
  accepted("127.0.0.1:1502", 0, "127.0.0.1", 1502, 4, 0);
  accepted("10.0.0.255:1", 0, "10.0.0.255", 1, 4, 0);
  accepted("0.0.0.0:65535", 0, "0.0.0.0", 65535, 4, 0);
  accepted("[::1]:1502", 0, "::1", 1502, 6, 0);
  accepted("[0:0:0:0:0:0:0:1]:1502", 0, "::1", 1502, 6, 0);
  accepted("[::ffff:127.0.0.1]:1502", 0, "127.0.0.1", 1502, 4, 1);
  accepted("[::FFFF:7f00:1]:1502", 0, "127.0.0.1", 1502, 4, 1);
  accepted("localhost:1502", 0, "localhost", 1502, 0, 0);
  accepted("1502", 1, "127.0.0.1", 1502, 4, 0);
  accepted("[::1]:7", 1, "::1", 7, 6, 0);
  refused("0", 1, "port '0'");
  refused("127.1", 1, "expected [HOST:]PORT");
  refused("127.1:1502", 1, v4);
  /* what ht_io_open does with them: refused as bad input, before any connect */
  ht_io io;
  char err[512] = "";
  assert_int_equal(ht_io_open("modbus-tcp://0127.0.0.1:1502", NULL, &io, err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "'0127.0.0.1': expected a dotted-decimal"));
}

int main(void) {
  signal(SIGPIPE, SIG_IGN);
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_address_parser),
      cmocka_unit_test(test_bad_transaction_id),
      cmocka_unit_test(test_bad_protocol_id),
      cmocka_unit_test(test_mbap_length_65535),
      cmocka_unit_test(test_bad_byte_count),
      cmocka_unit_test(test_closed_mid_frame),
      cmocka_unit_test(test_never_answers_writes),
      cmocka_unit_test(test_slow_bench),
      cmocka_unit_test(test_byte_drip),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
