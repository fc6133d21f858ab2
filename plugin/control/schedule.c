/* schedule.c -- input names and step schedules (schedule.h). */
#include "schedule.h"

#include <string.h>

static const char* const k_inputs[HT_NINPUTS] = {"Q_in_W", "v_ram_ms", "T_amb_K", "u_fan_V", "u_pump_V"};

int ht_input_index(const char* name) {
  for (int i = 0; name && i < HT_NINPUTS; ++i)
    if (strcmp(k_inputs[i], name) == 0) return i;
  return -1;
}

const char* ht_input_name(int i) { return (i >= 0 && i < HT_NINPUTS) ? k_inputs[i] : NULL; }

double ht_schedule_value(const ht_schedule* s, double t, double def) {
  double v = def;
  for (int k = 0; k < s->n && s->step[k].t_s <= t; ++k) v = s->step[k].value;
  return v;
}
