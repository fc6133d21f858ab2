/* test_io_modbus.c -- the Modbus/TCP client backend (ht_io_open
 * "modbus-tcp://") against a bench on loopback that answers with malformed
 * responses, written here byte by byte on a raw socket.
 *
 * A well-formed bench is read and written without a fault; then each of
 * these is a fault (the read or write fails, the message says what was
 * wrong) and a malformed answer closes the link: an MBAP length of 65535; a
 * write echo with the wrong address; a write echo with the wrong quantity; a
 * transaction id that is not the request's; a byte count that is not the
 * quantity asked for; an exception answer (the link is kept); bench time that
 * goes backwards.  An answer that comes after the timeout is not taken for
 * the answer to the next request (the client reconnects; the bench here
 * answers the late request first, as a slow bench would).  A host that does
 * not resolve is bad input (HT_EINVAL); [::1]:PORT connects over IPv6.
 * Every wait is bounded (the fake bench gives up after 5 s).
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

#include "hydrotherm/hydrotherm.h"

enum mode { OK, LEN_65535, ECHO_ADDR, ECHO_COUNT, BAD_TID, BAD_BYTECOUNT, EXCEPTION, TIME_BACK, LATE };

typedef struct fake {
  enum mode mode;
  int v6;
  int lfd;
  int port;
  pthread_t th;
  int reads;
} fake;

static double mono_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int recv_n(int fd, uint8_t* p, size_t n, double deadline) {
  size_t got = 0;
  while (got < n) {
    struct pollfd pf = {fd, POLLIN, 0};
    const double left = deadline - mono_s();
    if (left <= 0 || poll(&pf, 1, (int)(left * 1e3) + 1) <= 0) return -1;
    const ssize_t k = recv(fd, p + got, n - got, 0);
    if (k <= 0) return -1;
    got += (size_t)k;
  }
  return 0;
}

static void put16(uint8_t* p, unsigned v) {
  p[0] = (uint8_t)(v >> 8);
  p[1] = (uint8_t)v;
}

static void* fake_main(void* arg) {
  fake* f = arg;
  const double deadline = mono_s() + 5;
  /* LATE: a second connection is served after the first has gone */
  for (int conn = 0; conn < (f->mode == LATE ? 2 : 1); ++conn) {
  struct pollfd pf = {f->lfd, POLLIN, 0};
  if (poll(&pf, 1, 5000) != 1) return NULL;
  const int fd = accept(f->lfd, NULL, NULL);
  if (fd < 0) return NULL;
  for (;;) {
    uint8_t q[300], r[300];
    if (recv_n(fd, q, 7, deadline)) break;
    const unsigned len = (unsigned)q[4] << 8 | q[5];
    if (len < 2 || len > 254 || recv_n(fd, q + 7, len - 1, deadline)) break;
    const uint8_t fc = q[7];
    memcpy(r, q, 7);
    size_t pn = 0;
    uint8_t* pdu = r + 7;
    if (fc == 0x04) {
      const unsigned addr = (unsigned)q[8] << 8 | q[9], qty = (unsigned)q[10] << 8 | q[11];
      uint16_t in[32];
      memset(in, 0, sizeof in);
      /* t_s in ms (u32, high word first): 1000 ms per read; backwards on the third */
      uint32_t ms = 1000u * (unsigned)(f->reads + 1);
      if (f->mode == TIME_BACK && f->reads == 2) ms = 500;
      in[0] = (uint16_t)(ms >> 16);
      in[1] = (uint16_t)ms;
      in[2] = in[3] = in[4] = 30000; /* 300 K */
      in[12] = 0;
      in[13] = (uint16_t)f->reads;
      f->reads++;
      pdu[0] = fc;
      pdu[1] = (uint8_t)(2 * qty);
      for (unsigned i = 0; i < qty && addr + i < 32; ++i) put16(pdu + 2 + 2 * i, in[addr + i]);
      pn = 2 + 2 * qty;
      if (f->mode == BAD_BYTECOUNT) pdu[1] = (uint8_t)(2 * qty - 2);
    } else if (fc == 0x10) {
      memcpy(pdu, q + 7, 5);
      pn = 5;
      if (f->mode == ECHO_ADDR) put16(pdu + 1, ((unsigned)q[8] << 8 | q[9]) + 1);
      if (f->mode == ECHO_COUNT) put16(pdu + 3, ((unsigned)q[10] << 8 | q[11]) - 1);
      if (f->mode == EXCEPTION) {
        pdu[0] = 0x90;
        pdu[1] = 3;
        pn = 2;
      }
    } else {
      pdu[0] = (uint8_t)(fc | 0x80);
      pdu[1] = 1;
      pn = 2;
    }
    put16(r + 4, (unsigned)pn + 1);
    if (f->mode == LEN_65535 && fc == 0x04) put16(r + 4, 65535);
    if (f->mode == BAD_TID) put16(r, ((unsigned)q[0] << 8 | q[1]) + 1000);
    if (f->mode == LATE && fc == 0x04 && f->reads == 1) {
      struct timespec t = {1, 500000000}; /* 1.5 s: after the client's 1 s timeout */
      nanosleep(&t, NULL);
    }
    if (send(fd, r, 7 + pn, MSG_NOSIGNAL) != (ssize_t)(7 + pn)) break;
  }
  close(fd);
  }
  return NULL;
}

static void fake_start(fake* f, enum mode m, int v6) {
  memset(f, 0, sizeof *f);
  f->mode = m;
  f->v6 = v6;
  f->lfd = socket(v6 ? AF_INET6 : AF_INET, SOCK_STREAM, 0);
  assert_true(f->lfd >= 0);
  if (v6) {
    struct sockaddr_in6 a;
    memset(&a, 0, sizeof a);
    a.sin6_family = AF_INET6;
    a.sin6_addr = in6addr_loopback;
    socklen_t l = sizeof a;
    assert_int_equal(bind(f->lfd, (struct sockaddr*)&a, sizeof a), 0);
    getsockname(f->lfd, (struct sockaddr*)&a, &l);
    f->port = ntohs(a.sin6_port);
  } else {
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    socklen_t l = sizeof a;
    assert_int_equal(bind(f->lfd, (struct sockaddr*)&a, sizeof a), 0);
    getsockname(f->lfd, (struct sockaddr*)&a, &l);
    f->port = ntohs(a.sin_port);
  }
  assert_int_equal(listen(f->lfd, 4), 0);
  assert_int_equal(pthread_create(&f->th, NULL, fake_main, f), 0);
}

static void fake_stop(fake* f) {
  pthread_join(f->th, NULL);
  close(f->lfd);
}

static void open_io(const fake* f, ht_io* io) {
  char uri[64], err[512] = "";
  snprintf(uri, sizeof uri, f->v6 ? "modbus-tcp://[::1]:%d" : "modbus-tcp://127.0.0.1:%d", f->port);
  ht_io_options o;
  ht_io_options_default(&o);
  o.timeout_s = 1.0;
  o.backoff_min_s = o.backoff_max_s = 10; /* no reconnection during the test */
  if (ht_io_open(uri, &o, io, err, sizeof err) != HT_OK) fail_msg("%s", err);
}

static void actuators(ht_actuators* a) {
  memset(a, 0, sizeof *a);
  a->u_fan_V = 5;
  a->u_pump_V = 5;
  a->Q_heater_W = 1000;
}

static void test_well_formed(void** st) {
  (void)st;
  for (int v6 = 0; v6 <= 1; ++v6) {
    fake f;
    fake_start(&f, OK, v6);
    ht_io io;
    open_io(&f, &io);
    ht_sensors s;
    ht_actuators a;
    actuators(&a);
    for (int k = 0; k < 3; ++k) {
      assert_int_equal(io.ops->read_sensors(io.content, k, &s), 0);
      assert_true(fabs(s.t_s - (k + 1)) < 1e-9);
      assert_true(fabs(s.T_engine_K - 300) < 1e-9);
      assert_int_equal(io.ops->write_actuators(io.content, k, &a), 0);
    }
    ht_io_close(&io);
    fake_stop(&f);
  }
}

/* The first read (and write) of a bench in mode m: which fails, and how. */
static void expect_fault(enum mode m, int on_write, const char* says, int link_kept) {
  fake f;
  fake_start(&f, m, 0);
  ht_io io;
  open_io(&f, &io);
  ht_sensors s;
  ht_actuators a;
  actuators(&a);
  int rc = io.ops->read_sensors(io.content, 0, &s);
  if (on_write) {
    assert_int_equal(rc, 0);
    rc = io.ops->write_actuators(io.content, 0, &a);
  }
  print_message("mode %d: rc %d: %s\n", (int)m, rc, ht_io_errmsg(&io));
  assert_true(rc < 0);
  assert_non_null(strstr(ht_io_errmsg(&io), says));
  assert_int_equal(ht_io_link_down(&io), !link_kept);
  ht_io_close(&io);
  fake_stop(&f);
}

static void test_malformed_responses_are_faults(void** st) {
  (void)st;
  expect_fault(LEN_65535, 0, "MBAP length 65535", 0);
  expect_fault(ECHO_ADDR, 1, "echo says address 1", 0);
  expect_fault(ECHO_COUNT, 1, "7 registers", 0);
  expect_fault(BAD_TID, 0, "transaction id", 0);
  expect_fault(BAD_BYTECOUNT, 0, "byte count", 0);
  expect_fault(EXCEPTION, 1, "exception 3", 1);
}

static void test_bench_time_backwards(void** st) {
  (void)st;
  fake f;
  fake_start(&f, TIME_BACK, 0);
  ht_io io;
  open_io(&f, &io);
  ht_sensors s;
  assert_int_equal(io.ops->read_sensors(io.content, 0, &s), 0);
  assert_int_equal(io.ops->read_sensors(io.content, 0, &s), 0);
  assert_true(io.ops->read_sensors(io.content, 0, &s) < 0); /* 2 s, then 0.5 s */
  print_message("%s\n", ht_io_errmsg(&io));
  assert_non_null(strstr(ht_io_errmsg(&io), "bench time went backwards"));
  ht_io_close(&io);
  fake_stop(&f);
}

/* The first read's answer comes 1.5 s late (timeout 1 s): the read is a
 * fault that keeps the link, and the next read returns the bench's answer to
 * that read (bench time 2 s), not the late one (1 s). */
static void test_late_answer_not_taken_for_the_next(void** st) {
  (void)st;
  fake f;
  fake_start(&f, LATE, 0);
  ht_io io;
  open_io(&f, &io);
  ht_sensors s;
  assert_true(io.ops->read_sensors(io.content, 0, &s) < 0);
  print_message("%s\n", ht_io_errmsg(&io));
  assert_non_null(strstr(ht_io_errmsg(&io), "timed out"));
  assert_int_equal(ht_io_link_down(&io), 0);
  assert_int_equal(io.ops->read_sensors(io.content, 1, &s), 0);
  print_message("the read after the timeout: bench time %.3f s\n", s.t_s);
  assert_true(fabs(s.t_s - 2.0) < 1e-9);
  ht_io_close(&io);
  fake_stop(&f);
}

static void test_host_that_does_not_resolve(void** st) {
  (void)st;
  ht_io io;
  char err[512] = "";
  assert_int_equal(ht_io_open("modbus-tcp://garbage.host.invalid:1502", NULL, &io, err, sizeof err),
                   HT_EINVAL);
  print_message("%s\n", err);
  assert_non_null(strstr(err, "'garbage.host.invalid' does not resolve"));
  assert_int_equal(ht_io_open("modbus-tcp://::1:1502", NULL, &io, err, sizeof err), HT_EINVAL);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_well_formed),
      cmocka_unit_test(test_malformed_responses_are_faults),
      cmocka_unit_test(test_bench_time_backwards),
      cmocka_unit_test(test_late_answer_not_taken_for_the_next),
      cmocka_unit_test(test_host_that_does_not_resolve),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
