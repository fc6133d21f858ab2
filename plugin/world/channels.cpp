// channels.cpp -- the model's sensor and actuator vectors: the channels each
// component brings, their ids by kind and component, by role and by name,
// and the thesis bench's binding of them to ht_sensors / ht_actuators.
//
// Invariant: a channel's id is its index in Model::sensors or
// Model::actuators, given when its component is added and never moved; the
// vectors are part of the model, constant after ht_world_init.  Reading and
// writing by id (plant.cpp) does no string work; names are resolved here,
// once.
#include <cstddef>
#include <cstring>

#include "plant.hpp"

using namespace SimTK;

namespace ht {

int addSensor(Model& m, int kind, int comp, const std::string& name, const char* unit) {
  ChannelDef c;
  c.kind = kind;
  c.comp = comp;
  c.at = comp;
  c.name = name;
  c.unit = unit;
  m.sensors.push_back(c);
  return int(m.sensors.size()) - 1;
}

int addActuator(Model& m, int kind, int comp, int at, const std::string& name, const char* unit, double lo,
                double hi) {
  ChannelDef c;
  c.kind = kind;
  c.comp = comp;
  c.at = at;
  c.name = name;
  c.unit = unit;
  c.lo = lo;
  c.hi = hi;
  m.actuators.push_back(c);
  return int(m.actuators.size()) - 1;
}

void addRotorChannels(Model& m, int r) {
  m.rotors[size_t(r)].s_speed = addSensor(m, HT_SENSOR_SPEED, r, m.rotors[size_t(r)].name + "_rpm", "rpm");
}

void addCircuitChannels(Model& m, int i) {
  CircuitDef& c = m.circuits[size_t(i)];
  c.s_p_supply = addSensor(m, HT_SENSOR_PRESSURE_SUPPLY, i, "p_" + c.name + "_supply_port_Pa", "Pa");
  c.s_p_return = addSensor(m, HT_SENSOR_PRESSURE_RETURN, i, "p_" + c.name + "_return_port_Pa", "Pa");
  c.s_p_load = addSensor(m, HT_SENSOR_PRESSURE_LOAD, i, "p_load_" + c.name + "_Pa", "Pa");
  c.s_flow = addSensor(m, HT_SENSOR_FLOW, i, "q_" + c.name + "_m3s", "m^3/s");
  c.a_command = addActuator(m, HT_ACTUATOR_COMMAND, i, i, "u_" + c.name + "_V", "V", 0.0, c.p.u_max_V);
  c.a_coil[0] = addActuator(m, HT_ACTUATOR_COIL1, i, i, "coil1_" + c.name, "-", 0.0, 1.0);
  c.a_coil[1] = addActuator(m, HT_ACTUATOR_COIL2, i, i, "coil2_" + c.name, "-", 0.0, 1.0);
}

void addNodeChannels(Model& m, int n) {
  m.nodes[size_t(n)].s_T = addSensor(m, HT_SENSOR_TEMPERATURE, n, "T_" + m.nodes[size_t(n)].name + "_K", "K");
}

void addHeatInputChannels(Model& m, int k) {
  const int node = m.heat_in[size_t(k)].node;
  std::string name = "Q_in_" + m.nodes[size_t(node)].name + "_W";
  for (int j = 0; j < k; ++j)  // a second heat input on one node: its index tells them apart
    if (m.heat_in[size_t(j)].node == node) name = "Q_in_" + m.nodes[size_t(node)].name + "_" + std::to_string(k) + "_W";
  m.heat_in[size_t(k)].a_power = addActuator(m, HT_ACTUATOR_HEATER, node, k, name, "W", 0.0, INFINITY);
}

void addWorldChannels(Model& m) { m.s_ambient = addSensor(m, HT_SENSOR_AMBIENT, -1, "T_amb_K", "K"); }

void addCoolantChannels(Model& m) {
  if (m.s_coolant < 0) m.s_coolant = addSensor(m, HT_SENSOR_COOLANT_FLOW, -1, "m_coolant_kgs", "kg/s");
}

// The component of a role for a channel kind: a rotor's for a speed, a
// circuit's for its pressures, flow, command and coils, a node's for a
// temperature (-1: the role binds none of that kind).
static int roleComponent(const Model& m, bool sensor, int kind, int role) {
  const bool rotor = sensor && kind == HT_SENSOR_SPEED;
  const bool node = sensor && kind == HT_SENSOR_TEMPERATURE;
  const bool circuit = sensor ? (kind >= HT_SENSOR_PRESSURE_SUPPLY && kind <= HT_SENSOR_FLOW)
                              : (kind >= HT_ACTUATOR_COMMAND && kind <= HT_ACTUATOR_COIL2);
  if (rotor) return role == HT_ROLE_FAN ? m.fan_rotor : role == HT_ROLE_PUMP ? m.pump_rotor : -1;
  if (circuit) return role == HT_ROLE_FAN ? m.fan_circuit : role == HT_ROLE_PUMP ? m.pump_circuit : -1;
  if (node) return role == HT_ROLE_ENGINE ? m.engine_node : role == HT_ROLE_RADIATOR ? m.radiator_node : -1;
  return -1;
}

static int findChannel(const std::vector<ChannelDef>& v, int kind, int comp) {
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i].kind == kind && v[i].comp == comp) return int(i);
  return -1;
}

int sensorRole(const Model& m, int kind, int role) {
  if (kind == HT_SENSOR_AMBIENT) return m.s_ambient;
  if (kind == HT_SENSOR_COOLANT_FLOW) return m.s_coolant;
  const int comp = roleComponent(m, true, kind, role);
  return comp < 0 ? -1 : findChannel(m.sensors, kind, comp);
}

int actuatorRole(const Model& m, int kind, int role) {
  if (kind == HT_ACTUATOR_HEATER) return m.heat_in.empty() ? -1 : m.heat_in[0].a_power;
  const int comp = roleComponent(m, false, kind, role);
  return comp < 0 ? -1 : findChannel(m.actuators, kind, comp);
}

// The signal of a channel's quantity at its component (its name), "" if none:
// a speed signed, a node's own temperature (a lagged sensor's reading is
// T_<node>_sensed_K).
static std::string signalName(const Model& m, bool sensor, const ChannelDef& c) {
  if (!sensor && (c.kind == HT_ACTUATOR_COIL1 || c.kind == HT_ACTUATOR_COIL2) && !m.circuits[size_t(c.comp)].is_poppet)
    return "";
  if (!sensor && c.kind == HT_ACTUATOR_HEATER) return m.heat_in.size() == 1 ? "Q_in_W" : "";
  return c.name;  // the other channels are named after their signal
}

// The thesis bench's fields and the channels they read or drive, by role:
// the one place the bench's struct names meet the model's vectors.
struct SensorField {
  size_t off;
  int kind, role;
};
static const SensorField kSensorFields[] = {
#define HT_SF(field, kind, role) {offsetof(ht_sensors, field), kind, role},
    HT_SENSOR_BINDING_LIST(HT_SF)
#undef HT_SF
};
struct ActuatorField {
  size_t off;
  bool is_int;
  int kind, role;
};
// In the order of HT_ACTUATOR_BINDING_LIST: where the fan and the pump share a circuit the pump's commands hold.
static const ActuatorField kActuatorFields[] = {
#define HT_AF(field, kind, role) {offsetof(ht_actuators, field), kind == HT_ACTUATOR_COIL1 || kind == HT_ACTUATOR_COIL2, kind, role},
    HT_ACTUATOR_BINDING_LIST(HT_AF)
#undef HT_AF
};

void bindThesis(Model& m) {
  m.bind_sensors.clear();
  m.bind_actuators.clear();
  for (const SensorField& f : kSensorFields) {
    const int id = sensorRole(m, f.kind, f.role);
    if (id >= 0) m.bind_sensors.push_back(FieldBinding{f.off, false, id});
  }
  for (const ActuatorField& f : kActuatorFields) {
    const int id = actuatorRole(m, f.kind, f.role);
    if (id >= 0) m.bind_actuators.push_back(FieldBinding{f.off, f.is_int, id});
  }
  // each channel's signal, by name, once
  auto signalIndex = [&m](const std::string& name) {
    if (name.empty()) return -1;
    for (size_t i = 0; i < m.sigdefs.size(); ++i)
      if (m.sigdefs[i].name == name) return int(i);
    return -1;
  };
  for (ChannelDef& c : m.sensors) c.signal = signalIndex(signalName(m, true, c));
  for (ChannelDef& c : m.actuators) c.signal = signalIndex(signalName(m, false, c));
}

}  // namespace ht

// ---- the C API ------------------------------------------------------------------

using ht::ChannelDef;

static void info(const ChannelDef& c, ht_channel_info* o) {
  o->kind = c.kind;
  o->component = c.comp;
  o->name = c.name.c_str();
  o->unit = c.unit.c_str();
  o->lo = c.lo;
  o->hi = c.hi;
  o->signal = c.signal;
}

static int byName(const std::vector<ChannelDef>& v, const char* name) {
  if (!name) return -1;
  for (size_t i = 0; i < v.size(); ++i)
    if (v[i].name == name) return int(i);
  return -1;
}

extern "C" {

int ht_rotor_id(const ht_rotor* r) { return r ? r->idx : -1; }
int ht_circuit_id(const ht_circuit* c) { return c ? c->idx : -1; }
int ht_node_id(const ht_node* n) { return n ? n->idx : -1; }

int ht_world_sensor_count(const ht_world* w) { return w ? int(w->m->sensors.size()) : 0; }
int ht_world_actuator_count(const ht_world* w) { return w ? int(w->m->actuators.size()) : 0; }

int ht_world_sensor_info(const ht_world* w, int id, ht_channel_info* o) {
  if (!w || !o || id < 0 || id >= int(w->m->sensors.size())) return HT_EINVAL;
  info(w->m->sensors[size_t(id)], o);
  return HT_OK;
}

int ht_world_actuator_info(const ht_world* w, int id, ht_channel_info* o) {
  if (!w || !o || id < 0 || id >= int(w->m->actuators.size())) return HT_EINVAL;
  info(w->m->actuators[size_t(id)], o);
  return HT_OK;
}

int ht_world_sensor_find(const ht_world* w, ht_sensor_kind kind, int component) {
  return w ? ht::findChannel(w->m->sensors, kind, component) : -1;
}

int ht_world_actuator_find(const ht_world* w, ht_actuator_kind kind, int component) {
  return w ? ht::findChannel(w->m->actuators, kind, component) : -1;
}

int ht_world_sensor_role(const ht_world* w, ht_sensor_kind kind, ht_role role) {
  return w ? ht::sensorRole(*w->m, kind, role) : -1;
}

int ht_world_actuator_role(const ht_world* w, ht_actuator_kind kind, ht_role role) {
  return w ? ht::actuatorRole(*w->m, kind, role) : -1;
}

int ht_world_sensor_index(const ht_world* w, const char* name) { return w ? byName(w->m->sensors, name) : -1; }

int ht_world_sensor_signal(const ht_world* w, int id) {
  return w && id >= 0 && id < int(w->m->sensors.size()) ? w->m->sensors[size_t(id)].signal : -1;
}
int ht_world_actuator_index(const ht_world* w, const char* name) { return w ? byName(w->m->actuators, name) : -1; }

}  // extern "C"
