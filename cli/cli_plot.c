/* cli_plot.c -- `hydrotherm plot`: the four-panel figure of a results CSV
 * (Frick 2007, Figure 4.10; Figure 4.13 with the fan band of a poppet run), or
 * a campaign summary chart, through gnuplot (ht_plot).  Also the figure-path
 * check that run and campaign make before they spend any time.
 */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <unistd.h>

int cli_check_figure_path(const char* path) {
  const char* slash = strrchr(path, '/');
  const char* dot = strrchr(path, '.');
  const char* ext = (dot && (!slash || dot > slash)) ? dot : "";
  if (strcasecmp(ext, ".png") != 0 && strcasecmp(ext, ".svg") != 0 &&
      strcasecmp(ext, ".pdf") != 0) {
    cli_error("figure '%s': expected a file name ending in .png, .svg or .pdf", path);
    return -1;
  }
  return cli_output_ok(path, 0);
}

static void plot_usage(FILE* f) {
  fputs(
      "usage: hydrotherm plot RESULTS.csv [OPTIONS]\n"
      "\n"
      "Draws a results CSV of 'hydrotherm run' as the thesis's four-panel figure\n"
      "(Frick 2007, Figure 4.10): (a) engine, radiator and reference temperatures [K],\n"
      "(b) fan and pump speeds [rpm] (for poppet runs the fan band fan_rpm_max /\n"
      "fan_rpm_min, Figure 4.13), (c) tracking error T_e - T_ref [K], (d) total\n"
      "hydraulic power [W].  gnuplot draws it; the script is written beside the\n"
      "figure (fig.png -> fig.gp) so it can be edited and redrawn.\n"
      "\n"
      "options:\n"
      "  -o, --out FIG    figure file: .png (pngcairo), .svg or .pdf (pdfcairo)\n"
      "                   (default: RESULTS with .png in place of .csv)\n"
      "  --summary        RESULTS is a campaign summary.csv (test, ess_K, emax_K,\n"
      "                   pavg_W and their *_thesis values): draw grouped bars of\n"
      "                   e_ss [K], e_max [K], P_avg [W] against the thesis (default:\n"
      "                   off)\n"
      "  -h, --help       this help\n"
      "\n"
      "environment: HT_GNUPLOT  the gnuplot program (default: gnuplot on the PATH)\n"
      "\n"
      "exit status: 0 success; 1 gnuplot is missing or failed; 2 bad input (no such\n"
      "CSV, not a results CSV, unknown figure type).\n",
      f);
}

int cli_plot_curves(const char* csv, const char* fig) {
  char err[512];
  if (ht_plot(csv, fig, HT_PLOT_CURVES, err, sizeof err) != HT_OK) {
    cli_error("%s", err);
    return 1;
  }
  printf("wrote %s\n", fig);
  return 0;
}

int cmd_plot(int argc, char** argv) {
  const char* csv = NULL;
  const char* out = NULL;
  int summary = 0;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    const char* v = NULL;
    int m;
    if (strcmp(a, "-h") == 0 || strcmp(a, "--help") == 0) {
      plot_usage(stdout);
      return CLI_OK;
    } else if (strcmp(a, "--summary") == 0) {
      summary = 1;
    } else if ((m = cli_opt_value(argc, argv, &i, "-o", &v)) != 0 ||
               (m = cli_opt_value(argc, argv, &i, "--out", &v)) != 0) {
      if (m < 0) return CLI_BADINPUT;
      out = v;
    } else if (a[0] == '-' && a[1] != '\0') {
      cli_error("plot: unknown option '%s' (see 'hydrotherm plot --help')", a);
      return CLI_BADINPUT;
    } else if (csv) {
      cli_error("plot: more than one CSV ('%s' and '%s'): expected one", csv, a);
      return CLI_BADINPUT;
    } else {
      csv = a;
    }
  }
  if (!csv) {
    cli_error("plot: expected a results CSV (see 'hydrotherm plot --help')");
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
  const int rc = ht_plot(csv, out, summary ? HT_PLOT_SUMMARY : HT_PLOT_RUN, err, sizeof err);
  if (rc != HT_OK) {
    cli_error("plot: %s", err);
    /* the inputs were checked above: what fails now is a CSV that is not
     * results (2), or writing the script or the figure (1) */
    return rc == HT_EINVAL ? CLI_BADINPUT : CLI_FAILED;
  }
  printf("wrote %s (gnuplot script beside it)\n", out);
  return CLI_OK;
}
