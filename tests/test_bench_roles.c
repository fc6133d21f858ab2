/* test_bench_roles.c -- a model's vectors over Modbus/TCP: the register map
 * derived from the model's channels, and a law on the vectors run against
 * the model served by the virtual bench exactly as it runs in simulation.
 *
 * The map (ht_regmap_of_world, one rule for every model):
 *   - the thesis bench's map is the built-in map, and both are the map the
 *     built-in map has always been, entry for entry: the table below is that
 *     map written out (docs/register-map.md), so moving one register, one
 *     scale or one range fails here;
 *   - the two-fan model (tests/two_fans.h) gets the named signals of the
 *     built-in map where its roles bind them (fan A is HT_ROLE_FAN) and, after
 *     them, fan B's speed and port pressures (input registers 15-17) and fan
 *     B's circuit's command and coils (holding registers 8-10), named after
 *     their channels; a map file may place them elsewhere, and one naming a
 *     channel the model does not have is refused;
 *   - a model of five fans (test_many_commands) has 12 channel command
 *     registers: holding 8-19, one block, inject after it at 20.
 *
 * Served against simulated (test_served_equals_simulated): the same model
 * and law (fan A 8 V, fan B 3 V, pump 8 V, 12 kW), T = 10 s at 10 ms periods,
 *   (a) in a world (ht_world_run), and
 *   (b) the model's plant served by the virtual bench on 127.0.0.1 (a free
 *       port, lock-step: the plant advances one period per command write, so
 *       the run is deterministic), the law run by the bench loop
 *       (ht_bench_run) over libmodbus on the map bound to the model.
 * Why the served plant equals the simulated one bit for bit: the law's
 * commands do not depend on what it reads, and every command it writes is a
 * whole number of the map's counts (8 V = 8000 counts of 1 mV, 3 V, 12000 W
 * of 1 W), which decodes to the same double (checked below), so the served
 * plant holds the commands the simulated one holds, from the same times (a
 * command written after the reading at t_k acts from t_k; the first, at t =
 * 0, restarts the integrator on the initial state), and both integrate the
 * same model with the same stops every period.  So each fan's speed and
 * T_engine at T are asserted equal (==).  What the law reads over the wire
 * is the simulated reading through the registers: at every sample it is
 * decode(encode(y)) of the simulated law's reading, exactly (0.1 rpm and
 * 0.01 K counts), so within half a count of it.
 * Swapping the commands (fan A 3 V, fan B 8 V) over the wire swaps the two
 * speeds: served swapped fan A equals served fan B to the integrator's
 * tolerance (rtol 1e-6: the two fans are integrated in another order, as in
 * tests/test_roles.c), and the served swapped run equals its own simulation
 * bit for bit.
 *
 * The same holds for five fans (each speed and T_engine ==), and for a law
 * that leaves the heater as it finds it (test_held_commands: the bench loop
 * hands the law the model's commands at t = 0, as the world does).
 *
 * Every wait is bounded: the bench loop in lock-step ends at once when the
 * bench stops answering; the server thread is stopped by its flag.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <pthread.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "ht_test.h"
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function" /* the helpers of Test 1's server this test does not use */
#include "ht_vbench_test.h"
#pragma GCC diagnostic pop
#include "hydrotherm/hydrotherm.h"
#include "rig.h" /* ht_bench_controller_params, for two_fans.h */
#include "two_fans.h"

#define T_RUN 10.0
#define NSAMPLES ((int)(T_RUN / FANS_PERIOD_S + 0.5))

/* The built-in map as docs/register-map.md has always given it. */
static const struct {
  int sig;
  ht_reg_table table;
  int addr;
  ht_reg_type type;
  double scale, lo, hi;
} k_old[] = {
    {HT_RS_T_S, HT_REG_INPUT, 0, HT_REG_U32, 0.001, 0, 4294967.0},
    {HT_RS_T_ENGINE, HT_REG_INPUT, 2, HT_REG_U16, 0.01, 250, 450},
    {HT_RS_T_RADIATOR, HT_REG_INPUT, 3, HT_REG_U16, 0.01, 250, 450},
    {HT_RS_T_AMBIENT, HT_REG_INPUT, 4, HT_REG_U16, 0.01, 250, 350},
    {HT_RS_FAN_RPM, HT_REG_INPUT, 5, HT_REG_U16, 0.1, 0, 5000},
    {HT_RS_PUMP_RPM, HT_REG_INPUT, 6, HT_REG_U16, 0.1, 0, 5000},
    {HT_RS_COOLANT, HT_REG_INPUT, 7, HT_REG_U16, 0.001, 0, 50},
    {HT_RS_P_FAN_SUP, HT_REG_INPUT, 8, HT_REG_U16, 1000, 0, 40e6},
    {HT_RS_P_FAN_RET, HT_REG_INPUT, 9, HT_REG_U16, 1000, 0, 40e6},
    {HT_RS_P_PUMP_SUP, HT_REG_INPUT, 10, HT_REG_U16, 1000, 0, 40e6},
    {HT_RS_P_PUMP_RET, HT_REG_INPUT, 11, HT_REG_U16, 1000, 0, 40e6},
    {HT_RS_STEP, HT_REG_INPUT, 12, HT_REG_U32, 1, 0, 4294967295.0},
    {HT_RS_STATUS, HT_REG_INPUT, 14, HT_REG_U16, 1, 0, 65535},
    {HT_RC_U_FAN, HT_REG_HOLDING, 0, HT_REG_U16, 0.001, 0, 10},
    {HT_RC_U_PUMP, HT_REG_HOLDING, 1, HT_REG_U16, 0.001, 0, 10},
    {HT_RC_Q_HEATER, HT_REG_HOLDING, 2, HT_REG_U16, 1, 0, 60000},
    {HT_RC_POPPETS, HT_REG_HOLDING, 3, HT_REG_U16, 1, 0, 15},
    {HT_RC_DUTY_FAN, HT_REG_HOLDING, 4, HT_REG_U16, 0.0001, 0, 1},
    {HT_RC_DUTY_PUMP, HT_REG_HOLDING, 5, HT_REG_U16, 0.0001, 0, 1},
    {HT_RC_SEQ, HT_REG_HOLDING, 6, HT_REG_U32, 1, 0, 4294967295.0},
    {HT_RC_INJECT, HT_REG_HOLDING, 16, HT_REG_U16, 1, 0, 65535},
};

static void assert_old_map(const ht_regmap* m) {
  assert_int_equal(sizeof k_old / sizeof k_old[0], HT_REG_NSIGNALS);
  assert_int_equal(m->n_channels, 0);
  for (size_t i = 0; i < sizeof k_old / sizeof k_old[0]; ++i) {
    const ht_reg_entry* e = &m->e[k_old[i].sig];
    if (!e->present || e->table != k_old[i].table || e->addr != k_old[i].addr || e->type != k_old[i].type ||
        e->scale != k_old[i].scale || e->offset != 0 || e->lo != k_old[i].lo || e->hi != k_old[i].hi)
      fail_msg("%s: present %d, table %d, address %d, type %d, scale %g, offset %g, range %g..%g; expected "
               "table %d, address %d, type %d, scale %g, range %g..%g",
               ht_reg_signal_name(k_old[i].sig), e->present, e->table, e->addr, e->type, e->scale, e->offset, e->lo,
               e->hi, k_old[i].table, k_old[i].addr, k_old[i].type, k_old[i].scale, k_old[i].lo, k_old[i].hi);
  }
  assert_int_equal(m->low_word_first, 0);
}

/* The thesis bench's map, derived from its channels, is the built-in map,
 * which is the old map; bound, its named signals carry their roles'
 * channels. */
static void test_thesis_map(void** st) {
  (void)st;
  ht_regmap def, m;
  char err[512] = "";
  ht_regmap_default(&def);
  assert_old_map(&def);
  ht_config* c = ht_config_create();
  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, NULL), HT_OK);
  if (ht_regmap_of_world(&m, w, err, sizeof err)) fail_msg("%s", err);
  assert_old_map(&m);
  for (int sig = 0; sig < HT_REG_NSIGNALS; ++sig) {
    ht_reg_entry a = def.e[sig], b = m.e[sig];
    a.chan = b.chan = -1; /* the binding is the model's; the registers are the map */
    assert_memory_equal(&a, &b, sizeof a);
  }
  assert_int_equal(m.e[HT_RS_FAN_RPM].chan, ht_world_sensor_role(w, HT_SENSOR_SPEED, HT_ROLE_FAN));
  assert_int_equal(m.e[HT_RS_T_AMBIENT].chan, ht_world_sensor_role(w, HT_SENSOR_AMBIENT, HT_ROLE_FAN));
  assert_int_equal(m.e[HT_RC_U_PUMP].chan, ht_world_actuator_role(w, HT_ACTUATOR_COMMAND, HT_ROLE_PUMP));
  assert_int_equal(m.coil[3], ht_world_actuator_role(w, HT_ACTUATOR_COIL2, HT_ROLE_PUMP));
  assert_int_equal(m.e[HT_RS_STEP].chan, -1);
  assert_int_equal(m.ny, ht_world_sensor_count(w));
  ht_world_free(&w);
  ht_config_free(&c);
}

static int sig_of(const ht_regmap* m, const char* name) {
  for (int s = 0; s < ht_regmap_count(m); ++s)
    if (strcmp(ht_regmap_name(m, s), name) == 0) return s;
  fail_msg("the map has no entry %s", name);
  return -1;
}

static int write_text(char* path, const char* text) {
  strcpy(path, "/tmp/ht_bench_roles_XXXXXX");
  const int fd = mkstemp(path);
  if (fd < 0) return -1;
  FILE* f = fdopen(fd, "w");
  fputs(text, f);
  fclose(f);
  return 0;
}

/* The two-fan model's map: the built-in map's named signals where its roles
 * bind them, fan B's channels after them; a map file may move them. */
static void test_two_fan_map(void** st) {
  (void)st;
  fans_rig r;
  build(&r, 2, 8.0, 3.0);
  ht_regmap m;
  char err[512] = "";
  if (ht_regmap_of_world(&m, r.w, err, sizeof err)) fail_msg("%s", err);
  /* the named signals: as in the built-in map, fan A's */
  ht_regmap def;
  ht_regmap_default(&def);
  for (int s = 0; s < HT_REG_NSIGNALS; ++s) {
    assert_int_equal(m.e[s].present, 1);
    assert_int_equal(m.e[s].addr, def.e[s].addr);
  }
  assert_int_equal(m.e[HT_RS_FAN_RPM].chan, r.law.s_fan[0]);
  assert_int_equal(m.e[HT_RC_U_FAN].chan, r.law.a_fan[0]);
  /* fan B's: after them, named after their channels, scaled by their kinds */
  struct {
    const char* name;
    ht_reg_table table;
    int addr;
    double scale, lo, hi;
  } want[] = {
      {"fanB_rpm", HT_REG_INPUT, 15, 0.1, 0, 5000},
      {"p_cB_supply_port_Pa", HT_REG_INPUT, 16, 1000, 0, 40e6},
      {"p_cB_return_port_Pa", HT_REG_INPUT, 17, 1000, 0, 40e6},
      {"u_cB_V", HT_REG_HOLDING, 8, 0.001, 0, 10},
      {"coil1_cB", HT_REG_HOLDING, 9, 1, 0, 1},
      {"coil2_cB", HT_REG_HOLDING, 10, 1, 0, 1},
  };
  assert_int_equal(m.n_channels, (int)(sizeof want / sizeof want[0]));
  for (size_t i = 0; i < sizeof want / sizeof want[0]; ++i) {
    const ht_reg_entry* e = &m.e[sig_of(&m, want[i].name)];
    if (e->table != want[i].table || e->addr != want[i].addr || e->type != HT_REG_U16 || e->scale != want[i].scale ||
        e->lo != want[i].lo || e->hi != want[i].hi)
      fail_msg("%s: table %d address %d scale %g range %g..%g", want[i].name, e->table, e->addr, e->scale, e->lo,
               e->hi);
  }
  assert_int_equal(m.e[sig_of(&m, "fanB_rpm")].chan, r.law.s_fan[1]);
  assert_int_equal(m.e[sig_of(&m, "u_cB_V")].chan, r.law.a_fan[1]);
  assert_int_equal(ht_regmap_table_size(&m, HT_REG_INPUT), 18);
  assert_int_equal(ht_regmap_table_size(&m, HT_REG_HOLDING), 17); /* inject still last, outside the block */
  assert_int_equal(ht_regmap_check(&m, err, sizeof err), HT_OK);
  /* the vectors through the registers: u_cB_V and the coils reach their registers */
  double u[16] = {0}, back[16];
  const int nu = ht_world_actuator_count(r.w);
  uint16_t hold[32] = {0};
  u[r.law.a_fan[1]] = 3.0;
  u[ht_world_actuator_find(r.w, HT_ACTUATOR_COIL2, ht_circuit_id(r.kf[1]))] = 1.0;
  u[ht_world_actuator_find(r.w, HT_ACTUATOR_COIL1, ht_circuit_id(r.kf[0]))] = 1.0;
  assert_int_equal(ht_regmap_write_vector(&m, u, nu, hold), HT_OK);
  assert_int_equal(hold[8], 3000);
  assert_int_equal(hold[10], 1);
  assert_int_equal(hold[3], 1); /* fan A's first coil: bit 0 of the poppets */
  memset(back, 0, sizeof back);
  assert_int_equal(ht_regmap_commands_vector(&m, hold, back, nu), HT_OK);
  for (int i = 0; i < nu; ++i) assert_true(back[i] == u[i]);
  assert_int_equal(ht_regmap_write_vector(&m, u, nu - 1, hold), HT_EINVAL);
  /* the safe value of a channel command: full on; of a coil: on */
  assert_true(ht_regmap_channel_safe(&m, sig_of(&m, "u_cB_V")) == 10.0);
  assert_true(ht_regmap_channel_safe(&m, sig_of(&m, "coil1_cB")) == 1.0);
  assert_true(isnan(ht_regmap_channel_safe(&m, sig_of(&m, "fanB_rpm"))));
  /* a map file may move fan B's speed (32 bits at 0.01 rpm) and name a
   * channel the rule leaves out (fan A's valve flow) */
  char path[64];
  assert_int_equal(write_text(path, "fanB_rpm input 40 u32 0.01 0 0 5000\nq_cA_m3s input 42 u16 1e-6 0 0 0.06\n"), 0);
  ht_regmap f;
  const int rc = ht_regmap_load_world(&f, path, r.w, err, sizeof err);
  unlink(path);
  if (rc) fail_msg("%s", err);
  assert_int_equal(f.e[sig_of(&f, "fanB_rpm")].addr, 40);
  assert_int_equal(f.e[sig_of(&f, "fanB_rpm")].type, HT_REG_U32);
  assert_int_equal(f.e[sig_of(&f, "q_cA_m3s")].chan, ht_world_sensor_find(r.w, HT_SENSOR_FLOW, ht_circuit_id(r.kf[0])));
  /* a channel the model does not have, or one in the wrong table, is refused */
  assert_int_equal(write_text(path, "fanC_rpm input 40 u16 0.1 0 0 5000\n"), 0);
  assert_int_equal(ht_regmap_load_world(&f, path, r.w, err, sizeof err), HT_EPARSE);
  unlink(path);
  assert_non_null(strstr(err, "fanC_rpm"));
  assert_int_equal(write_text(path, "fanB_rpm holding 12 u16 0.1 0 0 5000\n"), 0);
  assert_int_equal(ht_regmap_load_world(&f, path, r.w, err, sizeof err), HT_EINVAL);
  unlink(path);
  assert_non_null(strstr(err, "no actuator"));
  /* and the thesis map file rules still hold: without a model the name is unknown */
  assert_int_equal(write_text(path, "fanB_rpm input 40 u16 0.1 0 0 5000\n"), 0);
  assert_int_equal(ht_regmap_load(&f, path, err, sizeof err), HT_EPARSE);
  unlink(path);
  ht_world_free(&r.w);
}

/* One run of the fans' law served over Modbus: the model's plant served by
 * the virtual bench (lock-step), the law run by the bench loop on the map of
 * the model it was set up on (its commands at t = 0 are what the law finds
 * held at the first sample, as in a world).  The plant
 * (initialized, at T) is returned in *plant; the law's readings in trace. */
static void served_run(const fans_spec* spec, fans_rig* plant, double* trace) {
  fans_spec ext = *spec;
  ext.external = 1;
  build_spec(plant, &ext);
  if (ht_world_init(plant->w, NULL)) fail_msg("%s", ht_world_errmsg(plant->w));
  fans_rig law; /* the model the law is set up on: built alike, never run */
  build_spec(&law, &ext);
  law.law.trace = trace;
  law.law.cap_trace = NSAMPLES;
  server s;
  memset(&s, 0, sizeof s);
  ht_vbench_options_default(&s.o);
  s.o.plant = plant->w;
  s.o.plant_period_s = FANS_PERIOD_S;
  s.o.lockstep = 1;
  s.o.host = "127.0.0.1";
  s.o.port = free_port();
  s.o.stop = &s.stop;
  assert_int_equal(pthread_create(&s.th, NULL, server_main, &s), 0);
  ht_regmap map;
  char err[512] = "", uri[64];
  if (ht_regmap_of_world(&map, law.w, err, sizeof err)) fail_msg("%s", err);
  snprintf(uri, sizeof uri, "modbus-tcp://127.0.0.1:%d", s.o.port);
  ht_io_options io_o;
  ht_io_options_default(&io_o);
  io_o.map = &map;
  io_o.timeout_s = 2.0; /* a loaded machine: the answers are bounded anyway */
  ht_io io;
  int rc = HT_EIO;
  for (int tries = 0; tries < 200 && rc; ++tries) { /* until the server listens */
    rc = ht_io_open(uri, &io_o, &io, err, sizeof err);
    if (rc) sleep_s(0.02);
  }
  if (rc) fail_msg("%s", err);
  ht_config* c = ht_config_create();
  ht_bench_options o;
  ht_bench_options_default(&o);
  o.controller = &law.ctl;
  o.model = law.w;
  o.lockstep = 1;
  o.duration_s = T_RUN;
  ht_bench_result res;
  const double t0 = mono_s();
  rc = ht_bench_run(c, &io, &o, &res, err, sizeof err);
  printf("served %ld periods in lock-step in %.2f s of wall time\n", res.periods, mono_s() - t0);
  ht_io_close(&io);
  stop(&s);
  if (rc) fail_msg("%s", err);
  if (res.end != HT_BENCH_END_DONE) fail_msg("the bench run ended %d: %s", res.end, res.fault);
  assert_int_equal(res.periods, NSAMPLES);
  assert_int_equal(res.safe_confirmed, HT_WRITE_READ_BACK);
  assert_int_equal(law.law.n_trace, NSAMPLES);
  assert_true(fabs(ht_world_time(plant->w) - T_RUN) < 1e-9);
  ht_world_free(&law.w);
  ht_config_free(&c);
}

/* A simulated run of the same model and law to T; its readings in trace. */
static void simulated_run(const fans_spec* spec, fans_rig* r, double* trace) {
  fans_spec own = *spec;
  own.external = 0;
  build_spec(r, &own);
  r->law.trace = trace;
  r->law.cap_trace = NSAMPLES + 1;
  if (ht_world_init(r->w, NULL)) fail_msg("%s", ht_world_errmsg(r->w));
  if (ht_world_run(r->w, T_RUN, NULL, NULL)) fail_msg("%s", ht_world_errmsg(r->w));
  if (trace) assert_int_equal(r->law.n_trace, NSAMPLES + 1); /* t = 0 .. T */
}

/* What a reading becomes through its register. */
static double wire(const ht_regmap* m, int sig, double v) {
  uint16_t regs[64] = {0};
  ht_regmap_encode(m, sig, v, regs);
  return ht_regmap_decode(m, sig, regs, NULL);
}

/* Each fan's speed and T_engine at T equal (==) between the simulated and
 * the served run; what the law read over the wire (fan A, fan B, T_engine)
 * is the simulated reading through its register at every sample. */
static void compare(const char* what, int nfans, const fans_rig* sim, const fans_rig* srv, const double* ts,
                    const double* tw, const ht_regmap* m) {
  for (int i = 0; i <= nfans; ++i) {
    char name[32];
    if (i < nfans)
      snprintf(name, sizeof name, "fan%c_rpm", 'A' + i);
    else
      snprintf(name, sizeof name, "T_engine_K");
    const double a = sig(sim->w, name), b = sig(srv->w, name);
    printf("%s: %s simulated %.17g, served %.17g\n", what, name, a, b);
    if (a != b) fail_msg("%s: %s: served %.17g, simulated %.17g", what, name, b, a);
  }
  static const char* const names[3] = {"fanA_rpm", "fanB_rpm", "T_engine_K"};
  const int sg[3] = {sig_of(m, "fan_rpm"), sig_of(m, "fanB_rpm"), HT_RS_T_ENGINE};
  double worst[3] = {0, 0, 0};
  for (int k = 0; k < NSAMPLES; ++k)
    for (int i = 0; i < 3; ++i) {
      const double y = ts[3 * k + i], got = tw[3 * k + i];
      if (got != wire(m, sg[i], y))
        fail_msg("%s: sample %d: the law read %s %.17g over the wire, the simulated reading %.17g is %.17g there",
                 what, k, names[i], got, y, wire(m, sg[i], y));
      worst[i] = fmax(worst[i], fabs(got - y));
    }
  printf("%s: readings over the wire within %.3g rpm, %.3g rpm, %.3g K of the simulated ones\n", what, worst[0],
         worst[1], worst[2]);
  assert_true(worst[0] <= 0.05 + 1e-9 && worst[1] <= 0.05 + 1e-9 && worst[2] <= 0.005 + 1e-9);
}

/* A simulated and a served run of spec, compared; the worlds are returned
 * (free them). */
static void served_and_simulated(const char* what, const fans_spec* spec, fans_rig* sim, fans_rig* srv) {
  double* buf = calloc((size_t)(2 * 3 * (NSAMPLES + 1)), sizeof(double));
  assert_non_null(buf);
  double *ts = buf, *tw = buf + 3 * (NSAMPLES + 1);
  simulated_run(spec, sim, ts);
  served_run(spec, srv, tw);
  ht_regmap m;
  char err[256];
  if (ht_regmap_of_world(&m, srv->w, err, sizeof err)) fail_msg("%s", err);
  /* the commands are whole counts: they decode to the doubles the law wrote */
  for (int i = 0; i < spec->nfans; ++i) {
    char name[32];
    snprintf(name, sizeof name, i ? "u_c%c_V" : "u_fan_V", 'A' + i);
    assert_true(wire(&m, sig_of(&m, name), spec->u_fan_V[i]) == spec->u_fan_V[i]);
  }
  assert_true(wire(&m, HT_RC_U_PUMP, 8.0) == 8.0);
  const double Q = isnan(spec->Q_W) ? spec->Q0_W : spec->Q_W;
  assert_true(wire(&m, HT_RC_Q_HEATER, Q) == Q);
  compare(what, spec->nfans, sim, srv, ts, tw, &m);
  free(buf);
}

static void test_served_equals_simulated(void** st) {
  (void)st;
  fans_rig sim, srv, sim2, srv2;
  const fans_spec apart = {.nfans = 2, .u_fan_V = {8.0, 3.0}, .Q0_W = 0.0, .Q_W = 12000.0};
  served_and_simulated("8 V, 3 V", &apart, &sim, &srv);
  const double a = sig(srv.w, "fanA_rpm"), b = sig(srv.w, "fanB_rpm");
  assert_true(a > 1.5 * b && b > 100.0); /* the two fans are commanded apart */
  /* swapped commands over the wire swap the speeds */
  const fans_spec swapped = {.nfans = 2, .u_fan_V = {3.0, 8.0}, .Q0_W = 0.0, .Q_W = 12000.0};
  served_and_simulated("3 V, 8 V", &swapped, &sim2, &srv2);
  const double a2 = sig(srv2.w, "fanA_rpm"), b2 = sig(srv2.w, "fanB_rpm");
  printf("served: (8 V, 3 V) %.9g, %.9g rpm; swapped %.9g, %.9g rpm\n", a, b, a2, b2);
  assert_true(fabs(a2 - b) <= 1e-6 * fabs(b) && fabs(b2 - a) <= 1e-6 * fabs(a));
  /* the last safe state reached fan B too: its command at the top of its range */
  double u[16];
  const int nu = ht_world_actuator_count(srv.w);
  assert_int_equal(ht_world_read_actuators(srv.w, u, nu), HT_OK);
  assert_true(u[srv.law.a_fan[0]] == 10.0 && u[srv.law.a_fan[1]] == 10.0);
  ht_world_free(&sim.w);
  ht_world_free(&srv.w);
  ht_world_free(&sim2.w);
  ht_world_free(&srv2.w);
}

/* The commands a law finds held at its first sample are the model's at t =
 * 0 on a bench as in a world: a law that leaves the heater as it finds it
 * holds the heat input's own 12 kW (the model's command at t = 0) in both, so
 * the served engine heats as the simulated one, bit for bit (a loop that
 * handed the law zeros wrote 0 W from the first sample on: T_engine at 10 s
 * 304.226 K against 305.381 K). */
static void test_held_commands(void** st) {
  (void)st;
  fans_rig sim, srv;
  const fans_spec held = {.nfans = 2, .u_fan_V = {8.0, 3.0}, .Q0_W = 12000.0, .Q_W = NAN};
  served_and_simulated("heater held", &held, &sim, &srv);
  /* the heater really was held at 12 kW: the engine gained what the 8 V, 3
   * V run with 12 kW commanded gains (served_equals_simulated's numbers) */
  fans_rig cmd;
  const fans_spec commanded = {.nfans = 2, .u_fan_V = {8.0, 3.0}, .Q0_W = 0.0, .Q_W = 12000.0};
  simulated_run(&commanded, &cmd, NULL);
  printf("T_engine at %g s: heater held %.17g K, 12 kW commanded %.17g K\n", T_RUN, sig(srv.w, "T_engine_K"),
         sig(cmd.w, "T_engine_K"));
  assert_true(sig(srv.w, "T_engine_K") == sig(cmd.w, "T_engine_K"));
  ht_world_free(&cmd.w);
  ht_world_free(&sim.w);
  ht_world_free(&srv.w);
  /* the model's commands at t = 0, before and after init: the heat input's
   * own power on the heater, 0 on the valves and coils */
  fans_rig m;
  build_spec(&m, &held);
  const int nu = ht_world_actuator_count(m.w);
  double u0[32], u1[32];
  assert_true(nu <= 32);
  assert_int_equal(ht_world_initial_actuators(m.w, u0, nu), HT_OK);
  assert_int_equal(ht_world_initial_actuators(m.w, u0, nu - 1), HT_EINVAL);
  for (int i = 0; i < nu; ++i) assert_true(u0[i] == (i == m.law.a_heater ? 12000.0 : 0.0));
  if (ht_world_init(m.w, NULL) || ht_world_run(m.w, 1.0, NULL, NULL)) fail_msg("%s", ht_world_errmsg(m.w));
  assert_int_equal(ht_world_initial_actuators(m.w, u1, nu), HT_OK);
  assert_memory_equal(u0, u1, (size_t)nu * sizeof u0[0]);
  ht_world_free(&m.w);
}

/* More command registers than the 8 after seq: a model of five fans (fans B
 * to E: a command and two coils each, 12 registers) gets its commands in
 * holding 8-19, one block written in one request, and inject after it (20);
 * served over loopback, each fan's speed and T_engine equal the simulation
 * bit for bit. */
static void test_many_commands(void** st) {
  (void)st;
  const fans_spec five = {.nfans = 5, .u_fan_V = {8.0, 3.0, 5.0, 6.0, 7.0}, .Q0_W = 0.0, .Q_W = 12000.0};
  fans_rig sim, srv;
  build_spec(&sim, &five);
  ht_regmap m;
  char err[512] = "";
  if (ht_regmap_of_world(&m, sim.w, err, sizeof err)) fail_msg("%s", err);
  assert_int_equal(ht_world_actuator_count(sim.w), 5 * 3 + 3 + 1);
  for (int f = 1; f < 5; ++f) {
    char u[16], c1[16], c2[16];
    snprintf(u, sizeof u, "u_c%c_V", 'A' + f);
    snprintf(c1, sizeof c1, "coil1_c%c", 'A' + f);
    snprintf(c2, sizeof c2, "coil2_c%c", 'A' + f);
    const int base = 8 + 3 * (f - 1); /* after seq (6-7) */
    assert_int_equal(m.e[sig_of(&m, u)].addr, base);
    assert_int_equal(m.e[sig_of(&m, c1)].addr, base + 1);
    assert_int_equal(m.e[sig_of(&m, c2)].addr, base + 2);
    assert_int_equal(m.e[sig_of(&m, u)].table, HT_REG_HOLDING);
    assert_int_equal(m.e[sig_of(&m, u)].chan, sim.law.a_fan[f]);
  }
  assert_int_equal(m.e[HT_RC_INJECT].addr, 20);
  assert_int_equal(ht_regmap_table_size(&m, HT_REG_HOLDING), 21);
  assert_int_equal(ht_regmap_check(&m, err, sizeof err), HT_OK);
  /* the named signals are where the built-in map has them */
  ht_regmap def;
  ht_regmap_default(&def);
  for (int s = 0; s < HT_RC_INJECT; ++s) assert_int_equal(m.e[s].addr, def.e[s].addr);
  ht_world_free(&sim.w);
  served_and_simulated("five fans", &five, &sim, &srv);
  /* the five commands reached five different speeds, ordered as the commands */
  const double rpm[5] = {sig(srv.w, "fanA_rpm"), sig(srv.w, "fanB_rpm"), sig(srv.w, "fanC_rpm"),
                         sig(srv.w, "fanD_rpm"), sig(srv.w, "fanE_rpm")};
  assert_true(rpm[1] < rpm[2] && rpm[2] < rpm[3] && rpm[3] < rpm[4] && rpm[4] < rpm[0]);
  ht_world_free(&sim.w);
  ht_world_free(&srv.w);
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_thesis_map),
      cmocka_unit_test(test_two_fan_map),
      cmocka_unit_test(test_served_equals_simulated),
      cmocka_unit_test(test_held_commands),
      cmocka_unit_test(test_many_commands),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
