/* cli_plot.c -- `hydrotherm plot`: the figure of a run from a results CSV or a
 * bench log (ht_run_plot: Frick 2007, Figures 4.10 and 4.13, and more), or
 * a campaign summary chart, or any CSV's curves, through gnuplot (ht_plot).  Also the figure-path
 * check that run and campaign make before they spend any time.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

/* A name with a control byte (a newline) cannot reach a gnuplot script
 * intact: refused, one line. */
static int refuse_control(const char* what, const char* path) {
  for (const unsigned char* p = (const unsigned char*)path; *p; ++p)
    if (*p < 0x20 || *p == 0x7f) {
      char shown[512];
      ht_printable(shown, sizeof shown, path);
      cli_error("%s '%s': a control character (newline, tab) in the name: expected a name "
                "gnuplot can be given", what, shown);
      return -1;
    }
  return 0;
}

int cli_check_figure_path(const char* path) {
  const char* slash = strrchr(path, '/');
  const char* dot = strrchr(path, '.');
  const char* ext = (dot && (!slash || dot > slash)) ? dot : "";
  char shown[512];
  ht_printable(shown, sizeof shown, path);
  if (strcasecmp(ext, ".png") != 0 && strcasecmp(ext, ".svg") != 0 &&
      strcasecmp(ext, ".pdf") != 0) {
    cli_error("figure '%s': expected a file name ending in .png, .svg or .pdf", shown);
    return -1;
  }
  if (refuse_control("figure", path) || cli_output_ok(path, 0)) return -1;
  /* the script ht_plot_draw keeps beside it: FIG.gp */
  char gp[4096 + 8], err[1024];
  snprintf(gp, sizeof gp, "%.*s.gp", (int)(ext - path), path);
  if (ht_outfile_check(gp, "--plot", "gp", 0, err, sizeof err) != HT_OK) {
    cli_error("%s", err);
    return -1;
  }
  return 0;
}

int cli_curves_outputs(const char* cmd, const char* csv, const char* plot, cli_file* cf) {
  if (plot && !csv) {
    cli_error("%s: --plot draws the CSV: give --csv FILE too", cmd);
    return -1;
  }
  if (plot && (cli_check_figure_path(plot) || refuse_control("--csv", csv))) return -1;
  if (csv && cli_file_open_as(cf, csv, "--csv", "csv")) return -1;
  return 0;
}

static const char k_plot_about[] =
    "Draws a results CSV of 'hydrotherm run' or a bench log of 'hydrotherm bench'\n"
    "as a column of panels on one time axis (after Frick 2007, Figures 4.10 and\n"
    "4.13): temperatures [K, and degC on the right] with T_ref +- e_ss, the\n"
    "tracking error, fan and pump speeds [rpm], valve commands [V] or poppet\n"
    "duties with the heater power [kW], the hydraulic power [W] and its running\n"
    "mean; the panels a file's columns cannot draw are left out.  The title is the\n"
    "scenario and its parameter set (the file's '# scenario:' and '# parameter\n"
    "set:' lines, else --scenario, --params and --set); the disturbance windows\n"
    "(the scenario's heat, ram-air and ambient schedules with --scenario, else\n"
    "where the file's Q_in_W, v_ram_ms or T_amb_K column leaves its first value)\n"
    "are shaded across all panels.  gnuplot draws it; the script is written\n"
    "beside the figure (fig.png -> fig.gp) so it can be edited and redrawn.\n";
static const char k_plot_epilog[] =
    "environment: HT_GNUPLOT  the gnuplot program (default: gnuplot on the PATH)\n"
    "\n"
    "examples:\n"
    "  hydrotherm plot results.csv -o fig.png\n"
    "  hydrotherm plot log.csv --scenario examples/thesis/test13.yaml -o log.png\n"
    "  hydrotherm plot lag.csv --curves -o lag.svg\n"
    "\n"
    "exit status: 0 success; 1 gnuplot is missing or failed; 2 bad input (no such\n"
    "CSV, not a results CSV, unknown figure type).\n";

int cli_plot_curves(const char* csv, const char* fig) {
  char err[512];
  if (ht_plot(csv, fig, HT_PLOT_CURVES, err, sizeof err) != HT_OK) {
    cli_error("%s", err);
    return 1;
  }
  printf("wrote %s\n", fig);
  return 0;
}

static int plot_with(const char* csv, const char* out, const char* scenario,
                     const cli_scenario_opts* so, int summary, int curves);

int cmd_plot(int argc, char** argv) {
  const char* csv = NULL;
  const char* out = NULL;
  const char* scenario = NULL;
  cli_scenario_opts so = {0};
  int summary = 0, curves = 0, npos = 0;
  const cli_opt opts[] = {
      {.name = "--scenario", .kind = CLI_STR, .target = &scenario, .arg = "FILE",
       .help = "the scenario the CSV was made with: its name and description title the "
               "figure when the CSV's header does not, and its disturbance windows are shaded "
               "(default: the CSV's own header and columns)"},
      CLI_SCENARIO_OPTS(&so),
      {.name = "--out", .alias = "-o", .kind = CLI_STR, .target = &out, .arg = "FIG",
       .help = "figure file: .png (pngcairo), .svg or .pdf (pdfcairo) (default: RESULTS with "
               ".png in place of .csv)"},
      {.name = "--summary", .kind = CLI_FLAG, .target = &summary,
       .help = "RESULTS is a campaign summary.csv (test, ess_K, emax_K, pavg_W and their "
               "*_thesis values): draw grouped bars of e_ss [K], e_max [K], P_avg [W] against "
               "the thesis (default: off)"},
      {.name = "--curves", .kind = CLI_FLAG, .target = &curves,
       .help = "RESULTS is any CSV with a header line: draw its columns against the first, one "
               "panel per group of columns sharing the name before their first '_' (what lag "
               "and characterize --plot draw) (default: off)"},
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "plot",
                          .usage = "hydrotherm plot RESULTS.csv [OPTIONS]",
                          .about = k_plot_about,
                          .tables = tables,
                          .pos = &csv,
                          .max_pos = 1,
                          .npos = &npos,
                          .pos_name = "CSV",
                          .epilog = k_plot_epilog};
  const int st = cli_opts_parse(&set, argc, argv);
  if (st != CLI_OK) return cli_opts_end(st, &so.sets, NULL);
  const int rc = plot_with(csv, out, scenario, &so, summary, curves);
  cli_list_free(&so.sets);
  return rc;
}

static int plot_with(const char* csv, const char* out, const char* scenario,
                     const cli_scenario_opts* so, int summary, int curves) {
  if (!csv) {
    cli_error("plot: expected a results CSV (see 'hydrotherm plot --help')");
    return CLI_BADINPUT;
  }
  if (summary && curves) {
    cli_error("plot: --summary and --curves: expected one of them");
    return CLI_BADINPUT;
  }
  const int with_scenario = scenario || so->params || so->sets.n > 0;
  if (with_scenario && (summary || curves)) {
    cli_error("plot: --scenario, --params and --set title a run's figure: expected none of "
              "them with --%s", summary ? "summary" : "curves");
    return CLI_BADINPUT;
  }
  if (access(csv, R_OK) != 0) {
    cli_error("plot: cannot read '%s'", csv);
    return CLI_BADINPUT;
  }
  char def[4096];
  if (!out) {
    const char* slash = strrchr(csv, '/');
    const char* dot = strrchr(csv, '.');
    const size_t stem =
        (dot && (!slash || dot > slash)) ? (size_t)(dot - csv) : strlen(csv);
    if (stem + 5 > sizeof def) {
      cli_error("plot: '%s': path too long", csv);
      return CLI_BADINPUT;
    }
    snprintf(def, sizeof def, "%.*s.png", (int)stem, csv);
    out = def;
  }
  if (cli_check_figure_path(out)) return CLI_BADINPUT;
  char err[1024];
  ht_config* cfg = NULL;
  char params[1024] = "";
  if (with_scenario) {
    const cli_run_spec rs = {.yaml_path = scenario, .params_path = so->params,
                             .sets = so->sets.v, .nsets = so->sets.n};
    const int made = cli_run_make_config(&rs, &cfg);
    if (made != CLI_OK) return made;
    cli_param_set(params, sizeof params, so->params, so->sets.v, so->sets.n);
  }
  const int rc = summary || curves
                     ? ht_plot(csv, out, summary ? HT_PLOT_SUMMARY : HT_PLOT_CURVES, err, sizeof err)
                     : ht_run_plot(csv, out, cfg, with_scenario ? params : NULL, err, sizeof err);
  ht_config_free(&cfg);
  if (rc != HT_OK) {
    cli_error("plot: %s", err);
    /* the inputs were checked above: what fails now is a CSV that is not
     * results (2), or writing the script or the figure (1) */
    return rc == HT_EINVAL ? CLI_BADINPUT : CLI_FAILED;
  }
  printf("wrote %s (gnuplot script beside it)\n", out);
  return CLI_OK;
}
