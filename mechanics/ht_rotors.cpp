// ht_rotors.cpp -- rotor bodies and the rotor/motor coupling force (ht_rotors.hpp).
#include "ht_rotors.hpp"

#include <cmath>

using namespace SimTK;

namespace ht {

// A thin disc-like body whose inertia about the z (pin) axis is J.  The other
// two moments are set to J/2 so the inertia is physically valid; they play no
// part for a pin about z.
static Body::Rigid rotorBody(double J_kgm2) {
  const double mass = 1.0;  // irrelevant for a pin at the centre of mass
  return Body::Rigid(MassProperties(mass, Vec3(0), Inertia(0.5 * J_kgm2, 0.5 * J_kgm2, J_kgm2)));
}

RotorBodies addRotor(SimbodyMatterSubsystem& matter, double J_kgm2, bool compliant,
                     double J_hub_kgm2) {
  RotorBodies r;
  MobilizedBody::Pin motor(matter.Ground(), Transform(), rotorBody(J_kgm2), Transform());
  r.motor = motor.getMobilizedBodyIndex();
  if (compliant) {
    MobilizedBody::Pin hub(matter.Ground(), Transform(), rotorBody(J_hub_kgm2), Transform());
    r.hub = hub.getMobilizedBodyIndex();
  }
  return r;
}

void resolveRotorIndices(const SimbodyMatterSubsystem& matter, const State& s, RotorBodies& r) {
  const MobilizedBody& m = matter.getMobilizedBody(r.motor);
  r.u_motor = int(m.getFirstUIndex(s));
  r.q_motor = int(m.getFirstQIndex(s));
  if (r.hub.isValid()) {
    const MobilizedBody& h = matter.getMobilizedBody(r.hub);
    r.u_hub = int(h.getFirstUIndex(s));
    r.q_hub = int(h.getFirstQIndex(s));
  }
}

void RotorCoupling::addMobilityForces(const double* q, const double* u, const double* z,
                                      double* f) const {
  for (const RotorLoad& r : rotors_) {
    const double w = u[r.u_motor];
    f[r.u_motor] += -r.B_Nms_rad * w - r.T_load_Nm;
    const int ul = r.u_hub >= 0 ? r.u_hub : r.u_motor;  // the blades carry the air load
    f[ul] -= r.K_quad_Nms2 * u[ul] * std::fabs(u[ul]);
    if (r.u_hub >= 0) {  // torsional spring-damper between motor rotor and hub
      const double t_hub = r.k_hub_Nm_rad * (q[r.q_motor] - q[r.q_hub]) +
                           r.c_hub_Nms_rad * (w - u[r.u_hub]);
      f[r.u_motor] -= t_hub;
      f[r.u_hub] += t_hub;
    }
  }
  for (const MotorDrive& d : drives_)
    f[rotors_[d.rotor].u_motor] += hy_motor_torque(&d.motor, z[d.z_pressure]);
}

void RotorCoupling::calcForce(const State& s, Vector_<SpatialVec>&, Vector_<Vec3>&,
                              Vector& mobilityForces) const {
  addMobilityForces(&s.getQ()[0], &s.getU()[0], &z_->plantZ(s)[0], &mobilityForces[0]);
}

Real RotorCoupling::calcPotentialEnergy(const State& s) const {
  const Vector& q = s.getQ();
  Real pe = 0;
  for (const RotorLoad& r : rotors_)
    if (r.u_hub >= 0) {
      const double d = q[r.q_motor] - q[r.q_hub];
      pe += 0.5 * r.k_hub_Nm_rad * d * d;
    }
  return pe;
}

}  // namespace ht
