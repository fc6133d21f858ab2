/* schedule.h -- the plant's scheduled inputs: which there are, and step
 * schedules of their values.  Internal to the library.
 *
 * The inputs: Q_in_W (the heater power a controller asks for), v_ram_ms and
 * T_amb_K (the plant's environment), u_fan_V and u_pump_V (open-loop
 * commands).  A schedule holds steps in time order; its value at t is that of
 * the last step at or before t. */
#ifndef HT_SCHEDULE_H
#define HT_SCHEDULE_H

#include "hydrotherm/hydrotherm_controller.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { HT_IN_Q_IN, HT_IN_V_RAM, HT_IN_T_AMB, HT_IN_U_FAN, HT_IN_U_PUMP, HT_NINPUTS };

typedef struct ht_schedule {
  int n;
  ht_step step[HT_MAX_STEPS];
  /* 1 where a step's value is the key's base value plus an offset (a
   * disturbance window over Q_in_W or v_ram_ms): setting the base key later
   * moves such steps with it */
  unsigned char on_base[HT_MAX_STEPS];
} ht_schedule;

/* Input index of a schedule name ("Q_in_W", ...), or -1. */
int ht_input_index(const char* name);
const char* ht_input_name(int i);

/* Value of a step schedule at time t (the last step with t_s <= t), or def. */
double ht_schedule_value(const ht_schedule* s, double t, double def);

#ifdef __cplusplus
}
#endif
#endif
