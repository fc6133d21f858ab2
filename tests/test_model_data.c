/* test_model_data.c -- the model/data split and the controller object.
 *
 *   - a checkpoint (ht_world_copy) taken at t = 1000 s of Test 1 leaves the
 *     run it is taken from as it would have been without it, and the copy
 *     (and a copy of the copy) continues exactly as that run: bit for bit,
 *     sample by sample and in the whole data at the end (ht_world_data_diff_
 *     compares every field); the same for a poppet run checkpointed in the
 *     middle of a PWM pulse (the law's state is in the State), whose integrator
 *     restarts at every edge;
 *   - a world made on the same model (ht_world_create_like) runs exactly as a
 *     world built from scratch; two of them on one model in two threads at the
 *     same time give what each gives alone;
 *   - a program's own control law (ht_world_set_controller) runs in the
 *     simulation, and the same object drives the bench loop (ht_bench_run)
 *     against a replay of the simulation's sensors, writing the same commands.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>
#include <cmocka.h>

#include "world_internal.h" /* ht_world_eval_ */
#include "ht_test.h"
#include "hydrotherm/hydrotherm.h"

static ht_world* build(const ht_config* c) {
  ht_world* w = ht_world_create();
  assert_non_null(w);
  if (ht_bench_build(w, c, NULL) != HT_OK) fail_msg("build: %s", ht_world_errmsg(w));
  if (ht_world_init(w, NULL) != HT_OK) fail_msg("init: %s", ht_world_errmsg(w));
  return w;
}

/* Every sample's engine temperature, fan speed and fan command. */
typedef struct trace {
  long n, cap;
  double* v;
} trace;

static int record(ht_world* w, void* user) {
  trace* tr = user;
  if (tr->n + 3 > tr->cap) {
    tr->cap = tr->cap ? 2 * tr->cap : 4096;
    tr->v = realloc(tr->v, (size_t)tr->cap * sizeof(double));
    assert_non_null(tr->v);
  }
  tr->v[tr->n++] = sig(w, "T_engine_K");
  tr->v[tr->n++] = sig(w, "fan_rpm");
  tr->v[tr->n++] = sig(w, "u_fan_V");
  return 0;
}

static void same_trace(const trace* a, const trace* b) {
  assert_true(a->n > 3);
  assert_int_equal(a->n, b->n);
  assert_memory_equal(a->v, b->v, (size_t)a->n * sizeof(double));
}

static void same_metrics(const ht_world* a, const ht_world* b) {
  ht_metrics ma, mb;
  assert_int_equal(ht_world_get_metrics(a, &ma), HT_OK);
  assert_int_equal(ht_world_get_metrics(b, &mb), HT_OK);
  assert_true(ma.ess_K == mb.ess_K && ma.emax_K == mb.emax_K && ma.pavg_W == mb.pavg_W);
  assert_true(ma.E_stored_J == mb.E_stored_J && ma.t_reach_s == mb.t_reach_s);
}

/* The whole data of two worlds are the same bit for bit. */
static void same_data(const ht_world* a, const ht_world* b, const char* what) {
  char field[128] = "";
  if (ht_world_data_diff_(a, b, field, sizeof field) != 0)
    fail_msg("%s: the data differ first in '%s'", what, field);
}

/* A checkpoint at t_ck: the run it is taken from goes on as if none had been
 * taken, and the copy (and a copy of the copy) goes on exactly as the run
 * does, sample by sample and in the whole data at the end. */
static void checkpoint_case(ht_config* c, double t_ck, double t_end) {
  ht_world* ref = build(c); /* no copy ever taken */
  trace tref = {0};
  assert_int_equal(ht_world_run(ref, t_ck, NULL, NULL), HT_OK);
  assert_int_equal(ht_world_run(ref, t_end, record, &tref), HT_OK);

  ht_world* w = build(c);
  assert_int_equal(ht_world_run(w, t_ck, NULL, NULL), HT_OK);
  ht_world* ck = ht_world_create_like(w);
  ht_world* ck2 = ht_world_create_like(w);
  assert_non_null(ck);
  assert_non_null(ck2);
  assert_int_equal(ht_world_copy(ck, w), HT_OK);   /* save */
  same_data(ck, w, "the copy just taken");
  assert_int_equal(ht_world_copy(ck2, ck), HT_OK); /* a copy of the copy */
  same_data(ck2, w, "the copy of the copy");
  assert_true(ht_world_time(ck) == t_ck);
  trace first = {0}, other = {0}, third = {0};
  assert_int_equal(ht_world_run(w, t_end, record, &first), HT_OK);
  /* the source: untouched by the copy */
  same_trace(&tref, &first);
  same_data(w, ref, "the source after a copy against a run without one");
  /* the restored copies continue exactly as the source */
  assert_int_equal(ht_world_run(ck, t_end, record, &other), HT_OK);
  same_trace(&tref, &other);
  same_data(ck, ref, "the restored copy");
  assert_int_equal(ht_world_run(ck2, t_end, record, &third), HT_OK);
  same_trace(&tref, &third);
  same_data(ck2, ref, "the copy of the copy, restored");
  same_metrics(w, ref);
  ht_metrics m1;
  ht_world_get_metrics(w, &m1);
  fprintf(stderr, "  checkpoint at %g s, %ld samples after it equal; e_ss %.4f K, P_avg %.2f W\n", t_ck,
          first.n / 3, m1.ess_K, m1.pavg_W);
  free(tref.v);
  free(first.v);
  free(other.v);
  free(third.v);
  ht_world_free(&ck2);
  ht_world_free(&ck);
  ht_world_free(&w);
  ht_world_free(&ref);
}

static void test_checkpoint_test1(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  checkpoint_case(c, 1000.0, 2000.0);
  ht_config_free(&c);
}

/* Test 11 (poppet valves, PWM at 1 Hz): a checkpoint at 500.155 s, between
 * two samples in the middle of a PWM period. */
static void test_checkpoint_poppet_mid_pulse(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  char err[512];
  const char* src = getenv("HT_SOURCE_DIR");
  char path[1024];
  snprintf(path, sizeof path, "%s/examples/thesis/test11.yaml", src ? src : ".");
  if (ht_config_load_yaml(c, path, err, sizeof err)) fail_msg("%s", err);
  checkpoint_case(c, 500.155, 800.0);
  ht_config_free(&c);
}

/* A world on the same model runs as one built from scratch. */
static void test_create_like_equals_fresh(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  ht_world* a = build(c);
  assert_int_equal(ht_world_run(a, 300.0, NULL, NULL), HT_OK); /* a has run: b must not see it */
  ht_world* b = ht_world_create_like(a);
  ht_world* f = build(c);
  trace tb = {0}, tf = {0};
  assert_int_equal(ht_world_run(b, 400.0, record, &tb), HT_OK);
  assert_int_equal(ht_world_run(f, 400.0, record, &tf), HT_OK);
  same_trace(&tb, &tf);
  same_metrics(b, f);
  /* worlds of different models do not mix */
  assert_true(ht_world_copy(f, b) < 0);
  free(tb.v);
  free(tf.v);
  ht_world_free(&a);
  ht_world_free(&b);
  ht_world_free(&f);
  ht_config_free(&c);
}

/* A compiled model is read-only: after ht_world_init every call that would
 * change it fails with HT_ESTATE and changes nothing, so a world made like it
 * afterwards runs as a fresh one (a schedule step added after init used to
 * be taken and written into the shared model). */
static void test_compiled_model_is_read_only(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  ht_world* a = build(c);
  assert_int_equal(ht_world_schedule(a, "Q_in_W", 100.0, 1000.0), HT_ESTATE);
  assert_int_equal(ht_world_schedule(a, "u_fan_V", 0.0, 10.0), HT_ESTATE);
  ht_rotor_params rp = {.J_kgm2 = 1e-3};
  assert_null(ht_rotor_add(a, "extra", &rp));
  assert_null(ht_node_add(a, "extra", 1e4, 300.0));
  ht_controller_params cp;
  memset(&cp, 0, sizeof cp);
  cp.period_s = 0.01;
  cp.T_ref_period_s = 1.0;
  assert_int_equal(ht_controller_add(a, &cp, NULL), HT_ESTATE);
  ht_world* b = ht_world_create_like(a);
  ht_world* f = build(c);
  trace tb = {0}, tf = {0};
  assert_int_equal(ht_world_run(b, 400.0, record, &tb), HT_OK);
  assert_int_equal(ht_world_run(f, 400.0, record, &tf), HT_OK);
  same_trace(&tb, &tf);
  same_metrics(b, f);
  free(tb.v);
  free(tf.v);
  ht_world_free(&a);
  ht_world_free(&b);
  ht_world_free(&f);
  ht_config_free(&c);
}

typedef struct job {
  ht_world* w;
  trace tr;
  int rc;
} job;

static void* run_job(void* arg) {
  job* j = arg;
  j->rc = ht_world_run(j->w, 300.0, record, &j->tr);
  return NULL;
}

/* Two data on one model, one per thread at the same time. */
static void test_one_model_two_threads(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  ht_world* proto = build(c);
  job par[2] = {{ht_world_create_like(proto), {0}, -1}, {ht_world_create_like(proto), {0}, -1}};
  /* the second starts from another state: a checkpoint of a run at 100 s */
  assert_int_equal(ht_world_run(proto, 100.0, NULL, NULL), HT_OK);
  assert_int_equal(ht_world_copy(par[1].w, proto), HT_OK);
  job seq[2] = {{ht_world_create_like(proto), {0}, -1}, {ht_world_create_like(proto), {0}, -1}};
  assert_int_equal(ht_world_copy(seq[1].w, proto), HT_OK);
  pthread_t th[2];
  for (int i = 0; i < 2; ++i) assert_int_equal(pthread_create(&th[i], NULL, run_job, &par[i]), 0);
  for (int i = 0; i < 2; ++i) assert_int_equal(pthread_join(th[i], NULL), 0);
  for (int i = 0; i < 2; ++i) run_job(&seq[i]);
  for (int i = 0; i < 2; ++i) {
    assert_int_equal(par[i].rc, HT_OK);
    same_trace(&par[i].tr, &seq[i].tr);
    free(par[i].tr.v);
    free(seq[i].tr.v);
    ht_world_free(&par[i].w);
    ht_world_free(&seq[i].w);
  }
  ht_world_free(&proto);
  ht_config_free(&c);
}

static const ht_controller_ops k_p_ops = {.name = "p-fan", .state_size = p_size, .reset = p_reset, .step = p_step};

typedef struct rows {
  FILE* f;
} rows;

static int write_row(ht_world* w, void* user) {
  rows* r = user;
  fprintf(r->f, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", sig(w, "t_s"), sig(w, "T_engine_K"),
          sig(w, "T_radiator_K"), sig(w, "T_amb_K"), sig(w, "fan_rpm"), sig(w, "pump_rpm"), sig(w, "u_fan_V"),
          sig(w, "u_pump_V"));
  return 0;
}

/* A scenario that names a model-based law never runs the PID in its place:
 * ht_bench_build cannot design it, so the world refuses to initialize until
 * a law is handed in (ht_scenario_build does, and so may a program). */
static void test_named_law_is_never_replaced(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  char err[256];
  assert_int_equal(ht_config_set_arg(c, "controller=lqi", err, sizeof err), HT_OK);
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_EINVAL);
  assert_non_null(strstr(ht_world_errmsg(w), "controller lqi"));
  assert_non_null(strstr(ht_world_errmsg(w), "ht_scenario_build"));
  ht_world_free(&w);
  /* a program's own law is taken */
  w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  static p_law pl = {322.0, 2.0, 5.0};
  ht_controller own = {&pl, &k_p_ops};
  assert_int_equal(ht_world_set_controller(w, &own), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  ht_world_free(&w);
  ht_config_free(&c);
}

static void test_own_controller_sim_and_bench(void** st) {
  (void)st;
  p_law law = {318.0, 2.0, 4.0};
  const ht_controller ctl = {&law, &k_p_ops};
  ht_config* c = ht_config_create();
  set(c, "duration_s", 300);
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &ctl), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  char rp[] = "/tmp/ht_own_ctlXXXXXX";
  const int fd = mkstemp(rp);
  assert_true(fd >= 0);
  rows r = {fdopen(fd, "w")};
  fprintf(r.f, "t_s,T_engine_K,T_radiator_K,T_ambient_K,fan_rpm,pump_rpm,u_fan,u_pump\n");
  assert_int_equal(ht_world_run(w, 300.0, write_row, &r), HT_OK);
  fclose(r.f);
  /* in the simulation the law held the plant's commands at every sample */
  const double T = sig(w, "T_engine_K");
  assert_true(fabs(sig(w, "u_fan_V") - fmin(10.0, fmax(0.0, 2.0 * (T - 318.0)))) < 1e-12);
  assert_true(sig(w, "u_pump_V") == 4.0);
  assert_true(T > 318.0 && sig(w, "fan_rpm") > 100.0); /* the fan is cooling */
  ht_world_free(&w);

  /* the same object drives the bench loop against the simulation's sensors */
  char uri[64];
  snprintf(uri, sizeof uri, "replay:%s", rp);
  ht_io io;
  char err[512];
  assert_int_equal(ht_io_open(uri, NULL, &io, err, sizeof err), HT_OK);
  char lp[] = "/tmp/ht_own_logXXXXXX";
  const int lfd = mkstemp(lp);
  assert_true(lfd >= 0);
  ht_bench_options o;
  ht_bench_options_default(&o);
  o.lockstep = 1;
  o.controller = &ctl;
  o.log = fdopen(lfd, "w+");
  ht_bench_result res;
  assert_int_equal(ht_bench_run(c, &io, &o, &res, err, sizeof err), HT_OK);
  ht_io_close(&io);
  assert_int_equal(res.end, HT_BENCH_END_DONE);
  assert_int_equal(res.periods, 30000);
  /* compare the log's commands with the simulation's, sample by sample */
  rewind(o.log);
  FILE* sim = fopen(rp, "r");
  char line[4096], sl[4096];
  assert_non_null(fgets(sl, sizeof sl, sim));
  long n = 0;
  int header = 0, iu = -1, ip = -1;
  while (fgets(line, sizeof line, o.log)) {
    if (line[0] == '#') continue;
    if (!header) { /* the log's columns by name */
      header = 1;
      int k = 0;
      for (char* tok = strtok(line, ",\n"); tok; tok = strtok(NULL, ",\n"), ++k) {
        if (!strcmp(tok, "u_fan_V")) iu = k;
        if (!strcmp(tok, "u_pump_V")) ip = k;
      }
      assert_true(iu > 0 && ip > 0 && iu < 64 && ip < 64);
      continue;
    }
    assert_non_null(fgets(sl, sizeof sl, sim));
    double v[64], s[8];
    char* p = line;
    for (int i = 0; i < 64 && *p; ++i) v[i] = strtod(p, &p), p += *p == ',';
    char* q = sl;
    for (int i = 0; i < 8; ++i) s[i] = strtod(q, &q), q += *q == ',';
    /* printed to 6 digits in the log */
    assert_true(fabs(v[0] - s[0]) < 1e-6);
    assert_true(fabs(v[iu] - s[6]) <= 1e-5 * fabs(s[6]) + 1e-9);
    assert_true(fabs(v[ip] - s[7]) <= 1e-5 * fabs(s[7]) + 1e-9);
    ++n;
  }
  assert_int_equal(n, 30000);
  fclose(sim);
  fclose(o.log);
  unlink(rp);
  unlink(lp);
  ht_config_free(&c);
}

/* The plant as a function (ht_world_eval_, for linearization): at the state
 * of a run, the engine temperature's rate is (Q_in - Q_coolant) / C_e with
 * the heat flows of the signals at the same point; a changed input shows in
 * the rate (more heat, faster warming) and the world itself is untouched. */
static void test_eval_is_the_plant(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  ht_world* w = build(c);
  assert_int_equal(ht_world_run(w, 500.0, NULL, NULL), HT_OK);
  const int n = ht_world_state_size_(w), ns = ht_world_signal_count(w);
  double* y = calloc((size_t)n, sizeof *y);
  double* yd = calloc((size_t)n, sizeof *yd);
  double* sg = calloc((size_t)ns, sizeof *sg);
  double in[HT_LIN_NINPUTS];
  assert_int_equal(ht_world_get_y_(w, y, in), HT_OK);
  assert_true(in[2] == key(c, "Q_in_W"));
  assert_int_equal(ht_world_eval_(w, y, in, yd, sg), HT_OK);
  int iT = -1;
  for (int i = 0; i < n; ++i)
    if (!strcmp(ht_world_state_name_(w, i), "temperature of node engine")) iT = i;
  assert_true(iT >= 0);
  const double Qin = sg[ht_world_signal_index(w, "Q_in_W")], Qc = sg[ht_world_signal_index(w, "Q_coolant_W")];
  const double want = (Qin - Qc) / key(c, "C_engine_JK");
  assert_true(fabs(yd[iT] - want) <= 1e-12 * fabs(Qin / key(c, "C_engine_JK")));
  const double before = yd[iT];
  in[2] += 1000.0;
  assert_int_equal(ht_world_eval_(w, y, in, yd, NULL), HT_OK);
  assert_true(fabs(yd[iT] - before - 1000.0 / key(c, "C_engine_JK")) < 1e-12);
  assert_true(sig(w, "Q_in_W") == key(c, "Q_in_W")); /* the world's own inputs are unchanged */
  free(y);
  free(yd);
  free(sg);
  ht_world_free(&w);
  ht_config_free(&c);
}

/* A law slower than its period (30 ms of work every 10 ms): the wall-clock
 * bench loop overruns every period, and after overrun_limit periods in a row
 * that is a fault -- safe state, logged -- rather than a run that silently
 * falls behind. */
static int slow_step(const void* content, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  (void)content;
  (void)x;
  (void)t;
  (void)s;
  const struct timespec d = {0, 30 * 1000 * 1000};
  nanosleep(&d, NULL);
  a->u_fan_V = 5.0;
  return 0;
}
static const ht_controller_ops k_slow_ops = {.name = "slow", .state_size = p_size, .reset = p_reset, .step = slow_step};

static void test_persistent_overruns_are_a_fault(void** st) {
  (void)st;
  char rp[] = "/tmp/ht_slowXXXXXX";
  const int fd = mkstemp(rp);
  assert_true(fd >= 0);
  FILE* f = fdopen(fd, "w");
  fprintf(f, "t_s,T_engine_K\n0,320\n");
  fclose(f);
  char uri[64], err[512];
  snprintf(uri, sizeof uri, "replay:%s", rp);
  ht_io io;
  assert_int_equal(ht_io_open(uri, NULL, &io, err, sizeof err), HT_OK);
  ht_config* c = ht_config_create();
  const ht_controller ctl = {NULL, &k_slow_ops};
  ht_bench_options o;
  ht_bench_options_default(&o);
  o.controller = &ctl;
  o.duration_s = 0.5;
  o.overrun_limit = 5;
  ht_bench_result r;
  assert_int_equal(ht_bench_run(c, &io, &o, &r, err, sizeof err), HT_OK);
  ht_io_close(&io);
  fprintf(stderr, "  %ld periods, %ld overruns, fault at %.2f s: %s\n", r.periods, r.overruns, r.t_fault_s, r.fault);
  assert_int_equal(r.end, HT_BENCH_END_FAULT);
  assert_non_null(strstr(r.fault, "overran"));
  assert_true(r.overruns >= 5);
  assert_true(r.t_fault_s >= 0.05 - 1e-9 && r.t_fault_s <= 0.5);
  unlink(rp);
  ht_config_free(&c);
}

/* A law that fails (step returns < 0) stops the simulation at that sample with
 * a message naming it and the time, as it puts a bench into its safe state. */
static int failing_step(const void* content, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  (void)content;
  (void)s;
  a->u_fan_V = 2.0;
  x[0] += 1;
  return t >= 1.0 - 1e-9 ? -7 : 0;
}
static const ht_controller_ops k_failing_ops = {.name = "fails-at-1s", .state_size = p_size, .reset = p_reset, .step = failing_step};

static void test_failing_law_stops_the_run(void** st) {
  (void)st;
  ht_config* c = ht_config_create();
  const ht_controller ctl = {NULL, &k_failing_ops};
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  assert_int_equal(ht_world_set_controller(w, &ctl), HT_OK);
  assert_int_equal(ht_world_init(w, NULL), HT_OK);
  assert_int_equal(ht_world_run(w, 5.0, NULL, NULL), HT_ESTATE);
  fprintf(stderr, "  %s\n", ht_world_errmsg(w));
  assert_non_null(strstr(ht_world_errmsg(w), "fails-at-1s"));
  assert_non_null(strstr(ht_world_errmsg(w), "t = 1 s"));
  assert_true(fabs(ht_world_time(w) - 1.0) < 1e-9);
  ht_world_free(&w);
  ht_config_free(&c);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_checkpoint_test1),
      cmocka_unit_test(test_checkpoint_poppet_mid_pulse),
      cmocka_unit_test(test_create_like_equals_fresh),
      cmocka_unit_test(test_compiled_model_is_read_only),
      cmocka_unit_test(test_named_law_is_never_replaced),
      cmocka_unit_test(test_one_model_two_threads),
      cmocka_unit_test(test_own_controller_sim_and_bench),
      cmocka_unit_test(test_eval_is_the_plant),
      cmocka_unit_test(test_persistent_overruns_are_a_fault),
      cmocka_unit_test(test_failing_law_stops_the_run),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
