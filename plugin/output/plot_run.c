/* plot_run.c -- the figure of a run (hydrotherm_results.h, ht_plot_run): the
 * panel table, the windows of a logged input, and the gnuplot script that
 * draws a results CSV or a bench log through ht_plot_draw.
 *
 * The CSV is read once: its '#' lines before the column header give the
 * title ('# key: value'), the rows give what the script needs to know (which
 * columns hold a nonzero value, the largest value of each, the time span,
 * e_ss and e_max, the windows of the input columns); gnuplot reads the data
 * itself (every N-th row).
 */
#define _GNU_SOURCE
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "ht_base.h" /* ht_format_error */
#include "hydrotherm/hydrotherm_results.h"

/*------------------------------------------------------------ the table */
/* colours: engine red, radiator blue, fan green, pump purple, heater orange */
static const ht_plot_trace k_temps[] = {
    {.kind = HT_PLOT_ESS, .column = "T_ref_K", .label = "T_{ref} ± e_{ss}", .color = "#b8b8b8"},
    {.kind = HT_PLOT_LINE, .column = "T_ref_K", .label = "Set point T_{ref}", .color = "#000000",
     .width = 1.5, .dashed = 1},
    {.kind = HT_PLOT_LINE, .column = "T_engine_K", .label = "Engine T_e", .color = "#c00000",
     .width = 2},
    {.kind = HT_PLOT_LINE, .column = "T_radiator_K", .label = "Radiator T_r", .color = "#0060c0",
     .width = 2},
};
static const ht_plot_trace k_error[] = {
    {.kind = HT_PLOT_ESS, .column = NULL, .label = "± e_{ss}", .color = "#b8b8b8"},
    {.kind = HT_PLOT_LINE, .column = "e_K", .column_a = "T_engine_K", .column_b = "T_ref_K",
     .label = "e = T_e - T_{ref}", .color = "#c00000", .width = 1.5},
};
static const ht_plot_trace k_speeds[] = {
    {.kind = HT_PLOT_LINE, .column = "fan_rpm", .label = "Fan", .color = "#208020", .width = 1.5},
    {.kind = HT_PLOT_FILL, .column = "fan_rpm_min", .column_b = "fan_rpm_max",
     .label = "Fan range per pulse", .color = "#a0e0a0"},
    {.kind = HT_PLOT_LINE, .column = "pump_rpm", .label = "Pump", .color = "#8040a0", .width = 1.5},
};
static const ht_plot_trace k_valves[] = {
    {.kind = HT_PLOT_LINE, .column = "u_fan_V", .label = "Fan valve u_f", .color = "#208020",
     .width = 1.5},
    {.kind = HT_PLOT_LINE, .column = "u_pump_V", .label = "Pump valve u_p", .color = "#8040a0",
     .width = 1.5},
    {.kind = HT_PLOT_LINE, .column = "duty_fan", .label = "Fan poppet duty", .color = "#208020",
     .width = 1.5, .alt = 1},
    {.kind = HT_PLOT_LINE, .column = "duty_pump", .label = "Pump poppet duty", .color = "#8040a0",
     .width = 1.5, .alt = 1},
    {.kind = HT_PLOT_LINE, .column = "Q_in_W", .label = "Heater Q_{in} (right)", .color = "#e07000",
     .width = 2, .right = 1, .scale = 1e-3},
};
static const ht_plot_trace k_power[] = {
    {.kind = HT_PLOT_LINE, .column = "power_W", .label = "P_{L,f} Q_{L,f} + P_{L,p} Q_{L,p}",
     .color = "#a0a0a0", .width = 1},
    {.kind = HT_PLOT_MEAN, .column = "power_W", .label = "Mean from t = 0",
     .color = "#202020", .width = 2},
};
#define N_OF(a) (int)(sizeof a / sizeof a[0])
static const ht_plot_panel k_panels[] = {
    {.title = "Temperatures", .ylabel = "Temperature [K]", .y2label = "Temperature [°C]",
     .y2_celsius = 1, .ntraces = N_OF(k_temps), .traces = k_temps},
    {.title = "Tracking error", .ylabel = "T_e - T_{ref} [K]", .y_error = 1, .ntraces = N_OF(k_error),
     .traces = k_error},
    {.title = "Actuator speeds", .ylabel = "Speed [rpm]", .y_from_zero = 1,
     .ntraces = N_OF(k_speeds), .traces = k_speeds},
    {.title = "Valve commands and heater power", .ylabel = "Valve command [V]",
     .ylabel_alt = "Poppet duty [-]", .y2label = "Heater power [kW]", .y_from_zero = 1,
     .ntraces = N_OF(k_valves), .traces = k_valves},
    {.title = "Hydraulic power", .ylabel = "Power [W]", .y_from_zero = 1,
     .ntraces = N_OF(k_power), .traces = k_power},
};
#define N_PANELS N_OF(k_panels)

int ht_plot_panel_count(void) { return N_PANELS; }

const ht_plot_panel* ht_plot_panel_at(int i) {
  return i >= 0 && i < N_PANELS ? &k_panels[i] : NULL;
}

/*------------------------------------------------------------ windows */
char* ht_plot_window_label(char* out, size_t n, const char* input, double value, double base) {
  if (!out || n == 0) return out;
  if (!input) input = "?";
  if (strcmp(input, "Q_in_W") == 0)
    snprintf(out, n, "heat %+.3g kW", (value - base) * 1e-3);
  else if (strcmp(input, "v_ram_ms") == 0)
    snprintf(out, n, "ram air %.3g m/s", value);
  else if (strcmp(input, "T_amb_K") == 0 || strcmp(input, "T_ambient_K") == 0)
    snprintf(out, n, "ambient %.4g K", value);
  else
    snprintf(out, n, "%s = %.4g", input, value);
  return out;
}

int ht_plot_windows_of(const char* input, const double* t, const double* v, long n,
                       ht_plot_window* out, int max) {
  if (!t || !v || n <= 0) return 0;
  long k0 = 0;
  while (k0 < n && (isnan(v[k0]) || isnan(t[k0]))) ++k0;
  if (k0 >= n) return 0;
  const double base = v[k0];
  int count = 0;
  double cur = base, t_on = 0.0;
  for (long k = k0 + 1; k <= n; ++k) {
    const int end = k == n;
    if (!end && (isnan(v[k]) || isnan(t[k]))) continue;
    const double x = end ? base : v[k];
    if (x == cur) continue;
    const double tk = end ? t[n - 1] : t[k];
    if (cur != base) { /* a window ends here */
      if (out && count < max) {
        out[count].t_on_s = t_on;
        out[count].t_off_s = tk;
        ht_plot_window_label(out[count].label, sizeof out[count].label, input, cur, base);
      }
      ++count;
    }
    cur = x;
    t_on = tk;
  }
  return count;
}

/*------------------------------------------------------------ the CSV */
#define MAX_COLS 512
#define MAX_META 48
#define MAX_WINDOWS 64

/* The window inputs looked for in a file's columns. */
static const char* const k_inputs[] = {"Q_in_W", "v_ram_ms", "T_amb_K", "T_ambient_K"};
#define N_INPUTS N_OF(k_inputs)

const char* ht_plot_window_input(int i) { return i >= 0 && i < N_INPUTS ? k_inputs[i] : NULL; }

typedef struct run_csv {
  char* header;            /* the column header line (owned)              */
  const char* col[MAX_COLS];
  int ncol;
  char key[MAX_META][64];  /* '# key: value' lines before the header     */
  char val[MAX_META][512];
  int nmeta;
  long rows;               /* data rows                                   */
  double t_first, t_last;
  unsigned char nonzero[MAX_COLS];
  double vmin[MAX_COLS];   /* the smallest and the largest finite value of */
  double vmax[MAX_COLS];   /*   a column                                    */
  double ess, emax;        /* NaN: not known                               */
  ht_plot_window win[MAX_WINDOWS];
  int nwin;
} run_csv;

static int col_of(const run_csv* h, const char* name) {
  for (int i = 0; name && i < h->ncol; ++i)
    if (strcmp(h->col[i], name) == 0) return i;
  return -1;
}

static const char* meta(const run_csv* h, const char* key) {
  for (int i = 0; i < h->nmeta; ++i)
    if (strcasecmp(h->key[i], key) == 0) return h->val[i];
  return NULL;
}

/* A growing array of doubles. */
typedef struct dvec {
  double* v;
  long n, cap;
} dvec;
static int dvec_push(dvec* d, double x) {
  if (d->n == d->cap) {
    const long cap = d->cap ? 2 * d->cap : 4096;
    double* p = realloc(d->v, (size_t)cap * sizeof *p);
    if (!p) return -1;
    d->v = p;
    d->cap = cap;
  }
  d->v[d->n++] = x;
  return 0;
}

void ht_plot_error_stats(const double* t, const double* e, long n, double* ess, double* emax) {
  *ess = *emax = NAN;
  if (n <= 0) return;
  const double tq = t[0] + 0.75 * (t[n - 1] - t[0]);
  int reached = 0;
  double prev = NAN;
  for (long k = 0; k < n; ++k) {
    if (isnan(e[k])) continue;
    if (!reached && (e[k] == 0.0 || (!isnan(prev) && (prev < 0) != (e[k] < 0)))) reached = 1;
    prev = e[k];
    const double a = fabs(e[k]);
    if (reached && !(a <= *emax)) *emax = a;
    if (t[k] >= tq && !(a <= *ess)) *ess = a;
  }
}

/* Reads the file: header, meta lines, the columns' facts, the windows. */
static int read_run_csv(const char* path, run_csv* h, char* err, size_t errlen) {
  char why[1024];
  FILE* f = ht_input_open(path, "a results CSV", HT_INPUT_MAX_CSV, why, sizeof why);
  if (!f) {
    ht_format_error(err, errlen, "cannot read %s", why);
    return HT_EINVAL;
  }
  char* line = NULL;
  size_t cap = 0;
  ssize_t len;
  long lineno = 0;
  h->header = NULL;
  h->nmeta = 0;
  while ((len = getline(&line, &cap, f)) >= 0) {
    ++lineno;
    line[strcspn(line, "\r\n")] = '\0';
    if (line[0] != '#') break;
    /* '# key: value' */
    const char* p = line + 1;
    while (*p == ' ') ++p;
    const char* colon = strstr(p, ": ");
    if (colon && colon > p && h->nmeta < MAX_META) {
      snprintf(h->key[h->nmeta], sizeof h->key[0], "%.*s", (int)(colon - p), p);
      ht_printable(h->val[h->nmeta], sizeof h->val[0], colon + 2);
      ++h->nmeta;
    }
  }
  if (len < 0 || !line[0]) {
    ht_format_error(err, errlen, "'%s' has no column header line (after %ld '#' lines): expected "
                    "a line of column names such as t_s,T_engine_K,...", path, lineno);
    free(line);
    fclose(f);
    return HT_EINVAL;
  }
  h->header = strdup(line);
  if (!h->header) {
    free(line);
    fclose(f);
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  h->ncol = 0;
  for (char* p = h->header; p && h->ncol < MAX_COLS;) {
    h->col[h->ncol++] = p;
    p = strchr(p, ',');
    if (p) *p++ = '\0';
  }
  const int it = col_of(h, "t_s");
  if (it < 0 || col_of(h, "T_engine_K") < 0) {
    ht_format_error(err, errlen,
                    "'%s' line %ld is not a hydrotherm results CSV or bench log header: expected "
                    "columns t_s and T_engine_K",
                    path, lineno);
    free(line);
    fclose(f);
    return HT_EINVAL;
  }
  const int ie = col_of(h, "e_K"), ite = col_of(h, "T_engine_K"), itr = col_of(h, "T_ref_K");
  int iin[N_INPUTS];
  for (int k = 0; k < N_INPUTS; ++k) iin[k] = col_of(h, k_inputs[k]);
  /* the columns the table, the windows and e_ss use: only those are parsed */
  unsigned char need[MAX_COLS] = {0};
  need[it] = need[ite] = 1;
  if (ie >= 0) need[ie] = 1;
  if (itr >= 0) need[itr] = 1;
  for (int k = 0; k < N_INPUTS; ++k)
    if (iin[k] >= 0) need[iin[k]] = 1;
  for (int q = 0; q < N_PANELS; ++q)
    for (int k = 0; k < k_panels[q].ntraces; ++k) {
      const ht_plot_trace* t = &k_panels[q].traces[k];
      const char* cols[3] = {t->column, t->column_a, t->column_b};
      for (int m = 0; m < 3; ++m) {
        const int c = col_of(h, cols[m]);
        if (c >= 0) need[c] = 1;
      }
    }
  for (int i = 0; i < h->ncol; ++i) {
    h->nonzero[i] = 0;
    h->vmin[i] = h->vmax[i] = NAN;
  }
  dvec tv = {0}, ev = {0}, in[N_INPUTS];
  memset(in, 0, sizeof in);
  double* row = malloc((size_t)h->ncol * sizeof *row);
  int rc = row ? HT_OK : HT_ENOMEM;
  h->rows = 0;
  while (rc == HT_OK && (len = getline(&line, &cap, f)) >= 0) {
    ++lineno;
    if (line[0] == '#' || line[0] == '\n' || line[0] == '\r') continue;
    char* p = line;
    for (int i = 0; i < h->ncol; ++i) {
      char* end = p;
      row[i] = NAN;
      if (need[i]) {
        row[i] = strtod(p, &end);
        if (end == p) row[i] = NAN;
      }
      p = strchr(end, ',');
      if (!p) {
        for (int j = i + 1; j < h->ncol; ++j) row[j] = NAN;
        break;
      }
      ++p;
    }
    for (int i = 0; i < h->ncol; ++i)
      if (isfinite(row[i])) {
        if (row[i] != 0.0) h->nonzero[i] = 1;
        if (!(row[i] <= h->vmax[i])) h->vmax[i] = row[i];
        if (!(row[i] >= h->vmin[i])) h->vmin[i] = row[i];
      }
    const double e = ie >= 0 ? row[ie] : itr >= 0 ? row[ite] - row[itr] : NAN;
    if (dvec_push(&tv, row[it]) || dvec_push(&ev, e)) rc = HT_ENOMEM;
    for (int k = 0; k < N_INPUTS && rc == HT_OK; ++k)
      if (iin[k] >= 0 && dvec_push(&in[k], row[iin[k]])) rc = HT_ENOMEM;
    ++h->rows;
  }
  free(line);
  free(row);
  fclose(f);
  if (rc == HT_ENOMEM) ht_format_error(err, errlen, "out of memory reading '%s'", path);
  if (rc == HT_OK && h->rows == 0) {
    ht_format_error(err, errlen, "'%s' has no data rows after its header line", path);
    rc = HT_EINVAL;
  }
  if (rc == HT_OK) {
    h->t_first = tv.v[0];
    h->t_last = tv.v[tv.n - 1];
    ht_plot_error_stats(tv.v, ev.v, ev.n, &h->ess, &h->emax);
    h->nwin = 0;
    for (int k = 0; k < N_INPUTS; ++k)
      if (iin[k] >= 0) {
        const int m = ht_plot_windows_of(k_inputs[k], tv.v, in[k].v, in[k].n, h->win + h->nwin,
                                         MAX_WINDOWS - h->nwin);
        h->nwin += m < MAX_WINDOWS - h->nwin ? m : MAX_WINDOWS - h->nwin;
      }
  }
  free(tv.v);
  free(ev.v);
  for (int k = 0; k < N_INPUTS; ++k) free(in[k].v);
  return rc;
}

/*------------------------------------------------------------ the script */
typedef struct run_job {
  const run_csv* h;
  const char* csv;
  const ht_plot_info* info;
} run_job;

/* Whether trace t can be drawn from the file's columns. */
static int trace_ok(const run_csv* h, const ht_plot_trace* t) {
  switch (t->kind) {
    case HT_PLOT_FILL:
      return col_of(h, t->column) >= 0 && col_of(h, t->column_b) >= 0;
    case HT_PLOT_ESS:
      return !isnan(h->ess) && (!t->column || col_of(h, t->column) >= 0);
    case HT_PLOT_LINE:
      return col_of(h, t->column) >= 0 ||
             (t->column_a && col_of(h, t->column_a) >= 0 && col_of(h, t->column_b) >= 0);
    default:
      return col_of(h, t->column) >= 0;
  }
}

/* The panel's alternative traces are drawn (one of their columns nonzero). */
static int use_alt(const run_csv* h, const ht_plot_panel* p) {
  for (int i = 0; i < p->ntraces; ++i) {
    const int c = col_of(h, p->traces[i].column);
    if (p->traces[i].alt && c >= 0 && h->nonzero[c]) return 1;
  }
  return 0;
}

static int drawn(const run_csv* h, const ht_plot_panel* p, int alt, const ht_plot_trace* t) {
  if (!trace_ok(h, t)) return 0;
  return t->right || t->alt == alt;
}

/* Columns are read by number: gnuplot evaluates a column given by its name
 * ('NAME' or column('NAME')) at every row it reads, as it does an
 * expression, and each evaluation costs it two signal-handler system calls
 * (SIGFPE set and reset); for Test 1's 50 000 points a trace these were most
 * of the plot's CPU time.  A column's value in an expression: $K (K: its
 * number, 1-based), times scale. */
static void col_value(FILE* g, const run_csv* h, const char* name, double scale) {
  const int k = col_of(h, name) + 1;
  if (scale != 0.0 && scale != 1.0)
    fprintf(g, "($%d * %.17g)", k, scale);
  else
    fprintf(g, "$%d", k);
}

/* A column of a `using` list: its number when unscaled (nothing to
 * evaluate), else its value. */
static void col_spec(FILE* g, const run_csv* h, const char* name, double scale) {
  if (scale != 0.0 && scale != 1.0)
    col_value(g, h, name, scale);
  else
    fprintf(g, "%d", col_of(h, name) + 1);
}

/* The range of the values the panel's drawn traces on one side reach
 * (scaled; an e_ss band with its width); NaN when none is known. */
static void side_range(const run_csv* h, const ht_plot_panel* p, int alt, int right, double* lo,
                       double* hi) {
  *lo = *hi = NAN;
  for (int i = 0; i < p->ntraces; ++i) {
    const ht_plot_trace* t = &p->traces[i];
    if (!drawn(h, p, alt, t) || t->right != right) continue;
    const double sc = t->scale != 0.0 ? t->scale : 1.0;
    const double pad = t->kind == HT_PLOT_ESS ? h->ess : 0.0;
    const char* cols[2] = {t->column, t->kind == HT_PLOT_FILL ? t->column_b : NULL};
    for (int k = 0; k < 2; ++k) {
      const int c = col_of(h, cols[k]);
      double a = 0.0, b = 0.0; /* an e_ss band around 0 */
      if (c >= 0) {
        a = h->vmin[c] * sc;
        b = h->vmax[c] * sc;
      } else if (!(t->kind == HT_PLOT_ESS && k == 0 && !t->column)) {
        continue;
      }
      if (isnan(a) || isnan(b)) continue;
      if (!(a - pad >= *lo)) *lo = a - pad;
      if (!(b + pad <= *hi)) *hi = b + pad;
    }
  }
}

static void write_trace(FILE* g, const run_csv* h, const ht_plot_trace* t) {
  const double sc = t->scale != 0.0 ? t->scale : 1.0;
  if (t->kind == HT_PLOT_ESS && !t->column) {
    /* a band of constant width across the time axis: two points of the
     * sampled x range (set samples 2), not an evaluation at every row */
    fprintf(g, "'+' using 1:(-ess):(ess) with filledcurves fc rgb '%s' fs transparent solid 0.6 "
               "noborder title ", t->color);
    char lab[128];
    snprintf(lab, sizeof lab, "%s = %.3g K", t->label, h->ess);
    ht_quote_gnuplot(g, lab);
    return;
  }
  fputs("data every N using ", g);
  col_spec(g, h, "t_s", 1.0);
  fputc(':', g);
  switch (t->kind) {
    case HT_PLOT_FILL:
      col_spec(g, h, t->column, sc);
      fputc(':', g);
      col_spec(g, h, t->column_b, sc);
      fprintf(g, " with filledcurves fc rgb '%s' fs transparent solid 0.45 noborder", t->color);
      break;
    case HT_PLOT_ESS:
      if (t->column) {
        fputs("(", g);
        col_value(g, h, t->column, sc);
        fputs(" - ess):(", g);
        col_value(g, h, t->column, sc);
        fputs(" + ess)", g);
      } else {
        fputs("(-ess):(ess)", g);
      }
      fprintf(g, " with filledcurves fc rgb '%s' fs transparent solid 0.6 noborder", t->color);
      break;
    case HT_PLOT_MEAN:
      fputs("(msum = msum + ", g);
      col_value(g, h, t->column, sc);
      fprintf(g, ", mn = mn + 1, msum / mn) with lines lw %g lc rgb '%s'", t->width, t->color);
      break;
    default:
      if (col_of(h, t->column) >= 0) {
        col_spec(g, h, t->column, sc);
      } else {
        fputs("(", g);
        col_value(g, h, t->column_a, sc);
        fputs(" - ", g);
        col_value(g, h, t->column_b, sc);
        fputs(")", g);
      }
      fprintf(g, " with lines lw %g lc rgb '%s'%s", t->width, t->color, t->dashed ? " dt 2" : "");
  }
  if (t->right) fputs(" axes x1y2", g);
  fputs(" title ", g);
  if (t->kind == HT_PLOT_ESS) {
    char lab[128];
    snprintf(lab, sizeof lab, "%s = %.3g K", t->label, h->ess);
    ht_quote_gnuplot(g, lab);
  } else {
    ht_quote_gnuplot(g, t->label);
  }
}

/* The title's two lines: the scenario, the parameter set. */
static void title_lines(const run_job* j, char* t1, size_t n1, char* t2, size_t n2) {
  const run_csv* h = j->h;
  const char* sc = meta(h, "scenario");
  const char* desc = meta(h, "description");
  char name[400], d[400];
  if (!desc && j->info && j->info->description) {
    ht_printable(d, sizeof d, j->info->description);
    desc = d;
  }
  if (sc) {
    snprintf(name, sizeof name, "%s", sc);
  } else if (j->info && j->info->scenario && j->info->scenario[0]) {
    ht_printable(name, sizeof name, j->info->scenario);
  } else {
    const char* b = strrchr(j->csv, '/');
    ht_printable(name, sizeof name, b ? b + 1 : j->csv);
    desc = NULL;
  }
  snprintf(t1, n1, "%s%s%s", name, desc && desc[0] ? ": " : "", desc && desc[0] ? desc : "");
  const char* par = meta(h, "parameter set");
  if (!par) par = meta(h, "params");
  const char* ov = meta(h, "overlay");
  const char* set = meta(h, "set");
  if (!set) set = meta(h, "--set");
  t2[0] = '\0';
  if (par)
    snprintf(t2, n2, "parameter set: %s", par);
  else if (ov || set)
    snprintf(t2, n2, "parameter set: %s%s%s%s", ov ? "--params " : "", ov ? ov : "",
             ov && set ? " + " : "", set ? set : "");
  else if (j->info && j->info->params && j->info->params[0]) {
    char p[512];
    ht_printable(p, sizeof p, j->info->params);
    snprintf(t2, n2, "parameter set: %s", p);
  }
}

/* The screen geometry of a stacked column of panels. */
#define TOP_RESERVED 0.058
#define BOTTOM_RESERVED 0.045
#define PANEL_TITLE 0.024
#define PANEL_TICS 0.02
#define KEY_STRIP HT_PLOT_STRIP_ABOVE
#define KEY_STRIP_TOP HT_PLOT_FROM_ZERO_TOP

static int run_body(FILE* g, const char* data, void* ctx, char* err, size_t errlen) {
  (void)err;
  (void)errlen;
  const run_job* j = ctx;
  const run_csv* h = j->h;
  const long every = h->rows > 60000 ? (h->rows + 59999) / 60000 : 1;
  /* the first row names the columns (read by number, as gnuplot counts
   * `every` from the row after it) */
  fputs("set encoding utf8\nset datafile separator comma\nset datafile columnheaders\ndata = ", g);
  ht_quote_gnuplot(g, data);
  fprintf(g, "\n# every N-th row (%ld rows in the file)\nN = %ld\n", h->rows, every);
  fprintf(g, "ess = %.10g  # e_ss: the largest |T_e - T_ref| over the last quarter\n",
          isnan(h->ess) ? 0.0 : h->ess);

  /* the panels the file's columns can draw */
  int panel[N_PANELS], alt[N_PANELS], np = 0;
  for (int i = 0; i < N_PANELS; ++i) {
    const ht_plot_panel* p = &k_panels[i];
    const int a = use_alt(h, p);
    int any = 0;
    for (int k = 0; k < p->ntraces; ++k) any |= drawn(h, p, a, &p->traces[k]);
    if (any) {
      panel[np] = i;
      alt[np++] = a;
    }
  }
  /* the columns the traces read, by number: named here for whoever edits */
  fputs("# the columns the panels read, by number ($K in an expression):\n", g);
  {
    unsigned char named[MAX_COLS] = {0};
    const int ct = col_of(h, "t_s");
    if (ct >= 0) named[ct] = 1;
    for (int q = 0; q < np; ++q) {
      const ht_plot_panel* p = &k_panels[panel[q]];
      for (int k = 0; k < p->ntraces; ++k) {
        const ht_plot_trace* t = &p->traces[k];
        if (!drawn(h, p, alt[q], t)) continue;
        const char* c[3] = {t->column, t->column_a, t->column_b};
        for (int m = 0; m < 3; ++m)
          if (col_of(h, c[m]) >= 0) named[col_of(h, c[m])] = 1;
      }
    }
    for (int c = 0; c < h->ncol && c < MAX_COLS; ++c) {
      if (!named[c]) continue;
      char name[256];
      ht_printable(name, sizeof name, h->col[c]);
      fprintf(g, "#   %d %s\n", c + 1, name);
    }
  }
  char t1[1024], t2[1024];
  title_lines(j, t1, sizeof t1, t2, sizeof t2);
  fputs("set samples 2  # the pseudo-file '+' of a constant band: its two ends\n", g);
  fputs("set grid\nset key inside box opaque reverse Left samplen 2 spacing 1.1 width 1 "
        "horizontal maxrows 1 font ',9'\nset tics front\nset ytics nomirror\n",
        g);
  fprintf(g, "set xrange [%.10g:%.10g]\n", h->t_first, h->t_last > h->t_first ? h->t_last
                                                                              : h->t_first + 1);
  fputs("set lmargin at screen 0.075\nset rmargin at screen 0.925\n", g);

  /* the windows: shaded behind every panel */
  const ht_plot_window* win = h->win;
  int nwin = h->nwin;
  if (j->info && j->info->have_windows) {
    win = j->info->windows;
    nwin = j->info->windows ? j->info->nwindows : 0;
  }
  fputs("\n# disturbance windows, shaded across all panels\n", g);
  for (int w = 0; w < nwin; ++w)
    fprintf(g, "set object %d rect from %.10g, graph 0 to %.10g, graph 1 behind "
               "fc rgb '#f3c87a' fs solid 0.35 noborder\n",
            w + 1, win[w].t_on_s, win[w].t_off_s);

  fputs("set multiplot\n", g);
  const double slot = (1.0 - TOP_RESERVED - BOTTOM_RESERVED) / np;
  for (int q = 0; q < np; ++q) {
    const ht_plot_panel* p = &k_panels[panel[q]];
    const int a = alt[q];
    const double top = 1.0 - TOP_RESERVED - q * slot;
    fprintf(g, "\n# (%c) %s\nset tmargin at screen %.4f\nset bmargin at screen %.4f\n", 'a' + q,
            p->title, top - PANEL_TITLE, top - slot + PANEL_TICS);
    fputs("set title ", g);
    ht_quote_gnuplot(g, p->title);
    fputs(" offset 0,-0.6 font ',11'\nset ylabel ", g);
    ht_quote_gnuplot(g, a && p->ylabel_alt ? p->ylabel_alt : p->ylabel);
    fputc('\n', g);
    fputs(q == np - 1 ? "set xlabel 'Time [s]'\n" : "unset xlabel\n", g);
    if (q == 0) {
      fputs("set label 101 ", g);
      ht_quote_gnuplot(g, t1);
      fputs(" at screen 0.5, screen 0.988 center font ',13' noenhanced\n", g);
      if (t2[0]) {
        fputs("set label 102 ", g);
        ht_quote_gnuplot(g, t2);
        fputs(" at screen 0.5, screen 0.97 center font ',10' noenhanced\n", g);
      }
      for (int w = 0; w < nwin; ++w) {
        fprintf(g, "set label %d ", 200 + w);
        ht_quote_gnuplot(g, win[w].label);
        fprintf(g, " at %.10g, graph 0.94 left offset 0.5,0 front font ',9' noenhanced\n",
                win[w].t_on_s);
      }
    } else if (q == 1) {
      fputs("unset label\n", g);
    }
    /* the left axis, with a strip free of data for the legend: at the top
     * of an axis from 0, at the bottom of the others */
    double lo, hi;
    side_range(h, p, a, 0, &lo, &hi);
    if (p->y_from_zero) {
      if (isfinite(hi) && hi > 0)
        fprintf(g, "set yrange [0:%.6g]\n", KEY_STRIP_TOP * hi);
      else
        fputs("set yrange [0:*]\n", g);
    } else if (p->y_error && isfinite(h->emax)) {
      /* the tracking error: e_max and e_ss in view, the warm-up off scale */
      double m = h->emax;
      if (isfinite(h->ess) && h->ess > m) m = h->ess;
      if (m < 0.1) m = 0.1;
      fprintf(g, "set yrange [%.6g:%.6g]\n", -(1.0 + HT_PLOT_STRIP_BELOW) * m, (1.0 + KEY_STRIP) * m);
    } else if (isfinite(lo) && isfinite(hi) && hi > lo) {
      const double span = hi - lo;
      fprintf(g, "set yrange [%.6g:%.6g]\n", lo - HT_PLOT_STRIP_BELOW * span, hi + KEY_STRIP * span);
    } else {
      fputs("set yrange [*:*]\n", g);
    }
    /* the right axis */
    if (p->y2_celsius) {
      fputs("set y2label ", g);
      ht_quote_gnuplot(g, p->y2label);
      fputs("\nset y2tics 5\nset link y2 via y - 273.15 inverse y + 273.15\n", g);
    } else if (p->y2label) {
      double m, ignored;
      side_range(h, p, a, 1, &ignored, &m);
      fputs("set y2label ", g);
      ht_quote_gnuplot(g, p->y2label);
      fputs("\nunset link y2\nset y2tics\n", g);
      if (isfinite(m) && m > 0)
        fprintf(g, "set y2range [0:%.6g]\n", KEY_STRIP_TOP * m);
      else
        fputs("set y2range [0:*]\n", g);
    } else {
      fputs("unset link y2\nunset y2tics\nunset y2label\n", g);
    }
    fprintf(g, "set key %s\nmsum = 0; mn = 0\nplot ", p->y_from_zero ? "top right" : "bottom right");
    int first = 1;
    for (int k = 0; k < p->ntraces; ++k) {
      const ht_plot_trace* t = &p->traces[k];
      if (!drawn(h, p, a, t)) continue;
      if (!first) fputs(", \\\n     ", g);
      write_trace(g, h, t);
      first = 0;
    }
    if (p->y_error)
      fputs(", \\\n     0 with lines lc rgb 'black' lw 0.5 notitle", g);
    fputc('\n', g);
  }
  fputs("unset multiplot\n", g);
  return HT_OK;
}

int ht_plot_run(const char* csv_path, const char* out_path, const ht_plot_info* info, char* err,
                size_t errlen) {
  if (err && errlen) err[0] = '\0';
  if (!csv_path || !out_path) {
    ht_format_error(err, errlen, "plot: expected a CSV and an output path");
    return HT_EINVAL;
  }
  run_job job = {.csv = csv_path, .info = info};
  ht_plot_script s = {
      .csv = csv_path,
      .terminal = {"pngcairo size 1300,1500 enhanced font ',10'",
                   "svg size 1300,1500 dynamic enhanced font 'sans,10'",
                   "pdfcairo size 9in,10.4in enhanced font ',9'"},
      .about = "The panels of a run (ht_plot_panel_at): temperatures (K, degrees C on the right),\n"
               "tracking error, speeds, valve commands or poppet duties and the heater power,\n"
               "hydraulic power; the disturbance windows shaded (Frick 2007, Figures 4.10, 4.13).",
      .body = run_body,
      .ctx = &job};
  /* a bad figure name is refused before the CSV is read */
  const char* dot = strrchr(out_path, '.');
  const char* slash = strrchr(out_path, '/');
  if (!dot || (slash && dot < slash) ||
      (strcasecmp(dot, ".png") && strcasecmp(dot, ".svg") && strcasecmp(dot, ".pdf")))
    return ht_plot_draw(out_path, &s, err, errlen);
  run_csv* h = calloc(1, sizeof *h);
  if (!h) {
    ht_format_error(err, errlen, "out of memory");
    return HT_ENOMEM;
  }
  int rc = read_run_csv(csv_path, h, err, errlen);
  if (rc == HT_OK) {
    job.h = h;
    rc = ht_plot_draw(out_path, &s, err, errlen);
  }
  free(h->header);
  free(h);
  return rc;
}
