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

static void char_usage(FILE* f) {
  fputs(
      "usage: hydrotherm characterize --actuator fan|pump [OPTIONS]\n"
      "\n"
      "Steady-state speed of the actuator against spool position x/x_max for each\n"
      "supply pressure (Figure 3.5), from open-loop runs of the thesis bench.\n"
      "\n"
      "options:\n"
      "  --actuator fan|pump  which rotor (required)\n"
      "  --supply-kPa LIST    supply pressures [kPa], comma separated (default fan\n"
      "                       3450,5170,6890; pump 1720,3450,5170)\n"
      "  --points N           spool positions 0..1 (default 11)\n"
      "  --set KEY=VALUE      override a key (repeatable, SI units)\n"
      "  --csv FILE           write x_over_xmax, then rpm_<P>kPa and p_load_<P>kPa_Pa\n"
      "                       per supply pressure\n"
      "  --t-max S            longest run per point (default 300 s)\n"
      "  --jobs N             run N points at a time, one world per thread; the table\n"
      "                       and CSV are the same for every N, bit for bit (default:\n"
      "                       the machine's cores)\n"
      "  --plot FIG           with --csv: draw its curves to FIG.png|svg|pdf (gnuplot;\n"
      "                       the script is kept as FIG.gp) (default: no figure)\n"
      "  -h, --help           this help\n"
      "\n"
      "exit status: 0 ok; 1 a run failed or did not settle; 2 bad input.\n",
      f);
}

int cmd_characterize(int argc, char** argv) {
  int pump = -1, status = CLI_OK, jobs = cli_default_jobs();
  long points = 11;
  double t_max = 300.0;
  const char* supply = NULL;
  const char* csv = NULL;
  const char* plot = NULL;
  const char** sets = malloc(sizeof(char*) * (size_t)(argc > 0 ? argc : 1));
  int nsets = 0;
  if (!sets) return CLI_FAILED;
  for (int i = 1; i < argc && status == CLI_OK; ++i) {
    const char* a = argv[i];
    const char* v = NULL;
    int m;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      char_usage(stdout);
      free(sets);
      return CLI_OK;
    } else if ((m = cli_opt_value(argc, argv, &i, "--actuator", &v)) != 0) {
      if (m < 0) status = CLI_BADINPUT;
      else if (!strcmp(v, "fan")) pump = 0;
      else if (!strcmp(v, "pump")) pump = 1;
      else {
        cli_error("--actuator '%s': expected fan or pump", v);
        status = CLI_BADINPUT;
      }
    } else if ((m = cli_opt_value(argc, argv, &i, "--supply-kPa", &v)) != 0) {
      if (m < 0) status = CLI_BADINPUT;
      else supply = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--points", &v)) != 0) {
      if (m < 0 || cli_parse_count("--points", v, 2, CHAR_MAX_N, &points)) status = CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--set", &v)) != 0) {
      if (m < 0) status = CLI_BADINPUT;
      else sets[nsets++] = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--plot", &v)) != 0) {
      if (m < 0) status = CLI_BADINPUT;
      else plot = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--jobs", &v)) != 0) {
      if (m < 0 || cli_parse_jobs(v, &jobs)) status = CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--csv", &v)) != 0) {
      if (m < 0) status = CLI_BADINPUT;
      else csv = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--t-max", &v)) != 0) {
      char* end = NULL;
      if (m < 0 || !((t_max = strtod(v, &end)) >= 3.0) || *end) {
        cli_error("--t-max '%s': expected a time of at least 3 s", v ? v : "");
        status = CLI_BADINPUT;
      }
    } else {
      cli_error("characterize: unknown option '%s' (see 'hydrotherm characterize --help')", a);
      status = CLI_BADINPUT;
    }
  }
  if (status == CLI_OK && pump < 0) {
    cli_error("characterize: --actuator fan|pump is required");
    status = CLI_BADINPUT;
  }
  double P[CHAR_MAX_P];
  int np = 0;
  if (status == CLI_OK && !supply) {
    const ht_char_options d = {.pump = pump}; /* Figure 3.5's pressures */
    np = ht_char_supplies(&d, P);
  } else if (status == CLI_OK) {
    const char* p = supply;
    while (*p && status == CLI_OK) {
      char* end = NULL;
      const double x = strtod(p, &end);
      if (end == p || !(x >= 0 && x <= 1e5) || np >= CHAR_MAX_P || (*end && *end != ',')) {
        cli_error("--supply-kPa '%s': expected up to %d pressures in kPa (0-100000), comma "
                  "separated",
                  supply, CHAR_MAX_P);
        status = CLI_BADINPUT;
        break;
      }
      P[np++] = x * 1e3;
      p = *end ? end + 1 : end;
    }
    if (status == CLI_OK && np == 0) {
      cli_error("--supply-kPa: no pressures");
      status = CLI_BADINPUT;
    }
  }
  ht_char_options co = HT_CHAR_OPTIONS_INIT;
  co.pump = pump;
  co.supply_Pa = P;
  co.nsupply = np;
  co.points = points;
  co.t_max_s = t_max;
  co.sets = sets;
  co.nsets = nsets;
  co.jobs = jobs;
  co.progress = char_emit;
  co.stop = cli_stop;
  char err[1024];
  if (status == CLI_OK) {
    const int rc = ht_char_check(&co, err, sizeof err);
    if (rc != HT_OK) {
      cli_error("%s", err);
      status = cli_status_of(rc);
    }
  }
  if (status == CLI_OK && plot && !csv) {
    cli_error("characterize: --plot draws the CSV: give --csv FILE too");
    status = CLI_BADINPUT;
  }
  cli_file cf = {0};
  if (status == CLI_OK && csv && cli_file_open(&cf, csv)) status = CLI_BADINPUT;
  if (status != CLI_OK) {
    free(sets);
    return status;
  }
  static ht_char_point grid[CHAR_MAX_N * CHAR_MAX_P];
  int failed = 0;
  printf("%s steady-state speed [rpm] against spool position (Figure 3.5%s)\n",
         pump ? "pump" : "fan", pump ? "b" : "a");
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
    fprintf(cf.f, "x_over_xmax");
    for (int j = 0; j < np; ++j) fprintf(cf.f, ",rpm_%.0fkPa", P[j] / 1e3);
    for (int j = 0; j < np; ++j) fprintf(cf.f, ",p_load_%.0fkPa_Pa", P[j] / 1e3);
    fputc('\n', cf.f);
    for (long i = 0; i < points; ++i) {
      fprintf(cf.f, "%.6g", (double)i / (double)(points - 1));
      for (int j = 0; j < np; ++j) fprintf(cf.f, ",%.9g", grid[i * np + j].rpm);
      for (int j = 0; j < np; ++j) fprintf(cf.f, ",%.9g", grid[i * np + j].p_load_Pa);
      fputc('\n', cf.f);
    }
    if (failed) cli_file_abort(&cf);
    else if (cli_file_commit(&cf)) failed = 1;
    else printf("wrote %s\n", csv);
  }
  if (plot && !failed && cli_plot_curves(csv, plot)) failed = 1;
  free(sets);
  if (status == CLI_BADINPUT) return status;
  if (failed) cli_error("characterize: a point failed or did not settle within --t-max %g s", t_max);
  return failed ? CLI_FAILED : CLI_OK;
}
