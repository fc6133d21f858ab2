/* test_vbench_batch.c -- the virtual bench serves the requests that arrive
 * together (one segment) one at a time, in order, as if they had arrived
 * apart (plugin/io/virtual_bench.c, vb_serve).
 *
 * The case: a tripped watchdog, and the controlling client sends a command
 * write and then the reset in one segment.  The command came before the
 * reset, so it is not applied and does not arm the watchdog: the safe state
 * holds until the next command write, and the watchdog (not armed) does not
 * trip again.  (Before vb_serve, the commands of a segment were applied after
 * all of its requests: the reset behind the command re-armed the watchdog
 * and applied the stale command, and the watchdog tripped again 0.1 s later.)
 * Every wait is bounded; the server thread is stopped by its flag. */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include <modbus.h>

#include "ht_vbench_test.h"
#include "hydrotherm/hydrotherm.h"

static int status_bits(modbus_t* m) {
  uint16_t r[15]; /* status: input register 14 of the built-in map */
  assert_int_equal(modbus_read_input_registers(m, 0, 15, r), 15);
  return r[14];
}

/* Appends one request (MBAP + pdu) to q at *n. */
static void frame(uint8_t* q, size_t* n, uint16_t tid, const uint8_t* pdu, size_t pn) {
  uint8_t* f = q + *n;
  f[0] = (uint8_t)(tid >> 8);
  f[1] = (uint8_t)tid;
  f[2] = f[3] = 0;
  f[4] = 0;
  f[5] = (uint8_t)(pn + 1);
  f[6] = 0xFF;
  memcpy(f + 7, pdu, pn);
  *n += 7 + pn;
}

/* The default map's command block (0-7): fan 0 V, pump 5 V, 12 kW, seq. */
static size_t block_pdu(uint8_t* p, unsigned seq) {
  const uint16_t v[8] = {0, 5000, 12000, 0, 0, 0, (uint16_t)(seq >> 16), (uint16_t)seq};
  p[0] = 16;
  p[1] = 0, p[2] = 0;  /* address 0 */
  p[3] = 0, p[4] = 8;  /* 8 registers */
  p[5] = 16;
  for (int i = 0; i < 8; ++i) {
    p[6 + 2 * i] = (uint8_t)(v[i] >> 8);
    p[7 + 2 * i] = (uint8_t)v[i];
  }
  return 22;
}

/* Reads k answers (bounded); returns how many arrived. */
static int answers(int fd, int k) {
  uint8_t r[1024];
  size_t got = 0, want = 0;
  int n = 0;
  const double t0 = mono_s();
  while (n < k && mono_s() - t0 < 2.0) {
    struct pollfd p = {fd, POLLIN, 0};
    if (poll(&p, 1, 200) != 1) continue;
    const ssize_t m = recv(fd, r + got, sizeof r - got, 0);
    if (m <= 0) break;
    got += (size_t)m;
    for (;;) {
      if (got - want < 7) break;
      const size_t fl = 6 + ((size_t)r[want + 4] << 8 | r[want + 5]);
      if (got - want < fl) break;
      assert_false(r[want + 7] & 0x80); /* no exception */
      want += fl;
      ++n;
    }
  }
  return n;
}

static void test_command_then_reset_in_one_segment(void** st) {
  (void)st;
  server s;
  start(&s, "127.0.0.1", "127.0.0.1", 0, 10); /* real time, 10 periods = 0.1 s */
  const int fd = raw_connect("127.0.0.1", s.o.port);
  assert_true(fd >= 0);
  uint8_t q[256], pdu[64];
  size_t n = 0;
  frame(q, &n, 1, pdu, block_pdu(pdu, 1));
  assert_int_equal(send(fd, q, n, MSG_NOSIGNAL), (ssize_t)n);
  assert_int_equal(answers(fd, 1), 1); /* fd controls the bench */
  modbus_t* rd = modbus_new_tcp("127.0.0.1", s.o.port);
  assert_non_null(rd);
  assert_int_equal(modbus_connect(rd), 0);
  int tripped = 0;
  for (double t0 = mono_s(); mono_s() - t0 < 4 && !tripped; sleep_s(0.02))
    tripped = status_bits(rd) & HT_BENCH_STATUS_WATCHDOG;
  assert_true(tripped);
  /* one segment: the command write, then the reset */
  n = 0;
  frame(q, &n, 2, pdu, block_pdu(pdu, 2));
  const uint8_t reset[5] = {6, 0, 16, (uint8_t)(HT_BENCH_INJECT_RESET >> 8), 0};
  frame(q, &n, 3, reset, sizeof reset);
  assert_int_equal(send(fd, q, n, MSG_NOSIGNAL), (ssize_t)n);
  assert_int_equal(answers(fd, 2), 2);
  /* reset, not armed: five watchdog times later still not tripped */
  assert_false(status_bits(rd) & HT_BENCH_STATUS_WATCHDOG);
  sleep_s(0.5);
  assert_false(status_bits(rd) & HT_BENCH_STATUS_WATCHDOG);
  /* the next command write arms it again: it trips 0.1 s after */
  n = 0;
  frame(q, &n, 4, pdu, block_pdu(pdu, 3));
  assert_int_equal(send(fd, q, n, MSG_NOSIGNAL), (ssize_t)n);
  assert_int_equal(answers(fd, 1), 1);
  tripped = 0;
  for (double t0 = mono_s(); mono_s() - t0 < 4 && !tripped; sleep_s(0.02))
    tripped = status_bits(rd) & HT_BENCH_STATUS_WATCHDOG;
  assert_true(tripped);
  modbus_close(rd);
  modbus_free(rd);
  close(fd);
  stop(&s);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_command_then_reset_in_one_segment),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
