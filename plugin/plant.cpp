// plant.cpp -- hydraulic and thermal state equations inside Simbody, the
// controller sample, sensors of the simulated plant, and the signal table.
//
// z layout (fixed at init): per circuit p_L [and spool x when it lags], per
// thermal node T, then the energy integrals E_in, E_air, E_out, E_hyd.
#include "plant.hpp"

#include <cassert>
#include <cmath>

using namespace SimTK;

namespace ht {

static constexpr double kRadPerRpm = 2.0 * M_PI / 60.0;

int PlantGuts::realizeSubsystemTopologyImpl(State& s) const {
  Vector z0(w_->nz, 0.0);
  for (const CircuitDef& c : w_->circuits) {
    z0[c.z_p] = c.p.p_L0_Pa;
    if (c.z_x >= 0) z0[c.z_x] = 0.0;
    for (int j : c.z_s)
      if (j >= 0) z0[j] = 0.0;  // poppets start shut
  }
  for (const CoolantDef& c : w_->coolant)
    if (c.z_w >= 0) z0[c.z_w] = w_->nodes[c.hot].T0_K;
  for (const NodeDef& n : w_->nodes) z0[n.z_T] = n.T0_K;
  allocateZ(s, z0);
  PlantInputs in;
  in.T_amb_K = w_->T_amb0_K;
  for (size_t i = 0; i < w_->heat_in.size(); ++i) in.Q_in_W[i] = w_->heat_in[i].Q_W;
  inputs_ = allocateDiscreteVariable(s, Stage::Dynamics, new Value<PlantInputs>(in));
  memory_ = allocateDiscreteVariable(s, Stage::Report, new Value<ControllerMemory>());
  return 0;
}

void PlantGuts::setZWeights(State& s) const {
  // unit changes per z (1/weight): what the Simbody integrators measure error in
  Vector& wz = s.updZWeights(getMySubsystemIndex());
  for (const CircuitDef& c : w_->circuits) {
    wz[c.z_p] = 1.0 / 1e4;
    if (c.z_x >= 0) wz[c.z_x] = 1.0 / 1e-5;
    for (int j : c.z_s)
      if (j >= 0) wz[j] = 1.0 / 1e-3;
    if (c.electro) {
      wz[c.z_i] = 1.0 / 1e-3;
      wz[c.z_xs] = 1.0 / 1e-5;
      wz[c.z_vs] = 1.0 / 1e-3;
    }
  }
  for (const CoolantDef& c : w_->coolant)
    if (c.z_w >= 0) wz[c.z_w] = 1.0 / 1e-3;
  for (const NodeDef& n : w_->nodes) wz[n.z_T] = 1.0 / 1e-3;
  for (int i : {w_->z_E_in, w_->z_E_air, w_->z_E_out, w_->z_E_hyd}) wz[i] = 1.0 / 1e2;
}

static inline double rotorSpeed(const ht_world* w, const double* u, int rotor) {
  const RotorBodies& b = w->rotors[rotor].bodies;
  return u[b.u_hub >= 0 ? b.u_hub : b.u_motor];
}

static inline double motorSpeed(const ht_world* w, const double* u, int rotor) {
  return u[w->rotors[rotor].bodies.u_motor];
}

static inline double spool(const CircuitDef& c, const double* z, const PlantInputs& in, int i) {
  if (c.is_poppet) return 0.0;
  if (c.electro) return z[c.z_xs] * c.p.x_max_m / c.eh_x_ref_m;
  return c.z_x >= 0 ? z[c.z_x] : hy_valve_spool_target(&c.valve, in.u_V[i]);
}

// Flow through the circuit's valve(s) into the motor line.
static inline double valveFlow(const CircuitDef& c, const double* z, const PlantInputs& in, int i,
                               double dp) {
  if (c.is_poppet)
    return hy_poppet_flow(&c.poppet, z[c.z_s[0]], dp) + hy_poppet_flow(&c.poppet, z[c.z_s[1]], dp);
  return hy_valve_flow(&c.valve, spool(c, z, in, i), dp);
}

// Share of the pump's flow that a thermostat sends through the radiator.
static inline double thermostatShare(const CoolantDef& c, const double* z) {
  if (c.z_w < 0) return 1.0;
  double s = (z[c.z_w] - c.p.T_open_K) / (c.p.T_full_K - c.p.T_open_K);
  s = s < 0 ? 0 : (s > 1 ? 1 : s);
  return c.p.leak + (1.0 - c.p.leak) * s;
}

static inline double radiatorFlow(const ht_world* w, const CoolantDef& c, const double* u,
                                  const double* z) {
  return thermostatShare(c, z) * th_coolant_mass_flow(&c.map, rotorSpeed(w, u, c.pump));
}

// Coolant flow through the radiator node's loop(s), for the heat-exchanger models.
static inline double radiatorNodeFlow(const ht_world* w, int node, const double* u, const double* z) {
  double m = 0;
  for (const CoolantDef& c : w->coolant)
    if (c.cold == node) m += radiatorFlow(w, c, u, z);
  return m;
}

// Radiator-to-air heat: constant effectiveness on the radiator node's
// temperature (eq. 2.36), or one of the heat-exchanger models fed with the
// coolant at the temperature of the node upstream (the engine); in steady
// state the radiator node then sits at the exchanger's outlet temperature.
static inline double airHeat(const ht_world* w, const AirDef& a, const double* u, const double* z,
                             const PlantInputs& in) {
  const double Tr = z[w->nodes[a.node].z_T];
  const double om = rotorSpeed(w, u, a.fan);
  if (a.p.method == 0)
    return th_air_heat(a.p.eps, th_air_mass_flow(&a.map, om, in.v_ram_ms), a.p.c_JkgK, Tr, in.T_amb_K);
  const double m_c = radiatorNodeFlow(w, a.node, u, z);
  const double V = th_air_speed(&a.map, om, in.v_ram_ms);
  // the coolant enters at the temperature of the node that feeds the radiator
  double T_in = Tr;
  for (const CoolantDef& c : w->coolant)
    if (c.cold == a.node) {
      T_in = z[w->nodes[c.hot].z_T];
      break;
    }
  if (!(m_c > 0) || !(V > 0) || T_in == in.T_amb_K) return 0.0;
  const th_radiator_inputs ri = {T_in, in.T_amb_K, m_c, V};
  th_radiator_out ro;
  const int rc = a.p.method == 1 ? th_radiator_entu(&a.rad, &ri, &ro)
                                 : th_radiator_nusselt(&a.rad, &ri, 1e-10, &ro);
  return rc == TH_OK ? ro.Q_W : 0.0;
}

void PlantGuts::rates(const double* u, const double* z, const PlantInputs& in, double* zd) const {
  const ht_world* w = w_;
  double P_hyd = 0;
  for (size_t i = 0; i < w->circuits.size(); ++i) {
    const CircuitDef& c = w->circuits[i];
    const double pL = z[c.z_p];
    const double Q = valveFlow(c, z, in, int(i), c.p.p_supply_Pa - pL);
    zd[c.z_p] = hy_line_pressure_rate(&c.motor, Q, motorSpeed(w, u, c.rotor), pL);
    if (c.z_x >= 0) zd[c.z_x] = hy_valve_spool_rate(&c.valve, z[c.z_x], in.u_V[i]);
    if (c.is_poppet)
      for (int j = 0; j < 2; ++j) zd[c.z_s[j]] = hy_poppet_rate(&c.poppet, z[c.z_s[j]], in.pop[i][j]);
    if (c.electro) {  // solenoid and spool, eqs. (2.1)-(2.5), at this circuit's pressures
      const hy_servo_linear_state st = {z[c.z_i], z[c.z_xs], z[c.z_vs], pL, 0.0};
      hy_servo_linear_state ds;
      hy_servo_linear_rates(&c.eh, &st, hy_valve_clamp_command(&c.valve, in.u_V[i]), c.p.p_supply_Pa, &ds);
      zd[c.z_i] = ds.i_A;
      zd[c.z_xs] = ds.x_m;
      zd[c.z_vs] = ds.v_m_s;
    }
    P_hyd += hy_power(pL, Q);
  }
  for (const NodeDef& n : w->nodes) zd[n.z_T] = 0;
  double Q_in = 0, Q_air = 0, Q_out = 0;
  for (size_t i = 0; i < w->heat_in.size(); ++i) {
    zd[w->nodes[w->heat_in[i].node].z_T] += in.Q_in_W[i];
    Q_in += in.Q_in_W[i];
  }
  for (const HeatDef& h : w->heat_out) {
    zd[w->nodes[h.node].z_T] -= h.Q_W;
    Q_out += h.Q_W;
  }
  for (const CoolantDef& c : w->coolant) {
    const double m = radiatorFlow(w, c, u, z);
    const double Q = th_coolant_heat(m, c.c_JkgK, z[w->nodes[c.hot].z_T], z[w->nodes[c.cold].z_T]);
    zd[w->nodes[c.hot].z_T] -= Q;
    zd[w->nodes[c.cold].z_T] += Q;
    if (c.z_w >= 0) zd[c.z_w] = (z[w->nodes[c.hot].z_T] - z[c.z_w]) / c.p.tau_wax_s;
  }
  for (const AirDef& a : w->air) {
    const double Q = airHeat(w, a, u, z, in);
    zd[w->nodes[a.node].z_T] -= Q;
    Q_air += Q;
  }
  for (const NodeDef& n : w->nodes) zd[n.z_T] /= n.C_JK;
  zd[w->z_E_in] = Q_in;
  zd[w->z_E_air] = Q_air;
  zd[w->z_E_out] = Q_out;
  zd[w->z_E_hyd] = P_hyd;
}

int PlantGuts::realizeSubsystemAccelerationImpl(const State& s) const {
  rates(&s.getU()[0], &getZ(s)[0], Value<PlantInputs>::downcast(getDiscreteVariable(s, inputs_)).get(),
        &updZDot(s)[0]);
  return 0;
}

const PlantInputs& getInputs(const ht_world* w, const State& s) {
  const PlantGuts& g = w->plant->guts();
  return Value<PlantInputs>::downcast(s.getDiscreteVariable(g.getMySubsystemIndex(), g.inputsIndex()))
      .get();
}

PlantInputs& updInputs(const ht_world* w, State& s) {
  const PlantGuts& g = w->plant->guts();
  return Value<PlantInputs>::updDowncast(s.updDiscreteVariable(g.getMySubsystemIndex(), g.inputsIndex()))
      .upd();
}

const ControllerMemory& getMemory(const ht_world* w, const State& s) {
  const PlantGuts& g = w->plant->guts();
  return Value<ControllerMemory>::downcast(s.getDiscreteVariable(g.getMySubsystemIndex(), g.memoryIndex()))
      .get();
}

ControllerMemory& updMemory(const ht_world* w, State& s) {
  const PlantGuts& g = w->plant->guts();
  return Value<ControllerMemory>::updDowncast(
             s.updDiscreteVariable(g.getMySubsystemIndex(), g.memoryIndex()))
      .upd();
}

void simSensors(const ht_world* w, const State& s, ht_sensors* o) {
  const double* u = &s.getU()[0];
  const double* z = &w->plant->guts().plantZ(s)[0];
  const PlantInputs& in = getInputs(w, s);
  *o = ht_sensors{};
  o->t_s = w->t;
  o->T_ambient_K = in.T_amb_K;
  if (w->engine_node >= 0) o->T_engine_K = z[w->nodes[w->engine_node].z_T];
  if (w->radiator_node >= 0) o->T_radiator_K = z[w->nodes[w->radiator_node].z_T];
  if (w->fan_rotor >= 0) o->fan_rpm = rotorSpeed(w, u, w->fan_rotor) / kRadPerRpm;
  if (w->pump_rotor >= 0) o->pump_rpm = rotorSpeed(w, u, w->pump_rotor) / kRadPerRpm;
  for (const CoolantDef& c : w->coolant)
    o->coolant_kgs += th_coolant_mass_flow(&c.map, rotorSpeed(w, u, c.pump));
  if (w->fan_circuit >= 0) {
    const CircuitDef& c = w->circuits[w->fan_circuit];
    hy_port_pressures(c.p.p_supply_Pa, z[c.z_p], &o->p_fan_supply_Pa, &o->p_fan_return_Pa);
  }
  if (w->pump_circuit >= 0) {
    const CircuitDef& c = w->circuits[w->pump_circuit];
    hy_port_pressures(c.p.p_supply_Pa, z[c.z_p], &o->p_pump_supply_Pa, &o->p_pump_return_Pa);
  }
}

static double pulseLength(const ht_controller_params& p, double duty);

static double clampd(double x, double lo, double hi) {
  if (!(x >= lo)) return lo;  // NaN -> lo
  return x > hi ? hi : x;
}

void controlSample(ht_world* w, State& s) {
  const double t = w->t;  // the world's clock (the CVODE path keeps the state's time lazily)
  ++w->events;
  PlantInputs& in = updInputs(w, s);
  // plant environment (exogenous): steps at their scheduled times
  in.v_ram_ms = ht_schedule_value(&w->sched[HT_IN_V_RAM], t, in.v_ram_ms);
  in.T_amb_K = ht_schedule_value(&w->sched[HT_IN_T_AMB], t, in.T_amb_K);
  if (!w->has_controller) {  // a plant without controller follows the command schedules
    if (w->fan_circuit >= 0)
      in.u_V[w->fan_circuit] = ht_schedule_value(&w->sched[HT_IN_U_FAN], t, in.u_V[w->fan_circuit]);
    if (w->pump_circuit >= 0)
      in.u_V[w->pump_circuit] =
          ht_schedule_value(&w->sched[HT_IN_U_PUMP], t, in.u_V[w->pump_circuit]);
    if (!w->heat_in.empty())
      in.Q_in_W[0] = ht_schedule_value(&w->sched[HT_IN_Q_IN], t, in.Q_in_W[0]);
    return;
  }
  ControllerMemory& mem = updMemory(w, s);
  const ht_controller_params& p = w->ctrl;
  ht_sensors sens{};
  w->active = &s;
  if (w->io.ops && w->io.ops->read_sensors) w->io.ops->read_sensors(w->io.content, t, &sens);
  ht_actuators act = mem.act;
  act.Q_heater_W = ht_schedule_value(&w->sched[HT_IN_Q_IN], t,
                                     w->heat_in.empty() ? 0.0 : w->heat_in[0].Q_W);
  mem.T_ref_K = ht_pid_reference(&p, t);
  if (p.mode == HT_CONTROL_PID && p.valve == HT_VALVE_POPPET) {
    ht_pid_out out;  // footnote 2: the PID's output is the duty of the fan's pulse
    ht_pid_step(&p, &mem.pid, sens.T_engine_K, mem.T_ref_K, &out);
    act.duty_fan = out.u_fan_V;
    act.duty_pump = p.duty_pump;
    act.u_fan_V = act.u_pump_V = 0.0;
  } else if (p.mode == HT_CONTROL_PID) {
    ht_pid_out out;
    ht_pid_step(&p, &mem.pid, sens.T_engine_K, mem.T_ref_K, &out);
    act.u_fan_V = out.u_fan_V;
    act.u_pump_V = out.u_pump_V;
  } else if (p.mode == HT_CONTROL_EXTERNAL) {
    act = w->external;
  } else {
    const double sn = std::sin(2.0 * M_PI * p.u_sine_freq_Hz * t);
    act.u_fan_V = ht_schedule_value(&w->sched[HT_IN_U_FAN], t, 0.0) + p.u_fan_amp_V * sn;
    act.u_pump_V = ht_schedule_value(&w->sched[HT_IN_U_PUMP], t, 0.0) + p.u_pump_amp_V * sn;
  }
  act.u_fan_V = clampd(act.u_fan_V, 0.0, 10.0);
  act.u_pump_V = clampd(act.u_pump_V, 0.0, 10.0);
  if (p.valve == HT_VALVE_POPPET && p.mode == HT_CONTROL_OPEN_LOOP) {
    act.duty_fan = act.u_fan_V / 10.0;  // open loop: 0-10 V asks for 0-100 % duty
    act.duty_pump = p.duty_pump;
  }
  act.duty_fan = clampd(act.duty_fan, 0.0, 1.0);
  act.duty_pump = clampd(act.duty_pump, 0.0, 1.0);
  if (w->pwm) {
    // a shorter duty ends a pulse that has already lasted longer (latched PWM)
    const double T = 1.0 / p.pwm_freq_Hz;
    if (mem.pwm_on && act.duty_fan < 1.0 &&
        t >= double(mem.pwm_n) * T + pulseLength(p, act.duty_fan) - 1e-12)
      mem.pwm_on = false;
    act.poppet[0] = mem.pwm_on ? 1 : 0;
    act.poppet[1] = 0;  // Figure D.12: the second valve of each motor stays off
    act.poppet[2] = act.duty_pump > 0.0 ? 1 : 0;  // the pump's valves: open or shut
    act.poppet[3] = 0;
  }
  if (w->io.ops && w->io.ops->write_actuators) w->io.ops->write_actuators(w->io.content, t, &act);
  w->active = nullptr;
  mem.act = act;
  mem.sens = sens;
  mem.samples++;
}

// Length of the fan's pulse for a duty: duty T, but never shorter than the
// shortest pulse the valve detects (a pulse that starts lasts at least that).
static double pulseLength(const ht_controller_params& p, double duty) {
  return std::max(duty / p.pwm_freq_Hz, p.pwm_min_pulse_s);
}

double pwmNextEdge(const ht_world* w, const State& s) {
  if (!w->pwm) return INFINITY;
  const ControllerMemory& m = getMemory(w, s);
  const double T = 1.0 / w->ctrl.pwm_freq_Hz;
  const double t_next_start = double(m.pwm_n + 1) * T;
  if (m.pwm_on && m.act.duty_fan < 1.0) {
    const double t_off = double(m.pwm_n) * T + pulseLength(w->ctrl, m.act.duty_fan);
    if (t_off < t_next_start) return t_off;
  }
  return t_next_start;
}

static void trackBand(ht_world* w, const State& s) {
  const double rpm = rotorSpeed(w, &s.getU()[0], w->fan_rotor) / kRadPerRpm;
  if (rpm > w->band_max) w->band_max = rpm;
  if (rpm < w->band_min) w->band_min = rpm;
}

void pwmEdge(ht_world* w, State& s) {
  ControllerMemory& m = updMemory(w, s);
  const double T = 1.0 / w->ctrl.pwm_freq_Hz;
  const double t = w->t;
  trackBand(w, s);
  if (t >= double(m.pwm_n + 1) * T - 1e-9 * T) {  // a period starts: roll the band over
    if (m.pwm_n >= 0) {
      w->band_last_max = w->band_max;
      w->band_last_min = w->band_min;
      w->band_have_last = true;
    }
    w->band_max = -1e300;
    w->band_min = 1e300;
    trackBand(w, s);
    m.pwm_n += 1;
    // a pulse shorter than the valve's shortest detectable one is not given
    m.pwm_on = m.act.duty_fan > 0.0 && m.act.duty_fan / w->ctrl.pwm_freq_Hz >= w->ctrl.pwm_min_pulse_s;
  } else {
    m.pwm_on = false;  // the off edge of the pulse
  }
  m.act.poppet[0] = m.pwm_on ? 1 : 0;
  w->active = &s;
  if (w->io.ops && w->io.ops->write_actuators) w->io.ops->write_actuators(w->io.content, t, &m.act);
  w->active = nullptr;
}

void pwmTrack(ht_world* w, const State& s) {
  if (w->pwm) trackBand(w, s);
}

// Simulated plant backend of the I/O table: sensors from the state being
// handled, actuators into its held inputs.
static int sim_read(void* content, double, ht_sensors* s) {
  const ht_world* w = static_cast<const ht_world*>(content);
  simSensors(w, *w->active, s);
  return 0;
}

static int sim_write(void* content, double, const ht_actuators* a) {
  ht_world* w = static_cast<ht_world*>(content);
  PlantInputs& in = updInputs(w, *w->active);
  if (w->fan_circuit >= 0) {
    in.pop[w->fan_circuit][0] = a->poppet[0];
    in.pop[w->fan_circuit][1] = a->poppet[1];
  }
  if (w->pump_circuit >= 0) {
    in.pop[w->pump_circuit][0] = a->poppet[2];
    in.pop[w->pump_circuit][1] = a->poppet[3];
  }
  if (w->fan_circuit >= 0) in.u_V[w->fan_circuit] = a->u_fan_V;
  if (w->pump_circuit >= 0) in.u_V[w->pump_circuit] = a->u_pump_V;
  if (!w->heat_in.empty()) in.Q_in_W[0] = a->Q_heater_W;
  return 0;
}

static int sim_now(void* content, double* t) {
  const ht_world* w = static_cast<const ht_world*>(content);
  *t = w->t;
  return 0;
}

static const ht_io_ops k_sim_ops = {sim_read, sim_write, sim_now, nullptr};

ht_io simIo(ht_world* w) { return ht_io{w, &k_sim_ops}; }

void computeSignals(ht_world* w, const State& s) {
  const double* u = &s.getU()[0];
  const double* z = &w->plant->guts().plantZ(s)[0];
  const PlantInputs& in = getInputs(w, s);
  const ControllerMemory& mem = getMemory(w, s);
  double* o = w->sig.data();
  int k = 0;
  o[k++] = w->t;
  for (size_t r = 0; r < w->rotors.size(); ++r) {
    const double om = rotorSpeed(w, u, int(r));
    o[k++] = om / kRadPerRpm;
    o[k++] = om;
    if (w->rotors[r].bodies.u_hub >= 0) o[k++] = motorSpeed(w, u, int(r)) / kRadPerRpm;
  }
  double P = 0;
  for (size_t i = 0; i < w->circuits.size(); ++i) {
    const CircuitDef& c = w->circuits[i];
    const double pL = z[c.z_p];
    const double x = spool(c, z, in, int(i));
    const double Q = valveFlow(c, z, in, int(i), c.p.p_supply_Pa - pL);
    double pms, pmr;
    hy_port_pressures(c.p.p_supply_Pa, pL, &pms, &pmr);
    o[k++] = pL;
    o[k++] = Q;
    o[k++] = hy_power(pL, Q);
    o[k++] = in.u_V[i];
    o[k++] = x;
    o[k++] = pms;
    o[k++] = pmr;
    if (c.is_poppet) {
      o[k++] = z[c.z_s[0]];
      o[k++] = z[c.z_s[1]];
      o[k++] = int(i) == w->fan_circuit ? mem.act.duty_fan : mem.act.duty_pump;
    }
    if (c.electro) {
      o[k++] = z[c.z_xs];
      o[k++] = z[c.z_i];
      if (int(i) == w->fan_circuit) {
        o[k++] = z[c.z_xs];
        o[k++] = z[c.z_i];
      }
    }
    P += hy_power(pL, Q);
  }
  for (const CoolantDef& c : w->coolant)
    if (c.z_w >= 0) {
      o[k++] = z[c.z_w];
      o[k++] = thermostatShare(c, z);
    }
  if (w->pwm) {
    o[k++] = w->band_have_last ? w->band_last_max : w->band_max;
    o[k++] = w->band_have_last ? w->band_last_min : w->band_min;
  }
  for (const NodeDef& n : w->nodes) o[k++] = z[n.z_T];
  double Q_in = 0, m_c = 0, m_a = 0, Q_air = 0, Q_cool = 0;
  for (size_t i = 0; i < w->heat_in.size(); ++i) Q_in += in.Q_in_W[i];
  for (const CoolantDef& c : w->coolant) {
    const double m = radiatorFlow(w, c, u, z);
    m_c += th_coolant_mass_flow(&c.map, rotorSpeed(w, u, c.pump));
    Q_cool += th_coolant_heat(m, c.c_JkgK, z[w->nodes[c.hot].z_T], z[w->nodes[c.cold].z_T]);
  }
  for (const AirDef& a : w->air) {
    m_a += th_air_mass_flow(&a.map, rotorSpeed(w, u, a.fan), in.v_ram_ms);
    Q_air += airHeat(w, a, u, z, in);
  }
  o[k++] = P;
  o[k++] = Q_in;
  o[k++] = Q_air;
  o[k++] = Q_cool;
  o[k++] = m_c;
  o[k++] = m_a;
  o[k++] = in.v_ram_ms;
  o[k++] = in.T_amb_K;
  const double Te = w->engine_node >= 0 ? z[w->nodes[w->engine_node].z_T] : 0.0;
  const double Tref = w->has_controller ? ht_pid_reference(&w->ctrl, w->t) : 0.0;
  o[k++] = Tref;
  o[k++] = Te - Tref;
  o[k++] = z[w->z_E_in];
  o[k++] = z[w->z_E_air];
  o[k++] = z[w->z_E_out];
  o[k++] = z[w->z_E_hyd];
  assert(size_t(k) == w->sig.size());  // defineSignals and this list agree
}

// The signal table, in the order computeSignals fills it.
void defineSignals(ht_world* w) {
  auto add = [w](const std::string& n, const char* unit) { w->sigdefs.push_back({n, unit}); };
  add("t_s", "s");
  for (const RotorDef& r : w->rotors) {
    add(r.name + "_rpm", "rpm");
    add(r.name + "_omega_rad_s", "rad/s");
    if (r.p.k_hub_Nm_rad > 0) add(r.name + "_motor_rpm", "rpm");
  }
  for (const CircuitDef& c : w->circuits) {
    add("p_load_" + c.name + "_Pa", "Pa");
    add("q_" + c.name + "_m3s", "m^3/s");
    add("power_" + c.name + "_W", "W");
    add("u_" + c.name + "_V", "V");
    add("x_" + c.name + "_m", "m");
    add("p_" + c.name + "_supply_port_Pa", "Pa");
    add("p_" + c.name + "_return_port_Pa", "Pa");
    if (c.is_poppet) {
      add("s1_" + c.name, "-");
      add("s2_" + c.name, "-");
      add("duty_" + c.name, "-");
    }
    if (c.electro) {
      add("x_spool_" + c.name + "_m", "m");
      add("i_solenoid_" + c.name + "_A", "A");
      if (c.name == "fan") {  // issue 4's column names (the fan's valve)
        add("x_spool_m", "m");
        add("i_solenoid_A", "A");
      }
    }
  }
  for (const CoolantDef& c : w->coolant)
    if (c.z_w >= 0) {
      add("T_wax_K", "K");
      add("thermostat_share", "-");
    }
  if (w->pwm) {
    add("fan_rpm_max", "rpm");
    add("fan_rpm_min", "rpm");
  }
  for (const NodeDef& n : w->nodes) add("T_" + n.name + "_K", "K");
  add("power_W", "W");
  add("Q_in_W", "W");
  add("Q_air_W", "W");
  add("Q_coolant_W", "W");
  add("m_coolant_kgs", "kg/s");
  add("m_air_kgs", "kg/s");
  add("v_ram_ms", "m/s");
  add("T_amb_K", "K");
  add("T_ref_K", "K");
  add("e_K", "K");
  add("E_in_J", "J");
  add("E_air_J", "J");
  add("E_out_J", "J");
  add("E_hyd_J", "J");
  w->sig.assign(w->sigdefs.size(), 0.0);
}

}  // namespace ht
