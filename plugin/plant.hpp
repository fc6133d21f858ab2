// plant.hpp -- the Simbody subsystem that owns the hydraulic and thermal states,
// and the controller's periodic event handler.
#ifndef HT_PLANT_HPP
#define HT_PLANT_HPP

#include "world.hpp"

namespace ht {

class PlantGuts : public SimTK::Subsystem::Guts, public ZSource {
 public:
  explicit PlantGuts(const ht_world* w) : Guts("hydrotherm plant", HT_VERSION_STRING), w_(w) {}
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
  const ht_world* w_;
  mutable SimTK::DiscreteVariableIndex inputs_, memory_;
};

class PlantSubsystem : public SimTK::Subsystem {
 public:
  PlantSubsystem(SimTK::MultibodySystem& sys, const ht_world* w) {
    adoptSubsystemGuts(new PlantGuts(w));
    sys.adoptSubsystem(*this);
  }
  const PlantGuts& guts() const { return static_cast<const PlantGuts&>(getSubsystemGuts()); }
};

// The controller as a discrete-time event handler.  The CVODE runner calls
// handleEvent at every sample time; Simbody's TimeStepper does the same for the
// Simbody integrators.
class ControllerHandler : public SimTK::PeriodicEventHandler {
 public:
  ControllerHandler(ht_world* w, double period) : PeriodicEventHandler(period), w_(w) {}
  void handleEvent(SimTK::State& s, SimTK::Real accuracy, bool& shouldTerminate) const override {
    controlSample(w_, s);
  }

 private:
  ht_world* w_;
};

}  // namespace ht

#endif
