/* ht_vbench_test.h -- helpers of the virtual-bench tests (include after
 * <cmocka.h>): a virtual bench (Test 1) served from a thread on a free
 * loopback port, raw TCP connections to it, the monotonic clock. */
#ifndef HT_VBENCH_TEST_H
#define HT_VBENCH_TEST_H

#include <arpa/inet.h>
#include <math.h>
#include <netinet/in.h>
#include <pthread.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include "hydrotherm/hydrotherm.h"

static double mono_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static void sleep_s(double s) {
  struct timespec t = {(time_t)s, (long)((s - floor(s)) * 1e9)};
  nanosleep(&t, NULL);
}

static int free_port(void) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  struct sockaddr_in a;
  memset(&a, 0, sizeof a);
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t l = sizeof a;
  assert_int_equal(bind(fd, (struct sockaddr*)&a, sizeof a), 0);
  assert_int_equal(getsockname(fd, (struct sockaddr*)&a, &l), 0);
  close(fd);
  return ntohs(a.sin_port);
}

typedef struct server {
  ht_config* c;
  ht_vbench_options o;
  volatile sig_atomic_t stop;
  pthread_t th;
  int rc;
  volatile int done;      /* ht_virtual_bench_run has returned */
  char err[512];
  char host[64];
} server;

static void* server_main(void* p) {
  server* s = p;
  s->rc = ht_virtual_bench_run(s->c, &s->o, s->err, sizeof s->err);
  __atomic_store_n(&s->done, 1, __ATOMIC_SEQ_CST);
  return NULL;
}

static int raw_connect(const char* host, int port) {
  const int v6 = strchr(host, ':') != NULL;
  const int fd = socket(v6 ? AF_INET6 : AF_INET, SOCK_STREAM, 0);
  int rc;
  if (v6) {
    struct sockaddr_in6 a;
    memset(&a, 0, sizeof a);
    a.sin6_family = AF_INET6;
    a.sin6_port = htons((uint16_t)port);
    inet_pton(AF_INET6, host, &a.sin6_addr);
    rc = connect(fd, (struct sockaddr*)&a, sizeof a);
  } else {
    struct sockaddr_in a;
    memset(&a, 0, sizeof a);
    a.sin_family = AF_INET;
    a.sin_port = htons((uint16_t)port);
    inet_pton(AF_INET, host, &a.sin_addr);
    rc = connect(fd, (struct sockaddr*)&a, sizeof a);
  }
  if (rc) {
    close(fd);
    return -1;
  }
  return fd;
}

/* Starts the virtual bench (Test 1) on a free loopback port, with once
 * (ht_vbench_options); waits until it accepts connections on probe (an
 * address). */
static void start_once(server* s, const char* host, const char* probe, int lockstep, long wd, int once) {
  memset(s, 0, sizeof *s);
  s->c = ht_config_create();
  assert_non_null(s->c);
  ht_vbench_options_default(&s->o);
  snprintf(s->host, sizeof s->host, "%s", host);
  s->o.host = s->host;
  s->o.port = free_port();
  s->o.lockstep = lockstep;
  s->o.watchdog_periods = wd;
  s->o.stop = &s->stop;
  s->o.once = once;
  assert_int_equal(pthread_create(&s->th, NULL, server_main, s), 0);
  for (int i = 0; i < 200; ++i) {
    const int fd = raw_connect(probe, s->o.port);
    if (fd >= 0) {
      close(fd);
      return;
    }
    sleep_s(0.02);
  }
  fail_msg("the virtual bench did not listen within 4 s: %s", s->err);
}

/* Starts it serving until stopped. */
static void start(server* s, const char* host, const char* probe, int lockstep, long wd) {
  start_once(s, host, probe, lockstep, wd, 0);
}

static void stop(server* s) {
  s->stop = 1;
  pthread_join(s->th, NULL);
  ht_config_free(&s->c);
  if (s->rc) fail_msg("virtual bench: %s", s->err);
}

#endif
