/* cli_linearize.c -- `hydrotherm linearize`: the state-space model of the
 * scenario's plant at an operating point (hydrotherm_linear.h), as text or
 * JSON; and the operating-point helper `bode` shares.
 *
 * Operating point: --at-time S runs the scenario as it is (its controller, its
 * schedules) to S and linearizes the plant there at the commands held then;
 * --steady runs it open loop (control = 1: the scenario's fixed commands
 * u_fan0_V, u_pump0_V and its input schedules) until the plant is at rest
 * (ht_world_run_to_rest: the integrator to rest, not a nonlinear solver).
 * Default: --at-time 0 (the scenario's initial state).
 */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "cli.h"
#include "cli_lin.h"
#include "hydrotherm/hydrotherm_control.h"
#include "hydrotherm/hydrotherm_linear.h"

#define LIN_MAX_NAMES 64

/* Splits a comma-separated list into names (pointers into buf). */
static int split_list(const char* opt, const char* text, char* buf, size_t len, const char** v) {
  if (strlen(text) >= len) {
    cli_error("%s: list too long", opt);
    return -1;
  }
  strcpy(buf, text);
  int n = 0;
  for (char* p = strtok(buf, ","); p; p = strtok(NULL, ",")) {
    if (n >= LIN_MAX_NAMES) {
      cli_error("%s: more than %d names", opt, LIN_MAX_NAMES);
      return -1;
    }
    v[n++] = p;
  }
  if (n == 0) cli_error("%s '%s': expected names separated by commas", opt, text);
  return n > 0 ? n : -1;
}

int cli_lin_load(const cli_lin_spec* s, ht_config** out) {
  *out = NULL;
  ht_config* c = ht_config_create();
  char err[1024] = "";
  if (!c) {
    cli_error("out of memory");
    return CLI_FAILED;
  }
  if (s->yaml_path && ht_config_load_yaml(c, s->yaml_path, err, sizeof err) != HT_OK) {
    cli_error("%s", err);
    ht_config_free(&c);
    return CLI_BADINPUT;
  }
  if (s->params_path && ht_config_load_params(c, s->params_path, err, sizeof err) != HT_OK) {
    cli_error("--params: %s", err);
    ht_config_free(&c);
    return CLI_BADINPUT;
  }
  if (s->steady && ht_config_set(c, "control", 1.0, err, sizeof err) != HT_OK) {
    cli_error("control = 1: %s", err);
    ht_config_free(&c);
    return CLI_FAILED;
  }
  for (int i = 0; i < s->nsets; ++i)
    if (ht_config_set_arg(c, s->sets[i], err, sizeof err) != HT_OK) {
      cli_error("--set %s: %s", s->sets[i], err);
      ht_config_free(&c);
      return CLI_BADINPUT;
    }
  /* the operating point lies on the scenario's run: 0 <= S <= duration_s */
  double dur = 0;
  ht_config_get(c, "duration_s", &dur);
  if (s->have_at_time && !(s->at_time_s >= 0 && s->at_time_s <= dur)) {
    cli_error("--at-time %g: expected a time of the scenario's run, 0 <= S <= duration_s = %g s",
              s->at_time_s, dur);
    ht_config_free(&c);
    return CLI_BADINPUT;
  }
  *out = c;
  return CLI_OK;
}

/* The run to the operating point stops at an interrupt. */
static int lin_sample(ht_world* w, void* user) {
  (void)w;
  (void)user;
  return cli_interrupted();
}

int cli_lin_run(const cli_lin_spec* s, ht_config** cp, ht_linear* L) {
  ht_config* c = *cp;
  *cp = NULL;
  char err[1024] = "";
  ht_run_options o;
  (void)ht_run_options_of(c, NULL, &o, err, sizeof err); /* the scenario's keys */
  ht_world* w = ht_world_create();
  if (!w) {
    ht_config_free(&c);
    cli_error("out of memory");
    return CLI_FAILED;
  }
  const char* where = s->yaml_path ? s->yaml_path : HT_BUILTIN_SCENARIO;
  /* the scenario's law runs the plant to the operating point (designed on
   * the design options' configuration, if any) */
  ht_config* dc = NULL;
  if (cli_design_config(s->yaml_path, &s->design, &dc) != CLI_OK) {
    ht_config_free(&c);
    ht_world_free(&w);
    return CLI_BADINPUT;
  }
  const ht_design_options dopt = {.stop = cli_stop, .user = NULL, .design = dc};
  char berr[512] = "";
  int rc = ht_scenario_build(w, c, NULL, &dopt, berr, sizeof berr);
  ht_config_free(&c);
  ht_config_free(&dc);
  if (rc == HT_OK) rc = ht_world_init(w, &o);
  if (rc != HT_OK) {
    cli_error("%s: %s (%s)", where, berr[0] ? berr : ht_world_errmsg(w), ht_code_name(rc));
    ht_world_free(&w);
    return rc == HT_EINVAL ? CLI_BADINPUT : CLI_FAILED;
  }
  if (s->steady) {
    double t = 0;
    rc = ht_world_run_to_rest_stop(w, s->t_max_s, cli_stop, NULL, &t);
    if (rc != HT_OK && cli_interrupted()) {
      cli_error("%s: interrupted%s at t = %g s on the way to rest: nothing linearized", where,
                cli_signal_name(), t);
      ht_world_free(&w);
      return CLI_FAILED;
    }
    if (rc != HT_OK) {
      char moving[256] = "";
      const char* why = rc == HT_ESOLVER && ht_world_unrest(w, moving, sizeof moving) == 1
                            ? moving : ht_world_errmsg(w);
      cli_error("%s: the plant did not come to rest within %g s with the fixed commands "
                "u_fan0_V, u_pump0_V (--t-max, --set)%s%s", where, s->t_max_s, why[0] ? ": " : "", why);
      ht_world_free(&w);
      return CLI_FAILED;
    }
  } else if (s->at_time_s > 0) {
    rc = ht_world_run(w, s->at_time_s, lin_sample, NULL);
    if (rc == HT_OK && cli_interrupted()) {
      cli_error("%s: interrupted%s at t = %g s on the way to --at-time %g s: nothing linearized",
                where, cli_signal_name(), ht_world_time(w), s->at_time_s);
      ht_world_free(&w);
      return CLI_FAILED;
    }
    if (rc != HT_OK) {
      cli_error("%s: run to %g s failed: %s (%s)", where, s->at_time_s, ht_world_errmsg(w),
                ht_code_name(rc));
      ht_world_free(&w);
      return CLI_FAILED;
    }
  }
  err[0] = '\0';
  rc = ht_linearize(w, s->inputs, s->ninputs, s->outputs, s->noutputs, L, err, sizeof err);
  ht_world_free(&w);
  if (rc != HT_OK) {
    cli_error("linearize: %s", err[0] ? err : ht_code_name(rc));
    return rc == HT_ENOTFOUND || rc == HT_EINVAL ? CLI_BADINPUT : CLI_FAILED;
  }
  return CLI_OK;
}

int cli_lin_point(const cli_lin_spec* s, ht_linear* L) {
  ht_config* c = NULL;
  const int st = cli_lin_load(s, &c);
  return st != CLI_OK ? st : cli_lin_run(s, &c, L);
}

void cli_lin_finish(cli_lin_spec* s) {
  s->have_at_time = !isnan(s->at_time_s);
  if (!s->have_at_time) s->at_time_s = 0.0;
}

static void json_matrix(FILE* f, const double* a, int rows, int cols) {
  fputc('[', f);
  for (int i = 0; i < rows; ++i) {
    fputs(i ? ",\n    " : "\n    ", f);
    ht_json_array(f, a + (size_t)i * (size_t)cols, cols);
  }
  fputs(rows ? "\n  ]" : "]", f);
}

static void json_names(FILE* f, char* const* names, const char* const* units, const double* val,
                       int n) {
  fputc('[', f);
  for (int i = 0; i < n; ++i) {
    fputs(i ? ",\n    {\"name\": " : "\n    {\"name\": ", f);
    ht_json_string(f, names[i]);
    fputs(", \"unit\": ", f);
    ht_json_string(f, units[i]);
    fputs(", \"value\": ", f);
    ht_json_number(f, val[i]);
    fputc('}', f);
  }
  fputs(n ? "\n  ]" : "]", f);
}

static void write_json(FILE* f, const ht_linear* L, const cli_lin_spec* s) {
  fputs("{\n  \"A\": ", f);
  json_matrix(f, L->A, L->nx, L->nx);
  fputs(",\n  \"B\": ", f);
  json_matrix(f, L->B, L->nx, L->nu);
  fputs(",\n  \"C\": ", f);
  json_matrix(f, L->C, L->ny, L->nx);
  fputs(",\n  \"D\": ", f);
  json_matrix(f, L->D, L->ny, L->nu);
  fputs(",\n  \"states\": ", f);
  json_names(f, L->states, L->state_units, L->x0, L->nx);
  fputs(",\n  \"inputs\": ", f);
  json_names(f, L->inputs, L->input_units, L->u0, L->nu);
  fputs(",\n  \"outputs\": ", f);
  json_names(f, L->outputs, (const char* const*)L->output_units, L->y0, L->ny);
  fputs(",\n  \"eigenvalues\": [", f);
  for (int k = 0; k < L->nx; ++k) {
    fputs(k ? ",\n    {\"re\": " : "\n    {\"re\": ", f);
    ht_json_number(f, L->eig_re[k]);
    fputs(", \"im\": ", f);
    ht_json_number(f, L->eig_im[k]);
    fputs(", \"state\": ", f);
    ht_json_string(f, L->states[L->eig_state[k]]);
    fputs(", \"time_constant_s\": ", f);
    ht_json_number(f, L->eig_re[k] != 0.0 ? -1.0 / L->eig_re[k] : INFINITY);
    fputc('}', f);
  }
  fputs(L->nx ? "\n  ],\n" : "],\n", f);
  fputs("  \"operating_point\": {\"t_s\": ", f);
  ht_json_number(f, L->t_s);
  fprintf(f, ", \"method\": \"%s\", \"max_rel_rate_per_s\": ",
          s->steady ? "integrated to rest, open loop (control=1)" : "state of the run at t_s");
  double r = 0;
  for (int i = 0; i < L->nx; ++i)
    r = fmax(r, fabs(L->xdot0[i]) / fmax(fabs(L->x0[i]), L->hstep[i] / 1e-5));
  ht_json_number(f, r);
  fprintf(f, ", \"angles_dropped\": %d}\n}\n", L->dropped);
}

static void write_text(FILE* f, const ht_linear* L, const cli_lin_spec* s) {
  fprintf(f, "operating point: t = %g s (%s); %d states (%d entering nothing dropped: rotor angles, energy integrals), %d inputs, %d outputs\n",
          L->t_s, s->steady ? "integrated to rest, open loop" : "state of the run", L->nx,
          L->dropped, L->nu, L->ny);
  fprintf(f, "%-4s %-44s %-6s %14s\n", "", "state", "unit", "value");
  for (int i = 0; i < L->nx; ++i)
    fprintf(f, "x%-3d %-44s %-6s %14.6g\n", i, L->states[i], L->state_units[i], L->x0[i]);
  for (int k = 0; k < L->nu; ++k)
    fprintf(f, "u%-3d %-44s %-6s %14.6g\n", k, L->inputs[k], L->input_units[k], L->u0[k]);
  for (int k = 0; k < L->ny; ++k)
    fprintf(f, "y%-3d %-44s %-6s %14.6g\n", k, L->outputs[k], L->output_units[k], L->y0[k]);
  fprintf(f, "eigenvalues:\n%14s %14s %14s  %s\n", "re [1/s]", "im [rad/s]", "tau [s]", "state");
  for (int k = 0; k < L->nx; ++k)
    fprintf(f, "%14.6g %14.6g %14.6g  %s\n", L->eig_re[k], L->eig_im[k],
            L->eig_re[k] != 0.0 ? -1.0 / L->eig_re[k] : INFINITY, L->states[L->eig_state[k]]);
}

static const char k_lin_about[] =
    "The linear model dx/dt = A x + B u, y = C x + D u of the scenario's plant (no\n"
    "controller) at an operating point, by central differences of the right-hand\n"
    "side the integrator calls (step per state: 1e-5 of its magnitude, at least a\n"
    "floor of its kind), with its eigenvalues, time constants and the state each\n"
    "belongs to most.  States that enter nothing (rotor angles,\n"
    "energy integrals) are dropped.\n";
static const char k_lin_epilog[] =
    "examples:\n"
    "  hydrotherm linearize examples/thesis/test01.yaml --at-time 1500 --out lin.json\n"
    "\n"
    "exit status: 0 ok; 1 the run failed or did not come to rest; 2 bad input.\n";

int cmd_linearize(int argc, char** argv) {
  cli_lin_spec s = {.t_max_s = 20000.0, .at_time_s = NAN};
  char bin[1024], bout[4096];
  const char* out = NULL;
  const char* inputs = NULL;
  const char* outputs = NULL;
  int status = CLI_OK, mat = 0, npos = 0;
  cli_scenario_opts so = {0};
  const cli_opt opts[] = {
      CLI_LIN_POINT_OPTS(&s),
      {.name = "--inputs", .kind = CLI_STR, .target = &inputs, .arg = "LIST",
       .help = "of u_fan_V,u_pump_V,Q_in_W,v_ram_ms,T_amb_K (default: the first 4)"},
      {.name = "--outputs", .kind = CLI_STR, .target = &outputs, .arg = "LIST",
       .help = "signal names (default: T_engine_K,T_radiator_K,fan_rpm,pump_rpm)"},
      CLI_SCENARIO_OPTS(&so),
      CLI_DESIGN_OPTS(&s.design),
      {.name = "--out", .kind = CLI_STR, .target = &out, .arg = "FILE",
       .help = "FILE.json: the model as JSON (keys A, B, C, D row-major, states, inputs, outputs, "
               "eigenvalues, operating_point); FILE.mat: as MAT v5: A, B, C, D, x0, u0, y0, t_s, "
               "eigenvalues (re, im, tau, 1-based state), states, inputs, outputs (cells)"},
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "linearize",
                          .usage = "hydrotherm linearize [FILE.yaml] [OPTIONS]",
                          .about = k_lin_about,
                          .tables = tables,
                          CLI_SCENARIO_POS(&s.yaml_path, &npos),
                          .epilog = k_lin_epilog};
  status = cli_opts_parse(&set, argc, argv);
  s.sets = so.sets.v;
  s.nsets = so.sets.n;
  s.params_path = so.params;
  cli_lin_finish(&s);
  if (status == CLI_OK && inputs &&
      (s.ninputs = split_list("--inputs", inputs, bin, sizeof bin, s.inputs)) < 0)
    status = CLI_BADINPUT;
  if (status == CLI_OK && outputs &&
      (s.noutputs = split_list("--outputs", outputs, bout, sizeof bout, s.outputs)) < 0)
    status = CLI_BADINPUT;
  if (status != CLI_OK) return cli_opts_end(status, &so.sets, &s.design.sets);
  if (status == CLI_OK && s.steady && s.have_at_time) {
    cli_error("linearize: give --at-time or --steady, not both");
    status = CLI_BADINPUT;
  }
  /* the scenario first (its files are inputs of the run), then the output
   * against them, then the run */
  ht_config* c = NULL;
  if (status == CLI_OK) status = cli_lin_load(&s, &c);
  if (status == CLI_OK && out) {
    mat = ht_path_has_ext(out, "mat");
    if (mat && !ht_results_have_mat()) {
      cli_error("--out '%s': this build has no MAT-file support (libmatio); write a .json", out);
      status = CLI_BADINPUT;
    }
  }
  cli_file cf = {0};
  if (status == CLI_OK && out && mat) {
    char err[1024];
    if (ht_outfile_check(out, "--out", "mat", 0, err, sizeof err) != HT_OK) {
      cli_error("%s", err);
      status = CLI_BADINPUT;
    }
  }
  if (status == CLI_OK && out && !mat && cli_file_open_as(&cf, out, "--out", "json mat"))
    status = CLI_BADINPUT;
  if (status != CLI_OK) {
    ht_config_free(&c);
    cli_list_free(&so.sets), cli_list_free(&s.design.sets);
    return status;
  }
  ht_linear L;
  status = cli_lin_run(&s, &c, &L);
  cli_list_free(&so.sets), cli_list_free(&s.design.sets);
  if (status != CLI_OK) {
    if (cf.f) cli_file_abort(&cf);
    return status;
  }
  write_text(stdout, &L, &s);
  if (mat) {
    char err[512];
    if (ht_linear_write_mat(&L, out, err, sizeof err) != HT_OK) {
      cli_error("%s", err);
      status = CLI_FAILED;
    } else {
      printf("wrote %s\n", out);
    }
  }
  if (cf.f) {
    write_json(cf.f, &L, &s);
    if (cli_file_commit(&cf)) status = CLI_FAILED;
    else printf("wrote %s\n", out);
  }
  ht_linear_free(&L);
  return status;
}
