// plant.hpp -- the Simbody subsystem that owns the hydraulic and thermal states,
// and the controller's periodic event handler.
#ifndef HT_PLANT_HPP
#define HT_PLANT_HPP

#include <cmath>

#include "world.hpp"

namespace ht {

class PlantGuts : public SimTK::Subsystem::Guts, public ZSource {
 public:
  explicit PlantGuts(const Model* m) : Guts("hydrotherm plant", ht_version()), w_(m) {}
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

// The controller as a discrete-time event handler: at each sample it runs
// controlSample on the state, with the simulated plant as its I/O; between
// samples it is also due at the law's output changes (PWM edges) and applies
// them.  Simbody's TimeStepper calls it when a program integrates its own
// system (simbody.hpp); hydrotherm's own runners call controlSample and
// controlEvents directly at the same times (with the world's I/O and clock).
class ControllerHandler : public SimTK::PeriodicEventHandler {
 public:
  ControllerHandler(const Model* m, double period) : PeriodicEventHandler(period), m_(m) {}
  SimTK::Real getNextEventTime(const SimTK::State& s, bool includeCurrentTime) const override {
    const double ts = PeriodicEventHandler::getNextEventTime(s, includeCurrentTime);
    const double te = controlNextEvent(*m_, s, s.getTime());
    const bool ok = includeCurrentTime ? te >= s.getTime() : te > s.getTime();
    return ok && te < ts ? te : ts;
  }
  void handleEvent(SimTK::State& s, SimTK::Real accuracy, bool& shouldTerminate) const override {
    (void)accuracy;
    const double t = s.getTime(), h = getEventInterval();
    const double k = std::floor(t / h + 0.5);
    if (std::fabs(t - k * h) <= 1e-9 * h) {
      if (controlSample(*m_, s, t, nullptr) < 0) shouldTerminate = true;
    } else {
      controlEvents(*m_, s, t, nullptr);
    }
  }

 private:
  const Model* m_;
};

}  // namespace ht

#endif
