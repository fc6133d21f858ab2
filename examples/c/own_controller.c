/* own_controller.c -- a program's own control law, run by hydrotherm in the
 * simulation and on a bench, unchanged.
 *
 * The law: the fan's valve switched between 0 V and 8 V with a 1 K hysteresis
 * band around 322 K (an on/off thermostat, as a contrast to the thesis's PID);
 * the pump's valve held at 6 V; the heaters asked for 12 kW.  Its state is one
 * double (the fan on or off), which hydrotherm keeps in the Simbody State in a
 * simulation and in the bench loop's array on a bench.  It samples at its own
 * period (0.1 s: a thermostat needs no 100 Hz), which both runners take from
 * its ops table, and holds the engine to its set point: that is its reference
 * (T_ref_K, and the metrics' e_ss and e_max).
 *
 *   own_controller [SECONDS]                simulates the thesis bench (Test 1's
 *                                           plant) for SECONDS (default 1500)
 *   own_controller SECONDS modbus-tcp://127.0.0.1:1502 [--lockstep]
 *                                           drives whatever answers there (e.g.
 *                                           `hydrotherm virtual-bench --lockstep`)
 *
 * It checks its own answer in the simulation: after the warm-up the engine
 * stays within the hysteresis band (plus the overshoot the fan's lag allows,
 * 1 K) and the fan command is only ever 0 or 8 V.  Prints PASS or FAIL.
 */
#include <hydrotherm/hydrotherm.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct onoff {
  double T_set_K, band_K, u_on_V, u_pump_V, Q_W, period_s;
} onoff;

static int onoff_size(const void* c) {
  (void)c;
  return 1;
}

static void onoff_reset(const void* c, double* x) {
  (void)c;
  x[0] = 0.0; /* fan off */
}

static int onoff_step(const void* content, double* x, double t, const ht_sensors* s, ht_actuators* a) {
  const onoff* p = content;
  (void)t;
  if (!isfinite(s->T_engine_K)) return -1; /* no reading: refuse to guess */
  if (s->T_engine_K > p->T_set_K + 0.5 * p->band_K) x[0] = 1.0;
  if (s->T_engine_K < p->T_set_K - 0.5 * p->band_K) x[0] = 0.0;
  a->u_fan_V = x[0] != 0.0 ? p->u_on_V : 0.0;
  a->u_pump_V = p->u_pump_V;
  a->Q_heater_W = p->Q_W;
  return 0;
}

static double onoff_reference(const void* content, const double* x, double t) {
  (void)x;
  (void)t;
  return ((const onoff*)content)->T_set_K;
}

static double onoff_period(const void* content) { return ((const onoff*)content)->period_s; }

/* no PWM edges between samples (next_event, event), nothing to free */
static const ht_controller_ops k_onoff_ops = {.name = "on-off fan",
                                              .state_size = onoff_size,
                                              .reset = onoff_reset,
                                              .step = onoff_step,
                                              .reference = onoff_reference,
                                              .period_s = onoff_period};

typedef struct check {
  double T_lo, T_hi, t_reach;
  int bad_command;
} check;

static int watch(ht_world* w, void* user) {
  check* c = user;
  double t, T, u;
  ht_world_get(w, "t_s", &t);
  ht_world_get(w, "T_engine_K", &T);
  ht_world_get(w, "u_fan_V", &u);
  if (u != 0.0 && u != 8.0) c->bad_command = 1;
  if (c->t_reach < 0 && T >= 322.0) c->t_reach = t;
  if (c->t_reach >= 0 && t > c->t_reach + 100.0) {
    if (T < c->T_lo) c->T_lo = T;
    if (T > c->T_hi) c->T_hi = T;
  }
  return 0;
}

int main(int argc, char** argv) {
  const double T_end = argc > 1 ? atof(argv[1]) : 1500.0;
  onoff law = {.T_set_K = 322.0, .band_K = 1.0, .u_on_V = 8.0, .u_pump_V = 6.0, .Q_W = 12000.0, .period_s = 0.1};
  const ht_controller ctl = {&law, &k_onoff_ops};
  char err[512];
  ht_config* c = ht_config_create();
  if (!c || ht_config_set(c, "duration_s", T_end, err, sizeof err)) {
    fprintf(stderr, "own_controller: %s\n", err);
    return 2;
  }
  if (argc > 2) { /* the same object on a bench */
    ht_io io;
    if (ht_io_open(argv[2], NULL, &io, err, sizeof err)) {
      fprintf(stderr, "own_controller: %s\n", err);
      return 2;
    }
    ht_bench_options o;
    ht_bench_options_default(&o);
    o.controller = &ctl;
    o.lockstep = argc > 3 && strcmp(argv[3], "--lockstep") == 0;
    o.log = stdout;
    o.msg = stderr;
    ht_bench_result r;
    const int rc = ht_bench_run(c, &io, &o, &r, err, sizeof err);
    ht_io_close(&io);
    ht_config_free(&c);
    if (rc) fprintf(stderr, "own_controller: %s\n", err);
    return rc ? 2 : (r.end == HT_BENCH_END_DONE ? 0 : 1);
  }
  ht_world* w = ht_world_create();
  int rc = ht_bench_build(w, c, NULL);
  if (!rc) rc = ht_world_set_controller(w, &ctl);
  if (!rc) rc = ht_world_init(w, NULL);
  check k = {1e9, -1e9, -1.0, 0};
  if (!rc) rc = ht_world_run(w, T_end, watch, &k);
  if (rc) {
    fprintf(stderr, "own_controller: %s\n", ht_world_errmsg(w));
    ht_world_free(&w);
    ht_config_free(&c);
    return 1;
  }
  ht_metrics m;
  ht_world_get_metrics(w, &m);
  ht_stats st;
  ht_world_get_stats(w, &st);
  printf("on-off fan, simulated %.0f s (%ld samples): reached 322 K at %.1f s, then %.3f..%.3f K, e_ss %.3f K, P_avg %.1f W\n",
         T_end, st.events, k.t_reach, k.T_lo, k.T_hi, m.ess_K, m.pavg_W);
  /* every 0.1 s, t = 0 included */
  const long samples = (long)floor(T_end / law.period_s + 1e-9) + 1;
  const int ok = k.t_reach > 0 && !k.bad_command && k.T_lo > 322.0 - 0.5 - 1.0 && k.T_hi < 322.0 + 0.5 + 1.0 &&
                 st.events == samples && m.ess_K < 0.5 + 1.0;
  printf("%s\n", ok ? "PASS" : "FAIL");
  ht_world_free(&w);
  ht_config_free(&c);
  return ok ? 0 : 1;
}
