/* config.h -- the configuration (parameter set + scenario) behind ht_config.
 *
 * Every scalar is one documented key of the table in config.c; the enum below
 * indexes it.  Schedules (input steps) sit beside the scalars.  Internal to the
 * library: programs use the ht_config_* functions of hydrotherm.h.
 */
#ifndef HT_CONFIG_INTERNAL_H
#define HT_CONFIG_INTERNAL_H

#include "hydrotherm/hydrotherm.h"

#ifdef __cplusplus
extern "C" {
#endif

/* X-macro of the keys: X(ID, name, unit, default, min, max, source, doc) */
#include "config_keys.def"

typedef enum ht_key_id {
#define HT_KEY(id, name, unit, def, lo, hi, src, doc) id,
  HT_CONFIG_KEYS(HT_KEY)
#undef HT_KEY
  HT_NKEYS
} ht_key_id;

enum { HT_IN_Q_IN, HT_IN_V_RAM, HT_IN_T_AMB, HT_IN_U_FAN, HT_IN_U_PUMP, HT_NINPUTS };

typedef struct ht_schedule {
  int n;
  ht_step step[HT_MAX_STEPS];
  /* 1 where a step's value is the key's base value plus an offset (a
   * disturbance window over Q_in_W or v_ram_ms): setting the base key later
   * moves such steps with it */
  unsigned char on_base[HT_MAX_STEPS];
} ht_schedule;

struct ht_config {
  double v[HT_NKEYS];                /* scalar values, SI                     */
  unsigned char set_by_user[HT_NKEYS];/* 1 where a file or --set gave it     */
  ht_schedule sched[HT_NINPUTS];     /* step schedules of the inputs          */
  char name[128];                    /* scenario name                         */
  char source[512];                  /* file it was loaded from (or "")       */
};

/* Input index of a schedule name ("Q_in_W", ...), or -1. */
int ht_input_index(const char* name);
const char* ht_input_name(int i);

/* Parses a value text for key (numbers, or servo/poppet, pid/open_loop). */
int ht_config_parse_value(const char* key, const char* text, double* out, char* err,
                          size_t errlen);

/* ht_config_add_step with the on_base mark (see ht_schedule). */
int ht_config_add_step_on_base(ht_config* c, const char* input, double t_s, double value,
                               int on_base);

/* Value of a step schedule at time t (the last step with t_s <= t), or def. */
double ht_schedule_value(const ht_schedule* s, double t, double def);

/* snprintf into a caller's error buffer (err may be NULL). */
void ht_format_error(char* err, size_t len, const char* fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Shafts of a program's own Simbody system (simbody.hpp) already in a world:
 * ht_bench_build uses rotors "fan" and "pump" given so, with the scenario's loads. */
ht_rotor* ht_world_shaft_(ht_world* w, const char* name);
int ht_shaft_set_loads_(ht_world* w, ht_rotor* r, const ht_rotor_params* p);

/* The plant as a function (for linearization; CVODE worlds only).  y = [q, u,
 * z] as the integrator sees it (ht_world_state_size_ entries, named by
 * ht_world_state_name_); the held inputs are HT_LIN_NINPUTS values named by
 * ht_lin_input_name_ (u_fan_V, u_pump_V, Q_in_W, v_ram_ms, T_amb_K).
 * ht_world_get_y_ gives the current y and inputs (in may be NULL);
 * ht_world_eval_ gives ydot = f(y, in) through Simbody's realize path and the
 * signals at (y, in) (ydot or sig may be NULL) without touching the world's
 * state. */
enum { HT_LIN_NINPUTS = 5 };
const char* ht_lin_input_name_(int i);
int ht_world_state_size_(const ht_world* w);
const char* ht_world_state_name_(const ht_world* w, int i);
int ht_world_get_y_(const ht_world* w, double* y, double* in);
int ht_world_eval_(ht_world* w, const double* y, const double* in, double* ydot, double* sig);

/* The controller parameters of the thesis bench from a configuration. */
void ht_bench_controller_params(const ht_config* c, ht_controller_params* p);

#ifdef __cplusplus
}
#endif
#endif
