/* cli_lag.c -- `hydrotherm lag`: the time lag of a rotor's speed behind a
 * sinusoidal valve command (Frick 2007, Figure 3.6).  The study is the
 * library's (ht_lag_run, ht_lag_sweep: plugin/studies/lag.c, where the method
 * is described); this file parses the options and prints.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define LAG_MAX_SWEEP HT_LAG_MAX_SWEEP

/* A sweep's printing, in value order. */
typedef struct lag_print {
  FILE* csv;
  int failed, bad;
} lag_print;

static int lag_sweep_emit(const ht_lag_point* p, void* user) {
  lag_print* w = user;
  const ht_lag_result* r = &p->r;
  if (p->status != HT_OK) {
    cli_error("%s", p->err);
    w->failed = 1;
    if (cli_status_of(p->status) == CLI_BADINPUT) w->bad = 1;
    printf("%12.6g %10s %10s %14s %10s\n", p->value, "-", "-", "-", "-");
    return cli_interrupted();
  }
  printf("%12.6g %10.4f %10.2f %14.2f %10.2f%s\n", p->value, r->lag_s, r->phase_deg,
         r->amplitude_rpm, r->mean_rpm, r->converged ? "" : "  (not periodic yet)");
  fflush(stdout);
  if (!r->converged) w->failed = 1;
  if (w->csv) ht_lag_csv_row(w->csv, p);
  return 0;
}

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
  ht_lag_options s = HT_LAG_OPTIONS_INIT;
  s.pump = -1;
  s.stop = cli_stop;
  int json = 0, sweep_J = 0, sweep_f = 0, status = CLI_OK, jobs = cli_default_jobs();
  const char* csv = NULL;
  const char* plot = NULL;
  const char* values = NULL;
  cli_scenario_opts so = {0};
  const cli_opt opts[] = {
      {.name = "--actuator", .kind = CLI_CHOICE, .target = &s.pump, .arg = "fan|pump",
       .help = "which rotor (required)"},
      {.name = "--offset-V", .kind = CLI_NUM, .target = &s.offset_V, .arg = "V", .lo = 0, .hi = 10,
       .help = "command offset [V] (default: 5)"},
      {.name = "--amplitude-V", .kind = CLI_NUM, .target = &s.amp_V, .arg = "V", .lo = 0, .hi = 10,
       .help = "command amplitude [V] (default: 3)"},
      {.name = "--freq-Hz", .kind = CLI_NUM, .target = &s.freq_Hz, .arg = "F", .lo = 1e-3,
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
      {.name = "--t-max", .kind = CLI_NUM, .target = &s.t_max_s, .arg = "S", .lo = 1e-3, .hi = 1e6,
       .help = "give up on periodic steady state after S s (default: 600)"},
      {.name = "--jobs", .kind = CLI_INT, .target = &jobs, .arg = "N", .lo = 1, .hi = CLI_MAX_JOBS,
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
  if (status != CLI_OK) {
    free(sets);
    return status == CLI_OPTS_HELP ? CLI_OK : status;
  }
  s.params_path = so.params;
  s.sets = sets;
  s.nsets = nsets;
  if (status == CLI_OK && s.pump < 0) {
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
  double list[LAG_MAX_SWEEP];
  int nlist = 0;
  char err[1024];
  if (status == CLI_OK && values) {
    nlist = ht_lag_parse_values("--values", values, list, LAG_MAX_SWEEP, err, sizeof err);
    if (nlist < 0) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    }
  }
  /* check the set-up and the overrides once, before any run */
  if (status == CLI_OK) {
    ht_config* c = NULL;
    const int rc = ht_lag_config(&s, &c, err, sizeof err);
    ht_config_free(&c);
    if (rc != HT_OK) {
      cli_error("%s", err);
      status = cli_status_of(rc);
    }
  }
  if (status == CLI_OK && (sweep_J || sweep_f) && !values) {
    nlist = ht_lag_sweep_defaults(&s, sweep_J ? HT_LAG_SWEEP_J : HT_LAG_SWEEP_FREQ, list,
                                  LAG_MAX_SWEEP, err, sizeof err);
    if (nlist < 0) {
      cli_error("%s", err);
      status = cli_status_of(nlist);
    }
  }
  cli_file cf = {0};
  if (status == CLI_OK && cli_curves_outputs("lag", csv, plot, &cf)) status = CLI_BADINPUT;
  if (status != CLI_OK) {
    free(sets);
    return status;
  }

  const char* name = s.pump ? "pump" : "fan";
  if (!sweep_J && !sweep_f) {
    ht_lag_result r = {0};
    const int rc = ht_lag_run(&s, &r, err, sizeof err);
    if (rc != HT_OK) cli_error("%s", err);
    status = cli_status_of(rc);
    if (status == CLI_OK) {
      if (json) {
        const cli_json_num d[] = {{"lag_s", r.lag_s},
                                  {"phase_deg", r.phase_deg},
                                  {"amplitude_rpm", r.amplitude_rpm},
                                  {"mean_rpm", r.mean_rpm}};
        cli_json_nums(stdout, "{", ", ", d, sizeof d / sizeof d[0]);
        printf(", \"periods\": %d, \"converged\": %s}\n", r.periods, r.converged ? "true" : "false");
      } else {
        printf("%s: command %g + %g sin(2 pi %g t) V\n", name, s.offset_V, s.amp_V, s.freq_Hz);
        printf("  lag        %.4f s  (%.2f deg)\n", r.lag_s, r.phase_deg);
        printf("  amplitude  %.2f rpm about a mean of %.2f rpm\n", r.amplitude_rpm, r.mean_rpm);
        printf("  periodic steady state %s after %d periods (%.1f s)\n",
               r.converged ? "reached" : "NOT reached", r.periods, r.t_end_s);
        printf("  thesis (Figure 3.6): %s lag %.2f s\n", name,
               s.pump ? HT_LAG_THESIS_PUMP_S : HT_LAG_THESIS_FAN_S);
      }
      if (!r.converged) {
        cli_error("lag: no periodic steady state within --t-max %g s", s.t_max_s);
        status = CLI_FAILED;
      }
    }
    free(sets);
    return status;
  }

  const char* col = sweep_J ? "J_kgm2" : "freq_Hz";
  printf("%s: command %g + %g sin(2 pi f t) V%s\n", name, s.offset_V, s.amp_V,
         sweep_J ? "" : ", f swept");
  printf("%12s %10s %10s %14s %10s\n", col, "lag_s", "phase_deg", "amplitude_rpm", "mean_rpm");
  if (cf.f) ht_lag_csv_header(cf.f, sweep_J ? HT_LAG_SWEEP_J : HT_LAG_SWEEP_FREQ);
  static ht_lag_point points[LAG_MAX_SWEEP];
  lag_print pr = {.csv = cf.f};
  ht_lag_sweep_options sw_o = HT_LAG_SWEEP_OPTIONS_INIT;
  sw_o.lag = s;
  sw_o.what = sweep_J ? HT_LAG_SWEEP_J : HT_LAG_SWEEP_FREQ;
  sw_o.values = list;
  sw_o.nvalues = nlist;
  sw_o.jobs = jobs;
  sw_o.progress = lag_sweep_emit;
  sw_o.user = &pr;
  if (ht_lag_sweep(&sw_o, points) < 0) {
    cli_error("out of memory");
    pr.failed = 1;
  }
  lag_print sw = pr;
  int failed = sw.failed;
  if (sw.bad) status = CLI_BADINPUT;
  if (cf.f) {
    if (cli_file_commit(&cf))
      failed = 1;
    else
      printf("wrote %s\n", csv);
  }
  if (plot && !failed && cli_plot_curves(csv, plot)) failed = 1;
  free(sets);
  if (status == CLI_BADINPUT) return status;
  return failed ? CLI_FAILED : CLI_OK;
}
