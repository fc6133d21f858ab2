/* cli_margins.c -- `hydrotherm margins`: gain, phase and delay margins of the
 * scenario's control loops from the linear model (ht_scenario_margins,
 * hydrotherm_control.h): parse, one library call, print. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"
#include "cli_opts.h"
#include "hydrotherm/hydrotherm_control.h"

static const char k_margins_about[] =
    "Stability margins of the scenario's control loops (servo valves) from the linear\n"
    "model of its plant at the operating point the model-based laws are designed at:\n"
    "the law the scenario names (controller = pid | lqi | mpc, e.g. --set\n"
    "controller=lqi) as its linear part (the PID without clamps, the LQI's estimator,\n"
    "gain and integral, the MPC's unconstrained LQ gain moved every mpc_step_s),\n"
    "sampled at period_s, with the loop broken at the fan's valve and at the pump's\n"
    "(the other loop closed), and both valves delayed together (command_delay_s).\n"
    "Per loop: the gain crossover, the phase margin there, the delay margin\n"
    "(the smallest added delay that makes the loop unstable), the gain margin and\n"
    "its phase crossover.\n";
static const char k_margins_epilog[] =
    "examples:\n"
    "  hydrotherm margins examples/thesis/test01.yaml --set controller=lqi\n"
    "  hydrotherm margins examples/thesis/test01.yaml --set controller=mpc \\\n"
    "      --params examples/calibrate/bench_loop_gain.yaml --design-set controller=mpc\n"
    "\n"
    "exit status: 0 ok; 1 the design or the analysis failed; 2 bad input.\n";

static void print_row(const char* what, const ht_margins* m, int single) {
  char wc[32] = "-", pm[32] = "-", dm[32] = "-", gm[32] = "-", w180[32] = "-";
  if (m->crossovers > 0) {
    snprintf(wc, sizeof wc, "%.4g", m->wc_rad_s);
    snprintf(pm, sizeof pm, "%.1f", m->pm_deg);
    snprintf(dm, sizeof dm, "%.3g", m->dm_s);
  }
  if (single && isfinite(m->gm_dB)) {
    snprintf(gm, sizeof gm, "%.1f", m->gm_dB);
    snprintf(w180, sizeof w180, "%.4g", m->w180_rad_s);
  } else if (single) {
    snprintf(gm, sizeof gm, "inf");
  }
  printf("%-12s %10s %10s %10s %10s %11s\n", what, wc, pm, dm, gm, w180);
}

int cmd_margins(int argc, char** argv) {
  const char* yaml = NULL;
  int npos = 0;
  cli_scenario_opts so = {0};
  cli_design_opts dso = {0};
  const cli_opt opts[] = {CLI_SCENARIO_OPTS(&so), CLI_DESIGN_OPTS(&dso), {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "margins",
                          .usage = "hydrotherm margins [FILE.yaml] [OPTIONS]",
                          .about = k_margins_about,
                          .tables = tables,
                          CLI_SCENARIO_POS(&yaml, &npos),
                          .epilog = k_margins_epilog};
  int status = cli_opts_parse(&set, argc, argv);
  if (status != CLI_OK) return cli_opts_end(status, &so.sets, &dso.sets);
  const cli_run_spec spec = {.yaml_path = yaml, .params_path = so.params, .sets = so.sets.v, .nsets = so.sets.n};
  ht_config* c = NULL;
  ht_config* dc = NULL;
  status = cli_run_make_config(&spec, &c);
  if (status == CLI_OK) status = cli_design_config(yaml, &dso, &dc);
  cli_list_free(&so.sets);
  cli_list_free(&dso.sets);
  ht_law_margins r;
  char err[512] = "";
  if (status == CLI_OK) {
    const ht_design_options o = {.stop = cli_stop, .design = dc};
    const int rc = ht_scenario_margins(c, &o, &r, err, sizeof err);
    if (rc != HT_OK) {
      cli_error("margins: %s", err[0] ? err : "the analysis failed");
      status = cli_status_of(rc);
    }
  }
  if (status == CLI_OK) {
    static const char* const laws[] = {"pid", "lqi", "mpc"};
    printf("%s: the %s loops at the operating point (u_fan %.3f V, u_pump %.3f V), sampled at %g s; "
           "nominal closed loop %s\n",
           ht_config_name(c), laws[r.law], r.u0_V[0], r.u0_V[1], r.T_s, r.valve[0].stable ? "stable" : "UNSTABLE");
    printf("%-12s %10s %10s %10s %10s %11s\n", "loop", "wc_rad_s", "PM_deg", "DM_s", "GM_dB", "w180_rad_s");
    print_row("fan valve", &r.valve[0], 1);
    print_row("pump valve", &r.valve[1], 1);
    print_row("both valves", &r.both, 0);
    printf("(broken at one valve, the other loop closed; both: one delay on both valves, as command_delay_s; "
           "'-': no gain crossover)\n");
  }
  ht_config_free(&c);
  ht_config_free(&dc);
  return status;
}
