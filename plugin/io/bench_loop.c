/* bench_loop.c -- the controller loop that drives a bench through an ht_io.
 *
 * The loop is a clock, not a control law: each period it reads the sensors,
 * checks them, runs the scenario's controller object (ht_controller: the same
 * object and functions the simulation's event handler runs) and writes what
 * the law returns.  Between samples it sleeps to the law's next output change
 * (the PWM edges of the poppet drive) and writes it then.
 *
 * Wall mode: absolute deadlines on CLOCK_MONOTONIC (clock_nanosleep with
 * TIMER_ABSTIME), the wake-up lateness of each sample recorded.  Lock-step
 * mode: no sleeping; each sample's write is the bench's request to advance one
 * period (ht_io_ops.request_step), and the bench's step counter must follow the
 * loop's.  The bench advances whole periods, so an output change between
 * samples takes effect at the next sample's write (the law's state still sees
 * it at its own time, so the commands at every sample equal the simulation's).
 *
 * A fault (read or write failure, a sensor out of range, the bench out of
 * step, overrun_limit periods in a row that overran their deadline, the loop
 * give_up_s behind its wall-clock schedule) latches the safe state from the
 * same period on.  The safe state is confirmed (ht_io_write_confirmed: written,
 * read back, one retry on a new connection, within six response timeouts),
 * then written every period and confirmed again when such a write fails; one
 * that cannot be confirmed ends the run at once and r->safe_confirmed says so.
 * A link that stays down, or a bench that stays connected but answers no read,
 * longer than give_up_s (at once in lock-step), or the loop give_up_s behind
 * its schedule, ends the run; every end confirms the safe state (unless the
 * last period just did).  All memory (jitter histogram, the law's state,
 * stdio buffer via the header) is taken before the loop.
 */
#define _GNU_SOURCE
#include "hydrotherm/hydrotherm_bench.h"
#include "hydrotherm/hydrotherm_files.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdio_ext.h> /* __fpurge */
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "ht_base.h"
#include "realtime.h"
#include "rig.h"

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
  o->overrun_limit = 10;
  o->cpu = -1;
  ht_actuators_safe_default(&o->safe);
}

static double ts_s(const struct timespec* t) { return (double)t->tv_sec + 1e-9 * (double)t->tv_nsec; }


static void ts_add(struct timespec* t, double s) {
  long long ns = (long long)t->tv_nsec + llround(s * 1e9);
  long long sec = ns / 1000000000LL;
  ns %= 1000000000LL;
  if (ns < 0) { /* a step back (spin_s) borrows a second */
    ns += 1000000000LL;
    --sec;
  }
  t->tv_sec += (time_t)sec;
  t->tv_nsec = (long)ns;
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
  char cpu[24] = "";
  if (r->cpu >= 0) snprintf(cpu, sizeof cpu, ", CPU %d", r->cpu);
  fprintf(f,
          "bench: %ld periods, jitter p50 %.1f us, p99 %.1f us, max %.1f us, %ld overruns%s%s%s\n",
          r->periods, 1e6 * r->jitter_p50_s, 1e6 * r->jitter_p99_s, 1e6 * r->jitter_max_s,
          r->overruns, r->rt_granted ? ", SCHED_FIFO" : "", r->mlock_granted ? ", memory locked" : "", cpu);
  fflush(f);
}

/* The log: every period's lines are flushed; a write that fails (a full
 * disk, a file size limit) cuts the file back to its last complete line,
 * stops the log and is reported (the run goes on: the bench is served). */
typedef struct blog {
  FILE* f;    /* NULL: no log, or it stopped */
  off_t good; /* the file ends here after the last complete flush */
  long rows;  /* period rows in the file */
  int err;    /* errno of the write that failed (0: none) */
} blog;

static void blog_sync(blog* b, int row) {
  if (!b->f) return;
  errno = 0;
  if (fflush(b->f) != 0 || ferror(b->f)) {
    b->err = errno ? errno : EIO;
    __fpurge(b->f); /* what did not reach the file never will */
    if (ftruncate(fileno(b->f), b->good) != 0) b->err = errno;
    fseeko(b->f, b->good, SEEK_SET);
    clearerr(b->f);
    b->f = NULL;
    return;
  }
  const off_t at = ftello(b->f);
  if (at >= 0) b->good = at;
  if (row) ++b->rows;
}

static void log_fault(const ht_bench_options* o, blog* lg, double t, const char* why, const ht_actuators* s) {
  if (lg->f) {
    fprintf(lg->f, "# fault at t_s=%.6f: %s; writing the safe state: u_fan_V=%g u_pump_V=%g Q_in_W=%g\n", t,
            why, s->u_fan_V, s->u_pump_V, s->Q_heater_W);
    blog_sync(lg, 0);
  }
  if (o->msg) {
    fprintf(o->msg, "hydrotherm: bench: t = %.3f s: fault: %s: writing the safe state (fan %g V, pump %g V, heaters %g W)\n",
            t, why, s->u_fan_V, s->u_pump_V, s->Q_heater_W);
    fflush(o->msg);
  }
}

/* What a confirmation established, in the words of the log and the CLI. */
static const char* safe_words(int c) {
  return c == HT_WRITE_READ_BACK ? "written and confirmed (read back)"
         : c == HT_WRITE_ACKED   ? "written (this backend cannot read it back)"
                                 : "NOT confirmed";
}

static void log_safe(const ht_bench_options* o, blog* lg, double t, int c, const char* why) {
  if (lg->f) {
    if (c == HT_WRITE_NOT_CONFIRMED)
      fprintf(lg->f, "# safe state NOT confirmed at t_s=%.6f: %s\n", t, why);
    else
      fprintf(lg->f, "# safe state %s at t_s=%.6f\n", safe_words(c), t);
    blog_sync(lg, 0);
  }
  if (o->msg && c == HT_WRITE_NOT_CONFIRMED) {
    fprintf(o->msg, "hydrotherm: bench: t = %.3f s: safe state NOT confirmed: %s\n", t, why);
    fflush(o->msg);
  }
}

/* The log's columns: controller time, the sensors of HT_SENSOR_LIST (their
 * own time stamp last, as bench_t_s), the reference, the commands written,
 * the fault latch and the wake-up lateness. */
static void log_header(FILE* L) {
  fputs("t_s", L);
#define HT_COL(f, id, unit, doc) if (strcmp(#f, "t_s")) fputs(","#f, L);
  HT_SENSOR_LIST(HT_COL)
#undef HT_COL
  fputs(",bench_t_s,T_ref_K,u_fan_V,u_pump_V,Q_in_W,duty_fan,duty_pump,coil_fan_1,coil_fan_2,coil_pump_1,"
        "coil_pump_2,safe_state,late_us\n", L);
}

static void log_row(FILE* L, double t, double T_ref, const ht_sensors* s, const ht_actuators* a, int faulted,
                    double late_s) {
  fprintf(L, "%.6f", t);
#define HT_COL(f, id, unit, doc) if (strcmp(#f, "t_s")) fprintf(L, ",%.6g", s->f);
  HT_SENSOR_LIST(HT_COL)
#undef HT_COL
  fprintf(L, ",%.6f,%.6g", s->t_s, T_ref);
  fprintf(L, ",%.6g,%.6g,%.6g,%.6g,%.6g,%d,%d,%d,%d,%d,%.1f\n", a->u_fan_V, a->u_pump_V, a->Q_heater_W,
          a->duty_fan, a->duty_pump, a->poppet[0], a->poppet[1], a->poppet[2], a->poppet[3], faulted,
          1e6 * late_s);
}

/* Sleeps until `start` + t_s on the monotonic clock (or the stop flag). */
static void sleep_until(const ht_bench_options* o, const struct timespec* start, double t_s) {
  struct timespec at = *start;
  ts_add(&at, t_s);
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &at, NULL) == EINTR)
    if (o->stop && *o->stop) break;
}

/* Waits for the period's deadline: a sleep to it, or with spin_s a sleep to
 * spin_s before it and then a poll of the clock (the vDSO's: no system call)
 * up to it.  Returns early on the stop flag. */
static void wait_deadline(const ht_bench_options* o, const struct timespec* deadline) {
  sleep_until(o, deadline, o->spin_s > 0 ? -o->spin_s : 0.0);
  if (o->spin_s <= 0) return;
  const double end = ts_s(deadline);
  struct timespec now;
  do {
    if (o->stop && *o->stop) return;
    clock_gettime(CLOCK_MONOTONIC, &now);
  } while (ts_s(&now) < end);
}

typedef struct loop {
  const ht_controller* law;
  double* x;              /* the law's state                                   */
  ht_actuators act;       /* commands held                                     */
  double u_full_V;
  int ny, nu;             /* a law on the vectors (o->model): their sizes (0: none) */
  double *y, *u;          /* its sensor vector and its commands held           */
  ht_channel_info* uch;   /* the actuators' channels (their ranges)            */
} loop;

/* A law on the vectors of o->model: set up (the vectors, the channels'
 * ranges, the commands held before the first sample: the model's at t = 0,
 * what a world hands its law then) before the loop, each sample run
 * in place of ht_controller_sample and written with write_vector.  HT_OK,
 * or HT_EINVAL with err. */
static int vector_setup(loop* L, const ht_io* io, const ht_world* model, char* err, size_t n) {
  if (!model || !L->law->ops->step_vector) return HT_OK;
  if (!io->ops->sensor_vector || !io->ops->write_vector) {
    snprintf(err, n, "bench: the law '%s' runs on the model's vectors: the backend carries none (a Modbus bench "
                     "with a map bound to the model)", L->law->ops->name ? L->law->ops->name : "?");
    return HT_EINVAL;
  }
  L->ny = ht_world_sensor_count(model);
  L->nu = ht_world_actuator_count(model);
  L->y = calloc((size_t)L->ny + 1, sizeof *L->y);
  L->u = calloc((size_t)L->nu + 1, sizeof *L->u);
  L->uch = calloc((size_t)L->nu + 1, sizeof *L->uch);
  if (!L->y || !L->u || !L->uch) return HT_ENOMEM;
  for (int i = 0; i < L->nu; ++i) ht_world_actuator_info(model, i, &L->uch[i]);
  return ht_world_initial_actuators(model, L->u, L->nu);
}

/* One sample of the law on the vectors: y from the last read, the law, each
 * command held in its channel's range (a coil 0 or 1), written. */
static int vector_sample(loop* L, ht_io* io, double t) {
  if (io->ops->sensor_vector(io->content, L->y, L->ny) < 0) return HT_EINVAL;
  const int rc = L->law->ops->step_vector(L->law->content, L->x, t, L->y, L->ny, L->u, L->nu);
  for (int i = 0; i < L->nu; ++i) {
    const ht_channel_info* c = &L->uch[i];
    double v = L->u[i];
    if (c->kind == HT_ACTUATOR_COIL1 || c->kind == HT_ACTUATOR_COIL2) v = v >= 0.5 ? 1.0 : 0.0;
    L->u[i] = !(v >= c->lo) ? c->lo : v > c->hi ? c->hi : v;
  }
  return rc;
}

typedef struct edge_ctx {
  ht_io* io;
  const ht_bench_options* o;
  const struct timespec* start;
} edge_ctx;

static void edge_sleep(void* ctx, double te) {
  const edge_ctx* e = ctx;
  sleep_until(e->o, e->start, te);
}

static int edge_write(void* ctx, double te, const ht_actuators* a) {
  const edge_ctx* e = ctx;
  if (!ht_io_link_down(e->io)) e->io->ops->write_actuators(e->io->content, te, a);
  return e->o->stop && *e->o->stop;
}

static int edge_stop(void* ctx, double te, const ht_actuators* a) {
  (void)te;
  (void)a;
  const edge_ctx* e = ctx;
  return e->o->stop && *e->o->stop;
}

/* The law's output changes due before t_until (exclusive), each applied at its
 * time; with write, each written then (wall mode sleeps to it first). */
static int law_events(loop* L, double t_until, ht_io* io, const ht_bench_options* o,
                      const struct timespec* start, int write) {
  edge_ctx e = {io, o, start};
  const int wall = write && !o->lockstep;
  const ht_controller_edge_hooks hooks = {wall ? edge_sleep : NULL, wall ? edge_write : edge_stop, &e};
  return ht_controller_due_events(L->law, L->x, t_until, L->u_full_V, &L->act, &hooks);
}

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
  r->cpu = -1;
  ht_controller_params p;
  ht_bench_controller_params(c, &p);
  ht_controller own = {0};
  const ht_controller* law = opt->controller;
  if (!law) {
    if (p.mode == HT_CONTROL_EXTERNAL) {
      snprintf(err, n, "bench: the scenario's control is 'external': there is no controller to run");
      return HT_EINVAL;
    }
    if (ht_bench_controller_create(c, &own)) {
      snprintf(err, n, "bench: the scenario's controller parameters make no control law");
      return HT_EINVAL;
    }
    law = &own;
  }
  if (!law->ops || !(law->ops->step || (opt->model && law->ops->step_vector)) || !law->ops->state_size) {
    snprintf(err, n, "bench: the controller needs state_size and step (or step_vector and the model it was set up on)");
    return HT_EINVAL;
  }
  /* the law's own period, or the scenario's */
  const double h = ht_controller_period(law) > 0 ? ht_controller_period(law) : p.period_s;
  const double duration = opt->duration_s > 0 ? opt->duration_s : c->v[K_DURATION];
  const long N = (long)floor(duration / h + 1e-9);
  const double give_up = opt->give_up_s > 0 ? opt->give_up_s : 5.0;
  const int nx = law->ops->state_size(law->content);
  loop L = {.law = law, .x = calloc((size_t)(nx > 0 ? nx : 1), sizeof(double)), .u_full_V = p.u_full_V};
  jitter j = {calloc(HIST_N, sizeof(unsigned)), 0, 0.0};
  const int vrc = j.hist && L.x ? vector_setup(&L, io, opt->model, err, n) : HT_ENOMEM;
  if (vrc) {
    free(j.hist);
    free(L.x);
    free(L.y);
    free(L.u);
    free(L.uch);
    ht_controller_free(&own);
    return vrc;
  }
  if (law->ops->reset) law->ops->reset(law->content, L.x);

  /* after every allocation the loop makes; the view's threads (started
   * before) keep their normal priority */
  ht_realtime_request("bench", opt->rt_priority, opt->lock_memory, opt->cpu, !opt->lockstep, opt->msg,
                      &r->rt_granted, &r->mlock_granted, &r->cpu);
  blog lg = {.f = opt->log};
  if (lg.f) {
    const off_t at = ftello(lg.f);
    lg.good = at > 0 ? at : 0;
  }
  FILE* Lg = lg.f;
  if (Lg) {
    /* names from the command line and the files reach the header as one
     * printable line each */
    char scn[512], par[512], uri[512];
    ht_printable(scn, sizeof scn, opt->scenario ? opt->scenario : "built-in");
    ht_printable(par, sizeof par, opt->params ? opt->params : "thesis bench (defaults)");
    ht_printable(uri, sizeof uri, opt->io_uri ? opt->io_uri : "?");
    /* the one header of a run's outputs (hydrotherm_files.h), then the
     * bench's own lines */
    ht_run_meta m;
    if (opt->meta)
      m = *opt->meta;
    else
      (void)ht_run_meta_inputs(&m, NULL, NULL, NULL, NULL, 0, NULL, 0); /* no files */
    snprintf(m.kind, sizeof m.kind, "bench log");
    ht_printable(m.scenario, sizeof m.scenario, ht_config_name(c));
    ht_printable(m.controller, sizeof m.controller, law->ops->name ? law->ops->name : "?");
    m.period_s = h;
    m.duration_s = duration;
    ht_run_meta_write(Lg, &m);
    fprintf(Lg, "# scenario file: %s\n", scn);
    fprintf(Lg, "# parameter set: %s\n", par);
    fprintf(Lg, "# io: %s, %s, period_s %g, duration_s %g, controller %s\n", uri,
            opt->lockstep ? "lock-step" : "real time", h, duration, law->ops->name ? law->ops->name : "?");
    log_header(Lg);
    blog_sync(&lg, 0);
  }

  int faulted = 0;
  int safe_held = 0;        /* the safe state has been confirmed since the fault */
  int unconfirmed = 0;      /* the run ends: the safe state could not be confirmed */
  /* a confirmation: two attempts of a connect, a write and a read-back, each
   * within the response timeout (0: the backend's own) */
  const double T_io = ht_io_timeout_s(io);
  const double confirm_budget = T_io > 0 ? 6.0 * T_io : 0.0;
  char cwhy[384];
  long confirmed_k = -1;    /* the period of the last confirmation */
  r->safe_confirmed = HT_WRITE_NOT_CONFIRMED;
  /* give-up clocks run on the monotonic wall clock: a period whose reads time
   * out lasts longer than h, so controller time would understate the outage */
  double down_since = -1;
  double silent_since = -1; /* reads failing (timing out) since then, link up or not */
  long step0 = -1;
  long overran = 0;         /* periods in a row that overran their deadline */
  int trip_seen = 0;        /* the operator's safe-state request has been logged */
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
    const double t = (double)k * h;
    /* output changes of the law due before this sample that no one has
     * applied yet (lock-step, or after a fault): at their own times */
    r->events += law_events(&L, t - 1e-9 * h, io, opt, &start, 0);
    double late = 0;
    if (!opt->lockstep) {
      wait_deadline(opt, &deadline);
      clock_gettime(CLOCK_MONOTONIC, &now);
      late = ts_s(&now) - ts_s(&deadline);
      if (late < 0) late = 0;
      const long bin = (long)(late * 1e6);
      j.hist[bin < HIST_N ? bin : HIST_N - 1]++;
      j.n++;
      if (late > j.max_s) j.max_s = late;
    }
    ht_sensors s;
    memset(&s, 0, sizeof s);
    const int rc = io->ops->read_sensors(io->content, t, &s);
    ht_io_status st;
    ht_io_get_status(io, &st);
    char why[256];
    why[0] = '\0';
    if (rc < 0) {
      snprintf(why, sizeof why, "%s", *st.errmsg ? st.errmsg : "sensor read failed");
      /* nothing was read: log not-a-number, not zeros */
#define HT_NAN(f, id, unit, doc) s.f = NAN;
      HT_SENSOR_LIST(HT_NAN)
#undef HT_NAN
      if (silent_since < 0) silent_since = ht_monotonic_s();
    } else {
      silent_since = -1;
      if (st.range_fault) {
        snprintf(why, sizeof why, "sensor %s out of range (open thermocouple or broken wire?)", st.range_fault);
      } else if (!isfinite(s.T_engine_K)) {
        snprintf(why, sizeof why, "sensor T_engine_K is not a number");
      } else if (opt->lockstep && st.bench_step >= 0) {
        if (step0 < 0) step0 = st.bench_step;
        if (st.bench_step != step0 + k)
          snprintf(why, sizeof why, "the bench is out of step (step %ld, expected %ld)", st.bench_step,
                   step0 + k);
      }
    }
    /* a bench (or link) too slow for the period: the loop falls behind its
     * wall-clock schedule; give_up_s behind ends the run (a fault first) */
    int too_slow = 0;
    if (!opt->lockstep) {
      clock_gettime(CLOCK_MONOTONIC, &now);
      const double behind = ts_s(&now) - ts_s(&start) - t;
      if (behind > give_up) {
        too_slow = 1;
        if (!why[0])
          snprintf(why, sizeof why, "the loop is %.3f s behind its schedule at period %ld (the bench or the link is too slow for period_s %g)",
                   behind, k, h);
      }
    }
    if (!why[0] && opt->overrun_limit > 0 && overran >= opt->overrun_limit)
      snprintf(why, sizeof why, "%ld periods in a row overran their deadline (the bench or the link is too slow for period_s %g)",
               overran, h);
    if (st.link_down) {
      if (down_since < 0) down_since = ht_monotonic_s();
    } else
      down_since = -1;
    if (why[0] && !faulted) {
      faulted = 1;
      r->t_fault_s = t;
      snprintf(r->fault, sizeof r->fault, "%s", why);
      log_fault(opt, &lg, t, why, &opt->safe);
    }
    /* the operator's safe state (a view's button): logged when seen, then a
     * fault like any other (unless the safe state is already held) */
    if (opt->trip && *opt->trip && !trip_seen) {
      trip_seen = 1;
      if (lg.f) {
        fprintf(lg.f, "# operator at t_s=%.6f: safe state requested (view console)%s\n", t,
                faulted ? ": already held" : "");
        blog_sync(&lg, 0);
      }
      if (!faulted && !why[0]) snprintf(why, sizeof why, "the operator asked for the safe state (view console)");
    }
    if (why[0] && !faulted) {
      faulted = 1;
      r->t_fault_s = t;
      snprintf(r->fault, sizeof r->fault, "%s", why);
      log_fault(opt, &lg, t, why, &opt->safe);
    }
    if (opt->watchdog_reset && *opt->watchdog_reset) {
      *opt->watchdog_reset = 0;
      const int wr = ht_io_reset_watchdog(io);
      if (lg.f) {
        fprintf(lg.f, "# operator at t_s=%.6f: watchdog reset requested (view console): %s\n", t,
                wr == HT_OK ? "written" : wr == HT_EINVAL ? "this backend has no watchdog" : "the write failed");
        blog_sync(&lg, 0);
      }
    }
    const double T_ref = ht_controller_reference(law, L.x, t); /* NaN: the law has none */
    int law_rc = 0;
    if (!faulted && L.ny) {
      law_rc = vector_sample(&L, io, t);
    } else if (!faulted) {
      law_rc = ht_controller_sample(law, L.x, t, &s, L.u_full_V, &L.act);
      r->events += law_events(&L, t + 1e-12 * (t > 1 ? t : 1), io, opt, &start, 0);
    }
    if (law_rc < 0 && !faulted) {
      faulted = 1;
      r->t_fault_s = t;
      snprintf(r->fault, sizeof r->fault, "the controller '%s' failed (code %d)", law->ops->name ? law->ops->name : "?", law_rc);
      log_fault(opt, &lg, t, r->fault, &opt->safe);
    }
    ht_actuators out = L.act;
    if (opt->lockstep && io->ops->request_step) io->ops->request_step(io->content);
    if (!faulted && (st.link_down || (L.ny ? io->ops->write_vector(io->content, t, L.u, L.nu, &L.act)
                                            : io->ops->write_actuators(io->content, t, &out)) < 0)) {
      faulted = 1;
      r->t_fault_s = t;
      ht_io_get_status(io, &st);
      snprintf(r->fault, sizeof r->fault, "%s", *st.errmsg ? st.errmsg : "command write failed");
      log_fault(opt, &lg, t, r->fault, &opt->safe);
    }
    if (L.ny) out = L.act; /* the named commands the vector's write carried */
    if (faulted) {
      out = opt->safe;
      ht_actuators_clamp(&out, L.u_full_V);
      /* the safe state is confirmed once (written, read back); held by a
       * write every period; a hold write that fails is confirmed again (on a
       * new connection) */
      int confirm = !safe_held;
      if (safe_held && (ht_io_link_down(io) || io->ops->write_actuators(io->content, t, &out) < 0)) confirm = 1;
      if (confirm) {
        const int cres = ht_io_write_confirmed(io, t, &out, confirm_budget, cwhy, sizeof cwhy);
        if (!safe_held || cres == HT_WRITE_NOT_CONFIRMED) log_safe(opt, &lg, t, cres, cwhy);
        r->safe_confirmed = cres;
        confirmed_k = k;
        if (cres == HT_WRITE_NOT_CONFIRMED) {
          snprintf(r->safe_note, sizeof r->safe_note, "%s", cwhy);
          unconfirmed = 1;
        } else {
          safe_held = 1;
        }
      }
    }
    if (lg.f) {
      log_row(lg.f, t, T_ref, &s, &out, faulted, late);
      blog_sync(&lg, 1);
    }
    if (opt->on_period) {
      const ht_bench_period bp = {.t_s = t, .T_ref_K = T_ref, .s = &s, .a = &out, .faulted = faulted,
                                  .link_down = st.link_down, .range_fault = st.range_fault != NULL,
                                  .bench_status = st.bench_status, .late_s = late, .overruns = r->overruns};
      opt->on_period(&bp, opt->period_user);
    }
    if (unconfirmed) { /* nothing more this run can do for the bench */
      r->end = HT_BENCH_END_LOST;
      ++k;
      break;
    }
    if (too_slow) {
      r->end = HT_BENCH_END_LOST;
      ++k;
      break;
    }
    if (ht_io_link_down(io)) {
      if (down_since < 0) down_since = ht_monotonic_s();
      if (opt->lockstep || ht_monotonic_s() - down_since >= give_up) {
        r->end = HT_BENCH_END_LOST;
        ++k;
        break;
      }
    }
    /* a bench that stays connected but silent is lost too */
    if (silent_since >= 0 && (opt->lockstep || ht_monotonic_s() - silent_since >= give_up)) {
      r->end = HT_BENCH_END_LOST;
      ++k;
      break;
    }
    if (!opt->lockstep) {
      /* the law's output changes before the next sample, at their times */
      if (!faulted) r->events += law_events(&L, t + h - 1e-9 * h, io, opt, &start, 1);
      ts_add(&deadline, h);
      clock_gettime(CLOCK_MONOTONIC, &now);
      if (ts_s(&now) > ts_s(&deadline)) {
        r->overruns++;
        overran++;
        /* more than a period behind: skip the missed deadlines rather than run
         * a burst of late samples */
        while (ts_s(&now) > ts_s(&deadline) + h) ts_add(&deadline, h);
      } else {
        overran = 0;
      }
    }
  }
  r->periods = k;
  if (r->end == HT_BENCH_END_DONE && faulted) r->end = HT_BENCH_END_FAULT;
  /* leave the bench in its safe state, whatever the end (unless that is
   * what just failed): written and confirmed */
  if (!unconfirmed && !(confirmed_k == k - 1 && r->safe_confirmed != HT_WRITE_NOT_CONFIRMED)) {
    /* (a confirmation in the last period stands: the end is not delayed by
     * a second one) */
    ht_actuators a = opt->safe;
    ht_actuators_clamp(&a, L.u_full_V);
    r->safe_confirmed = ht_io_write_confirmed(io, (double)k * h, &a, confirm_budget, cwhy, sizeof cwhy);
    snprintf(r->safe_note, sizeof r->safe_note, "%s", r->safe_confirmed == HT_WRITE_NOT_CONFIRMED ? cwhy : "");
  }
  if (lg.f) {
    const char* how[] = {"done", "stopped", "fault", "lost the bench"};
    fprintf(lg.f, "# end: %s after %ld periods; safe state %s%s%s\n", how[r->end], k, safe_words(r->safe_confirmed),
            r->safe_confirmed == HT_WRITE_NOT_CONFIRMED ? ": " : "", r->safe_confirmed == HT_WRITE_NOT_CONFIRMED ? r->safe_note : "");
    blog_sync(&lg, 0);
  }
  r->log_rows = lg.rows;
  r->log_errno = lg.err;
  fill_stats(&j, r);
  free(j.hist);
  free(L.x);
  free(L.y);
  free(L.u);
  free(L.uch);
  ht_controller_free(&own);
  return HT_OK;
}
