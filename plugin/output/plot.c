/* plot.c -- figures of results CSVs through gnuplot (hydrotherm_results.h).
 *
 * ht_plot reads only the header line of the CSV (to know which columns there
 * are) and counts its lines (to thin very long runs), writes a gnuplot script
 * beside the figure and runs gnuplot on it in the figure's directory, so the
 * script refers to the figure by its base name and to the data by its base
 * name when it sits beside the figure (by its absolute path otherwise): `cd
 * DIR && gnuplot fig.gp` redraws it.  gnuplot's error output is captured; the
 * library prints nothing.
 */
#define _GNU_SOURCE
#include <errno.h>
#include <libgen.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "ht_base.h" /* ht_format_error */
#include "hydrotherm/hydrotherm_results.h"

#ifndef PATH_MAX
#define PATH_MAX 4096
#endif

#define MAX_COLS 256


/* The header of a CSV: its column names, and its number of data lines. */
typedef struct csv_info {
  char line[8192];
  const char* col[MAX_COLS];
  int ncol;
  long rows;
} csv_info;

static int read_csv_info(const char* path, csv_info* h, char* err, size_t errlen) {
  /* the files module's reader: a FIFO or a device is refused, never waited on */
  char why[1024];
  FILE* f = ht_input_open(path, "a results CSV", HT_INPUT_MAX_CSV, why, sizeof why);
  if (!f) {
    ht_format_error(err, errlen, "cannot read %s", why);
    return HT_EINVAL; /* the input: bad input, not a failed write */
  }
  /* '#' lines before the header (what wrote the file, its scenario) */
  int got;
  while ((got = fgets(h->line, sizeof h->line, f) != NULL) && h->line[0] == '#')
    while (!strchr(h->line, '\n') && fgets(h->line, sizeof h->line, f)) {
    }
  if (!got) {
    ht_format_error(err, errlen, "'%s' is empty: expected a header line of column names", path);
    fclose(f);
    return HT_EINVAL;
  }
  h->line[strcspn(h->line, "\r\n")] = '\0';
  h->ncol = 0;
  for (char* p = h->line; p && h->ncol < MAX_COLS;) {
    h->col[h->ncol++] = p;
    p = strchr(p, ',');
    if (p) *p++ = '\0';
  }
  char buf[1 << 16];
  size_t n;
  h->rows = 0;
  while ((n = fread(buf, 1, sizeof buf, f)) > 0)
    for (size_t i = 0; i < n; ++i) h->rows += buf[i] == '\n';
  fclose(f);
  return HT_OK;
}

static int has_col(const csv_info* h, const char* name) {
  for (int i = 0; i < h->ncol; ++i)
    if (strcmp(h->col[i], name) == 0) return 1;
  return 0;
}

static const char* ext_of(const char* path) {
  const char* slash = strrchr(path, '/');
  const char* dot = strrchr(path, '.');
  return (dot && (!slash || dot > slash)) ? dot : "";
}

/* summary: 1 the campaign bars, 2 curves (0: unused; ht_plot_run sizes its own). */
static const char* terminal_for(const char* ext, int summary) {
  if (summary == 2) {
    if (strcasecmp(ext, ".png") == 0) return "pngcairo size 900,900 enhanced font ',10'";
    if (strcasecmp(ext, ".svg") == 0) return "svg size 900,900 dynamic enhanced font 'sans,10'";
    if (strcasecmp(ext, ".pdf") == 0) return "pdfcairo size 7in,7in enhanced font ',9'";
    return NULL;
  }
  if (strcasecmp(ext, ".png") == 0)
    return summary ? "pngcairo size 1400,500 enhanced font ',10'"
                   : "pngcairo size 1400,1000 enhanced font ',10'";
  if (strcasecmp(ext, ".svg") == 0)
    return summary ? "svg size 1400,500 dynamic enhanced font 'sans,10'"
                   : "svg size 1400,1000 dynamic enhanced font 'sans,10'";
  if (strcasecmp(ext, ".pdf") == 0)
    return summary ? "pdfcairo size 11in,4in enhanced font ',9'"
                   : "pdfcairo size 11in,8in enhanced font ',9'";
  return NULL;
}

static const char* base_of(const char* p) {
  const char* s = strrchr(p, '/');
  return s ? s + 1 : p;
}

/* The directory of a path, resolved ("" when it does not exist). */
static void real_dir(const char* path, char* out) {
  char tmp[PATH_MAX];
  snprintf(tmp, sizeof tmp, "%s", path);
  if (!realpath(dirname(tmp), out)) out[0] = '\0';
}

static int script_summary(FILE* g, const char* data, const csv_info* h, const char* title,
                          char* err, size_t errlen) {
  static const char* const need[] = {"test",         "ess_K",         "emax_K",
                                     "pavg_W",       "ess_K_thesis", "emax_K_thesis",
                                     "pavg_W_thesis"};
  for (size_t i = 0; i < sizeof need / sizeof need[0]; ++i)
    if (!has_col(h, need[i])) {
      ht_format_error(err, errlen, "summary CSV has no column '%s' (expected test, ess_K, emax_K, "
                           "pavg_W and their *_thesis values)",
              need[i]);
      return HT_EINVAL;
    }
  fputs("set datafile separator comma\ndata = ", g);
  ht_quote_gnuplot(g, data);
  fputs("\nset style data histograms\nset style histogram clustered gap 1\n"
        "set style fill solid 0.85 border -1\nset boxwidth 0.9\nset grid ytics\n"
        "set key top right\nset yrange [0:*]\nset xtics nomirror\n",
        g);
  fputs("set multiplot layout 1,3 title ", g);
  ht_quote_gnuplot(g, title);
  fputs(" font ',12'\n", g);
  static const struct {
    const char* col;
    const char* label;
  } panel[] = {{"ess_K", "Steady-state error e_{ss} [K]"},
               {"emax_K", "Maximum error e_{max} [K]"},
               {"pavg_W", "Average power P_{avg} [W]"}};
  for (int i = 0; i < 3; ++i) {
    char thesis[64];
    snprintf(thesis, sizeof thesis, "%s_thesis", panel[i].col);
    fputs("\nset title ", g);
    ht_quote_gnuplot(g, panel[i].label);
    fputs("\nset ylabel ", g);
    ht_quote_gnuplot(g, panel[i].label);
    fputs("\nset xlabel 'Test'\nplot data using ", g);
    ht_quote_gnuplot(g, panel[i].col);
    fputs(":xtic(1) title 'model' lc rgb '#0060c0', \\\n     data using ", g);
    ht_quote_gnuplot(g, thesis);
    fputs(" title 'thesis' lc rgb '#c08000'\n", g);
  }
  fputs("unset multiplot\n", g);
  return HT_OK;
}

/* A figure file is complete: a PNG ends with its IEND chunk, an SVG with
 * </svg>, a PDF has %%EOF in its last 64 bytes. */
static int figure_complete(const char* path, const char* ext) {
  FILE* f = fopen(path, "rb");
  if (!f) return 0;
  unsigned char tail[64];
  size_t n = 0;
  if (fseek(f, -(long)sizeof tail, SEEK_END) != 0) rewind(f);
  n = fread(tail, 1, sizeof tail, f);
  fclose(f);
  if (strcasecmp(ext, ".png") == 0) {
    static const unsigned char iend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
    return n >= 12 && memcmp(tail + n - 12, iend, 12) == 0;
  }
  while (n > 0 && (tail[n - 1] == '\n' || tail[n - 1] == '\r' || tail[n - 1] == ' ')) --n;
  if (strcasecmp(ext, ".svg") == 0) return n >= 6 && memcmp(tail + n - 6, "</svg>", 6) == 0;
  for (size_t i = 0; i + 5 <= n; ++i)
    if (memcmp(tail + i, "%%EOF", 5) == 0) return 1;
  return 0;
}

/* Runs gnuplot on script in dir; HT_OK, HT_ENOTFOUND or HT_EIO. */
static int run_gnuplot(const char* dir, const char* script, const char* out_tmp, char* err,
                       size_t errlen) {
  const char* prog = getenv("HT_GNUPLOT");
  if (!prog || !*prog) prog = "gnuplot";
  /* the script names the figure; this run writes it under a temporary name
   * (ht_out, a gnuplot single-quoted string) that is checked and renamed */
  char def[2 * PATH_MAX + 16];
  {
    size_t k = 0;
    memcpy(def, "ht_out='", 8);
    k = 8;
    for (const char* q = out_tmp; *q && k + 4 < sizeof def; ++q) {
      if (*q == '\'') def[k++] = '\'';
      def[k++] = *q;
    }
    def[k++] = '\'';
    def[k] = '\0';
  }
  int pfd[2];
  if (pipe(pfd) != 0) {
    ht_format_error(err, errlen, "cannot run gnuplot: %s", strerror(errno));
    return HT_EIO;
  }
  fflush(NULL);
  const pid_t pid = fork();
  if (pid < 0) {
    close(pfd[0]);
    close(pfd[1]);
    ht_format_error(err, errlen, "cannot run gnuplot: %s", strerror(errno));
    return HT_EIO;
  }
  if (pid == 0) {
    dup2(pfd[1], 2);
    dup2(pfd[1], 1);
    close(pfd[0]);
    close(pfd[1]);
    if (chdir(dir) != 0) _exit(126);
    execlp(prog, prog, "-e", def, script, (char*)NULL);
    _exit(errno == ENOENT ? 127 : 126);
  }
  close(pfd[1]);
  char out[4096];
  size_t n = 0;
  ssize_t k;
  while ((k = read(pfd[0], out + n, sizeof out - 1 - n)) > 0 || (k < 0 && errno == EINTR))
    if (k > 0) n += (size_t)k;
  /* drain the rest, if gnuplot said more than fits */
  char sink[1024];
  while ((k = read(pfd[0], sink, sizeof sink)) > 0 || (k < 0 && errno == EINTR)) {
  }
  close(pfd[0]);
  out[n] = '\0';
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return HT_OK;
  if (WIFEXITED(status) && WEXITSTATUS(status) == 127) {
    ht_format_error(err, errlen,
            "'%s' not found: plots need gnuplot (Debian: apt-get install gnuplot-nox), or set "
            "HT_GNUPLOT to its path",
            prog);
    return HT_ENOTFOUND;
  }
  /* the first line that reads like an error, else the first line */
  const char* line = strstr(out, "line ");
  if (!line) line = out;
  while (*line == '\n' || *line == ' ') ++line;
  char first[512];
  snprintf(first, sizeof first, "%.*s", (int)strcspn(line, "\n"), line);
  ht_format_error(err, errlen, "gnuplot failed on '%s/%s'%s%s", dir, script, first[0] ? ": " : "",
          first);
  return HT_EIO;
}

/* Curves against the first column: the other columns are grouped by the
 * name before their first '_' (lag_s | phase_deg | amplitude_rpm; rpm_<P>kPa |
 * p_load_<P>kPa_Pa), one panel per group, one line per column. */
static int script_curves(FILE* g, const char* data, const csv_info* h, char* err, size_t errlen) {
  if (h->ncol < 2) {
    ht_format_error(err, errlen, "curves: expected an x column and at least one y column");
    return HT_EINVAL;
  }
  char group[MAX_COLS][64];
  int gof[MAX_COLS], ng = 0;
  for (int i = 1; i < h->ncol; ++i) {
    char k[64];
    snprintf(k, sizeof k, "%.*s", (int)strcspn(h->col[i], "_"), h->col[i]);
    int j = 0;
    while (j < ng && strcmp(group[j], k) != 0) ++j;
    if (j == ng) snprintf(group[ng++], sizeof group[0], "%s", k);
    gof[i] = j;
  }
  const char* x = h->col[0];
  const int logx = strcmp(x, "J_kgm2") == 0 || strcmp(x, "freq_Hz") == 0;
  fputs("set datafile separator comma\ndata = ", g);
  ht_quote_gnuplot(g, data);
  fprintf(g, "\nset key autotitle columnhead noenhanced\nset grid\n%s", logx ? "set logscale x\n" : "");
  fprintf(g, "set multiplot layout %d,1\nset xlabel ", ng);
  ht_quote_gnuplot(g, x);
  fputs(" noenhanced\n", g);
  for (int j = 0; j < ng; ++j) {
    fputs("set ylabel ", g);
    ht_quote_gnuplot(g, group[j]);
    fputs(" noenhanced\nplot ", g);
    int first = 1;
    for (int i = 1; i < h->ncol; ++i)
      if (gof[i] == j) {
        fprintf(g, "%sdata using 1:%d with linespoints lw 2", first ? "" : ", ", i + 1);
        first = 0;
      }
    fputc('\n', g);
  }
  fputs("unset multiplot\n", g);
  return HT_OK;
}

/* 1 when s holds a byte outside 0x20..0x7e other than the UTF-8 range (a
 * newline, a tab, an escape): such a name cannot be given to gnuplot intact. */
static int has_control(const char* s) {
  for (const unsigned char* p = (const unsigned char*)s; *p; ++p)
    if (*p < 0x20 || *p == 0x7f) return 1;
  return 0;
}

/* The index of ext in ht_plot_script.terminal (.png .svg .pdf), or -1. */
static int terminal_index(const char* ext) {
  static const char* const k_ext[3] = {".png", ".svg", ".pdf"};
  for (int i = 0; i < 3; ++i)
    if (strcasecmp(ext, k_ext[i]) == 0) return i;
  return -1;
}

/* A '#' comment line: "# " and s with every byte outside 0x20..0x7e as '?'. */
static void comment_line(FILE* g, const char* s) {
  char line[3 * PATH_MAX];
  ht_printable(line, sizeof line, s);
  fprintf(g, "# %s\n", line);
}

int ht_plot_draw(const char* out_path, const ht_plot_script* s, char* err, size_t errlen) {
  if (err && errlen) err[0] = '\0';
  if (!out_path || !s || !s->body) {
    ht_format_error(err, errlen, "plot: expected a figure path and a script");
    return HT_EINVAL;
  }
  char shown[512];
  const char* ext = ext_of(out_path);
  const int ti = terminal_index(ext);
  if (ti < 0 || !s->terminal[ti]) {
    ht_printable(shown, sizeof shown, out_path);
    ht_format_error(err, errlen, "figure '%s': expected a .png, .svg or .pdf file name", shown);
    return HT_EINVAL;
  }
  /* names go into the script as gnuplot strings and comments: a control
   * byte (a newline) would end either, so such a name is refused */
  if (has_control(out_path) || (s->csv && has_control(s->csv))) {
    ht_printable(shown, sizeof shown, has_control(out_path) ? out_path : s->csv);
    ht_format_error(err, errlen, "%s '%s': a control character (newline, tab) in the name: "
                    "expected a name gnuplot can be given",
                    has_control(out_path) ? "figure" : "CSV", shown);
    return HT_EINVAL;
  }
  char odir[PATH_MAX], cdir[PATH_MAX], data[PATH_MAX], target[PATH_MAX];
  /* a regular file or a new one; a symlink is followed */
  int rc = ht_output_resolve(out_path, 0, target, sizeof target, NULL, err, errlen);
  if (rc == HT_EINVAL) rc = HT_EFILE;
  if (rc != HT_OK) return rc;
  real_dir(target, odir);
  if (!odir[0]) {
    ht_format_error(err, errlen, "figure '%s': its directory does not exist", out_path);
    return HT_EFILE;
  }
  data[0] = '\0';
  if (s->csv) {
    real_dir(s->csv, cdir);
    if (!cdir[0] || !realpath(s->csv, data)) {
      ht_format_error(err, errlen, "cannot read '%s': %s", s->csv, strerror(errno));
      return HT_EFILE;
    }
    if (strcmp(odir, cdir) == 0) snprintf(data, sizeof data, "%s", base_of(s->csv));
  }
  if (has_control(odir) || has_control(data)) {
    ht_printable(shown, sizeof shown, has_control(odir) ? odir : data);
    ht_format_error(err, errlen, "'%s': a control character (newline, tab) in the directory's "
                    "name: expected a name gnuplot can be given", shown);
    return HT_EINVAL;
  }

  /* the script, FIG.gp beside the figure, through the files module */
  char script[PATH_MAX + 8], path_gp[2 * PATH_MAX + 16];
  const char* b = base_of(target);
  snprintf(script, sizeof script, "%.*s.gp", (int)(strlen(b) - strlen(ext)), b);
  snprintf(path_gp, sizeof path_gp, "%s/%s", odir, script);
  ht_outfile go;
  rc = ht_outfile_open(&go, path_gp, "the gnuplot script", "gp", 0, err, errlen);
  if (rc != HT_OK) return HT_EFILE;
  FILE* g = go.f;
  char line[3 * PATH_MAX];
  snprintf(line, sizeof line, "%s -- written by hydrotherm %s (%s)%s%s.", script, ht_version(),
           s->who ? s->who : "ht_plot", s->csv ? " from " : "", s->csv ? base_of(s->csv) : "");
  comment_line(g, line);
  for (const char* a = s->about; a && *a;) {
    const size_t n = strcspn(a, "\n");
    snprintf(line, sizeof line, "%.*s", (int)n, a);
    comment_line(g, line);
    a += n + (a[n] == '\n');
  }
  {
    /* a shell command: the directory in single quotes ('\'' for a quote) */
    char q[2 * PATH_MAX];
    size_t k = 0;
    for (const char* p = odir; *p && k + 5 < sizeof q; ++p) {
      if (*p == '\'') {
        memcpy(q + k, "'\\''", 4);
        k += 4;
      } else {
        q[k++] = *p;
      }
    }
    q[k] = '\0';
    char cd[sizeof q + sizeof script + 64];
    snprintf(cd, sizeof cd, "Edit and redraw with: cd '%s' && gnuplot %s", q, script);
    comment_line(g, cd);
  }
  fprintf(g, "set terminal %s\nif (!exists('ht_out')) ht_out = ", s->terminal[ti]);
  ht_quote_gnuplot(g, b);
  fputs("\nset output ht_out\n", g);
  rc = s->body(g, data, s->ctx, err, errlen);
  if (rc != HT_OK) {
    ht_outfile_abort(&go);
    return rc;
  }
  if (ht_outfile_commit(&go, err, errlen) != HT_OK) return HT_EFILE;

  /* the figure: written by gnuplot under a temporary name, checked to be
   * complete (gnuplot does not report a full disk), renamed into place */
  char fig_tmp[2 * PATH_MAX + 64], fig_path[2 * PATH_MAX + 2];
  snprintf(fig_path, sizeof fig_path, "%s/%s", odir, b);
  const int ffd = ht_output_temp(fig_path, fig_tmp, sizeof fig_tmp);
  if (ffd < 0) {
    ht_format_error(err, errlen, "cannot create '%s': %s", out_path, strerror(errno));
    return HT_EFILE;
  }
  close(ffd);
  rc = run_gnuplot(odir, script, base_of(fig_tmp), err, errlen);
  if (rc == HT_OK && !figure_complete(fig_tmp, ext)) {
    struct stat st;
    const long long size = stat(fig_tmp, &st) == 0 ? (long long)st.st_size : -1;
    ht_format_error(err, errlen,
                    "figure '%s' was not written completely (%lld bytes: a full disk?); no figure "
                    "is written",
                    out_path, size);
    rc = HT_EFILE;
  }
  if (rc == HT_OK && rename(fig_tmp, target) != 0) {
    ht_format_error(err, errlen, "cannot rename '%s' to '%s': %s", fig_tmp, target, strerror(errno));
    rc = HT_EFILE;
  }
  if (rc != HT_OK) unlink(fig_tmp);
  return rc;
}

/* ht_plot's kinds as scripts for ht_plot_draw. */
typedef struct plot_job {
  ht_plot_kind kind;
  const char* csv;
  const csv_info* h;
} plot_job;

static int plot_body(FILE* g, const char* data, void* ctx, char* err, size_t errlen) {
  const plot_job* j = ctx;
  if (j->kind == HT_PLOT_SUMMARY)
    return script_summary(g, data, j->h,
                          "hydrotherm campaign against Frick (2007), Tables 4.3 and 4.4", err,
                          errlen);
  return script_curves(g, data, j->h, err, errlen);
}

int ht_plot(const char* csv_path, const char* out_path, ht_plot_kind kind, char* err,
            size_t errlen) {
  if (err && errlen) err[0] = '\0';
  if (kind == HT_PLOT_RUN) return ht_plot_run(csv_path, out_path, NULL, err, errlen);
  if (!csv_path || !out_path ||
      (kind != HT_PLOT_RUN && kind != HT_PLOT_SUMMARY && kind != HT_PLOT_CURVES)) {
    ht_format_error(err, errlen, "plot: expected a CSV, an output path and a plot kind");
    return HT_EINVAL;
  }
  const int layout = kind == HT_PLOT_SUMMARY ? 1 : kind == HT_PLOT_CURVES ? 2 : 0;
  ht_plot_script s = {
      .csv = csv_path,
      .terminal = {terminal_for(".png", layout), terminal_for(".svg", layout),
                   terminal_for(".pdf", layout)},
      .about = kind == HT_PLOT_RUN
                   ? "Four panels after Frick (2007), Figure 4.10 (Figure 4.13: the fan band of a\n"
                     "poppet run, when the CSV has fan_rpm_max and fan_rpm_min)."
               : kind == HT_PLOT_SUMMARY
                   ? "Campaign summary: model against the thesis's measured values (Tables 4.3, "
                     "4.4)."
                   : "Curves against the first column (Figures 3.5/3.6 style).",
      .body = plot_body};
  if (terminal_index(ext_of(out_path)) < 0) return ht_plot_draw(out_path, &s, err, errlen);
  csv_info* h = malloc(sizeof *h);
  if (!h) {
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  int rc = read_csv_info(csv_path, h, err, errlen);
  if (rc == HT_OK) {
    plot_job job = {.kind = kind, .csv = csv_path, .h = h};
    s.ctx = &job;
    rc = ht_plot_draw(out_path, &s, err, errlen);
  }
  free(h);
  return rc;
}
