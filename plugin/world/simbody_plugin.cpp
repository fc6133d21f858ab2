// simbody_plugin.cpp -- hydrotherm::Plant (simbody.hpp): the model of a world
// attached to a program's own Simbody system with the same attachModel and
// resolveModel that ht_world_init uses on a system of its own.
#include "hydrotherm/simbody.hpp"

#include <cmath>

#include "plant.hpp"
#include "world.hpp"

using namespace SimTK;

namespace hydrotherm {

Plant::Plant() : w_(ht_world_create()) {
  if (!w_) throw std::bad_alloc();
}

Plant::~Plant() { ht_world_free(&w_); }

ht_rotor* Plant::addShaft(const char* name, const MobilizedBody& drive, MobilizerUIndex drive_u,
                          const ht_rotor_params& p) {
  return ht::addShaft(w_, name, drive.getMobilizedBodyIndex(), int(drive_u), MobilizedBodyIndex(), 0, &p);
}

ht_rotor* Plant::addShaft(const char* name, const MobilizedBody& drive, MobilizerUIndex drive_u,
                          const MobilizedBody& load, MobilizerUIndex load_u, const ht_rotor_params& p) {
  return ht::addShaft(w_, name, drive.getMobilizedBodyIndex(), int(drive_u), load.getMobilizedBodyIndex(),
                      int(load_u), &p);
}

int Plant::addTo(MultibodySystem& sys, SimbodyMatterSubsystem& matter, GeneralForceSubsystem& forces) {
  if (attached_ || w_->initialized) return ht::fail(w_, HT_ESTATE, "Plant::addTo: already added to a system");
  if (w_->m->rotors.empty()) return ht::fail(w_, HT_EINVAL, "Plant::addTo: the plant has no rotor");
  if (int rc = ht::prepareLaw(w_)) return rc;
  try {
    ht::attachModel(*w_->m, sys, matter, forces);
  } catch (const std::exception& e) {
    return ht::fail(w_, HT_EINVAL, "Plant::addTo: Simbody: %s", e.what());
  }
  attached_ = true;
  w_->initialized = true;  // no more components
  return HT_OK;
}

int Plant::initialize(State& s) {
  if (!attached_) return ht::fail(w_, HT_ESTATE, "Plant::initialize: call addTo first");
  // the matter subsystem of the program's system
  const MultibodySystem& sys = MultibodySystem::downcast(w_->m->plant->getSystem());
  try {
    ht::resolveModel(*w_->m, sys.getMatterSubsystem(), s);
  } catch (const std::exception& e) {
    return ht::fail(w_, HT_EINVAL, "Plant::initialize: %s", e.what());
  }
  return HT_OK;
}

int Plant::signalCount() const { return int(w_->m->sigdefs.size()); }

const char* Plant::signalName(int i) const {
  return i >= 0 && i < signalCount() ? w_->m->sigdefs[i].name.c_str() : nullptr;
}

double Plant::signal(const State& s, const char* name) const {
  const int i = ht_world_signal_index(w_, name);
  if (i < 0) return NAN;
  std::vector<double> v(w_->m->sigdefs.size());
  ht::computeSignals(*w_->m, s, s.getTime(), nullptr, v.data(), v.size());
  return v[size_t(i)];
}

ht_metrics Plant::metrics(const State& s) const {
  ht_metrics m{};
  m.ess_K = m.emax_K = m.t_reach_s = NAN;
  const double t = s.getTime();
  auto get = [&](const char* n) { return signal(s, n); };
  m.pavg_W = t > 0 ? get("E_hyd_J") / t : 0.0;
  m.E_in_J = get("E_in_J");
  m.E_air_J = get("E_air_J");
  m.E_out_J = get("E_out_J");
  double E = 0;
  for (const ht::NodeDef& n : w_->m->nodes) E += n.C_JK * w_->m->plant->guts().plantZ(s)[n.z_T];
  m.E_stored_J = E - w_->m->stored0_J;
  return m;
}

}  // namespace hydrotherm
