/* bench_loop.c -- the controller loop that drives a bench through an ht_io.
 *
 * Each period: (wall mode) sleep to the absolute deadline on CLOCK_MONOTONIC
 * with clock_nanosleep(TIMER_ABSTIME) and record the wake-up lateness; read
 * the sensors; check them; run the scenario's controller exactly as the
 * simulated controller does (plant.cpp controlSample: T_ref from
 * ht_pid_reference, ht_pid_step, heater power from the Q_in_W schedule,
 * commands clamped to 0..10 V); write; log one CSV row and flush.  In
 * lock-step mode there is no sleeping: the command write is the bench's step
 * request, and the bench's step counter must follow the loop's.
 *
 * A fault (read or write failure, a sensor out of range, the bench out of
 * step) latches the safe state from the same period on; a link that stays
 * down, or a bench that stays connected but answers no read, longer than
 * give_up_s (at once in lock-step) ends the run.  All memory
 * (jitter histogram, stdio buffer via the header) is taken before the loop.
 */
#define _GNU_SOURCE
#include "hydrotherm/hydrotherm.h"

#include <errno.h>
#include <math.h>
#include <sched.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <time.h>

#include "config.h"
#include "pid.h"

#define HIST_N 200000 /* 1 us bins of wake-up lateness; the last bin holds all above */

void ht_actuators_safe_default(ht_actuators* a) {
  memset(a, 0, sizeof *a);
  a->u_fan_V = 10.0;
  a->u_pump_V = 10.0;
  a->Q_heater_W = 0.0;
  a->duty_fan = 1.0;
  a->duty_pump = 1.0;
  for (int i = 0; i < 4; ++i) a->poppet[i] = 1;
}

void ht_bench_options_default(ht_bench_options* o) {
  memset(o, 0, sizeof *o);
  o->give_up_s = 5.0;
  ht_actuators_safe_default(&o->safe);
}

static double clampd(double x, double lo, double hi) {
  if (!(x >= lo)) return lo; /* NaN -> lo */
  return x > hi ? hi : x;
}

static void clamp_actuators(ht_actuators* a) {
  a->u_fan_V = clampd(a->u_fan_V, 0.0, 10.0);
  a->u_pump_V = clampd(a->u_pump_V, 0.0, 10.0);
  a->Q_heater_W = clampd(a->Q_heater_W, 0.0, 1e6);
  a->duty_fan = clampd(a->duty_fan, 0.0, 1.0);
  a->duty_pump = clampd(a->duty_pump, 0.0, 1.0);
}

static double ts_s(const struct timespec* t) { return (double)t->tv_sec + 1e-9 * (double)t->tv_nsec; }

static double wall_now(void) {
  struct timespec n;
  clock_gettime(CLOCK_MONOTONIC, &n);
  return ts_s(&n);
}

static void ts_add(struct timespec* t, double s) {
  long long ns = (long long)t->tv_nsec + llround(s * 1e9);
  t->tv_sec += (time_t)(ns / 1000000000LL);
  t->tv_nsec = (long)(ns % 1000000000LL);
}

typedef struct jitter {
  unsigned* hist;
  long n;
  double max_s;
} jitter;

static double percentile(const jitter* j, double q) {
  if (j->n == 0) return 0.0;
  const long want = (long)ceil(q * (double)j->n);
  long acc = 0;
  for (int i = 0; i < HIST_N; ++i) {
    acc += j->hist[i];
    if (acc >= want) return i == HIST_N - 1 ? j->max_s : (i + 0.5) * 1e-6;
  }
  return j->max_s;
}

static void fill_stats(const jitter* j, ht_bench_result* r) {
  r->jitter_p50_s = percentile(j, 0.50);
  r->jitter_p99_s = percentile(j, 0.99);
  r->jitter_max_s = j->max_s;
}

void ht_bench_report(FILE* f, const ht_bench_result* r) {
  if (!f) return;
  fprintf(f,
          "bench: %ld periods, jitter p50 %.1f us, p99 %.1f us, max %.1f us, %ld overruns%s%s\n",
          r->periods, 1e6 * r->jitter_p50_s, 1e6 * r->jitter_p99_s, 1e6 * r->jitter_max_s,
          r->overruns, r->rt_granted ? ", SCHED_FIFO" : "", r->mlock_granted ? ", memory locked" : "");
  fflush(f);
}

static void log_fault(const ht_bench_options* o, double t, const char* why, const ht_actuators* s) {
  if (o->log) {
    fprintf(o->log, "# fault at t_s=%.6f: %s; safe state: u_fan_V=%g u_pump_V=%g Q_in_W=%g\n", t, why,
            s->u_fan_V, s->u_pump_V, s->Q_heater_W);
    fflush(o->log);
  }
  if (o->msg) {
    fprintf(o->msg, "hydrotherm: bench: t = %.3f s: fault: %s: safe state (fan %g V, pump %g V, heaters %g W)\n",
            t, why, s->u_fan_V, s->u_pump_V, s->Q_heater_W);
    fflush(o->msg);
  }
}

static const char k_cols[] =
    "t_s,T_engine_K,T_radiator_K,T_ref_K,fan_rpm,pump_rpm,u_fan_V,u_pump_V,Q_in_W,T_ambient_K,"
    "coolant_kgs,p_fan_supply_Pa,p_fan_return_Pa,p_pump_supply_Pa,p_pump_return_Pa,bench_t_s,"
    "safe_state,late_us";

int ht_bench_run(const ht_config* c, ht_io* io, const ht_bench_options* opt, ht_bench_result* r,
                 char* err, size_t n) {
  if (!c || !io || !io->ops || !io->ops->read_sensors || !io->ops->write_actuators || !r) return HT_EINVAL;
  ht_bench_options def;
  if (!opt) {
    ht_bench_options_default(&def);
    opt = &def;
  }
  memset(r, 0, sizeof *r);
  r->t_fault_s = -1;
  ht_controller_params p;
  ht_bench_controller_params(c, &p);
  if (p.mode == HT_CONTROL_EXTERNAL) {
    snprintf(err, n, "bench: the scenario's control is 'external': there is no controller to run");
    return HT_EINVAL;
  }
  const double h = p.period_s;
  const double duration = opt->duration_s > 0 ? opt->duration_s : c->v[K_DURATION];
  const long N = (long)floor(duration / h + 1e-9);
  const double give_up = opt->give_up_s > 0 ? opt->give_up_s : 5.0;
  jitter j = {calloc(HIST_N, sizeof(unsigned)), 0, 0.0};
  if (!j.hist) return HT_ENOMEM;

  if (opt->lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0)
      r->mlock_granted = 1;
    else if (opt->msg)
      fprintf(opt->msg, "hydrotherm: bench: memory locking not permitted (%s; needs CAP_IPC_LOCK or a "
                        "memlock limit): running unlocked\n", strerror(errno));
  }
  if (opt->rt_priority > 0 && !opt->lockstep) {
    struct sched_param sp;
    memset(&sp, 0, sizeof sp);
    sp.sched_priority = opt->rt_priority;
    if (sched_setscheduler(0, SCHED_FIFO, &sp) == 0)
      r->rt_granted = 1;
    else if (opt->msg)
      fprintf(opt->msg, "hydrotherm: bench: SCHED_FIFO priority %d not permitted (%s; needs "
                        "CAP_SYS_NICE or an rtprio limit): running at normal priority\n",
              opt->rt_priority, strerror(errno));
  }
  FILE* L = opt->log;
  if (L) {
    fprintf(L, "# hydrotherm %s bench log\n", ht_version());
    fprintf(L, "# scenario: %s (%s)\n", ht_config_name(c), opt->scenario ? opt->scenario : "built-in");
    fprintf(L, "# parameter set: %s\n", opt->params ? opt->params : "thesis bench (defaults)");
    fprintf(L, "# io: %s, %s, period_s %g, duration_s %g\n", opt->io_uri ? opt->io_uri : "?",
            opt->lockstep ? "lock-step" : "real time", h, duration);
    fprintf(L, "%s\n", k_cols);
    fflush(L);
  }

  ht_pid_state st;
  memset(&st, 0, sizeof st);
  ht_actuators act;
  memset(&act, 0, sizeof act);
  int faulted = 0;
  /* give-up clocks run on the monotonic wall clock: a period whose reads time
   * out lasts longer than h, so controller time would understate the outage */
  double down_since = -1;
  double silent_since = -1; /* reads failing (timing out) since then, link up or not */
  long step0 = -1;
  struct timespec start, deadline, now;
  clock_gettime(CLOCK_MONOTONIC, &start);
  deadline = start;
  r->end = HT_BENCH_END_DONE;
  long k;
  for (k = 0; k < N; ++k) {
    if (opt->stop && *opt->stop) {
      r->end = HT_BENCH_END_STOPPED;
      break;
    }
    if (opt->report && *opt->report) {
      *opt->report = 0;
      r->periods = k;
      fill_stats(&j, r);
      ht_bench_report(opt->msg ? opt->msg : stderr, r);
    }
    double late = 0;
    if (!opt->lockstep) {
      while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &deadline, NULL) == EINTR) {
        if (opt->stop && *opt->stop) break;
      }
      clock_gettime(CLOCK_MONOTONIC, &now);
      late = ts_s(&now) - ts_s(&deadline);
      if (late < 0) late = 0;
      const long bin = (long)(late * 1e6);
      j.hist[bin < HIST_N ? bin : HIST_N - 1]++;
      j.n++;
      if (late > j.max_s) j.max_s = late;
    }
    const double t = (double)k * h;
    ht_sensors s;
    memset(&s, 0, sizeof s);
    const int rc = io->ops->read_sensors(io->content, t, &s);
    const char* bad = NULL;
    char why[256];
    why[0] = '\0';
    if (rc < 0) {
      snprintf(why, sizeof why, "%s", *ht_io_errmsg(io) ? ht_io_errmsg(io) : "sensor read failed");
      /* nothing was read: log not-a-number, not zeros */
      s.T_engine_K = s.T_radiator_K = s.T_ambient_K = s.fan_rpm = s.pump_rpm = NAN;
      s.coolant_kgs = s.p_fan_supply_Pa = s.p_fan_return_Pa = NAN;
      s.p_pump_supply_Pa = s.p_pump_return_Pa = s.t_s = NAN;
      if (silent_since < 0) silent_since = wall_now();
    } else {
      silent_since = -1;
      if (ht_io_range_fault(io, &bad)) {
        snprintf(why, sizeof why, "sensor %s out of range (open thermocouple or broken wire?)", bad);
      } else if (!isfinite(s.T_engine_K)) {
        snprintf(why, sizeof why, "sensor T_engine_K is not a number");
      } else if (opt->lockstep && ht_io_bench_step(io) >= 0) {
        if (step0 < 0) step0 = ht_io_bench_step(io);
        if (ht_io_bench_step(io) != step0 + k)
          snprintf(why, sizeof why, "the bench is out of step (step %ld, expected %ld)",
                   ht_io_bench_step(io), step0 + k);
      }
    }
    const int link_down = ht_io_link_down(io);
    if (link_down) {
      if (down_since < 0) down_since = wall_now();
    } else
      down_since = -1;
    if (why[0] && !faulted) {
      faulted = 1;
      r->t_fault_s = t;
      snprintf(r->fault, sizeof r->fault, "%s", why);
      log_fault(opt, t, why, &opt->safe);
    }
    const double T_ref = ht_pid_reference(&p, t);
    if (!faulted) {
      act.Q_heater_W = ht_schedule_value(&c->sched[HT_IN_Q_IN], t, c->v[K_Q_IN]);
      if (p.mode == HT_CONTROL_PID) {
        ht_pid_out out;
        ht_pid_step(&p, &st, s.T_engine_K, T_ref, &out);
        act.u_fan_V = out.u_fan_V;
        act.u_pump_V = out.u_pump_V;
      } else {
        act.u_fan_V = ht_schedule_value(&c->sched[HT_IN_U_FAN], t, c->v[K_U_FAN0]);
        act.u_pump_V = ht_schedule_value(&c->sched[HT_IN_U_PUMP], t, c->v[K_U_PUMP0]);
      }
    } else {
      act = opt->safe;
    }
    clamp_actuators(&act);
    if (!link_down && io->ops->write_actuators(io->content, t, &act) < 0 && !faulted) {
      faulted = 1;
      r->t_fault_s = t;
      snprintf(r->fault, sizeof r->fault, "%s", *ht_io_errmsg(io) ? ht_io_errmsg(io) : "command write failed");
      log_fault(opt, t, r->fault, &opt->safe);
      act = opt->safe;
      clamp_actuators(&act);
      if (!ht_io_link_down(io)) io->ops->write_actuators(io->content, t, &act);
    }
    if (L) {
      fprintf(L, "%.6f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6f,%d,%.1f\n",
              t, s.T_engine_K, s.T_radiator_K, T_ref, s.fan_rpm, s.pump_rpm, act.u_fan_V, act.u_pump_V,
              act.Q_heater_W, s.T_ambient_K, s.coolant_kgs, s.p_fan_supply_Pa, s.p_fan_return_Pa,
              s.p_pump_supply_Pa, s.p_pump_return_Pa, s.t_s, faulted, 1e6 * late);
      fflush(L);
    }
    if (ht_io_link_down(io)) {
      if (down_since < 0) down_since = wall_now();
      if (opt->lockstep || wall_now() - down_since >= give_up) {
        r->end = HT_BENCH_END_LOST;
        ++k;
        break;
      }
    }
    /* a bench that stays connected but silent is lost too */
    if (silent_since >= 0 && (opt->lockstep || wall_now() - silent_since >= give_up)) {
      r->end = HT_BENCH_END_LOST;
      ++k;
      break;
    }
    if (!opt->lockstep) {
      ts_add(&deadline, h);
      clock_gettime(CLOCK_MONOTONIC, &now);
      if (ts_s(&now) > ts_s(&deadline)) {
        r->overruns++;
        /* more than a period behind: skip the missed deadlines rather than run
         * a burst of late samples */
        while (ts_s(&now) > ts_s(&deadline) + h) ts_add(&deadline, h);
      }
    }
  }
  r->periods = k;
  if (r->end == HT_BENCH_END_DONE && faulted) r->end = HT_BENCH_END_FAULT;
  /* leave the bench in its safe state, whatever the end */
  act = opt->safe;
  clamp_actuators(&act);
  if (!ht_io_link_down(io)) io->ops->write_actuators(io->content, (double)k * h, &act);
  if (L) {
    const char* how[] = {"done", "stopped", "fault", "lost the bench"};
    fprintf(L, "# end: %s after %ld periods; safe state written%s\n", how[r->end], k,
            ht_io_link_down(io) ? " (link down: not confirmed)" : "");
    fflush(L);
  }
  fill_stats(&j, r);
  free(j.hist);
  return HT_OK;
}
