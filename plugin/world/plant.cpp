// plant.cpp -- hydraulic and thermal state equations inside Simbody, the
// controller sample, sensors of the simulated plant, and the signal table.
//
// z layout (fixed at init): per circuit p_L [and spool x when it lags], per
// thermal node T, then the energy integrals E_in, E_air, E_out, E_hyd.
#include "plant.hpp"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>

using namespace SimTK;

namespace ht {

static constexpr double kRadPerRpm = 2.0 * M_PI / 60.0;

static void holdActuator(const Model& m, PlantInputs& in, int id, double v);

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
  for (const NodeDef& n : w_->nodes) {
    z0[n.z_T] = n.T0_K;
    if (n.z_Ts >= 0) z0[n.z_Ts] = n.T0_K;  // the sensor starts at the node's temperature
  }
  allocateZ(s, z0);
  inputs_ = allocateDiscreteVariable(s, Stage::Dynamics, new Value<PlantInputs>(initialInputs(*w_)));
  ControllerMemory mem;
  if (w_->has_controller && w_->law.ops) {
    mem.x.assign(size_t(std::max(0, w_->law.ops->state_size(w_->law.content))), 0.0);
    if (w_->law.ops->reset) w_->law.ops->reset(w_->law.content, mem.x.data());
  }
  mem.act = w_->external0;
  memory_ = allocateDiscreteVariable(s, Stage::Report, new Value<ControllerMemory>(mem));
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
  for (const NodeDef& n : w_->nodes) {
    wz[n.z_T] = 1.0 / 1e-3;
    if (n.z_Ts >= 0) wz[n.z_Ts] = 1.0 / 1e-3;
  }
  for (int i : {w_->z_E_in, w_->z_E_air, w_->z_E_out, w_->z_E_hyd}) wz[i] = 1.0 / 1e2;
}

static inline double rotorSpeed(const Model* w, const double* u, int rotor) {
  const RotorBodies& b = w->rotors[rotor].bodies;
  return u[b.u_hub >= 0 ? b.u_hub : b.u_motor];
}

static inline double motorSpeed(const Model* w, const double* u, int rotor) {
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

static inline double radiatorFlow(const Model* w, const CoolantDef& c, const double* u,
                                  const double* z) {
  return thermostatShare(c, z) * th_coolant_mass_flow(&c.map, rotorSpeed(w, u, c.pump));
}

// Coolant flow through the radiator node's loop(s), for the heat-exchanger models.
static inline double radiatorNodeFlow(const Model* w, int node, const double* u, const double* z) {
  double m = 0;
  for (const CoolantDef& c : w->coolant)
    if (c.cold == node) m += radiatorFlow(w, c, u, z);
  return m;
}

// Radiator-to-air heat: constant effectiveness on the radiator node's
// temperature (method 0) or on the coolant's inlet temperature (method 3, eq.
// 2.36 as printed), or one of the heat-exchanger models fed with the coolant
// at the temperature of the node upstream (the engine); in steady state the
// radiator node then sits at the exchanger's outlet temperature.
static inline double airHeat(const Model* w, const AirDef& a, const double* u, const double* z,
                             const PlantInputs& in) {
  const double Tr = z[w->nodes[a.node].z_T];
  const double om = rotorSpeed(w, u, a.fan);
  if (a.p.method == 0)
    return th_air_heat(a.p.eps, th_air_mass_flow(&a.map, om, in.v_ram_ms), a.p.c_JkgK, Tr, in.T_amb_K);
  // the coolant enters at the temperature of the node that feeds the radiator
  double T_in = Tr, c_c = 0;
  for (const CoolantDef& c : w->coolant)
    if (c.cold == a.node) {
      T_in = z[w->nodes[c.hot].z_T];
      c_c = c.c_JkgK;
      break;
    }
  const double m_c = radiatorNodeFlow(w, a.node, u, z);
  if (a.p.method == 3)
    return th_air_heat_inlet(a.p.eps, th_air_mass_flow(&a.map, om, in.v_ram_ms), a.p.c_JkgK, m_c, c_c, T_in,
                             in.T_amb_K);
  const double V = th_air_speed(&a.map, om, in.v_ram_ms);
  if (!(m_c > 0) || !(V > 0) || T_in == in.T_amb_K) return 0.0;
  const th_radiator_inputs ri = {T_in, in.T_amb_K, m_c, V};
  th_radiator_out ro;
  const int rc = a.p.method == 1 ? th_radiator_entu(&a.rad, &ri, &ro)
                                 : th_radiator_nusselt(&a.rad, &ri, 1e-10, &ro);
  return rc == TH_OK ? ro.Q_W : 0.0;
}

void PlantGuts::rates(const double* u, const double* z, const PlantInputs& in, double* zd) const {
  const Model* w = w_;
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
    const HeatDef& h = w->heat_in[i];
    zd[w->nodes[h.node].z_T] += h.eta * in.Q_in_W[i];
    Q_in += in.Q_in_W[i];
    Q_out += (1.0 - h.eta) * in.Q_in_W[i];  // the heater's losses to the cell
  }
  for (const HeatDef& h : w->heat_out) {
    const double Q = h.Q_W + h.UA_WK * (z[w->nodes[h.node].z_T] - in.T_amb_K);
    zd[w->nodes[h.node].z_T] -= Q;
    Q_out += Q;
  }
  for (const CoolantDef& c : w->coolant) {
    const double m = radiatorFlow(w, c, u, z);
    // the flow hot -> cold -> ret... -> hot: each node gains what its inflow
    // brings above its own temperature (without return nodes: hot <-> cold)
    int up = c.hot;
    auto advect = [&](int n) {
      const double Q = th_coolant_heat(m, c.c_JkgK, z[w->nodes[up].z_T], z[w->nodes[n].z_T]);
      zd[w->nodes[n].z_T] += Q;
      up = n;
    };
    advect(c.cold);
    for (int n : c.ret) advect(n);
    advect(c.hot);
    if (c.z_w >= 0) zd[c.z_w] = (z[w->nodes[c.hot].z_T] - z[c.z_w]) / c.p.tau_wax_s;
  }
  for (const AirDef& a : w->air) {
    const double Q = airHeat(w, a, u, z, in);
    zd[w->nodes[a.node].z_T] -= Q;
    Q_air += Q;
  }
  for (const NodeDef& n : w->nodes) {
    zd[n.z_T] /= n.C_JK;
    if (n.z_Ts >= 0) zd[n.z_Ts] = (z[n.z_T] - z[n.z_Ts]) / n.tau_sensor_s;  // thermocouple lag
  }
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

const PlantInputs& getInputs(const Model& m, const State& s) {
  const PlantGuts& g = m.plant->guts();
  return Value<PlantInputs>::downcast(s.getDiscreteVariable(g.getMySubsystemIndex(), g.inputsIndex()))
      .get();
}

PlantInputs& updInputs(const Model& m, State& s) {
  const PlantGuts& g = m.plant->guts();
  return Value<PlantInputs>::updDowncast(s.updDiscreteVariable(g.getMySubsystemIndex(), g.inputsIndex()))
      .upd();
}

const ControllerMemory& getMemory(const Model& m, const State& s) {
  const PlantGuts& g = m.plant->guts();
  return Value<ControllerMemory>::downcast(s.getDiscreteVariable(g.getMySubsystemIndex(), g.memoryIndex()))
      .get();
}

ControllerMemory& updMemory(const Model& m, State& s) {
  const PlantGuts& g = m.plant->guts();
  return Value<ControllerMemory>::updDowncast(
             s.updDiscreteVariable(g.getMySubsystemIndex(), g.memoryIndex()))
      .upd();
}

// What a node's temperature sensor reads: its lagged state, or the node itself.
static inline double sensedTemperature(const NodeDef& n, const double* z) {
  return z[n.z_Ts >= 0 ? n.z_Ts : n.z_T];
}

// One sensor's reading: the plant's quantity of its kind at its component.
static double sensorValue(const Model* w, const ChannelDef& ch, const double* u, const double* z,
                          const PlantInputs& in) {
  switch (ch.kind) {
    case HT_SENSOR_SPEED:
      // the speed pick-ups count pulses (docs/register-map.md): they read the
      // speed's magnitude, also while a rotor turns back (a freewheeling fan
      // behind a shut poppet, drawn back through its check valve)
      return std::fabs(rotorSpeed(w, u, ch.at)) / kRadPerRpm;
    case HT_SENSOR_TEMPERATURE:
      return sensedTemperature(w->nodes[size_t(ch.at)], z);
    case HT_SENSOR_PRESSURE_SUPPLY:
    case HT_SENSOR_PRESSURE_RETURN: {
      const CircuitDef& c = w->circuits[size_t(ch.at)];
      double ps, pr;
      hy_port_pressures(c.p.p_supply_Pa, z[c.z_p], &ps, &pr);
      return ch.kind == HT_SENSOR_PRESSURE_SUPPLY ? ps : pr;
    }
    case HT_SENSOR_PRESSURE_LOAD:
      return z[w->circuits[size_t(ch.at)].z_p];
    case HT_SENSOR_FLOW: {
      const CircuitDef& c = w->circuits[size_t(ch.at)];
      return valveFlow(c, z, in, ch.at, c.p.p_supply_Pa - z[c.z_p]);
    }
    case HT_SENSOR_COOLANT_FLOW: {
      double m = 0;
      for (const CoolantDef& c : w->coolant) m += th_coolant_mass_flow(&c.map, rotorSpeed(w, u, c.pump));
      return m;
    }
    case HT_SENSOR_AMBIENT:
      return in.T_amb_K;
    default:
      return NAN;
  }
}

void readSensors(const Model& m, const State& s, double* y) {
  const double* u = &s.getU()[0];
  const double* z = &m.plant->guts().plantZ(s)[0];
  const PlantInputs& in = getInputs(m, s);
  for (size_t id = 0; id < m.sensors.size(); ++id) y[id] = sensorValue(&m, m.sensors[id], u, z, in);
}

double readSensor(const Model& m, const State& s, int id) {
  return sensorValue(&m, m.sensors[size_t(id)], &s.getU()[0], &m.plant->guts().plantZ(s)[0], getInputs(m, s));
}

void simSensors(const Model& m, const State& s, double t, ht_sensors* o) {
  const double* u = &s.getU()[0];
  const double* z = &m.plant->guts().plantZ(s)[0];
  const PlantInputs& in = getInputs(m, s);
  *o = ht_sensors{};
  o->t_s = t;
  char* base = reinterpret_cast<char*>(o);
  for (const FieldBinding& b : m.bind_sensors)
    *reinterpret_cast<double*>(base + b.off) = sensorValue(&m, m.sensors[size_t(b.id)], u, z, in);
}

// The value an actuator holds for a command v: a valve command within its
// circuit's full command (NaN: 0), a coil energized from 0.5 on, a heater's
// power >= 0 (NaN: 0).
double heldActuator(const Model& m, int id, double v) {
  const ChannelDef& ch = m.actuators[size_t(id)];
  switch (ch.kind) {
    case HT_ACTUATOR_COMMAND:
      return hy_valve_clamp_command(&m.circuits[size_t(ch.at)].valve, v);
    case HT_ACTUATOR_COIL1:
    case HT_ACTUATOR_COIL2:
      return v >= 0.5 ? 1.0 : 0.0;
    default:
      return v >= 0 ? v : 0.0;
  }
}

static void holdActuator(const Model& m, PlantInputs& in, int id, double v) {
  const ChannelDef& ch = m.actuators[size_t(id)];
  const double h = heldActuator(m, id, v);
  switch (ch.kind) {
    case HT_ACTUATOR_COMMAND: in.u_V[ch.at] = h; break;
    case HT_ACTUATOR_COIL1: in.pop[ch.at][0] = int(h); break;
    case HT_ACTUATOR_COIL2: in.pop[ch.at][1] = int(h); break;
    case HT_ACTUATOR_HEATER: in.Q_in_W[ch.at] = h; break;
    default: break;
  }
}

static double actuatorValue(const Model& m, const PlantInputs& in, int id) {
  const ChannelDef& ch = m.actuators[size_t(id)];
  switch (ch.kind) {
    case HT_ACTUATOR_COMMAND: return in.u_V[ch.at];
    case HT_ACTUATOR_COIL1: return in.pop[ch.at][0];
    case HT_ACTUATOR_COIL2: return in.pop[ch.at][1];
    case HT_ACTUATOR_HEATER: return in.Q_in_W[ch.at];
    default: return NAN;
  }
}

void inputsActuators(const Model& m, const PlantInputs& in, double* u) {
  for (size_t id = 0; id < m.actuators.size(); ++id) u[id] = actuatorValue(m, in, int(id));
}

void readActuators(const Model& m, const State& s, double* u) { inputsActuators(m, getInputs(m, s), u); }

PlantInputs initialInputs(const Model& m) {
  PlantInputs in;
  in.T_amb_K = m.T_amb0_K;
  for (size_t i = 0; i < m.heat_in.size(); ++i) in.Q_in_W[i] = m.heat_in[i].Q_W;
  // commands written as the vector before init (the bound fields of the
  // law's held struct follow in resolveModel, once the binding is built)
  for (size_t id = 0; id < m.external0_u.size(); ++id) holdActuator(m, in, int(id), m.external0_u[id]);
  return in;
}

// The valves' part of the held inputs (what a command delay holds back).
static void valvesInto(DelayedValves& d, const PlantInputs& in) {
  std::memcpy(d.u_V, in.u_V, sizeof d.u_V);
  std::memcpy(d.pop, in.pop, sizeof d.pop);
}
static void valvesFrom(PlantInputs& in, const DelayedValves& d) {
  std::memcpy(in.u_V, d.u_V, sizeof in.u_V);
  std::memcpy(in.pop, d.pop, sizeof in.pop);
}

// The one door of commands into the simulated plant: write(next) holds them
// in a copy of the inputs; without a command delay that is the held inputs
// themselves, with one the heater power goes in now and the valves' part
// (voltages and coils, servo and poppet alike) joins the queue, due at
// t + command_delay_s (applied by applyDue, the world stopping there).  The
// commands written at t = 0 are the valves' from the start, as if held before
// the run.
template <class F>
static void driveValves(const Model& m, State& s, double t, F write) {
  PlantInputs& in = updInputs(m, s);
  if (!(m.command_delay_s > 0) || t <= 0) {  // the first sample's commands: held since before the run
    write(in);
    return;
  }
  ControllerMemory& mem = updMemory(m, s);
  DelayedValves last;
  valvesInto(last, in);
  if (!mem.pending.empty()) last = mem.pending.back();
  PlantInputs next = in;
  valvesFrom(next, last);
  write(next);
  DelayedValves d;
  valvesInto(d, next);
  d.t_due = t + m.command_delay_s;
  DelayedValves now;
  valvesInto(now, in);
  valvesFrom(next, now);
  in = next;  // all but the valves now
  if (std::memcmp(d.u_V, last.u_V, sizeof d.u_V) != 0 || std::memcmp(d.pop, last.pop, sizeof d.pop) != 0)
    mem.pending.push_back(d);
}

// The delayed valve commands due by t into the held inputs; 1 if any.
static bool applyDue(const Model& m, State& s, double t) {
  if (!(m.command_delay_s > 0)) return false;
  ControllerMemory& mem = updMemory(m, s);
  bool any = false;
  while (!mem.pending.empty() && mem.pending.front().t_due <= t) {
    valvesFrom(updInputs(m, s), mem.pending.front());
    mem.pending.pop_front();
    any = true;
  }
  return any;
}

void writeActuators(const Model& m, State& s, double t, const double* u) {
  driveValves(m, s, t, [&](PlantInputs& in) {
    for (size_t id = 0; id < m.actuators.size(); ++id) holdActuator(m, in, int(id), u[id]);
  });
}

void bindActuators(const Model& m, const double* u, ht_actuators* a) {
  char* base = reinterpret_cast<char*>(a);
  for (const FieldBinding& b : m.bind_actuators) {
    if (b.is_int)
      *reinterpret_cast<int*>(base + b.off) = u[b.id] >= 0.5;
    else
      *reinterpret_cast<double*>(base + b.off) = u[b.id];
  }
}

// Commands into the held inputs through the binding: each bound circuit's
// valve command within its own full command, its coils, the heater power.
void simWrite(const Model& m, State& s, double t, const ht_actuators* a) {
  driveValves(m, s, t, [&](PlantInputs& in) {
    const char* base = reinterpret_cast<const char*>(a);
    for (const FieldBinding& b : m.bind_actuators) {
      const double v = b.is_int ? double(*reinterpret_cast<const int*>(base + b.off))
                                : *reinterpret_cast<const double*>(base + b.off);
      holdActuator(m, in, b.id, v);
    }
  });
}

// The I/O of the controller: the simulated plant of state s, or a backend.
static int ioRead(const Model& m, State& s, double t, const ht_io* io, ht_sensors* sens) {
  if (!io) {
    simSensors(m, s, t, sens);
    return 0;
  }
  *sens = ht_sensors{};
  return io->ops && io->ops->read_sensors ? io->ops->read_sensors(io->content, t, sens) : 0;
}

static void ioWrite(const Model& m, State& s, double t, const ht_io* io, const ht_actuators* a) {
  if (!io)
    simWrite(m, s, t, a);
  else if (io->ops && io->ops->write_actuators)
    io->ops->write_actuators(io->content, t, a);
}

static constexpr double kDue = 1e-12;  // an event within this (relative) of now is due now

// The law's output changes are due now (at t) when they are due before this
static double dueUntil(double t) { return t + kDue * std::max(1.0, t); }

// A sample of a law on the vectors (the simulated plant only: ht_world_init
// refuses another I/O): the sensor vector, the held commands, the law, the new
// commands held in their ranges; the thesis struct views follow the binding.
// The scratch vectors are per thread (worlds on one model run in parallel).
static int vectorSample(const Model& m, State& s, double t, ControllerMemory& mem) {
  thread_local std::vector<double> y, u;
  y.resize(m.sensors.size());
  u.resize(m.actuators.size());
  readSensors(m, s, y.data());
  readActuators(m, s, u.data());
  const int rc = m.law.ops->step_vector(m.law.content, mem.x.data(), t, y.data(), int(y.size()), u.data(),
                                        int(u.size()));
  writeActuators(m, s, t, u.data());
  readActuators(m, s, u.data());
  bindActuators(m, u.data(), &mem.act);
  simSensors(m, s, t, &mem.sens);
  mem.samples++;
  return rc;
}

int controlSample(const Model& m, State& s, double t, const ht_io* io) {
  PlantInputs& in = updInputs(m, s);
  // plant environment (exogenous): steps at their scheduled times
  if (!in.v_ram_held) in.v_ram_ms = ht_schedule_value(&m.sched[HT_IN_V_RAM], t, in.v_ram_ms);
  if (!in.T_amb_held) in.T_amb_K = ht_schedule_value(&m.sched[HT_IN_T_AMB], t, in.T_amb_K);
  if (!m.has_controller) {  // a plant without controller follows the command schedules
    if (m.fan_circuit >= 0)
      in.u_V[m.fan_circuit] = ht_schedule_value(&m.sched[HT_IN_U_FAN], t, in.u_V[m.fan_circuit]);
    if (m.pump_circuit >= 0)
      in.u_V[m.pump_circuit] = ht_schedule_value(&m.sched[HT_IN_U_PUMP], t, in.u_V[m.pump_circuit]);
    if (!m.heat_in.empty()) in.Q_in_W[0] = ht_schedule_value(&m.sched[HT_IN_Q_IN], t, in.Q_in_W[0]);
    return 0;
  }
  applyDue(m, s, dueUntil(t));  // the delayed commands due now reach the valves before the sample
  ControllerMemory& mem = updMemory(m, s);
  if (m.law.ops->step_vector) return vectorSample(m, s, t, mem);
  ht_sensors sens;
  ioRead(m, s, t, io, &sens);
  ht_actuators act = mem.act;
  const int rc = ht_controller_sample(&m.law, mem.x.data(), t, &sens, m.ctrl.u_full_V, &act);
  ht_controller_due_events(&m.law, mem.x.data(), dueUntil(t), m.ctrl.u_full_V, &act, nullptr);
  ioWrite(m, s, t, io, &act);
  mem.act = act;
  mem.sens = sens;
  mem.samples++;
  return rc;
}

void controlEvents(const Model& m, State& s, double t, const ht_io* io) {
  if (!m.has_controller) return;
  applyDue(m, s, dueUntil(t));
  ControllerMemory& mem = updMemory(m, s);
  ht_actuators act = mem.act;
  if (ht_controller_due_events(&m.law, mem.x.data(), dueUntil(t), m.ctrl.u_full_V, &act, nullptr) == 0) return;
  ioWrite(m, s, t, io, &act);
  mem.act = act;
}

double controlNextEvent(const Model& m, const State& s, double t) {
  if (!m.has_controller) return INFINITY;
  const ControllerMemory& mem = getMemory(m, s);
  const double due = mem.pending.empty() ? INFINITY : mem.pending.front().t_due;
  if (!m.law.ops->next_event || !m.law.ops->event) return due;
  return std::min(due, m.law.ops->next_event(m.law.content, mem.x.data(), t));
}

void computeSignals(const Model& model, const State& s, double t, const BandView* band, double* sig,
                    size_t nsig) {
  const Model* w = &model;
  const double* u = &s.getU()[0];
  const double* z = &w->plant->guts().plantZ(s)[0];
  const PlantInputs& in = getInputs(*w, s);
  const ControllerMemory& mem = getMemory(*w, s);
  // every value goes through put(), which checks the size before writing
  size_t k = 0;
  auto put = [&](double v) {
    assert(k < nsig);  // defineSignals and this list agree
    if (k < nsig) sig[k] = v;
    ++k;
  };
  put(t);
  for (size_t r = 0; r < w->rotors.size(); ++r) {
    const double om = rotorSpeed(w, u, int(r));
    put(om / kRadPerRpm);
    put(om);
    if (w->rotors[r].bodies.u_hub >= 0) put(motorSpeed(w, u, int(r)) / kRadPerRpm);
  }
  double P = 0;
  for (size_t i = 0; i < w->circuits.size(); ++i) {
    const CircuitDef& c = w->circuits[i];
    const double pL = z[c.z_p];
    const double x = spool(c, z, in, int(i));
    const double Q = valveFlow(c, z, in, int(i), c.p.p_supply_Pa - pL);
    double pms, pmr;
    hy_port_pressures(c.p.p_supply_Pa, pL, &pms, &pmr);
    put(pL);
    put(Q);
    put(hy_power(pL, Q));
    put(in.u_V[i]);
    put(x);
    put(pms);
    put(pmr);
    if (c.is_poppet) {
      put(z[c.z_s[0]]);
      put(z[c.z_s[1]]);
      put(int(i) == w->fan_circuit ? mem.act.duty_fan : mem.act.duty_pump);
      put(in.pop[i][0]);
      put(in.pop[i][1]);
    }
    if (c.electro) {
      put(z[c.z_xs]);
      put(z[c.z_i]);
      if (int(i) == w->fan_circuit) {
        put(z[c.z_xs]);
        put(z[c.z_i]);
      }
    }
    P += hy_power(pL, Q);
  }
  for (const CoolantDef& c : w->coolant)
    if (c.z_w >= 0) {
      put(z[c.z_w]);
      put(thermostatShare(c, z));
    }
  if (w->band) {
    put(band ? band->max_rpm : NAN);
    put(band ? band->min_rpm : NAN);
  }
  for (const NodeDef& n : w->nodes) put(z[n.z_T]);
  for (const NodeDef& n : w->nodes)
    if (n.z_Ts >= 0) put(z[n.z_Ts]);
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
  put(P);
  put(Q_in);
  put(Q_air);
  put(Q_cool);
  put(m_c);
  put(m_a);
  put(in.v_ram_ms);
  put(in.T_amb_K);
  const double Te = w->engine_node >= 0 ? z[w->nodes[w->engine_node].z_T] : 0.0;
  // the law's reference (NaN if it has none); 0 without a controller
  const double Tref = w->has_controller ? ht_controller_reference(&w->law, mem.x.data(), t) : 0.0;
  put(Tref);
  put(Te - Tref);
  put(z[w->z_E_in]);
  put(z[w->z_E_air]);
  put(z[w->z_E_out]);
  put(z[w->z_E_hyd]);
  assert(k == nsig);
}

// The signal table, in the order computeSignals fills it.
void defineSignals(Model* w) {
  auto add = [w](const std::string& n, const char* unit) { w->sigdefs.push_back({n, unit}); };
  add("t_s", "s");
  for (const RotorDef& r : w->rotors) {
    add(r.name + "_rpm", "rpm");
    add(r.name + "_omega_rad_s", "rad/s");
    if (r.bodies.u_hub >= 0) add(r.name + "_motor_rpm", "rpm");  // drive and load apart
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
      add("coil1_" + c.name, "-");  // the valves' digital outputs (1: energized)
      add("coil2_" + c.name, "-");
    }
    if (c.electro) {
      add("x_spool_" + c.name + "_m", "m");
      add("i_solenoid_" + c.name + "_A", "A");
      if (int(&c - &w->circuits[0]) == w->fan_circuit) {  // the fan valve's short names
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
  if (w->band) {
    add("fan_rpm_max", "rpm");
    add("fan_rpm_min", "rpm");
  }
  for (const NodeDef& n : w->nodes) add("T_" + n.name + "_K", "K");
  for (const NodeDef& n : w->nodes)
    if (n.tau_sensor_s > 0) add("T_" + n.name + "_sensed_K", "K");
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
}

}  // namespace ht
