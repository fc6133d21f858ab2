/* test_vbench_server.c -- the virtual bench's Modbus/TCP server against real
 * clients on loopback: libmodbus's own client (an independent implementation
 * of the protocol) and raw sockets for what no client library sends.
 *
 * Subtests (docs/register-map.md, "Who may write what" and "Safe state"):
 *   - rejected writes (exception 02 at address 1000, FC23 to address 5000)
 *     and writes of `inject` alone do not feed the watchdog: once tripped, the
 *     bench holds the safe state (status bit, and the fan spins up at 10 V);
 *     a command write does not clear it either; a reset by the controlling
 *     client does, and a reset by another client is refused (exception 06);
 *   - the bench client resets a trip left by a previous controller when its
 *     run starts (keeping the other inject bits) and reports one that trips
 *     during its run as a fault;
 *   - command registers outside the map's range (heater 65535 W, poppet bit
 *     4, fan 10.001 V) and partial writes of the command block are refused
 *     with exception 03 / 02 and store nothing;
 *   - one controlling client: a second writer gets exception 06, may read,
 *     and takes over once the first has gone;
 *   - once: the server ends by itself after its controller has gone and no
 *     client has been connected for the bench client's longest reconnection
 *     wait, not while a client is still connected, and not sooner;
 *   - more idle connections than the server has slots do not lock the
 *     controller out;
 *   - a client trickling a never-complete request does not stall the others
 *     (a controller with a 0.2 s timeout never times out), and it is closed
 *     after the frame timeout; an idle client is closed after the idle
 *     timeout; a frame that is not Modbus/TCP closes only its connection;
 *   - functions other than 03, 04, 06, 16 and 23 (a mask write to a command
 *     register, a coil write) get exception 01 and store nothing; read
 *     quantities outside 1..125 get exception 03;
 *   - listen addresses: localhost and [::1] serve; a name that does not
 *     resolve, 0127.0.0.1 and a non-loopback address without allow_remote
 *     are refused before anything is bound.
 * Every wait is bounded; the server thread is stopped by its flag.
 */
#define _POSIX_C_SOURCE 200809L
#include <arpa/inet.h>
#include <errno.h>
#include <math.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <setjmp.h>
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

static modbus_t* client(const server* s) {
  modbus_t* m = modbus_new_tcp("127.0.0.1", s->o.port);
  assert_non_null(m);
  modbus_set_response_timeout(m, 1, 0);
  assert_int_equal(modbus_connect(m), 0);
  return m;
}

/* The command block of the built-in map: fan V, pump V, heater W, poppets,
 * duties, seq (u32). */
static int write_block(modbus_t* m, double fan, double pump, unsigned heater, unsigned poppets,
                       uint32_t seq) {
  const uint16_t r[8] = {(uint16_t)lrint(fan * 1000), (uint16_t)lrint(pump * 1000), (uint16_t)heater,
                         (uint16_t)poppets, 0, 0, (uint16_t)(seq >> 16), (uint16_t)seq};
  return modbus_write_registers(m, 0, 8, r);
}

static int status_bits(modbus_t* m) {
  uint16_t r[15];
  if (modbus_read_input_registers(m, 0, 15, r) != 15) return -1;
  return r[14];
}

static double fan_rpm(modbus_t* m) {
  uint16_t r[15];
  if (modbus_read_input_registers(m, 0, 15, r) != 15) return NAN;
  return 0.1 * r[5];
}

static void test_watchdog_fed_only_by_accepted_commands(void** st) {
  (void)st;
  server s;
  start(&s, "127.0.0.1", "127.0.0.1", 0, 10); /* real time, 10 periods = 0.1 s */
  modbus_t* a = client(&s);
  assert_int_equal(write_block(a, 0.0, 5.0, 12000, 0, 0), 8);
  int tripped = 0;
  for (double t0 = mono_s(); mono_s() - t0 < 4 && !tripped; sleep_s(0.02))
    tripped = status_bits(a) & HT_BENCH_STATUS_WATCHDOG;
  assert_true(tripped);
  /* for 1 s: rejected writes and writes of inject alone, faster than the watchdog */
  const uint16_t one[1] = {0}, eight[8] = {0};
  uint16_t rd[8];
  long rejected = 0;
  for (double t0 = mono_s(); mono_s() - t0 < 1.0; sleep_s(0.01)) {
    if (modbus_write_registers(a, 1000, 1, one) < 0 && errno == EMBXILADD) ++rejected;
    assert_int_equal(modbus_write_register(a, 16, 0), 1); /* inject alone: accepted */
    if (modbus_write_and_read_registers(a, 5000, 8, eight, 0, 8, rd) < 0 && errno == EMBXILADD) ++rejected;
    assert_true(status_bits(a) & HT_BENCH_STATUS_WATCHDOG);
  }
  assert_true(rejected > 20);
  /* the safe state (fan 10 V) holds: the fan has spun up, not the stale 0 V */
  const double rpm = fan_rpm(a);
  print_message("fan after 1 s of rejected writes in the safe state: %.1f rpm\n", rpm);
  assert_true(rpm > 300);
  /* a command write is accepted but does not clear the trip */
  assert_int_equal(write_block(a, 0.0, 5.0, 12000, 0, 1), 8);
  assert_true(status_bits(a) & HT_BENCH_STATUS_WATCHDOG);
  /* another client may not reset it; the controlling client may */
  modbus_t* b = client(&s);
  assert_int_equal(modbus_write_register(b, 16, HT_BENCH_INJECT_RESET), -1);
  assert_int_equal(errno, EMBXSBUSY);
  assert_true(status_bits(b) & HT_BENCH_STATUS_WATCHDOG);
  assert_int_equal(modbus_write_register(a, 16, HT_BENCH_INJECT_RESET), 1);
  assert_false(status_bits(a) & HT_BENCH_STATUS_WATCHDOG);
  uint16_t inj = 1;
  assert_int_equal(modbus_read_registers(a, 16, 1, &inj), 1);
  assert_int_equal(inj, 0); /* the reset bit is not stored */
  modbus_close(b);
  modbus_free(b);
  modbus_close(a);
  modbus_free(a);
  stop(&s);
}

/* The bench client (ht_io_open): a trip left by a previous controller is reset
 * when a run starts; a trip during the run is a fault it reports. */
static void test_client_and_tripped_watchdog(void** st) {
  (void)st;
  server s;
  start(&s, "127.0.0.1", "127.0.0.1", 0, 10);
  modbus_t* a = client(&s);
  assert_int_equal(modbus_write_register(a, 16, HT_BENCH_INJECT_OPEN_TC_RADIATOR), 1);
  assert_int_equal(write_block(a, 0.0, 5.0, 12000, 0, 0), 8);
  modbus_close(a);
  modbus_free(a);
  a = client(&s);
  int tripped = 0;
  for (double t0 = mono_s(); mono_s() - t0 < 4 && !tripped; sleep_s(0.02))
    tripped = status_bits(a) & HT_BENCH_STATUS_WATCHDOG;
  assert_true(tripped);
  char uri[64], err[512] = "";
  snprintf(uri, sizeof uri, "modbus-tcp://127.0.0.1:%d", s.o.port);
  ht_io io;
  assert_int_equal(ht_io_open(uri, NULL, &io, err, sizeof err), HT_OK);
  ht_sensors sn;
  ht_actuators act;
  memset(&act, 0, sizeof act);
  assert_int_equal(io.ops->read_sensors(io.content, 0, &sn), 0); /* reset at the start */
  assert_int_equal(ht_io_bench_status(&io) & HT_BENCH_STATUS_WATCHDOG, 0);
  assert_false(status_bits(a) & HT_BENCH_STATUS_WATCHDOG);
  uint16_t inj = 0;
  assert_int_equal(modbus_read_registers(a, 16, 1, &inj), 1);
  assert_int_equal(inj, HT_BENCH_INJECT_OPEN_TC_RADIATOR); /* the other bits kept */
  assert_int_equal(io.ops->write_actuators(io.content, 0, &act), 0);
  tripped = 0;
  for (double t0 = mono_s(); mono_s() - t0 < 4 && !tripped; sleep_s(0.02))
    tripped = status_bits(a) & HT_BENCH_STATUS_WATCHDOG;
  assert_true(tripped);
  assert_true(io.ops->read_sensors(io.content, 1, &sn) < 0); /* during the run: a fault */
  print_message("%s\n", ht_io_errmsg(&io));
  assert_non_null(strstr(ht_io_errmsg(&io), "watchdog has tripped"));
  ht_io_close(&io);
  modbus_close(a);
  modbus_free(a);
  stop(&s);
}

static void test_out_of_range_and_partial_writes_refused(void** st) {
  (void)st;
  server s;
  start(&s, "127.0.0.1", "127.0.0.1", 1, 1000);
  modbus_t* a = client(&s);
  uint16_t h[8];
  assert_int_equal(write_block(a, 1.0, 2.0, 3000, 5, 0), 8);
  assert_int_equal(write_block(a, 1.0, 2.0, 65535, 5, 0), -1); /* 65535 W > 60000 W */
  assert_int_equal(errno, EMBXILVAL);
  assert_int_equal(write_block(a, 1.0, 2.0, 60001, 5, 0), -1);
  assert_int_equal(errno, EMBXILVAL);
  assert_int_equal(write_block(a, 1.0, 2.0, 3000, 16, 0), -1); /* poppet bits 0-3 only */
  assert_int_equal(errno, EMBXILVAL);
  assert_int_equal(write_block(a, 10.001, 2.0, 3000, 5, 0), -1);
  assert_int_equal(errno, EMBXILVAL);
  assert_int_equal(modbus_write_register(a, 16, 4), -1); /* an undefined inject bit */
  assert_int_equal(errno, EMBXILVAL);
  assert_int_equal(modbus_write_register(a, 2, 5000), -1); /* half a command block */
  assert_int_equal(errno, EMBXILADD);
  assert_int_equal(modbus_write_registers(a, 8, 1, h), -1); /* an unmapped register */
  assert_int_equal(errno, EMBXILADD);
  assert_int_equal(write_block(a, 10.0, 0.0, 60000, 15, 0), 8); /* the edges of the range */
  assert_int_equal(modbus_read_registers(a, 0, 8, h), 8);
  assert_int_equal(h[0], 10000);
  assert_int_equal(h[2], 60000);
  assert_int_equal(h[3], 15);
  assert_int_equal(write_block(a, 1.0, 2.0, 65535, 5, 0), -1);
  assert_int_equal(modbus_read_registers(a, 0, 8, h), 8);
  assert_int_equal(h[2], 60000); /* nothing of the refused write was stored */
  assert_int_equal(h[0], 10000);
  modbus_close(a);
  modbus_free(a);
  stop(&s);
}

static void test_one_controlling_client(void** st) {
  (void)st;
  server s;
  start(&s, "127.0.0.1", "127.0.0.1", 1, 100000);
  modbus_t* a = client(&s);
  modbus_t* b = client(&s);
  assert_int_equal(write_block(a, 1.0, 2.0, 3000, 0, 0), 8);
  assert_int_equal(write_block(b, 9.0, 9.0, 60000, 0, 0), -1);
  assert_int_equal(errno, EMBXSBUSY);
  uint16_t h[8];
  assert_int_equal(modbus_read_registers(b, 0, 8, h), 8); /* B may read */
  assert_int_equal(h[0], 1000);
  assert_int_equal(status_bits(b) >= 0, 1);
  assert_int_equal(write_block(a, 1.5, 2.0, 3000, 0, 0), 8); /* A still controls */
  modbus_close(a);
  modbus_free(a);
  int ok = 0;
  for (double t0 = mono_s(); mono_s() - t0 < 3 && !ok; sleep_s(0.02))
    ok = write_block(b, 3.0, 3.0, 1000, 0, 0) == 8;
  assert_true(ok); /* the controller has gone: B takes over */
  modbus_close(b);
  modbus_free(b);
  stop(&s);
}

/* once: the server ends by itself when the controller has gone and no client
 * has been connected for the bench client's longest wait between connection
 * attempts (ht_io_options.backoff_max_s); a client still connected (the
 * controller about to come back on a new connection) holds it up.  Only
 * lower bounds on time are asserted (a loaded machine ends it later, never
 * sooner). */
static void test_once_ends_when_the_controller_has_gone(void** st) {
  (void)st;
  server s;
  start_once(&s, "127.0.0.1", "127.0.0.1", 1, 100000, 1); /* lock-step, the watchdog out of the way */
  ht_io_options io;
  ht_io_options_default(&io);
  const double gone_s = io.backoff_max_s;
  modbus_t* a = client(&s);
  modbus_t* b = client(&s); /* connected, not in control */
  assert_int_equal(write_block(a, 1.0, 2.0, 3000, 0, 1), 8);
  modbus_close(a);
  modbus_free(a);
  sleep_s(1.5 * gone_s);
  assert_false(__atomic_load_n(&s.done, __ATOMIC_SEQ_CST)); /* b holds it up */
  int ok = 0;
  for (double t0 = mono_s(); mono_s() - t0 < 5 && !ok; sleep_s(0.02))
    ok = write_block(b, 3.0, 3.0, 1000, 0, 2) == 8;
  assert_true(ok); /* b takes control: the controller back */
  modbus_close(b);
  modbus_free(b);
  const double t_closed = mono_s();
  double t_done = -1;
  for (; mono_s() - t_closed < 30 && t_done < 0; sleep_s(0.01))
    if (__atomic_load_n(&s.done, __ATOMIC_SEQ_CST)) t_done = mono_s();
  if (t_done < 0) fail_msg("the virtual bench with once still serves 30 s after its controller left");
  print_message("once: ended %.3f s after the controller left (%.3f s without a client)\n", t_done - t_closed, gone_s);
  assert_true(t_done - t_closed >= gone_s - 1e-3);
  pthread_join(s.th, NULL);
  ht_config_free(&s.c);
  if (s.rc) fail_msg("virtual bench: %s", s.err);
}

static void test_idle_connections_do_not_lock_out(void** st) {
  (void)st;
  server s;
  start(&s, "127.0.0.1", "127.0.0.1", 1, 100000);
  int idle[40];
  for (int i = 0; i < 40; ++i) {
    idle[i] = raw_connect("127.0.0.1", s.o.port);
    assert_true(idle[i] >= 0);
  }
  sleep_s(0.2);
  modbus_t* a = client(&s);
  for (int k = 0; k < 10; ++k) {
    assert_int_equal(write_block(a, 1.0, 2.0, 3000, 0, (uint32_t)k), 8);
    assert_true(status_bits(a) >= 0);
  }
  /* and the idle ones do not push the controller out in turn */
  int more[8];
  for (int i = 0; i < 8; ++i) more[i] = raw_connect("127.0.0.1", s.o.port);
  sleep_s(0.2);
  assert_int_equal(write_block(a, 1.0, 2.0, 3000, 0, 10), 8);
  for (int i = 0; i < 8; ++i)
    if (more[i] >= 0) close(more[i]);
  for (int i = 0; i < 40; ++i) close(idle[i]);
  modbus_close(a);
  modbus_free(a);
  stop(&s);
}

/* Waits (bounded) for the server to close fd; returns 1 when it did. */
static int closed_by_server(int fd, double max_s) {
  for (double t0 = mono_s(); mono_s() - t0 < max_s;) {
    struct pollfd p = {fd, POLLIN, 0};
    if (poll(&p, 1, 50) == 1) {
      char c[64];
      const ssize_t r = recv(fd, c, sizeof c, 0);
      if (r <= 0) return 1;
    }
  }
  return 0;
}

static void test_partial_frames_and_timeouts(void** st) {
  (void)st;
  server s;
  memset(&s, 0, sizeof s);
  start(&s, "127.0.0.1", "127.0.0.1", 0, 100000);
  modbus_t* a = modbus_new_tcp("127.0.0.1", s.o.port);
  modbus_set_response_timeout(a, 0, 400000); /* 0.4 s: the old server stalled for the whole trickle */
  assert_int_equal(modbus_connect(a), 0);
  /* a client that trickles a request one byte at a time, never finishing */
  const int slow = raw_connect("127.0.0.1", s.o.port);
  assert_true(slow >= 0);
  const uint8_t req[12] = {0, 1, 0, 0, 0, 200, 0xFF, 0x04, 0, 0, 0, 15};
  int failures = 0, reads = 0;
  for (int i = 0; i < 12; ++i) {
    send(slow, req + i, 1, MSG_NOSIGNAL);
    for (int k = 0; k < 3; ++k, ++reads)
      if (status_bits(a) < 0) ++failures;
    sleep_s(0.03);
  }
  print_message("controller reads while another client trickles a request: %d of %d failed\n",
                failures, reads);
  assert_int_equal(failures, 0);
  close(slow);
  stop(&s);
  modbus_close(a);
  modbus_free(a);
  /* timeouts per connection */
  memset(&s, 0, sizeof s);
  s.c = ht_config_create();
  ht_vbench_options_default(&s.o);
  s.o.host = "127.0.0.1";
  s.o.port = free_port();
  s.o.lockstep = 1;
  s.o.idle_timeout_s = 0.3;
  s.o.frame_timeout_s = 0.3;
  s.o.stop = &s.stop;
  assert_int_equal(pthread_create(&s.th, NULL, server_main, &s), 0);
  int idle = -1;
  for (int i = 0; i < 200 && idle < 0; ++i, sleep_s(0.02)) idle = raw_connect("127.0.0.1", s.o.port);
  assert_true(idle >= 0);
  const int part = raw_connect("127.0.0.1", s.o.port);
  const int garbled = raw_connect("127.0.0.1", s.o.port);
  const int good = raw_connect("127.0.0.1", s.o.port);
  assert_true(part >= 0 && garbled >= 0 && good >= 0);
  send(part, req, 5, MSG_NOSIGNAL);
  const uint8_t bad[12] = {0, 1, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0x04, 0, 0, 0, 15}; /* protocol 0xFFFF, length 65535 */
  send(garbled, bad, sizeof bad, MSG_NOSIGNAL);
  /* a well-formed request on another connection is still served */
  const uint8_t rq[12] = {0, 7, 0, 0, 0, 6, 0xFF, 0x04, 0, 0, 0, 15};
  uint8_t rsp[64];
  assert_int_equal(send(good, rq, sizeof rq, MSG_NOSIGNAL), 12);
  struct pollfd p = {good, POLLIN, 0};
  assert_int_equal(poll(&p, 1, 2000), 1);
  assert_int_equal(recv(good, rsp, sizeof rsp, 0), 9 + 30);
  assert_int_equal(rsp[1], 7);
  assert_int_equal(rsp[7], 0x04);
  assert_true(closed_by_server(garbled, 3));
  assert_true(closed_by_server(part, 3));
  assert_true(closed_by_server(idle, 3));
  close(idle);
  close(part);
  close(garbled);
  close(good);
  stop(&s);
}

/* One raw request on fd; the answer's function code and first PDU byte (the
 * exception code of an exception answer). */
static void raw_request(int fd, const uint8_t* pdu, size_t pn, uint8_t* fc, uint8_t* b1) {
  uint8_t q[64], r[300];
  q[0] = 0x12;
  q[1] = 0x34;
  q[2] = q[3] = 0;
  q[4] = 0;
  q[5] = (uint8_t)(pn + 1);
  q[6] = 0xFF;
  memcpy(q + 7, pdu, pn);
  assert_int_equal(send(fd, q, 7 + pn, MSG_NOSIGNAL), (ssize_t)(7 + pn));
  struct pollfd p = {fd, POLLIN, 0};
  assert_int_equal(poll(&p, 1, 2000), 1);
  const ssize_t k = recv(fd, r, sizeof r, 0);
  assert_true(k >= 9);
  assert_int_equal(r[0], 0x12); /* the request's transaction id */
  assert_int_equal(r[1], 0x34);
  *fc = r[7];
  *b1 = r[8];
}

/* Functions the bench does not serve are refused with exception 01 (a mask
 * write would change a command register past the checks on writes), and
 * read quantities outside 1..125 with exception 03; nothing is stored. */
static void test_functions_not_served(void** st) {
  (void)st;
  server s;
  start(&s, "127.0.0.1", "127.0.0.1", 1, 100000);
  modbus_t* a = client(&s);
  assert_int_equal(write_block(a, 1.0, 2.0, 3000, 0, 0), 8);
  const int fd = raw_connect("127.0.0.1", s.o.port);
  assert_true(fd >= 0);
  uint8_t fc = 0, b1 = 0;
  const uint8_t mask[7] = {0x16, 0, 2, 0, 0, 0xFF, 0xFF}; /* heater register: AND 0, OR 0xFFFF */
  raw_request(fd, mask, sizeof mask, &fc, &b1);
  assert_int_equal(fc, 0x96);
  assert_int_equal(b1, 1);
  const uint8_t coil[5] = {0x05, 0, 0, 0xFF, 0};
  raw_request(fd, coil, sizeof coil, &fc, &b1);
  assert_int_equal(fc, 0x85);
  assert_int_equal(b1, 1);
  const uint8_t none[5] = {0x03, 0, 0, 0, 0}, many[5] = {0x04, 0, 0, 0, 126};
  raw_request(fd, none, sizeof none, &fc, &b1);
  assert_int_equal(fc, 0x83);
  assert_int_equal(b1, 3);
  raw_request(fd, many, sizeof many, &fc, &b1);
  assert_int_equal(fc, 0x84);
  assert_int_equal(b1, 3);
  uint16_t h[8];
  assert_int_equal(modbus_read_registers(a, 0, 8, h), 8);
  assert_int_equal(h[2], 3000);
  close(fd);
  modbus_close(a);
  modbus_free(a);
  stop(&s);
}

static void test_listen_addresses(void** st) {
  (void)st;
  server s;
  start(&s, "localhost", "127.0.0.1", 1, 1000);
  modbus_t* a = client(&s);
  assert_true(status_bits(a) >= 0);
  modbus_close(a);
  modbus_free(a);
  stop(&s);
  start(&s, "[::1]", "::1", 1, 1000);
  const int fd = raw_connect("::1", s.o.port);
  assert_true(fd >= 0);
  close(fd);
  assert_true(raw_connect("127.0.0.1", s.o.port) < 0); /* only what was asked */
  stop(&s);
  const char* refused[] = {"garbage.host.invalid", "0127.0.0.1", "127.1", "0.0.0.0", "::"};
  for (size_t i = 0; i < sizeof refused / sizeof refused[0]; ++i) {
    ht_config* c = ht_config_create();
    ht_vbench_options o;
    ht_vbench_options_default(&o);
    o.host = refused[i];
    o.port = free_port();
    char err[512] = "";
    assert_int_equal(ht_virtual_bench_run(c, &o, err, sizeof err), HT_EINVAL);
    print_message("%s: %s\n", refused[i], err);
    assert_non_null(strstr(err, refused[i]));
    ht_config_free(&c);
  }
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_watchdog_fed_only_by_accepted_commands),
      cmocka_unit_test(test_client_and_tripped_watchdog),
      cmocka_unit_test(test_out_of_range_and_partial_writes_refused),
      cmocka_unit_test(test_one_controlling_client),
      cmocka_unit_test(test_once_ends_when_the_controller_has_gone),
      cmocka_unit_test(test_idle_connections_do_not_lock_out),
      cmocka_unit_test(test_partial_frames_and_timeouts),
      cmocka_unit_test(test_functions_not_served),
      cmocka_unit_test(test_listen_addresses),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
