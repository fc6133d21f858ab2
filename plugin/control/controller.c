/* controller.c -- the built-in control laws as ht_controller objects.
 *
 * One law, wherever it runs: the Simbody event handler of a simulation and the
 * bench loop call these same functions; they differ only in their clock and
 * in where the sensors come from and the commands go.
 *
 * The state x (ht_controller_ops.state_size doubles) of the built-in law:
 *   x[X_INTEG]   PID integrator I (before the intensity factor)
 *   x[X_FILT]    low-passed error of the derivative filter
 *   x[X_STARTED] 0 until the first sample has set the filter
 *   x[X_PWM_N]   index of the current PWM period (-1 before the first)
 *   x[X_PWM_ON]  1 while the fan's pulse is on
 *   x[X_DUTY]    the fan duty held since the last sample (the PWM drive's input)
 *   x[X_PWM_PON] 1 while the pump's pulse is on (pwm_pump)
 *   x[X_DUTY_P]  the pump duty held since the last sample (pwm_pump)
 *
 * The PWM poppet drive (poppet valves, Figure D.12): one pulse per period
 * 1/pwm_freq_Hz that starts at the period's start and lasts duty/f, but never
 * less than the shortest pulse the valves detect (pwm_min_pulse_s); a duty
 * whose pulse would be shorter gives none, or with pwm_min_floor that shortest
 * pulse.  The duty is first rounded to the drive's resolution (pwm_duty_step,
 * 0: continuous).  A duty lowered during a pulse that has already lasted
 * longer ends it at that sample (latched PWM).  The fan's second valve stays
 * off; the pump's valves are open while its duty is > 0, or with pwm_pump
 * (lq_poppet_pump) pulsed at its duty the same way, in the same periods.
 */
#define _DEFAULT_SOURCE /* M_PI */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "drive.h"
#include "schedule.h"
#include "hydrotherm/hydrotherm_controller.h"
#include "pid.h"

enum { X_INTEG, X_FILT, X_STARTED, X_PWM_N, X_PWM_ON, X_DUTY, X_PWM_PON, X_DUTY_P, X_N };

typedef struct builtin {
  ht_controller_params p;
  double u_full_V;              /* the valves' full command                    */
  int pwm;                      /* the PWM poppet drive is on                  */
  ht_schedule q_in, u_fan, u_pump;
  double Q_in0_W;
} builtin;

static double clampd(double x, double lo, double hi) {
  if (!(x >= lo)) return lo; /* NaN -> lo */
  return x > hi ? hi : x;
}

void ht_actuators_clamp(ht_actuators* a, double u_full_V) {
  const double u = u_full_V > 0 ? u_full_V : 10.0;
  a->u_fan_V = clampd(a->u_fan_V, 0.0, u);
  a->u_pump_V = clampd(a->u_pump_V, 0.0, u);
  a->duty_fan = clampd(a->duty_fan, 0.0, 1.0);
  a->duty_pump = clampd(a->duty_pump, 0.0, 1.0);
  a->Q_heater_W = clampd(a->Q_heater_W, 0.0, INFINITY);
  for (int i = 0; i < 4; ++i) a->poppet[i] = a->poppet[i] != 0;
}

/* ---- running a law --------------------------------------------------------- */

double ht_controller_reference(const ht_controller* c, const double* x, double t) {
  return c && c->ops && c->ops->reference ? c->ops->reference(c->content, x, t) : NAN;
}

double ht_controller_period(const ht_controller* c) {
  return c && c->ops && c->ops->period_s ? c->ops->period_s(c->content) : 0.0;
}

int ht_controller_sample(const ht_controller* c, double* x, double t, const ht_sensors* s,
                         double u_full_V, ht_actuators* a) {
  const int rc = c->ops->step(c->content, x, t, s, a);
  ht_actuators_clamp(a, u_full_V);
  return rc;
}

int ht_controller_due_events(const ht_controller* c, double* x, double t_until, double u_full_V,
                             ht_actuators* a, const ht_controller_edge_hooks* hooks) {
  if (!c->ops->next_event || !c->ops->event) return 0;
  int n = 0;
  for (;;) {
    const double te = c->ops->next_event(c->content, x, t_until);
    if (!(te < t_until)) break;
    if (hooks && hooks->before) hooks->before(hooks->ctx, te);
    c->ops->event(c->content, x, te, a);
    ht_actuators_clamp(a, u_full_V);
    ++n;
    if (hooks && hooks->after && hooks->after(hooks->ctx, te, a)) break;
  }
  return n;
}

/* ---- the PWM drive ------------------------------------------------------- */

/* The duty the drive makes: rounded to its resolution, if it has one. */
static double pwm_duty(const ht_controller_params* p, double duty) {
  if (!(p->pwm_duty_step > 0.0) || duty >= 1.0) return duty;
  return fmin(1.0, p->pwm_duty_step * floor(duty / p->pwm_duty_step + 0.5));
}

/* Length of the fan's pulse for a duty: duty T, never shorter than the
 * shortest pulse the valves detect (a pulse that starts lasts at least that). */
static double pulse_length(const ht_controller_params* p, double duty) {
  const double L = duty / p->pwm_freq_Hz;
  return L > p->pwm_min_pulse_s ? L : p->pwm_min_pulse_s;
}

/* The end of the pulse on (state index of its on flag, of its duty) in the
 * current period, or INFINITY when it is off or lasts the period. */
static double pwm_pulse_end(const ht_controller_params* p, const double* x, int on, int duty) {
  if (x[on] == 0.0 || !(x[duty] < 1.0)) return INFINITY;
  const double T = 1.0 / p->pwm_freq_Hz;
  return x[X_PWM_N] * T + pulse_length(p, x[duty]);
}

static double pwm_next_edge(const ht_controller_params* p, const double* x) {
  const double T = 1.0 / p->pwm_freq_Hz;
  const double t_next_start = (x[X_PWM_N] + 1.0) * T;
  double t_off = pwm_pulse_end(p, x, X_PWM_ON, X_DUTY);
  if (p->pwm_pump) t_off = fmin(t_off, pwm_pulse_end(p, x, X_PWM_PON, X_DUTY_P));
  return t_off < t_next_start ? t_off : t_next_start;
}

static void pwm_outputs(const ht_controller_params* p, const double* x, ht_actuators* a) {
  a->poppet[0] = x[X_PWM_ON] != 0.0;
  a->poppet[1] = 0; /* Figure D.12: the second valve of each motor stays off */
  a->poppet[2] = p->pwm_pump ? x[X_PWM_PON] != 0.0 : a->duty_pump > 0.0;
  a->poppet[3] = 0;
}

/* A new duty for the pulse (on, duty): a shorter duty ends a pulse that has
 * already lasted longer. */
static void pwm_set_duty(const ht_controller_params* p, double* x, double t, int on, int duty, double d) {
  const double T = 1.0 / p->pwm_freq_Hz;
  x[duty] = pwm_duty(p, d);
  if (x[on] != 0.0 && x[duty] < 1.0 && t >= x[X_PWM_N] * T + pulse_length(p, x[duty]) - 1e-12)
    x[on] = 0.0;
}

/* A sample changes the duties. */
static void pwm_sample(const ht_controller_params* p, double* x, double t, ht_actuators* a) {
  pwm_set_duty(p, x, t, X_PWM_ON, X_DUTY, a->duty_fan);
  if (p->pwm_pump) pwm_set_duty(p, x, t, X_PWM_PON, X_DUTY_P, a->duty_pump);
  pwm_outputs(p, x, a);
}

/* Whether a period's pulse at duty d starts (a duty too short to be detected
 * gives none). */
static int pwm_starts(const ht_controller_params* p, double d) {
  return d > 0.0 && (p->pwm_min_floor || d / p->pwm_freq_Hz >= p->pwm_min_pulse_s);
}

/* The edge due at t: a period starts (each pulse starts unless its duty is too
 * short to be detected), or a pulse ends. */
static void pwm_edge(const ht_controller_params* p, double* x, double t, ht_actuators* a) {
  const double T = 1.0 / p->pwm_freq_Hz;
  if (t >= (x[X_PWM_N] + 1.0) * T - 1e-9 * T) {
    x[X_PWM_N] += 1.0;
    x[X_PWM_ON] = pwm_starts(p, x[X_DUTY]);
    if (p->pwm_pump) x[X_PWM_PON] = pwm_starts(p, x[X_DUTY_P]);
  } else { /* the pulses that end by now (the edge is pwm_next_edge's time) */
    if (t >= pwm_pulse_end(p, x, X_PWM_ON, X_DUTY) - 1e-9 * T) x[X_PWM_ON] = 0.0;
    if (p->pwm_pump && t >= pwm_pulse_end(p, x, X_PWM_PON, X_DUTY_P) - 1e-9 * T) x[X_PWM_PON] = 0.0;
  }
  pwm_outputs(p, x, a);
}

/* ---- the built-in law -------------------------------------------------------- */

static int builtin_state_size(const void* content) {
  (void)content;
  return X_N;
}

static void builtin_reset(const void* content, double* x) {
  (void)content;
  memset(x, 0, X_N * sizeof *x);
  x[X_PWM_N] = -1.0;
}

static int builtin_step(const void* content, double* x, double t, const ht_sensors* s,
                        ht_actuators* a) {
  const builtin* b = content;
  const ht_controller_params* p = &b->p;
  if (p->mode == HT_CONTROL_EXTERNAL) return 0; /* holds what was written */
  ht_actuators act = *a;
  act.Q_heater_W = ht_schedule_value(&b->q_in, t, b->Q_in0_W);
  if (p->mode == HT_CONTROL_PID) {
    ht_pid_state st = {x[X_INTEG], x[X_FILT], x[X_STARTED] != 0.0};
    ht_pid_out out;
    ht_pid_step(p, &st, s->T_engine_K, ht_pid_reference(p, t), &out);
    x[X_INTEG] = st.integ;
    x[X_FILT] = st.filt;
    x[X_STARTED] = st.started;
    if (p->valve == HT_VALVE_POPPET) { /* footnote 2: the PID's output is the fan's duty */
      act.duty_fan = out.u_fan_V;
      act.duty_pump = p->duty_pump;
      act.u_fan_V = act.u_pump_V = 0.0;
    } else {
      act.u_fan_V = out.u_fan_V;
      act.u_pump_V = out.u_pump_V;
    }
  } else { /* open loop: the command schedule plus sines */
    const double sn = sin(2.0 * M_PI * p->u_sine_freq_Hz * t);
    act.u_fan_V = ht_schedule_value(&b->u_fan, t, 0.0) + p->u_fan_amp_V * sn;
    act.u_pump_V = ht_schedule_value(&b->u_pump, t, 0.0) + p->u_pump_amp_V * sn;
    if (p->valve == HT_VALVE_POPPET) {
      /* 0..u_full asks for 0..100 % duty */
      act.duty_fan = clampd(act.u_fan_V, 0.0, b->u_full_V) / b->u_full_V;
      act.duty_pump = p->duty_pump;
    }
  }
  ht_actuators_clamp(&act, b->u_full_V);
  if (b->pwm) pwm_sample(p, x, t, &act);
  *a = act;
  return 0;
}

static double builtin_next_event(const void* content, const double* x, double t) {
  const builtin* b = content;
  (void)t;
  return b->pwm ? pwm_next_edge(&b->p, x) : INFINITY;
}

static void builtin_event(const void* content, double* x, double t, ht_actuators* a) {
  const builtin* b = content;
  if (b->pwm) pwm_edge(&b->p, x, t, a);
}

static void builtin_free(void* content) { free(content); }

/* the scenario's T_ref(t), whatever the mode (the metrics of an open-loop run
 * measure against it too) */
static double builtin_reference(const void* content, const double* x, double t) {
  const builtin* b = content;
  (void)x;
  return ht_pid_reference(&b->p, t);
}

static const ht_controller_ops k_builtin_ops[] = {
    {.name = "pid", .state_size = builtin_state_size, .reset = builtin_reset, .step = builtin_step,
     .next_event = builtin_next_event, .event = builtin_event, .free = builtin_free,
     .reference = builtin_reference},
    {.name = "pid-pwm", .state_size = builtin_state_size, .reset = builtin_reset, .step = builtin_step,
     .next_event = builtin_next_event, .event = builtin_event, .free = builtin_free,
     .reference = builtin_reference},
    {.name = "open-loop", .state_size = builtin_state_size, .reset = builtin_reset, .step = builtin_step,
     .next_event = builtin_next_event, .event = builtin_event, .free = builtin_free,
     .reference = builtin_reference},
    {.name = "open-loop-pwm", .state_size = builtin_state_size, .reset = builtin_reset, .step = builtin_step,
     .next_event = builtin_next_event, .event = builtin_event, .free = builtin_free,
     .reference = builtin_reference},
    {.name = "external", .state_size = builtin_state_size, .reset = builtin_reset, .step = builtin_step,
     .next_event = builtin_next_event, .event = builtin_event, .free = builtin_free,
     .reference = builtin_reference},
};

int ht_controller_drive(const ht_controller* c, double* x, double t, ht_actuators* a) {
  if (!c || !c->ops || c->ops->step != builtin_step || !x || !a) return HT_EINVAL;
  const builtin* b = c->content;
  a->Q_heater_W = ht_schedule_value(&b->q_in, t, b->Q_in0_W);
  if (b->p.valve == HT_VALVE_POPPET) {
    if (!b->p.pwm_pump) a->duty_pump = b->p.duty_pump; /* else the law's */
    a->u_fan_V = a->u_pump_V = 0.0;
  }
  ht_actuators_clamp(a, b->u_full_V);
  if (b->pwm) pwm_sample(&b->p, x, t, a);
  return HT_OK;
}

static int copy_steps(ht_schedule* dst, const ht_step* src, int n) {
  memset(dst, 0, sizeof *dst);
  if (n < 0 || n > HT_MAX_STEPS || (n > 0 && !src)) return HT_EINVAL;
  for (int i = 0; i < n; ++i) dst->step[i] = src[i];
  dst->n = n;
  return HT_OK;
}

int ht_controller_create(const ht_controller_params* p, const ht_controller_schedules* sc,
                         ht_controller* out) {
  if (!p || !out) return HT_EINVAL;
  memset(out, 0, sizeof *out);
  if (!(p->period_s > 0) || !(p->T_ref_period_s > 0)) return HT_EINVAL;
  const int poppet = p->valve == HT_VALVE_POPPET;
  if (poppet && p->mode != HT_CONTROL_EXTERNAL && !(p->pwm_freq_Hz > 0)) return HT_EINVAL;
  builtin* b = calloc(1, sizeof *b);
  if (!b) return HT_ENOMEM;
  b->p = *p;
  b->u_full_V = p->u_full_V > 0 ? p->u_full_V : 10.0;
  b->pwm = poppet && p->mode != HT_CONTROL_EXTERNAL;
  if (sc && (copy_steps(&b->q_in, sc->Q_in, sc->n_Q_in) || copy_steps(&b->u_fan, sc->u_fan, sc->n_u_fan) ||
             copy_steps(&b->u_pump, sc->u_pump, sc->n_u_pump))) {
    free(b);
    return HT_EINVAL;
  }
  b->Q_in0_W = sc ? sc->Q_in0_W : 0.0;
  int kind = p->mode == HT_CONTROL_EXTERNAL ? 4 : (p->mode == HT_CONTROL_PID ? 0 : 2) + poppet;
  out->content = b;
  out->ops = &k_builtin_ops[kind];
  return HT_OK;
}

void ht_controller_free(ht_controller* c) {
  if (!c) return;
  if (c->ops && c->ops->free && c->content) c->ops->free(c->content);
  c->content = NULL;
  c->ops = NULL;
}
