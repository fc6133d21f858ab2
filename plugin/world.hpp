// world.hpp -- the ht_world behind the public C API.
//
// A world owns the component definitions (model: constant after init), the
// Simbody system built from them, the State (all time-varying quantities:
// rotor angles and speeds, load pressures, spool positions, temperatures,
// energy integrals as continuous states; valve commands, environment inputs
// and controller memory as discrete variables), and the integrator.
#ifndef HT_WORLD_HPP
#define HT_WORLD_HPP

#include <Simbody.h>

#include <memory>
#include <string>
#include <vector>

#include "config.h"
#include "ht_cvode.h"
#include "ht_rotors.hpp"
#include "hy_hydraulics.h"
#include "hy_servo_linear.h"
#include "hydrotherm/hydrotherm.h"
#include "pid.h"
#include "th_radiator.h"
#include "th_thermal.h"

namespace ht {

constexpr int kMaxCircuits = 8;
constexpr int kMaxHeat = 8;

// Inputs held between events (a discrete variable of the plant subsystem).
struct PlantInputs {
  double u_V[kMaxCircuits] = {0};   // valve commands per circuit
  double Q_in_W[kMaxHeat] = {0};    // heater powers per heat input
  int pop[kMaxCircuits][2] = {{0}};  // poppet solenoid commands per circuit
  double v_ram_ms = 0;              // ram-air speed
  double T_amb_K = 298.15;          // ambient temperature
};

// Controller memory (a discrete variable): PID state and the last outputs.
struct ControllerMemory {
  ht_pid_state pid{};
  ht_actuators act{};
  ht_sensors sens{};
  double T_ref_K = 0;
  long samples = 0;
  // PWM generator of the poppet runs (one latched pulse per period)
  long pwm_n = -1;                  // index of the current PWM period
  bool pwm_on = false;              // fan pulse on
};

struct RotorDef {
  std::string name;
  ht_rotor_params p;
  RotorBodies bodies;
};

struct CircuitDef {
  std::string name;
  int rotor;
  ht_circuit_params p;
  hy_valve_params valve;
  hy_motor_params motor;
  hy_poppet_params poppet;
  bool is_poppet = false;
  int z_p = -1, z_x = -1;   // plant z indices of the load pressure and spool
  int z_s[2] = {-1, -1};    // poppet openings
  bool electro = false;     // linearized electro-hydraulic servo valve
  hy_servo_linear_params eh{};
  double eh_x_ref_m = 0;    // its spool at 10 V against the spring alone
  int z_i = -1, z_xs = -1, z_vs = -1;  // solenoid current, spool, spool velocity
};

struct NodeDef {
  std::string name;
  double C_JK, T0_K;
  int z_T = -1;
};

struct CoolantDef {
  int hot, cold, pump;
  double c_JkgK;
  th_coolant_params map;
  ht_coolant_params p;
  int z_w = -1;             // thermostat wax temperature
};

struct AirDef {
  int node, fan;
  ht_air_params p;
  th_air_params map;
  th_radiator_params rad;   // Table 4.1 radiator (methods 1 and 2)
};

struct HeatDef {
  int node;
  double Q_W;
};

struct SignalDef {
  std::string name, unit;
};

class PlantSubsystem;
class ControllerHandler;

}  // namespace ht

struct ht_world {
  std::string err;
  // ---- model (constant after init) ----
  std::vector<ht::RotorDef> rotors;
  std::vector<ht::CircuitDef> circuits;
  std::vector<ht::NodeDef> nodes;
  std::vector<ht::CoolantDef> coolant;
  std::vector<ht::AirDef> air;
  std::vector<ht::HeatDef> heat_in, heat_out;
  bool has_controller = false;
  ht_controller_params ctrl{};
  ht_io io{};
  ht_schedule sched[HT_NINPUTS]{};
  ht_actuators external{};                    // held commands (HT_CONTROL_EXTERNAL)
  double T_amb0_K = 298.15;
  // roles the controller uses (indices, -1: absent)
  int fan_rotor = -1, pump_rotor = -1, fan_circuit = -1, pump_circuit = -1;
  int engine_node = -1, radiator_node = -1;
  // z layout of the plant subsystem
  int nz = 0, z_E_in = -1, z_E_air = -1, z_E_out = -1, z_E_hyd = -1;
  // ---- Simbody ----
  // Declaration order matters: members die in reverse order, and Simbody
  // handles, the state and the integrator must die before the system.
  std::unique_ptr<SimTK::MultibodySystem> sys;
  std::unique_ptr<SimTK::SimbodyMatterSubsystem> matter;
  std::unique_ptr<SimTK::GeneralForceSubsystem> forces;
  std::unique_ptr<ht::PlantSubsystem> plant;
  ht::RotorCoupling* coupling = nullptr;     // owned by the force subsystem
  ht::ControllerHandler* handler = nullptr;  // owned by sys
  SimTK::State state;                        // current state (CVODE path)
  SimTK::State* active = nullptr;            // state being handled by an event
  std::unique_ptr<SimTK::Integrator> integ;
  // ---- solver ----
  bool initialized = false;
  ht_run_options opts{};
  ht_cv* cv = nullptr;
  std::vector<double> y, atol;
  int nq = 0, nu = 0, nzs = 0;   // sizes of q, u, z in y
  bool rhs_needs_q = false;      // a q-dependent force (compliant hub) exists
  SimTK::Vector tau, udot;       // scratch of the operator right-hand side (nu)
  std::vector<std::string> ynames;
  long events = 0, reinits = 0;
  long k = 0;            // controller samples taken since t = 0
  double t = 0;
  // ---- signals and metrics ----
  std::vector<ht::SignalDef> sigdefs;
  std::vector<double> sig;
  bool sig_dirty = true;         // sig[] is older than the state
  double e0 = 0, t_reach = -1, emax = 0;
  // fan speed band over each PWM period (poppet runs)
  double band_max = -1e300, band_min = 1e300, band_last_max = 0, band_last_min = 0;
  bool band_have_last = false;
  bool pwm = false;             // a PWM generator drives the fan's poppets
  std::vector<float> err_hist;   // |T_e - T_ref| at every sample (for e_ss)
  double stored0_J = 0;
  bool metrics_started = false;

  ht_world() = default;
  ~ht_world();
};

namespace ht {

// Sets w->err from a printf format; returns code.
int fail(ht_world* w, int code, const char* fmt, ...) __attribute__((format(printf, 3, 4)));

// The controller sample: reads sensors through the I/O table, runs the control
// law, writes actuators, and stores the held inputs in state s.
void controlSample(ht_world* w, SimTK::State& s);

// PWM of the poppet runs: the time of the next pulse edge (infinity if none),
// the edge itself (at w->t), and the fan band's tracking at a stop.
double pwmNextEdge(const ht_world* w, const SimTK::State& s);
void pwmEdge(ht_world* w, SimTK::State& s);
void pwmTrack(ht_world* w, const SimTK::State& s);

// Evaluates every signal from state s into w->sig.
void computeSignals(ht_world* w, const SimTK::State& s);

// Sensor readings of the simulated plant at state s.
void simSensors(const ht_world* w, const SimTK::State& s, ht_sensors* out);

const PlantInputs& getInputs(const ht_world* w, const SimTK::State& s);
PlantInputs& updInputs(const ht_world* w, SimTK::State& s);
const ControllerMemory& getMemory(const ht_world* w, const SimTK::State& s);
ControllerMemory& updMemory(const ht_world* w, SimTK::State& s);

}  // namespace ht

#endif
