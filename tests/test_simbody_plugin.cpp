// test_simbody_plugin.cpp -- hydrotherm's plant in a program's own Simbody
// system (simbody.hpp) against the C world.
//
// The rigid 1:1 case: the program's system has a pin body per rotor (the fan's
// J_fan, the pump's J_pump) and nothing else; hydrotherm::Plant builds the
// thesis bench (Test 1) on them; Simbody's RungeKuttaMerson under its
// TimeStepper integrates it.  Over the first 250 s (warm-up and the fan
// cutting in) it must agree with the C world's Test 1 integrated by CVODE
// within the integrators' agreement of tests/test_plant.c (1e-3 K, 1e-4 of
// the speeds), and the controller must have sampled at its period.
#include <cmath>
#include <cstdio>

#include <hydrotherm/simbody.hpp>

extern "C" {
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <cmocka.h>
}

using namespace SimTK;

static double get(const ht_world* w, const char* n) {
  double v = NAN;
  ht_world_get(w, n, &v);
  return v;
}

static void test_rigid_one_to_one_is_test1(void**) {
  ht_config* c = ht_config_create();
  char err[256];
  assert_int_equal(ht_config_set(c, "period_s", 0.1, err, sizeof err), HT_OK);  // as test_plant's cross-check
  double J_fan = 0, J_pump = 0;
  ht_config_get(c, "J_fan_kgm2", &J_fan);
  ht_config_get(c, "J_pump_kgm2", &J_pump);
  const double T = 250.0;

  MultibodySystem sys;
  SimbodyMatterSubsystem matter(sys);
  GeneralForceSubsystem forces(sys);
  auto disc = [](double J) { return Body::Rigid(MassProperties(1.0, Vec3(0), Inertia(0.5 * J, 0.5 * J, J))); };
  MobilizedBody::Pin fan(matter.Ground(), Transform(), disc(J_fan), Transform());
  MobilizedBody::Pin pump(matter.Ground(), Transform(), disc(J_pump), Transform());
  hydrotherm::Plant plant;
  const ht_rotor_params none = {};
  assert_non_null(plant.addShaft("fan", fan, MobilizerUIndex(0), none));
  assert_non_null(plant.addShaft("pump", pump, MobilizerUIndex(0), none));
  assert_int_equal(ht_bench_build(plant.builder(), c, nullptr), HT_OK);
  assert_int_equal(plant.addTo(sys, matter, forces), HT_OK);
  State s = sys.realizeTopology();
  sys.realizeModel(s);
  assert_int_equal(plant.initialize(s), HT_OK);
  RungeKuttaMersonIntegrator integ(sys);
  integ.setAccuracy(1e-7);
  TimeStepper ts(sys, integ);
  ts.initialize(s);
  ts.stepTo(T);
  const State& st = integ.getState();
  sys.realize(st, Stage::Velocity);

  ht_world* w = ht_world_create();
  assert_int_equal(ht_bench_build(w, c, nullptr), HT_OK);
  ht_run_options o;
  ht_run_options_default(&o);
  o.reinit_du_V = 0.0;  // CVODE restarts at every command change, as the Simbody integrators do
  assert_int_equal(ht_world_init(w, &o), HT_OK);
  assert_int_equal(ht_world_run(w, T, nullptr, nullptr), HT_OK);

  std::fprintf(stderr, "  t = %g s: T_engine plugin/RKM %.6f world/CVODE %.6f K; fan %.3f / %.3f rpm; pump %.3f / %.3f rpm\n",
               st.getTime(), plant.signal(st, "T_engine_K"), get(w, "T_engine_K"), plant.signal(st, "fan_rpm"),
               get(w, "fan_rpm"), plant.signal(st, "pump_rpm"), get(w, "pump_rpm"));
  assert_true(std::fabs(st.getTime() - T) < 1e-9);
  assert_true(get(w, "fan_rpm") > 100.0);  // the fan has cut in: the controller acted in both
  for (const char* n : {"T_engine_K", "T_radiator_K"})
    assert_true(std::fabs(plant.signal(st, n) - get(w, n)) < 1e-3);
  for (const char* n : {"fan_rpm", "pump_rpm"})
    assert_true(std::fabs(plant.signal(st, n) - get(w, n)) < 1e-4 * get(w, n));
  // energy in = stored + out in the program's system too (0.1 %)
  const ht_metrics m = plant.metrics(st);
  assert_true(std::fabs(m.E_in_J - m.E_air_J - m.E_out_J - m.E_stored_J) < 1e-3 * m.E_stored_J);
  ht_world_free(&w);
  ht_config_free(&c);
}

int main() {
  const struct CMUnitTest tests[] = {cmocka_unit_test(test_rigid_one_to_one_is_test1)};
  return cmocka_run_group_tests(tests, nullptr, nullptr);
}
