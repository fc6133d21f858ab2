/* hydrotherm_bench.h -- Bench I/O backends (Modbus/TCP, replay), the virtual bench and the real-time controller loop.
 * Included by hydrotherm.h (which a program includes).
 *
 * The controller reads sensors and writes actuators through an ht_io (the ops
 * table of hydrotherm.h).  This header adds:
 *   - a register map (ht_regmap): which Modbus input/holding register carries
 *     which signal, its type, scaling and valid range (docs/register-map.md);
 *   - backends opened from a URI (ht_io_open): "modbus-tcp://HOST:PORT" and
 *     "replay:FILE.csv";
 *   - the controller loop (ht_bench_run): the scenario's PID, sampled on
 *     absolute CLOCK_MONOTONIC deadlines (or in lock-step with a virtual
 *     bench), with fault handling, a safe state and a per-period log;
 *   - the virtual bench (ht_virtual_bench_run): a Modbus/TCP server that runs
 *     the simulated plant (a world with control = external) behind the map.
 * Nothing here installs signal handlers or exits: the caller passes flags
 * (stop, report) that its own handlers set.
 */
#ifndef HYDROTHERM_BENCH_H
#define HYDROTHERM_BENCH_H

#include <signal.h>
#include <stdint.h>
#include <stdio.h>

#include "hydrotherm/hydrotherm_files.h" /* ht_run_meta */
#include "hydrotherm/hydrotherm_rig.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The status of io: what its status op reports, or "all well, nothing known"
 * for a backend without one. */
void ht_io_get_status(const ht_io* io, ht_io_status* st);

/*------------------------------------------------------------------------------
 * Register map
 *----------------------------------------------------------------------------*/
typedef enum ht_reg_table {
  HT_REG_INPUT = 0,     /* input registers (function 04): bench -> controller */
  HT_REG_HOLDING = 1    /* holding registers (03/16): controller -> bench     */
} ht_reg_table;

typedef enum ht_reg_type {
  HT_REG_U16 = 0,       /* one register, unsigned                              */
  HT_REG_S16 = 1,       /* one register, two's complement                      */
  HT_REG_U32 = 2,       /* two registers, unsigned, word order of the map      */
  HT_REG_S32 = 3        /* two registers, two's complement                     */
} ht_reg_type;

/* The signals a map places.  Sensors (input registers) carry the names of the
 * ht_sensors fields; commands (holding registers) those of ht_actuators. */
typedef enum ht_reg_signal {
  /* the sensors of HT_SENSOR_LIST (hydrotherm.h), in its order: HT_RS_T_S
   * (bench time), HT_RS_T_ENGINE, ..., HT_RS_P_PUMP_RET */
#define HT_RS_ENUM(field, id, unit, doc) HT_RS_##id,
  HT_SENSOR_LIST(HT_RS_ENUM)
#undef HT_RS_ENUM
  HT_RS_STEP,           /* periods the bench has advanced (lock-step echo)     */
  HT_RS_STATUS,         /* bench status bits (HT_BENCH_STATUS_*)               */
  HT_RS_NSENSORS,
  HT_RC_U_FAN = HT_RS_NSENSORS, /* V, 0-10                                     */
  HT_RC_U_PUMP,         /* V, 0-10                                             */
  HT_RC_Q_HEATER,       /* W                                                   */
  HT_RC_POPPETS,        /* bits 0-3: fan s1, fan s2, pump s1, pump s2          */
  HT_RC_DUTY_FAN,       /* 0-1                                                 */
  HT_RC_DUTY_PUMP,      /* 0-1                                                 */
  HT_RC_SEQ,            /* command sequence number (heartbeat / step request)  */
  HT_RC_INJECT,         /* fault injection bits on a virtual bench             */
  HT_REG_NSIGNALS
} ht_reg_signal;

/* Bench status bits (signal "status") and fault-injection bits ("inject"). */
enum {
  HT_BENCH_STATUS_WATCHDOG = 1,  /* the watchdog has tripped: safe state held   */
  HT_BENCH_STATUS_LOCKSTEP = 2,  /* the bench advances only on step requests    */
  HT_BENCH_INJECT_OPEN_TC_ENGINE = 1,   /* engine thermocouple reads full scale */
  HT_BENCH_INJECT_OPEN_TC_RADIATOR = 2, /* radiator thermocouple reads full scale */
  HT_BENCH_INJECT_RESET = 0x8000        /* virtual bench: clear a tripped watchdog
                                           (not stored; docs/register-map.md)   */
};

#define HT_REG_MAX_ADDR 9999    /* highest register address a map may use      */
/* A map places the named signals above (the thesis bench's binding and the
 * bench's own counters) and then up to HT_REG_MAX_CHANNELS channels of a
 * model named by their channel names (a second fan's "fanB_rpm", "u_cB_V"):
 * entries HT_REG_NSIGNALS .. ht_regmap_count(m) - 1. */
#define HT_REG_MAX_CHANNELS 64
#define HT_REG_MAX_ENTRIES (HT_REG_NSIGNALS + HT_REG_MAX_CHANNELS)

typedef struct ht_reg_entry {
  int present;          /* 1 when the map places this signal                   */
  ht_reg_table table;   /* which register table                                */
  int addr;             /* first register (0-based protocol address)           */
  ht_reg_type type;     /* width and signedness                                */
  double scale;         /* SI units per count: value = offset + scale * raw    */
  double offset;        /* SI value at raw 0                                   */
  double lo, hi;        /* valid range (sensors) / command range (commands)    */
  int chan;             /* a map bound to a model (ht_regmap_bind): the id of the
                           channel it carries in the model's sensor (input) or
                           actuator (holding) vector; -1: none (the bench's own
                           signals, the poppets' bits, a map not bound)        */
} ht_reg_entry;

typedef struct ht_regmap {
  ht_reg_entry e[HT_REG_MAX_ENTRIES]; /* by ht_reg_signal, then the channels  */
  int low_word_first;   /* 32-bit values: 0 high word first (default), 1 low   */
  char source[256];     /* file it came from, or "built-in"                    */
  int n_channels;       /* entries after the named signals                     */
  struct ht_reg_channel {
    char name[64];      /* the channel's name in its model's vector            */
    int kind;           /* bound: its ht_sensor_kind or ht_actuator_kind (-1)  */
    double lo, hi;      /* bound, a command: the range its channel holds it in */
  } channel[HT_REG_MAX_CHANNELS]; /* entry HT_REG_NSIGNALS + i                 */
  int ny, nu;           /* bound: the model's vector sizes (0: not bound)      */
  int coil[4];          /* bound: the actuator ids of the poppets' bits 0-3 (fan
                           s1, s2, pump s1, s2; -1: none)                      */
} ht_regmap;

/* Name of a signal in map files and logs ("T_engine_K", "u_fan_V", ...). */
const char* ht_reg_signal_name(int sig);
/* The entries of m (HT_REG_NSIGNALS + its channels) and the name of any. */
int ht_regmap_count(const ht_regmap* m);
const char* ht_regmap_name(const ht_regmap* m, int sig);
/* The built-in map of docs/register-map.md: the thesis bench's map
 * (ht_regmap_of_world of the thesis bench is the same, entry for entry). */
void ht_regmap_default(ht_regmap* m);
/* The map of a model, by one rule (docs/register-map.md): each sensor and
 * actuator channel of w that the thesis bench's binding names
 * (HT_SENSOR_BINDING_LIST, HT_ACTUATOR_BINDING_LIST) at its built-in
 * register under the field's name, the bench's own signals at theirs, and
 * every other channel of a kind the bench carries (speeds, temperatures,
 * supply and return pressures, valve commands, coils, heaters) after them,
 * under its channel name: sensors from input register 15 on, commands in
 * holding registers from 8 on (the command block a controller writes in one
 * request; inject at 16 unless the commands reach it, then right after
 * them).  A kind's register type, scale and valid range are one
 * table's (regmap.c); a command's range is its channel's range within it.
 * The map comes out bound to w (ht_regmap_bind) and checked.  HT_EINVAL with
 * err when w has more channels than the map has room for. */
int ht_regmap_of_world(ht_regmap* m, const ht_world* w, char* err, size_t errlen);
/* Binds m to the model of w: each entry's chan (a named signal through the
 * roles, a channel entry by its channel name: an input entry a sensor, a
 * holding entry an actuator), the vector sizes, the poppets' coils; then
 * checks that each channel command's range lies in its channel's range.
 * HT_EINVAL with err naming the entry (a channel w does not have). */
int ht_regmap_bind(ht_regmap* m, const ht_world* w, char* err, size_t errlen);
/* A bound map's vectors through registers: the sensor vector y[0..ny-1] from
 * the input registers (NaN: a channel the map does not carry, or a reading
 * that is not ok; *bad gets the first such entry, -1 none; may be NULL), the
 * commands u[0..nu-1] into the holding registers (the channels the map
 * carries; the poppets' bits from the coils), and back.  HT_EINVAL when the
 * sizes are not the bound model's. */
int ht_regmap_read_vector(const ht_regmap* m, const uint16_t* in, double* y, int ny, int* bad);
int ht_regmap_write_vector(const ht_regmap* m, const double* u, int nu, uint16_t* hold);
int ht_regmap_commands_vector(const ht_regmap* m, const uint16_t* hold, double* u, int nu);
/* The safe value of a channel command entry sig (>= HT_REG_NSIGNALS) when the
 * bench's safe state (ht_actuators) is written: the ht_actuators fields reach
 * the named signals only, so a command channel goes to the top of its range
 * (valve full on), a coil to 1, a heater to 0.  NaN for other entries. */
double ht_regmap_channel_safe(const ht_regmap* m, int sig);
/* Loads a map file over the built-in map (each line replaces one entry) and
 * checks it (ht_regmap_check).  On failure err names the file, line and why. */
int ht_regmap_load(ht_regmap* m, const char* path, char* err, size_t errlen);
/* The same over the map of w's model (ht_regmap_of_world; w NULL: the
 * built-in map, as ht_regmap_load): a line may also name a channel of w (an
 * input entry one of its sensors, a holding entry one of its actuators), and
 * the map comes out bound to w. */
int ht_regmap_load_world(ht_regmap* m, const char* path, const ht_world* w, char* err, size_t errlen);
/* Refuses a map that overlaps registers, puts a signal in the wrong table,
 * leaves out a required signal, or whose command range would be written
 * outside the physical range of the command or of the register type. */
int ht_regmap_check(const ht_regmap* m, char* err, size_t errlen);
/* Registers a table needs (highest address used + 1). */
int ht_regmap_table_size(const ht_regmap* m, ht_reg_table t);
/* Encodes value into regs (the table's register array, indexed by address),
 * clamped to the register type's range.  Commands are clamped to [lo, hi]
 * first.  Returns 1 when the value had to be clamped, 0 otherwise. */
int ht_regmap_encode(const ht_regmap* m, int sig, double value, uint16_t* regs);
/* Decodes a signal from regs.  *ok is 0 when the raw value is full scale of
 * its type or the value lies outside [lo, hi] (an open thermocouple). */
double ht_regmap_decode(const ht_regmap* m, int sig, const uint16_t* regs, int* ok);
/* Full scale of a signal's register type written as raw counts (open sensor). */
void ht_regmap_encode_full_scale(const ht_regmap* m, int sig, uint16_t* regs);

/*------------------------------------------------------------------------------
 * Network addresses (`--io modbus-tcp://HOST:PORT`, `--listen [HOST:]PORT`)
 *----------------------------------------------------------------------------*/
typedef struct ht_net_addr {
  char host[256];         /* the address to use: numeric ("127.0.0.1", "::1";
                             an IPv4-mapped [::ffff:a.b.c.d] as a.b.c.d) or a
                             host name the caller resolves                    */
  int port;               /* 1-65535                                           */
  int family;             /* 4 or 6 for a numeric address, 0 for a host name   */
  int numeric;            /* host is a numeric address                         */
  int v4mapped;           /* given as an IPv4-mapped IPv6 address              */
} ht_net_addr;

/* Parses HOST:PORT or [IPV6]:PORT (and PORT alone, meaning 127.0.0.1, when
 * port_optional).  An IPv4 address must be dotted decimal (four numbers
 * 0-255, no leading zeros): octal (0127.0.0.1), hex (0x7f.0.0.1) and short
 * forms (127.1, 2130706433) are refused, not reinterpreted; an IPv6 address
 * goes in brackets; a port is decimal 1-65535.  HT_EINVAL with one line in
 * err (naming the value and what was expected) for anything else. */
int ht_net_addr_parse(const char* s, int port_optional, ht_net_addr* a, char* err, size_t errlen);
/* "127.0.0.1:1502" or "[::1]:1502" */
int ht_net_addr_format(const ht_net_addr* a, char* out, size_t n);

/*------------------------------------------------------------------------------
 * Backends from a URI
 *----------------------------------------------------------------------------*/
typedef struct ht_io_options {
  const ht_regmap* map;   /* register map (NULL: built-in); copied            */
  double timeout_s;       /* Modbus response timeout (0: 0.5 s)               */
  double backoff_min_s;   /* first reconnect delay (0: 0.05 s)                */
  double backoff_max_s;   /* reconnect delay ceiling (0: 2 s)                 */
} ht_io_options;

void ht_io_options_default(ht_io_options* o);

/* Opens "modbus-tcp://HOST:PORT" or "replay:FILE.csv" into *io.  A Modbus
 * backend connects here (a failure is returned) and reconnects with back-off
 * after losing the link.  A replay backend serves the rows of a CSV file with
 * a header of ht_sensors names (t_s and T_engine_K required; other missing
 * columns read NaN) as a step function of time and discards commands; each
 * field is parsed strictly and checked against the map's valid range (a bad
 * file is refused with HT_EPARSE naming file, line and column).  opts may be
 * NULL. */
int ht_io_open(const char* uri, const ht_io_options* opts, ht_io* io, char* err, size_t errlen);
/* What ht_io_write_confirmed could establish. */
enum {
  HT_WRITE_NOT_CONFIRMED = 0, /* no acknowledged write (why says what failed)   */
  HT_WRITE_ACKED = 1,         /* the backend took the write but cannot read it
                                 back (replay, a program's own backend)        */
  HT_WRITE_READ_BACK = 2      /* acknowledged, and the bench's holding registers
                                 read back equal to what was written          */
};
/* Writes the (clamped) commands a and confirms them.  Modbus: an FC16 write
 * whose echo is checked, then an FC03 read of the command block compared
 * register by register; at most two attempts, the second on a new connection
 * (also when the link was down), all within budget_s of wall time (<= 0: six
 * response timeouts).  Returns HT_WRITE_*; why gets one line when the result is
 * not HT_WRITE_READ_BACK. */
int ht_io_write_confirmed(ht_io* io, double t_s, const ht_actuators* a, double budget_s, char* why,
                          size_t n);
/* The response timeout of a Modbus backend (0 for others). */
double ht_io_timeout_s(const ht_io* io);

/* Closes the backend and clears *io. */
void ht_io_close(ht_io* io);
/* The last failure of a backend opened by ht_io_open ("" if none). */
const char* ht_io_errmsg(const ht_io* io);
/* Nonzero when the last read found a sensor out of its valid range; names the
 * first such signal in *name (borrowed). */
int ht_io_range_fault(const ht_io* io, const char** name);
/* Nonzero while the link of a Modbus backend is down. */
int ht_io_link_down(const ht_io* io);
/* The bench's period counter and status from the last read (-1 if unknown). */
long ht_io_bench_step(const ht_io* io);
int ht_io_bench_status(const ht_io* io);

/* Asks a Modbus bench to clear its tripped watchdog (bit 15 of holding
 * register inject).  HT_EINVAL for a backend without one, HT_EIO when the
 * write failed. */
int ht_io_reset_watchdog(ht_io* io);

/*------------------------------------------------------------------------------
 * The controller loop
 *----------------------------------------------------------------------------*/
/* What one period read and wrote, for a per-period hook (a live view). */
typedef struct ht_bench_period {
  double t_s;             /* controller time                                  */
  double T_ref_K;         /* the law's reference (NaN: none)                  */
  const ht_sensors* s;    /* what was read (NaN: nothing read)                */
  const ht_actuators* a;  /* what was written (the safe state after a fault)  */
  int faulted;            /* the safe state is latched                        */
  int link_down;          /* the link is down                                 */
  int range_fault;        /* a sensor is out of range                         */
  int bench_status;       /* HT_BENCH_STATUS_* from the bench (-1: unknown)   */
  double late_s;          /* wake-up lateness of this period                  */
  long overruns;          /* overruns so far                                  */
} ht_bench_period;

typedef struct ht_bench_options {
  double duration_s;      /* controller time to run (<= 0: the scenario's)    */
  /* The model a law on the vectors (ht_controller_ops.step_vector) was set
   * up on (borrowed; NULL: none): such a law then runs on the sensor and
   * actuator vectors of io (a Modbus bench whose map is bound to this model:
   * ht_regmap_of_world), each command held in its channel's range; at the
   * first sample it finds the model's commands at t = 0 held
   * (ht_world_initial_actuators), as in a world.  The
   * scenario still gives the period, the duration and the log's header. */
  const ht_world* model;
  int lockstep;           /* 1: one period per step request, no wall pacing   */
  int rt_priority;        /* > 0: ask for SCHED_FIFO at this priority         */
  int lock_memory;        /* 1: mlockall(MCL_CURRENT | MCL_FUTURE)            */
  int cpu;                /* >= 0: run the loop on this CPU, the process's other
                             threads on the others (default -1: any)          */
  double spin_s;          /* > 0: sleep until this long before each deadline,
                             then poll the clock until it (a CPU that halts
                             while the loop sleeps is woken late on a virtual
                             machine; polling keeps it running); 0: sleep to the
                             deadline (default); the period or more polls all
                             the time                                         */
  double give_up_s;       /* end the run after the link is down, the reads fail, or
                             the loop runs behind its wall-clock schedule this
                             long (0: 5 s)                                     */
  ht_actuators safe;      /* the safe state (default fan, pump 10 V, heaters off) */
  FILE* log;              /* per-period CSV log, flushed every period (borrowed, may be NULL) */
  FILE* msg;              /* fault and report lines (borrowed, may be NULL)   */
  const char* scenario;   /* for the log header                               */
  const char* params;     /* parameter set name for the log header            */
  const char* io_uri;     /* for the log header                               */
  const ht_run_meta* meta;/* the log header's run meta (hydrotherm_files.h: the
                             files with their SHA-256, --set; NULL: none); the
                             loop fills in the scenario, controller, period and
                             duration and writes its '#' lines, kind "bench log" */
  volatile sig_atomic_t* stop;   /* set by SIGINT/SIGTERM: stop, write safe state */
  volatile sig_atomic_t* report; /* set by SIGUSR1: print the jitter report, clear */
  const ht_controller* controller; /* the law to run (borrowed; NULL: the scenario's,
                                      ht_bench_controller_create)             */
  long overrun_limit;     /* this many periods in a row past their deadline are a
                             fault (safe state); 0: never (default 10)         */
  /* called at the end of every period, on the loop's thread: it must not
   * block, allocate or lock (a view copies into its lock-free ring) */
  void (*on_period)(const ht_bench_period* p, void* user);
  void* period_user;
  volatile sig_atomic_t* trip;           /* set by an operator (a view's safe-state
                                            button): a fault, the safe state; logged */
  volatile sig_atomic_t* watchdog_reset; /* set by an operator: the bench's watchdog
                                            reset is written and logged, then cleared */
} ht_bench_options;

/* The default safe state: fan and pump full on (10 V, duty 100 %, poppets
 * open), heaters off. */
void ht_actuators_safe_default(ht_actuators* a);

void ht_bench_options_default(ht_bench_options* o);

/* Why a run ended. */
typedef enum ht_bench_end {
  HT_BENCH_END_DONE = 0,  /* the duration was reached without a fault         */
  HT_BENCH_END_STOPPED,   /* stop flag (SIGINT/SIGTERM)                       */
  HT_BENCH_END_FAULT,     /* ran to the end, but a fault put it in safe state */
  HT_BENCH_END_LOST       /* the bench was lost and did not come back         */
} ht_bench_end;

typedef struct ht_bench_result {
  ht_bench_end end;       /* how it ended                                     */
  long periods;           /* controller periods run                           */
  long overruns;          /* periods whose work ended after the next deadline */
  double jitter_p50_s;    /* wake-up lateness against the deadline: median    */
  double jitter_p99_s;    /* 99th percentile                                  */
  double jitter_max_s;    /* largest                                          */
  double t_fault_s;       /* controller time of the first fault (-1: none)    */
  char fault[256];        /* its reason                                       */
  int rt_granted;         /* SCHED_FIFO was granted                           */
  int mlock_granted;      /* mlockall succeeded                               */
  int cpu;                /* the CPU the loop was pinned to (-1: none)        */
  long events;            /* output changes of the law between samples (PWM edges) */
  int safe_confirmed;     /* the safe state at the end of the run: HT_WRITE_READ_BACK
                             (written, read back), HT_WRITE_ACKED (written; the
                             backend cannot read back) or HT_WRITE_NOT_CONFIRMED */
  char safe_note[384];    /* why it is not confirmed ("" when it is)           */
  long log_rows;          /* period rows in the log (o->log)                  */
  int log_errno;          /* a log write failed (errno; 0: none): the log was cut
                             back to its last complete line and stopped there,
                             the run went on                                  */
} ht_bench_result;

/* Runs a controller (o->controller, or the configuration's: the same object
 * `run` simulates) against io.  Faults (a failed read or write, a sensor out of range, a link
 * down, the loop give_up_s behind its schedule) write o->safe within the same
 * period and confirm it (ht_io_write_confirmed: read back, one retry on a new
 * connection, within six response timeouts), then hold it; they are logged
 * with time and reason.  A safe state that cannot be confirmed ends the run
 * at once (r->safe_confirmed = HT_WRITE_NOT_CONFIRMED, r->safe_note says why).
 * Every run ends with the safe state written and confirmed the same way.  Returns HT_OK when the loop ran (see r->end), or a
 * negative code with err filled when it could not start. */
int ht_bench_run(const ht_config* c, ht_io* io, const ht_bench_options* o, ht_bench_result* r,
                 char* err, size_t errlen);
/* Prints a result's jitter and overrun line. */
void ht_bench_report(FILE* f, const ht_bench_result* r);

/*------------------------------------------------------------------------------
 * The virtual bench
 *----------------------------------------------------------------------------*/
typedef struct ht_vbench_options {
  const char* host;       /* listen address (NULL: 127.0.0.1)                 */
  int port;               /* listen port (0: 1502)                            */
  int lockstep;           /* 1: advance only on step requests; 0: real time   */
  long watchdog_periods;  /* no command for this many periods -> safe state (0: 50) */
  ht_actuators safe;      /* the bench's safe state                           */
  const ht_regmap* map;   /* NULL: built-in                                   */
  double open_tc_at_s;    /* >= 0: the engine thermocouple opens at this bench time */
  double t_end_s;         /* > 0: the plant stops at this bench time; then the
                             server answers until the controller has gone (as
                             once), so its last write and read-back are served,
                             and stops (at once when nobody controls)          */
  int once;               /* 1: stop once a client has controlled the bench and
                             no client has been connected since for the bench
                             client's longest wait between connection attempts
                             (ht_io_options.backoff_max_s, 2 s: a controller
                             that reconnects carries on)                      */
  int rt_priority;        /* > 0: SCHED_FIFO at this priority for the server's
                             thread (real time only; as ht_bench_options)     */
  int lock_memory;        /* 1: mlockall(MCL_CURRENT | MCL_FUTURE)            */
  int cpu;                /* >= 0: the server's thread on this CPU (as
                             ht_bench_options; default -1: any)               */
  FILE* msg;              /* log lines (borrowed, may be NULL)                */
  volatile sig_atomic_t* stop; /* set by SIGINT/SIGTERM                       */
  int allow_remote;       /* 1: host may resolve to a non-loopback address    */
  double idle_timeout_s;  /* close a connection silent this long (0: 30 s)    */
  double frame_timeout_s; /* close a connection whose request stays incomplete
                             this long (0: 1 s)                               */
  /* called after every period the plant advanced, on the server's thread,
   * with the plant's sensors and the commands it ran on (faulted: the
   * watchdog holds the safe state; T_ref_K NaN); must not block (a view
   * copies into its ring) */
  void (*on_step)(const ht_bench_period* p, void* user);
  void* step_user;
  /* A model's plant to serve in place of the configuration's thesis bench
   * (borrowed, NULL: none): an initialized world whose controller is
   * external (ht_controller_add with HT_CONTROL_EXTERNAL), advanced by the
   * server one plant_period_s at a time (its controller's period).  Its map
   * is map bound to it, or without one the model's own (ht_regmap_of_world);
   * the input registers carry its sensor vector, the command writes its
   * actuator vector (ht_world_write_actuators).  The configuration may then
   * be NULL. */
  ht_world* plant;
  double plant_period_s;
} ht_vbench_options;

void ht_vbench_options_default(ht_vbench_options* o);

/* Builds the plant of c (with control = external; or serves o->plant), listens and serves it
 * until *stop (or, with once or t_end_s, until the controller has gone).
 * host is resolved with getaddrinfo ("localhost", "::1" or "[::1]",
 * "127.0.0.1"); every address it gives is bound, and each must be a loopback
 * address unless allow_remote.  With rt_priority, lock_memory or cpu the server's
 * thread asks for them once the plant is built (refusals on msg, the run goes
 * on: the bench loop's policy and messages).  Returns HT_OK, or a
 * negative code with err (HT_EINVAL: a host that does not resolve or is not
 * allowed; HT_EIO: cannot listen). */
int ht_virtual_bench_run(const ht_config* c, const ht_vbench_options* o, char* err, size_t errlen);

#ifdef __cplusplus
}
#endif
#endif
