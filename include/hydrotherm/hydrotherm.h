/* hydrotherm.h -- the public C API of hydrotherm.
 *
 * hydrotherm simulates, controls and drives hydraulically actuated engine-cooling
 * systems (Frick, Clemson 2007): a radiator fan and a coolant pump spun by
 * hydraulic gear motors through flow-control valves, an engine (heater block),
 * a radiator, and a PID temperature controller.
 *
 * A program builds a plant from components in a world (rotors, hydraulic
 * circuits attached to rotors, thermal nodes and the flow maps that couple
 * them, a controller with its period and I/O), initializes it, then steps or
 * runs it and reads signals by name.  The thesis bench is one such assembly
 * (ht_bench_build).  Rotors are Simbody bodies; the coupled system is integrated
 * by SUNDIALS CVODE (BDF), or by Simbody's RungeKuttaMerson / CPodes for
 * cross-checks.
 *
 * Conventions
 *   - SI units everywhere (Pa, m^3/s, rad/s, K, W, J/K, kg.m^2); a name carries
 *     its unit where a mix-up is likely (p_supply_Pa, J_kgm2).
 *   - Functions return int codes: HT_OK (0) on success, negative on failure
 *     (ht_code_name names them); a world keeps a message for its last failure
 *     (ht_world_errmsg).  The library never exits and never prints unless asked.
 *   - Opaque handles; whoever creates, frees (ht_world_free frees and NULLs).
 *     Component handles belong to their world and die with it.
 *   - No global mutable state: two worlds in one process do not interfere.
 *
 * Headers.  This one includes the C API of libhydrotherm as it always has:
 * hydrotherm_core.h (what libhydrotherm_core provides: hydrotherm_base.h,
 * _controller.h, _world.h, _radiator.h, _config.h, _rig.h), scenario files
 * (hydrotherm_config_yaml.h), bench I/O (hydrotherm_bench.h), result files
 * (hydrotherm_results.h, hydrotherm_files.h) and runs into sinks
 * (hydrotherm_run.h).  Model-based control, the
 * linear model, the studies and calibration have their own headers
 * (hydrotherm_control.h, _linear.h, _studies.h, _calib.h).  No header
 * includes this one: each includes the headers of what it uses.
 */
#ifndef HYDROTHERM_H
#define HYDROTHERM_H

#include "hydrotherm/hydrotherm_core.h"
#include "hydrotherm/hydrotherm_config_yaml.h"
#include "hydrotherm/hydrotherm_bench.h"
#include "hydrotherm/hydrotherm_results.h"
#include "hydrotherm/hydrotherm_run.h"
#include "hydrotherm/hydrotherm_view.h"

#endif /* HYDROTHERM_H */
