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
 *   - the store (plugin/view/store.c): p50/p99 of the last minute equal the
 *     order statistics of a sorted copy (qsort) of the window, with runs of
 *     equal values, NaNs left out, the window cut by time and by its size;
 *     the history keeps one sample a second, a change of the flags reaches
 *     the live buffer at once;
 *   - the view's per-sample path allocates nothing: pushing into the ring,
 *     popping, taking into the store, the live decimation and the
 *     statistics, 200 000 samples after one warm-up, make no malloc, calloc
 *     or realloc (counted by wrappers, or ASan's hooks) and no minor page
 *     fault (getrusage of the thread);
 *   - the policy: GETs of the page and the events are served; actions need
 *     POST, the token, the server's own Host and (when sent) Origin; a
 *     read-only server refuses them; a long URL is 414.
 */
#define _GNU_SOURCE
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include <cmocka.h>

#include "hydrotherm/hydrotherm_view.h"
#include "store.h"

/* Allocations made by this thread while g_counting. */
static _Thread_local int g_counting;
static _Thread_local long g_allocs;
#if defined(__SANITIZE_ADDRESS__)
#define HT_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define HT_ASAN 1
#endif
#endif
#ifdef HT_ASAN
/* the sanitizer runtime's allocator hooks (sanitizer/allocator_interface.h,
 * declared here: not every compiler installs that header) */
int __sanitizer_install_malloc_and_free_hooks(void (*malloc_hook)(const volatile void*, size_t),
                                              void (*free_hook)(const volatile void*));
static void on_malloc(const volatile void* p, size_t n) {
  (void)p;
  (void)n;
  if (g_counting) ++g_allocs;
}
static void on_free(const volatile void* p) { (void)p; }
static void count_hooks(void) {
  static int installed;
  if (!installed) __sanitizer_install_malloc_and_free_hooks(on_malloc, on_free);
  installed = 1;
}
#else
/* glibc's own allocator under wrappers that count */
extern void* __libc_malloc(size_t n);
extern void* __libc_calloc(size_t n, size_t m);
extern void* __libc_realloc(void* p, size_t n);
void* malloc(size_t n) {
  if (g_counting) ++g_allocs;
  return __libc_malloc(n);
}
void* calloc(size_t n, size_t m) {
  if (g_counting) ++g_allocs;
  return __libc_calloc(n, m);
}
void* realloc(void* p, size_t n) {
  if (g_counting) ++g_allocs;
  return __libc_realloc(p, n);
}
static void count_hooks(void) {}
#endif

static long minflt(void) {
  struct rusage u;
  getrusage(RUSAGE_THREAD, &u);
  return u.ru_minflt;
}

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

static int cmp_d(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

/* the reference: the window's finite values sorted, order statistic ceil(q m) */
static void ref_stats(const double* t, const double* l, size_t n, double* p50, double* p99) {
  double* w = malloc(n * sizeof *w);
  assert_non_null(w);
  size_t m = 0;
  const size_t first = n > HT_VIEW_JIT_N ? n - HT_VIEW_JIT_N : 0;
  for (size_t i = n; i-- > first;) {
    if (t[i] < t[n - 1] - HT_VIEW_JIT_WINDOW_S) break;
    if (isfinite(l[i])) w[m++] = l[i];
  }
  qsort(w, m, sizeof *w, cmp_d);
  *p50 = w[(size_t)ceil(0.50 * (double)m) - 1];
  *p99 = w[(size_t)ceil(0.99 * (double)m) - 1];
  free(w);
}

static void test_store(void** state) {
  (void)state;
  ht_view_store* st = malloc(sizeof *st);
  assert_non_null(st);
  const size_t N = 40000;
  double* t = malloc(N * sizeof *t);
  double* l = malloc(N * sizeof *l);
  assert_non_null(t);
  assert_non_null(l);
  /* 100 Hz (the window cut by time: 6001 samples), 1 kHz (cut by its size:
   * 16384), 3 samples */
  const double rate[] = {100.0, 1000.0, 100.0};
  const size_t count[] = {N, N, 3};
  unsigned seed = 12345;
  for (int c = 0; c < 3; ++c) {
    ht_view_store_init(st);
    ht_view_sample x;
    memset(&x, 0, sizeof x);
    for (size_t i = 0; i < count[c]; ++i) {
      t[i] = (double)i / rate[c];
      seed = seed * 1103515245u + 12345u;
      const unsigned r = (seed >> 8) % 1000;
      /* mostly a few values repeated, a tail, now and then NaN */
      l[i] = r < 5 ? NAN : r < 900 ? 20.0 + (double)(r % 7) : 100.0 + (double)r;
      x.t_s = t[i];
      x.late_us = l[i];
      x.flags = (i / 5000) % 2; /* a change every 5000 samples */
      const int live = ht_view_store_take(st, &x);
      assert_int_equal(live, i % 5000 == 0);
      if (i % 997 == 0) {
        ht_view_store_stats(st);
        double p50, p99;
        ref_stats(t, l, i + 1, &p50, &p99);
        if (isfinite(p50)) {
          assert_true(st->p50_us == p50);
          assert_true(st->p99_us == p99);
        }
      }
    }
    ht_view_store_stats(st);
    double p50, p99;
    ref_stats(t, l, count[c], &p50, &p99);
    assert_true(st->p50_us == p50);
    assert_true(st->p99_us == p99);
    /* one history entry per second of controller time */
    assert_int_equal(st->hist_seq, (uint64_t)floor(t[count[c] - 1]) + 1);
    /* the latest sample reaches live once */
    assert_int_equal(ht_view_store_live(st), 1);
    assert_int_equal(ht_view_store_live(st), 0);
    assert_true(st->live[(st->live_seq - 1) % HT_VIEW_LIVE_N].t_s == t[count[c] - 1]);
  }
  free(t);
  free(l);
  free(st);
}

/* ring push, pop, store take, live, stats: n samples */
static void per_sample_path(ht_view_ring* r, ht_view_store* st, uint64_t from, uint64_t n) {
  ht_view_sample x, y;
  memset(&x, 0, sizeof x);
  uint64_t lost = 0;
  for (uint64_t i = from; i < from + n; ++i) {
    x.t_s = 0.01 * (double)i;
    x.late_us = (double)(i % 97);
    x.flags = (double)((i / 1000) % 2);
    ht_view_ring_push(r, &x);
    while (ht_view_ring_pop(r, &y, &lost)) ht_view_store_take(st, &y);
    if (i % 5 == 0) ht_view_store_live(st);
    if (i % 100 == 0) ht_view_store_stats(st);
  }
}

static void test_no_allocation(void** state) {
  (void)state;
  ht_view_ring* r = ht_view_ring_create(14);
  ht_view_store* st = malloc(sizeof *st);
  assert_non_null(r);
  assert_non_null(st);
  ht_view_store_init(st);
  count_hooks();
  per_sample_path(r, st, 0, 20000); /* warm-up: the window full, every function called once */
  g_allocs = 0;
  const long f0 = minflt();
  g_counting = 1;
  per_sample_path(r, st, 20000, 200000);
  g_counting = 0;
  const long f1 = minflt();
  /* the counter itself works: one malloc (called so that the compiler
   * cannot leave it out) is seen */
  void* (*volatile alloc)(size_t) = malloc;
  g_counting = 1;
  void* p = alloc(64);
  g_counting = 0;
  free(p);
  assert_int_equal(g_allocs, 1);
  assert_int_equal(f1 - f0, 0);
  assert_true(st->seen == 220000);
  free(st);
  ht_view_ring_free(&r);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_single_thread),
      cmocka_unit_test(test_two_threads),
      cmocka_unit_test(test_store),
      cmocka_unit_test(test_no_allocation),
      cmocka_unit_test(test_policy),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
