/* cli_lag.c -- `hydrotherm lag`: the time lag of a rotor's speed behind a
 * sinusoidal valve command (Frick 2007, Figure 3.6).  The study is the
 * library's (ht_lag_study_check, ht_lag_study_run: plugin/studies/lag.c, where
 * the method is described: one run or a sweep, its report or table); this
 * file parses the options and prints.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char k_lag_about[] =
    "Drives the actuator's valve with OFFSET + AMPLITUDE sin(2 pi F t) (Figure 3.6:\n"
    "5 + 3 sin(2 pi t) V, fan supply 6890 kPa, pump supply 3450 kPa), runs the\n"
    "thesis bench open loop to periodic steady state, and reports the lag of the\n"
    "rotor speed's fundamental behind the command (thesis: fan 0.23 s, pump 0.08 s).\n";
static const char k_lag_epilog[] =
    "examples:\n"
    "  hydrotherm lag --actuator fan --json\n"
    "  hydrotherm lag --actuator fan --sweep-J --csv lagJ.csv --plot lagJ.png\n"
    "\n"
    "exit status: 0 ok; 1 a run failed or did not reach periodic steady state;\n"
    "2 bad input.\n";

int cmd_lag(int argc, char** argv) {
  ht_lag_study st = {.lag = HT_LAG_OPTIONS_INIT, .jobs = cli_default_jobs()};
  st.lag.pump = -1;
  st.lag.stop = cli_stop;
  int json = 0, sweep_J = 0, sweep_f = 0, status = CLI_OK;
  const char* csv = NULL;
  const char* plot = NULL;
  const char* values = NULL;
  cli_scenario_opts so = {0};
  const cli_opt opts[] = {
      {.name = "--actuator", .kind = CLI_CHOICE, .target = &st.lag.pump, .arg = "fan|pump",
       .help = "which rotor (required)"},
      {.name = "--offset-V", .kind = CLI_NUM, .target = &st.lag.offset_V, .arg = "V", .lo = 0, .hi = 10,
       .help = "command offset [V] (default: 5)"},
      {.name = "--amplitude-V", .kind = CLI_NUM, .target = &st.lag.amp_V, .arg = "V", .lo = 0, .hi = 10,
       .help = "command amplitude [V] (default: 3)"},
      {.name = "--freq-Hz", .kind = CLI_NUM, .target = &st.lag.freq_Hz, .arg = "F", .lo = 1e-3,
       .hi = 100, .help = "command frequency [Hz] (default: 1)"},
      CLI_SCENARIO_OPTS(&so),
      {.name = "--sweep-J", .kind = CLI_FLAG, .target = &sweep_J,
       .help = "table of lag against the rotor inertia [kg.m^2]"},
      {.name = "--sweep-freq", .kind = CLI_FLAG, .target = &sweep_f,
       .help = "table of lag against the command frequency [Hz]"},
      {.name = "--values", .kind = CLI_STR, .target = &values, .arg = "LIST",
       .help = "the sweep's values, comma separated (default: J: model inertia, 1e-3, 1e-2, "
               "0.05, the fan assembly 1/2 M R^2, 0.3; f: 0.1,0.2,0.5,1,2,5)"},
      {.name = "--csv", .kind = CLI_STR, .target = &csv, .arg = "FILE",
       .help = "write the sweep as CSV: J_kgm2 or freq_Hz, lag_s, phase_deg, amplitude_rpm (and "
               "mean_rpm)"},
      {.name = "--t-max", .kind = CLI_NUM, .target = &st.lag.t_max_s, .arg = "S", .lo = 1e-3, .hi = 1e6,
       .help = "give up on periodic steady state after S s (default: 600)"},
      {.name = "--jobs", .kind = CLI_INT, .target = &st.jobs, .arg = "N", .lo = 1, .hi = CLI_MAX_JOBS,
       .help = "sweeps: " CLI_JOBS_HELP},
      {.name = "--json", .kind = CLI_FLAG, .target = &json,
       .help = "print {\"lag_s\": ..., \"phase_deg\": ..., \"amplitude_rpm\": ...}"},
      CLI_CURVES_PLOT_OPT(&plot),
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "lag",
                          .usage = "hydrotherm lag --actuator fan|pump [OPTIONS]",
                          .about = k_lag_about,
                          .tables = tables,
                          .epilog = k_lag_epilog};
  status = cli_opts_parse(&set, argc, argv);
  const char** sets = so.sets.v;
  const int nsets = so.sets.n;
  if (status != CLI_OK) return cli_opts_end(status, &so.sets, NULL);
  st.lag.params_path = so.params;
  st.lag.sets = sets;
  st.lag.nsets = nsets;
  if (st.lag.pump < 0) {
    cli_error("lag: --actuator fan|pump is required");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && sweep_J && sweep_f) {
    cli_error("lag: give --sweep-J or --sweep-freq, not both");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && (csv || values) && !sweep_J && !sweep_f) {
    cli_error("lag: --csv and --values go with --sweep-J or --sweep-freq");
    status = CLI_BADINPUT;
  }
  char err[1024];
  st.what = sweep_J ? HT_LAG_SWEEP_J : sweep_f ? HT_LAG_SWEEP_FREQ : 0;
  if (status == CLI_OK && values) {
    st.nvalues = ht_lag_parse_values("--values", values, st.values, HT_LAG_MAX_SWEEP, err, sizeof err);
    if (st.nvalues < 0) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    }
  }
  /* the set-up, the overrides and a sweep's values, once, before any run */
  if (status == CLI_OK) {
    const int rc = ht_lag_study_check(&st, err, sizeof err);
    if (rc != HT_OK) {
      cli_error("%s", err);
      status = cli_status_of(rc);
    }
  }
  cli_file cf = {0};
  if (status == CLI_OK && cli_curves_outputs("lag", csv, plot, &cf)) status = CLI_BADINPUT;
  if (status != CLI_OK) {
    free(sets);
    return status;
  }

  int bad = 0;
  st.out = json && !st.what ? NULL : stdout; /* a sweep prints its table, --json or not */
  st.csv = cf.f;
  st.error = cli_study_error;
  st.user = &bad;
  ht_lag_study_result res;
  const int rc = ht_lag_study_run(&st, &res, err, sizeof err);
  free(sets);
  if (!st.what) {
    if (rc != HT_OK) {
      cli_error("%s", err);
      return cli_status_of(rc);
    }
    const ht_lag_result* r = &res.one;
    if (json) {
      const ht_json_num d[] = {{"lag_s", r->lag_s},
                               {"phase_deg", r->phase_deg},
                               {"amplitude_rpm", r->amplitude_rpm},
                               {"mean_rpm", r->mean_rpm}};
      ht_json_numbers(stdout, "{", ", ", d, sizeof d / sizeof d[0]);
      printf(", \"periods\": %d, \"converged\": %s}\n", r->periods, r->converged ? "true" : "false");
    }
    if (!r->converged) {
      cli_error("lag: no periodic steady state within --t-max %g s", st.lag.t_max_s);
      return CLI_FAILED;
    }
    return CLI_OK;
  }
  int failed = res.failed;
  if (rc != HT_OK) cli_error("%s", err);
  if (cf.f) {
    if (cli_file_commit(&cf))
      failed = 1;
    else
      printf("wrote %s\n", csv);
  }
  if (plot && !failed && cli_plot_curves(csv, plot)) failed = 1;
  if (bad) return CLI_BADINPUT;
  return failed ? CLI_FAILED : CLI_OK;
}
