// simbody.hpp -- hydrotherm's hydraulic and thermal plant inside a Simbody
// program's own MultibodySystem.
//
// A Simbody user keeps their own bodies, joints, constraints and forces, and
// adds to the same system:
//   - the plant subsystem: load pressures, spools, poppet openings,
//     temperatures and energy integrals as continuous states (z);
//   - one force element: each hydraulic circuit's motor torque D p_L (eq. 2.8)
//     on the mobility the program names, any mobility of any MobilizedBody,
//     the line pressure driven by that mobility's speed (eq. 2.33);
//   - the controller event handler (a PeriodicEventHandler that is also due at
//     the law's PWM edges), running the same control law (ht_controller) as
//     `hydrotherm run` and `hydrotherm bench`;
// then integrates with Simbody's own integrators and TimeStepper.
//
// Components are described with the C API on builder() (ht_circuit_add,
// ht_node_add, ht_coolant_loop_add, ht_controller_add, ht_world_schedule, ...,
// or ht_bench_build for the whole thesis bench), with rotors that are shafts
// of the program's system (addShaft).  A rotor added with ht_rotor_add instead
// becomes a pin body of hydrotherm's in the program's system.
//
// Build note: Debian builds Simbody without NDEBUG, and Simbody's inline
// State code changes layout with NDEBUG: compile code that includes this
// header without -DNDEBUG (CMake: add -UNDEBUG), as hydrotherm itself is.
#ifndef HYDROTHERM_SIMBODY_HPP
#define HYDROTHERM_SIMBODY_HPP

#include <Simbody.h>

#include <memory>

// The C API: all of it (hydrotherm.h) for a program; inside the library the
// world layer sees its own headers only (plugin/CMakeLists.txt), and there
// hydrotherm_world.h is what the plugin classes need.
#if __has_include("hydrotherm/hydrotherm.h")
#include "hydrotherm/hydrotherm.h"
#else
#include "hydrotherm/hydrotherm_world.h"
#endif

namespace hydrotherm {

class Plant {
 public:
  Plant();
  ~Plant();
  Plant(const Plant&) = delete;
  Plant& operator=(const Plant&) = delete;

  // The description the components are added to (borrowed; the Plant owns it).
  ht_world* builder() { return w_; }

  // A rotor named `name` that is mobility `drive_u` of `drive` (the motor's
  // torque acts there and its speed drives the motor line), whose load speed
  // (what the coolant and air maps read) is mobility `load_u` of `load` -- the
  // same mobility by default.  Of `p` only the loads act (B_Nms_rad,
  // T_load_Nm, K_quad_Nms2 on the load mobility, omega0_rad_s as the initial
  // speed); inertia and any hub are the program's own bodies.  A bench built
  // with ht_bench_build on shafts named "fan" and "pump" gives them the
  // scenario's loads.  NULL on failure (ht_world_errmsg(builder())).
  ht_rotor* addShaft(const char* name, const SimTK::MobilizedBody& drive, SimTK::MobilizerUIndex drive_u,
                     const ht_rotor_params& p);
  ht_rotor* addShaft(const char* name, const SimTK::MobilizedBody& drive, SimTK::MobilizerUIndex drive_u,
                     const SimTK::MobilizedBody& load, SimTK::MobilizerUIndex load_u, const ht_rotor_params& p);

  // Adds the plant subsystem, the force element, the controller event handler
  // (and pin bodies for rotors of ht_rotor_add) to the program's system.  No
  // component may be added after this.  HT_OK or a negative code (message in
  // ht_world_errmsg(builder())).
  int addTo(SimTK::MultibodySystem& sys, SimTK::SimbodyMatterSubsystem& matter,
            SimTK::GeneralForceSubsystem& forces);

  // After the program's realizeTopology and realizeModel: initial rotor speeds
  // and error weights into s.  Call before initializing an integrator.
  int initialize(SimTK::State& s);

  // Signals of the plant (the names of ht_world_signal_name: "fan_rpm",
  // "T_engine_K", "p_load_fan_Pa", ...) at state s (realized to Velocity).
  int signalCount() const;
  const char* signalName(int i) const;
  double signal(const SimTK::State& s, const char* name) const;  // NaN: no such signal
  // Run metrics of state s against the controller's reference: the energy
  // integrals and P_avg (e_ss and e_max need the sampled history a world
  // keeps; they are NaN here).
  ht_metrics metrics(const SimTK::State& s) const;

 private:
  ht_world* w_;
  bool attached_ = false;
};

}  // namespace hydrotherm

#endif
