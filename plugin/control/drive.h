/* drive.h -- the built-in law's outputs for a command another law chose
 * (the model-based laws of plugin/linear reuse the heater schedule and the
 * PWM poppet drive).  Internal to the library. */
#ifndef HT_DRIVE_H
#define HT_DRIVE_H

#include "hydrotherm/hydrotherm_controller.h"

#ifdef __cplusplus
extern "C" {
#endif

/* c: a built-in law (ht_controller_create), x its state.  Sets a's heater
 * power from c's schedule at t; on poppet valves the pump's duty (duty_pump)
 * and the PWM drive for a->duty_fan at this sample (the edges then come from
 * c's next_event/event on the same x); clamps like the built-in law.  The
 * PID of c is not run.  HT_OK, or HT_EINVAL if c is not a built-in law. */
int ht_controller_drive(const ht_controller* c, double* x, double t, ht_actuators* a);

#ifdef __cplusplus
}
#endif
#endif
