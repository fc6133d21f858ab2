/* main.c -- the hydrotherm command-line program: subcommand dispatch, the
 * top-level help, and the small helpers the subcommands share.
 *
 * Exit statuses: 0 success, 1 a run failed (solver failure, interrupted,
 * a file could not be written), 2 bad input (unknown option or key, a value
 * out of range, a bad scenario file).  Errors are one line on stderr.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"
#include "cli_doc.h"
#include "ht_version_info.h" /* generated: cmake/ht_revision.cmake */

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* The one piece of mutable static state: a signal handler can do nothing but
 * set a flag, and the sample callback polls it to stop the run cleanly. */
static volatile sig_atomic_t g_interrupted = 0;

static void on_signal(int sig) { g_interrupted = sig; }

int cli_interrupted(void) {
  return g_interrupted != 0;
}

const char* cli_signal_name(void) {
  switch (g_interrupted) {
  case SIGINT: return " by SIGINT";
  case SIGTERM: return " by SIGTERM";
  case SIGHUP: return " by SIGHUP";
  case SIGPIPE: return " by SIGPIPE";
  case SIGALRM: return " by SIGALRM";
  case SIGUSR1: return " by SIGUSR1";
  default: return "";
  }
}

/* The one signal policy of every command: SIGINT, SIGTERM and the signals
 * whose default would kill a run and lose its temporary files and its best
 * point so far (SIGHUP, SIGPIPE, SIGALRM, SIGUSR1) set the flag, and every
 * long loop polls it.  SIGXFSZ (over `ulimit -f`) is ignored, so the write
 * returns EFBIG and is reported like a full disk. */
static void install_signals(void) {
  static const int sigs[] = {SIGINT, SIGTERM, SIGHUP, SIGPIPE, SIGALRM, SIGUSR1};
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sigemptyset(&sa.sa_mask);
  sa.sa_handler = on_signal;
  for (size_t i = 0; i < sizeof sigs / sizeof sigs[0]; ++i) sigaction(sigs[i], &sa, NULL);
  sa.sa_handler = SIG_IGN;
  sigaction(SIGXFSZ, &sa, NULL);
}

/* Set once before any worker thread starts (MPI ranks other than 0). */
static int g_error_mute = 0;

/* "1h02m", "3m05s", "12s"; "?" for a time not known */
void cli_format_duration(char* buf, size_t n, double s) {
  if (!isfinite(s) || s < 0) {
    snprintf(buf, n, "?");
    return;
  }
  const long t = (long)(s + 0.5);
  if (t >= 3600)
    snprintf(buf, n, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else if (t >= 60)
    snprintf(buf, n, "%ldm%02lds", t / 60, t % 60);
  else
    snprintf(buf, n, "%lds", t);
}

void cli_error_mute(int mute) {
  g_error_mute = mute;
}

void cli_error(const char* fmt, ...) {
  if (g_error_mute) return;
  va_list ap;
  va_start(ap, fmt);
  /* one line at a time when runs report from worker threads (--jobs) */
  flockfile(stderr);
  fputs("hydrotherm: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  funlockfile(stderr);
  va_end(ap);
}

int cli_parse_count(const char* opt, const char* text, long lo, long hi, long* out) {
  char* end = NULL;
  errno = 0;
  const long v = strtol(text, &end, 10);
  if (end == text || *end != '\0' || errno == ERANGE || v < lo || v > hi) {
    cli_error("%s '%s': expected an integer in [%ld, %ld]", opt, text, lo, hi);
    return -1;
  }
  *out = v;
  return 0;
}

int cli_out_dir(const char* opt, const char* dir, int* made) {
  struct stat st;
  *made = 0;
  if (stat(dir, &st) == 0) {
    if (S_ISDIR(st.st_mode)) return 0;
    cli_error("%s '%s': not a directory: expected a directory (or a new one in an existing "
              "directory)", opt, dir);
    return -1;
  }
  if (errno != ENOENT) {
    cli_error("%s '%s': %s", opt, dir, strerror(errno));
    return -1;
  }
  if (cli_dir_writable(dir)) return -1; /* a new directory: its parent must take it */
  if (mkdir(dir, 0777) != 0) {
    cli_error("%s '%s': cannot make the directory: %s", opt, dir, strerror(errno));
    return -1;
  }
  *made = 1;
  return 0;
}

/* The subcommands.  To add one: a cmd_<name>(argc, argv) in its own cli_<name>.c,
 * its declaration in cli.h, and one line here (name, function, one-line help;
 * the help may run over several lines, each indented like the first).  The
 * top-level --help, the manual page and the bash completion are written from
 * this table and the commands' option tables (cli_doc.h). */

int cmd_tune(int argc, char** argv); /* cli_tune.c */
int cmd_fmu(int argc, char** argv);  /* cli_fmu.c */
static const cli_command k_commands[] = {
    {"run", cmd_run,
     "run one scenario (no FILE: thesis Test 1 on the built-in\n"
     "defaults) and write its results (CSV or MAT), metrics, figure"},
    {"campaign", cmd_campaign,
     "run the thesis tests 1-10 (Table 4.3; --valves poppet: 11-20,\n"
     "Table 4.4) and compare with it"},
    {"plot", cmd_plot, "draw a results CSV or a bench log as a run's figure (gnuplot)"},
    {"params", cmd_params, "list every parameter with unit, default, range and source"},
    {"radiator", cli_radiator,
     "radiator outlet temperature vs air speed (Fig 4.5, e-NTU or\n"
     "Nusselt); --profile: along the tube (Fig 4.6)"},
    {"bench", cli_bench,
     "run the scenario's controller against a bench\n"
     "(modbus-tcp://HOST:PORT or replay:FILE.csv), logging every period"},
    {"virtual-bench", cli_virtual_bench,
     "serve the simulated plant over Modbus/TCP (127.0.0.1:1502,\n"
     "--lockstep or --realtime)"},
    {"lag", cmd_lag, "speed lag behind a sinusoidal valve command (Fig 3.6), J/f sweeps"},
    {"linearize", cmd_linearize,
     "state-space model (A, B, C, D) of the plant at an operating point,\n"
     "eigenvalues and time constants"},
    {"bode", cmd_bode,
     "frequency response (magnitude, phase, lag) of the linear model;\n"
     "--check against sines through the nonlinear plant"},
    {"margins", cmd_margins,
     "gain, phase and delay margins of the control loops (PID, LQI, MPC)\n"
     "from the linear model, broken at each valve"},
    {"characterize", cmd_characterize, "steady speed vs spool position per supply pressure (Fig 3.5)"},
    {"calibrate", cmd_calibrate,
     "fit parameters to measurements (metrics, bench logs): weighted least\n"
     "squares, standard errors, correlations (docs/calibrate.md)"},
    {"fmu", cmd_fmu,
     "the scenario's plant as an FMI 2.0 co-simulation FMU (FMPy,\n"
     "OpenModelica, Simulink; docs/fmu.md)"},
    {"tune", cmd_tune, "tune a controller's gains over scenarios (NLopt) for tracking error and power"},
    {"sweep", cmd_sweep,
     "grid, Monte Carlo or Latin hypercube over any keys: one row of\n"
     "metrics per point (--jobs threads; mpirun -n R for ranks)"},
};
#define NCOMMANDS ((int)(sizeof k_commands / sizeof k_commands[0]))

static const cli_command* find_command(const char* name) {
  for (int i = 0; i < NCOMMANDS; ++i)
    if (strcmp(k_commands[i].name, name) == 0) return &k_commands[i];
  return NULL;
}

/* The program as --help, the manual page and the completion show it. */
static const cli_opt k_top_opts[] = {
    {.name = "--help", .alias = "-h", .kind = CLI_FLAG,
     .help = "this help; 'hydrotherm COMMAND --help' lists a command's\n"
             "options with their units and defaults"},
    {.name = "--version", .kind = CLI_FLAG,
     .help = "print the version and the git revision it was built from"},
    {.name = "--man", .kind = CLI_FLAG,
     .help = "write the manual page (roff) made from the option tables\n"
             "(man -l <(hydrotherm --man))"},
    {.name = "--completion", .kind = CLI_CHOICE, .arg = "bash",
     .help = "write the bash completion script made from the option\n"
             "tables (source <(hydrotherm --completion bash))"},
    {0}};
static const cli_program k_program = {
    .summary = "simulate the hydraulically actuated engine-cooling system of Frick (Clemson, 2007)",
    .about = "Simulates the hydraulically actuated engine-cooling system of Frick (Clemson,\n"
             "2007): fan and pump on hydraulic motors, servo or poppet valves, engine and\n"
             "radiator, PID temperature control.  SI units throughout (K, W, Pa, m^3/s, s).\n",
    .commands = k_commands,
    .ncommands = NCOMMANDS,
    .opts = k_top_opts,
    .exit_status =
        "  0  success\n"
        "  1  a run failed (solver failure, interrupted, a file or figure could not be\n"
        "     written); the results computed up to the failure are kept\n"
        "  2  bad input (unknown command, option or key, value out of range, bad\n"
        "     scenario file); nothing is written\n"};

/* An indented help text whose "\n" continue at column col. */
static void put_help(FILE* f, const char* help, int col) {
  for (const char* p = help; *p; ++p) {
    fputc(*p, f);
    if (*p == '\n') fprintf(f, "%*s", col, "");
  }
  fputc('\n', f);
}

static void usage(FILE* f) {
  const cli_program* p = &k_program;
  fprintf(f, "usage: hydrotherm COMMAND [OPTIONS]\n\n%s\ncommands:\n", p->about);
  for (int i = 0; i < p->ncommands; ++i) {
    fprintf(f, "  %-13s  ", p->commands[i].name);
    put_help(f, p->commands[i].help, 17);
  }
  fputs("\noptions:\n", f);
  for (const cli_opt* o = p->opts; o->kind != CLI_END; ++o) {
    char label[64];
    snprintf(label, sizeof label, "%s%s%s%s%s", o->alias ? o->alias : "", o->alias ? ", " : "",
             o->name, o->arg ? " " : "", o->arg ? o->arg : "");
    if (strlen(label) > 12)
      fprintf(f, "  %s\n%16s", label, "");
    else
      fprintf(f, "  %-12s  ", label);
    put_help(f, o->help, 16);
  }
  fprintf(f, "\nexit status:\n%s", p->exit_status);
}

/* --version: the library's version and revision (and the program's own when
 * the library it loaded was built from another). */
static int print_version(void) {
  printf("hydrotherm %s (revision %s)\n", ht_version(), ht_revision());
  if (strcmp(ht_version(), HT_VERSION) || strcmp(ht_revision(), HT_REVISION))
    printf("the program itself: hydrotherm %s (revision %s)\n", HT_VERSION, HT_REVISION);
  if (fflush(stdout) != 0 || ferror(stdout)) {
    cli_error("--version: writing the output failed");
    return CLI_FAILED;
  }
  return CLI_OK;
}

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return CLI_BADINPUT;
  }
  const char* cmd = argv[1];
  if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "help") == 0) {
    if (strcmp(cmd, "help") == 0 && argc > 2) {
      const cli_command* c = find_command(argv[2]);
      char help[] = "--help";
      char* sub[] = {argv[2], help, NULL};
      if (c) return c->fn(2, sub);
      cli_error("help: unknown command '%s' (see 'hydrotherm --help')", argv[2]);
      return CLI_BADINPUT;
    }
    usage(stdout);
    return CLI_OK;
  }
  if (strcmp(cmd, "--version") == 0) return print_version();
  if (strcmp(cmd, "--man") == 0) return cli_doc_man(&k_program, stdout);
  if (strcmp(cmd, "--completion") == 0) {
    if (argc < 3)
      cli_error("--completion: expected a shell: bash");
    else if (strcmp(argv[2], "bash") != 0)
      cli_error("--completion: expected bash, got '%s'", argv[2]);
    else if (argc > 3)
      cli_error("--completion bash: unexpected argument '%s'", argv[3]);
    else
      return cli_doc_bash(&k_program, stdout);
    return CLI_BADINPUT;
  }

  install_signals();

  const cli_command* c = find_command(cmd);
  if (c) return c->fn(argc - 1, argv + 1);
  fprintf(stderr, "hydrotherm: unknown command '%s': expected ", cmd);
  for (int i = 0; i < NCOMMANDS; ++i)
    fprintf(stderr, "%s%s", k_commands[i].name,
            i + 2 < NCOMMANDS ? ", " : i + 1 < NCOMMANDS ? " or " : "");
  fputs(" (see 'hydrotherm --help')\n", stderr);
  return CLI_BADINPUT;
}
