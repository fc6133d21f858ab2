// plant.hpp -- the Simbody subsystem that owns the hydraulic and thermal states,
// and the controller's periodic event handler.
#ifndef HT_PLANT_HPP
#define HT_PLANT_HPP

#include "world.hpp"

namespace ht {

class PlantGuts : public SimTK::Subsystem::Guts, public ZSource {
 public:
  explicit PlantGuts(const Model* m) : Guts("hydrotherm plant", HT_VERSION_STRING), w_(m) {}
  PlantGuts* cloneImpl() const override { return new PlantGuts(*this); }
  int realizeSubsystemTopologyImpl(SimTK::State& s) const override;
  // Unit changes per z for the Simbody integrators' error norm (after Model).
  void setZWeights(SimTK::State& s) const;
  int realizeSubsystemAccelerationImpl(const SimTK::State& s) const override;
  const SimTK::Vector& plantZ(const SimTK::State& s) const override { return getZ(s); }

  // The plant equations: z rates from the rotor speeds u, the plant z and the
  // inputs.  Shared by realizeAcceleration and the signal evaluation.
  void rates(const double* u, const double* z, const PlantInputs& in, double* zdot) const;

  SimTK::DiscreteVariableIndex inputsIndex() const { return inputs_; }
  SimTK::DiscreteVariableIndex memoryIndex() const { return memory_; }

 private:
  const Model* w_;
  mutable SimTK::DiscreteVariableIndex inputs_, memory_;
};

class PlantSubsystem : public SimTK::Subsystem {
 public:
  PlantSubsystem(SimTK::MultibodySystem& sys, const Model* m) {
    adoptSubsystemGuts(new PlantGuts(m));
    sys.adoptSubsystem(*this);
  }
  const PlantGuts& guts() const { return static_cast<const PlantGuts&>(getSubsystemGuts()); }
};

// The controller as a discrete-time event handler: each sample runs
// controlSample on the state, with the simulated plant as its I/O.  Simbody's
// TimeStepper calls it for the Simbody integrators; hydrotherm's own runners
// call controlSample directly at the same times (with the world's I/O, and the
// world's clock where the State's time is kept lazily).
class ControllerHandler : public SimTK::PeriodicEventHandler {
 public:
  ControllerHandler(const Model* m, double period) : PeriodicEventHandler(period), m_(m) {}
  void handleEvent(SimTK::State& s, SimTK::Real accuracy, bool& shouldTerminate) const override {
    if (controlSample(*m_, s, s.getTime(), nullptr) < 0) shouldTerminate = true;
  }

 private:
  const Model* m_;
};

}  // namespace ht

#endif
