/* cli_characterize.c -- `hydrotherm characterize`: steady-state actuator speed
 * against spool position x/x_max for several supply pressures (Frick 2007,
 * Figure 3.5).  The study is the library's (ht_characterize:
 * plugin/studies/characterize.c); this file parses the options and prints.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define CHAR_MAX_P HT_CHAR_MAX_SUPPLY
#define CHAR_MAX_N HT_CHAR_MAX_POINTS

/* In grid order: the table, row by row; stops after the row of the first
 * point that failed or did not settle. */
typedef struct char_print {
  int np;
  int failed, bad;
} char_print;

static int char_emit(const ht_char_point* p, void* user) {
  char_print* g = user;
  if (p->j == 0) printf("%8.3f", p->x);
  if (p->status != HT_OK) {
    g->failed = 1;
    if (cli_status_of(p->status) == CLI_BADINPUT) g->bad = 1;
    printf("\n");
    fflush(stdout);
    if (p->err && *p->err) cli_error("%s", p->err);
    return 1;
  }
  if (!p->steady) g->failed = 1;
  printf("  %10.1f%s", p->rpm, p->steady ? "" : "?");
  if (p->j + 1 < g->np) return 0;
  printf("\n");
  fflush(stdout);
  return g->failed;
}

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
       .hi = CHAR_MAX_N, .help = "spool positions 0..1 (default: 11)"},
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
  if (status != CLI_OK) {
    free(sets);
    return status == CLI_OPTS_HELP ? CLI_OK : status;
  }
  char err[1024];
  if (status == CLI_OK && co.pump < 0) {
    cli_error("characterize: --actuator fan|pump is required");
    status = CLI_BADINPUT;
  }
  double P[CHAR_MAX_P];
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
  co.progress = char_emit;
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
  static ht_char_point grid[CHAR_MAX_N * CHAR_MAX_P];
  int failed = 0;
  printf("%s steady-state speed [rpm] against spool position (Figure 3.5%s)\n",
         co.pump ? "pump" : "fan", co.pump ? "b" : "a");
  printf("%8s", "x/x_max");
  for (int j = 0; j < np; ++j) printf("  %6.0f kPa", P[j] / 1e3);
  printf("\n");
  char_print g = {.np = np};
  co.user = &g;
  const long done = ht_characterize(&co, grid, err, sizeof err);
  if (done < 0) {
    cli_error("%s", err);
    g.failed = 1;
    if (cli_status_of((int)done) == CLI_BADINPUT) g.bad = 1;
  }
  failed = g.failed;
  if (g.bad) status = CLI_BADINPUT;
  if (cf.f) {
    ht_char_write_csv(cf.f, &co, grid);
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
