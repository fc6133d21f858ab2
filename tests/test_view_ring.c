/* test_view_ring.c -- the view's sample ring (plugin/view/ring.c) and its
 * request policy (plugin/view/policy.c).
 *
 * Subtests:
 *   - one thread: samples come out in order; a consumer that falls behind
 *     gets the newest ring-size samples and counts exactly the others lost;
 *     an empty ring gives nothing;
 *   - a producer thread pushing 2 000 000 samples and a consumer thread
 *     reading as it goes (and sometimes pausing): every sample read is whole
 *     (all its fields derived from one counter: no torn sample), in strictly
 *     increasing order, and read + lost = pushed;
 *   - the policy: GETs of the page and the events are served; actions need
 *     POST, the token, the server's own Host and (when sent) Origin; a
 *     read-only server refuses them; a long URL is 414.
 */
#define _POSIX_C_SOURCE 200809L
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#include <cmocka.h>

#include "hydrotherm/hydrotherm_view.h"

/* a sample whose every field is a function of k: torn ones show */
static void fill(ht_view_sample* s, uint64_t k) {
  double* f = (double*)s;
  for (int i = 0; i < HT_VIEW_NFIELDS; ++i) f[i] = (double)k * (i + 1) + i;
}

static int whole(const ht_view_sample* s, uint64_t* k) {
  const double* f = (const double*)s;
  *k = (uint64_t)f[0];
  for (int i = 0; i < HT_VIEW_NFIELDS; ++i)
    if (f[i] != (double)*k * (i + 1) + i) return 0;
  return 1;
}

static void test_single_thread(void** state) {
  (void)state;
  ht_view_ring* r = ht_view_ring_create(4); /* 16 */
  assert_non_null(r);
  ht_view_sample s;
  uint64_t lost = 0, k;
  assert_int_equal(ht_view_ring_pop(r, &s, &lost), 0);
  for (uint64_t i = 0; i < 10; ++i) {
    fill(&s, i);
    ht_view_ring_push(r, &s);
  }
  for (uint64_t i = 0; i < 10; ++i) {
    assert_int_equal(ht_view_ring_pop(r, &s, &lost), 1);
    assert_true(whole(&s, &k));
    assert_int_equal(k, i);
  }
  assert_int_equal(ht_view_ring_pop(r, &s, &lost), 0);
  assert_int_equal(lost, 0);
  /* 100 more: the consumer gets the newest 16, the other 84 are lost */
  for (uint64_t i = 10; i < 110; ++i) {
    fill(&s, i);
    ht_view_ring_push(r, &s);
  }
  uint64_t n = 0, first = 0;
  while (ht_view_ring_pop(r, &s, &lost)) {
    assert_true(whole(&s, &k));
    if (!n) first = k;
    ++n;
  }
  assert_int_equal(n, 16);
  assert_int_equal(first, 94);
  assert_int_equal(lost, 84);
  assert_int_equal(ht_view_ring_pushed(r), 110);
  assert_null(ht_view_ring_create(3));
  ht_view_ring_free(&r);
  assert_null(r);
}

#define NPUSH 2000000ULL
typedef struct shared {
  ht_view_ring* r;
  volatile int done;
} shared;

static void* producer(void* arg) {
  shared* sh = arg;
  ht_view_sample s;
  for (uint64_t i = 0; i < NPUSH; ++i) {
    fill(&s, i);
    ht_view_ring_push(sh->r, &s);
  }
  __atomic_store_n(&sh->done, 1, __ATOMIC_RELEASE);
  return NULL;
}

static void test_two_threads(void** state) {
  (void)state;
  shared sh = {ht_view_ring_create(8), 0}; /* 256: the consumer falls behind often */
  assert_non_null(sh.r);
  pthread_t t;
  assert_int_equal(pthread_create(&t, NULL, producer, &sh), 0);
  uint64_t lost = 0, read = 0, torn = 0, prev = 0, k;
  int have_prev = 0;
  ht_view_sample s;
  for (;;) {
    const int done = __atomic_load_n(&sh.done, __ATOMIC_ACQUIRE);
    int got = 0;
    while (ht_view_ring_pop(sh.r, &s, &lost)) {
      got = 1;
      if (!whole(&s, &k)) {
        ++torn;
        continue;
      }
      if (have_prev) assert_true(k > prev);
      prev = k;
      have_prev = 1;
      ++read;
      if (read == 1000) /* once, a consumer more than the ring behind: it must lose some */
        while (ht_view_ring_pushed(sh.r) < prev + 600 && !__atomic_load_n(&sh.done, __ATOMIC_ACQUIRE)) {
        }
      if (read % 5000 == 0) { /* a slow consumer now and then */
        const struct timespec ts = {0, 200 * 1000};
        nanosleep(&ts, NULL);
      }
    }
    if (done && !got) break;
  }
  pthread_join(t, NULL);
  assert_int_equal(torn, 0);
  assert_int_equal(read + lost, NPUSH);
  assert_int_equal(prev, NPUSH - 1);
  assert_true(lost > 0); /* the wait at 1000 made it lose some */
  ht_view_ring_free(&sh.r);
}

static int decide(const char* m, const char* url, const char* host, const char* origin, const char* tok,
                  const char* server_tok, int* act) {
  const ht_view_request q = {m, url, host, origin, tok};
  return ht_view_decide(&q, "127.0.0.1:8080", server_tok, act);
}

static void test_policy(void** state) {
  (void)state;
  const char* T = "0123456789abcdef0123456789abcdef";
  int act = -1;
  assert_int_equal(decide("GET", "/", "127.0.0.1:8080", NULL, NULL, NULL, &act), HT_VIEW_REQ_PAGE);
  assert_int_equal(decide("GET", "/events?x=1", "localhost:8080", NULL, NULL, NULL, &act), HT_VIEW_REQ_EVENTS);
  assert_int_equal(decide("GET", "/", "evil.example:8080", NULL, NULL, NULL, &act), HT_VIEW_REQ_FORBIDDEN);
  assert_int_equal(decide("GET", "/etc/passwd", "127.0.0.1:8080", NULL, NULL, NULL, &act), HT_VIEW_REQ_NOT_FOUND);
  assert_int_equal(decide("POST", "/", "127.0.0.1:8080", NULL, NULL, NULL, &act), HT_VIEW_REQ_BAD_METHOD);
  /* actions */
  assert_int_equal(decide("POST", "/api/safe-state", "127.0.0.1:8080", NULL, T, T, &act), HT_VIEW_REQ_ACTION);
  assert_int_equal(act, HT_VIEW_ACT_SAFE);
  assert_int_equal(decide("POST", "/api/watchdog-reset", "127.0.0.1:8080", "http://127.0.0.1:8080", T, T, &act),
                   HT_VIEW_REQ_ACTION);
  assert_int_equal(act, HT_VIEW_ACT_WATCHDOG_RESET);
  assert_int_equal(decide("GET", "/api/safe-state", "127.0.0.1:8080", NULL, T, T, &act), HT_VIEW_REQ_BAD_METHOD);
  assert_int_equal(act, 0);
  assert_int_equal(decide("POST", "/api/safe-state", "127.0.0.1:8080", NULL, NULL, T, &act), HT_VIEW_REQ_FORBIDDEN);
  assert_int_equal(decide("POST", "/api/safe-state", "127.0.0.1:8080", NULL, "0123456789abcdef0123456789abcdee", T,
                          &act), HT_VIEW_REQ_FORBIDDEN);
  assert_int_equal(decide("POST", "/api/safe-state", "127.0.0.1:8080", NULL, "0123", T, &act), HT_VIEW_REQ_FORBIDDEN);
  assert_int_equal(decide("POST", "/api/safe-state", "127.0.0.1:8080", "http://evil.example", T, T, &act),
                   HT_VIEW_REQ_FORBIDDEN);
  assert_int_equal(decide("POST", "/api/safe-state", "127.0.0.1:8080", "null", T, T, &act), HT_VIEW_REQ_FORBIDDEN);
  assert_int_equal(decide("POST", "/api/safe-state", NULL, NULL, T, T, &act), HT_VIEW_REQ_FORBIDDEN);
  assert_int_equal(decide("POST", "/api/safe-state", "127.0.0.1:8081", NULL, T, T, &act), HT_VIEW_REQ_FORBIDDEN);
  /* a read-only server: no token accepted, even an empty one */
  assert_int_equal(decide("POST", "/api/safe-state", "127.0.0.1:8080", NULL, "", NULL, &act), HT_VIEW_REQ_FORBIDDEN);
  assert_int_equal(decide("POST", "/api/safe-state", "127.0.0.1:8080", NULL, "", "", &act), HT_VIEW_REQ_FORBIDDEN);
  char longurl[HT_VIEW_MAX_URL + 8];
  memset(longurl, 'a', sizeof longurl - 1);
  longurl[0] = '/';
  longurl[sizeof longurl - 1] = '\0';
  assert_int_equal(decide("GET", longurl, "127.0.0.1:8080", NULL, NULL, NULL, &act), HT_VIEW_REQ_TOO_LONG);
  assert_true(ht_view_token_equal(T, T));
  assert_false(ht_view_token_equal("", ""));
  assert_false(ht_view_token_equal(T, NULL));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_single_thread),
      cmocka_unit_test(test_two_threads),
      cmocka_unit_test(test_policy),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
