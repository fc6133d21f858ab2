/* ring.c -- the view's sample ring: one producer, one consumer, lock-free.
 *
 * 2^k slots.  The producer owns `head` (samples pushed); sample i goes to
 * slot i mod 2^k.  Each slot has a sequence word: 2i+1 while sample i is
 * written, 2i+2 when it is complete.  The consumer keeps its own position
 * (the next sample it wants); it reads a slot's sequence, the words, and the
 * sequence again: the same even value 2i+2 both times means an untorn sample
 * i; anything else means the producer lapped it (the sample is lost, counted,
 * and the consumer moves to the oldest sample still in the ring).  The words
 * are relaxed atomics, so there is no data race even on a lost sample.  The
 * producer does a fixed number of stores: no allocation, lock or system call.
 */
#include "hydrotherm/hydrotherm_view.h"

#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

typedef struct slot {
  _Atomic uint64_t seq;
  _Atomic uint64_t w[HT_VIEW_NFIELDS];
} slot;

struct ht_view_ring {
  _Atomic uint64_t head; /* samples pushed (written by the producer only) */
  uint64_t mask;
  uint64_t next;         /* the consumer's position (consumer only) */
  slot* s;
};

_Static_assert(sizeof(ht_view_sample) == HT_VIEW_NFIELDS * sizeof(uint64_t), "ht_view_sample is doubles only");

ht_view_ring* ht_view_ring_create(int log2_n) {
  if (log2_n < 4 || log2_n > 20) return NULL;
  ht_view_ring* r = calloc(1, sizeof *r);
  if (!r) return NULL;
  const size_t n = (size_t)1 << log2_n;
  r->s = calloc(n, sizeof *r->s);
  if (!r->s) {
    free(r);
    return NULL;
  }
  r->mask = n - 1;
  atomic_init(&r->head, 0);
  for (size_t i = 0; i < n; ++i) atomic_init(&r->s[i].seq, 0);
  return r;
}

void ht_view_ring_free(ht_view_ring** r) {
  if (!r || !*r) return;
  free((*r)->s);
  free(*r);
  *r = NULL;
}

void ht_view_ring_push(ht_view_ring* r, const ht_view_sample* smp) {
  if (!r) return;
  const uint64_t i = atomic_load_explicit(&r->head, memory_order_relaxed);
  slot* s = &r->s[i & r->mask];
  uint64_t w[HT_VIEW_NFIELDS];
  memcpy(w, smp, sizeof w);
  atomic_store_explicit(&s->seq, 2 * i + 1, memory_order_relaxed);
  atomic_thread_fence(memory_order_release); /* the odd sequence before the words */
  for (int k = 0; k < HT_VIEW_NFIELDS; ++k) atomic_store_explicit(&s->w[k], w[k], memory_order_relaxed);
  atomic_store_explicit(&s->seq, 2 * i + 2, memory_order_release);
  atomic_store_explicit(&r->head, i + 1, memory_order_release);
}

int ht_view_ring_pop(ht_view_ring* r, ht_view_sample* out, uint64_t* lost) {
  if (!r) return 0;
  for (;;) {
    const uint64_t head = atomic_load_explicit(&r->head, memory_order_acquire);
    if (r->next >= head) return 0;
    const uint64_t n = r->mask + 1;
    if (head - r->next > n) { /* lapped: the oldest still there is head - n */
      if (lost) *lost += head - n - r->next;
      r->next = head - n;
    }
    const uint64_t i = r->next;
    slot* s = &r->s[i & r->mask];
    const uint64_t s1 = atomic_load_explicit(&s->seq, memory_order_acquire);
    uint64_t w[HT_VIEW_NFIELDS];
    for (int k = 0; k < HT_VIEW_NFIELDS; ++k) w[k] = atomic_load_explicit(&s->w[k], memory_order_relaxed);
    atomic_thread_fence(memory_order_acquire); /* the words before the second sequence */
    const uint64_t s2 = atomic_load_explicit(&s->seq, memory_order_relaxed);
    if (s1 == 2 * i + 2 && s2 == s1) {
      memcpy(out, w, sizeof w);
      r->next = i + 1;
      return 1;
    }
    /* overwritten while read: lost; try the oldest the ring holds now */
    if (lost) *lost += 1;
    r->next = i + 1;
  }
}

uint64_t ht_view_ring_pushed(const ht_view_ring* r) {
  return r ? atomic_load_explicit(&((ht_view_ring*)r)->head, memory_order_acquire) : 0;
}
