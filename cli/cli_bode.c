/* cli_bode.c -- `hydrotherm bode`: the frequency response of one input on one
 * output from the linear model of the plant (hydrotherm_linear.h):
 *   G(j w) = C (j w I - A)^-1 B + D    (LAPACK zgesv per frequency),
 * magnitude |G|, phase arg G (unwrapped from the lowest frequency up) and the
 * time lag -phase/w (ht_bode_response, plugin/studies/bode.c).  --check also drives the nonlinear plant with sines at a
 * few of the frequencies, measured by `hydrotherm lag`'s own function
 * (ht_lag_run, plugin/studies/lag.c), and prints both.
 *
 * Operating point: without FILE, the library's Figure 3.6 set-up of `hydrotherm
 * lag` held at --offset-V (ht_lag_rest_config: open loop, no heat, no heat
 * loss; --params and --set after it) at rest; with FILE, the scenario at
 * --steady (default) or --at-time S, as `linearize`.
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_lin.h"
#include "hydrotherm/hydrotherm_linear.h"

#define BODE_MAX_FREQ 2000
#define BODE_MAX_CHECK 5

static const char k_bode_about[] =
    "Frequency response of the linear model of the plant (see 'hydrotherm linearize'):\n"
    "magnitude, phase and time lag (-phase/omega) of OUTPUT per unit of INPUT.\n"
    "Without FILE: the Figure 3.6 set-up of 'hydrotherm lag' (open loop, fan supply\n"
    "6890 kPa, pump 3450 kPa, no heat, the input's valve at --offset-V, the other\n"
    "at 0 V) at rest.  With FILE: the scenario at rest (--steady, the default) or at\n"
    "--at-time S.\n";
static const char k_bode_epilog[] =
    "examples:\n"
    "  hydrotherm bode --input u_fan_V --output fan_rpm --check\n"
    "\n"
    "exit status: 0 ok; 1 a run failed; 2 bad input.\n";

static double* g_bode_freq; /* --freq-Hz's values (parsing is single-threaded) */

/* The documented range of --freq-Hz: the plant's time constants run from
 * milliseconds (pressures) to hours (the engine), so 1 uHz .. 1 kHz covers
 * them; beyond it the response is numerically 0 or its DC value. */
#define BODE_F_MIN 1e-6
#define BODE_F_MAX 1e3

static int parse_freqs(const char* text, double* f, int* n) {
  double a, b;
  long k;
  char tail;
  if (sscanf(text, "%lf:%lf:%ld%c", &a, &b, &k, &tail) != 3 || !isfinite(a) || !isfinite(b) ||
      !(a >= BODE_F_MIN) || !(b <= BODE_F_MAX) || k < 1 || k > BODE_MAX_FREQ ||
      (k == 1 ? b != a : !(a < b))) {
    cli_error("--freq-Hz '%s': expected A:B:N with %g <= A < B <= %g Hz and 2 <= N <= %d (or "
              "A:A:1)",
              text, BODE_F_MIN, BODE_F_MAX, BODE_MAX_FREQ);
    return -1;
  }
  ht_bode_freqs(a, b, (int)k, f);
  *n = (int)k;
  return 0;
}

static int bode_freqs(const cli_opt* o, const char* v, void* target) {
  (void)o;
  return parse_freqs(v, g_bode_freq, target);
}

int cmd_bode(int argc, char** argv) {
  cli_lin_spec s = {.t_max_s = 20000.0, .at_time_s = NAN};
  static double freq[BODE_MAX_FREQ];
  const char* input = NULL;
  const char* output = NULL;
  const char* csv = NULL;
  const char* plot = NULL;
  double offset = 5.0, amp = 3.0;
  int check = 0, nf = 0, status = CLI_OK, npos = 0;
  char num[64];
  cli_scenario_opts so = {0};
  const cli_opt opts[] = {
      {.name = "--input", .kind = CLI_STR, .target = &input, .arg = "NAME",
       .help = "u_fan_V | u_pump_V | Q_in_W | v_ram_ms | T_amb_K (required)"},
      {.name = "--output", .kind = CLI_STR, .target = &output, .arg = "NAME",
       .help = "any signal, e.g. fan_rpm, T_engine_K (required)"},
      {.name = "--freq-Hz", .kind = CLI_CALL, .target = &nf, .arg = "A:B:N", .call = bode_freqs,
       .help = "N frequencies log-spaced from A to B Hz, 1e-6 <= A < B <= 1000 (default: 0.01:10:31)"},
      {.name = "--offset-V", .kind = CLI_NUM, .target = &offset, .arg = "V", .lo = 0, .hi = 10,
       .help = "without FILE: the input valve's command (default: 5)"},
      CLI_SCENARIO_OPTS(&so),
      CLI_DESIGN_OPTS(&s.design),
      CLI_LIN_POINT_OPTS(&s),
      {.name = "--check", .kind = CLI_FLAG, .target = &check,
       .help = "also run sines through the nonlinear plant at up to 5 of the frequencies (as "
               "'hydrotherm lag'; Figure 3.6 set-up only, input u_fan_V/u_pump_V, output "
               "fan_rpm/pump_rpm)"},
      {.name = "--amplitude-V", .kind = CLI_NUM, .target = &amp, .arg = "V", .lo = 1e-9, .hi = 10,
       .help = "--check: the sine's amplitude (default: 3, as 'lag')"},
      {.name = "--csv", .kind = CLI_STR, .target = &csv, .arg = "FILE",
       .help = "write freq_Hz, magnitude, magnitude_dB, phase_deg, lag_s"},
      CLI_CURVES_PLOT_OPT(&plot),
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "bode",
                          .usage = "hydrotherm bode [FILE.yaml] --input NAME --output NAME [OPTIONS]",
                          .about = k_bode_about,
                          .tables = tables,
                          CLI_SCENARIO_POS(&s.yaml_path, &npos),
                          .epilog = k_bode_epilog};
  g_bode_freq = freq;
  status = cli_opts_parse(&set, argc, argv);
  if (status != CLI_OK) return cli_opts_end(status, &so.sets, &s.design.sets);
  cli_lin_finish(&s);
  s.params_path = so.params;
  s.sets = (const char**)so.sets.v;
  s.nsets = so.sets.n;
  if (status == CLI_OK && (!input || !output)) {
    cli_error("bode: --input NAME and --output NAME are required");
    status = CLI_BADINPUT;
  }
  if (status == CLI_OK && nf == 0) parse_freqs("0.01:10:31", freq, &nf);
  if (status == CLI_OK && s.steady && s.have_at_time) {
    cli_error("bode: give --at-time or --steady, not both");
    status = CLI_BADINPUT;
  }
  int pump = -1;
  if (status == CLI_OK && input) pump = !strcmp(input, "u_pump_V") ? 1 : !strcmp(input, "u_fan_V") ? 0 : -1;
  if (status == CLI_OK && !s.yaml_path) {
    if (pump < 0) {
      cli_error("bode: without FILE (the Figure 3.6 set-up) --input is u_fan_V or u_pump_V, not '%s'", input);
      status = CLI_BADINPUT;
    } else if (s.have_at_time) {
      cli_error("bode: --at-time goes with FILE (the Figure 3.6 set-up is taken at rest)");
      status = CLI_BADINPUT;
    }
  }
  if (status == CLI_OK && check) {
    const char* want = pump == 1 ? "pump_rpm" : "fan_rpm";
    if (s.yaml_path) {
      cli_error("bode: --check drives the Figure 3.6 set-up of 'hydrotherm lag': give no FILE (use --set)");
      status = CLI_BADINPUT;
    } else if (strcmp(output, want) != 0) {
      cli_error("bode: --check measures the rotor speed: --output %s for --input %s", want, input);
      status = CLI_BADINPUT;
    } else if (offset - amp < 0 || offset + amp > 10) {
      cli_error("bode: --offset-V %g +- --amplitude-V %g leaves 0..10 V: the valve would clip the sine",
                offset, amp);
      status = CLI_BADINPUT;
    }
  }
  if (status != CLI_OK) {
    cli_list_free(&so.sets), cli_list_free(&s.design.sets);
    return status;
  }
  /* without FILE, the library's Figure 3.6 set-up held at --offset-V
   * (ht_lag_rest_config), the same that --check's runs take */
  ht_lag_options lo;
  ht_lag_options_default(&lo);
  lo.pump = pump;
  lo.offset_V = offset;
  lo.amp_V = amp;
  lo.params_path = s.params_path;
  lo.sets = s.sets;
  lo.nsets = s.nsets;
  lo.stop = cli_stop;
  if (s.yaml_path) {
    if (!s.have_at_time) s.steady = 1;
  } else {
    s.steady = 1;
  }
  s.inputs[0] = input;
  s.ninputs = 1;
  s.outputs[0] = output;
  s.noutputs = 1;
  /* the scenario first (its files are inputs of the run), then the outputs
   * against them, then the run to the operating point */
  ht_config* c = NULL;
  if (s.yaml_path) {
    status = cli_lin_load(&s, &c);
  } else {
    char lerr[1024];
    const int lrc = ht_lag_rest_config(&lo, &c, lerr, sizeof lerr);
    if (lrc != HT_OK) {
      cli_error("%s", lerr);
      status = lrc == HT_ENOMEM ? CLI_FAILED : CLI_BADINPUT;
    }
  }
  cli_file cf = {0};
  if (status == CLI_OK && cli_curves_outputs("bode", csv, plot, &cf)) status = CLI_BADINPUT;
  if (status != CLI_OK) {
    ht_config_free(&c);
    cli_list_free(&so.sets), cli_list_free(&s.design.sets);
    return status;
  }
  ht_linear L;
  status = cli_lin_run(&s, &c, &L);
  if (status != CLI_OK) {
    if (cf.f) cli_file_abort(&cf);
    cli_list_free(&so.sets), cli_list_free(&s.design.sets);
    return status;
  }
  /* which frequencies --check runs: up to 5 spread over the list */
  int chk[BODE_MAX_FREQ] = {0};
  if (check) {
    const int nc = nf < BODE_MAX_CHECK ? nf : BODE_MAX_CHECK;
    for (int k = 0; k < nc; ++k) chk[nc == 1 ? 0 : (int)lround((double)k * (nf - 1) / (nc - 1))] = 1;
  }
  printf("bode: %s [%s] -> %s [%s] at t = %g s (%s)\n", input, L.input_units[0], output,
         L.output_units[0], L.t_s, s.yaml_path ? (s.steady ? "at rest" : "state of the run") : "Figure 3.6 set-up at rest");
  printf("%12s %14s %10s %11s %10s", "freq_Hz", "magnitude", "mag_dB", "phase_deg", "lag_s");
  if (check) printf(" %11s %10s %14s", "sim_lag_s", "lag_diff", "sim_magnitude");
  printf("\n");
  if (cf.f) fprintf(cf.f, "freq_Hz,magnitude,magnitude_dB,phase_deg,lag_s%s\n", check ? ",sim_lag_s,sim_magnitude" : "");
  /* the response (the library's), then --check's runs as each line goes out */
  static ht_bode_point pts[BODE_MAX_FREQ];
  char berr[256] = "";
  const int ndone = ht_bode_response(&L, 0, 0, freq, nf, pts, berr, sizeof berr);
  int failed = 0;
  for (int k = 0; k < nf && !failed; ++k) {
    if (k == ndone) {
      cli_error("bode: %s", berr);
      failed = 1;
      break;
    }
    const ht_bode_point* p = &pts[k];
    const double lag = p->lag_s;
    snprintf(num, sizeof num, "%.6g", freq[k]);
    printf("%12s %14.6g %10.3f %11.3f %10.5f", num, p->magnitude, p->magnitude_dB, p->phase_deg,
           lag);
    double slag = NAN, smag = NAN;
    if (chk[k]) {
      ht_lag_options ls = lo;
      ls.freq_Hz = freq[k];
      ls.t_max_s = fmax(600.0, 40.0 / freq[k]);
      ht_lag_result r = {0};
      char lerr[1024];
      const int st = ht_lag_run(&ls, &r, lerr, sizeof lerr);
      if (st != HT_OK) cli_error("%s", lerr);
      if (st == HT_OK && r.converged) {
        slag = r.lag_s;
        smag = r.amplitude_rpm / amp;
        printf(" %11.5f %9.2f%% %14.6g", slag, 100.0 * (slag - lag) / lag, smag);
      } else {
        printf(" %11s %10s %14s", "-", "-", "-");
        failed = 1;
      }
    }
    printf("\n");
    fflush(stdout);
    if (cf.f) {
      fprintf(cf.f, "%.9g,%.9g,%.9g,%.9g,%.9g", freq[k], p->magnitude, p->magnitude_dB,
              p->phase_deg, lag);
      if (check) fprintf(cf.f, ",%.9g,%.9g", slag, smag);
      fputc('\n', cf.f);
    }
  }
  ht_linear_free(&L);
  cli_list_free(&so.sets), cli_list_free(&s.design.sets);
  if (cf.f) {
    if (failed) cli_file_abort(&cf);
    else if (cli_file_commit(&cf)) failed = 1;
    else printf("wrote %s\n", csv);
  }
  if (plot && !failed && cli_plot_curves(csv, plot)) failed = 1;
  return failed ? CLI_FAILED : CLI_OK;
}
