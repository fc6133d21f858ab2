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

#include <cmath>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "schedule.h"
#include "ht_cvode.h"
#include "ht_rotors.hpp"
#include "hy_hydraulics.h"
#include "hy_servo_linear.h"
#include "hydrotherm/hydrotherm_world.h"
#include "pid.h"
#include "world_internal.h"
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
  // set from outside (ht_world_set_environment): the schedule no longer
  // applies to it
  int v_ram_held = 0, T_amb_held = 0;
};

// Valve commands on their way to the valves (ht_world_set_command_delay):
// what the valves hold from t_due on.
struct DelayedValves {
  double t_due = 0;
  double u_V[kMaxCircuits] = {0};
  int pop[kMaxCircuits][2] = {{0}};
};

// Controller memory (a discrete variable of the State): the law's state x,
// the commands held since the last sample or event, the last sensor reading,
// and the valve commands written but not yet due (oldest first; empty
// without a command delay).
struct ControllerMemory {
  std::vector<double> x;
  ht_actuators act{};
  ht_sensors sens{};
  long samples = 0;
  std::deque<DelayedValves> pending;
};

struct RotorDef {
  std::string name;
  ht_rotor_params p;
  RotorBodies bodies;
  // A shaft of a program's own system (simbody.hpp): the mobility `ext_u` of
  // body `ext_body` instead of a pin body of ours (J_kgm2 and the hub unused).
  bool external = false;
  SimTK::MobilizedBodyIndex ext_body;      // drive: the motor's torque acts here
  int ext_u = 0;
  SimTK::MobilizedBodyIndex ext_load_body; // load: the flow maps read its speed
  int ext_load_u = 0;                      // (invalid body: the drive itself)
  int s_speed = -1;                        // its speed sensor (id)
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
  // its channels (ids): port, load pressure and flow sensors; command and coils
  int s_p_supply = -1, s_p_return = -1, s_p_load = -1, s_flow = -1;
  int a_command = -1, a_coil[2] = {-1, -1};
};

struct NodeDef {
  std::string name;
  double C_JK, T0_K;
  int z_T = -1;
  double tau_sensor_s = 0;  // its sensor's first-order lag (0: none)
  int z_Ts = -1;            // the sensed temperature (a state when tau_sensor_s > 0)
  int s_T = -1;             // its temperature sensor (id)
};

struct CoolantDef {
  int hot, cold, pump;
  double c_JkgK;
  th_coolant_params map;
  ht_coolant_params p;
  int z_w = -1;             // thermostat wax temperature
  std::vector<int> ret;     // return path cold -> ret[0] -> ... -> hot (hose cells)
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
  double eta = 1.0;  // heat inputs: the share that reaches the node
  double UA_WK = 0.0; // losses: the conductance to the cell air (Q_W + UA (T - T_amb))
  int a_power = -1;   // heat inputs: its power actuator (id)
};

struct SignalDef {
  std::string name, unit;
};

// One channel of the sensor or actuator vector: what it measures or drives
// (an ht_sensor_kind or ht_actuator_kind), on which component (its index in
// its kind; -1: the world's own), its name and unit, the range a command is
// held in, and the signal of the same quantity (resolved at init).
struct ChannelDef {
  int kind = 0;
  int comp = -1;
  int at = -1;  // where its value lives: comp, a heater's heat input index
  std::string name, unit;
  double lo = -INFINITY, hi = INFINITY;
  int signal = -1;
};

// The thesis bench's struct fields bound to channel ids (built at init from
// the roles: bindThesis): a field at byte offset `off` of ht_sensors or
// ht_actuators, an int field (the poppet outputs) or a double.
struct FieldBinding {
  size_t off;
  bool is_int;
  int id;
};

class PlantSubsystem;
class ControllerHandler;

}  // namespace ht

namespace ht {

// The compiled model (MuJoCo's mjModel, Simbody's System): the components,
// their layout in the state, the Simbody system and the control law.  Built by
// the ht_*_add calls, constant after ht_world_init; worlds made from one world
// (ht_world_create_like) share it.
struct Model {
  std::vector<RotorDef> rotors;
  std::vector<CircuitDef> circuits;
  std::vector<NodeDef> nodes;
  std::vector<CoolantDef> coolant;
  std::vector<AirDef> air;
  std::vector<HeatDef> heat_in, heat_out;
  bool has_controller = false;
  ht_controller_params ctrl{};             // period_s: the law's own if it gives one
  double params_period_s = 0;              // the period ht_controller_add was given
  double command_delay_s = 0;              // valve commands reach the valves this much later
  ht_controller law{};                     // the control law (run by controlSample)
  bool law_owned = false;                  // the built-in law (freed with the model)
  ht_schedule sched[HT_NINPUTS]{};
  ht_actuators external0{};                // external commands given before init
  std::vector<double> external0_u;         // ... as the actuator vector (empty: none)
  bool external0_vector_last = false;      // the vector was written after the struct
  double T_amb0_K = 298.15;
  // roles the controller and the metrics use (indices, -1: absent)
  int fan_rotor = -1, pump_rotor = -1, fan_circuit = -1, pump_circuit = -1;
  int engine_node = -1, radiator_node = -1;
  // the sensor and actuator vectors (a channel per component quantity, in the
  // order the components were added) and the thesis bench's binding of them
  std::vector<ChannelDef> sensors, actuators;
  int s_ambient = -1, s_coolant = -1;      // the world's own sensors (ids)
  std::vector<FieldBinding> bind_sensors, bind_actuators;
  bool band = false;                       // the fan band is tracked (PWM poppet runs)
  // z layout of the plant subsystem
  int nz = 0, z_E_in = -1, z_E_air = -1, z_E_out = -1, z_E_hyd = -1;
  // Simbody.  Declaration order matters: members die in reverse order, and
  // Simbody handles and the state must die before the system.
  std::unique_ptr<SimTK::MultibodySystem> sys;
  std::unique_ptr<SimTK::SimbodyMatterSubsystem> matter;
  std::unique_ptr<SimTK::GeneralForceSubsystem> forces;
  std::unique_ptr<PlantSubsystem> plant;
  RotorCoupling* coupling = nullptr;       // owned by the force subsystem
  ControllerHandler* handler = nullptr;    // owned by sys
  SimTK::State s0;                         // the state at t = 0 before the first sample
  ht_run_options opts{};
  std::string law_required;  // a law the configuration names and no one set yet ("controller lqi")
  std::vector<std::string> ynames;         // names of y = [q, u, z]
  std::vector<double> atol;                // absolute tolerances of y
  int nq = 0, nu = 0, nzs = 0;             // sizes of q, u, z in y
  bool rhs_needs_q = false;                // a q-dependent force (compliant hub) exists
  std::vector<SignalDef> sigdefs;
  double stored0_J = 0;                    // sum C T at t = 0

  Model() = default;
  Model(const Model&) = delete;
  Model& operator=(const Model&) = delete;
  ~Model();
  double period() const { return has_controller ? ctrl.period_s : 0.01; }
};

}  // namespace ht

// Component handles: an index, good in the world that made it only.
struct ht_rotor {
  const ht_world* w;
  int idx;
};
struct ht_circuit {
  const ht_world* w;
  int idx;
};
struct ht_node {
  const ht_world* w;
  int idx;
};

namespace ht {

// Everything of one run that changes as it runs, besides the Simbody State
// (which holds the law's state, the held inputs and the continuous states).
// One list: the struct, its comparison and the copy come from it, so no field
// can be left out of a copy or a comparison.
#define HT_RUN_DATA_FIELDS(X)                                                                  \
  X(std::vector<double>, y, {})        /* the integration vector (CVODE path)             */ \
  X(double, t, 0.0)                    /* time                                            */ \
  X(long, k, 0)                        /* controller samples taken since t = 0            */ \
  X(long, events, 0)                   /* stops at samples                                */ \
  X(long, reinits, 0)                  /* integrator restarts on input jumps              */ \
  X(double, e0, 0.0)                   /* the error at the first sample                   */ \
  X(double, t_reach, -1.0)             /* when the error first crossed zero (-1: never)   */ \
  X(double, emax, 0.0)                 /* the largest |e| since then                      */ \
  X(bool, metrics_started, false)                                                             \
  /* e_ss: the largest |e| of the samples in the last quarter of the run, kept in a ring */  \
  /* sized at a run's start to the last quarter of its end time, at most 2^20 entries    */  \
  /* (4 MB), then doubled as the simulated time needs: memory follows the time simulated */  \
  X(std::vector<float>, err_ring, {})                                                         \
  X(long, err_n, 0)                    /* samples pushed into the ring                    */ \
  /* the fan speed band over each PWM period (poppet runs) */                                 \
  X(double, band_max, -1e300)                                                                 \
  X(double, band_min, 1e300)                                                                  \
  X(double, band_last_max, 0.0)                                                               \
  X(double, band_last_min, 0.0)                                                               \
  X(bool, band_have_last, false)                                                              \
  X(long, band_n, -1)                  /* PWM period of band_max/min                      */ \
  X(int, reversed, 0)                  /* a rotor turned backwards at a sample            */ \
  X(int, law_rc, 0)                    /* the law's step failed (<0) at law_t: the run stops */ \
  X(double, law_t, 0.0)

struct RunData {
#define HT_RUN_DATA_DECLARE(type, name, init) type name = init;
  HT_RUN_DATA_FIELDS(HT_RUN_DATA_DECLARE)
#undef HT_RUN_DATA_DECLARE
  // The first field that differs from o bit for bit (its name), or nullptr.
  const char* firstDifference(const RunData& o) const;
};

// Where a world's CVODE history starts: what the State holds there (its time,
// continuous states, held inputs and the law's memory: the State's variables,
// without its cache) and the run data, and how CVODE was started (afresh at
// t = 0, else restarted).
struct Anchor {
  double state_time = 0;
  SimTK::Vector Y;
  PlantInputs inputs;
  ControllerMemory memory;
  RunData d;
  bool fresh = false;
};

// What a replay repeats between samples: a stop at t that was not a sample
// (the end of a run), or commands written from outside at t.
struct ReplayEntry {
  double t = 0;
  bool actuators = false;
  ht_actuators act{};
  std::vector<double> u;  // written as the actuator vector (ht_world_write_actuators) when not empty
  int env = -1;           // >= 0: ht_world_set_environment of this input (HT_IN_*) ...
  double env_value = 0;   // ... to this value
};

// A replay starts a new anchor on an input jump this long after the last one.
constexpr double kAnchorGapS = 10.0;
// ... and after this many entries of its replay log (commands written from
// outside that never jump).
constexpr size_t kMaxReplayLog = 4096;

}  // namespace ht

// A world: a model and the data of one run on it (MuJoCo's mjData, Simbody's
// State): everything that changes during a run lives here, so a copy of it
// (ht_world_copy) is a checkpoint.
struct ht_world {
  mutable std::string err;       // the last failure's message (set by const calls too)
  std::shared_ptr<ht::Model> m;  // built by this world until init, then shared
  bool initialized = false;
  ht_io io{};                    // the controller's I/O (the simulated plant by default)
  bool io_sim = true;            // io is the simulated plant of this world
  // ---- run data: everything of one run that changes, copied as one ----
  SimTK::State state;            // current state (CVODE path)
  ht::RunData d;                 // time, samples, y, metrics, fan band, e_ss ring
  // ---- the solver and what rebuilds its history on a copy ----
  std::unique_ptr<SimTK::Integrator> integ;
  ht_cv* cv = nullptr;
  SimTK::Vector tau, udot;       // scratch of the operator right-hand side (nu)
  bool restart = false;          // the integrator restarts at the next advance
  // CVODE's history cannot be copied through its API, so a copy rebuilds it:
  // it replays the run from the last anchor (a point where this world's CVODE
  // started afresh: t = 0, a restart on an input jump at least
  // kAnchorGapS after the previous anchor, or every checkpoint_every_s) through
  // the stops that were not samples and the commands written from outside.
  std::shared_ptr<const ht::Anchor> anchor;
  std::vector<ht::ReplayEntry> replay_log;
  bool replaying = false;        // a copy is replaying: no log, no new anchor
  mutable std::vector<double> sig;  // signal cache, evaluated when read
  mutable bool sig_dirty = true;    // sig[] is older than the state
  // e_ss's sliding maximum (ht_world_get_metrics), scratch derived from d's
  // ring: the samples up to ess_n folded into (sample, |e|) pairs of
  // decreasing |e|, so that a metrics call costs the samples since the last
  // one, not the whole last quarter; rebuilt from the ring when d was
  // replaced (d_epoch moved on) or went back
  mutable std::deque<std::pair<long, float>> ess_dq;
  mutable long ess_n = 0;           // samples folded in
  mutable long ess_nan = -1;        // the newest sample folded in whose |e| is NaN
  mutable float ess_nan_v = 0;      // ... and its value
  mutable unsigned long ess_epoch = 0;
  unsigned long d_epoch = 1;        // moves on whenever d is replaced as a whole

  // handles given out while building (stable addresses)
  std::deque<ht_rotor> hrotors;
  std::deque<ht_circuit> hcircuits;
  std::deque<ht_node> hnodes;

  ht_world() = default;
  ~ht_world();
};

namespace ht {

// Adds a rotor that is a mobility of a program's own system (simbody.hpp).
ht_rotor* addShaft(ht_world* w, const char* name, SimTK::MobilizedBodyIndex drive, int drive_u,
                   SimTK::MobilizedBodyIndex load, int load_u, const ht_rotor_params* p);
// Makes the built-in control law (with the world's schedules) where no other
// was handed in.  Part of ht_world_init; the plugin calls it too.
int prepareLaw(ht_world* w);

// Sets w->err from a printf format; returns code.
int fail(ht_world* w, int code, const char* fmt, ...) __attribute__((format(printf, 3, 4)));

// The controller sample at time t on state s: the environment's scheduled
// steps, then the control law: sensors read through io (NULL: the simulated
// plant of s), the law's step and the events due now, the commands written
// through io and held in s.  The controller event handler and the runners
// call this one function.  Returns the law's code (<0: it failed).
int controlSample(const Model& m, SimTK::State& s, double t, const ht_io* io);
// The law's output changes due at t between samples (PWM edges), written
// through io.
void controlEvents(const Model& m, SimTK::State& s, double t, const ht_io* io);
// Time of the law's next output change or of the next delayed valve command
// due (infinity if none).
double controlNextEvent(const Model& m, const SimTK::State& s, double t);

// The fan band over the last whole PWM period (NULL: none kept).
struct BandView {
  double max_rpm, min_rpm;
};
// Evaluates every signal of model m from state s at time t into sig (sized to
// m.sigdefs).
void computeSignals(const Model& m, const SimTK::State& s, double t, const BandView* band, double* sig,
                    size_t n);

// Adds the model's Simbody parts to a system: the plant subsystem (its z),
// a pin body per rotor of ours, the coupling force element and the controller
// event handler.  Fills m.sys-independent fields only; the system may be the
// model's own or a program's (simbody.hpp).
void attachModel(Model& m, SimTK::MultibodySystem& sys, SimTK::SimbodyMatterSubsystem& matter,
                 SimTK::GeneralForceSubsystem& forces);
// After realizeModel(s): state indices of the rotors, the coupling's loads,
// initial rotor speeds and z weights into s, names and tolerances, signals.
void resolveModel(Model& m, const SimTK::SimbodyMatterSubsystem& matter, SimTK::State& s);

// Sensor readings of the simulated plant at state s, time t: the thesis
// bench's binding of the sensor vector.
void simSensors(const Model& m, const SimTK::State& s, double t, ht_sensors* out);
// Writes commands into the held inputs of state s through the binding.
void simWrite(const Model& m, SimTK::State& s, double t, const ht_actuators* a);
// The sensor vector of the simulated plant at state s (y: m.sensors.size()).
void readSensors(const Model& m, const SimTK::State& s, double* y);
// One sensor's reading at state s.
double readSensor(const Model& m, const SimTK::State& s, int id);
// The actuator vector the held inputs of s hold (u: m.actuators.size()).
void readActuators(const Model& m, const SimTK::State& s, double* u);
// The inputs the plant holds at t = 0 before its first sample: the ambient,
// each heat input's own power, the commands written as the vector before
// init; and the actuator vector they hold.
PlantInputs initialInputs(const Model& m);
void inputsActuators(const Model& m, const PlantInputs& in, double* u);
// Holds the actuator vector u written at t in the inputs of s (each in its
// range; the valves' part at t + command_delay_s).
void writeActuators(const Model& m, SimTK::State& s, double t, const double* u);
// The value actuator id holds when v is written (v held in its range).
double heldActuator(const Model& m, int id, double v);
// The bound fields of *a from the actuator vector u (the others unchanged).
void bindActuators(const Model& m, const double* u, ht_actuators* a);
// The id of the sensor (actuator) of kind on the component bound to role, -1.
int sensorRole(const Model& m, int kind, int role);
int actuatorRole(const Model& m, int kind, int role);
// The channels a component brings (channels.cpp), appended as it is added.
int addSensor(Model& m, int kind, int comp, const std::string& name, const char* unit);
int addActuator(Model& m, int kind, int comp, int at, const std::string& name, const char* unit, double lo,
                double hi);
void addWorldChannels(Model& m);
void addRotorChannels(Model& m, int rotor);
void addCircuitChannels(Model& m, int circuit);
void addNodeChannels(Model& m, int node);
void addHeatInputChannels(Model& m, int heat_input);
void addCoolantChannels(Model& m);
// Builds the thesis bench's binding from the roles and the channels' signals
// (part of ht_world_init, after the signals are defined).
void bindThesis(Model& m);

const PlantInputs& getInputs(const Model& m, const SimTK::State& s);
PlantInputs& updInputs(const Model& m, SimTK::State& s);
const ControllerMemory& getMemory(const Model& m, const SimTK::State& s);
ControllerMemory& updMemory(const Model& m, SimTK::State& s);

}  // namespace ht

#endif
