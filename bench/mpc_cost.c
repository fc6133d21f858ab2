/* mpc_cost.c -- the MPC's solve time per sample (it must fit in
 * the controller period; the worst case over Test 2).
 *
 * Runs a scenario (default examples/thesis/test02.yaml, 3000 s) with
 * controller = mpc in a world, the law wrapped so that each sample's step is
 * timed (CLOCK_MONOTONIC; its events, the poppet valves' PWM edges, and its
 * reference forwarded as the law has them); a sample at which the law solved its QP (a new
 * prediction step: ht_mpc_inspect) counts as a solve.  Prints the number of
 * solves, the active-set iterations (mean, max: machine-independent), the
 * solve-sample time (wall: worst, mean, median; and the thread's CPU time,
 * which leaves out preemption by other processes) against period_s,
 * and the step time of the samples between solves (estimator only); with
 * lq_schedule = 1 the solves whose horizon crossed a schedule switch (their
 * prediction made for the solve) apart.
 * Wall time on a shared machine: read the ratio to the period.
 *   usage: ht_mpc_cost [FILE.yaml] [KEY=VALUE ...]
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_control.h"
#include "mpc.h"

typedef struct timer {
  ht_controller mpc;
  long last, solves, other, it_sum, it_max, act_sum;
  long cross, cross_it_sum;  /* solves whose horizon crossed a schedule switch (lq_schedule) */
  double cross_csum, cross_cmax, cross_sum;
  double *ts, *tc;  /* solve-sample times: wall, thread CPU */
  long cap;
  double other_sum, other_max;
} timer;

static double now_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static double cpu_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}
static int tm_size(const void* c) { const timer* k = c; return k->mpc.ops->state_size(k->mpc.content); }
static void tm_reset(const void* c, double* x) { const timer* k = c; k->mpc.ops->reset(k->mpc.content, x); }
static int tm_step(const void* c, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  timer* k = (timer*)c;
  const double t0 = now_s(), c0 = cpu_s();
  const int rc = k->mpc.ops->step(k->mpc.content, x, t, s, a);
  const double dt = now_s() - t0, dc = cpu_s() - c0;
  ht_mpc_sample sm;
  ht_mpc_inspect(&k->mpc, x, &sm);
  if (sm.solve_index != k->last) {
    k->last = sm.solve_index;
    if (k->solves == k->cap) {
      k->cap = k->cap ? 2 * k->cap : 1024;
      k->ts = realloc(k->ts, sizeof(double) * (size_t)k->cap);
      k->tc = realloc(k->tc, sizeof(double) * (size_t)k->cap);
    }
    k->tc[k->solves] = dc;
    k->ts[k->solves++] = dt;
    k->it_sum += sm.iterations;
    if (sm.iterations > k->it_max) k->it_max = sm.iterations;
    k->act_sum += sm.active;
    if (sm.crosses) {
      k->cross++;
      k->cross_it_sum += sm.iterations;
      k->cross_sum += dt;
      k->cross_csum += dc;
      if (dc > k->cross_cmax) k->cross_cmax = dc;
    }
  } else {
    k->other++;
    k->other_sum += dt;
    if (dt > k->other_max) k->other_max = dt;
  }
  return rc;
}
/* the law's events (the poppet valves' PWM edges) and its reference, as the
 * law has them: the timed law is the law */
static double tm_next_event(const void* c, const double* x, double t) {
  const timer* k = c;
  return k->mpc.ops->next_event ? k->mpc.ops->next_event(k->mpc.content, x, t) : INFINITY;
}
static void tm_event(const void* c, double* x, double t, ht_actuators* a) {
  const timer* k = c;
  if (k->mpc.ops->event) k->mpc.ops->event(k->mpc.content, x, t, a);
}
static double tm_reference(const void* c, const double* x, double t) {
  const timer* k = c;
  return k->mpc.ops->reference ? k->mpc.ops->reference(k->mpc.content, x, t) : NAN;
}
static const ht_controller_ops k_tm_ops = {.name = "mpc-timed", .state_size = tm_size, .reset = tm_reset,
                                           .step = tm_step, .next_event = tm_next_event, .event = tm_event,
                                           .reference = tm_reference};

static int cmp(const void* a, const void* b) {
  const double x = *(const double*)a, y = *(const double*)b;
  return (x > y) - (x < y);
}

int main(int argc, char** argv) {
  const char* file = "examples/thesis/test02.yaml";
  int first = 1;
  if (argc > 1 && !strchr(argv[1], '=')) file = argv[1], first = 2;
  ht_config* c = ht_config_create();
  char err[512] = "";
  if (ht_config_load_yaml(c, file, err, sizeof err) != HT_OK) {
    fprintf(stderr, "ht_mpc_cost: %s\n", err);
    return 2;
  }
  if (ht_config_set_arg(c, "controller=mpc", err, sizeof err) != HT_OK) return 2;
  for (int i = first; i < argc; ++i)
    if (ht_config_set_arg(c, argv[i], err, sizeof err) != HT_OK) {
      fprintf(stderr, "ht_mpc_cost: %s\n", err);
      return 2;
    }
  double dur = 0, period = 0, step = 0, N = 0;
  ht_config_get(c, "duration_s", &dur);
  ht_config_get(c, "period_s", &period);
  ht_config_get(c, "mpc_step_s", &step);
  ht_config_get(c, "mpc_horizon", &N);
  timer k = {0};
  k.last = -1;
  const double td0 = now_s();
  if (ht_mpc_create(c, &k.mpc, err, sizeof err) != HT_OK) {
    fprintf(stderr, "ht_mpc_cost: %s\n", err);
    return 1;
  }
  const double t_design = now_s() - td0;
  ht_controller law = {&k, &k_tm_ops};
  ht_world* w = ht_world_create();
  if (ht_bench_build(w, c, NULL) || ht_world_set_controller(w, &law) || ht_world_init(w, NULL) ||
      ht_world_run(w, dur, NULL, NULL)) {
    fprintf(stderr, "ht_mpc_cost: %s\n", ht_world_errmsg(w));
    return 1;
  }
  ht_metrics m;
  ht_world_get_metrics(w, &m);
  double sum = 0, csum = 0;
  for (long i = 0; i < k.solves; ++i) sum += k.ts[i], csum += k.tc[i];
  qsort(k.ts, (size_t)k.solves, sizeof(double), cmp);
  qsort(k.tc, (size_t)k.solves, sizeof(double), cmp);
  const double worst = k.solves ? k.ts[k.solves - 1] : 0, cworst = k.solves ? k.tc[k.solves - 1] : 0;
  printf("%s, controller = mpc, %g s at period %g s, horizon %g x %g s (%g QP variables)\n", file, dur,
         period, N, step, 2 * N);
  printf("  design (operating point, linear model, condensing): %.3f s\n", t_design);
  printf("  solves %ld, active-set iterations mean %.2f max %ld, active bounds mean %.1f\n", k.solves,
         k.solves ? (double)k.it_sum / (double)k.solves : 0.0, k.it_max,
         k.solves ? (double)k.act_sum / (double)k.solves : 0.0);
  printf("  solve sample: worst %.3f ms, mean %.3f ms, median %.3f ms; worst / period_s = %.3f\n",
         1e3 * worst, k.solves ? 1e3 * sum / (double)k.solves : 0.0, k.solves ? 1e3 * k.ts[k.solves / 2] : 0.0,
         worst / period);
  printf("  solve sample, thread CPU time: worst %.3f ms, mean %.3f ms; worst / period_s = %.3f\n",
         1e3 * cworst, k.solves ? 1e3 * csum / (double)k.solves : 0.0, cworst / period);
  if (k.cross) /* their prediction made for the solve: the condensing and H = M'M */
    printf("  of them across a schedule switch: %ld, iterations mean %.2f; wall mean %.3f ms; thread CPU mean %.3f ms, worst %.3f ms\n",
           k.cross, (double)k.cross_it_sum / (double)k.cross, 1e3 * k.cross_sum / (double)k.cross,
           1e3 * k.cross_csum / (double)k.cross, 1e3 * k.cross_cmax);
  printf("  other samples (estimator only): %ld, mean %.4f ms, worst %.3f ms\n", k.other,
         k.other ? 1e3 * k.other_sum / (double)k.other : 0.0, 1e3 * k.other_max);
  printf("  e_ss %.4f K, e_max %.4f K, P_avg %.1f W\n", m.ess_K, m.emax_K, m.pavg_W);
  ht_world_free(&w);
  ht_controller_free(&k.mpc);
  ht_config_free(&c);
  free(k.ts);
  free(k.tc);
  return 0;
}
