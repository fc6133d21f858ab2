/* world_internal.h -- C entry points of the world for other parts of the
 * library and its tests (not part of the public API). */
#ifndef HT_WORLD_INTERNAL_H
#define HT_WORLD_INTERNAL_H

#include "hydrotherm/hydrotherm_world.h"

#ifdef __cplusplus
extern "C" {
#endif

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

/* Hands a control law to the world, which frees it with its model (the law
 * a scenario names, made by ht_scenario_build); *c is emptied.  As
 * ht_world_set_controller otherwise. */
int ht_world_adopt_controller_(ht_world* w, ht_controller* c);

/* The configuration names a law this part cannot make (what: "controller
 * lqi"): ht_world_init fails until a law is set (ht_world_set_controller,
 * ht_scenario_build), so the built-in law never runs in its place. */
void ht_world_require_law_(ht_world* w, const char* what);

/* Sets the world's error message (ht_world_errmsg) from a part that builds
 * it; returns code. */
int ht_world_fail_(ht_world* w, int code, const char* msg);

/* 0 when the two worlds' data are the same bit for bit (every field of the
 * run data, the State's continuous states and held inputs, every signal, the
 * solver counters and the metrics); else 1 with the first that differs named
 * in what. */
int ht_world_data_diff_(const ht_world* a, const ht_world* b, char* what, size_t n);

#ifdef __cplusplus
}
#endif
#endif
