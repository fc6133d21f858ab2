// fan_gear.cpp -- hydrotherm's plant in a Simbody program's own system: the
// thesis bench's fan driven by its hydraulic motor through a compliant shaft
// and a gear stage, all ordinary Simbody parts, integrated by Simbody's
// RungeKuttaMerson under its TimeStepper.
//
// The program's parts:
//   motor   Pin to Ground: the gear motor's rotor (J_motor)
//   twist   Pin on the motor: the compliant shaft's twist, a torsional spring
//           k_shaft and damper c_shaft (Force::MobilityLinearSpring/Damper)
//   fan     Pin to Ground beside it: the fan blades (the thesis's J_fan)
//   gear    Constraint::CoordinateCoupler: q_fan = ratio (q_motor + q_twist)
//   pump    Pin to Ground: the coolant pump (J_pump), driven directly
// hydrotherm's Plant adds the thesis bench (Test 1: 12 kW, PID to 322 K) on
// shafts "fan" (drive: the motor, load: the fan blades) and "pump".
//
// usage: fan_gear [SECONDS [RATIO [K_SHAFT [PERIOD_S]]]]
//        (defaults 400 s, 1.5, 50 N.m/rad, the controller's 0.01 s)
// Prints the speeds and temperatures every 50 s, then a line that checks the
// gear: the fan turns `ratio` times as fast as the motor at the end.
#include <hydrotherm/simbody.hpp>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <vector>

using namespace SimTK;

static Body::Rigid disc(double J) { return Body::Rigid(MassProperties(1.0, Vec3(0), Inertia(0.5 * J, 0.5 * J, J))); }

int main(int argc, char** argv) {
  const double T_end = argc > 1 ? std::atof(argv[1]) : 400.0;
  const double ratio = argc > 2 ? std::atof(argv[2]) : 1.5;
  const double k_shaft = argc > 3 ? std::atof(argv[3]) : 50.0, c_shaft = 0.01;
  ht_config* cfg = ht_config_create();
  char err[256];
  if (argc > 4 && ht_config_set(cfg, "period_s", std::atof(argv[4]), err, sizeof err)) {
    std::fprintf(stderr, "fan_gear: %s\n", err);
    return 2;
  }
  double J_fan = 0, J_pump = 0;
  ht_config_get(cfg, "J_fan_kgm2", &J_fan);
  ht_config_get(cfg, "J_pump_kgm2", &J_pump);

  MultibodySystem sys;
  SimbodyMatterSubsystem matter(sys);
  GeneralForceSubsystem forces(sys);
  MobilizedBody::Pin motor(matter.Ground(), Transform(), disc(0.2 * J_fan), Transform());
  MobilizedBody::Pin twist(motor, Transform(), disc(0.05 * J_fan), Transform());
  Force::MobilityLinearSpring(forces, twist, MobilizerQIndex(0), k_shaft, 0.0);
  Force::MobilityLinearDamper(forces, twist, MobilizerUIndex(0), c_shaft);
  MobilizedBody::Pin fan(matter.Ground(), Transform(Vec3(0.3, 0, 0)), disc(J_fan), Transform());
  const std::vector<MobilizedBodyIndex> coupled = {motor.getMobilizedBodyIndex(), twist.getMobilizedBodyIndex(),
                                                   fan.getMobilizedBodyIndex()};
  const std::vector<MobilizerQIndex> coords(3, MobilizerQIndex(0));
  Constraint::CoordinateCoupler gear(matter, new Function::Linear(Vector(Vec4(ratio, ratio, -1.0, 0.0))),
                                     coupled, coords);
  MobilizedBody::Pin pump(matter.Ground(), Transform(Vec3(-0.3, 0, 0)), disc(J_pump), Transform());

  hydrotherm::Plant plant;
  const ht_rotor_params none = {};
  if (!plant.addShaft("fan", motor, MobilizerUIndex(0), fan, MobilizerUIndex(0), none) ||
      !plant.addShaft("pump", pump, MobilizerUIndex(0), none) || ht_bench_build(plant.builder(), cfg, nullptr) ||
      plant.addTo(sys, matter, forces)) {
    std::fprintf(stderr, "fan_gear: %s\n", ht_world_errmsg(plant.builder()));
    return 1;
  }
  State s = sys.realizeTopology();
  sys.realizeModel(s);
  if (plant.initialize(s)) {
    std::fprintf(stderr, "fan_gear: %s\n", ht_world_errmsg(plant.builder()));
    return 1;
  }
  // Simbody restarts its integrator after every controller sample (100 per
  // second); the explicit Runge-Kutta-Merson restarts cheaper than CPodes here
  RungeKuttaMersonIntegrator integ(sys);
  integ.setAccuracy(1e-6);
  TimeStepper ts(sys, integ);
  ts.initialize(s);
  std::printf("    t_s  motor_rpm    fan_rpm   pump_rpm  T_engine_K  p_load_fan_MPa\n");
  for (double t = 50.0; t <= T_end + 1e-9; t += 50.0) {
    ts.stepTo(t);
    const State& st = integ.getState();
    sys.realize(st, Stage::Velocity);
    std::printf("%7.1f %10.2f %10.2f %10.2f %11.4f %15.4f\n", st.getTime(), plant.signal(st, "fan_motor_rpm"),
                plant.signal(st, "fan_rpm"), plant.signal(st, "pump_rpm"), plant.signal(st, "T_engine_K"),
                1e-6 * plant.signal(st, "p_load_fan_Pa"));
  }
  const State& st = integ.getState();
  const double wm = plant.signal(st, "fan_motor_rpm"), wf = plant.signal(st, "fan_rpm");
  const bool ok = wm > 100 && std::fabs(wf / wm - ratio) < 0.02 * ratio;
  std::printf("fan/motor speed ratio %.4f (gear %.4f): %s\n", wf / wm, ratio, ok ? "PASS" : "FAIL");
  ht_config_free(&cfg);
  return ok ? 0 : 1;
}
