/* cli_view.c -- the live console beside bench, virtual-bench and run. */
#define _POSIX_C_SOURCE 200809L
#include "cli_view.h"

#include <math.h>
#include <string.h>

#include "cli.h"

static void on_action(int action, void* user) {
  cli_view* cv = user;
  if (action == HT_VIEW_ACT_SAFE) cv->trip = 1;
  if (action == HT_VIEW_ACT_WATCHDOG_RESET) cv->wd_reset = 1;
}

int cli_view_start(cli_view* cv, const ht_config* c, const char* source, const char* title,
                   const char* controller, const char* params) {
  cv->D_fan_m3_rad = cv->D_pump_m3_rad = NAN;
  if (c) {
    ht_config_get(c, "D_fan_m3_rad", &cv->D_fan_m3_rad);
    ht_config_get(c, "D_pump_m3_rad", &cv->D_pump_m3_rad);
  }
  if (!cv->spec) {
    if (cv->control) {
      cli_error("--view-control needs --view [ADDR:]PORT");
      return -1;
    }
    return 0;
  }
  ht_net_addr na;
  char err[512];
  if (ht_net_addr_parse(cv->spec, 1, &na, err, sizeof err) || !na.numeric) {
    cli_error("--view %s", na.numeric || err[0] ? err : "needs a numeric address (127.0.0.1, [::1])");
    return -1;
  }
  cv->ring = ht_view_ring_create(14); /* 16384 samples: 2.7 min at 100 Hz */
  if (!cv->ring) {
    cli_error("--view: out of memory");
    return -1;
  }
  ht_view_options o;
  ht_view_options_default(&o);
  o.host = na.host;
  o.port = na.port;
  o.allow_remote = cv->allow_remote;
  o.control = cv->control;
  o.title = title;
  o.controller = controller;
  o.params = params;
  o.source = source;
  o.on_action = on_action;
  o.user = cv;
  if (ht_view_start(&o, cv->ring, &cv->v, err, sizeof err)) {
    cli_error("%s", err);
    ht_view_ring_free(&cv->ring);
    return -1;
  }
  if (cv->control)
    fprintf(stderr, "hydrotherm: view on %s (control token %s; or open %s#token=%s)\n", ht_view_url(cv->v),
            ht_view_token(cv->v), ht_view_url(cv->v), ht_view_token(cv->v));
  else
    fprintf(stderr, "hydrotherm: view on %s (read-only)\n", ht_view_url(cv->v));
  fflush(stderr);
  return 0;
}

void cli_view_push(cli_view* cv, const ht_view_sample* s) {
  if (cv && cv->ring) ht_view_ring_push(cv->ring, s);
}

/* hydraulic power of an ideal motor: pressure drop x displacement x speed */
static double motor_W(double p_sup, double p_ret, double D, double rpm) {
  return (p_sup - p_ret) * D * rpm * (6.283185307179586 / 60.0);
}

void cli_view_bench_period(const ht_bench_period* p, void* user) {
  cli_view* cv = user;
  const ht_sensors* s = p->s;
  const ht_actuators* a = p->a;
  const double P = motor_W(s->p_fan_supply_Pa, s->p_fan_return_Pa, cv->D_fan_m3_rad, s->fan_rpm) +
                   motor_W(s->p_pump_supply_Pa, s->p_pump_return_Pa, cv->D_pump_m3_rad, s->pump_rpm);
  int flags = 0;
  if (p->faulted) flags |= HT_VIEW_FAULT;
  if (p->link_down) flags |= HT_VIEW_LINK_DOWN;
  if (p->bench_status >= 0 && (p->bench_status & HT_BENCH_STATUS_WATCHDOG)) flags |= HT_VIEW_WATCHDOG;
  if (p->range_fault) flags |= HT_VIEW_SENSOR;
  const ht_view_sample v = {
      .t_s = p->t_s,
      .T_engine_K = s->T_engine_K,
      .T_ref_K = p->T_ref_K,
      .T_radiator_K = s->T_radiator_K,
      .fan_rpm = s->fan_rpm,
      .pump_rpm = s->pump_rpm,
      .u_fan_V = a->u_fan_V,
      .u_pump_V = a->u_pump_V,
      .duty_fan = a->duty_fan,
      .duty_pump = a->duty_pump,
      .Q_heater_W = a->Q_heater_W,
      .P_hyd_W = P,
      .late_us = 1e6 * p->late_s,
      .overruns = (double)p->overruns,
      .flags = flags,
      .coils = (a->poppet[0] ? 1 : 0) | (a->poppet[1] ? 2 : 0) | (a->poppet[2] ? 4 : 0) | (a->poppet[3] ? 8 : 0),
  };
  if (cv->ring) ht_view_ring_push(cv->ring, &v);
  if (cv->tty) ht_view_ring_push(cv->tty, &v);
}

static void* tty_main(void* arg) {
  cli_view* cv = arg;
  ht_view_sample s, last;
  int have = 0;
  while (!cv->tty_quit) {
    while (ht_view_ring_pop(cv->tty, &s, NULL)) {
      last = s;
      have = 1;
    }
    if (have) {
      const int fl = (int)last.flags;
      char faults[96];
      snprintf(faults, sizeof faults, "%s%s%s%s", fl & HT_VIEW_FAULT ? " SAFE-STATE" : "",
               fl & HT_VIEW_SENSOR ? " SENSOR" : "", fl & HT_VIEW_LINK_DOWN ? " LINK-DOWN" : "",
               fl & HT_VIEW_WATCHDOG ? " WATCHDOG" : "");
      fprintf(stderr, "\rt %8.2f s  T_e %7.2f K  e %+6.2f K  fan %5.0f pump %5.0f rpm  u %4.2f/%4.2f V  "
                      "duty %3.2f/%3.2f  Q %5.0f W  faults:%s  overruns %.0f\033[K",
              last.t_s, last.T_engine_K, last.T_engine_K - last.T_ref_K, last.fan_rpm, last.pump_rpm, last.u_fan_V,
              last.u_pump_V, last.duty_fan, last.duty_pump, last.Q_heater_W, faults[0] ? faults : " none",
              last.overruns);
      fflush(stderr);
    }
    const struct timespec ts = {0, 250 * 1000 * 1000};
    nanosleep(&ts, NULL);
  }
  if (have) fputs("\n", stderr);
  return NULL;
}

int cli_view_tty_start(cli_view* cv) {
  cv->tty = ht_view_ring_create(4);
  if (!cv->tty) return -1;
  cv->tty_quit = 0;
  if (pthread_create(&cv->tty_thread, NULL, tty_main, cv) != 0) {
    ht_view_ring_free(&cv->tty);
    return -1;
  }
  return 0;
}

void cli_view_tty_stop(cli_view* cv) {
  if (!cv->tty) return;
  cv->tty_quit = 1;
  pthread_join(cv->tty_thread, NULL);
  ht_view_ring_free(&cv->tty);
}

void cli_view_stop(cli_view* cv) {
  if (!cv) return;
  ht_view_stop(&cv->v);
  ht_view_ring_free(&cv->ring);
}
