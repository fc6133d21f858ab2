/* main.c -- the hydrotherm command-line program: subcommand dispatch, the
 * top-level help, and the small helpers the subcommands share.
 *
 * Exit statuses: 0 success, 1 a run failed (solver failure, interrupted,
 * a file could not be written), 2 bad input (unknown option or key, a value
 * out of range, a bad scenario file).  Errors are one line on stderr.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

/* The one piece of mutable static state: a signal handler can do nothing but
 * set a flag, and the sample callback polls it to stop the run cleanly. */
static volatile sig_atomic_t g_interrupted = 0;

static void on_signal(int sig) {
  (void)sig;
  g_interrupted = 1;
}

int cli_interrupted(void) {
  return g_interrupted != 0;
}

void cli_error(const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  fputs("hydrotherm: ", stderr);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
  va_end(ap);
}

int cli_opt_value(int argc, char** argv, int* i, const char* name, const char** value) {
  const char* a = argv[*i];
  const size_t n = strlen(name);
  if (strncmp(a, name, n) != 0) return 0;
  if (a[n] == '=') {
    *value = a + n + 1;
    return 1;
  }
  if (a[n] != '\0') return 0;
  if (*i + 1 >= argc) {
    cli_error("option %s needs a value", name);
    return -1;
  }
  *value = argv[++*i];
  return 1;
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

void cli_json_number(FILE* f, double v) {
  if (isfinite(v))
    fprintf(f, "%.10g", v);
  else
    fputs("null", f);
}

void cli_json_string(FILE* f, const char* s) {
  fputc('"', f);
  for (; s && *s; ++s) {
    const unsigned char ch = (unsigned char)*s;
    if (ch == '"' || ch == '\\')
      fprintf(f, "\\%c", ch);
    else if (ch < 0x20)
      fprintf(f, "\\u%04x", ch);
    else
      fputc(ch, f);
  }
  fputc('"', f);
}

static void usage(FILE* f) {
  fputs(
      "usage: hydrotherm COMMAND [OPTIONS]\n"
      "\n"
      "Simulates the hydraulically actuated engine-cooling system of Frick (Clemson,\n"
      "2007): fan and pump on hydraulic motors, servo or poppet valves, engine and\n"
      "radiator, PID temperature control.  SI units throughout (K, W, Pa, m^3/s, s).\n"
      "\n"
      "commands:\n"
      "  run [FILE.yaml]   run one scenario (no FILE: thesis Test 1 on the built-in\n"
      "                    defaults) and write its results CSV and metrics\n"
      "  campaign          run the thesis tests 1-10 (Table 4.3) and compare with it\n"
      "  params            list every parameter with unit, default, range and source\n"
      "\n"
      "options:\n"
      "  -h, --help        this help; 'hydrotherm COMMAND --help' for a command's options\n"
      "  --version         print the version\n"
      "\n"
      "exit status:\n"
      "  0  success\n"
      "  1  a run failed (solver failure, interrupted, a file could not be written);\n"
      "     the results computed up to the failure are kept\n"
      "  2  bad input (unknown option or key, value out of range, bad scenario file);\n"
      "     nothing is written\n",
      f);
}

int main(int argc, char** argv) {
  if (argc < 2) {
    usage(stderr);
    return CLI_BADINPUT;
  }
  const char* cmd = argv[1];
  if (strcmp(cmd, "-h") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "help") == 0) {
    if (strcmp(cmd, "help") == 0 && argc > 2) {
      char* sub[] = {argv[2], "--help", NULL};
      if (strcmp(argv[2], "run") == 0) return cmd_run(2, sub);
      if (strcmp(argv[2], "campaign") == 0) return cmd_campaign(2, sub);
      if (strcmp(argv[2], "params") == 0) return cmd_params(2, sub);
    }
    usage(stdout);
    return CLI_OK;
  }
  if (strcmp(cmd, "--version") == 0) {
    printf("hydrotherm %s\n", ht_version());
    return CLI_OK;
  }

  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);

  if (strcmp(cmd, "run") == 0) return cmd_run(argc - 1, argv + 1);
  if (strcmp(cmd, "campaign") == 0) return cmd_campaign(argc - 1, argv + 1);
  if (strcmp(cmd, "params") == 0) return cmd_params(argc - 1, argv + 1);
  cli_error("unknown command '%s': expected run, campaign or params (see 'hydrotherm --help')",
            cmd);
  return CLI_BADINPUT;
}
