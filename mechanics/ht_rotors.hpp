// ht_rotors.hpp -- the fan and pump rotors as Simbody bodies, and the one
// Force::Custom element that couples every rotor to its hydraulic motor(s).
//
// Each rotor is a body on a pin joint to ground with inertia J about the joint
// axis.  An optional compliant hub adds a second pin body (the fan blades)
// joined to the motor rotor by a torsional spring-damper.  The coupling force
// applies, per rotor, the motor torque D_m p_L of every circuit that drives it
// (computed by the C hydraulics code) less the viscous damping B omega and the
// load torque T_L (eq. 2.8).  One element serves all rotors: Simbody's cost per
// realization grows with the number of force elements, not with their size.
#ifndef HT_ROTORS_HPP
#define HT_ROTORS_HPP

#include <Simbody.h>

#include <vector>

#include "hy_hydraulics.h"

namespace ht {

// A rotor's handles in the multibody system and in the state.
struct RotorBodies {
  SimTK::MobilizedBodyIndex motor;   // the motor rotor (always present)
  SimTK::MobilizedBodyIndex hub;     // the compliant hub, if any (invalid: rigid)
  int u_motor = -1;                  // index of the motor speed in the state's u
  int u_hub = -1;                    // index of the hub speed (-1: rigid)
  int q_motor = -1, q_hub = -1;      // same for the angles
};

// Adds a rotor of inertia J_kgm2 (and a hub of J_hub_kgm2 if compliant).
RotorBodies addRotor(SimTK::SimbodyMatterSubsystem& matter, double J_kgm2, bool compliant,
                     double J_hub_kgm2);

// Looks up the state indices of the rotor's speeds and angles (after Model stage).
void resolveRotorIndices(const SimTK::SimbodyMatterSubsystem& matter, const SimTK::State& s,
                         RotorBodies& r);

// What the coupling element needs to know about one rotor.
struct RotorLoad {
  int u_motor, u_hub;       // speed indices (u_hub < 0: rigid)
  int q_motor, q_hub;       // angle indices
  double B_Nms_rad;         // viscous damping on the motor rotor
  double T_load_Nm;         // constant load torque
  double k_hub_Nm_rad;      // hub stiffness (compliant only)
  double c_hub_Nms_rad;     // hub damping (compliant only)
  double K_quad_Nms2;       // quadratic load K w |w| (on the hub when compliant)
};

// A motor driving rotor `rotor`, with its load pressure at z[z_pressure] of
// the plant subsystem.
struct MotorDrive {
  int rotor;
  int z_pressure;
  hy_motor_params motor;
};

// Reads the plant's z vector: supplied by the plant subsystem.
struct ZSource {
  virtual ~ZSource() = default;
  virtual const SimTK::Vector& plantZ(const SimTK::State& s) const = 0;
};

// The single Force::Custom implementation coupling all rotors to their motors.
class RotorCoupling : public SimTK::Force::Custom::Implementation {
 public:
  RotorCoupling(const ZSource* z, std::vector<RotorLoad> rotors, std::vector<MotorDrive> drives)
      : z_(z), rotors_(std::move(rotors)), drives_(std::move(drives)) {}
  void calcForce(const SimTK::State& s, SimTK::Vector_<SimTK::SpatialVec>& bodyForces,
                 SimTK::Vector_<SimTK::Vec3>& particleForces,
                 SimTK::Vector& mobilityForces) const override;
  SimTK::Real calcPotentialEnergy(const SimTK::State& s) const override;
  // The same mobility forces from raw arrays (angles q, speeds u of the matter
  // subsystem, plant z), accumulated into f: calcForce calls this, and so does
  // the lean right-hand side that bypasses stage realization.
  void addMobilityForces(const double* q, const double* u, const double* z, double* f) const;
  // Late binding of the state indices (known after Model stage).
  std::vector<RotorLoad>& rotors() { return rotors_; }

 private:
  const ZSource* z_;
  std::vector<RotorLoad> rotors_;
  std::vector<MotorDrive> drives_;
};

}  // namespace ht

#endif
