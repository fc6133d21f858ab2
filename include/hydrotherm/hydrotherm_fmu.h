/* hydrotherm_fmu.h -- the plant as a Functional Mock-up Unit (fmu/): the FMU's
 * variables, made from the library's own lists, and the writer of an FMI 2.0
 * co-simulation FMU, or an FMI 3.0 one (`hydrotherm fmu`, docs/fmu.md).  In
 * libhydrotherm.
 *
 * The variables of a scenario's FMU come from three lists of the library and
 * one of this header, never from a list of names written for the FMU:
 *   parameters  every key of the key table (ht_key_at) but control: start the
 *               scenario's value, min/max the key's range (an enumerated key
 *               or a flag takes its integer codes, as in --set); fixed (the
 *               model is compiled when the instance is initialized); and in
 *               control's place external_control (Boolean): the importer
 *               writes the actuators (control = external) or the scenario's
 *               law drives them;
 *   inputs      the world's actuator vector (ht_world_actuator_info): valve
 *               commands, coil outputs, heater power; their start is what the
 *               plant holds at t = 0; and the environment
 *               (HT_WORLD_ENVIRONMENT_LIST: ambient temperature, ram-air
 *               speed), which holds the importer's value from the first
 *               change on, whoever drives the actuators;
 *   outputs     every world signal (ht_world_signal_name/_unit): temperatures,
 *               speeds, pressures, flows, powers, energies; and the run
 *               metrics so far (HT_FMU_METRIC_LIST).
 * Value references are a base per kind plus the index in the list it comes
 * from (key index, actuator id, signal index, metric index); the lists only
 * grow at their end, so a reference stays (tests/fmu_vr.txt holds them and
 * tests/fmu.sh fails if one moved).
 */
#ifndef HYDROTHERM_FMU_H
#define HYDROTHERM_FMU_H

#include <stddef.h>

#include "hydrotherm/hydrotherm_base.h"
#include "hydrotherm/hydrotherm_config.h"
#include "hydrotherm/hydrotherm_world.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The value-reference bases. */
#define HT_FMU_VR_PARAM 1000000u    /* + the key's index in the key table    */
#define HT_FMU_VR_INPUT 2000000u    /* + the actuator id                     */
#define HT_FMU_VR_OUTPUT 3000000u   /* + the signal index                    */
#define HT_FMU_VR_METRIC 4000000u   /* + the metric's index below            */
#define HT_FMU_VR_SWITCH 5000000u   /* external_control                      */
#define HT_FMU_VR_ENV 6000000u      /* + the index in HT_WORLD_ENVIRONMENT_LIST */

/* The run metrics an FMU reports so far: X(NAME, UNIT, FIELD of ht_metrics,
 * MEANING).  Append only (the index is the value reference's). */
#define HT_FMU_METRIC_LIST(X)                                                           \
  X("e_ss_K", "K", ess_K, "steady-state error so far: max |T_e - T_ref| over the last quarter") \
  X("e_max_K", "K", emax_K, "max |T_e - T_ref| after T_e first reached T_ref, so far")   \
  X("P_avg_W", "W", pavg_W, "average hydraulic power so far")                            \
  X("t_reach_s", "s", t_reach_s, "when T_e first reached T_ref (-1: not yet)")

typedef enum ht_fmu_kind {
  HT_FMU_PARAM = 0,   /* a key of the key table (index: its index)           */
  HT_FMU_INPUT = 1,   /* an actuator (index: its id)                         */
  HT_FMU_OUTPUT = 2,  /* a world signal (index: its signal index)            */
  HT_FMU_METRIC = 3,  /* a metric (index: in HT_FMU_METRIC_LIST)             */
  HT_FMU_SWITCH = 4,  /* external_control (Boolean parameter)                */
  HT_FMU_ENV = 5      /* an environment input (index: in
                         HT_WORLD_ENVIRONMENT_LIST; ht_world_set_environment) */
} ht_fmu_kind;

typedef struct ht_fmu_var {
  char name[112];      /* the FMI name: p.KEY, u.ACTUATOR, y.SIGNAL, y.METRIC,
                          external_control, u.T_amb_K, u.v_ram_ms             */
  unsigned vr;         /* value reference                                     */
  ht_fmu_kind kind;
  int index;           /* in the list the variable comes from                 */
  int boolean;         /* 1: a Boolean variable (else Real)                   */
  int discrete;        /* 1: changes at instants only (coil outputs, metrics) */
  const char* unit;    /* NULL: none (dimensionless)                          */
  double start;        /* parameters and inputs (NaN: none, outputs)          */
  double min, max;     /* the range (-inf/+inf: none)                         */
  const char* doc;     /* the description (static or borrowed from the world) */
} ht_fmu_var;

/* The variables of the FMU of configuration c whose world w is built from c
 * (ht_scenario_build) and initialized; in value-reference order (parameters,
 * actuators, signals, metrics, external_control, environment).  *out is
 * malloc'd (free it); returns the count or a negative code with err. */
int ht_fmu_variables(const ht_config* c, const ht_world* w, ht_fmu_var** out, char* err,
                     size_t errlen);

/* What `hydrotherm fmu` writes. */
typedef struct ht_fmu_spec {
  const char* scenario_path; /* the scenario file (NULL: built-in Test 1)      */
  const char* params_path;   /* a --params overlay, or NULL                    */
  const char* const* sets;   /* "KEY=VALUE" overrides, applied in order        */
  int nsets;
  const char* out_path;      /* NAME.fmu: NAME is the model identifier (a C
                                identifier: letters, digits, _)               */
  const char* runtime_path;  /* the FMU's shared object (NULL: the one installed
                                beside libhydrotherm, HT_FMU_RUNTIME_DIR)     */
  int fmi_version;           /* 2 or 3 (0: 2)                                 */
} ht_fmu_spec;

/* The folder beside libhydrotherm that holds the FMU's shared objects. */
#define HT_FMU_RUNTIME_DIR "hydrotherm-fmu"

/* Writes the FMU: modelDescription.xml, binaries/linux64/NAME.so (FMI 3.0:
 * binaries/x86_64-linux/NAME.so; the runtime libhydrotherm_fmi2.so or _fmi3.so)
 * with the project's shared libraries it needs beside it (their RUNPATH set to
 * $ORIGIN; the Debian libraries they need are the machine's: docs/fmu.md), and
 * resources/ (the scenario, the overlay, the --set values as an overlay, the
 * GUID).  A store-only ZIP, renamed into place.  HT_OK or a code with err
 * naming the file, key or value. */
int ht_fmu_write(const ht_fmu_spec* spec, char* err, size_t errlen);

/* The modelDescription.xml of configuration c (and its initialized world w)
 * for FMI fmi_version (2 or 3), model identifier id and GUID (FMI 3.0: the
 * instantiation token) guid, malloc'd in *xml (its length in *len).  HT_OK or
 * a code with err. */
int ht_fmu_model_description(const ht_config* c, const ht_world* w, int fmi_version, const char* id,
                             const char* guid, char** xml, size_t* len, char* err, size_t errlen);

#ifdef __cplusplus
}
#endif

#endif /* HYDROTHERM_FMU_H */
