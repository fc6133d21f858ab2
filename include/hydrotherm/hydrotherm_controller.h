/* hydrotherm_controller.h -- the control law as an object (plugin/control): the sensors it
 * reads, the actuators it writes, its parameters and schedules, the built-in
 * laws (PID, PWM poppet drive, open loop, external).  No world, no
 * configuration: a law is run by a world (hydrotherm_world.h) or a bench loop
 * (hydrotherm_bench.h) */
#ifndef HYDROTHERM_CONTROLLER_H
#define HYDROTHERM_CONTROLLER_H

#include "hydrotherm/hydrotherm_base.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef enum ht_valve_type {
  HT_VALVE_SERVO = 0,  /* servo-solenoid proportional valve, 0-10 V command  */
  HT_VALVE_POPPET = 1  /* on/off solenoid poppet valves pulsed by PWM         */
} ht_valve_type;

/*------------------------------------------------------------------------------
 * What the controller sees and writes: the bench's sensors and actuators.
 *----------------------------------------------------------------------------*/
/* The bench's sensors, listed once: X(FIELD, ID, UNIT, MEANING).  ht_sensors,
 * the register map's signals (HT_RS_<ID>), the Modbus and replay backends,
 * the virtual bench and the bench log all follow this list, so a sensor is
 * added here, in one line.  In a world these structs are the thesis bench's
 * binding of the model's sensor and actuator vectors through the roles
 * (hydrotherm_world.h: ht_world_sensor_role); a model of other components (two
 * fans, ...) is read and written by id, through step_vector below. */
#define HT_SENSOR_LIST(X)                                                     \
  X(t_s, T_S, "s", "time of the reading")                                     \
  X(T_engine_K, T_ENGINE, "K", "engine (radiator inlet) temperature")         \
  X(T_radiator_K, T_RADIATOR, "K", "radiator (outlet) temperature")           \
  X(T_ambient_K, T_AMBIENT, "K", "ambient temperature")                       \
  X(fan_rpm, FAN_RPM, "rpm", "fan speed (optical pick-up)")                   \
  X(pump_rpm, PUMP_RPM, "rpm", "pump speed")                                  \
  X(coolant_kgs, COOLANT, "kg/s", "coolant mass flow")                        \
  X(p_fan_supply_Pa, P_FAN_SUP, "Pa", "fan motor supply-port pressure")       \
  X(p_fan_return_Pa, P_FAN_RET, "Pa", "fan motor return-port pressure")       \
  X(p_pump_supply_Pa, P_PUMP_SUP, "Pa", "pump motor supply-port pressure")    \
  X(p_pump_return_Pa, P_PUMP_RET, "Pa", "pump motor return-port pressure")

typedef struct ht_sensors {
#define HT_SENSOR_FIELD(field, id, unit, doc) double field;
  HT_SENSOR_LIST(HT_SENSOR_FIELD)
#undef HT_SENSOR_FIELD
} ht_sensors;

typedef struct ht_actuators {
  double u_fan_V;           /* fan servo-valve command, 0-10 V                */
  double u_pump_V;          /* pump servo-valve command, 0-10 V               */
  int poppet[4];            /* poppet valve outputs (fan s1,s2, pump s1,s2)   */
  double duty_fan;          /* PWM duty of the fan poppets, 0-1               */
  double duty_pump;         /* PWM duty of the pump poppets, 0-1              */
  double Q_heater_W;        /* heater power asked for (stages x 2 kW on a bench) */
} ht_actuators;

/*------------------------------------------------------------------------------
 * Controller: a discrete-time event handler (PID of eq. 2.37, or an open-loop
 * command schedule) that runs every period_s on the simulated clock.
 *----------------------------------------------------------------------------*/
typedef enum ht_control_mode {
  HT_CONTROL_PID = 0,       /* PID on T_engine - T_ref                         */
  HT_CONTROL_OPEN_LOOP = 1, /* valve commands from the command schedule        */
  HT_CONTROL_EXTERNAL = 2   /* commands given by ht_world_set_actuators (e.g. a
                               virtual bench taking them over Modbus)           */
} ht_control_mode;

typedef struct ht_controller_params {
  ht_control_mode mode;
  ht_valve_type valve;      /* which actuators the controller writes           */
  double period_s;          /* sample period                                   */
  double K_f_fan;           /* intensity factor of the fan                     */
  double K_f_pump;          /* intensity factor of the pump                    */
  double K_P;               /* proportional gain (V per error unit)            */
  double K_I;               /* integral gain (V per error unit per s)          */
  double K_D;               /* derivative gain (V s per error unit)            */
  double deriv_pole_rad_s;  /* pole of the unity-gain low pass on de/dt        */
  double error_scale;       /* error units per K (1.8: the bench ran in degF)  */
  double int_min;           /* lower saturation of the integrator (anti-windup)*/
  double int_max;           /* upper saturation of the integrator              */
  double u_min_fan_V;       /* fan command floor                               */
  double u_min_pump_V;      /* pump command floor (minimum speed in warm-up)   */
  double u_max_V;           /* command ceiling                                 */
  double T_ref_offset_K;    /* T_ref(t) = offset + amplitude sin(2 pi t/period)*/
  double T_ref_amplitude_K;
  double T_ref_period_s;
  double pwm_freq_Hz;       /* PWM frequency of the poppet valves              */
  double pwm_min_pulse_s;   /* shortest pulse the poppets detect: a shorter duty
                               gives no pulse; a pulse lasts at least this long */
  int pwm_min_floor;        /* 1: a duty > 0 whose pulse would be shorter than
                               pwm_min_pulse_s gives that pulse instead of none */
  double pwm_duty_step;     /* the drive's duty resolution: the duty is rounded
                               to a multiple of it (0: continuous)              */
  double duty_pump;         /* poppet runs: the pump's valves' duty (1: open)  */
  double u_fan_amp_V;       /* open loop: command = step schedule + amp sin(2 pi f t) */
  double u_pump_amp_V;
  double u_sine_freq_Hz;
  double u_full_V;          /* the valves' full command: commands are held in
                               0..u_full_V (10 V); 0 means 10 V                  */
  int pwm_pump;             /* poppet runs: 1 the drive pulses the pump's valves
                               at duty_pump as the fan's (lq_poppet_pump); 0 they
                               are open while duty_pump > 0                      */
} ht_controller_params;

/*------------------------------------------------------------------------------
 * The control law as an object: a content pointer (its constant parameters)
 * and an ops table, in the style of ht_io.  Its time-varying state is
 * state_size() doubles kept by whoever runs it: a discrete variable of the
 * Simbody State in a simulation (so copying the State checkpoints it), an
 * array of the loop on a bench.  The same object runs in `run` (the
 * controller event handler), against the virtual bench and against a real
 * bench (ht_bench_run): the runners are clocks, not control laws.
 *
 * Between samples a law may change its outputs at times it names (the PWM
 * edges of the poppet drive): next_event gives the time of the next one,
 * event applies it.  Simulations stop there; a wall-clock bench loop sleeps
 * to it and writes the outputs.
 *----------------------------------------------------------------------------*/
typedef struct ht_controller_ops {
  const char* name;         /* "pid", "pid-pwm", "open-loop", ... (for logs)   */
  /* Number of state doubles (>= 0). */
  int (*state_size)(const void* content);
  /* The state at the start of a run. */
  void (*reset)(const void* content, double* x);
  /* One sample at time t_s with the sensors read now.  *a holds the commands
   * held until now and receives those to hold from now on.  0 ok, <0 failure
   * (the runner stops with an error). */
  int (*step)(const void* content, double* x, double t_s, const ht_sensors* s, ht_actuators* a);
  /* Time of the next output change between samples (<= t_s: one is due now;
   * +inf: none).  May be NULL (a law that changes its outputs at samples only). */
  double (*next_event)(const void* content, const double* x, double t_s);
  /* Applies the change due at t_s to x and *a. */
  void (*event)(const void* content, double* x, double t_s, ht_actuators* a);
  /* Releases the content (NULL: nothing to release). */
  void (*free)(void* content);
  /* The temperature the law holds T_engine to at t_s, K (T_ref: the runners'
   * error metrics e_ss/e_max/t_reach, the results' T_ref_K and e_K, the bench
   * log's T_ref_K).  May be NULL, or return NaN: a law without a reference
   * (T_ref_K and e_K are then NaN, and so are e_ss and e_max; t_reach is -1). */
  double (*reference)(const void* content, const double* x, double t_s);
  /* The law's sample period, s.  May be NULL, or return 0: the period of the
   * controller parameters (ht_controller_params.period_s, the scenario's
   * period_s).  A law that gives one runs at it in a world and on a bench, and
   * ht_world_set_controller takes it without a prior ht_controller_add. */
  double (*period_s)(const void* content);
  /* One sample on the model's own sensor and actuator vectors, for a model
   * that is not the thesis bench (several fans, ...): y holds the ny sensor
   * readings by id, u the nu commands held until now by id and receives those
   * to hold (each then held in its channel's range).  Ids come from the
   * world's ht_world_sensor_* / ht_world_actuator_* (hydrotherm_world.h),
   * found once when the law is set up.  May be NULL.  A world runs it in place
   * of step, on the simulated plant only, and such a law has no
   * next_event/event; step may then be NULL.  A bench loop runs it on a
   * bench that carries the model's vectors (a register map bound to the
   * model: ht_bench_options.model, hydrotherm_bench.h); otherwise it needs
   * step. */
  int (*step_vector)(const void* content, double* x, double t_s, const double* y, int ny, double* u,
                     int nu);
} ht_controller_ops;

typedef struct ht_controller {
  void* content;            /* parameters of the law (owned by the controller) */
  const ht_controller_ops* ops;
} ht_controller;

/* The most steps a schedule holds (per input). */
#define HT_MAX_STEPS 64

/* A step schedule entry: value of `input` from t_s on. */
typedef struct ht_step {
  double t_s;
  double value;
} ht_step;

/* Schedules a built-in controller follows: the heater power it asks for
 * (Q_in_W, stepped) and the open-loop commands (u_fan_V, u_pump_V). */
typedef struct ht_controller_schedules {
  int n_Q_in, n_u_fan, n_u_pump;                 /* steps in each              */
  const ht_step* Q_in;                           /* heater power, W            */
  const ht_step* u_fan;                          /* open-loop fan command, V   */
  const ht_step* u_pump;                         /* open-loop pump command, V  */
  double Q_in0_W;                                /* heater power before any step */
} ht_controller_schedules;

/* The built-in law of p: PID of eq. (2.37) on the servo valves, the PID's
 * duty through the PWM poppet drive on the poppet valves, the open-loop
 * schedule plus sines (through the PWM drive on poppets), or external
 * commands (holds what ht_world_set_actuators wrote).  sched may be NULL. */
int ht_controller_create(const ht_controller_params* p, const ht_controller_schedules* sched,
                         ht_controller* out);
/* Frees the content and clears *c. */
void ht_controller_free(ht_controller* c);

/* Holds commands in their ranges: valve commands in 0..u_full_V (NaN -> 0),
 * duties in 0..1, heater power >= 0, poppet outputs 0 or 1. */
void ht_actuators_clamp(ht_actuators* a, double u_full_V);

/*------------------------------------------------------------------------------
 * Running a law: the one sequence every runner (the simulation's controller
 * sample and event stops, the bench loop) follows.
 *----------------------------------------------------------------------------*/
/* One sample of c at t_s: step (x, s, *a as ht_controller_ops.step), then the
 * commands held in their ranges (ht_actuators_clamp with u_full_V).  The
 * output changes due now are not applied: ht_controller_due_events.  Returns
 * step's code (<0: the law failed; *a is clamped anyway). */
/* c's reference at t_s (ht_controller_ops.reference), NaN if it has none. */
double ht_controller_reference(const ht_controller* c, const double* x, double t_s);

/* c's own sample period (ht_controller_ops.period_s), 0 if it gives none. */
double ht_controller_period(const ht_controller* c);

int ht_controller_sample(const ht_controller* c, double* x, double t_s, const ht_sensors* s,
                         double u_full_V, ht_actuators* a);

/* What a runner does around each output change between samples (either
 * may be NULL): before(ctx, te) just before the change due at te is applied
 * (a wall-clock loop sleeps to te); after(ctx, te, a) with the new commands
 * (a loop writes them); after returning nonzero ends the drain. */
typedef struct ht_controller_edge_hooks {
  void (*before)(void* ctx, double t_s);
  int (*after)(void* ctx, double t_s, const ht_actuators* a);
  void* ctx;
} ht_controller_edge_hooks;

/* Applies c's output changes due before t_until_s (next_event < t_until_s),
 * in order, each at its own time te (event(x, te, a)) and clamped with
 * u_full_V.  hooks may be NULL.  Returns the number of changes applied (0 for
 * a law without next_event/event). */
int ht_controller_due_events(const ht_controller* c, double* x, double t_until_s, double u_full_V,
                             ht_actuators* a, const ht_controller_edge_hooks* hooks);

#ifdef __cplusplus
}
#endif

#endif /* HYDROTHERM_CONTROLLER_H */
