/* cli_bench.c -- `hydrotherm bench` (the scenario's controller against a bench
 * over Modbus/TCP or a replay file) and `hydrotherm virtual-bench` (the
 * simulated plant served over Modbus/TCP).
 *
 * Both build the configuration as `run` does (defaults, YAML file, --set in
 * order), keep main.c's signal policy with two documented differences (the
 * bench loop reads its own flags: SIGINT, SIGTERM, SIGHUP and SIGALRM stop it
 * cleanly, with the safe state written; SIGUSR1 prints the jitter report
 * instead of stopping; SIGPIPE is ignored, a dead peer being an error
 * return), and turn the library's result into one line and
 * an exit status: 0 done, 1 a fault, a lost bench or an interruption (the log
 * up to there is kept), 2 bad input.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "hydrotherm/hydrotherm_control.h"
#include "cli_view.h"

#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static volatile sig_atomic_t g_stop = 0;
static volatile sig_atomic_t g_report = 0;

static void on_stop(int sig) {
  (void)sig;
  g_stop = 1;
}
static void on_report(int sig) {
  (void)sig;
  g_report = 1;
}

/* The LQI/MPC design before the run stops on the bench's own flag. */
static int bench_stopped(void* user) {
  (void)user;
  return g_stop != 0;
}

static void install_signals(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sigemptyset(&sa.sa_mask);
  sa.sa_handler = on_stop; /* no SA_RESTART: a blocking call returns EINTR */
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  sigaction(SIGHUP, &sa, NULL);  /* a closed terminal must not leave the bench unsafe */
  sigaction(SIGALRM, &sa, NULL);
  sa.sa_handler = on_report;
  sigaction(SIGUSR1, &sa, NULL);
  sa.sa_handler = SIG_IGN; /* a dead peer is an error return, not a signal */
  sigaction(SIGPIPE, &sa, NULL);
}

/* Shared: configuration from FILE.yaml, --params and --set; map from --map. */
typedef struct common_args {
  const char* yaml;
  int npos;
  cli_scenario_opts so;
  const char* map_path;
  char desc[512]; /* what the log's header says the parameters are */
} common_args;

#define COMMON_OPTS(a)                                                                           \
  CLI_SCENARIO_OPTS(&(a)->so),                                                                   \
  {.name = "--map", .kind = CLI_STR, .target = &(a)->map_path, .arg = "FILE",                    \
   .help = "register map file (docs/register-map.md) (default: built-in)"}

/* the real-time requests of bench and virtual-bench (the library asks for
 * them and says what it got: ht_bench_options, ht_vbench_options) */
#define RT_OPTS(prio, lock, cpu)                                                                 \
  {.name = "--rt-priority", .kind = CLI_INT, .target = (prio), .arg = "N", .lo = 1, .hi = 99,    \
   .help = "ask for SCHED_FIFO priority N (1-99) for the paced loop (real time only; a refusal "  \
           "is reported and the run goes on at normal priority)"},                               \
  {.name = "--mlock", .kind = CLI_FLAG, .target = (lock),                                        \
   .help = "lock memory (mlockall; a refusal is reported and the run goes on)"},                 \
  {.name = "--cpu", .kind = CLI_INT, .target = (cpu), .arg = "N", .lo = 0, .hi = 1023,            \
   .help = "run the loop on CPU N and the program's other threads (the view's) on the other "    \
           "CPUs (a refusal is reported and the run goes on on any CPU)"}

static ht_config* load_config(common_args* a, ht_regmap* map) {
  char err[512];
  ht_config* c = ht_config_create();
  if (!c) {
    cli_error("out of memory");
    return NULL;
  }
  if (a->yaml && ht_config_load_yaml(c, a->yaml, err, sizeof err)) {
    cli_error("%s", err);
    ht_config_free(&c);
    return NULL;
  }
  if (a->so.params && ht_config_load_params(c, a->so.params, err, sizeof err)) {
    cli_error("--params: %s", err);
    ht_config_free(&c);
    return NULL;
  }
  for (int k = 0; k < a->so.sets.n; ++k)
    if (ht_config_set_arg(c, a->so.sets.v[k], err, sizeof err)) {
      cli_error("--set %s", err);
      ht_config_free(&c);
      return NULL;
    }
  cli_param_set(a->desc, sizeof a->desc, a->so.params, (const char* const*)a->so.sets.v,
                a->so.sets.n);
  if (a->map_path) {
    if (ht_regmap_load(map, a->map_path, err, sizeof err)) {
      cli_error("%s", err);
      ht_config_free(&c);
      return NULL;
    }
  } else
    ht_regmap_default(map);
  return c;
}

static const char k_bench_about[] =
    "Runs the scenario's controller (the PID that 'run' simulates) against a bench:\n"
    "reads the sensors, writes the commands, logs every period.\n";
static const char k_bench_epilog[] =
    "Faults (timeout, malformed answer, lost link, sensor out of range, the loop\n"
    "--give-up seconds behind its schedule) write the safe state (fan and pump 10 V,\n"
    "heaters off) in the same period, confirm it (read back; one retry on a new\n"
    "connection, within 6 x --timeout) and hold it; a safe state that cannot be\n"
    "confirmed ends the run at once and is reported as NOT confirmed.  Every\n"
    "--timeout bounds a whole answer (not each byte).  SIGINT/SIGTERM stop with\n"
    "the safe state written and confirmed; SIGUSR1 prints the jitter report.\n"
    "\n"
    "examples:\n"
    "  hydrotherm bench examples/thesis/test01.yaml --io modbus-tcp://127.0.0.1:1502 --out log.csv\n"
    "\n"
    "exit status: 0 done, 1 fault / lost bench / interrupted, 2 bad input\n";

int cli_bench(int argc, char** argv) {
  common_args a;
  memset(&a, 0, sizeof a);
  const char *uri = NULL, *out = NULL;
  ht_bench_options o;
  ht_bench_options_default(&o);
  ht_io_options io_opt;
  ht_io_options_default(&io_opt);
  cli_design_opts dso = {0};
  cli_view cv;
  memset(&cv, 0, sizeof cv);
  double linger = 0;
  int quiet = 0;
  const cli_opt opts[] = {
      {.name = "--io", .kind = CLI_STR, .target = &uri, .arg = "URI",
       .help = "modbus-tcp://HOST:PORT (an I/O module, PLC or 'hydrotherm virtual-bench') or "
               "replay:FILE.csv (required)"},
      {.name = "--out", .kind = CLI_STR, .target = &out, .arg = "FILE",
       .help = "per-period CSV log, flushed every period (header lines '#')"},
      COMMON_OPTS(&a),
      CLI_DESIGN_OPTS(&dso),
      {.name = "--lockstep", .kind = CLI_FLAG, .target = &o.lockstep,
       .help = "no wall pacing: each command write is the bench's step request"},
      {.name = "--duration", .kind = CLI_NUM, .target = &o.duration_s, .arg = "S", .lo = 1e-6,
       .hi = 1e9, .help = "controller time to run (default: the scenario's duration_s)"},
      {.name = "--timeout", .kind = CLI_NUM, .target = &io_opt.timeout_s, .arg = "S", .lo = 1e-4,
       .hi = 60, .help = "Modbus response timeout [s], for the whole answer (default: 0.5)"},
      {.name = "--give-up", .kind = CLI_NUM, .target = &o.give_up_s, .arg = "S", .lo = 1e-3,
       .hi = 1e6, .help = "end the run when the link stays down, the reads fail or the loop runs behind "
               "its schedule this long [s] (default: 5)"},
      RT_OPTS(&o.rt_priority, &o.lock_memory, &o.cpu),
      {.name = "--spin", .kind = CLI_NUM, .target = &o.spin_s, .arg = "S", .lo = 0, .hi = 60,
       .help = "sleep until S seconds before each deadline, then poll the clock up to it (a "
               "virtual machine wakes a halted CPU late; polling costs S per period of CPU; "
               "the period or more polls all the time) (default: 0, sleep to the deadline)"},
      CLI_VIEW_OPTS(&cv),
      {.name = "--allow-remote", .kind = CLI_FLAG, .target = &cv.allow_remote,
       .help = "with --view: allow an address other hosts can reach"},
      {.name = "--quiet", .alias = "-q", .kind = CLI_FLAG, .target = &quiet,
       .help = "no status line (default: on a terminal, one live line on stderr: time, T_engine, "
               "error, speeds, commands, faults, overruns)"},
      {.name = "--view-linger", .kind = CLI_NUM, .target = &linger, .arg = "S", .lo = 0, .hi = 1e6,
       .help = "with --view: keep serving the page S seconds after the run (a signal ends it) "
               "(default: 0)"},
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "bench",
                          .usage = "hydrotherm bench FILE.yaml --io URI [OPTIONS]",
                          .about = k_bench_about,
                          .tables = tables,
                          CLI_SCENARIO_POS(&a.yaml, &a.npos),
                          .epilog = k_bench_epilog};
  const int st = cli_opts_parse(&set, argc, argv);
  if (st != CLI_OK) return cli_opts_end(st, &a.so.sets, &dso.sets);
  if (!uri) {
    cli_error("bench: --io URI is required (modbus-tcp://HOST:PORT or replay:FILE.csv)");
    cli_list_free(&a.so.sets);
    cli_list_free(&dso.sets);
    return CLI_BADINPUT;
  }
  ht_regmap map;
  ht_config* c = load_config(&a, &map);
  /* the log's header: the files with their hashes, the --set list */
  ht_run_meta meta;
  if (c) {
    char merr[1024];
    if (ht_run_meta_inputs(&meta, "bench log", a.yaml, a.so.params, (const char* const*)a.so.sets.v,
                           a.so.sets.n, merr, sizeof merr) != HT_OK ||
        ht_run_meta_design(&meta, dso.params, dso.sets.v, dso.sets.n, merr, sizeof merr) != HT_OK) {
      cli_error("bench: %s", merr);
      ht_config_free(&c);
    }
  }
  cli_list_free(&a.so.sets);
  ht_config* dcfg = NULL;
  if (c && cli_design_config(a.yaml, &dso, &dcfg) != CLI_OK) ht_config_free(&c);
  cli_list_free(&dso.sets);
  if (!c) return CLI_BADINPUT;
  io_opt.map = &map;
  install_signals();
  char err[512];
  ht_io io;
  int rc = ht_io_open(uri, &io_opt, &io, err, sizeof err);
  if (rc) {
    cli_error("bench: %s", err);
    ht_config_free(&c);
    ht_config_free(&dcfg);
    return rc == HT_EIO ? CLI_FAILED : CLI_BADINPUT;
  }
  /* the log is written under its own name as the run goes (an operator
   * reads it while it grows; a kill keeps it); the files module's checks
   * refuse the scenario, the overlay, the replay log, the map, a directory,
   * a dangling symlink and another extension */
  FILE* log = NULL;
  cli_file lf = {0};
  if (out) {
    char ferr[1024];
    if (ht_outfile_open(&lf, out, "--out", "csv", HT_OUT_STREAM | HT_OUT_IN_PLACE, ferr, sizeof ferr) != HT_OK) {
      cli_error("bench: %s", ferr);
      ht_io_close(&io);
      ht_config_free(&c);
      ht_config_free(&dcfg);
      return CLI_BADINPUT;
    }
    log = lf.f;
  }
  o.log = log;
  /* fault events go to the log's '#' lines; stderr gets the one summary line
   * below (and the SCHED_FIFO / mlock / CPU messages; SIGUSR1 reports go to stderr) */
  o.msg = (o.rt_priority > 0 || o.lock_memory || o.cpu >= 0) ? stderr : NULL;
  o.scenario = a.yaml;
  o.params = a.desc;
  o.meta = &meta;
  o.io_uri = uri;
  o.stop = &g_stop;
  o.report = &g_report;
  ht_bench_result r;
  /* the scenario's law: the object `run` simulates */
  ht_controller law = {0};
  {
    const ht_design_options dopt = {.stop = bench_stopped, .user = NULL, .design = dcfg};
    rc = ht_scenario_controller_design(c, &dopt, &law, err, sizeof err);
    ht_config_free(&dcfg);
    if (rc) {
      cli_error("bench: %s", err);
      ht_io_close(&io);
      if (log) ht_outfile_abort(&lf);
      ht_config_free(&c);
      return rc == HT_EINVAL ? CLI_BADINPUT : CLI_FAILED;
    }
    o.controller = &law;
  }
  if (cli_view_start(&cv, c, "bench", ht_config_name(c), law.ops && law.ops->name ? law.ops->name : "?", a.desc)) {
    ht_controller_free(&law);
    ht_io_close(&io);
    if (log) ht_outfile_abort(&lf);
    ht_config_free(&c);
    return CLI_BADINPUT;
  }
  if (!quiet && isatty(fileno(stderr))) cli_view_tty_start(&cv);
  if (cv.v || cv.tty) {
    o.on_period = cli_view_bench_period;
    o.period_user = &cv;
  }
  if (cv.v) {
    if (cv.control) {
      o.trip = &cv.trip;
      o.watchdog_reset = &cv.wd_reset;
    }
  }
  rc = ht_bench_run(c, &io, &o, &r, err, sizeof err);
  cli_view_tty_stop(&cv);
  /* the page keeps showing the end of the run */
  for (double w = 0; cv.v && w < linger && !g_stop; w += 0.05) {
    const struct timespec ts = {0, 50 * 1000 * 1000};
    nanosleep(&ts, NULL);
  }
  cli_view_stop(&cv);
  ht_controller_free(&law);
  ht_io_close(&io);
  int log_bad = 0;
  if (log) {
    char ferr[1024];
    if (rc == HT_OK && r.log_errno) {
      cli_error("bench: writing the log '%s' failed: %s: it keeps its header and %ld complete "
                "period rows (cut back to its last complete line)",
                out, strerror(r.log_errno), r.log_rows);
      log_bad = 1;
    }
    if (ht_outfile_commit(&lf, ferr, sizeof ferr) != HT_OK && !log_bad) {
      cli_error("bench: %s", ferr);
      log_bad = 1;
    }
  }
  ht_config_free(&c);
  if (rc) {
    cli_error("bench: %s", err);
    return CLI_BADINPUT;
  }
  ht_bench_report(stdout, &r);
  /* what is said about the safe state is what was established: written and
   * read back, written (a replay cannot read back), or NOT confirmed */
  const char* kept_in = out ? ", log kept in " : "";
  const char* kept = out ? out : "";
  char safe[512];
  if (r.safe_confirmed == HT_WRITE_NOT_CONFIRMED)
    snprintf(safe, sizeof safe, "safe state NOT confirmed: %s", r.safe_note);
  else
    snprintf(safe, sizeof safe, "safe state %s", r.safe_confirmed == HT_WRITE_READ_BACK
                                                     ? "written and confirmed (read back)"
                                                     : "written (replay: nothing to read back)");
  switch (r.end) {
  case HT_BENCH_END_DONE:
    if (r.safe_confirmed != HT_WRITE_NOT_CONFIRMED) return log_bad ? CLI_FAILED : CLI_OK;
    cli_error("bench: done after %ld periods, but the %s%s%s", r.periods, safe, kept_in, kept);
    return CLI_FAILED;
  case HT_BENCH_END_STOPPED:
    cli_error("bench: interrupted after %ld periods; %s%s%s", r.periods, safe, kept_in, kept);
    return CLI_FAILED;
  case HT_BENCH_END_LOST:
    if (r.t_fault_s >= 0)
      cli_error("bench: lost the bench at t = %.3f s: %s; %s%s%s", r.t_fault_s, r.fault, safe, kept_in, kept);
    else
      cli_error("bench: lost the bench after %ld periods; %s%s%s", r.periods, safe, kept_in, kept);
    return CLI_FAILED;
  default:
    cli_error("bench: fault at t = %.3f s: %s; %s%s%s", r.t_fault_s, r.fault, safe,
              r.safe_confirmed == HT_WRITE_NOT_CONFIRMED ? "" : ", held to the end", "");
    return CLI_FAILED;
  }
}

static const char k_vbench_about[] =
    "Serves the scenario's simulated plant over Modbus/TCP through the register map\n"
    "(docs/register-map.md), taking the commands a controller writes.  It runs a\n"
    "plant, not a law: --params and --set make that plant; the law that drives it\n"
    "is the one of 'hydrotherm bench', whose --design-params and --design-set design\n"
    "it on another plant.\n";
static const char k_vbench_epilog[] =
    "The bench serves until SIGINT/SIGTERM; with --once or --until it exits by itself\n"
    "once the controller has gone (it controlled, disconnected, and no client has been\n"
    "connected for 2 s: a controller that reconnects carries on).\n"
    "\n"
    "examples:\n"
    "  hydrotherm virtual-bench examples/thesis/test01.yaml --lockstep --once &\n"
    "  hydrotherm bench examples/thesis/test01.yaml --io modbus-tcp://127.0.0.1:1502 --lockstep\n"
    "  hydrotherm virtual-bench examples/thesis/test01.yaml --rt-priority 40 --mlock --once\n"
    "\n"
    "exit status: 0 served to the end or stopped, 1 the plant or the listener failed,\n"
    "2 bad input\n";

/* --listen [HOST:]PORT or [IPV6]:PORT into host and port (the library's one
 * address parser, as for --io modbus-tcp://); one error line. */
static int split_listen(const char* v, char* host, size_t hn, int* port) {
  ht_net_addr na;
  char err[512];
  if (ht_net_addr_parse(v, 1, &na, err, sizeof err)) {
    cli_error("--listen %s", err);
    return -1;
  }
  snprintf(host, hn, "%s", na.host);
  *port = na.port;
  return 0;
}

typedef struct listen_addr {
  char host[256];
  int* port;
} listen_addr;

static int listen_opt(const cli_opt* opt, const char* v, void* target) {
  (void)opt;
  listen_addr* l = target;
  return split_listen(v, l->host, sizeof l->host, l->port);
}

int cli_virtual_bench(int argc, char** argv) {
  common_args a;
  memset(&a, 0, sizeof a);
  ht_vbench_options o;
  ht_vbench_options_default(&o);
  listen_addr la = {.port = &o.port};
  snprintf(la.host, sizeof la.host, "127.0.0.1");
  char* host = la.host;
  int realtime = 0;
  cli_view cv;
  memset(&cv, 0, sizeof cv);
  const cli_opt opts[] = {
      {.name = "--listen", .kind = CLI_CALL, .target = &la, .arg = "[HOST:]PORT", .call = listen_opt,
       .help = "address to listen on (default: 127.0.0.1:1502; PORT alone: 127.0.0.1); dotted "
               "decimal IPv4, [IPV6] (an IPv4-mapped [::ffff:a.b.c.d] is used as a.b.c.d) or a "
               "name (localhost); every address it resolves to is bound, and must be loopback "
               "unless --allow-remote"},
      {.name = "--allow-remote", .kind = CLI_FLAG, .target = &o.allow_remote,
       .help = "allow a listen address other hosts can reach"},
      {.name = "--idle-timeout", .kind = CLI_NUM, .target = &o.idle_timeout_s, .arg = "S",
       .lo = 1e-3, .hi = 1e6, .help = "close a connection silent for S seconds (default: 30)"},
      {.name = "--frame-timeout", .kind = CLI_NUM, .target = &o.frame_timeout_s, .arg = "S",
       .lo = 1e-3, .hi = 1e6,
       .help = "close a connection whose request stays incomplete S s (default: 1)"},
      {.name = "--realtime", .kind = CLI_FLAG, .target = &realtime,
       .help = "advance the plant on the wall clock (the default)"},
      {.name = "--lockstep", .kind = CLI_FLAG, .target = &o.lockstep,
       .help = "advance one period per step request (sequence register)"},
      COMMON_OPTS(&a),
      {.name = "--watchdog", .kind = CLI_LONG, .target = &o.watchdog_periods, .arg = "N", .lo = 1,
       .hi = 100000000,
       .help = "no command for N periods: safe state, held until a reset (bit 15 of holding "
               "register inject) (default: 50)"},
      {.name = "--open-thermocouple-at", .kind = CLI_NUM, .target = &o.open_tc_at_s, .arg = "S",
       .lo = 0, .hi = 1e9,
       .help = "the engine thermocouple reads full scale from bench time S on (fault injection; "
               "also holding register 'inject')"},
      {.name = "--until", .kind = CLI_NUM, .target = &o.t_end_s, .arg = "S", .lo = 1e-6, .hi = 1e9,
       .help = "the plant stops at bench time S; then serve until the controller has gone (as "
               "--once: its last write and read-back are answered), or exit at once when nobody "
               "is in control"},
      {.name = "--once", .kind = CLI_FLAG, .target = &o.once,
       .help = "serve one controller: exit (status 0) once a client has controlled the bench "
               "and no client has been connected since for 2 s (the longest wait of bench --io "
               "between two connection attempts) (default: serve until SIGINT/SIGTERM)"},
      RT_OPTS(&o.rt_priority, &o.lock_memory, &o.cpu),
      {.name = "--view", .kind = CLI_STR, .target = &cv.spec, .arg = "[ADDR:]PORT",
       .help = "serve the live console of the plant (read-only) on http://ADDR:PORT/ (ADDR default "
               "127.0.0.1; loopback only unless --allow-remote)"},
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "virtual-bench",
                          .usage = "hydrotherm virtual-bench FILE.yaml [OPTIONS]",
                          .about = k_vbench_about,
                          .tables = tables,
                          CLI_SCENARIO_POS(&a.yaml, &a.npos),
                          .epilog = k_vbench_epilog};
  const int st = cli_opts_parse(&set, argc, argv);
  if (st != CLI_OK) return cli_opts_end(st, &a.so.sets, NULL);
  if (realtime && o.lockstep) {
    cli_error("virtual-bench: give --lockstep or --realtime, not both");
    cli_list_free(&a.so.sets);
    return CLI_BADINPUT;
  }
  ht_regmap map;
  ht_config* c = load_config(&a, &map);
  /* the log's header: the files with their hashes, the --set list */
  ht_run_meta meta;
  if (c) {
    char merr[1024];
    if (ht_run_meta_inputs(&meta, "bench log", a.yaml, a.so.params, (const char* const*)a.so.sets.v,
                           a.so.sets.n, merr, sizeof merr) != HT_OK) {
      cli_error("bench: %s", merr);
      ht_config_free(&c);
    }
  }
  cli_list_free(&a.so.sets);
  if (!c) return CLI_BADINPUT;
  o.host = host;
  o.map = &map;
  o.msg = stderr;
  o.stop = &g_stop;
  install_signals();
  cv.allow_remote = o.allow_remote;
  if (cli_view_start(&cv, c, "virtual bench", ht_config_name(c), "external (the plant alone)", a.desc)) {
    ht_config_free(&c);
    return CLI_BADINPUT;
  }
  if (cv.v) {
    o.on_step = cli_view_bench_period;
    o.step_user = &cv;
  }
  char err[512];
  const int rc = ht_virtual_bench_run(c, &o, err, sizeof err);
  cli_view_stop(&cv);
  ht_config_free(&c);
  if (rc) {
    cli_error("%s", err);
    return rc == HT_EIO || rc == HT_ESOLVER ? CLI_FAILED : CLI_BADINPUT;
  }
  return CLI_OK;
}
