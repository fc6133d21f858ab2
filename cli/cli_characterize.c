/* cli_characterize.c -- `hydrotherm characterize`: steady-state actuator speed
 * against spool position x/x_max for several supply pressures (Frick 2007,
 * Figure 3.5: fan at 3450, 5170, 6890 kPa; pump at 1720, 3450, 5170 kPa).
 *
 * Each point is an open-loop run of the thesis bench (control = 1, servo valves
 * unless --set valve=1) with the actuator's command held at 10 V x/x_max and the
 * other actuator's at 0 V, integrated until the speed over the last second
 * changed by less than 1e-4 rpm (at most --t-max).  Only the public API is used.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define CHAR_MAX_P 16
#define CHAR_MAX_N 201

typedef struct char_acc {
  int sig, sig_p;
  double t_check, last, rpm, pL;
  int steady;
} char_acc;

static int char_sample(ht_world* w, void* user) {
  char_acc* a = user;
  if (cli_interrupted()) return 1;
  const double t = ht_world_time(w);
  if (t + 1e-9 < a->t_check) return 0;
  const double y = ht_world_signal(w, a->sig);
  a->t_check = t + 1.0;
  if (t >= 2.0 && fabs(y - a->last) < 1e-4) a->steady = 1;
  a->last = y;
  a->rpm = y;
  a->pL = ht_world_signal(w, a->sig_p);
  return a->steady;
}

/* Steady speed [rpm] and load pressure [Pa] at one point; CLI_* status. */
static int char_point(int pump, double p_supply_Pa, double frac, const char* const* sets,
                      int nsets, double t_max, double* rpm, double* pL, int* steady) {
  char err[512];
  ht_config* c = ht_config_create();
  if (!c) return CLI_FAILED;
  struct {
    const char* k;
    double v;
  } base[] = {{"control", 1.0},
              {"period_s", 0.01},
              {"Q_in_W", 0.0},
              {pump ? "u_pump0_V" : "u_fan0_V", 10.0 * frac},
              {pump ? "u_fan0_V" : "u_pump0_V", 0.0},
              {"duration_s", t_max}};
  int st = CLI_OK;
  for (size_t i = 0; i < sizeof base / sizeof base[0] && st == CLI_OK; ++i)
    if (ht_config_set(c, base[i].k, base[i].v, err, sizeof err) != HT_OK) {
      cli_error("characterize: %s = %g: %s", base[i].k, base[i].v, err);
      st = CLI_BADINPUT;
    }
  for (int i = 0; i < nsets && st == CLI_OK; ++i)
    if (ht_config_set_arg(c, sets[i], err, sizeof err) != HT_OK) {
      cli_error("--set %s: %s", sets[i], err);
      st = CLI_BADINPUT;
    }
  /* the supply pressure is the swept variable: it goes last */
  if (st == CLI_OK &&
      ht_config_set(c, pump ? "p_supply_pump_Pa" : "p_supply_fan_Pa", p_supply_Pa, err,
                    sizeof err) != HT_OK) {
    cli_error("--supply-kPa %g: %s", p_supply_Pa / 1e3, err);
    st = CLI_BADINPUT;
  }
  if (st != CLI_OK) {
    ht_config_free(&c);
    return st;
  }
  ht_world* w = ht_world_create();
  int rc = w ? ht_bench_build(w, c, NULL) : HT_ENOMEM;
  if (rc == HT_OK) rc = ht_world_init(w, NULL);
  char_acc a = {0};
  a.sig = ht_world_signal_index(w, pump ? "pump_rpm" : "fan_rpm");
  a.sig_p = ht_world_signal_index(w, pump ? "p_load_pump_Pa" : "p_load_fan_Pa");
  a.last = -1.0;
  if (rc == HT_OK && (a.sig < 0 || a.sig_p < 0)) rc = HT_ENOTFOUND;
  if (rc == HT_OK) rc = ht_world_run(w, t_max, char_sample, &a);
  if (rc != HT_OK) {
    cli_error("characterize: %s: %s", ht_code_name(rc), w ? ht_world_errmsg(w) : "no memory");
    st = CLI_FAILED;
  }
  *rpm = a.rpm;
  *pL = a.pL;
  *steady = a.steady;
  ht_world_free(&w);
  ht_config_free(&c);
  if (cli_interrupted()) st = CLI_FAILED;
  return st;
}

/* The grid's runs, one pool item per (position i, pressure j): i np + j. */
typedef struct char_grid {
  int pump;
  const double* P;
  int np;
  long points;
  const char* const* sets;
  int nsets;
  double t_max;
  double (*rpm)[CHAR_MAX_P], (*pl)[CHAR_MAX_P];
  int st[CHAR_MAX_N][CHAR_MAX_P], steady[CHAR_MAX_N][CHAR_MAX_P];
  int failed, bad;
} char_grid;

static void char_work(long k, void* ctx) {
  char_grid* g = ctx;
  const long i = k / g->np, j = k % g->np;
  const double frac = (double)i / (double)(g->points - 1);
  g->steady[i][j] = 0;
  g->st[i][j] = char_point(g->pump, g->P[j], frac, g->sets, g->nsets, g->t_max, &g->rpm[i][j],
                           &g->pl[i][j], &g->steady[i][j]);
}

/* In grid order: the table, row by row; stops after the row of the first
 * point that failed or did not settle. */
static int char_emit(long k, void* ctx) {
  char_grid* g = ctx;
  const long i = k / g->np, j = k % g->np;
  if (j == 0) printf("%8.3f", (double)i / (double)(g->points - 1));
  if (g->st[i][j] != CLI_OK) {
    g->failed = 1;
    if (g->st[i][j] == CLI_BADINPUT) g->bad = 1;
    printf("\n");
    fflush(stdout);
    return 1;
  }
  if (!g->steady[i][j]) g->failed = 1;
  printf("  %10.1f%s", g->rpm[i][j], g->steady[i][j] ? "" : "?");
  if (j + 1 < g->np) return 0;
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
  if (status == CLI_OK) {
    const char* p = supply ? supply : pump ? "1720,3450,5170" : "3450,5170,6890";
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
  if (status == CLI_OK && cli_check_sets(sets, nsets) != CLI_OK) status = CLI_BADINPUT;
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
  static double rpm[CHAR_MAX_N][CHAR_MAX_P], pl[CHAR_MAX_N][CHAR_MAX_P];
  int failed = 0;
  printf("%s steady-state speed [rpm] against spool position (Figure 3.5%s)\n",
         pump ? "pump" : "fan", pump ? "b" : "a");
  printf("%8s", "x/x_max");
  for (int j = 0; j < np; ++j) printf("  %6.0f kPa", P[j] / 1e3);
  printf("\n");
  char_grid g = {.pump = pump, .P = P, .np = np, .points = points, .sets = sets,
                 .nsets = nsets, .t_max = t_max, .rpm = rpm, .pl = pl};
  cli_pool_ops ops = {.work = char_work, .emit = char_emit};
  cli_pool_run(points * np, jobs, &ops, &g);
  failed = g.failed;
  if (g.bad) status = CLI_BADINPUT;
  if (cf.f) {
    fprintf(cf.f, "x_over_xmax");
    for (int j = 0; j < np; ++j) fprintf(cf.f, ",rpm_%.0fkPa", P[j] / 1e3);
    for (int j = 0; j < np; ++j) fprintf(cf.f, ",p_load_%.0fkPa_Pa", P[j] / 1e3);
    fputc('\n', cf.f);
    for (long i = 0; i < points; ++i) {
      fprintf(cf.f, "%.6g", (double)i / (double)(points - 1));
      for (int j = 0; j < np; ++j) fprintf(cf.f, ",%.9g", rpm[i][j]);
      for (int j = 0; j < np; ++j) fprintf(cf.f, ",%.9g", pl[i][j]);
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
