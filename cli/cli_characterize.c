/* cli_characterize.c -- `hydrotherm characterize`: steady-state actuator speed
 * against spool position x/x_max for several supply pressures (Frick 2007,
 * Figure 3.5).  The study is the library's (ht_char_check, ht_char_study:
 * plugin/studies/characterize.c, its grid, table and CSV); this file parses
 * the options and prints.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

static const char k_char_about[] =
    "Steady-state speed of the actuator against spool position x/x_max for each\n"
    "supply pressure (Figure 3.5), from open-loop runs of the thesis bench.\n";
static const char k_char_epilog[] =
    "examples:\n"
    "  hydrotherm characterize --actuator fan --csv fan.csv --plot fan.png\n"
    "\n"
    "exit status: 0 ok; 1 a run failed or did not settle; 2 bad input.\n";

int cmd_characterize(int argc, char** argv) {
  ht_char_options co = HT_CHAR_OPTIONS_INIT; /* the defaults: 11 points, 300 s */
  co.pump = -1;
  co.jobs = cli_default_jobs();
  int status = CLI_OK;
  const char* supply = NULL;
  const char* csv = NULL;
  const char* plot = NULL;
  cli_scenario_opts so = {0};
  const cli_opt opts[] = {
      {.name = "--actuator", .kind = CLI_CHOICE, .target = &co.pump, .arg = "fan|pump",
       .help = "which rotor (required)"},
      {.name = "--supply-kPa", .kind = CLI_STR, .target = &supply, .arg = "LIST",
       .help = "supply pressures [kPa], comma separated (default: fan 3450,5170,6890; pump "
               "1720,3450,5170)"},
      {.name = "--points", .kind = CLI_LONG, .target = &co.points, .arg = "N", .lo = 2,
       .hi = HT_CHAR_MAX_POINTS, .help = "spool positions 0..1 (default: 11)"},
      CLI_SCENARIO_OPTS(&so),
      {.name = "--csv", .kind = CLI_STR, .target = &csv, .arg = "FILE",
       .help = "write x_over_xmax, then rpm_<P>kPa and p_load_<P>kPa_Pa per supply pressure"},
      {.name = "--t-max", .kind = CLI_NUM, .target = &co.t_max_s, .arg = "S", .lo = 3, .hi = INFINITY,
       .help = "longest run per point [s] (default: 300)"},
      {.name = "--jobs", .kind = CLI_INT, .target = &co.jobs, .arg = "N", .lo = 1, .hi = CLI_MAX_JOBS,
       .help = "points: " CLI_JOBS_HELP},
      CLI_CURVES_PLOT_OPT(&plot),
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "characterize",
                          .usage = "hydrotherm characterize --actuator fan|pump [OPTIONS]",
                          .about = k_char_about,
                          .tables = tables,
                          .epilog = k_char_epilog};
  status = cli_opts_parse(&set, argc, argv);
  const char** sets = so.sets.v;
  const int nsets = so.sets.n;
  if (status != CLI_OK) return cli_opts_end(status, &so.sets, NULL);
  char err[1024];
  if (co.pump < 0) {
    cli_error("characterize: --actuator fan|pump is required");
    status = CLI_BADINPUT;
  }
  double P[HT_CHAR_MAX_SUPPLY];
  int np = 0;
  if (status == CLI_OK) {
    np = supply ? ht_char_parse_supplies(supply, P, err, sizeof err) : ht_char_supplies(&co, P); /* Figure 3.5's */
    if (np < 0) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    }
  }
  co.supply_Pa = P;
  co.nsupply = np;
  co.params_path = so.params;
  co.sets = sets;
  co.nsets = nsets;
  co.stop = cli_stop;
  if (status == CLI_OK) {
    const int rc = ht_char_check(&co, err, sizeof err);
    if (rc != HT_OK) {
      cli_error("%s", err);
      status = cli_status_of(rc);
    }
  }
  cli_file cf = {0};
  if (status == CLI_OK && cli_curves_outputs("characterize", csv, plot, &cf)) status = CLI_BADINPUT;
  if (status != CLI_OK) {
    free(sets);
    return status;
  }
  static ht_char_point grid[HT_CHAR_MAX_POINTS * HT_CHAR_MAX_SUPPLY];
  int failed = 0, bad = 0;
  const long done = ht_char_study(&co, stdout, cf.f, cli_study_error, &bad, grid, &failed, err, sizeof err);
  if (done < 0) cli_study_error((int)done, err, &bad);
  if (bad) status = CLI_BADINPUT;
  if (cf.f) {
    if (failed) cli_file_abort(&cf);
    else if (cli_file_commit(&cf)) failed = 1;
    else printf("wrote %s\n", csv);
  }
  if (plot && !failed && cli_plot_curves(csv, plot)) failed = 1;
  free(sets);
  if (status == CLI_BADINPUT) return status;
  if (failed) cli_error("characterize: a point failed or did not settle within --t-max %g s", co.t_max_s);
  return failed ? CLI_FAILED : CLI_OK;
}
