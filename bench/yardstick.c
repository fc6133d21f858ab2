/* yardstick.c -- the reduced thesis plant in plain C (yardstick.h).
 *
 * Mirrors, line for line where it matters for the numbers:
 *   plugin/bench.c      parameters from the configuration, input schedules;
 *   plugin/plant.cpp    PlantGuts::rates (same operations in the same order),
 *                       controlSample (PID / open loop, environment steps);
 *   mechanics/ht_rotors RotorCoupling::calcForce (-B w - T_L + D_m p_L);
 *   plugin/world.cpp    ht_world_run / advance / inputsJumped, the tolerances.
 * Invariant: model is constant after yd_create; only the run data changes.
 */
#include "yardstick.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "ht_cvode.h"

#define V(id) (c->v[id])

struct yd_plant {
  yd_model m;              /* constant after yd_create                        */
  yd_inputs in;            /* held inputs                                     */
  ht_pid_state pid;        /* controller memory                               */
  double act_u_V[2];       /* last commands written (open-loop defaults)      */
  double y[YD_NY];         /* state at t                                      */
  double t;                /* current time                                    */
  long k;                  /* samples taken after t = 0                       */
  int started;             /* 0 until the t = 0 sample and CVODE creation     */
  long events, reinits;    /* controller samples, CVODE restarts              */
  long rhs_calls;          /* calls of yd_rhs                                 */
  ht_cv* cv;               /* the integrator                                  */
  char err[512];           /* message of the last failure                     */
};

static int sched_add(ht_schedule* s, double t_s, double value) {
  if (s->n >= HT_MAX_STEPS) return -1;
  s->step[s->n].t_s = t_s;
  s->step[s->n].value = value;
  s->n++;
  return 0;
}

/* As ht_bench_build: the scalar default at t = 0, then the scenario's steps,
 * a step at t = 0 replacing the default. */
static int build_schedules(const ht_config* c, yd_model* m) {
  const double def0[HT_NINPUTS] = {[HT_IN_Q_IN] = V(K_Q_IN),   [HT_IN_V_RAM] = V(K_V_RAM),
                                   [HT_IN_T_AMB] = V(K_T_AMB), [HT_IN_U_FAN] = V(K_U_FAN0),
                                   [HT_IN_U_PUMP] = V(K_U_PUMP0)};
  for (int i = 0; i < HT_NINPUTS; ++i) {
    ht_schedule* s = &m->sched[i];
    s->n = 0;
    if (sched_add(s, 0.0, def0[i])) return -1;
    const ht_schedule* src = &c->sched[i];
    for (int k = 0; k < src->n; ++k) {
      if (src->step[k].t_s == 0.0) {
        s->step[0].value = src->step[k].value;
        continue;
      }
      if (sched_add(s, src->step[k].t_s, src->step[k].value)) return -1;
    }
  }
  return 0;
}

static void valve_motor(const ht_config* c, double D, double V_t, hy_valve_params* v,
                        hy_motor_params* mo) {
  *v = (hy_valve_params){V(K_XMAX), 10.0, V(K_CD), V(K_W), V(K_RHO_OIL), V(K_OSCALE), V(K_DPLAM),
                         V(K_TAU_VALVE), V(K_DEADBAND)};
  *mo = (hy_motor_params){D, V(K_RI), V_t, V(K_BETA), V(K_PMIN), V(K_RCAV)};
}

yd_plant* yd_create(const ht_config* c, char* err, size_t errlen) {
  if (!c) {
    if (err) snprintf(err, errlen, "yardstick: no configuration");
    return NULL;
  }
  if (V(K_TAU_VALVE) > 0 || V(K_HUB_K) > 0 || V(K_CONTROL) > 1.5) {
    if (err)
      snprintf(err, errlen,
               "yardstick: only the rigid-hub, no-spool-lag plant under PID or open loop "
               "(tau_valve_s = %g, k_hub_Nm_rad = %g, control = %g)",
               V(K_TAU_VALVE), V(K_HUB_K), V(K_CONTROL));
    return NULL;
  }
  const int rad = (int)(V(K_RAD_METHOD) + 0.5);
  if (rad == 1 || rad == 2 || V(K_THERMO) > 0.5 || V(K_TAU_TC) > 0 || V(K_V_HOSE) > 0) {
    if (err)
      snprintf(err, errlen,
               "yardstick: only the constant-effectiveness radiator (radiator_method 0 or 3), no "
               "thermostat, no thermocouple lag and no return hose (radiator_method = %d, "
               "thermostat = %g, tau_thermocouple_s = %g, V_hose_m3 = %g)",
               rad, V(K_THERMO), V(K_TAU_TC), V(K_V_HOSE));
    return NULL;
  }
  yd_plant* p = calloc(1, sizeof *p);
  if (!p) {
    if (err) snprintf(err, errlen, "yardstick: out of memory");
    return NULL;
  }
  yd_model* m = &p->m;
  valve_motor(c, V(K_DM_FAN), V(K_VT_FAN), &m->valve[0], &m->motor[0]);
  valve_motor(c, V(K_DM_PUMP), V(K_VT_PUMP), &m->valve[1], &m->motor[1]);
  m->p_supply_Pa[0] = V(K_PS_FAN);
  m->p_supply_Pa[1] = V(K_PS_PUMP);
  m->J_kgm2[0] = V(K_FAN_ASSY) > 0.5 ? 0.5 * V(K_M_FAN) * V(K_R_FAN) * V(K_R_FAN) : V(K_J_FAN);
  m->J_kgm2[1] = V(K_J_PUMP);
  m->B_Nms_rad[0] = V(K_B_FAN);
  m->B_Nms_rad[1] = V(K_B_PUMP);
  m->T_load_Nm[0] = V(K_TL_FAN);
  m->T_load_Nm[1] = V(K_TL_PUMP);
  m->C_engine_JK = V(K_CE);
  m->C_radiator_JK = V(K_CR);
  m->c_coolant_JkgK = V(K_CC);
  m->coolant = (th_coolant_params){V(K_GPM_SLOPE), V(K_GPM_OFF), V(K_RHO_W)};
  m->air = (th_air_params){V(K_KV), V(K_RHO_AIR), V(K_AFRONT), 1.0 - V(K_KRAM)};
  m->eps = V(K_EPS);
  m->radiator_inlet = rad == 3;
  m->c_air_JkgK = V(K_CA);
  m->Q_out_W = V(K_QOUT);
  m->UA_out_WK = V(K_UA_OUT);
  m->Q_heater0_W = V(K_Q_IN);
  m->heater_eta = V(K_HEATER_EFF);
  ht_bench_controller_params(c, &m->ctl);
  if (build_schedules(c, m)) {
    if (err) snprintf(err, errlen, "yardstick: more than %d steps in a schedule", HT_MAX_STEPS);
    free(p);
    return NULL;
  }
  m->rtol = V(K_RTOL);
  m->reinit_du_V = V(K_REINIT_DU);
  ht_run_options o; /* the solver settings the world gets by default */
  ht_run_options_default(&o);
  m->jac_every_steps = o.jac_every_steps;
  /* world.cpp's absolute tolerances: speeds 1e-3, pressures 10, temperatures
   * 1e-5, energy integrals 1 (the angles it also carries are absent here) */
  const double atol[YD_NY] = {1e-3, 1e-3, 10.0, 10.0, 1e-5, 1e-5, 1.0};
  for (int i = 0; i < YD_NY; ++i) m->atol[i] = atol[i] * V(K_ATOL_SCALE);
  const double y0[YD_NY] = {0.0, 0.0, 0.0, 0.0, V(K_T_ENGINE0), V(K_T_RADIATOR0), 0.0};
  memcpy(m->y0, y0, sizeof y0);
  memcpy(p->y, y0, sizeof y0);
  /* inputs before the first sample, as PlantGuts::realizeSubsystemTopologyImpl */
  p->in.T_amb_K = m->sched[HT_IN_T_AMB].step[0].value;
  p->in.Q_in_W = m->Q_heater0_W;
  return p;
}

void yd_free(yd_plant** pp) {
  if (!pp || !*pp) return;
  ht_cv_free(&(*pp)->cv);
  free(*pp);
  *pp = NULL;
}

/* ---- the right-hand side --------------------------------------------------- */

int yd_rhs(double t, const double* y, double* ydot, void* user) {
  yd_plant* p = user;
  const yd_model* m = &p->m;
  const yd_inputs* in = &p->in;
  (void)t;
  double P_hyd = 0;
  for (int i = 0; i < 2; ++i) {
    const double w = y[YD_OMEGA_FAN + i], pL = y[YD_P_FAN + i];
    const double x = hy_valve_spool_target(&m->valve[i], in->u_V[i]);
    const double Q = hy_valve_flow(&m->valve[i], x, m->p_supply_Pa[i] - pL);
    ydot[YD_P_FAN + i] = hy_line_pressure_rate(&m->motor[i], Q, w, pL);
    P_hyd += hy_power(pL, Q);
    const double torque = -m->B_Nms_rad[i] * w - m->T_load_Nm[i] + hy_motor_torque(&m->motor[i], pL);
    ydot[YD_OMEGA_FAN + i] = torque / m->J_kgm2[i];
  }
  const double Te = y[YD_T_ENGINE], Tr = y[YD_T_RADIATOR];
  const double m_c = th_coolant_mass_flow(&m->coolant, y[YD_OMEGA_PUMP]);
  const double Q_c = th_coolant_heat(m_c, m->c_coolant_JkgK, Te, Tr);
  const double m_a = th_air_mass_flow(&m->air, y[YD_OMEGA_FAN], in->v_ram_ms);
  /* radiator_method 0 on the radiator node, 3 on the coolant inlet */
  const double Q_a = m->radiator_inlet
                         ? th_air_heat_inlet(m->eps, m_a, m->c_air_JkgK, m_c, m->c_coolant_JkgK, Te, in->T_amb_K)
                         : th_air_heat(m->eps, m_a, m->c_air_JkgK, Tr, in->T_amb_K);
  /* sums in PlantGuts::rates' order */
  ydot[YD_T_ENGINE] = (m->heater_eta * in->Q_in_W - Q_c) / m->C_engine_JK;
  const double Q_o = m->Q_out_W + m->UA_out_WK * (Tr - in->T_amb_K);
  ydot[YD_T_RADIATOR] = (-Q_o + Q_c - Q_a) / m->C_radiator_JK;
  ydot[YD_E_HYD] = P_hyd;
  ++p->rhs_calls;
  return 0;
}

long yd_rhs_calls(const yd_plant* p) { return p->rhs_calls; }

/* ---- the controller sample (controlSample of plant.cpp) --------------------- */

static double clampd(double x, double lo, double hi) {
  if (!(x >= lo)) return lo; /* NaN -> lo */
  return x > hi ? hi : x;
}

static void sample(yd_plant* p, double t) {
  const yd_model* m = &p->m;
  yd_inputs* in = &p->in;
  ++p->events;
  in->v_ram_ms = ht_schedule_value(&m->sched[HT_IN_V_RAM], t, in->v_ram_ms);
  in->T_amb_K = ht_schedule_value(&m->sched[HT_IN_T_AMB], t, in->T_amb_K);
  const double Q_heater = ht_schedule_value(&m->sched[HT_IN_Q_IN], t, m->Q_heater0_W);
  double u_fan, u_pump;
  if (m->ctl.mode == HT_CONTROL_PID) {
    ht_pid_out out;
    ht_pid_step(&m->ctl, &p->pid, p->y[YD_T_ENGINE], ht_pid_reference(&m->ctl, t), &out);
    u_fan = out.u_fan_V;
    u_pump = out.u_pump_V;
  } else {
    u_fan = ht_schedule_value(&m->sched[HT_IN_U_FAN], t, p->act_u_V[0]);
    u_pump = ht_schedule_value(&m->sched[HT_IN_U_PUMP], t, p->act_u_V[1]);
  }
  p->act_u_V[0] = in->u_V[0] = clampd(u_fan, 0.0, 10.0);
  p->act_u_V[1] = in->u_V[1] = clampd(u_pump, 0.0, 10.0);
  in->Q_in_W = Q_heater;
}

/* inputsJumped of world.cpp */
static int inputs_jumped(const yd_model* m, const yd_inputs* a, const yd_inputs* b) {
  for (int i = 0; i < 2; ++i)
    if (fabs(a->u_V[i] - b->u_V[i]) > m->reinit_du_V) return 1;
  if (a->Q_in_W != b->Q_in_W) return 1;
  return a->v_ram_ms != b->v_ram_ms || a->T_amb_K != b->T_amb_K;
}

/* ---- running (ht_world_init's t = 0 sample, ht_world_run, advance) ---------- */

static int start(yd_plant* p) {
  p->t = 0;
  p->k = 0;
  sample(p, 0.0);
  char err[512] = "";
  p->cv = ht_cv_create(YD_NY, 0.0, p->y, yd_rhs, p, p->m.rtol, p->m.atol, err, sizeof err);
  if (!p->cv) {
    snprintf(p->err, sizeof p->err, "yardstick: %.480s", err);
    return -1;
  }
  if (p->m.jac_every_steps > 0) ht_cv_set_jac_every(p->cv, p->m.jac_every_steps);
  p->started = 1;
  return 0;
}

int yd_run(yd_plant* p, double t_end_s, yd_sample_fn fn, void* user) {
  if (!p) return -1;
  if (!p->started) {
    if (start(p)) return -1;
    if (fn && fn(p, user)) return 0;
  }
  const double h = p->m.ctl.period_s;
  while (p->t < t_end_s - 1e-9 * h) {
    const double t_sample = (double)(p->k + 1) * h;
    const int is_sample = t_sample <= t_end_s + 1e-9 * h;
    const double t_next = is_sample ? t_sample : t_end_s;
    const int rc = ht_cv_advance(p->cv, t_next, p->y);
    if (rc < 0) {
      snprintf(p->err, sizeof p->err, "yardstick: CVODE failed on the way to t = %.9g s: %s", t_next,
               ht_cv_errmsg(p->cv));
      return rc;
    }
    p->t = t_next;
    if (!is_sample) break;
    const yd_inputs before = p->in;
    sample(p, t_next);
    if (inputs_jumped(&p->m, &before, &p->in)) {
      ht_cv_reinit(p->cv, t_next, p->y);
      ++p->reinits;
    }
    ++p->k;
    if (fn && fn(p, user)) break;
  }
  return 0;
}

double yd_time(const yd_plant* p) { return p->t; }
const double* yd_state(const yd_plant* p) { return p->y; }
const yd_inputs* yd_get_inputs(const yd_plant* p) { return &p->in; }
const yd_model* yd_get_model(const yd_plant* p) { return &p->m; }
const char* yd_errmsg(const yd_plant* p) { return p ? p->err : "no plant"; }

void yd_get_stats(const yd_plant* p, yd_stats* s) {
  memset(s, 0, sizeof *s);
  s->events = p->events;
  s->reinits = p->reinits;
  if (!p->cv) return;
  ht_cv_stats c;
  ht_cv_get_stats(p->cv, &c);
  s->steps = c.steps;
  s->rhs_evals = c.rhs_evals + c.rhs_evals_jac;
  s->rhs_evals_jac = c.rhs_evals_jac;
  s->jac_evals = c.jac_evals;
  s->err_test_fails = c.err_test_fails;
  s->nonlin_fails = c.nonlin_fails;
}
