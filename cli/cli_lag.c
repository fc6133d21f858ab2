/* cli_lag.c -- `hydrotherm lag`: the time lag of a rotor's speed behind a
 * sinusoidal valve command (Frick 2007, Figure 3.6: 3 sin(2 pi t) + 5 V, fan at
 * 6890 kPa, pump at 3450 kPa; measured lags 0.23 s fan, 0.08 s pump).
 *
 * Method.  The thesis bench (servo valves unless --set valve=1) runs open loop
 * (control = 1): the chosen actuator's command is offset + amplitude sin(2 pi f t),
 * the other actuator's command is 0.  The controller period is h = 1/(n f) with
 * n = 1000 samples per period of the sine, so every period holds an integer
 * number of samples.  After each complete period the Fourier coefficient of the
 * rotor speed at f,
 *     c = (2/n) sum_k rpm(t_k) exp(-i 2 pi f t_k),
 * is taken over that period (exact for the fundamental of a periodic signal
 * sampled n times per period).  The run is at periodic steady state when c
 * and the mean speed of two consecutive periods agree to 1e-5 of |c| + mean
 * (the integrator's own error is about 1e-6 of the speed); it is abandoned at
 * --t-max.  The input's fundamental is -i A, so
 * the phase lag is phi = -pi/2 - arg(c), wrapped into (-90, 270] degrees; the
 * command is held over each sample (zero-order hold), whose fundamental lags
 * the continuous sine by exactly pi f h, and that half sample is removed, so
 * the lag is the plant's lag behind the continuous sine: lag_s = phi/(2 pi f).
 * The speed amplitude is |c|.
 *
 * Only the public C API is used.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"

#define LAG_SAMPLES_PER_PERIOD 1000
#define LAG_MAX_SWEEP 64
#define LAG_PI 3.14159265358979323846

/* lag_spec, lag_result: cli.h (bode --check calls lag_run) */

/* Accumulates one period of samples and tests convergence. */
typedef struct lag_acc {
  int sig;              /* signal index of the rotor speed        */
  int n;                /* samples per period                     */
  double w;             /* 2 pi f                                 */
  long k;               /* samples seen in the current period     */
  double re, im, sum;   /* running sums of the current period     */
  double c_re, c_im, mean; /* last complete period                */
  int have;             /* periods completed                      */
  int converged;
  int interrupted;
} lag_acc;

static int lag_sample(ht_world* w, void* user) {
  lag_acc* a = user;
  if (cli_interrupted()) {
    a->interrupted = 1;
    return 1;
  }
  const double t = ht_world_time(w);
  const double y = ht_world_signal(w, a->sig);
  /* sample k of a period is at t = (m n + k) h: the last sample of a period is
   * the first of the next, so a period holds samples 0..n-1 */
  if (a->k == a->n) {
    const double re = 2.0 * a->re / a->n, im = 2.0 * a->im / a->n, mean = a->sum / a->n;
    if (a->have > 0) {
      const double dc = hypot(re - a->c_re, im - a->c_im), c = hypot(re, im);
      /* CVODE's error (rtol 1e-6 of the speed) bounds what can be asked for */
      const double tol = 1e-5 * (c + fabs(mean)) + 1e-9;
      if (a->have >= 3 && dc <= tol && fabs(mean - a->mean) <= tol) a->converged = 1;
    }
    a->c_re = re;
    a->c_im = im;
    a->mean = mean;
    a->have++;
    a->k = 0;
    a->re = a->im = a->sum = 0.0;
    if (a->converged) return 1;
  }
  a->re += y * cos(a->w * t);
  a->im -= y * sin(a->w * t);
  a->sum += y;
  a->k++;
  return 0;
}

/* Builds the configuration of a lag run; CLI_BADINPUT with a message. */
static int lag_config(const lag_spec* s, ht_config** out, double* period_s) {
  char err[512];
  ht_config* c = ht_config_create();
  if (!c) {
    cli_error("out of memory");
    return CLI_FAILED;
  }
  const double h = 1.0 / (s->freq_Hz * LAG_SAMPLES_PER_PERIOD);
  struct {
    const char* k;
    double v;
  } base[] = {
      {"control", 1.0},
      {"period_s", h},
      {"u_sine_freq_Hz", s->freq_Hz},
      {"p_supply_fan_Pa", 6890e3},  /* Figure 3.6a */
      {"p_supply_pump_Pa", 3450e3}, /* Figure 3.6b */
      {"Q_in_W", 0.0},              /* no heat: the thermal side plays no part */
      {s->pump ? "u_pump0_V" : "u_fan0_V", s->offset_V},
      {s->pump ? "u_pump_amp_V" : "u_fan_amp_V", s->amp_V},
      {s->pump ? "u_fan0_V" : "u_pump0_V", 0.0},
      {"duration_s", s->t_max_s},
  };
  for (size_t i = 0; i < sizeof base / sizeof base[0]; ++i)
    if (ht_config_set(c, base[i].k, base[i].v, err, sizeof err) != HT_OK) {
      cli_error("lag: %s = %g: %s", base[i].k, base[i].v, err);
      ht_config_free(&c);
      return CLI_BADINPUT;
    }
  for (int i = 0; i < s->nsets; ++i)
    if (ht_config_set_arg(c, s->sets[i], err, sizeof err) != HT_OK) {
      cli_error("--set %s: %s", s->sets[i], err);
      ht_config_free(&c);
      return CLI_BADINPUT;
    }
  *out = c;
  *period_s = h;
  return CLI_OK;
}

/* One lag measurement; extra = a further key=value (sweeps) or NULL. */
int lag_run(const lag_spec* s, const char* extra_key, double extra, lag_result* r) {
  ht_config* c = NULL;
  double h;
  int st = lag_config(s, &c, &h);
  if (st != CLI_OK) return st;
  char err[512];
  if (extra_key && ht_config_set(c, extra_key, extra, err, sizeof err) != HT_OK) {
    cli_error("lag: %s = %g: %s", extra_key, extra, err);
    ht_config_free(&c);
    return CLI_BADINPUT;
  }
  ht_world* w = ht_world_create();
  if (!w) {
    ht_config_free(&c);
    cli_error("out of memory");
    return CLI_FAILED;
  }
  int rc = ht_bench_build(w, c, NULL);
  ht_run_options o;
  ht_run_options_default(&o);
  double v;
  if (ht_config_get(c, "rtol", &v) == HT_OK) o.rtol = v;
  if (ht_config_get(c, "atol_scale", &v) == HT_OK) o.atol_scale = v;
  /* restart CVODE at every sample: carried across the small command steps of
   * the sine without a restart, BDF's history delays their effect by about
   * half a sample (measured: the lag came out h/2 = 0.5 ms long) */
  o.reinit_du_V = 0.0;
  if (rc == HT_OK) rc = ht_world_init(w, &o);
  lag_acc a = {0};
  a.sig = ht_world_signal_index(w, s->pump ? "pump_rpm" : "fan_rpm");
  a.n = LAG_SAMPLES_PER_PERIOD;
  a.w = 2.0 * LAG_PI * s->freq_Hz;
  if (rc == HT_OK && a.sig < 0) rc = HT_ENOTFOUND;
  if (rc == HT_OK) rc = ht_world_run(w, s->t_max_s, lag_sample, &a);
  if (rc != HT_OK) {
    cli_error("lag: %s: %s", ht_code_name(rc), ht_world_errmsg(w));
    ht_world_free(&w);
    ht_config_free(&c);
    return rc == HT_EINVAL ? CLI_BADINPUT : CLI_FAILED;
  }
  double phi = -0.5 * LAG_PI - atan2(a.c_im, a.c_re) - LAG_PI * s->freq_Hz * h;
  while (phi <= -0.5 * LAG_PI) phi += 2.0 * LAG_PI;
  while (phi > 1.5 * LAG_PI) phi -= 2.0 * LAG_PI;
  r->phase_deg = phi * 180.0 / LAG_PI;
  r->lag_s = phi / a.w;
  r->amplitude_rpm = hypot(a.c_re, a.c_im);
  r->mean_rpm = a.mean;
  r->t_end_s = ht_world_time(w);
  r->periods = a.have;
  r->converged = a.converged;
  ht_world_free(&w);
  ht_config_free(&c);
  if (a.interrupted) {
    cli_error("lag: interrupted");
    return CLI_FAILED;
  }
  if (a.have < 1) {
    cli_error("lag: --t-max %g s holds no complete period of the sine", s->t_max_s);
    return CLI_BADINPUT;
  }
  return CLI_OK;
}

/* A sweep's runs, one pool item per value (--jobs). */
typedef struct lag_sweep {
  const lag_spec* s;
  const char* key;
  const double* list;
  int sweep_f;
  FILE* csv;
  lag_result r[LAG_MAX_SWEEP];
  int st[LAG_MAX_SWEEP];
  int failed, bad;
} lag_sweep;

static void lag_sweep_work(long i, void* ctx) {
  lag_sweep* w = ctx;
  lag_spec si = *w->s;
  if (w->sweep_f) si.freq_Hz = w->list[i];
  memset(&w->r[i], 0, sizeof w->r[i]);
  w->st[i] = lag_run(&si, w->key, w->list[i], &w->r[i]);
}

/* In value order: the table row and the CSV line. */
static int lag_sweep_emit(long i, void* ctx) {
  lag_sweep* w = ctx;
  const lag_result* r = &w->r[i];
  if (w->st[i] != CLI_OK) {
    w->failed = 1;
    if (w->st[i] == CLI_BADINPUT) w->bad = 1;
    printf("%12.6g %10s %10s %14s %10s\n", w->list[i], "-", "-", "-", "-");
    return cli_interrupted();
  }
  printf("%12.6g %10.4f %10.2f %14.2f %10.2f%s\n", w->list[i], r->lag_s, r->phase_deg,
         r->amplitude_rpm, r->mean_rpm, r->converged ? "" : "  (not periodic yet)");
  fflush(stdout);
  if (!r->converged) w->failed = 1;
  if (w->csv)
    fprintf(w->csv, "%.9g,%.9g,%.9g,%.9g,%.9g\n", w->list[i], r->lag_s, r->phase_deg,
            r->amplitude_rpm, r->mean_rpm);
  return 0;
}

static void lag_usage(FILE* f) {
  fputs(
      "usage: hydrotherm lag --actuator fan|pump [OPTIONS]\n"
      "\n"
      "Drives the actuator's valve with OFFSET + AMPLITUDE sin(2 pi F t) (Figure 3.6:\n"
      "5 + 3 sin(2 pi t) V, fan supply 6890 kPa, pump supply 3450 kPa), runs the\n"
      "thesis bench open loop to periodic steady state, and reports the lag of the\n"
      "rotor speed's fundamental behind the command (thesis: fan 0.23 s, pump 0.08 s).\n"
      "\n"
      "options:\n"
      "  --actuator fan|pump  which rotor (required)\n"
      "  --offset-V V         command offset [V] (default 5)\n"
      "  --amplitude-V V      command amplitude [V] (default 3)\n"
      "  --freq-Hz F          command frequency [Hz] (default 1)\n"
      "  --set KEY=VALUE      override a key (repeatable, SI units; applied after the\n"
      "                       Figure 3.6 settings), e.g. --set fan_assembly_inertia=1\n"
      "  --sweep-J            table of lag against the rotor inertia [kg.m^2]\n"
      "  --sweep-freq         table of lag against the command frequency [Hz]\n"
      "  --values LIST        the sweep's values, comma separated (default J: model\n"
      "                       inertia, 1e-3, 1e-2, 0.05, the fan assembly 1/2 M R^2,\n"
      "                       0.3; default f: 0.1,0.2,0.5,1,2,5)\n"
      "  --csv FILE           write the sweep as CSV: J_kgm2 or freq_Hz, lag_s,\n"
      "                       phase_deg, amplitude_rpm (and mean_rpm)\n"
      "  --t-max S            give up on periodic steady state after S s (default 600)\n"
      "  --jobs N             sweeps: run N values at a time, one world per thread;\n"
      "                       the table and CSV are the same for every N, bit for bit\n"
      "                       (default: the machine's cores)\n"
      "  --json               print {\"lag_s\": ..., \"phase_deg\": ..., \"amplitude_rpm\": ...}\n"
      "  --plot FIG           with --csv: draw its curves to FIG.png|svg|pdf (gnuplot;\n"
      "                       the script is kept as FIG.gp) (default: no figure)\n"
      "  -h, --help           this help\n"
      "\n"
      "exit status: 0 ok; 1 a run failed or did not reach periodic steady state;\n"
      "2 bad input.\n",
      f);
}

static int parse_double(const char* opt, const char* text, double lo, double hi, double* out) {
  char* end = NULL;
  const double v = strtod(text, &end);
  if (end == text || *end != '\0' || !(v >= lo && v <= hi)) {
    cli_error("%s '%s': expected a number in [%g, %g]", opt, text, lo, hi);
    return -1;
  }
  *out = v;
  return 0;
}

static int parse_list(const char* opt, const char* text, double* v, int max) {
  int n = 0;
  const char* p = text;
  while (*p) {
    char* end = NULL;
    const double x = strtod(p, &end);
    if (end == p || !(x > 0) || !isfinite(x) || n >= max) {
      cli_error("%s '%s': expected up to %d positive numbers separated by commas", opt, text, max);
      return -1;
    }
    v[n++] = x;
    p = end;
    if (*p == ',') ++p;
    else if (*p) {
      cli_error("%s '%s': expected numbers separated by commas", opt, text);
      return -1;
    }
  }
  if (n == 0) cli_error("%s: no values", opt);
  return n > 0 ? n : -1;
}

int cmd_lag(int argc, char** argv) {
  lag_spec s = {.pump = -1, .offset_V = 5.0, .amp_V = 3.0, .freq_Hz = 1.0, .t_max_s = 600.0};
  int json = 0, sweep_J = 0, sweep_f = 0, status = CLI_OK, jobs = cli_default_jobs();
  const char* csv = NULL;
  const char* plot = NULL;
  const char* values = NULL;
  const char** sets = malloc(sizeof(char*) * (size_t)(argc > 0 ? argc : 1));
  if (!sets) {
    cli_error("out of memory");
    return CLI_FAILED;
  }
  for (int i = 1; i < argc && status == CLI_OK; ++i) {
    const char* a = argv[i];
    const char* v = NULL;
    int m;
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      lag_usage(stdout);
      free(sets);
      return CLI_OK;
    } else if (!strcmp(a, "--json")) {
      json = 1;
    } else if (!strcmp(a, "--sweep-J")) {
      sweep_J = 1;
    } else if (!strcmp(a, "--sweep-freq")) {
      sweep_f = 1;
    } else if ((m = cli_opt_value(argc, argv, &i, "--actuator", &v)) != 0) {
      if (m < 0) status = CLI_BADINPUT;
      else if (!strcmp(v, "fan")) s.pump = 0;
      else if (!strcmp(v, "pump")) s.pump = 1;
      else {
        cli_error("--actuator '%s': expected fan or pump", v);
        status = CLI_BADINPUT;
      }
    } else if ((m = cli_opt_value(argc, argv, &i, "--set", &v)) != 0) {
      if (m < 0) status = CLI_BADINPUT;
      else sets[s.nsets++] = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--offset-V", &v)) != 0) {
      if (m < 0 || parse_double("--offset-V", v, 0.0, 10.0, &s.offset_V)) status = CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--amplitude-V", &v)) != 0) {
      if (m < 0 || parse_double("--amplitude-V", v, 0.0, 10.0, &s.amp_V)) status = CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--freq-Hz", &v)) != 0) {
      if (m < 0 || parse_double("--freq-Hz", v, 1e-3, 100.0, &s.freq_Hz)) status = CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--t-max", &v)) != 0) {
      if (m < 0 || parse_double("--t-max", v, 1e-3, 1e6, &s.t_max_s)) status = CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--plot", &v)) != 0) {
      if (m < 0) status = CLI_BADINPUT;
      else plot = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--csv", &v)) != 0) {
      if (m < 0) status = CLI_BADINPUT;
      else csv = v;
    } else if ((m = cli_opt_value(argc, argv, &i, "--jobs", &v)) != 0) {
      if (m < 0 || cli_parse_jobs(v, &jobs)) status = CLI_BADINPUT;
    } else if ((m = cli_opt_value(argc, argv, &i, "--values", &v)) != 0) {
      if (m < 0) status = CLI_BADINPUT;
      else values = v;
    } else {
      cli_error("lag: unknown option '%s' (see 'hydrotherm lag --help')", a);
      status = CLI_BADINPUT;
    }
  }
  s.sets = sets;
  if (status == CLI_OK && s.pump < 0) {
    cli_error("lag: --actuator fan|pump is required");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && sweep_J && sweep_f) {
    cli_error("lag: give --sweep-J or --sweep-freq, not both");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && plot && !csv) {
    cli_error("lag: --plot draws the sweep's CSV: give --csv FILE too");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && (csv || values) && !sweep_J && !sweep_f) {
    cli_error("lag: --csv and --values go with --sweep-J or --sweep-freq");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && s.offset_V - s.amp_V < 0.0) {
    cli_error("lag: offset %g V - amplitude %g V is below 0 V: the valve would clip the sine",
              s.offset_V, s.amp_V);
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && s.offset_V + s.amp_V > 10.0) {
    cli_error("lag: offset %g V + amplitude %g V is above 10 V: the valve would clip the sine",
              s.offset_V, s.amp_V);
    status = CLI_BADINPUT;
  }
  double list[LAG_MAX_SWEEP];
  int nlist = 0;
  if (status == CLI_OK && values) {
    nlist = parse_list("--values", values, list, LAG_MAX_SWEEP);
    if (nlist < 0) status = CLI_BADINPUT;
  }
  /* check the overrides once, before any run */
  if (status == CLI_OK) {
    ht_config* c = NULL;
    double h;
    status = lag_config(&s, &c, &h);
    if (status == CLI_OK && sweep_J && !values) {
      double J0 = 0, M = 0, R = 0;
      ht_config_get(c, s.pump ? "J_pump_kgm2" : "J_fan_kgm2", &J0);
      ht_config_get(c, "M_fan_kg", &M);
      ht_config_get(c, "R_fan_m", &R);
      const double d[] = {J0, 1e-3, 1e-2, 0.05, 0.5 * M * R * R, 0.3};
      for (size_t i = 0; i < sizeof d / sizeof d[0]; ++i) list[nlist++] = d[i];
    }
    if (status == CLI_OK && sweep_f && !values) {
      const double d[] = {0.1, 0.2, 0.5, 1.0, 2.0, 5.0};
      for (size_t i = 0; i < sizeof d / sizeof d[0]; ++i) list[nlist++] = d[i];
    }
    ht_config_free(&c);
  }
  cli_file cf = {0};
  if (status == CLI_OK && csv && cli_file_open(&cf, csv)) status = CLI_BADINPUT;
  if (status != CLI_OK) {
    free(sets);
    return status;
  }

  const char* name = s.pump ? "pump" : "fan";
  if (!sweep_J && !sweep_f) {
    lag_result r = {0};
    status = lag_run(&s, NULL, 0.0, &r);
    if (status == CLI_OK) {
      if (json) {
        fputs("{\"lag_s\": ", stdout);
        cli_json_number(stdout, r.lag_s);
        fputs(", \"phase_deg\": ", stdout);
        cli_json_number(stdout, r.phase_deg);
        fputs(", \"amplitude_rpm\": ", stdout);
        cli_json_number(stdout, r.amplitude_rpm);
        fputs(", \"mean_rpm\": ", stdout);
        cli_json_number(stdout, r.mean_rpm);
        printf(", \"periods\": %d, \"converged\": %s}\n", r.periods, r.converged ? "true" : "false");
      } else {
        printf("%s: command %g + %g sin(2 pi %g t) V\n", name, s.offset_V, s.amp_V, s.freq_Hz);
        printf("  lag        %.4f s  (%.2f deg)\n", r.lag_s, r.phase_deg);
        printf("  amplitude  %.2f rpm about a mean of %.2f rpm\n", r.amplitude_rpm, r.mean_rpm);
        printf("  periodic steady state %s after %d periods (%.1f s)\n",
               r.converged ? "reached" : "NOT reached", r.periods, r.t_end_s);
        printf("  thesis (Figure 3.6): %s lag %.2f s\n", name, s.pump ? 0.08 : 0.23);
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
  const char* key = sweep_J ? (s.pump ? "J_pump_kgm2" : "J_fan_kgm2") : NULL;
  if (sweep_J && !s.pump) {
    /* the sweep sets the fan's J: the assembly switch would override it */
    const char* nosw = "fan_assembly_inertia=0";
    sets[s.nsets] = nosw;
    for (int i = s.nsets; i > 0; --i) sets[i] = sets[i - 1];
    sets[0] = nosw;
    s.nsets++;
  }
  printf("%s: command %g + %g sin(2 pi f t) V%s\n", name, s.offset_V, s.amp_V,
         sweep_J ? "" : ", f swept");
  printf("%12s %10s %10s %14s %10s\n", col, "lag_s", "phase_deg", "amplitude_rpm", "mean_rpm");
  if (cf.f) fprintf(cf.f, "%s,lag_s,phase_deg,amplitude_rpm,mean_rpm\n", col);
  lag_sweep sw = {.s = &s, .key = key, .list = list, .sweep_f = sweep_f, .csv = cf.f};
  cli_pool_ops ops = {.work = lag_sweep_work, .emit = lag_sweep_emit};
  cli_pool_run(nlist, jobs, &ops, &sw);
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
