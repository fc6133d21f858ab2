/* hydrotherm_world.h -- the world (plugin/world): components, roles, the controller
 * a world runs, initialization, running, signals, statistics and metrics */
#ifndef HYDROTHERM_WORLD_H
#define HYDROTHERM_WORLD_H

#include "hydrotherm/hydrotherm_base.h"
#include "hydrotherm/hydrotherm_controller.h"

#ifdef __cplusplus
extern "C" {
#endif

/*------------------------------------------------------------------------------
 * World and components
 *----------------------------------------------------------------------------*/
typedef struct ht_world ht_world;     /* a plant, its solver and controller   */
typedef struct ht_rotor ht_rotor;     /* a Simbody rotor body on a pin joint  */
typedef struct ht_circuit ht_circuit; /* supply + valve + motor line + motor  */
typedef struct ht_node ht_node;       /* a lumped thermal capacity            */

ht_world* ht_world_create(void);
void ht_world_free(ht_world** w);
const char* ht_world_errmsg(const ht_world* w);

typedef struct ht_rotor_params {
  double J_kgm2;       /* rotor inertia about its axis                        */
  double B_Nms_rad;    /* viscous damping                                     */
  double T_load_Nm;    /* constant load torque (opposes positive speed)       */
  double omega0_rad_s; /* initial speed                                       */
  /* Optional compliant hub: a second body (the fan blades, J_hub_kgm2) joined
   * to the motor rotor by a torsional spring-damper.  k_hub_Nm_rad <= 0 means a
   * rigid hub (one body of inertia J_kgm2). */
  double J_hub_kgm2;   /* hub/blade inertia when the hub is compliant         */
  double k_hub_Nm_rad; /* torsional stiffness of the hub coupling (<=0 rigid) */
  double c_hub_Nms_rad;/* torsional damping of the hub coupling               */
  double K_quad_Nms2;  /* quadratic (fan/pump aerodynamic) load: K w |w|      */
} ht_rotor_params;

/* Adds a rotor named `name` (signals "<name>_rpm", "<name>_omega_rad_s"). */
ht_rotor* ht_rotor_add(ht_world* w, const char* name, const ht_rotor_params* p);
typedef struct ht_circuit_params {
  double p_supply_Pa;   /* supply pressure of this circuit                   */
  /* valve, eq. (2.34) */
  double x_max_m;       /* spool displacement at full command                */
  double u_max_V;       /* full command (10 V)                               */
  double Cd;            /* discharge coefficient                             */
  double w_m;           /* orifice area gradient (m^2/m)                     */
  double rho_kgm3;      /* oil density                                       */
  double orifice_scale; /* calibration factor on the ideal orifice law       */
  double dp_lam_Pa;     /* laminar regularization of the square root         */
  double tau_valve_s;   /* first-order spool lag (0: none)                   */
  double deadband_V;    /* servo spool: command deadband (0: none)           */
  /* motor line and motor, eqs. (2.33), (2.8) */
  double D_m3_rad;      /* motor displacement                                */
  double R_i_Pa_s_m3;   /* internal leakage resistance                       */
  double V_t_m3;        /* compressed volume                                 */
  double beta_Pa;       /* bulk modulus                                      */
  double p_min_Pa;      /* load-pressure floor (anti-cavitation make-up)     */
  double R_cav_Pa_s_m3; /* make-up resistance below the floor                */
  double p_L0_Pa;       /* initial load pressure                             */
  /* valve type: the servo spool above, or two solenoid poppets in parallel
   * whose open orifice equals the servo valve fully open (x_max) */
  ht_valve_type valve_type;
  double tau_open_s;    /* poppet opening time constant                      */
  double tau_close_s;   /* poppet closing time constant                      */
  /* servo valves only: 0 the spool follows the command (reduced model of
   * chapter 2), 1 the linearized electro-hydraulic valve (solenoid circuit,
   * solenoid and flow forces, spool mass-spring-damper, eqs. 2.1-2.5, Table
   * 4.1) whose spool, scaled so that 10 V opens x_max, feeds eq. (2.34) */
  int servo_model;
} ht_circuit_params;

/* Adds a circuit named `name` driving `rotor` (signals "p_load_<name>_Pa",
 * "q_<name>_m3s", "power_<name>_W", "u_<name>_V", "x_<name>_m"; poppet
 * circuits also "s1_<name>", "s2_<name>" (openings) and "duty_<name>"). Its
 * command input is named "u_<name>_V". */
ht_circuit* ht_circuit_add(ht_world* w, const char* name, ht_rotor* rotor,
                           const ht_circuit_params* p);

/* The supply pressure at which a circuit whose valve is held fully open (the
 * servo spool at x_max, or one poppet open: the thesis's drive leaves each
 * motor's second poppet shut, Figure D.12) turns its rotor steadily at
 * omega_rad_s against the rotor's loads B w + K_quad w^2 + T_load: the load
 * pressure p_L carries the loads through D_m, the line swallows D_m w + p_L/R_i,
 * and the open valve passes that flow at the drop found by bisection on the
 * same orifice law the world integrates.  (The thesis's poppet tests held the
 * pump at 600 rpm this way, Table 4.4.)  HT_EINVAL for bad parameters. */
int ht_circuit_open_supply(const ht_circuit_params* c, const ht_rotor_params* r, double omega_rad_s,
                           double* p_supply_Pa);

/* Adds a thermal node (signal "T_<name>_K"). */
ht_node* ht_node_add(ht_world* w, const char* name, double C_JK, double T0_K);

/* The node's temperature sensor as a first-order low pass of time constant
 * tau_s (a thermocouple and its filter, Figure D.9): one more continuous
 * state, dT_s/dt = (T - T_s)/tau_s, starting at the node's T0; the sensors the
 * controller and a virtual bench read (ht_world_get_sensors) show T_s, the
 * signal "T_<name>_sensed_K" logs it.  tau_s = 0 (the default): the sensor
 * reads the node's temperature itself and no state is added.  Before
 * ht_world_init. */
int ht_node_set_sensor_lag(ht_world* w, ht_node* n, double tau_s);

/* A command delay: every valve command the simulated plant is given (the
 * voltages of servo valves and the coils of poppet valves, by a law or from
 * outside) reaches the valves delay_s later, as a transport delay between the
 * controller and the valves; the heater power is not delayed.  The world
 * stops where a delayed command falls due.  0 (the default): none.  Before
 * ht_world_init; a bench backend's I/O is not delayed. */
int ht_world_set_command_delay(ht_world* w, double delay_s);

/* Roles: which rotor is the fan (whose speed the controller reads and whose
 * band the poppet metrics track), which the pump, which circuits drive them,
 * which nodes are the engine (the controlled temperature) and the radiator.
 * Bound explicitly, before ht_world_init; a role left unbound is absent (no
 * such sensor).  ht_bench_build binds the thesis bench's. */
typedef enum ht_role {
  HT_ROLE_FAN = 0,       /* rotor and circuit of the radiator fan             */
  HT_ROLE_PUMP = 1,      /* rotor and circuit of the coolant pump             */
  HT_ROLE_ENGINE = 2,    /* node: the engine (heater block)                   */
  HT_ROLE_RADIATOR = 3   /* node: the radiator                                */
} ht_role;
int ht_world_bind_rotor(ht_world* w, ht_role role, ht_rotor* r);
int ht_world_bind_circuit(ht_world* w, ht_role role, ht_circuit* c);
int ht_world_bind_node(ht_world* w, ht_role role, ht_node* n);

/* Coolant loop: heat m_c c_c (T_hot - T_cold) carried from `hot` to `cold`,
 * with m_c from the pump speed (Appendix E.2 regression, clipped at zero). */
typedef struct ht_coolant_params {
  double c_JkgK;        /* coolant specific heat                             */
  double gpm_per_rpm;   /* regression slope                                  */
  double gpm_offset;    /* regression intercept                              */
  double rho_kgm3;      /* coolant density                                   */
  /* optional wax-element thermostat with a bypass (chapter 5): the share of
   * the pump's flow through the radiator is leak + (1 - leak) * clamp((T_w -
   * T_open)/(T_full - T_open)), T_w a first-order lag of the hot node */
  int thermostat;       /* 0: none (all flow through the radiator)           */
  double T_open_K;      /* starts to open                                    */
  double T_full_K;      /* fully open                                        */
  double tau_wax_s;     /* wax element time constant                         */
  double leak;          /* share through the radiator when shut              */
} ht_coolant_params;
int ht_coolant_loop_add(ht_world* w, ht_node* hot, ht_node* cold, ht_rotor* pump,
                        const ht_coolant_params* p);
/* Routes the loop's return (cold -> hot) through node `through`, after the
 * nodes already added: the radiator's flow m then runs hot -> cold -> each
 * return node in turn -> hot, and each node gains m c (T_upstream - T_node).
 * A chain of N cells of capacity rho c V/N is plug flow through a hose of
 * volume V, a transport delay rho V/m, as N grows (the scenario keys
 * V_hose_m3 and n_hose_cells).  `through` must be in no other loop. */
int ht_coolant_loop_add_return(ht_world* w, ht_node* hot, ht_node* cold, ht_node* through);

/* Radiator air side: eps m_a c_a (T - T_amb), m_a from the fan speed plus ram
 * air (inputs "v_ram_ms" and "T_amb_K"), T the radiator node's temperature
 * (method 0) or the coolant's as it enters (method 3). */
typedef struct ht_air_params {
  double eps;           /* radiator effectiveness (eq. 2.36)                 */
  double c_JkgK;        /* air specific heat                                 */
  double rho_kgm3;      /* air density                                       */
  double A_front_m2;    /* frontal area                                      */
  double k_v_m_per_rad; /* air speed per fan speed                           */
  /* 0: constant eps on the radiator node's temperature; 1: effectiveness-NTU
   * (eqs. 2.9-2.16) and 2: Nusselt cross flow (eqs. 2.17-2.32) on Table 4.1's
   * radiator; 3: constant eps on the inlet temperature, eq. (2.36) as printed
   * (eps m_a c_a (T_e - T_amb), the definition of eq. 2.9).  Methods 1-3 take
   * the coolant at the upstream (engine) node's temperature. */
  int method;
  /* Ram air and the fan in series through the core: the face velocity is
   * k_v omega + (1 - ram_loss) v_ram.  0 (a zeroed struct) adds ram air one
   * for one (the thesis's M-file); the scenario key k_ram = 1 - ram_loss. */
  double ram_loss;
} ht_air_params;
int ht_radiator_air_add(ht_world* w, ht_node* radiator, ht_rotor* fan, const ht_air_params* p);

/* Heat input into a node (input "Q_in_W", the heater power) and a constant
 * loss out of a node (Q_out: heat lost to random air flow). */
int ht_heat_input_add(ht_world* w, ht_node* node, double Q0_W);
/* The share eta (0 < eta <= 1, default 1) of the heat inputs on this node that
 * reaches it: the node gets eta Q_in, the rest (1 - eta) Q_in is lost to the
 * surroundings and counted with the losses (E_out_J).  The input "Q_in_W"
 * stays the heater's own power.  HT_EINVAL if no heat input is on the node. */
int ht_heat_input_set_efficiency(ht_world* w, ht_node* node, double eta);
int ht_heat_loss_add(ht_world* w, ht_node* node, double Q_W);
/* A conductance UA >= 0 (W/K, default 0) on the losses of this node: each
 * then takes Q_W + UA (T_node - T_amb), so the node loses in proportion to
 * how far it stands above the cell air.  HT_EINVAL if no loss is on the node. */
int ht_heat_loss_set_conductance(ht_world* w, ht_node* node, double UA_WK);

/*------------------------------------------------------------------------------
 * Sensors and actuators of the model: vectors sized by its components.
 *
 * Each component added brings its channels, in the order added: a rotor its
 * speed sensor; a circuit its port, load pressure and flow sensors and its
 * command and two coil actuators; a node its temperature sensor; a heat
 * input its power actuator; the first coolant loop the coolant flow sensor;
 * the world itself (at ht_world_create) the ambient temperature sensor.  A
 * channel's id is its index in its vector, fixed when the component is added
 * (a later component never moves it), so a program finds an id once (by
 * kind and component, by role, or by name) and then addresses the vector by
 * integer: ht_world_read_sensors, ht_world_sensor, ht_world_read_actuators,
 * ht_world_write_actuators, and a law's step_vector (hydrotherm_controller.h).
 *
 * The thesis bench's ht_sensors and ht_actuators are a binding of these
 * vectors through the roles (ht_world_bind_*): T_engine_K is the temperature
 * sensor of the node bound to HT_ROLE_ENGINE, fan_rpm the speed sensor of
 * the rotor bound to HT_ROLE_FAN, u_fan_V the command of the fan's circuit,
 * poppet[0..3] the coils of the fan's and the pump's circuits, Q_heater_W the
 * first heat input's power.  duty_fan and duty_pump are the built-in law's
 * PWM drive's own, no actuator of the plant.  A field whose role is unbound
 * reads 0 and writes nowhere.
 *----------------------------------------------------------------------------*/
typedef enum ht_sensor_kind {
  HT_SENSOR_SPEED = 0,           /* rotor: speed magnitude, rpm (a pulse pick-up) */
  HT_SENSOR_TEMPERATURE = 1,     /* node: temperature, K (the lagged reading when
                                    the node has a sensor lag)                  */
  HT_SENSOR_PRESSURE_SUPPLY = 2, /* circuit: motor supply-port pressure, Pa    */
  HT_SENSOR_PRESSURE_RETURN = 3, /* circuit: motor return-port pressure, Pa    */
  HT_SENSOR_PRESSURE_LOAD = 4,   /* circuit: load pressure p_L across the motor, Pa */
  HT_SENSOR_FLOW = 5,            /* circuit: flow through its valve(s), m^3/s  */
  HT_SENSOR_COOLANT_FLOW = 6,    /* world: coolant mass flow of all loops, kg/s */
  HT_SENSOR_AMBIENT = 7          /* world: ambient (cell air) temperature, K   */
} ht_sensor_kind;

typedef enum ht_actuator_kind {
  HT_ACTUATOR_COMMAND = 0,  /* circuit: valve command, V (0..its u_max_V); a
                               poppet circuit holds it (signal u_<name>_V) only */
  HT_ACTUATOR_COIL1 = 1,    /* circuit: first solenoid output, 0 or 1 (a poppet
                               circuit's first valve; a servo circuit holds it) */
  HT_ACTUATOR_COIL2 = 2,    /* circuit: second solenoid output, 0 or 1         */
  HT_ACTUATOR_HEATER = 3    /* heat input: the power asked for, W (>= 0); its
                               component is its node                          */
} ht_actuator_kind;

/* The thesis bench's binding, listed once (plugin/world/channels.cpp binds
 * by it; the register map of hydrotherm_bench.h places and scales the named
 * signals by it): X(FIELD, KIND, ROLE), ROLE -1 for the world's own channels.
 * Every ht_sensors field but t_s (the time of the reading), in the order of
 * HT_SENSOR_LIST. */
#define HT_SENSOR_BINDING_LIST(X)                               \
  X(T_engine_K, HT_SENSOR_TEMPERATURE, HT_ROLE_ENGINE)          \
  X(T_radiator_K, HT_SENSOR_TEMPERATURE, HT_ROLE_RADIATOR)      \
  X(T_ambient_K, HT_SENSOR_AMBIENT, -1)                         \
  X(fan_rpm, HT_SENSOR_SPEED, HT_ROLE_FAN)                      \
  X(pump_rpm, HT_SENSOR_SPEED, HT_ROLE_PUMP)                    \
  X(coolant_kgs, HT_SENSOR_COOLANT_FLOW, -1)                    \
  X(p_fan_supply_Pa, HT_SENSOR_PRESSURE_SUPPLY, HT_ROLE_FAN)    \
  X(p_fan_return_Pa, HT_SENSOR_PRESSURE_RETURN, HT_ROLE_FAN)    \
  X(p_pump_supply_Pa, HT_SENSOR_PRESSURE_SUPPLY, HT_ROLE_PUMP)  \
  X(p_pump_return_Pa, HT_SENSOR_PRESSURE_RETURN, HT_ROLE_PUMP)
/* X(FIELD, KIND, ROLE) of ht_actuators: the coils are poppet[0..3] (int
 * fields), the others doubles; duty_fan and duty_pump are the PWM drive's
 * own, no channel.  In this order: where the fan and the pump share a
 * circuit the pump's commands hold. */
#define HT_ACTUATOR_BINDING_LIST(X)                   \
  X(poppet[0], HT_ACTUATOR_COIL1, HT_ROLE_FAN)        \
  X(poppet[1], HT_ACTUATOR_COIL2, HT_ROLE_FAN)        \
  X(u_fan_V, HT_ACTUATOR_COMMAND, HT_ROLE_FAN)        \
  X(poppet[2], HT_ACTUATOR_COIL1, HT_ROLE_PUMP)       \
  X(poppet[3], HT_ACTUATOR_COIL2, HT_ROLE_PUMP)       \
  X(u_pump_V, HT_ACTUATOR_COMMAND, HT_ROLE_PUMP)      \
  X(Q_heater_W, HT_ACTUATOR_HEATER, -1)

/* One channel of the sensor or actuator vector. */
typedef struct ht_channel_info {
  int kind;            /* ht_sensor_kind or ht_actuator_kind                  */
  int component;       /* index of its rotor, circuit or node (ht_rotor_id,
                          ht_circuit_id, ht_node_id); -1: the world's own      */
  const char* name;    /* unique within the vector (borrowed from the world)  */
  const char* unit;    /* "rpm", "K", "Pa", "m^3/s", "kg/s", "V", "-", "W"     */
  double lo, hi;       /* actuators: the range a command is held in (a coil: a
                          value >= 0.5 energizes it); sensors: -inf, +inf      */
  int signal;          /* the world signal of the quantity at the component
                          (ht_world_signal index): a speed signed (the sensor
                          reads its magnitude), a node's own temperature (a
                          lagged reading's signal is T_<node>_sensed_K); -1
                          before ht_world_init or if none                      */
} ht_channel_info;

/* A component's index within its kind (rotors, circuits, nodes in the order
 * added), -1 for NULL. */
int ht_rotor_id(const ht_rotor* r);
int ht_circuit_id(const ht_circuit* c);
int ht_node_id(const ht_node* n);

/* The sensor vector: its size, a channel's description (HT_EINVAL for a bad
 * id), and an id by kind and component (component -1 for the world's own
 * channels), by role (the component bound to role; the world's own channels
 * ignore it), or by name.  <0 when there is none.  Any time, before or after
 * ht_world_init. */
int ht_world_sensor_count(const ht_world* w);
int ht_world_sensor_info(const ht_world* w, int id, ht_channel_info* info);
int ht_world_sensor_find(const ht_world* w, ht_sensor_kind kind, int component);
int ht_world_sensor_role(const ht_world* w, ht_sensor_kind kind, ht_role role);
int ht_world_sensor_index(const ht_world* w, const char* name);
/* The signal of sensor id's quantity (ht_channel_info.signal), -1 if none:
 * a role's signal at set-up, e.g. ht_world_sensor_signal(w,
 * ht_world_sensor_role(w, HT_SENSOR_SPEED, HT_ROLE_FAN)). */
int ht_world_sensor_signal(const ht_world* w, int id);

/* The actuator vector, likewise (a heater's component is its node: the first
 * heat input on it; HT_ACTUATOR_HEATER by role: the first heat input). */
int ht_world_actuator_count(const ht_world* w);
int ht_world_actuator_info(const ht_world* w, int id, ht_channel_info* info);
int ht_world_actuator_find(const ht_world* w, ht_actuator_kind kind, int component);
int ht_world_actuator_role(const ht_world* w, ht_actuator_kind kind, ht_role role);
int ht_world_actuator_index(const ht_world* w, const char* name);

/* The sensors of the simulated plant at the current time into y[0..n-1], n
 * the sensor count (HT_EINVAL otherwise); after ht_world_init (HT_ESTATE).
 * No allocation, no name lookup. */
int ht_world_read_sensors(const ht_world* w, double* y, int n);
/* One sensor's reading now (NaN for a bad id or an uninitialized world). */
double ht_world_sensor(const ht_world* w, int id);
/* The commands the simulated plant holds now into u[0..n-1], n the actuator
 * count. */
int ht_world_read_actuators(const ht_world* w, double* u, int n);
/* The commands the model holds at t = 0 before its first sample (what a law
 * on the vectors finds held then): each heat input's own power, the
 * commands written as the vector before ht_world_init, 0 elsewhere.  Any
 * time, before or after ht_world_init; HT_EINVAL unless n is the actuator
 * count. */
int ht_world_initial_actuators(const ht_world* w, double* u, int n);
/* External control by vector: the commands the plant holds from now on, each
 * held in its channel's range, as ht_world_set_actuators (HT_CONTROL_EXTERNAL
 * worlds; before ht_world_init they are the commands at t = 0, the later of
 * this and ht_world_set_actuators holding the bound fields).  The bound
 * fields of the world's ht_actuators follow (and are what a bench backend
 * given as the controller's I/O receives). */
int ht_world_write_actuators(ht_world* w, const double* u, int n);

/*------------------------------------------------------------------------------
 * Bench I/O: where the controller reads its sensors and writes its actuators.
 * An ops table in the style of SUNDIALS' N_Vector: a content pointer and
 * function pointers.  The default backend is the simulated plant of the world;
 * the others (Modbus/TCP, replay) are in hydrotherm_bench.h.
 *----------------------------------------------------------------------------*/
struct ht_io_status;
typedef struct ht_io_ops {
  /* Fill *s at (controller) time t_s.  0 ok, <0 failure (timeout, lost link). */
  int (*read_sensors)(void* content, double t_s, ht_sensors* s);
  /* Write the (already clamped) commands.  0 ok, <0 failure. */
  int (*write_actuators)(void* content, double t_s, const ht_actuators* a);
  /* The clock the controller runs on (simulated or monotonic wall time). */
  int (*now)(void* content, double* t_s);
  /* Release the backend. */
  void (*close)(void* content);
  /* What a bench loop needs to know after a call: link state, faults, the
   * bench's counters (see ht_io_status).  May be NULL (nothing to report). */
  void (*status)(void* content, struct ht_io_status* st);
  /* Lock-step: makes the next write_actuators the bench's request to advance
   * one period; writes without a request change the outputs only.  May be
   * NULL (a backend without lock-step). */
  int (*request_step)(void* content);
  /* A backend that carries a model's vectors (a Modbus bench whose register
   * map is bound to the model, ht_regmap_bind): the sensor vector as the last
   * read_sensors read it, y[0..ny-1] by sensor id (NaN: a channel the bench
   * does not carry, or a reading out of its range); no I/O.  And the commands
   * u[0..nu-1] by actuator id written as write_actuators writes the struct
   * (one write; in lock-step the step request), *a receiving the thesis
   * fields the write carries (for a log).  0, or <0 (ny or nu not the
   * model's, a failed write).  Both may be NULL (a backend of ht_sensors
   * only). */
  int (*sensor_vector)(void* content, double* y, int ny);
  int (*write_vector)(void* content, double t_s, const double* u, int nu, ht_actuators* a);
} ht_io_ops;

/* A backend's status (ht_io_ops.status). */
typedef struct ht_io_status {
  int link_down;            /* the link is down (reconnecting)                 */
  const char* range_fault;  /* first sensor out of range in the last read, or NULL (borrowed) */
  long bench_step;          /* the bench's period counter (-1: unknown)        */
  int bench_status;         /* the bench's HT_BENCH_STATUS_* bits (-1: unknown) */
  const char* errmsg;       /* the last failure, "" if none (borrowed)         */
} ht_io_status;

typedef struct ht_io {
  void* content;            /* backend state (owned by the backend)           */
  const ht_io_ops* ops;     /* its operations                                 */
} ht_io;

/* Adds the controller; it reads the sensors of the rotors, circuits and
 * nodes bound to the fan, pump, engine and radiator roles.  io may be NULL
 * (the simulated plant); otherwise the world borrows it.  The control law is
 * the built-in controller of p (ht_controller_create) unless
 * ht_world_set_controller hands in another. */
int ht_controller_add(ht_world* w, const ht_controller_params* p, const ht_io* io);

/* Runs `c` (borrowed: it must outlive the world) as the world's control law
 * in place of the built-in one.  Before ht_world_init.  A law that gives its
 * own period (ht_controller_ops.period_s > 0) runs at it; it needs no
 * ht_controller_add (the world then adds a controller of default parameters
 * reading the simulated plant; a later ht_controller_add fails).  A law that
 * gives none runs at the period of the controller added before. */
int ht_world_set_controller(ht_world* w, const ht_controller* c);

/* Schedules a step of an input at time t_s: "Q_in_W" (heater power the
 * controller writes), "v_ram_ms", "T_amb_K" (plant environment), "u_fan_V",
 * "u_pump_V" (open-loop commands).  Steps must be added in time order per input. */
int ht_world_schedule(ht_world* w, const char* input, double t_s, double value);

/* The plant's environment from outside, at the current time: "T_amb_K" (the
 * ambient temperature, K > 0) or "v_ram_ms" (the ram-air speed) holds value
 * from now on, and the scenario's schedule of that input no longer applies
 * (an FMU's input).  After ht_world_init (before it, schedule a step at t = 0);
 * the integrator restarts if it jumped; a copy (ht_world_copy) replays it. */
int ht_world_set_environment(ht_world* w, const char* input, double value);
/* The environment inputs ht_world_set_environment takes, X(NAME, MEANING):
 * each is also the world signal of that name (its value and unit). */
#define HT_WORLD_ENVIRONMENT_LIST(X)          \
  X("T_amb_K", "ambient (cell air) temperature") \
  X("v_ram_ms", "ram-air speed through the radiator")

/* External control: the commands the plant holds from now on (clamped to
 * their ranges; after ht_world_init they take effect at the current time, and
 * the integrator restarts if they jumped).  For HT_CONTROL_EXTERNAL worlds. */
int ht_world_set_actuators(ht_world* w, const ht_actuators* a);
/* The sensors the simulated plant shows at the current time. */
int ht_world_get_sensors(const ht_world* w, ht_sensors* s);

/*------------------------------------------------------------------------------
 * Initialization, running, signals
 *----------------------------------------------------------------------------*/
typedef enum ht_integrator {
  HT_INTEGRATOR_CVODE = 0,  /* SUNDIALS CVODE, BDF with Newton (the default)   */
  HT_INTEGRATOR_RKM = 1,    /* Simbody RungeKuttaMerson (explicit; cross-check)*/
  HT_INTEGRATOR_CPODES = 2  /* Simbody CPodes (BDF; cross-check)               */
} ht_integrator;

typedef enum ht_rhs_path {
  HT_RHS_OPERATOR = 0,  /* u and z from the arrays; Simbody's M^-1 operator on a
                           state held at Position stage (the default, lean)   */
  HT_RHS_REALIZE = 1    /* write u, z into the State, realize(Acceleration),
                           read the derivatives (Simbody's stage machinery)    */
} ht_rhs_path;

typedef struct ht_run_options {
  ht_integrator integrator;
  ht_rhs_path rhs_path;     /* how the CVODE right-hand side calls Simbody     */
  int jac_every_steps;      /* CVODE: steps between Jacobian updates (msbj)    */
  double rtol;              /* relative tolerance                              */
  double atol_scale;        /* multiplies the per-component absolute tolerances*/
  double reinit_du_V;       /* restart CVODE when a command jumps more than this;
                               smaller jumps are left to the error test         */
  double max_step_s;        /* largest step (0: no limit beyond events)        */
  double checkpoint_every_s;/* CVODE: restart at the first sample this long after
                               the last restart, which bounds what a copy
                               (ht_world_copy) replays (0: never; default)     */
} ht_run_options;

void ht_run_options_default(ht_run_options* o);
const char* ht_integrator_name(ht_integrator i);
int ht_integrator_from_name(const char* s, ht_integrator* out);

/* Builds the Simbody system and the solver; after this no components may be
 * added.  opts may be NULL (defaults). */
int ht_world_init(ht_world* w, const ht_run_options* opts);

/* Called after every controller sample (and once at t = 0).  Return nonzero
 * to stop the run early (ht_world_run then returns HT_OK). */
typedef int (*ht_sample_fn)(ht_world* w, void* user);

/* Advances to t_end_s.  On a solver failure returns HT_ESOLVER with the time,
 * step size and failing state component in ht_world_errmsg; the samples up to
 * that time have been delivered. */
int ht_world_run(ht_world* w, double t_end_s, ht_sample_fn fn, void* user);

/* Advances by exactly one controller period (a step of the discrete clock). */
int ht_world_step(ht_world* w);

/* Model and data.  An initialized world is a compiled model (components,
 * layout, Simbody system, control law: constant) and the data of one run on
 * it (State, solver, metrics, fan band, error history).  ht_world_create_like
 * makes a new world on the same model, initialized at t = 0: cheap (no
 * compilation), and independent of w (one per thread may run at the same
 * time).  ht_world_copy copies the run data of src into dst (worlds of one
 * model): a checkpoint, or its restore.  src is only read: it goes on exactly
 * as it would have without the copy, and dst goes on exactly as src does, bit
 * for bit (CVODE on the simulated plant).  CVODE's step history cannot be
 * copied through its API, so dst rebuilds it by replaying src's run from the
 * last point where src's CVODE started afresh or restarted (t = 0; an input
 * jump at least 10 s after the previous such point; every
 * ht_run_options.checkpoint_every_s when set): a copy costs up to that much
 * simulated time.  With Simbody's integrators, or a controller whose I/O is
 * not the simulated plant (which cannot be replayed), dst restarts its
 * integrator from the copied state instead and agrees with src to the
 * integrator's tolerance.  NULL / a negative code (message in dst) on failure. */
ht_world* ht_world_create_like(const ht_world* w);
int ht_world_copy(ht_world* dst, const ht_world* src);

double ht_world_time(const ht_world* w);

/* Signals: read-only values at the current time, by index or by name. */
int ht_world_signal_count(const ht_world* w);
const char* ht_world_signal_name(const ht_world* w, int i);
const char* ht_world_signal_unit(const ht_world* w, int i);
int ht_world_signal_index(const ht_world* w, const char* name); /* <0: none */
double ht_world_signal(const ht_world* w, int i);
/* Every signal's value at the current time, ht_world_signal_count of them in
 * index order (ht_world_signal(w, i) is element i): one evaluation for a
 * reader of many signals.  Valid until the world next changes (a step, a
 * run, a write); NULL before ht_world_init. */
const double* ht_world_signals(const ht_world* w);
int ht_world_get(const ht_world* w, const char* name, double* value);

typedef struct ht_stats {
  long steps;               /* integrator steps                                */
  long rhs_evals;           /* right-hand-side evaluations (incl. Jacobian DQ) */
  long jac_evals;           /* Jacobian evaluations                            */
  long err_test_fails;      /* local error test failures                       */
  long nonlin_fails;        /* nonlinear solver convergence failures           */
  long events;              /* controller events handled                       */
  long reinits;             /* integrator restarts                             */
} ht_stats;
int ht_world_get_stats(const ht_world* w, ht_stats* s);

/* Run metrics of Table 4.3.  T_ref is the control law's reference
 * (ht_controller_ops.reference; the built-in law's: the scenario's T_ref(t)); a
 * law without one gives ess_K and emax_K NaN and t_reach_s -1. */
typedef struct ht_metrics {
  double ess_K;             /* max |T_e - T_ref| over the samples of the last
                               quarter (NaN: the last quarter has none, or the
                               law has no reference)                           */
  double emax_K;            /* max |T_e - T_ref| after T_e first reaches T_ref */
  double pavg_W;            /* (1/T) integral of P_L,f Q_L,f + P_L,p Q_L,p dt  */
  double t_reach_s;         /* when T_e first reached T_ref (-1: never)        */
  double E_in_J;            /* integral of heat input                          */
  double E_air_J;           /* integral of heat to air                         */
  double E_out_J;           /* integral of Q_out                               */
  double E_stored_J;        /* change of sum C T over the run                  */
  int reversed;             /* 1: a rotor turned backwards (below -1 rpm) at a
                               sample: a load torque its motor cannot hold      */
} ht_metrics;
/* The metrics so far.  e_ss costs the samples since the last call (a sliding
 * maximum the world keeps), so a caller may ask every step; like the signal
 * reads it updates the world's caches: one thread at a time per world. */
int ht_world_get_metrics(const ht_world* w, ht_metrics* m);

#ifdef __cplusplus
}
#endif

#endif /* HYDROTHERM_WORLD_H */
