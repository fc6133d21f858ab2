/* bench.c -- the thesis bench assembled from components through the public API.
 *
 * Fan and pump rotors, each driven by its own hydraulic circuit (separate supply
 * pressures, Figure 2.2); an engine node heated by the heaters and a radiator
 * node cooled by the fan's air; the coolant loop driven by the pump; the
 * constant loss Q_out from the radiator (eq. 2.36) and the heaters' own loss
 * (1 - heater_efficiency) Q_in from the engine; the controller.  Parameter
 * values come from the configuration (config_keys.def documents each source).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rig.h"
#include "world_internal.h"

#define V(id) (c->v[id])

static ht_circuit_params circuit_params(const ht_config* c, double p_supply, double D, double V_t) {
  ht_circuit_params p = {0};
  p.p_supply_Pa = p_supply;
  p.x_max_m = V(K_XMAX);
  p.u_max_V = V(K_UFULL);
  p.Cd = V(K_CD);
  p.w_m = V(K_W);
  p.rho_kgm3 = V(K_RHO_OIL);
  p.orifice_scale = V(K_OSCALE);
  p.dp_lam_Pa = V(K_DPLAM);
  p.tau_valve_s = V(K_TAU_VALVE);
  p.deadband_V = V(K_DEADBAND);
  p.D_m3_rad = D;
  p.R_i_Pa_s_m3 = V(K_RI);
  p.V_t_m3 = V_t;
  p.beta_Pa = V(K_BETA);
  p.p_min_Pa = V(K_PMIN);
  p.R_cav_Pa_s_m3 = V(K_RCAV);
  p.p_L0_Pa = 0.0;
  p.valve_type = V(K_VALVE) > 0.5 ? HT_VALVE_POPPET : HT_VALVE_SERVO;
  p.tau_open_s = V(K_TAU_OPEN);
  p.tau_close_s = V(K_TAU_CLOSE);
  p.servo_model = V(K_SERVO_MODEL) > 0.5;
  return p;
}

void ht_bench_controller_params(const ht_config* c, ht_controller_params* p) {
  p->mode = V(K_CONTROL) > 1.5 ? HT_CONTROL_EXTERNAL
            : V(K_CONTROL) > 0.5 ? HT_CONTROL_OPEN_LOOP : HT_CONTROL_PID;
  p->valve = V(K_VALVE) > 0.5 ? HT_VALVE_POPPET : HT_VALVE_SERVO;
  p->period_s = V(K_PERIOD);
  p->K_f_fan = V(K_KF_FAN);
  p->K_f_pump = V(K_KF_PUMP);
  p->K_P = V(K_KP);
  p->K_I = V(K_KI);
  p->K_D = V(K_KD);
  p->deriv_pole_rad_s = V(K_DPOLE);
  p->error_scale = V(K_ESCALE);
  p->int_min = V(K_INT_MIN);
  p->int_max = V(K_INT_MAX);
  p->u_min_fan_V = V(K_UMIN_FAN);
  p->u_min_pump_V = V(K_UMIN_PUMP);
  p->u_max_V = V(K_UMAX);
  p->T_ref_offset_K = V(K_TREF_OFF);
  p->T_ref_amplitude_K = V(K_TREF_AMP);
  p->T_ref_period_s = V(K_TREF_PER);
  p->pwm_freq_Hz = V(K_PWM_FREQ);
  p->pwm_min_pulse_s = V(K_PWM_MIN);
  p->pwm_min_floor = V(K_PWM_MIN_FLOOR) > 0.5;
  p->pwm_duty_step = V(K_PWM_DUTY_STEP);
  p->duty_pump = V(K_DUTY_PUMP);
  p->u_fan_amp_V = V(K_U_FAN_AMP);
  p->u_pump_amp_V = V(K_U_PUMP_AMP);
  p->u_sine_freq_Hz = V(K_U_SINE_F);
  p->u_full_V = V(K_UFULL);
  p->pwm_pump = V(K_LQ_POPPET_PUMP) > 0.5;
  if (p->valve == HT_VALVE_POPPET) { /* footnote 2: the PID's output is the fan's duty */
    p->K_f_fan = V(K_KF_POP);
    p->K_P = V(K_KP_POP);
    p->K_I = V(K_KI_POP);
    p->K_D = V(K_KD_POP);
    p->int_min = V(K_INT_MIN_POP);
    p->int_max = 1.0;
    p->u_min_fan_V = 0.0;
    p->u_min_pump_V = 0.0;
    p->u_max_V = 1.0;
  }
}

/* The input schedules of the bench: each input's value at t = 0 from its
 * scalar key, then the scenario's steps (a step at t = 0 replaces the key's
 * value). */
static int bench_schedules(const ht_config* c, ht_schedule out[HT_NINPUTS]) {
  double v0[HT_NINPUTS];
  v0[HT_IN_Q_IN] = V(K_Q_IN);
  v0[HT_IN_V_RAM] = V(K_V_RAM);
  v0[HT_IN_T_AMB] = V(K_T_AMB);
  v0[HT_IN_U_FAN] = V(K_U_FAN0);
  v0[HT_IN_U_PUMP] = V(K_U_PUMP0);
  for (int i = 0; i < HT_NINPUTS; ++i) {
    ht_schedule* o = &out[i];
    memset(o, 0, sizeof *o);
    o->step[o->n++] = (ht_step){0.0, v0[i]};
    const ht_schedule* s = &c->sched[i];
    for (int k = 0; k < s->n; ++k) {
      if (s->step[k].t_s == 0.0)
        o->step[0].value = s->step[k].value;
      else if (o->n < HT_MAX_STEPS)
        o->step[o->n++] = s->step[k];
      else
        return HT_EINVAL; /* more than HT_MAX_STEPS steps */
    }
  }
  return HT_OK;
}

int ht_bench_controller_create(const ht_config* c, ht_controller* out) {
  if (!c || !out) return HT_EINVAL;
  ht_controller_params p;
  ht_bench_controller_params(c, &p);
  ht_schedule sched[HT_NINPUTS];
  if (bench_schedules(c, sched)) return HT_EINVAL;
  const ht_controller_schedules sc = {.n_Q_in = sched[HT_IN_Q_IN].n, .n_u_fan = sched[HT_IN_U_FAN].n,
                                      .n_u_pump = sched[HT_IN_U_PUMP].n, .Q_in = sched[HT_IN_Q_IN].step,
                                      .u_fan = sched[HT_IN_U_FAN].step, .u_pump = sched[HT_IN_U_PUMP].step,
                                      .Q_in0_W = V(K_Q_IN)};
  return ht_controller_create(&p, &sc, out);
}

int ht_bench_build(ht_world* w, const ht_config* c, const ht_io* io) {
  if (!w || !c) return HT_EINVAL;
  /* the model-based laws are designed on the linear plant, a layer above
   * this one: a scenario that names one gets it from ht_scenario_build (or a
   * program's ht_world_set_controller), never the PID in its place: the
   * world refuses to initialize until a law is set */
  const int model_law = V(K_CONTROL) < 1.5 && V(K_CONTROLLER) > 0.5;
  const double J_fan = V(K_FAN_ASSY) > 0.5 ? 0.5 * V(K_M_FAN) * V(K_R_FAN) * V(K_R_FAN) : V(K_J_FAN);
  const ht_rotor_params fan = {.J_kgm2 = J_fan, .B_Nms_rad = V(K_B_FAN), .T_load_Nm = V(K_TL_FAN),
                               .omega0_rad_s = 0.0, .J_hub_kgm2 = V(K_HUB_J), .k_hub_Nm_rad = V(K_HUB_K),
                               .c_hub_Nms_rad = V(K_HUB_C), .K_quad_Nms2 = V(K_KQ_FAN)};
  const ht_rotor_params pump = {.J_kgm2 = V(K_J_PUMP), .B_Nms_rad = V(K_B_PUMP), .T_load_Nm = V(K_TL_PUMP),
                                .K_quad_Nms2 = V(K_KQ_PUMP)};
  /* shafts of a program's own system named fan and pump serve as they are */
  ht_rotor* rf = ht_world_shaft_(w, "fan");
  ht_rotor* rp = ht_world_shaft_(w, "pump");
  if (rf && ht_shaft_set_loads_(w, rf, &fan)) return HT_EINVAL;
  if (rp && ht_shaft_set_loads_(w, rp, &pump)) return HT_EINVAL;
  if (!rf) rf = ht_rotor_add(w, "fan", &fan);
  if (!rp) rp = ht_rotor_add(w, "pump", &pump);
  if (!rf || !rp) return HT_EINVAL;
  const ht_circuit_params cf = circuit_params(c, V(K_PS_FAN), V(K_DM_FAN), V(K_VT_FAN));
  ht_circuit_params cp = circuit_params(c, V(K_PS_PUMP), V(K_DM_PUMP), V(K_VT_PUMP));
  if (cp.valve_type == HT_VALVE_POPPET && V(K_PUMP_OPEN_W) > 0 &&
      ht_circuit_open_supply(&cp, &pump, V(K_PUMP_OPEN_W), &cp.p_supply_Pa))
    return HT_EINVAL;
  ht_circuit* kf = ht_circuit_add(w, "fan", rf, &cf);
  ht_circuit* kp = ht_circuit_add(w, "pump", rp, &cp);
  if (!kf || !kp) return HT_EINVAL;
  ht_node* ne = ht_node_add(w, "engine", V(K_CE), V(K_T_ENGINE0));
  ht_node* nr = ht_node_add(w, "radiator", V(K_CR), V(K_T_RADIATOR0));
  if (!ne || !nr) return HT_EINVAL;
  int rc;
  if (V(K_TAU_TC) > 0 && ((rc = ht_node_set_sensor_lag(w, ne, V(K_TAU_TC))) ||
                          (rc = ht_node_set_sensor_lag(w, nr, V(K_TAU_TC)))))
    return rc;
  if (V(K_CMD_DELAY) > 0 && (rc = ht_world_set_command_delay(w, V(K_CMD_DELAY)))) return rc;
  if ((rc = ht_world_bind_rotor(w, HT_ROLE_FAN, rf)) || (rc = ht_world_bind_rotor(w, HT_ROLE_PUMP, rp)) ||
      (rc = ht_world_bind_circuit(w, HT_ROLE_FAN, kf)) || (rc = ht_world_bind_circuit(w, HT_ROLE_PUMP, kp)) ||
      (rc = ht_world_bind_node(w, HT_ROLE_ENGINE, ne)) || (rc = ht_world_bind_node(w, HT_ROLE_RADIATOR, nr)))
    return rc;
  const ht_coolant_params cool = {.c_JkgK = V(K_CC), .gpm_per_rpm = V(K_GPM_SLOPE), .gpm_offset = V(K_GPM_OFF),
                                  .rho_kgm3 = V(K_RHO_W), .thermostat = V(K_THERMO) > 0.5,
                                  .T_open_K = V(K_THERMO_OPEN), .T_full_K = V(K_THERMO_FULL),
                                  .tau_wax_s = V(K_THERMO_TAU), .leak = V(K_THERMO_LEAK)};
  const ht_air_params air = {.eps = V(K_EPS), .c_JkgK = V(K_CA), .rho_kgm3 = V(K_RHO_AIR),
                             .A_front_m2 = V(K_AFRONT), .k_v_m_per_rad = V(K_KV),
                             .method = (int)(V(K_RAD_METHOD) + 0.5), .ram_loss = 1.0 - V(K_KRAM)};
  if ((rc = ht_coolant_loop_add(w, ne, nr, rp, &cool))) return rc;
  /* the return hose: n cells of rho c V / n, at the radiator's initial temperature */
  if (V(K_V_HOSE) > 0) {
    const int n = (int)(V(K_N_HOSE) + 0.5);
    for (int i = 0; i < n; ++i) {
      char name[32];
      snprintf(name, sizeof name, "hose%d", i + 1);
      ht_node* h = ht_node_add(w, name, V(K_RHO_W) * V(K_CC) * V(K_V_HOSE) / n, V(K_T_RADIATOR0));
      if (!h) return HT_EINVAL;
      if ((rc = ht_coolant_loop_add_return(w, ne, nr, h))) return rc;
    }
  }
  if ((rc = ht_radiator_air_add(w, nr, rf, &air))) return rc;
  if ((rc = ht_heat_input_add(w, ne, V(K_Q_IN)))) return rc;
  if ((rc = ht_heat_input_set_efficiency(w, ne, V(K_HEATER_EFF)))) return rc;
  if ((rc = ht_heat_loss_add(w, nr, V(K_QOUT)))) return rc;
  if ((rc = ht_heat_loss_set_conductance(w, nr, V(K_UA_OUT)))) return rc;
  ht_schedule sched[HT_NINPUTS];
  if ((rc = bench_schedules(c, sched))) return rc;
  for (int i = 0; i < HT_NINPUTS; ++i)
    for (int k = 0; k < sched[i].n; ++k)
      if ((rc = ht_world_schedule(w, ht_input_name(i), sched[i].step[k].t_s, sched[i].step[k].value)))
        return rc;
  ht_controller_params ctl;
  ht_bench_controller_params(c, &ctl);
  if ((rc = ht_controller_add(w, &ctl, io))) return rc;
  if (model_law)
    ht_world_require_law_(w, V(K_CONTROLLER) > 1.5 ? "controller mpc" : "controller lqi");
  return HT_OK;
}
