/* hydrotherm_rig.h -- the thesis bench assembled from a configuration (plugin/rig) */
#ifndef HYDROTHERM_RIG_H
#define HYDROTHERM_RIG_H

#include "hydrotherm/hydrotherm_config.h"
#include "hydrotherm/hydrotherm_world.h"

#ifdef __cplusplus
extern "C" {
#endif

/* Assembles the thesis bench (fan and pump rotors and circuits, engine and
 * radiator nodes, coolant loop, radiator air, heater, Q_out, controller) from
 * a configuration into an empty world.  io: as in ht_controller_add. */
int ht_bench_build(ht_world* w, const ht_config* c, const ht_io* io);

/* The scenario's control law (the object `run` simulates: PID, PID duty through
 * the PWM poppet drive, open-loop schedule and sines), with its heater and
 * command schedules.  Free with ht_controller_free. */
int ht_bench_controller_create(const ht_config* c, ht_controller* out);

#ifdef __cplusplus
}
#endif

#endif /* HYDROTHERM_RIG_H */
