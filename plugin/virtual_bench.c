/* virtual_bench.c -- a Modbus/TCP server that runs the simulated plant behind
 * the register map, so the real-bench path is tested end to end on loopback.
 *
 * The plant is the thesis bench (ht_bench_build) with control = external:
 * commands written to the holding registers are handed to the plant with
 * ht_world_set_actuators, which applies them at the plant's current time; the
 * input registers show ht_world_get_sensors after every step.  A command
 * written after the controller saw the sensors at t_k acts from t_k, as in the
 * in-process simulation (docs/register-map.md).
 *
 * Real time: ht_world_step on absolute CLOCK_MONOTONIC deadlines, requests
 * served in between (select with the time to the next deadline).  Lock-step:
 * the plant advances one period each time the sequence register passes the
 * step counter (the controller's command write is its step request).  The
 * watchdog, armed by the first command, puts the plant in its safe state when
 * no command has arrived for watchdog_periods periods of wall time.
 */
#define _POSIX_C_SOURCE 200809L
#include "hydrotherm/hydrotherm.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/select.h>
#include <time.h>
#include <unistd.h>

#ifdef HT_HAVE_MODBUS
#include <modbus.h>
#endif

void ht_vbench_options_default(ht_vbench_options* o) {
  memset(o, 0, sizeof *o);
  o->host = "127.0.0.1";
  o->port = 1502;
  o->watchdog_periods = 50;
  ht_actuators_safe_default(&o->safe);
  o->open_tc_at_s = -1.0;
}

#ifndef HT_HAVE_MODBUS
int ht_virtual_bench_run(const ht_config* c, const ht_vbench_options* o, char* err, size_t n) {
  (void)c;
  (void)o;
  snprintf(err, n, "virtual bench: this build has no libmodbus");
  return HT_EINVAL;
}
#else

static double mono_s(void) {
  struct timespec t;
  clock_gettime(CLOCK_MONOTONIC, &t);
  return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

typedef struct vbench {
  const ht_vbench_options* o;
  const ht_regmap* map;
  ht_world* w;
  modbus_mapping_t* mb;
  double period_s;
  long k;                 /* periods advanced                                   */
  int tripped;            /* watchdog state                                     */
  int armed;              /* a command has arrived                              */
  double last_cmd_s;      /* monotonic time of the last command                 */
  ht_actuators cmd;       /* commands from the registers                        */
} vbench;

static void vmsg(const vbench* b, const char* fmt, double t, const char* tail) {
  if (!b->o->msg) return;
  fprintf(b->o->msg, fmt, t, tail);
  fflush(b->o->msg);
}

/* Input registers from the plant's sensors (and the injected faults). */
static void publish(vbench* b) {
  ht_sensors s;
  ht_world_get_sensors(b->w, &s);
  uint16_t* R = b->mb->tab_input_registers;
  const ht_regmap* m = b->map;
  const double v[HT_RS_NSENSORS] = {ht_world_time(b->w), s.T_engine_K, s.T_radiator_K,
                                    s.T_ambient_K, s.fan_rpm, s.pump_rpm, s.coolant_kgs,
                                    s.p_fan_supply_Pa, s.p_fan_return_Pa, s.p_pump_supply_Pa,
                                    s.p_pump_return_Pa, (double)b->k,
                                    (double)((b->tripped ? HT_BENCH_STATUS_WATCHDOG : 0) |
                                             (b->o->lockstep ? HT_BENCH_STATUS_LOCKSTEP : 0))};
  for (int sig = 0; sig < HT_RS_NSENSORS; ++sig) ht_regmap_encode(m, sig, v[sig], R);
  int inject = 0;
  if (m->e[HT_RC_INJECT].present)
    inject = (int)ht_regmap_decode(m, HT_RC_INJECT, b->mb->tab_registers, NULL);
  if (b->o->open_tc_at_s >= 0 && ht_world_time(b->w) >= b->o->open_tc_at_s - 1e-9)
    inject |= HT_BENCH_INJECT_OPEN_TC_ENGINE;
  if (inject & HT_BENCH_INJECT_OPEN_TC_ENGINE) ht_regmap_encode_full_scale(m, HT_RS_T_ENGINE, R);
  if (inject & HT_BENCH_INJECT_OPEN_TC_RADIATOR) ht_regmap_encode_full_scale(m, HT_RS_T_RADIATOR, R);
}

static void read_commands(vbench* b) {
  const uint16_t* H = b->mb->tab_registers;
  const ht_regmap* m = b->map;
  ht_actuators a;
  memset(&a, 0, sizeof a);
  a.u_fan_V = ht_regmap_decode(m, HT_RC_U_FAN, H, NULL);
  a.u_pump_V = ht_regmap_decode(m, HT_RC_U_PUMP, H, NULL);
  a.Q_heater_W = ht_regmap_decode(m, HT_RC_Q_HEATER, H, NULL);
  const int bits = (int)ht_regmap_decode(m, HT_RC_POPPETS, H, NULL);
  for (int i = 0; i < 4; ++i) a.poppet[i] = (bits >> i) & 1;
  a.duty_fan = ht_regmap_decode(m, HT_RC_DUTY_FAN, H, NULL);
  a.duty_pump = ht_regmap_decode(m, HT_RC_DUTY_PUMP, H, NULL);
  b->cmd = a;
}

static int step(vbench* b, char* err, size_t n) {
  const int rc = ht_world_step(b->w);
  if (rc) {
    snprintf(err, n, "virtual bench: the plant failed at t = %.6g s: %s", ht_world_time(b->w),
             ht_world_errmsg(b->w));
    return rc;
  }
  b->k++;
  publish(b);
  return HT_OK;
}

static int build(const ht_config* c, vbench* b, char* err, size_t n) {
  ht_config* cc = ht_config_clone(c);
  if (!cc) return HT_ENOMEM;
  int rc = ht_config_set(cc, "control", 2, err, n);
  b->w = rc ? NULL : ht_world_create();
  if (!rc && !b->w) rc = HT_ENOMEM;
  if (!rc && (rc = ht_bench_build(b->w, cc, NULL)) != 0)
    snprintf(err, n, "virtual bench: %s", ht_world_errmsg(b->w));
  double v;
  ht_run_options ro;
  ht_run_options_default(&ro);
  if (ht_config_get(cc, "rtol", &v) == HT_OK) ro.rtol = v;
  if (ht_config_get(cc, "atol_scale", &v) == HT_OK) ro.atol_scale = v;
  if (ht_config_get(cc, "reinit_du_V", &v) == HT_OK) ro.reinit_du_V = v;
  if (ht_config_get(cc, "period_s", &v) == HT_OK) b->period_s = v;
  ht_config_free(&cc);
  /* before any command: valves closed, heaters off */
  ht_actuators idle;
  memset(&idle, 0, sizeof idle);
  if (!rc) rc = ht_world_set_actuators(b->w, &idle);
  if (!rc && (rc = ht_world_init(b->w, &ro)) != 0)
    snprintf(err, n, "virtual bench: %s", ht_world_errmsg(b->w));
  return rc;
}

#define MAX_CLIENTS 8

int ht_virtual_bench_run(const ht_config* c, const ht_vbench_options* o, char* err, size_t n) {
  if (!c) return HT_EINVAL;
  ht_vbench_options def;
  if (!o) {
    ht_vbench_options_default(&def);
    o = &def;
  }
  ht_regmap defmap;
  const ht_regmap* map = o->map;
  if (!map) {
    ht_regmap_default(&defmap);
    map = &defmap;
  }
  int rc = ht_regmap_check(map, err, n);
  if (rc) return rc;
  vbench b;
  memset(&b, 0, sizeof b);
  b.o = o;
  b.map = map;
  if ((rc = build(c, &b, err, n)) != 0) {
    ht_world_free(&b.w);
    return rc;
  }
  const char* host = o->host ? o->host : "127.0.0.1";
  const int port = o->port > 0 ? o->port : 1502;
  modbus_t* ctx = modbus_new_tcp(host, port);
  b.mb = modbus_mapping_new(0, 0, ht_regmap_table_size(map, HT_REG_HOLDING),
                            ht_regmap_table_size(map, HT_REG_INPUT));
  int server = ctx ? modbus_tcp_listen(ctx, MAX_CLIENTS) : -1;
  if (!ctx || !b.mb || server < 0) {
    snprintf(err, n, "virtual bench: cannot listen on %s:%d: %s", host, port, modbus_strerror(errno));
    if (b.mb) modbus_mapping_free(b.mb);
    if (ctx) modbus_free(ctx);
    ht_world_free(&b.w);
    return HT_EIO;
  }
  publish(&b);
  const long wd = o->watchdog_periods > 0 ? o->watchdog_periods : 50;
  const double wd_s = (double)wd * b.period_s;
  if (o->msg) {
    fprintf(o->msg, "hydrotherm: virtual-bench: listening on %s:%d (%s, period %g s, watchdog %ld periods)\n",
            host, port, o->lockstep ? "lock-step" : "real time", b.period_s, wd);
    fflush(o->msg);
  }
  int clients[MAX_CLIENTS];
  int nclients = 0;
  uint8_t query[MODBUS_TCP_MAX_ADU_LENGTH];
  const double t0 = mono_s();
  double deadline = t0 + b.period_s;
  rc = HT_OK;
  while (!(o->stop && *o->stop)) {
    if (o->t_end_s > 0 && ht_world_time(b.w) >= o->t_end_s - 1e-9) break;
    double now = mono_s();
    double wait = 0.05;
    if (!o->lockstep) wait = deadline - now > 0 ? deadline - now : 0;
    if (b.armed && !b.tripped && wd_s - (now - b.last_cmd_s) < wait)
      wait = fmax(0, wd_s - (now - b.last_cmd_s));
    fd_set rd;
    FD_ZERO(&rd);
    FD_SET(server, &rd);
    int maxfd = server;
    for (int i = 0; i < nclients; ++i) {
      FD_SET(clients[i], &rd);
      if (clients[i] > maxfd) maxfd = clients[i];
    }
    struct timeval tv = {(time_t)wait, (suseconds_t)((wait - floor(wait)) * 1e6)};
    const int ns = select(maxfd + 1, &rd, NULL, NULL, &tv);
    if (ns < 0 && errno != EINTR) {
      snprintf(err, n, "virtual bench: select: %s", strerror(errno));
      rc = HT_EIO;
      break;
    }
    if (ns > 0 && FD_ISSET(server, &rd)) {
      int s = server;
      const int fd = modbus_tcp_accept(ctx, &s);
      if (fd >= 0) {
        if (nclients < MAX_CLIENTS)
          clients[nclients++] = fd;
        else
          close(fd);
      }
    }
    for (int i = 0; ns > 0 && i < nclients; ++i) {
      if (!FD_ISSET(clients[i], &rd)) continue;
      modbus_set_socket(ctx, clients[i]);
      const int len = modbus_receive(ctx, query);
      if (len < 0) { /* closed or garbled: drop this client */
        close(clients[i]);
        clients[i] = clients[--nclients];
        --i;
        continue;
      }
      if (len == 0) continue;
      modbus_reply(ctx, query, len, b.mb);
      const int hl = modbus_get_header_length(ctx);
      const uint8_t fc = query[hl];
      if (fc != 0x06 && fc != 0x10 && fc != 0x17) continue;
      /* a command write: feed the watchdog, hand the commands to the plant */
      b.last_cmd_s = mono_s();
      b.armed = 1;
      if (b.tripped) {
        b.tripped = 0;
        vmsg(&b, "hydrotherm: virtual-bench: t = %.3f s: %s\n", ht_world_time(b.w),
             "commands again: watchdog cleared");
      }
      read_commands(&b);
      ht_world_set_actuators(b.w, &b.cmd);
      if (o->lockstep && map->e[HT_RC_SEQ].present) {
        const double seq = ht_regmap_decode(map, HT_RC_SEQ, b.mb->tab_registers, NULL);
        for (int guard = 0; (double)b.k < seq && guard < 1000 && rc == HT_OK; ++guard)
          rc = step(&b, err, n);
      }
      publish(&b);
    }
    if (rc) break;
    now = mono_s();
    if (b.armed && !b.tripped && now - b.last_cmd_s > wd_s) {
      b.tripped = 1;
      ht_world_set_actuators(b.w, &o->safe);
      char tail[200];
      snprintf(tail, sizeof tail,
               "watchdog tripped: no command for %ld periods (%.3f s): safe state (fan %g V, pump %g V, heaters %g W)",
               wd, wd_s, o->safe.u_fan_V, o->safe.u_pump_V, o->safe.Q_heater_W);
      vmsg(&b, "hydrotherm: virtual-bench: t = %.3f s: %s\n", ht_world_time(b.w), tail);
      publish(&b);
    }
    if (!o->lockstep && now >= deadline) {
      /* catch up at most a few periods, then re-anchor to the wall clock */
      for (int guard = 0; now >= deadline && guard < 5 && rc == HT_OK; ++guard) {
        rc = step(&b, err, n);
        deadline += b.period_s;
      }
      if (now >= deadline) deadline = now + b.period_s;
    }
    if (rc) break;
  }
  for (int i = 0; i < nclients; ++i) close(clients[i]);
  close(server);
  modbus_mapping_free(b.mb);
  modbus_free(ctx);
  if (o->msg) {
    fprintf(o->msg, "hydrotherm: virtual-bench: stopped at t = %.3f s after %ld periods\n",
            ht_world_time(b.w), b.k);
    fflush(o->msg);
  }
  ht_world_free(&b.w);
  return rc;
}
#endif
