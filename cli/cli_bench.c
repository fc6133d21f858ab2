/* cli_bench.c -- `hydrotherm bench` (the scenario's controller against a bench
 * over Modbus/TCP or a replay file) and `hydrotherm virtual-bench` (the
 * simulated plant served over Modbus/TCP).
 *
 * Both build the configuration as `run` does (defaults, YAML file, --set in
 * order), install their own SIGINT/SIGTERM (stop cleanly) and SIGUSR1
 * (jitter report) handlers, and turn the library's result into one line and
 * an exit status: 0 done, 1 a fault, a lost bench or an interruption (the log
 * up to there is kept), 2 bad input.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "hydrotherm/hydrotherm_control.h"

#include <signal.h>
#include <stdlib.h>
#include <string.h>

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

static void install_signals(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sigemptyset(&sa.sa_mask);
  sa.sa_handler = on_stop; /* no SA_RESTART: a blocking call returns EINTR */
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
  sa.sa_handler = on_report;
  sigaction(SIGUSR1, &sa, NULL);
  sa.sa_handler = SIG_IGN; /* a dead peer is an error return, not a signal */
  sigaction(SIGPIPE, &sa, NULL);
}

static int parse_double(const char* opt, const char* text, double lo, double hi, double* out) {
  char* end = NULL;
  const double v = strtod(text, &end);
  if (end == text || *end || !(v >= lo && v <= hi)) {
    cli_error("%s '%s': expected a number in [%g, %g]", opt, text, lo, hi);
    return -1;
  }
  *out = v;
  return 0;
}

/* Shared: configuration from FILE.yaml and --set; map from --map. */
typedef struct common_args {
  const char* yaml;
  const char* sets[64];
  int nsets;
  const char* map_path;
  char params[512];
} common_args;

/* 1 consumed, 0 not ours, -1 error */
static int common_option(int argc, char** argv, int* i, common_args* a) {
  const char* v = NULL;
  int m;
  if ((m = cli_opt_value(argc, argv, i, "--set", &v)) != 0) {
    if (m < 0) return -1;
    if (a->nsets >= 64) {
      cli_error("--set: at most 64 overrides");
      return -1;
    }
    a->sets[a->nsets++] = v;
    return 1;
  }
  if ((m = cli_opt_value(argc, argv, i, "--map", &v)) != 0) {
    if (m < 0) return -1;
    a->map_path = v;
    return 1;
  }
  if (argv[*i][0] != '-' && !a->yaml) {
    a->yaml = argv[*i];
    return 1;
  }
  return 0;
}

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
  size_t off = (size_t)snprintf(a->params, sizeof a->params, "thesis bench");
  for (int k = 0; k < a->nsets; ++k) {
    if (ht_config_set_arg(c, a->sets[k], err, sizeof err)) {
      cli_error("--set %s", err);
      ht_config_free(&c);
      return NULL;
    }
    if (off < sizeof a->params)
      off += (size_t)snprintf(a->params + off, sizeof a->params - off, "%s%s", k ? " " : " + --set ",
                              a->sets[k]);
  }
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

static void bench_usage(FILE* f) {
  fputs(
      "usage: hydrotherm bench FILE.yaml --io URI [options]\n"
      "\n"
      "Runs the scenario's controller (the PID that 'run' simulates) against a bench:\n"
      "reads the sensors, writes the commands, logs every period.\n"
      "\n"
      "  --io URI            modbus-tcp://HOST:PORT (an I/O module, PLC or\n"
      "                      'hydrotherm virtual-bench') or replay:FILE.csv\n"
      "  --out FILE          per-period CSV log, flushed every period (header lines '#')\n"
      "  --set KEY=VALUE     override a parameter or scenario key (repeatable)\n"
      "  --map FILE          register map file (docs/register-map.md); default built-in\n"
      "  --lockstep          no wall pacing: each command write is the bench's step request\n"
      "  --duration S        controller time to run (default: the scenario's duration_s)\n"
      "  --timeout S         Modbus response timeout (default 0.5 s)\n"
      "  --give-up S         end the run when the link stays down this long (default 5 s)\n"
      "  --rt-priority N     ask for SCHED_FIFO priority N (1-99)\n"
      "  --mlock             lock memory (mlockall)\n"
      "\n"
      "Faults (timeout, lost link, sensor out of range) write the safe state (fan and\n"
      "pump 10 V, heaters off) in the same period and hold it.  SIGINT/SIGTERM stop\n"
      "with the safe state written; SIGUSR1 prints the jitter report.\n"
      "exit status: 0 done, 1 fault / lost bench / interrupted, 2 bad input\n",
      f);
}

int cli_bench(int argc, char** argv) {
  common_args a;
  memset(&a, 0, sizeof a);
  const char *uri = NULL, *out = NULL, *v = NULL;
  ht_bench_options o;
  ht_bench_options_default(&o);
  ht_io_options io_opt;
  ht_io_options_default(&io_opt);
  for (int i = 1; i < argc; ++i) {
    int m;
    if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
      bench_usage(stdout);
      return CLI_OK;
    }
    if ((m = common_option(argc, argv, &i, &a)) != 0) {
      if (m < 0) return CLI_BADINPUT;
      continue;
    }
    if ((m = cli_opt_value(argc, argv, &i, "--io", &uri)) != 0) {
      if (m < 0) return CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--out", &out)) != 0) {
      if (m < 0) return CLI_BADINPUT;
    } else if (strcmp(argv[i], "--lockstep") == 0) {
      o.lockstep = 1;
    } else if (strcmp(argv[i], "--mlock") == 0) {
      o.lock_memory = 1;
    } else if ((m = cli_opt_value(argc, argv, &i, "--duration", &v)) != 0) {
      if (m < 0 || parse_double("--duration", v, 1e-6, 1e9, &o.duration_s)) return CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--timeout", &v)) != 0) {
      if (m < 0 || parse_double("--timeout", v, 1e-4, 60, &io_opt.timeout_s)) return CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--give-up", &v)) != 0) {
      if (m < 0 || parse_double("--give-up", v, 1e-3, 1e6, &o.give_up_s)) return CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--rt-priority", &v)) != 0) {
      long pr;
      if (m < 0 || cli_parse_count("--rt-priority", v, 1, 99, &pr)) return CLI_BADINPUT;
      o.rt_priority = (int)pr;
    } else {
      cli_error("bench: unknown option '%s' (see 'hydrotherm bench --help')", argv[i]);
      return CLI_BADINPUT;
    }
  }
  if (!uri) {
    cli_error("bench: --io URI is required (modbus-tcp://HOST:PORT or replay:FILE.csv)");
    return CLI_BADINPUT;
  }
  ht_regmap map;
  ht_config* c = load_config(&a, &map);
  if (!c) return CLI_BADINPUT;
  io_opt.map = &map;
  install_signals();
  char err[512];
  ht_io io;
  int rc = ht_io_open(uri, &io_opt, &io, err, sizeof err);
  if (rc) {
    cli_error("bench: %s", err);
    ht_config_free(&c);
    return rc == HT_EIO ? CLI_FAILED : CLI_BADINPUT;
  }
  FILE* log = NULL;
  if (out && !(log = fopen(out, "w"))) {
    cli_error("bench: cannot create '%s'", out);
    ht_io_close(&io);
    ht_config_free(&c);
    return CLI_BADINPUT;
  }
  o.log = log;
  /* fault events go to the log's '#' lines; stderr gets the one summary line
   * below (and the SCHED_FIFO / mlock messages; SIGUSR1 reports go to stderr) */
  o.msg = (o.rt_priority > 0 || o.lock_memory) ? stderr : NULL;
  o.scenario = a.yaml;
  o.params = a.params;
  o.io_uri = uri;
  o.stop = &g_stop;
  o.report = &g_report;
  ht_bench_result r;
  /* the scenario's law: the object `run` simulates */
  ht_controller law = {0};
  {
    rc = ht_scenario_controller_create(c, &law, err, sizeof err);
    if (rc) {
      cli_error("bench: %s", err);
      ht_io_close(&io);
      if (log) fclose(log);
      ht_config_free(&c);
      return rc == HT_EINVAL ? CLI_BADINPUT : CLI_FAILED;
    }
    o.controller = &law;
  }
  rc = ht_bench_run(c, &io, &o, &r, err, sizeof err);
  ht_controller_free(&law);
  ht_io_close(&io);
  if (log) fclose(log);
  ht_config_free(&c);
  if (rc) {
    cli_error("bench: %s", err);
    return CLI_BADINPUT;
  }
  ht_bench_report(stdout, &r);
  switch (r.end) {
  case HT_BENCH_END_DONE: return CLI_OK;
  case HT_BENCH_END_STOPPED:
    cli_error("bench: interrupted after %ld periods; safe state written%s%s", r.periods,
              out ? ", log kept in " : "", out ? out : "");
    return CLI_FAILED;
  case HT_BENCH_END_LOST:
    cli_error("bench: lost the bench at t = %.3f s: %s; safe state held%s%s", r.t_fault_s, r.fault,
              out ? ", log kept in " : "", out ? out : "");
    return CLI_FAILED;
  default:
    cli_error("bench: fault at t = %.3f s: %s; safe state written and held to the end", r.t_fault_s,
              r.fault);
    return CLI_FAILED;
  }
}

static void vbench_usage(FILE* f) {
  fputs(
      "usage: hydrotherm virtual-bench FILE.yaml [options]\n"
      "\n"
      "Serves the scenario's simulated plant over Modbus/TCP through the register map\n"
      "(docs/register-map.md), taking the commands a controller writes.\n"
      "\n"
      "  --listen HOST:PORT  address to listen on (default 127.0.0.1:1502); a name\n"
      "                      (localhost) or [IPV6]:PORT; every address it resolves\n"
      "                      to is bound, and must be loopback unless --allow-remote\n"
      "  --allow-remote      allow a listen address other hosts can reach\n"
      "  --idle-timeout S    close a connection silent for S seconds (default 30)\n"
      "  --frame-timeout S   close a connection whose request stays incomplete S s (default 1)\n"
      "  --realtime          advance the plant on the wall clock (default)\n"
      "  --lockstep          advance one period per step request (sequence register)\n"
      "  --set KEY=VALUE     override a parameter or scenario key (repeatable)\n"
      "  --map FILE          register map file; default built-in\n"
      "  --watchdog N        no command for N periods: safe state, held until a reset\n"
      "                      (bit 15 of holding register inject; default 50)\n"
      "  --open-thermocouple-at S  the engine thermocouple reads full scale from bench\n"
      "                      time S on (fault injection; also holding register 'inject')\n"
      "  --until S           stop serving at bench time S\n",
      f);
}

/* --listen HOST:PORT or [IPV6]:PORT into host and port; one error line. */
static int split_listen(const char* v, char* host, size_t hn, int* port) {
  const char* colon = NULL;
  const char* h = v;
  size_t len = 0;
  if (v[0] == '[') {
    const char* close = strchr(v, ']');
    if (close && close[1] == ':') {
      h = v + 1;
      len = (size_t)(close - h);
      colon = close + 1;
    }
  } else {
    colon = strrchr(v, ':');
    if (colon) len = (size_t)(colon - v);
    if (colon && memchr(v, ':', len)) {
      cli_error("--listen '%s': an IPv6 address goes in brackets: [ADDR]:PORT", v);
      return -1;
    }
  }
  char* end = NULL;
  const long p = colon ? strtol(colon + 1, &end, 10) : 0;
  if (!colon || len == 0 || len >= hn || end == colon + 1 || *end || p < 1 || p > 65535) {
    cli_error("--listen '%s': expected HOST:PORT or [IPV6]:PORT with a port 1-65535", v);
    return -1;
  }
  memcpy(host, h, len);
  host[len] = '\0';
  *port = (int)p;
  return 0;
}

int cli_virtual_bench(int argc, char** argv) {
  common_args a;
  memset(&a, 0, sizeof a);
  ht_vbench_options o;
  ht_vbench_options_default(&o);
  const char* v = NULL;
  char host[256];
  snprintf(host, sizeof host, "127.0.0.1");
  for (int i = 1; i < argc; ++i) {
    int m;
    if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) {
      vbench_usage(stdout);
      return CLI_OK;
    }
    if ((m = common_option(argc, argv, &i, &a)) != 0) {
      if (m < 0) return CLI_BADINPUT;
      continue;
    }
    if ((m = cli_opt_value(argc, argv, &i, "--listen", &v)) != 0) {
      if (m < 0) return CLI_BADINPUT;
      int port = 0;
      if (split_listen(v, host, sizeof host, &port)) return CLI_BADINPUT;
      o.port = port;
    } else if (strcmp(argv[i], "--allow-remote") == 0) {
      o.allow_remote = 1;
    } else if ((m = cli_opt_value(argc, argv, &i, "--idle-timeout", &v)) != 0) {
      if (m < 0 || parse_double("--idle-timeout", v, 1e-3, 1e6, &o.idle_timeout_s)) return CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--frame-timeout", &v)) != 0) {
      if (m < 0 || parse_double("--frame-timeout", v, 1e-3, 1e6, &o.frame_timeout_s)) return CLI_BADINPUT;
    } else if (strcmp(argv[i], "--lockstep") == 0) {
      o.lockstep = 1;
    } else if (strcmp(argv[i], "--realtime") == 0) {
      o.lockstep = 0;
    } else if ((m = cli_opt_value(argc, argv, &i, "--watchdog", &v)) != 0) {
      if (m < 0 || cli_parse_count("--watchdog", v, 1, 100000000, &o.watchdog_periods)) return CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--open-thermocouple-at", &v)) != 0) {
      if (m < 0 || parse_double("--open-thermocouple-at", v, 0, 1e9, &o.open_tc_at_s)) return CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--until", &v)) != 0) {
      if (m < 0 || parse_double("--until", v, 1e-6, 1e9, &o.t_end_s)) return CLI_BADINPUT;
    } else {
      cli_error("virtual-bench: unknown option '%s' (see 'hydrotherm virtual-bench --help')", argv[i]);
      return CLI_BADINPUT;
    }
  }
  ht_regmap map;
  ht_config* c = load_config(&a, &map);
  if (!c) return CLI_BADINPUT;
  o.host = host;
  o.map = &map;
  o.msg = stderr;
  o.stop = &g_stop;
  install_signals();
  char err[512];
  const int rc = ht_virtual_bench_run(c, &o, err, sizeof err);
  ht_config_free(&c);
  if (rc) {
    cli_error("%s", err);
    return rc == HT_EIO || rc == HT_ESOLVER ? CLI_FAILED : CLI_BADINPUT;
  }
  return CLI_OK;
}
