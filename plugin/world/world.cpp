// world.cpp -- the public C API: world, components, initialization, runs,
// signals, statistics and metrics.
//
// Runs: the controller period and the schedule edges are known times.  The
// CVODE path integrates to each sample with CVodeSetStopTime, runs the
// controller event handler on the state there, and restarts CVODE only when an
// input jumped by more than reinit_du_V (or a heater/ambient/ram-air step
// happened); smaller command changes are left to CVODE's error test.  The
// Simbody integrators stop at the same times (scheduled events) and are
// reinitialized after each event.
#include "world.hpp"

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <type_traits>

#include "plant.hpp"

using namespace SimTK;

namespace ht {
void defineSignals(Model* w);

int fail(ht_world* w, int code, const char* fmt, ...) {
  char buf[1024];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(buf, sizeof buf, fmt, ap);
  va_end(ap);
  w->err = buf;
  return code;
}
}  // namespace ht

using namespace ht;

ht_world::~ht_world() { ht_cv_free(&cv); }

Model::~Model() {
  if (law_owned) ht_controller_free(&law);
}



extern "C" {

ht_world* ht_world_create(void) {
  try {
    ht_world* w = new ht_world();
    w->m = std::make_shared<Model>();
    ht_run_options_default(&w->m->opts);
    addWorldChannels(*w->m);
    return w;
  } catch (...) {
    return nullptr;
  }
}

void ht_world_free(ht_world** pw) {
  if (!pw || !*pw) return;
  delete *pw;
  *pw = nullptr;
}

const char* ht_world_errmsg(const ht_world* w) { return w ? w->err.c_str() : "no world"; }

void ht_run_options_default(ht_run_options* o) {
  o->integrator = HT_INTEGRATOR_CVODE;
  o->rtol = 1e-6;
  o->atol_scale = 1.0;
  o->reinit_du_V = 0.05;
  o->max_step_s = 0.0;
  o->rhs_path = HT_RHS_OPERATOR;
  o->jac_every_steps = 1000;
  o->checkpoint_every_s = 0.0;
}

const char* ht_integrator_name(ht_integrator i) {
  switch (i) {
    case HT_INTEGRATOR_CVODE: return "cvode";
    case HT_INTEGRATOR_RKM: return "rkm";
    case HT_INTEGRATOR_CPODES: return "cpodes";
  }
  return "?";
}

int ht_integrator_from_name(const char* s, ht_integrator* out) {
  for (ht_integrator i : {HT_INTEGRATOR_CVODE, HT_INTEGRATOR_RKM, HT_INTEGRATOR_CPODES})
    if (s && std::strcmp(s, ht_integrator_name(i)) == 0) {
      *out = i;
      return HT_OK;
    }
  return HT_EINVAL;
}

}  // extern "C"

// ---- components -------------------------------------------------------------

// No C++ exception crosses the C API: bodies that allocate run in guard(),
// which turns an exception into an error code and a message.
template <class R, class F>
static R guard(const ht_world* cw, R on_error, F&& f) noexcept {
  try {
    return f();
  } catch (const std::exception& e) {
    if (cw) {
      try {
        cw->err = e.what();
      } catch (...) {
      }
    }
  } catch (...) {
  }
  return on_error;
}

// Names are unique within a kind (a rotor and its circuit may share "fan").
static bool nameTaken(const ht_world* w, const char* what, const char* name) {
  if (!std::strcmp(what, "rotor"))
    for (const auto& r : w->m->rotors)
      if (r.name == name) return true;
  if (!std::strcmp(what, "circuit"))
    for (const auto& c : w->m->circuits)
      if (c.name == name) return true;
  if (!std::strcmp(what, "node"))
    for (const auto& n : w->m->nodes)
      if (n.name == name) return true;
  return false;
}

static int checkAdd(ht_world* w, const char* what, const char* name) {
  if (!w) return HT_EINVAL;
  if (w->initialized) return fail(w, HT_ESTATE, "%s '%s': the world is initialized; add components before ht_world_init", what, name ? name : "");
  if (!name || !*name) return fail(w, HT_EINVAL, "%s: a name is required", what);
  if (nameTaken(w, what, name)) return fail(w, HT_EINVAL, "%s '%s': the name is already used", what, name);
  return HT_OK;
}

#define HT_REQUIRE(w, cond, ...)          \
  do {                                    \
    if (!(cond)) {                        \
      fail(w, HT_EINVAL, __VA_ARGS__);    \
      return nullptr;                     \
    }                                     \
  } while (0)

extern "C" ht_rotor* ht_rotor_add(ht_world* w, const char* name, const ht_rotor_params* p) {
  return guard<ht_rotor*>(w, nullptr, [&]() -> ht_rotor* {
    if (checkAdd(w, "rotor", name)) return nullptr;
    HT_REQUIRE(w, p, "rotor '%s': no parameters", name);
    HT_REQUIRE(w, p->J_kgm2 > 0 && std::isfinite(p->J_kgm2), "rotor '%s': J_kgm2 = %g: expected > 0", name, p->J_kgm2);
    HT_REQUIRE(w, p->B_Nms_rad >= 0, "rotor '%s': B_Nms_rad = %g: expected >= 0", name, p->B_Nms_rad);
    HT_REQUIRE(w, p->K_quad_Nms2 >= 0, "rotor '%s': K_quad_Nms2 = %g: expected >= 0", name, p->K_quad_Nms2);
    HT_REQUIRE(w, p->k_hub_Nm_rad <= 0 || p->J_hub_kgm2 > 0, "rotor '%s': J_hub_kgm2 = %g: expected > 0 with a compliant hub", name, p->J_hub_kgm2);
    RotorDef r;
    r.name = name;
    r.p = *p;
    w->m->rotors.push_back(r);
    const int idx = int(w->m->rotors.size()) - 1;
    addRotorChannels(*w->m, idx);
    w->hrotors.push_back(ht_rotor{w, idx});
    return &w->hrotors.back();
  });
}

ht_rotor* ht::addShaft(ht_world* w, const char* name, MobilizedBodyIndex drive, int drive_u,
                       MobilizedBodyIndex load, int load_u, const ht_rotor_params* p) {
  return guard<ht_rotor*>(w, nullptr, [&]() -> ht_rotor* {
    if (checkAdd(w, "rotor", name)) return nullptr;
    HT_REQUIRE(w, p, "shaft '%s': no parameters", name);
    HT_REQUIRE(w, drive.isValid() && drive_u >= 0 && load_u >= 0, "shaft '%s': no such mobility", name);
    HT_REQUIRE(w, p->B_Nms_rad >= 0 && p->K_quad_Nms2 >= 0, "shaft '%s': B_Nms_rad and K_quad_Nms2 must be >= 0", name);
    RotorDef r;
    r.name = name;
    r.p = *p;
    r.external = true;
    r.ext_body = drive;
    r.ext_u = drive_u;
    r.ext_load_body = load;
    r.ext_load_u = load_u;
    w->m->rotors.push_back(r);
    const int idx = int(w->m->rotors.size()) - 1;
    addRotorChannels(*w->m, idx);
    w->hrotors.push_back(ht_rotor{w, idx});
    return &w->hrotors.back();
  });
}

// A shaft of a program's system already in the world, by name (ht_bench_build
// builds on it instead of adding a pin body), and its loads.
extern "C" ht_rotor* ht_world_shaft_(ht_world* w, const char* name) {
  if (!w || !name) return nullptr;
  for (ht_rotor& h : w->hrotors)
    if (w->m->rotors[size_t(h.idx)].external && w->m->rotors[size_t(h.idx)].name == name) return &h;
  return nullptr;
}

extern "C" int ht_shaft_set_loads_(ht_world* w, ht_rotor* r, const ht_rotor_params* p) {
  if (!w || !r || r->w != w || !p || w->initialized) return HT_EINVAL;
  RotorDef& d = w->m->rotors[size_t(r->idx)];
  if (!d.external) return HT_EINVAL;
  d.p.B_Nms_rad = p->B_Nms_rad;
  d.p.T_load_Nm = p->T_load_Nm;
  d.p.K_quad_Nms2 = p->K_quad_Nms2;
  d.p.omega0_rad_s = p->omega0_rad_s;
  return HT_OK;
}

// A handle is good in the world that made it only.
static int rotorIndex(const ht_world* w, const ht_rotor* r) {
  return (r && r->w == w && r->idx >= 0 && r->idx < int(w->m->rotors.size())) ? r->idx : -1;
}

static int nodeIndex(const ht_world* w, const ht_node* n) {
  return (n && n->w == w && n->idx >= 0 && n->idx < int(w->m->nodes.size())) ? n->idx : -1;
}

static int circuitIndex(const ht_world* w, const ht_circuit* c) {
  return (c && c->w == w && c->idx >= 0 && c->idx < int(w->m->circuits.size())) ? c->idx : -1;
}

static int checkRole(ht_world* w, const char* what) {
  if (!w) return HT_EINVAL;
  if (w->initialized) return fail(w, HT_ESTATE, "%s: the world is initialized; bind roles before ht_world_init", what);
  return HT_OK;
}

extern "C" int ht_world_bind_rotor(ht_world* w, ht_role role, ht_rotor* r) {
  if (int rc = checkRole(w, "bind rotor")) return rc;
  const int i = rotorIndex(w, r);
  if (i < 0) return fail(w, HT_EINVAL, "bind rotor: not a rotor of this world");
  if (role == HT_ROLE_FAN) w->m->fan_rotor = i;
  else if (role == HT_ROLE_PUMP) w->m->pump_rotor = i;
  else return fail(w, HT_EINVAL, "bind rotor '%s': a rotor is the fan or the pump", w->m->rotors[size_t(i)].name.c_str());
  return HT_OK;
}

extern "C" int ht_world_bind_circuit(ht_world* w, ht_role role, ht_circuit* c) {
  if (int rc = checkRole(w, "bind circuit")) return rc;
  const int i = circuitIndex(w, c);
  if (i < 0) return fail(w, HT_EINVAL, "bind circuit: not a circuit of this world");
  if (role == HT_ROLE_FAN) w->m->fan_circuit = i;
  else if (role == HT_ROLE_PUMP) w->m->pump_circuit = i;
  else return fail(w, HT_EINVAL, "bind circuit '%s': a circuit drives the fan or the pump", w->m->circuits[size_t(i)].name.c_str());
  return HT_OK;
}

extern "C" int ht_world_bind_node(ht_world* w, ht_role role, ht_node* n) {
  if (int rc = checkRole(w, "bind node")) return rc;
  const int i = nodeIndex(w, n);
  if (i < 0) return fail(w, HT_EINVAL, "bind node: not a node of this world");
  if (role == HT_ROLE_ENGINE) w->m->engine_node = i;
  else if (role == HT_ROLE_RADIATOR) w->m->radiator_node = i;
  else return fail(w, HT_EINVAL, "bind node '%s': a node is the engine or the radiator", w->m->nodes[size_t(i)].name.c_str());
  return HT_OK;
}

// The hydraulics layer's models of a circuit's parameters (one place for the
// world's circuits and for ht_circuit_open_supply).
static hy_valve_params valveModel(const ht_circuit_params* p) {
  return hy_valve_params{p->x_max_m, p->u_max_V, p->Cd, p->w_m, p->rho_kgm3, p->orifice_scale,
                         p->dp_lam_Pa, p->tau_valve_s, p->deadband_V};
}
static hy_motor_params motorModel(const ht_circuit_params* p) {
  return hy_motor_params{p->D_m3_rad, p->R_i_Pa_s_m3, p->V_t_m3, p->beta_Pa, p->p_min_Pa, p->R_cav_Pa_s_m3};
}
static hy_poppet_params poppetModel(const ht_circuit_params* p) {
  const hy_valve_params v = valveModel(p);
  return hy_poppet_params{hy_valve_coefficient(&v) * p->x_max_m, p->tau_open_s, p->tau_close_s, p->dp_lam_Pa};
}

// What is wrong with a circuit's parameters other than its supply pressure
// (the message in msg, 1), or 0: one check for ht_circuit_add and for
// ht_circuit_open_supply, which computes the supply.
static int circuitParamsBad(const ht_circuit_params* p, const char* name, char* msg, size_t n) {
  const char* k = nullptr;
  double v = 0;
  if (!(p->V_t_m3 > 0)) k = "V_t_m3", v = p->V_t_m3;
  else if (!(p->beta_Pa > 0)) k = "beta_Pa", v = p->beta_Pa;
  else if (!(p->D_m3_rad > 0)) k = "D_m3_rad", v = p->D_m3_rad;
  else if (!(p->R_i_Pa_s_m3 > 0)) k = "R_i_Pa_s_m3", v = p->R_i_Pa_s_m3;
  else if (!(p->R_cav_Pa_s_m3 > 0)) k = "R_cav_Pa_s_m3", v = p->R_cav_Pa_s_m3;
  if (k) return std::snprintf(msg, n, "circuit '%s': %s = %g: expected > 0", name, k, v), 1;
  if (!(p->x_max_m > 0 && p->u_max_V > 0))
    return std::snprintf(msg, n, "circuit '%s': x_max_m and u_max_V must be > 0", name), 1;
  if (!(p->rho_kgm3 > 0 && p->Cd > 0 && p->w_m > 0 && p->orifice_scale > 0))
    return std::snprintf(msg, n, "circuit '%s': Cd, w_m, rho_kgm3 and orifice_scale must be > 0", name), 1;
  if (!(p->dp_lam_Pa > 0))
    return std::snprintf(msg, n, "circuit '%s': dp_lam_Pa = %g: expected > 0", name, p->dp_lam_Pa), 1;
  if (!(p->deadband_V >= 0 && p->deadband_V < p->u_max_V))
    return std::snprintf(msg, n, "circuit '%s': deadband_V = %g: expected 0 <= deadband_V < u_max_V", name, p->deadband_V), 1;
  if (!(p->tau_valve_s >= 0))
    return std::snprintf(msg, n, "circuit '%s': tau_valve_s = %g: expected >= 0", name, p->tau_valve_s), 1;
  if (p->valve_type == HT_VALVE_POPPET && !(p->tau_open_s > 0 && p->tau_close_s > 0))
    return std::snprintf(msg, n, "circuit '%s': tau_open_s and tau_close_s must be > 0", name), 1;
  return 0;
}

extern "C" ht_circuit* ht_circuit_add(ht_world* w, const char* name, ht_rotor* rotor,
                                      const ht_circuit_params* p) {
  return guard<ht_circuit*>(w, nullptr, [&]() -> ht_circuit* {
    if (checkAdd(w, "circuit", name)) return nullptr;
    const int ri = rotorIndex(w, rotor);
    HT_REQUIRE(w, ri >= 0, "circuit '%s': no such rotor", name);
    HT_REQUIRE(w, p, "circuit '%s': no parameters", name);
    HT_REQUIRE(w, int(w->m->circuits.size()) < kMaxCircuits, "circuit '%s': at most %d circuits", name, kMaxCircuits);
    HT_REQUIRE(w, p->p_supply_Pa >= 0, "circuit '%s': p_supply_Pa = %g: expected >= 0 (tank pressure)", name, p->p_supply_Pa);
    char bad[256];
    HT_REQUIRE(w, !circuitParamsBad(p, name, bad, sizeof bad), "%s", bad);
    CircuitDef c;
    c.name = name;
    c.rotor = ri;
    c.p = *p;
    c.valve = valveModel(p);
    c.motor = motorModel(p);
    c.is_poppet = p->valve_type == HT_VALVE_POPPET;
    c.electro = !c.is_poppet && p->servo_model == 1;
    if (c.electro) {
      hy_servo_linear_params_thesis(&c.eh);
      c.eh.rho_kgm3 = p->rho_kgm3;
      // the spool at 10 V against its spring alone maps onto the orifice's x_max
      c.eh_x_ref_m = hy_servo_linear_solenoid_force(&c.eh, p->u_max_V / c.eh.R_ohm) / c.eh.k_v_N_m;
    }
    if (c.is_poppet) {
      // an open poppet passes what the servo spool passes fully open
      c.poppet = poppetModel(p);
    }
    w->m->circuits.push_back(c);
    const int idx = int(w->m->circuits.size()) - 1;
    addCircuitChannels(*w->m, idx);
    w->hcircuits.push_back(ht_circuit{w, idx});
    return &w->hcircuits.back();
  });
}

extern "C" int ht_circuit_open_supply(const ht_circuit_params* c, const ht_rotor_params* r,
                                      double omega_rad_s, double* p_supply_Pa) {
  if (!c || !r || !p_supply_Pa || !(omega_rad_s >= 0) || !std::isfinite(omega_rad_s)) return HT_EINVAL;
  char bad[256];
  if (circuitParamsBad(c, "open", bad, sizeof bad)) return HT_EINVAL;
  const hy_motor_params m = motorModel(c);
  const hy_valve_params v = valveModel(c);
  const hy_poppet_params pp = poppetModel(c);
  const bool poppet = c->valve_type == HT_VALVE_POPPET;
  // steady rotor: the motor's torque D p_L carries the loads (a hub's spring
  // carries the same torque and adds none)
  const double w = omega_rad_s;
  const double p_L = (r->B_Nms_rad * w + r->K_quad_Nms2 * w * w + r->T_load_Nm) / c->D_m3_rad;
  const double Q = hy_motor_flow(&m, w, p_L);  // what the line swallows at p_L
  auto open_flow = [&](double dp) {
    return poppet ? hy_poppet_flow(&pp, 1.0, dp) : hy_valve_flow(&v, c->x_max_m, dp);
  };
  // the open valve's flow rises monotonically with its drop: bracket, then bisect
  double lo = 0.0, hi = c->dp_lam_Pa;
  for (int k = 0; open_flow(hi) < Q; ++k) {
    if (k > 200) return HT_EINVAL;
    lo = hi;
    hi *= 2.0;
  }
  for (int k = 0; k < 200 && hi - lo > 1e-9 * hi; ++k) {
    const double mid = 0.5 * (lo + hi);
    (open_flow(mid) < Q ? lo : hi) = mid;
  }
  *p_supply_Pa = p_L + 0.5 * (lo + hi);
  return HT_OK;
}

extern "C" ht_node* ht_node_add(ht_world* w, const char* name, double C_JK, double T0_K) {
  return guard<ht_node*>(w, nullptr, [&]() -> ht_node* {
    if (checkAdd(w, "node", name)) return nullptr;
    HT_REQUIRE(w, C_JK > 0 && std::isfinite(C_JK), "node '%s': C_JK = %g: expected > 0", name, C_JK);
    HT_REQUIRE(w, T0_K > 0 && std::isfinite(T0_K), "node '%s': T0_K = %g: expected > 0 K", name, T0_K);
    w->m->nodes.push_back(NodeDef{name, C_JK, T0_K, -1});
    const int idx = int(w->m->nodes.size()) - 1;
    addNodeChannels(*w->m, idx);
    w->hnodes.push_back(ht_node{w, idx});
    return &w->hnodes.back();
  });
}

extern "C" int ht_node_set_sensor_lag(ht_world* w, ht_node* n, double tau_s) {
  if (!w) return HT_EINVAL;
  if (w->initialized) return fail(w, HT_ESTATE, "node sensor lag: the world is initialized; set it before ht_world_init");
  const int i = nodeIndex(w, n);
  if (i < 0) return fail(w, HT_EINVAL, "node sensor lag: not a node of this world");
  if (!(tau_s >= 0 && std::isfinite(tau_s)))
    return fail(w, HT_EINVAL, "node '%s': sensor lag tau_s = %g: expected >= 0 s (0: none)", w->m->nodes[size_t(i)].name.c_str(), tau_s);
  w->m->nodes[size_t(i)].tau_sensor_s = tau_s;
  return HT_OK;
}

extern "C" int ht_world_set_command_delay(ht_world* w, double delay_s) {
  if (!w) return HT_EINVAL;
  if (w->initialized) return fail(w, HT_ESTATE, "command delay: the world is initialized; set it before ht_world_init");
  if (!(delay_s >= 0 && std::isfinite(delay_s)))
    return fail(w, HT_EINVAL, "command delay: delay_s = %g: expected >= 0 s (0: none)", delay_s);
  w->m->command_delay_s = delay_s;
  return HT_OK;
}

static int checkLink(ht_world* w, const char* what) {
  if (!w) return HT_EINVAL;
  if (w->initialized) return fail(w, HT_ESTATE, "%s: the world is initialized", what);
  return HT_OK;
}

extern "C" int ht_coolant_loop_add(ht_world* w, ht_node* hot, ht_node* cold, ht_rotor* pump,
                                   const ht_coolant_params* p) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (int rc = checkLink(w, "coolant loop")) return rc;
    const int h = nodeIndex(w, hot), c = nodeIndex(w, cold), r = rotorIndex(w, pump);
    if (h < 0 || c < 0 || r < 0 || h == c) return fail(w, HT_EINVAL, "coolant loop: needs two distinct nodes and a pump rotor");
    if (!p || p->c_JkgK <= 0 || p->rho_kgm3 <= 0) return fail(w, HT_EINVAL, "coolant loop: c_JkgK and rho_kgm3 must be > 0");
    if (p->thermostat && !(p->T_full_K > p->T_open_K && p->tau_wax_s > 0 && p->leak >= 0 && p->leak <= 1))
      return fail(w, HT_EINVAL, "coolant loop: thermostat needs T_full_K > T_open_K, tau_wax_s > 0 and 0 <= leak <= 1");
    w->m->coolant.push_back(CoolantDef{h, c, r, p->c_JkgK, th_coolant_params{p->gpm_per_rpm, p->gpm_offset, p->rho_kgm3}, *p, -1, {}});
    addCoolantChannels(*w->m);
    return HT_OK;
  });
}

extern "C" int ht_coolant_loop_add_return(ht_world* w, ht_node* hot, ht_node* cold, ht_node* through) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (int rc = checkLink(w, "coolant return")) return rc;
    const int h = nodeIndex(w, hot), c = nodeIndex(w, cold), t = nodeIndex(w, through);
    if (h < 0 || c < 0 || t < 0) return fail(w, HT_EINVAL, "coolant return: needs three nodes");
    CoolantDef* loop = nullptr;
    for (CoolantDef& d : w->m->coolant) {
      if (d.hot == t || d.cold == t || std::find(d.ret.begin(), d.ret.end(), t) != d.ret.end())
        return fail(w, HT_EINVAL, "coolant return: node '%s' is already in a coolant loop", w->m->nodes[t].name.c_str());
      if (d.hot == h && d.cold == c) loop = &d;
    }
    if (!loop) return fail(w, HT_EINVAL, "coolant return: no coolant loop from '%s' to '%s'", w->m->nodes[h].name.c_str(),
                            w->m->nodes[c].name.c_str());
    loop->ret.push_back(t);
    return HT_OK;
  });
}

extern "C" int ht_radiator_air_add(ht_world* w, ht_node* radiator, ht_rotor* fan, const ht_air_params* p) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (int rc = checkLink(w, "radiator air")) return rc;
    const int n = nodeIndex(w, radiator), r = rotorIndex(w, fan);
    if (n < 0 || r < 0) return fail(w, HT_EINVAL, "radiator air: needs a node and a fan rotor");
    if (!p || p->eps < 0 || p->eps > 1) return fail(w, HT_EINVAL, "radiator air: eps = %g: expected 0 <= eps <= 1", p ? p->eps : 0.0);
    if (p->c_JkgK <= 0 || p->rho_kgm3 <= 0 || p->A_front_m2 <= 0) return fail(w, HT_EINVAL, "radiator air: c_JkgK, rho_kgm3 and A_front_m2 must be > 0");
    if (p->method < 0 || p->method > 3)
      return fail(w, HT_EINVAL, "radiator air: method = %d: expected 0 (constant eps on the node), 1 (e-NTU), 2 (Nusselt) or 3 (constant eps on the coolant inlet)", p->method);
    if (!(p->ram_loss >= 0 && p->ram_loss <= 1)) return fail(w, HT_EINVAL, "radiator air: ram_loss = %g: expected 0 <= ram_loss <= 1 (1 - k_ram)", p->ram_loss);
    AirDef a{n, r, *p, th_air_params{p->k_v_m_per_rad, p->rho_kgm3, p->A_front_m2, p->ram_loss}, {}};
    th_radiator_params_thesis(&a.rad);
    w->m->air.push_back(a);
    return HT_OK;
  });
}

extern "C" int ht_heat_input_add(ht_world* w, ht_node* node, double Q0_W) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (int rc = checkLink(w, "heat input")) return rc;
    const int n = nodeIndex(w, node);
    if (n < 0) return fail(w, HT_EINVAL, "heat input: no such node");
    if (int(w->m->heat_in.size()) >= kMaxHeat) return fail(w, HT_EINVAL, "heat input: at most %d", kMaxHeat);
    if (!std::isfinite(Q0_W)) return fail(w, HT_EINVAL, "heat input: Q0_W is not finite");
    w->m->heat_in.push_back(HeatDef{n, Q0_W});
    addHeatInputChannels(*w->m, int(w->m->heat_in.size()) - 1);
    return HT_OK;
  });
}

extern "C" int ht_heat_input_set_efficiency(ht_world* w, ht_node* node, double eta) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (int rc = checkLink(w, "heat input efficiency")) return rc;
    const int n = nodeIndex(w, node);
    if (n < 0) return fail(w, HT_EINVAL, "heat input efficiency: no such node");
    if (!(eta > 0.0 && eta <= 1.0)) return fail(w, HT_EINVAL, "heat input efficiency: %g is not in (0, 1]", eta);
    bool found = false;
    for (HeatDef& h : w->m->heat_in)
      if (h.node == n) h.eta = eta, found = true;
    if (!found) return fail(w, HT_EINVAL, "heat input efficiency: no heat input on the node");
    return HT_OK;
  });
}

extern "C" int ht_heat_loss_add(ht_world* w, ht_node* node, double Q_W) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (int rc = checkLink(w, "heat loss")) return rc;
    const int n = nodeIndex(w, node);
    if (n < 0) return fail(w, HT_EINVAL, "heat loss: no such node");
    if (!std::isfinite(Q_W)) return fail(w, HT_EINVAL, "heat loss: Q_W is not finite");
    w->m->heat_out.push_back(HeatDef{n, Q_W});
    return HT_OK;
  });
}

extern "C" int ht_heat_loss_set_conductance(ht_world* w, ht_node* node, double UA_WK) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (int rc = checkLink(w, "heat loss conductance")) return rc;
    const int n = nodeIndex(w, node);
    if (n < 0) return fail(w, HT_EINVAL, "heat loss conductance: no such node");
    if (!(UA_WK >= 0.0 && std::isfinite(UA_WK)))
      return fail(w, HT_EINVAL, "heat loss conductance: UA = %g W/K: expected >= 0", UA_WK);
    bool found = false;
    for (HeatDef& h : w->m->heat_out)
      if (h.node == n) h.UA_WK = UA_WK, found = true;
    if (!found) return fail(w, HT_EINVAL, "heat loss conductance: no heat loss on the node");
    return HT_OK;
  });
}

extern "C" int ht_controller_add(ht_world* w, const ht_controller_params* p, const ht_io* io) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (int rc = checkLink(w, "controller")) return rc;
    if (w->m->has_controller) return fail(w, HT_ESTATE, "controller: the world has one already");
    if (!p || !(p->period_s > 0)) return fail(w, HT_EINVAL, "controller: period_s must be > 0");
    if (!(p->T_ref_period_s > 0)) return fail(w, HT_EINVAL, "controller: T_ref_period_s must be > 0");
    if (p->u_max_V < p->u_min_fan_V || p->u_max_V < p->u_min_pump_V)
      return fail(w, HT_EINVAL, "controller: u_max_V = %g is below a command floor (u_min_fan_V = %g, u_min_pump_V = %g)",
                  p->u_max_V, p->u_min_fan_V, p->u_min_pump_V);
    if (p->int_max < p->int_min)
      return fail(w, HT_EINVAL, "controller: int_min = %g is above int_max = %g (the integrator's saturation)", p->int_min, p->int_max);
    if (!(p->u_full_V >= 0)) return fail(w, HT_EINVAL, "controller: u_full_V = %g: expected >= 0", p->u_full_V);
    ht_controller law;  // the built-in law is made at init, with the schedules
    if (int rc = ht_controller_create(p, nullptr, &law))
      return fail(w, rc, "controller: the parameters make no control law (period_s, T_ref_period_s and, for poppet valves, pwm_freq_Hz must be > 0)");
    ht_controller_free(&law);
    w->m->ctrl = *p;
    w->m->params_period_s = p->period_s;
    if (!(w->m->ctrl.u_full_V > 0)) w->m->ctrl.u_full_V = 10.0;
    w->m->has_controller = true;
    w->m->law_owned = true;
    if (io && io->ops) {
      w->io = *io;
      w->io_sim = false;
    }
    return HT_OK;
  });
}

extern "C" int ht_world_set_controller(ht_world* w, const ht_controller* c) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (int rc = checkLink(w, "controller")) return rc;
    if (!c || !c->ops || !(c->ops->step || c->ops->step_vector) || !c->ops->state_size)
      return fail(w, HT_EINVAL, "ht_world_set_controller: the controller needs state_size and step (or step_vector)");
    if (!c->ops->next_event != !c->ops->event)
      return fail(w, HT_EINVAL, "ht_world_set_controller: next_event and event go together");
    if (c->ops->step_vector && c->ops->next_event)
      return fail(w, HT_EINVAL, "ht_world_set_controller: a law on the sensor and actuator vectors (step_vector) has no next_event/event");
    const double h = ht_controller_period(c);
    if (!(h >= 0 && std::isfinite(h)))
      return fail(w, HT_EINVAL, "ht_world_set_controller: the law's period_s = %g: expected > 0 (or 0: the controller's)", h);
    if (!w->m->has_controller) {
      if (!(h > 0))
        return fail(w, HT_ESTATE, "ht_world_set_controller: the law gives no period: add the controller (ht_controller_add) first");
      // a controller of default parameters on the simulated plant: the law's
      // period, servo valves, 10 V commands (the built-in law never runs)
      ht_controller_params p{};
      p.mode = HT_CONTROL_PID;
      p.valve = HT_VALVE_SERVO;
      p.period_s = h;
      p.T_ref_period_s = 1.0;
      p.u_max_V = 10.0;
      p.u_full_V = 10.0;
      if (int rc = ht_controller_add(w, &p, nullptr)) return rc;
    }
    w->m->ctrl.period_s = h > 0 ? h : w->m->params_period_s;
    w->m->law = *c;
    w->m->law_owned = false;
    w->m->law_required.clear();
    return HT_OK;
  });
}

extern "C" int ht_world_adopt_controller_(ht_world* w, ht_controller* c) {
  const int rc = ht_world_set_controller(w, c);
  if (rc == HT_OK) {
    w->m->law_owned = true;
    std::memset(c, 0, sizeof *c);
  }
  return rc;
}

extern "C" void ht_world_require_law_(ht_world* w, const char* what) {
  if (w && !w->initialized && what) w->m->law_required = what;
}

extern "C" int ht_world_fail_(ht_world* w, int code, const char* msg) {
  return w ? fail(w, code, "%s", msg ? msg : "") : code;
}

extern "C" int ht_world_schedule(ht_world* w, const char* input, double t_s, double value) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (!w) return HT_EINVAL;
    // the schedules are part of the model, shared by every world made like
    // this one: a compiled model does not change
    if (w->initialized)
      return fail(w, HT_ESTATE, "schedule %s: the world is initialized (its model is compiled and shared); add steps before ht_world_init", input ? input : "");
    const int i = input ? ht_input_index(input) : -1;
    if (i < 0) return fail(w, HT_ENOTFOUND, "schedule: unknown input '%s' (expected Q_in_W, v_ram_ms, T_amb_K, u_fan_V or u_pump_V)", input ? input : "");
    ht_schedule& s = w->m->sched[i];
    if (!std::isfinite(t_s) || !std::isfinite(value) || t_s < 0) return fail(w, HT_EINVAL, "schedule %s: t_s and value must be finite, t_s >= 0", input);
    if (s.n > 0 && t_s < s.step[s.n - 1].t_s) return fail(w, HT_EINVAL, "schedule %s: step at %g s is before the previous one", input, t_s);
    if (s.n >= HT_MAX_STEPS) return fail(w, HT_EINVAL, "schedule %s: at most %d steps", input, HT_MAX_STEPS);
    s.step[s.n++] = ht_step{t_s, value};
    if (i == HT_IN_T_AMB && t_s == 0) w->m->T_amb0_K = value;
    return HT_OK;
  });
}

static bool inputsJumped(const ht_world* w, const PlantInputs& a, const PlantInputs& b);
static void setAnchor(ht_world* w, bool fresh);

// The state the world is at now (CVODE path: u and z current, time in w->d.t).
static const State& currentState(const ht_world* w) { return w->integ ? w->integ->getState() : w->state; }
static State& updCurrentState(ht_world* w) { return w->integ ? w->integ->updAdvancedState() : w->state; }
static const ht_io* controlIo(const ht_world* w) { return w->io_sim ? nullptr : &w->io; }

// Commands written from outside into an external world: the thesis struct *a,
// or (u not NULL) the actuator vector, of which the held struct's bound
// fields follow.
static int writeExternal(ht_world* w, const char* who, const ht_actuators* a, const double* u) {
  const Model& m = *w->m;
  if (!m.has_controller || m.ctrl.mode != HT_CONTROL_EXTERNAL)
    return fail(w, HT_ESTATE, "%s: the world's controller is not external", who);
  ht_actuators act;
  std::vector<double> uv;
  if (u) {
    uv.resize(m.actuators.size());
    for (size_t id = 0; id < uv.size(); ++id) uv[id] = heldActuator(m, int(id), u[id]);
    act = w->initialized ? getMemory(m, currentState(w)).act : m.external0;
    bindActuators(m, uv.data(), &act);
  } else {
    act = *a;
    ht_actuators_clamp(&act, m.ctrl.u_full_V);
  }
  if (!w->initialized) {  // the commands at t = 0: the last write's fields hold
    w->m->external0 = act;
    if (u) w->m->external0_u = uv;
    w->m->external0_vector_last = u != nullptr;
    return HT_OK;
  }
  // applied at once: the held inputs of the current state change now, and the
  // integrator restarts if they jumped; a copy replays the write
  if (!w->replaying) {
    ReplayEntry e;
    e.t = w->d.t;
    e.actuators = true;
    e.act = act;
    e.u = uv;
    w->replay_log.push_back(std::move(e));
  }
  State& s = updCurrentState(w);
  const PlantInputs before = getInputs(m, s);
  updMemory(m, s).act = act;
  if (w->io_sim) {
    if (u)
      writeActuators(m, s, w->d.t, uv.data());
    else
      simWrite(m, s, w->d.t, &act);
  } else if (w->io.ops && w->io.ops->write_actuators) {
    w->io.ops->write_actuators(w->io.content, w->d.t, &act);
  }
  const bool jumped = inputsJumped(w, before, getInputs(m, s));
  // a long log (commands written every period that never jump, as a
  // virtual bench does) is cut by a restart: a copy replays at most this many
  const bool cut = w->cv && !w->replaying && w->replay_log.size() >= kMaxReplayLog;
  if (jumped || cut) {
    ++w->d.reinits;
    if (w->cv) ht_cv_reinit(w->cv, w->d.t, w->d.y.data());
    if (w->integ) w->integ->reinitialize(Stage::Dynamics, false);
    if (w->cv && !w->replaying && (cut || w->d.t - w->anchor->d.t >= kAnchorGapS)) setAnchor(w, false);
  }
  w->sig_dirty = true;
  return HT_OK;
}

extern "C" int ht_world_set_environment(ht_world* w, const char* input, double value) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (!w) return HT_EINVAL;
    const int i = input ? ht_input_index(input) : -1;
    if (i != HT_IN_T_AMB && i != HT_IN_V_RAM)
      return fail(w, HT_ENOTFOUND, "ht_world_set_environment: '%s': expected T_amb_K or v_ram_ms", input ? input : "");
    if (!w->initialized)
      return fail(w, HT_ESTATE, "ht_world_set_environment: before ht_world_init the environment is the model's (ht_world_schedule)");
    if (!std::isfinite(value) || (i == HT_IN_T_AMB && !(value > 0)))
      return fail(w, HT_EINVAL, "ht_world_set_environment: %s = %g: expected a finite value%s", input, value,
                  i == HT_IN_T_AMB ? " > 0 K" : "");
    const Model& m = *w->m;
    if (!w->replaying) {  // a copy replays it
      ReplayEntry e;
      e.t = w->d.t;
      e.env = i;
      e.env_value = value;
      w->replay_log.push_back(std::move(e));
    }
    State& s = updCurrentState(w);
    const PlantInputs before = getInputs(m, s);
    PlantInputs& in = updInputs(m, s);
    if (i == HT_IN_T_AMB) {
      in.T_amb_K = value;
      in.T_amb_held = 1;
    } else {
      in.v_ram_ms = value;
      in.v_ram_held = 1;
    }
    const bool cut = w->cv && !w->replaying && w->replay_log.size() >= kMaxReplayLog;
    if (inputsJumped(w, before, getInputs(m, s)) || cut) {
      ++w->d.reinits;
      if (w->cv) ht_cv_reinit(w->cv, w->d.t, w->d.y.data());
      if (w->integ) w->integ->reinitialize(Stage::Dynamics, false);
      if (w->cv && !w->replaying && (cut || w->d.t - w->anchor->d.t >= kAnchorGapS)) setAnchor(w, false);
    }
    w->sig_dirty = true;
    return HT_OK;
  });
}

extern "C" int ht_world_set_actuators(ht_world* w, const ht_actuators* a) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (!w || !a) return HT_EINVAL;
    return writeExternal(w, "ht_world_set_actuators", a, nullptr);
  });
}

extern "C" int ht_world_write_actuators(ht_world* w, const double* u, int n) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (!w || !u) return HT_EINVAL;
    if (n != int(w->m->actuators.size()))
      return fail(w, HT_EINVAL, "ht_world_write_actuators: %d commands for %d actuators", n, int(w->m->actuators.size()));
    return writeExternal(w, "ht_world_write_actuators", nullptr, u);
  });
}

extern "C" int ht_world_get_sensors(const ht_world* w, ht_sensors* s) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (!w || !s) return HT_EINVAL;
    if (!w->initialized) return HT_ESTATE;
    simSensors(*w->m, currentState(w), w->d.t, s);
    return HT_OK;
  });
}

extern "C" int ht_world_read_sensors(const ht_world* w, double* y, int n) {
  if (!w || !y || n != int(w->m->sensors.size())) return HT_EINVAL;
  if (!w->initialized) return HT_ESTATE;
  readSensors(*w->m, currentState(w), y);
  return HT_OK;
}

extern "C" double ht_world_sensor(const ht_world* w, int id) {
  if (!w || !w->initialized || id < 0 || id >= int(w->m->sensors.size())) return NAN;
  return readSensor(*w->m, currentState(w), id);
}

extern "C" int ht_world_read_actuators(const ht_world* w, double* u, int n) {
  if (!w || !u || n != int(w->m->actuators.size())) return HT_EINVAL;
  if (!w->initialized) return HT_ESTATE;
  readActuators(*w->m, currentState(w), u);
  return HT_OK;
}

extern "C" int ht_world_initial_actuators(const ht_world* w, double* u, int n) {
  if (!w || !u || n != int(w->m->actuators.size())) return HT_EINVAL;
  ht::inputsActuators(*w->m, ht::initialInputs(*w->m), u);
  return HT_OK;
}

// ---- initialization ---------------------------------------------------------

static void layout(Model* m) {
  int z = 0;
  for (CircuitDef& c : m->circuits) {
    c.z_p = z++;
    c.z_x = (!c.is_poppet && c.p.tau_valve_s > 0) ? z++ : -1;
    if (c.is_poppet) {
      c.z_s[0] = z++;
      c.z_s[1] = z++;
    }
    if (c.electro) {
      c.z_i = z++;
      c.z_xs = z++;
      c.z_vs = z++;
    }
  }
  for (CoolantDef& c : m->coolant) c.z_w = c.p.thermostat ? z++ : -1;
  for (NodeDef& n : m->nodes) n.z_T = z++;
  for (NodeDef& n : m->nodes) n.z_Ts = n.tau_sensor_s > 0 ? z++ : -1;
  m->z_E_in = z++;
  m->z_E_air = z++;
  m->z_E_out = z++;
  m->z_E_hyd = z++;
  m->nz = z;
}

static double storedHeat(const Model& m, const Vector& z) {
  double E = 0;
  for (const NodeDef& n : m.nodes) E += n.C_JK * z[n.z_T];
  return E;
}

// The built-in law of the controller parameters with the world's schedules.
static int makeBuiltinLaw(ht_world* w) {
  Model& m = *w->m;
  const ht_schedule* S = m.sched;
  ht_controller_schedules sc = {};
  sc.n_Q_in = S[HT_IN_Q_IN].n;
  sc.Q_in = S[HT_IN_Q_IN].step;
  sc.n_u_fan = S[HT_IN_U_FAN].n;
  sc.u_fan = S[HT_IN_U_FAN].step;
  sc.n_u_pump = S[HT_IN_U_PUMP].n;
  sc.u_pump = S[HT_IN_U_PUMP].step;
  sc.Q_in0_W = m.heat_in.empty() ? 0.0 : m.heat_in[0].Q_W;
  if (int rc = ht_controller_create(&m.ctrl, &sc, &m.law))
    return fail(w, rc, "ht_world_init: the controller parameters make no control law");
  return HT_OK;
}

// Names and absolute tolerances of the components of y = [q, u, z].
static void nameStates(Model& m) {
  const State& st = m.s0;
  const int nq = st.getNQ(), nu = st.getNU(), ny = st.getNY();
  const int z0 = nq + nu;
  m.ynames.assign(ny, "?");
  m.atol.assign(ny, 1.0);
  auto name = [&](int i, const std::string& n, double atol) {
    m.ynames[i] = n;
    m.atol[i] = atol;
  };
  for (const RotorDef& r : m.rotors) {
    name(r.bodies.q_motor, "angle of rotor " + r.name, 1e-2);
    name(nq + r.bodies.u_motor, "speed of rotor " + r.name, 1e-3);
    if (r.bodies.u_hub >= 0) {
      name(r.bodies.q_hub, "angle of the hub of " + r.name, 1e-6);
      name(nq + r.bodies.u_hub, "speed of the hub of " + r.name, 1e-3);
    }
  }
  for (const CircuitDef& c : m.circuits) {
    for (int j = 0; j < 2; ++j)
      if (c.z_s[j] >= 0) name(z0 + c.z_s[j], "opening of poppet " + std::to_string(j + 1) + " of circuit " + c.name, 1e-6);
    if (c.electro) {
      name(z0 + c.z_i, "solenoid current of circuit " + c.name, 1e-6);
      name(z0 + c.z_xs, "spool of circuit " + c.name, 1e-9);
      name(z0 + c.z_vs, "spool velocity of circuit " + c.name, 1e-7);
    }
    name(z0 + c.z_p, "load pressure of circuit " + c.name, 10.0);
    if (c.z_x >= 0) name(z0 + c.z_x, "spool of circuit " + c.name, 1e-9);
  }
  for (const CoolantDef& c : m.coolant)
    if (c.z_w >= 0) name(z0 + c.z_w, "thermostat wax temperature", 1e-5);
  for (const NodeDef& n : m.nodes) name(z0 + n.z_T, "temperature of node " + n.name, 1e-5);
  for (const NodeDef& n : m.nodes)
    if (n.z_Ts >= 0) name(z0 + n.z_Ts, "sensed temperature of node " + n.name, 1e-5);
  const char* enames[4] = {"E_in", "E_air", "E_out", "E_hyd"};
  const int eidx[4] = {m.z_E_in, m.z_E_air, m.z_E_out, m.z_E_hyd};
  for (int i = 0; i < 4; ++i) name(z0 + eidx[i], std::string("energy integral ") + enames[i], 1.0);
  for (double& a : m.atol) a *= m.opts.atol_scale;
}

namespace ht {

void attachModel(Model& m, MultibodySystem& sys, SimbodyMatterSubsystem& matter, GeneralForceSubsystem& forces) {
  layout(&m);
  m.plant = std::make_unique<PlantSubsystem>(sys, &m);
  std::vector<RotorLoad> loads;
  std::vector<MotorDrive> drives;
  for (RotorDef& r : m.rotors) {
    if (!r.external) r.bodies = addRotor(matter, r.p.J_kgm2, r.p.k_hub_Nm_rad > 0, r.p.J_hub_kgm2);
    // a program's shaft: its own parts join drive and load (no hub of ours)
    loads.push_back(RotorLoad{-1, -1, -1, -1, r.p.B_Nms_rad, r.p.T_load_Nm, r.external ? 0.0 : r.p.k_hub_Nm_rad,
                              r.external ? 0.0 : r.p.c_hub_Nms_rad, r.p.K_quad_Nms2});
  }
  for (const CircuitDef& c : m.circuits) drives.push_back(MotorDrive{c.rotor, c.z_p, c.motor});
  m.coupling = new RotorCoupling(&m.plant->guts(), loads, drives);
  Force::Custom(forces, m.coupling);
  m.handler = new ControllerHandler(&m, m.period());
  sys.addEventHandler(m.handler);  // adopted by the system
}

void resolveModel(Model& m, const SimbodyMatterSubsystem& matter, State& s) {
  m.plant->guts().setZWeights(s);
  for (size_t i = 0; i < m.rotors.size(); ++i) {
    RotorDef& r = m.rotors[i];
    if (r.external) {
      const MobilizedBody& b = matter.getMobilizedBody(r.ext_body);
      r.bodies.u_motor = int(b.getFirstUIndex(s)) + r.ext_u;
      r.bodies.q_motor = int(b.getFirstQIndex(s)) + r.ext_u;
      r.bodies.u_hub = r.bodies.q_hub = -1;
      if (r.ext_load_body.isValid()) {
        const MobilizedBody& l = matter.getMobilizedBody(r.ext_load_body);
        const int ul = int(l.getFirstUIndex(s)) + r.ext_load_u;
        if (ul != r.bodies.u_motor) {
          r.bodies.u_hub = ul;
          r.bodies.q_hub = int(l.getFirstQIndex(s)) + r.ext_load_u;
        }
      }
    } else {
      resolveRotorIndices(matter, s, r.bodies);
    }
    RotorLoad& L = m.coupling->rotors()[i];
    L.u_motor = r.bodies.u_motor;
    L.u_hub = r.bodies.u_hub;
    L.q_motor = r.bodies.q_motor;
    L.q_hub = r.bodies.q_hub;
    s.updU()[r.bodies.u_motor] = r.p.omega0_rad_s;
    if (r.bodies.u_hub >= 0) s.updU()[r.bodies.u_hub] = r.p.omega0_rad_s;
  }
  m.band = m.has_controller && m.ctrl.valve == HT_VALVE_POPPET && m.fan_circuit >= 0 &&
           m.circuits[m.fan_circuit].is_poppet && m.fan_rotor >= 0 && m.ctrl.pwm_freq_Hz > 0;
  m.sigdefs.clear();
  defineSignals(&m);
  bindThesis(m);
  if (m.external0_vector_last) {  // the vector written last before init: the held struct's bound fields follow
    std::vector<double> u(m.actuators.size());
    readActuators(m, s, u.data());
    bindActuators(m, u.data(), &updMemory(m, s).act);
  }
  m.nq = s.getNQ();
  m.nu = s.getNU();
  m.nzs = s.getNZ();
  m.rhs_needs_q = false;
  for (const RotorDef& r : m.rotors)
    if (r.bodies.u_hub >= 0 || r.external) m.rhs_needs_q = true;
  m.stored0_J = storedHeat(m, m.plant->guts().plantZ(s));
}

}  // namespace ht

// Compiles the model on a system of its own: layout, Simbody system, initial
// state, names.
int ht::prepareLaw(ht_world* w) {
  Model& m = *w->m;
  if (m.has_controller && m.law_owned && !m.law.ops) return makeBuiltinLaw(w);
  return HT_OK;
}

static int compileModel(ht_world* w) {
  Model& m = *w->m;
  if (int rc = prepareLaw(w)) return rc;
  try {
    m.sys = std::make_unique<MultibodySystem>();
    m.matter = std::make_unique<SimbodyMatterSubsystem>(*m.sys);
    m.forces = std::make_unique<GeneralForceSubsystem>(*m.sys);
    attachModel(m, *m.sys, *m.matter, *m.forces);
    m.s0 = m.sys->realizeTopology();
    m.sys->realizeModel(m.s0);
    resolveModel(m, *m.matter, m.s0);
    m.sys->realize(m.s0, Stage::Acceleration);
  } catch (const std::exception& e) {
    return fail(w, HT_EINVAL, "ht_world_init: Simbody: %s", e.what());
  }
  // the operator right-hand side takes the plant's z as all of y's z
  if (m.s0.getZStart(m.plant->getMySubsystemIndex()) != 0 || m.s0.getNZ() != m.nz)
    return fail(w, HT_ESTATE, "ht_world_init: the plant subsystem's z is not all of the system's z");
  nameStates(m);
  return HT_OK;
}

static int rhsCvode(double t, const double* y, double* ydot, void* user);
static bool handleStop(ht_world* w, State& s, bool is_sample);

// A new CVODE for the world at (d.t, d.y), as at t = 0.
static int freshCvode(ht_world* w) {
  const Model& m = *w->m;
  ht_cv_free(&w->cv);
  char err[512] = "";
  w->cv = ht_cv_create(int(w->d.y.size()), w->d.t, w->d.y.data(), rhsCvode, w, m.opts.rtol, m.atol.data(), err, sizeof err);
  if (!w->cv) return fail(w, HT_ESOLVER, "%s", err);
  if (m.opts.max_step_s > 0) ht_cv_set_max_step(w->cv, m.opts.max_step_s);
  if (m.opts.jac_every_steps > 0) ht_cv_set_jac_every(w->cv, m.opts.jac_every_steps);
  return HT_OK;
}

// Makes the world's present the start of its CVODE history (a copy replays
// from here).  The e_ss ring is not kept: it does not steer the run, and the
// copy takes the source's.
static void setAnchor(ht_world* w, bool fresh) {
  const Model& m = *w->m;
  auto a = std::make_shared<Anchor>();
  a->state_time = w->state.getTime();
  a->Y = w->state.getY();
  a->inputs = getInputs(m, w->state);
  a->memory = getMemory(m, w->state);
  std::vector<float> ring;
  ring.swap(w->d.err_ring);  // not copied: it does not steer the run
  a->d = w->d;
  ring.swap(w->d.err_ring);
  a->fresh = fresh;
  w->anchor = std::move(a);
  w->replay_log.clear();
}

// Starts a run on the world's (compiled) model: the state at t = 0, the first
// sample there, and the integrator.
static int startData(ht_world* w) {
  const Model& m = *w->m;
  w->state = m.s0;
  w->d.t = 0;
  w->d.k = 0;
  ++w->d_epoch;
  w->sig.assign(m.sigdefs.size(), 0.0);
  handleStop(w, w->state, true);  // the first sample at t = 0 (and the first PWM period's start)
  if (w->d.law_rc)
    return fail(w, HT_ESTATE, "ht_world_init: the controller '%s' failed at its first sample (code %d)",
                m.law.ops && m.law.ops->name ? m.law.ops->name : "?", w->d.law_rc);
  m.sys->realize(w->state, Stage::Acceleration);
  w->tau.resize(m.nu);
  w->udot.resize(m.nu);
  m.matter->realizeArticulatedBodyInertias(w->state);
  const int ny = w->state.getNY();
  w->d.y.assign(ny, 0.0);
  const Vector& Y = w->state.getY();
  for (int i = 0; i < ny; ++i) w->d.y[i] = Y[i];
  try {
    if (m.opts.integrator == HT_INTEGRATOR_CVODE) {
      if (int rc = freshCvode(w)) return rc;
    } else {
      if (m.opts.integrator == HT_INTEGRATOR_RKM)
        w->integ = std::make_unique<RungeKuttaMersonIntegrator>(*m.sys);
      else
        w->integ = std::make_unique<CPodesIntegrator>(*m.sys, CPodes::BDF, CPodes::Newton);
      w->integ->setAccuracy(m.opts.rtol);
      if (m.opts.max_step_s > 0) w->integ->setMaximumStepSize(m.opts.max_step_s);
      w->integ->setReturnEveryInternalStep(false);
      w->integ->initialize(w->state);
    }
  } catch (const std::exception& e) {
    return fail(w, HT_ESOLVER, "ht_world_init: integrator: %s", e.what());
  }
  w->initialized = true;
  w->replay_log.clear();
  if (w->cv) setAnchor(w, true);  // CVODE's history starts here
  return HT_OK;
}

extern "C" int ht_world_init(ht_world* w, const ht_run_options* opts) {
  if (!w) return HT_EINVAL;
  if (w->initialized) return fail(w, HT_ESTATE, "ht_world_init: already initialized");
  if (w->m->rotors.empty()) return fail(w, HT_EINVAL, "ht_world_init: the world has no rotor");
  if (!w->m->law_required.empty())
    return fail(w, HT_EINVAL, "ht_world_init: the scenario names %s, a model-based law the bench builder does not make: build it with ht_scenario_build (hydrotherm_control.h), which designs it, or hand in a law with ht_world_set_controller",
                w->m->law_required.c_str());
  if (w->m->has_controller && w->m->law.ops && w->m->law.ops->step_vector && !w->io_sim)
    return fail(w, HT_EINVAL, "ht_world_init: the law '%s' reads the sensor vector of the simulated plant; the controller's I/O is a bench backend (which speaks ht_sensors: give the law a step)",
                w->m->law.ops->name ? w->m->law.ops->name : "?");
  if (opts) w->m->opts = *opts;
  if (!(w->m->opts.rtol > 0) || !(w->m->opts.atol_scale > 0))
    return fail(w, HT_EINVAL, "ht_world_init: rtol and atol_scale must be > 0");
  try {
    if (int rc = compileModel(w)) return rc;
    return startData(w);
  } catch (const std::exception& e) {
    return fail(w, HT_ENOMEM, "ht_world_init: %s", e.what());
  }
}

extern "C" ht_world* ht_world_create_like(const ht_world* src) {
  if (!src || !src->initialized) return nullptr;
  try {
    ht_world* w = new ht_world();
    w->m = src->m;
    if (startData(w)) {
      delete w;
      return nullptr;
    }
    return w;
  } catch (...) {
    return nullptr;
  }
}

const char* RunData::firstDifference(const RunData& o) const {
  auto same = [](const auto& p, const auto& q) -> bool {
    using T = std::decay_t<decltype(p)>;
    if constexpr (std::is_arithmetic_v<T>) {
      return std::memcmp(&p, &q, sizeof p) == 0;
    } else {
      return p.size() == q.size() && (p.empty() || std::memcmp(p.data(), q.data(), sizeof p[0] * p.size()) == 0);
    }
  };
#define HT_RUN_DATA_COMPARE(type, name, init) \
  if (!same(name, o.name)) return #name;
  HT_RUN_DATA_FIELDS(HT_RUN_DATA_COMPARE)
#undef HT_RUN_DATA_COMPARE
  return nullptr;
}

// Rebuilds src's CVODE history in dst: dst starts from src's anchor and runs
// through the same stops (the samples and the law's edges come by
// themselves; the other stops and the commands written from outside are in
// src's replay log).  dst's data then is src's, and its CVODE has taken the
// same steps, so both continue bit for bit alike.
static int replayInto(ht_world* dst, const ht_world* src) {
  const Anchor& a = *src->anchor;
  const Model& m = *dst->m;
  State& s = dst->state;  // the same model's State: its variables are set, its cache follows
  s.setTime(a.state_time);
  s.updY() = a.Y;
  updInputs(m, s) = a.inputs;
  updMemory(m, s) = a.memory;
  dst->d = a.d;
  ++dst->d_epoch;
  if (a.fresh) {
    if (int rc = freshCvode(dst)) return rc;
  } else {
    ht_cv_reinit(dst->cv, dst->d.t, dst->d.y.data());
  }
  dst->restart = false;
  dst->replaying = true;
  int rc = HT_OK;
  for (const ReplayEntry& e : src->replay_log) {
    if (e.t > dst->d.t && (rc = ht_world_run(dst, e.t, nullptr, nullptr))) break;
    if (e.actuators && (rc = e.u.empty() ? ht_world_set_actuators(dst, &e.act)
                                         : ht_world_write_actuators(dst, e.u.data(), int(e.u.size()))))
      break;
    if (e.env >= 0 && (rc = ht_world_set_environment(dst, e.env == HT_IN_T_AMB ? "T_amb_K" : "v_ram_ms", e.env_value)))
      break;
  }
  if (!rc && src->d.t > dst->d.t) rc = ht_world_run(dst, src->d.t, nullptr, nullptr);
  dst->replaying = false;
  if (rc) return rc;
  if (dst->d.k != src->d.k || dst->d.t != src->d.t || dst->d.y != src->d.y)
    return fail(dst, HT_ESTATE, "ht_world_copy: the replay from t = %.9g s reached t = %.9g s (sample %ld), not the source's t = %.9g s (sample %ld)",
                a.d.t, dst->d.t, dst->d.k, src->d.t, src->d.k);
  // the counters: dst's solver took the steps since the anchor; the ones
  // before it are src's
  ht_cv_stats cs, cd;
  ht_cv_get_stats(src->cv, &cs);
  ht_cv_get_stats(dst->cv, &cd);
  ht_cv_stats add = {cs.steps - cd.steps, cs.rhs_evals - cd.rhs_evals, cs.rhs_evals_jac - cd.rhs_evals_jac,
                     cs.jac_evals - cd.jac_evals, cs.err_test_fails - cd.err_test_fails,
                     cs.nonlin_fails - cd.nonlin_fails, cs.nonlin_iters - cd.nonlin_iters, 0, 0.0};
  ht_cv_add_counters(dst->cv, &add);
  return HT_OK;
}

extern "C" int ht_world_copy(ht_world* dst, const ht_world* src) {
  if (!dst || !src) return HT_EINVAL;
  if (!src->initialized || !dst->initialized) return fail(dst, HT_ESTATE, "ht_world_copy: both worlds must be initialized");
  if (dst->m != src->m) return fail(dst, HT_EINVAL, "ht_world_copy: the worlds do not share a model (make one with ht_world_create_like)");
  if (dst == src) return HT_OK;
  if (bool(dst->cv) != bool(src->cv)) return fail(dst, HT_EINVAL, "ht_world_copy: the worlds use different integrators");
  try {
    // CVODE on the simulated plant: the history is rebuilt by a replay, and
    // dst continues exactly as src does.  Otherwise (Simbody's integrators,
    // or a controller whose I/O is not this world's plant and cannot be
    // replayed) dst restarts its integrator from the copied state.  Either
    // way src is only read.
    const bool replay = src->cv && src->anchor && src->io_sim && dst->io_sim;
    if (replay)
      if (int rc = replayInto(dst, src)) return rc;
    dst->state = currentState(src);
    dst->d = src->d;
    ++dst->d_epoch;
    dst->sig_dirty = true;
    if (replay) {
      dst->anchor = src->anchor;
      dst->replay_log = src->replay_log;
      dst->restart = false;
    } else {
      if (dst->integ) dst->integ->initialize(dst->state);
      dst->restart = true;
      if (dst->cv) setAnchor(dst, false);  // dst's history starts at its restart
    }
  } catch (const std::exception& e) {
    return fail(dst, HT_ENOMEM, "ht_world_copy: %s", e.what());
  }
  return HT_OK;
}

extern "C" int ht_world_data_diff_(const ht_world* a, const ht_world* b, char* what, size_t n) {
  if (!a || !b || !a->initialized || !b->initialized) return HT_EINVAL;
  auto say = [&](const char* s) {
    if (what && n) std::snprintf(what, n, "%s", s);
    return 1;
  };
  if (const char* f = a->d.firstDifference(b->d)) return say(f);
  const State& sa = currentState(a);
  const State& sb = currentState(b);
  if (sa.getNY() != sb.getNY()) return say("state size");
  for (int i = 0; i < sa.getNY(); ++i)
    if (std::memcmp(&sa.getY()[i], &sb.getY()[i], sizeof(double)) != 0) return say("State y");
  const Model& m = *a->m;
  if (std::memcmp(&getInputs(m, sa), &getInputs(m, sb), sizeof(PlantInputs)) != 0) return say("held inputs");
  const int ns = ht_world_signal_count(a);
  for (int i = 0; i < ns; ++i) {
    const double x = ht_world_signal(a, i), y = ht_world_signal(b, i);
    if (std::memcmp(&x, &y, sizeof x) != 0) return say(ht_world_signal_name(a, i));
  }
  ht_stats s1, s2;
  ht_world_get_stats(a, &s1);
  ht_world_get_stats(b, &s2);
  if (std::memcmp(&s1, &s2, sizeof s1) != 0) return say("solver counters");
  ht_metrics m1, m2;
  std::memset(&m1, 0, sizeof m1);
  std::memset(&m2, 0, sizeof m2);
  ht_world_get_metrics(a, &m1);
  ht_world_get_metrics(b, &m2);
  if (std::memcmp(&m1, &m2, sizeof m1) != 0) return say("metrics");
  if (what && n) what[0] = '\0';
  return 0;
}

// ---- the right-hand side through Simbody ----------------------------------------

// The lean call pattern: between samples the plant's right-hand side does not
// depend on time (inputs are held), and the rotor angles enter it only through
// a compliant hub.  So the time and (for rigid rotors) the angles are written at
// samples only, and an evaluation writes u and z, which leaves Simbody's Time
// and Position stages valid: realize(Acceleration) then starts at Velocity.
static int rhsRealize(ht_world* w, const double* y, double* ydot) {
  const Model& m = *w->m;
  State& s = w->state;
  const int nq = m.nq, nu = m.nu, nz = m.nzs;
  if (m.rhs_needs_q) {
    Vector& Q = s.updQ();
    for (int i = 0; i < nq; ++i) Q[i] = y[i];
  }
  Vector& U = s.updU();
  for (int i = 0; i < nu; ++i) U[i] = y[nq + i];
  Vector& Z = s.updZ();
  for (int i = 0; i < nz; ++i) Z[i] = y[nq + nu + i];
  try {
    m.sys->realize(s, Stage::Acceleration);
  } catch (const std::exception&) {
    return -1;
  }
  const Vector& QD = s.getQDot();
  const Vector& UD = s.getUDot();
  const Vector& ZD = s.getZDot();
  for (int i = 0; i < nq; ++i) ydot[i] = QD[i];
  for (int i = 0; i < nu; ++i) ydot[nq + i] = UD[i];
  for (int i = 0; i < nz; ++i) ydot[nq + nu + i] = ZD[i];
  return 0;
}

// The operator path: nothing is written into the State, so no stage is
// invalidated.  The coupling element's torques come from the same C code as
// its calcForce, Simbody's M^-1 operator turns them into accelerations (the
// articulated-body inertias of the rotors do not depend on their angles, so
// the state held at Position stage serves every evaluation), and the plant's
// z rates come from the same function as its realizeAcceleration.  For rotors
// on pins about their own axes there are no velocity-dependent inertial forces,
// so this equals the realize path to rounding (tests/test_plant.c checks it).
static int rhsOperator(ht_world* w, const double* y, double* ydot) {
  const Model& m = *w->m;
  try {
    if (w->state.getSystemStage() < Stage::Position) {  // only if something backed it up
      m.sys->realize(w->state, Stage::Position);
      m.matter->realizeArticulatedBodyInertias(w->state);
    }
    const int nq = m.nq, nu = m.nu;
    const double* q = y;
    const double* u = y + nq;
    const double* z = y + nq + nu;
    double* tau = &w->tau[0];
    for (int i = 0; i < nu; ++i) tau[i] = 0.0;
    m.coupling->addMobilityForces(q, u, z, tau);
    m.matter->multiplyByMInv(w->state, w->tau, w->udot);
    m.plant->guts().rates(u, z, getInputs(m, w->state), ydot + nq + nu);
    for (int i = 0; i < nq; ++i) ydot[i] = u[i];  // qdot = u for pins
    for (int i = 0; i < nu; ++i) ydot[nq + i] = w->udot[i];
  } catch (const std::exception&) {
    return -1;  // no exception crosses into CVODE's C frames
  }
  return 0;
}

static int rhsCvode(double t, const double* y, double* ydot, void* user) {
  ht_world* w = static_cast<ht_world*>(user);
  (void)t;  // the plant is autonomous between samples
  return w->m->opts.rhs_path == HT_RHS_REALIZE ? rhsRealize(w, y, ydot) : rhsOperator(w, y, ydot);
}

// ---- the plant as a function, for linearization ---------------------------------

static const char* const k_lin_inputs[HT_LIN_NINPUTS] = {"u_fan_V", "u_pump_V", "Q_in_W", "v_ram_ms", "T_amb_K"};

extern "C" const char* ht_lin_input_name_(int i) { return i >= 0 && i < HT_LIN_NINPUTS ? k_lin_inputs[i] : nullptr; }

extern "C" int ht_world_state_size_(const ht_world* w) { return w && w->initialized ? int(w->d.y.size()) : 0; }

extern "C" const char* ht_world_state_name_(const ht_world* w, int i) {
  return w && i >= 0 && i < int(w->m->ynames.size()) ? w->m->ynames[size_t(i)].c_str() : nullptr;
}

extern "C" int ht_world_get_y_(const ht_world* w, double* y, double* in) {
  if (!w || !w->initialized || !w->cv) return HT_ESTATE;
  for (size_t i = 0; i < w->d.y.size(); ++i) y[i] = w->d.y[i];
  if (in) {
    const Model& m = *w->m;
    const PlantInputs& pi = getInputs(m, w->state);
    in[0] = m.fan_circuit >= 0 ? pi.u_V[m.fan_circuit] : 0.0;
    in[1] = m.pump_circuit >= 0 ? pi.u_V[m.pump_circuit] : 0.0;
    in[2] = m.heat_in.empty() ? 0.0 : pi.Q_in_W[0];
    in[3] = pi.v_ram_ms;
    in[4] = pi.T_amb_K;
  }
  return HT_OK;
}

extern "C" int ht_world_eval_(ht_world* w, const double* y, const double* in, double* ydot, double* sig) {
  if (!w || !w->initialized || !w->cv) return HT_ESTATE;
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    const Model& m = *w->m;
    State s = w->state;  // scratch: the world's own state is not touched
    PlantInputs& pi = updInputs(m, s);
    if (in) {
      if (m.fan_circuit >= 0) pi.u_V[m.fan_circuit] = in[0];
      if (m.pump_circuit >= 0) pi.u_V[m.pump_circuit] = in[1];
      if (!m.heat_in.empty()) pi.Q_in_W[0] = in[2];
      pi.v_ram_ms = in[3];
      pi.T_amb_K = in[4];
    }
    Vector& Q = s.updQ();
    for (int i = 0; i < m.nq; ++i) Q[i] = y[i];
    Vector& U = s.updU();
    for (int i = 0; i < m.nu; ++i) U[i] = y[m.nq + i];
    Vector& Z = s.updZ();
    for (int i = 0; i < m.nzs; ++i) Z[i] = y[m.nq + m.nu + i];
    if (ydot) {
      m.sys->realize(s, Stage::Acceleration);  // the realize path: the same equations as the integrator's
      const Vector& QD = s.getQDot();
      const Vector& UD = s.getUDot();
      const Vector& ZD = s.getZDot();
      for (int i = 0; i < m.nq; ++i) ydot[i] = QD[i];
      for (int i = 0; i < m.nu; ++i) ydot[m.nq + i] = UD[i];
      for (int i = 0; i < m.nzs; ++i) ydot[m.nq + m.nu + i] = ZD[i];
    }
    if (sig) computeSignals(m, s, w->d.t, nullptr, sig, m.sigdefs.size());
    return HT_OK;
  });
}

// ---- running ----------------------------------------------------------------------

static bool inputsJumped(const ht_world* w, const PlantInputs& a, const PlantInputs& b) {
  const Model& m = *w->m;
  for (size_t i = 0; i < m.circuits.size(); ++i)
    if (std::fabs(a.u_V[i] - b.u_V[i]) > m.opts.reinit_du_V) return true;
  for (size_t i = 0; i < m.heat_in.size(); ++i)
    if (a.Q_in_W[i] != b.Q_in_W[i]) return true;
  for (size_t i = 0; i < m.circuits.size(); ++i)
    if (a.pop[i][0] != b.pop[i][0] || a.pop[i][1] != b.pop[i][1]) return true;
  return a.v_ram_ms != b.v_ram_ms || a.T_amb_K != b.T_amb_K;
}

static constexpr double kReversedRadS = 2.0 * M_PI / 60.0;  // 1 rpm backwards

// Entries of the |e| ring a run start reserves at most (4 MB); beyond them
// the ring grows with the time simulated (updateMetrics), never with the
// time asked for.
static constexpr size_t kErrRingStart = size_t(1) << 20;

// Size of the |e| ring for runs up to t_end: the samples of its last quarter
// (at most `cap` entries).
static void sizeErrRing(ht_world* w, double t_end, size_t cap = SIZE_MAX) {
  const double h = w->m->period();
  const double want = std::ceil(0.25 * t_end / h) + 2.0;
  const size_t need = want < double(cap) ? size_t(want) : cap;
  if (w->d.err_ring.size() >= need) return;
  // keep the newest samples in time order
  std::vector<float> r(need, 0.0f);
  const long n = std::min<long>(w->d.err_n, long(w->d.err_ring.size()));
  for (long i = 0; i < n; ++i) {
    const long k = w->d.err_n - n + i;
    r[size_t(k) % need] = w->d.err_ring[size_t(k) % w->d.err_ring.size()];
  }
  w->d.err_ring.swap(r);
}

static void updateMetrics(ht_world* w) {
  const Model& m = *w->m;
  // a rotor driven backwards (by a load torque its motor cannot hold)
  const Vector& u = currentState(w).getU();
  for (const RotorDef& r : m.rotors)
    if (u[r.bodies.u_motor] < -kReversedRadS) w->d.reversed = 1;
  if (!m.has_controller || m.engine_node < 0) return;
  const Vector& z = m.plant->guts().plantZ(currentState(w));
  const double t = w->d.t;
  // the law's reference (NaN: the law has none, and e_ss/e_max are NaN)
  const double T_ref = ht_controller_reference(&m.law, getMemory(m, currentState(w)).x.data(), t);
  const double e = z[m.nodes[m.engine_node].z_T] - T_ref;
  if (std::isnan(T_ref)) w->d.emax = NAN;
  if (!w->d.metrics_started) {
    w->d.metrics_started = true;
    w->d.e0 = e;
  }
  if (w->d.t_reach < 0 && (e * w->d.e0 <= 0 || w->d.e0 == 0)) w->d.t_reach = t;
  if (w->d.t_reach >= 0) w->d.emax = std::max(w->d.emax, std::fabs(e));
  // the ring holds the last quarter; a run stepped past what it was sized for
  // doubles it (a few times in a whole run)
  if (w->d.err_ring.size() < size_t(std::ceil(0.25 * t / m.period())) + 2)
    sizeErrRing(w, std::max(2.0 * t, 4.0 * m.period()));
  w->d.err_ring[size_t(w->d.err_n) % w->d.err_ring.size()] = float(std::fabs(e));
  ++w->d.err_n;
}

static int solverFailure(ht_world* w, double t_target) {
  ht_cv_stats st;
  ht_cv_get_stats(w->cv, &st);
  const int comp = ht_cv_worst_component(w->cv);
  const double tc = ht_cv_current_time(w->cv);
  const std::vector<std::string>& yn = w->m->ynames;
  return fail(w, HT_ESOLVER,
              "CVODE failed at t = %.9g s on the way to %.9g s (last step %.3g s, order %d): %s; "
              "largest local error in y[%d] (%s)",
              tc, t_target, st.last_step, st.last_order, ht_cv_errmsg(w->cv), comp,
              comp >= 0 && comp < int(yn.size()) ? yn[comp].c_str() : "?");
}

// The fan band over each PWM period: the period containing t (a boundary
// belongs to both) rolls the band over when it changes.
static void trackBand(ht_world* w, const State& s) {
  const Model& m = *w->m;
  const RotorBodies& b = m.rotors[m.fan_rotor].bodies;
  const double rpm = s.getU()[b.u_hub >= 0 ? b.u_hub : b.u_motor] * 60.0 / (2.0 * M_PI);
  const long n = long(std::floor(w->d.t * m.ctrl.pwm_freq_Hz + 1e-9));
  auto track = [w, rpm]() {
    if (rpm > w->d.band_max) w->d.band_max = rpm;
    if (rpm < w->d.band_min) w->d.band_min = rpm;
  };
  if (n != w->d.band_n) {
    track();
    if (w->d.band_n >= 0) {
      w->d.band_last_max = w->d.band_max;
      w->d.band_last_min = w->d.band_min;
      w->d.band_have_last = true;
    }
    w->d.band_max = -1e300;
    w->d.band_min = 1e300;
    w->d.band_n = n;
  }
  track();
}

// What happens at a stop at w->d.t, on either integrator's state: the controller
// sample (at samples) or the law's events due (PWM edges), the fan band.
// Returns whether an input jumped (the integrator must restart).
static bool handleStop(ht_world* w, State& s, bool is_sample) {
  const Model& m = *w->m;
  const PlantInputs before = getInputs(m, s);
  if (is_sample) {
    ++w->d.events;
    const int rc = controlSample(m, s, w->d.t, controlIo(w));
    if (rc < 0 && !w->d.law_rc) {  // the run stops after this stop (advance reports it)
      w->d.law_rc = rc;
      w->d.law_t = w->d.t;
    }
  } else {
    controlEvents(m, s, w->d.t, controlIo(w));
  }
  if (m.band) trackBand(w, s);
  w->sig_dirty = true;  // signals are evaluated when someone reads them
  return inputsJumped(w, before, getInputs(m, s));
}

static int advance(ht_world* w, double t_next, bool is_sample) {
  const Model& m = *w->m;
  bool anchor_now = false;  // CVODE restarted here: a new start of its history
  if (w->cv) {
    if (w->restart) {
      ht_cv_reinit(w->cv, w->d.t, w->d.y.data());
      w->restart = false;
      if (!w->replaying) setAnchor(w, false);
    }
    const int rc = ht_cv_advance(w->cv, t_next, w->d.y.data());
    if (rc < 0) return solverFailure(w, t_next);
    // Write u and z only: the state's time and (rigid) angles are not kept in
    // the State on this path (w->d.t and w->d.y hold them), so Simbody's Time and
    // Position stages stay valid for the operator right-hand side.
    State& s = w->state;
    if (m.rhs_needs_q) {
      Vector& Q = s.updQ();
      for (int i = 0; i < m.nq; ++i) Q[i] = w->d.y[i];
    }
    Vector& U = s.updU();
    for (int i = 0; i < m.nu; ++i) U[i] = w->d.y[m.nq + i];
    Vector& Z = s.updZ();
    for (int i = 0; i < m.nzs; ++i) Z[i] = w->d.y[m.nq + m.nu + i];
    w->d.t = t_next;
    const bool jumped = handleStop(w, s, is_sample);
    const double since = t_next - (w->anchor ? w->anchor->d.t : 0.0);
    const bool forced = is_sample && !w->replaying && m.opts.checkpoint_every_s > 0 &&
                        since >= m.opts.checkpoint_every_s - 1e-9 * m.period();
    if (jumped || forced) {
      ht_cv_reinit(w->cv, t_next, w->d.y.data());
      ++w->d.reinits;
      anchor_now = !w->replaying && (forced || since >= kAnchorGapS);
    }
  } else {
    try {
      if (w->restart) {
        w->integ->reinitialize(Stage::Dynamics, false);
        w->restart = false;
      }
      Integrator::SuccessfulStepStatus st;
      do {
        st = w->integ->stepTo(t_next, t_next);
        if (st == Integrator::EndOfSimulation)
          return fail(w, HT_ESOLVER, "%s stopped at t = %.9g s: %s", w->integ->getMethodName(),
                      w->integ->getTime(), w->integ->getTerminationReasonString(w->integ->getTerminationReason()).c_str());
      } while (w->integ->getTime() < t_next - 1e-12 * std::max(1.0, t_next));
      State& s = w->integ->updAdvancedState();
      w->d.t = t_next;
      // the Simbody integrators restart after every event, as TimeStepper does
      if (handleStop(w, s, is_sample) || is_sample) {
        ++w->d.reinits;
        w->integ->reinitialize(Stage::Dynamics, false);
      }
    } catch (const std::exception& e) {
      return fail(w, HT_ESOLVER, "%s failed near t = %.9g s: %s", w->integ->getMethodName(), w->integ->getTime(), e.what());
    }
  }
  if (is_sample) ++w->d.k;
  if (anchor_now) setAnchor(w, false);
  if (w->d.law_rc) {
    const ht_controller& c = m.law;
    return fail(w, HT_ESTATE, "the controller '%s' failed at t = %.9g s (code %d): the run stops there",
                c.ops && c.ops->name ? c.ops->name : "?", w->d.law_t, w->d.law_rc);
  }
  return HT_OK;
}

extern "C" int ht_world_run(ht_world* w, double t_end_s, ht_sample_fn fn, void* user) {
  if (!w) return HT_EINVAL;
  if (!w->initialized) return fail(w, HT_ESTATE, "ht_world_run: call ht_world_init first");
  if (!std::isfinite(t_end_s) || t_end_s < w->d.t) return fail(w, HT_EINVAL, "ht_world_run: t_end_s = %g is before the current time %g", t_end_s, w->d.t);
  try {
    // what the end time needs, up to kErrRingStart: a run of 1e7 s at 10 ms
    // starts at once and the ring grows as the run goes (the metric needs
    // the samples of the last quarter of the time simulated so far)
    sizeErrRing(w, t_end_s, std::max(kErrRingStart, w->d.err_ring.size()));
    if (w->d.k == 0 && !w->d.metrics_started) {
      updateMetrics(w);
      if (fn && fn(w, user)) return HT_OK;
    }
    const Model& m = *w->m;
    const double h = m.period();
    while (w->d.t < t_end_s - 1e-9 * h) {
      const double t_sample = double(w->d.k + 1) * h;
      const double t_edge = controlNextEvent(m, currentState(w), w->d.t);
      double t_next = std::min(t_sample, t_end_s);
      const bool edge = t_edge < t_next - 1e-9 * h;
      if (edge) t_next = t_edge;  // an output change between samples
      const bool is_sample = std::fabs(t_next - t_sample) <= 1e-9 * h;
      if (is_sample) t_next = t_sample;
      if (!is_sample && !edge && !w->replaying) {  // the run's end between samples: a stop of its own
        ReplayEntry e;
        e.t = t_next;
        w->replay_log.push_back(e);
      }
      if (int rc = advance(w, t_next, is_sample)) return rc;
      if (is_sample) {
        updateMetrics(w);
        if (fn && fn(w, user)) break;
      }
    }
  } catch (const std::exception& e) {
    return fail(w, HT_ENOMEM, "ht_world_run: %s", e.what());
  }
  return HT_OK;
}

extern "C" int ht_world_step(ht_world* w) {
  if (!w) return HT_EINVAL;
  if (!w->initialized) return fail(w, HT_ESTATE, "ht_world_step: call ht_world_init first");
  try {
    const Model& m = *w->m;
    const double h = m.period();
    const double t_sample = double(w->d.k + 1) * h;
    if (w->d.k == 0 && !w->d.metrics_started) updateMetrics(w);
    for (;;) {  // output changes before the sample are stops of their own
      const double t_edge = controlNextEvent(m, currentState(w), w->d.t);
      const bool is_sample = !(t_edge < t_sample - 1e-9 * h);
      if (int rc = advance(w, is_sample ? t_sample : t_edge, is_sample)) return rc;
      if (is_sample) break;
    }
    updateMetrics(w);
  } catch (const std::exception& e) {
    return fail(w, HT_ENOMEM, "ht_world_step: %s", e.what());
  }
  return HT_OK;
}

extern "C" double ht_world_time(const ht_world* w) { return w ? w->d.t : 0.0; }

// ---- signals, statistics, metrics -----------------------------------------------

// Signals are evaluated from the current state on the first read after a stop
// (they read state variables only, so this needs no realization); runs whose
// sample callback reads nothing pay nothing for them.  The signal buffer is a
// cache of the data (mutable, as Simbody's cache entries are).
static void ensureSignals(const ht_world* w) {
  if (!w->sig_dirty || !w->initialized) return;
  const BandView band = {w->d.band_have_last ? w->d.band_last_max : w->d.band_max,
                         w->d.band_have_last ? w->d.band_last_min : w->d.band_min};
  computeSignals(*w->m, currentState(w), w->d.t, &band, w->sig.data(), w->sig.size());
  w->sig_dirty = false;
}

extern "C" int ht_world_signal_count(const ht_world* w) { return w ? int(w->m->sigdefs.size()) : 0; }

extern "C" const char* ht_world_signal_name(const ht_world* w, int i) {
  return (w && i >= 0 && i < int(w->m->sigdefs.size())) ? w->m->sigdefs[i].name.c_str() : nullptr;
}

extern "C" const char* ht_world_signal_unit(const ht_world* w, int i) {
  return (w && i >= 0 && i < int(w->m->sigdefs.size())) ? w->m->sigdefs[i].unit.c_str() : nullptr;
}

extern "C" int ht_world_signal_index(const ht_world* w, const char* name) {
  if (!w || !name) return -1;
  const std::vector<SignalDef>& d = w->m->sigdefs;
  for (size_t i = 0; i < d.size(); ++i)
    if (d[i].name == name) return int(i);
  return -1;
}

extern "C" double ht_world_signal(const ht_world* w, int i) {
  if (w) ensureSignals(w);
  return (w && i >= 0 && i < int(w->sig.size())) ? w->sig[i] : NAN;
}

extern "C" const double* ht_world_signals(const ht_world* w) {
  if (!w || !w->initialized) return nullptr;
  ensureSignals(w);
  return w->sig.data();
}

extern "C" int ht_world_get(const ht_world* w, const char* name, double* value) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    const int i = ht_world_signal_index(w, name);
    if (i < 0 || !w->initialized) return HT_ENOTFOUND;
    ensureSignals(w);
    *value = w->sig[i];
    return HT_OK;
  });
}

extern "C" int ht_world_get_stats(const ht_world* w, ht_stats* s) {
  if (!w || !s) return HT_EINVAL;
  *s = ht_stats{};
  s->events = w->d.events;
  s->reinits = w->d.reinits;
  if (w->cv) {
    ht_cv_stats c;
    ht_cv_get_stats(w->cv, &c);
    s->steps = c.steps;
    s->rhs_evals = c.rhs_evals + c.rhs_evals_jac;
    s->jac_evals = c.jac_evals;
    s->err_test_fails = c.err_test_fails;
    s->nonlin_fails = c.nonlin_fails;
  } else if (w->integ) {
    s->steps = w->integ->getNumStepsTaken();
    s->rhs_evals = w->integ->getNumRealizations();
    s->err_test_fails = w->integ->getNumErrorTestFailures();
    s->nonlin_fails = w->integ->getNumConvergenceTestFailures();
  }
  return HT_OK;
}

extern "C" int ht_world_get_metrics(const ht_world* w, ht_metrics* m) {
  return guard<int>(w, HT_ENOMEM, [&]() -> int {
    if (!w || !m) return HT_EINVAL;
    if (!w->initialized) return HT_ESTATE;
    ensureSignals(w);
    *m = ht_metrics{};
    // e_ss: the largest |e| over the last quarter of the time simulated so far
    // (sample k is at k * period)
    const double h = w->m->period();
    const long n = w->d.err_n;
    const long kept = std::min<long>(n, long(w->d.err_ring.size()));
    // the window: the kept samples k with k h in the last quarter of the time
    const double from = 0.75 * w->d.t - 1e-9 * h;
    long lo = std::max<long>(0, long(std::ceil(from / h)));
    while (lo > 0 && double(lo - 1) * h >= from) --lo;
    while (lo < n && double(lo) * h < from) ++lo;
    lo = std::max(lo, n - kept);
    // fold the samples since the last call into the sliding maximum (all of
    // the kept ones when d was replaced or went back)
    if (w->ess_epoch != w->d_epoch || w->ess_n > n) {
      w->ess_dq.clear();
      w->ess_n = 0;
      w->ess_nan = -1;
      w->ess_epoch = w->d_epoch;
    }
    for (long k = std::max(w->ess_n, n - kept); k < n; ++k) {
      const float ek = w->d.err_ring[size_t(k) % w->d.err_ring.size()];
      if (std::isnan(ek)) {  // a law without a reference
        w->ess_nan = k;
        w->ess_nan_v = ek;
        continue;
      }
      while (!w->ess_dq.empty() && w->ess_dq.back().second <= ek) w->ess_dq.pop_back();
      w->ess_dq.emplace_back(k, ek);
    }
    w->ess_n = n;
    while (!w->ess_dq.empty() && w->ess_dq.front().first < lo) w->ess_dq.pop_front();
    const double ess = w->ess_nan >= lo ? double(w->ess_nan_v)
                       : w->ess_dq.empty() ? 0.0 : double(w->ess_dq.front().second);
    // no sample in the last quarter (a run shorter than a few periods): no e_ss
    m->ess_K = n > lo && w->d.t > 0 ? ess : NAN;
    m->reversed = w->d.reversed;
    m->emax_K = w->d.emax;
    m->t_reach_s = w->d.t_reach;
    auto get = [w](const char* name) {
      const int i = ht_world_signal_index(w, name);
      return i >= 0 ? w->sig[i] : 0.0;
    };
    m->pavg_W = w->d.t > 0 ? get("E_hyd_J") / w->d.t : 0.0;
    m->E_in_J = get("E_in_J");
    m->E_air_J = get("E_air_J");
    m->E_out_J = get("E_out_J");
    m->E_stored_J = storedHeat(*w->m, w->m->plant->guts().plantZ(currentState(w))) - w->m->stored0_J;
    return HT_OK;
  });
}
