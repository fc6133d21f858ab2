/* cli_radiator.c -- 'hydrotherm radiator': coolant outlet temperature of the
 * thesis radiator against air speed (Frick 2007, Figure 4.5) by the e-NTU or
 * Nusselt method, or the coolant temperature along the tubes (Figure 4.6).
 * Uses only the public API (hydrotherm_radiator.h).
 */
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

int cli_radiator(int argc, char** argv);

#define RAD_MAX_SPEEDS 100000
#define RAD_MAX_PROFILE 10001

static const char k_rad_about[] =
    "Steady heat exchange of the thesis radiator (Table 4.1) at a range of air\n"
    "speeds: coolant and air outlet temperatures and heat flow (Figure 4.5), or\n"
    "with --profile the mean coolant temperature along the tubes (Figure 4.6).\n";
static const char k_rad_epilog[] =
    "examples:\n"
    "  hydrotherm radiator --method nusselt --air-speed 0:0.5:4 --json\n"
    "\n"
    "exit status: 0 success; 1 a point could not be solved; 2 bad input.\n";

static int parse_number(const char* opt, const char* text, double* out) {
  char* end = NULL;
  errno = 0;
  const double v = strtod(text, &end);
  if (end == text || *end != '\0' || errno == ERANGE || !isfinite(v)) {
    cli_error("radiator: %s '%s': expected a number", opt, text);
    return -1;
  }
  *out = v;
  return 0;
}

/* "A" or "A:S:B" (start:step:stop, stop included) -> start, step, count. */
static int parse_range(const char* text, double* a, double* s, long* count) {
  const char* c1 = strchr(text, ':');
  if (!c1) {
    if (parse_number("--air-speed", text, a) != 0) return -1;
    *s = 0.0;
    *count = 1;
  } else {
    const char* c2 = strchr(c1 + 1, ':');
    char buf[3][64];
    const size_t n0 = (size_t)(c1 - text);
    const size_t n1 = c2 ? (size_t)(c2 - c1 - 1) : 0;
    if (!c2 || strchr(c2 + 1, ':') || n0 >= sizeof buf[0] || n1 >= sizeof buf[1] ||
        strlen(c2 + 1) >= sizeof buf[2]) {
      cli_error("radiator: --air-speed '%s': expected A or A:S:B", text);
      return -1;
    }
    memcpy(buf[0], text, n0);
    buf[0][n0] = '\0';
    memcpy(buf[1], c1 + 1, n1);
    buf[1][n1] = '\0';
    strcpy(buf[2], c2 + 1);
    double b;
    if (parse_number("--air-speed", buf[0], a) != 0 || parse_number("--air-speed", buf[1], s) != 0 ||
        parse_number("--air-speed", buf[2], &b) != 0)
      return -1;
    if (!(*s > 0.0) || b < *a) {
      cli_error("radiator: --air-speed '%s': need step > 0 and stop >= start", text);
      return -1;
    }
    const double nf = floor((b - *a) / *s + 1e-9) + 1.0;
    if (nf > RAD_MAX_SPEEDS) {
      cli_error("radiator: --air-speed '%s': more than %d speeds", text, RAD_MAX_SPEEDS);
      return -1;
    }
    *count = (long)nf;
  }
  if (*a < 0.0) {
    cli_error("radiator: --air-speed '%s': speeds must be >= 0 m/s", text);
    return -1;
  }
  return 0;
}

static int report(int rc, const ht_radiator_point_in* in) {
  if (rc == HT_EINVAL) {
    cli_error("radiator: no solution for air speed %g m/s, coolant %g kg/s, T_coolant_in %g K, "
              "T_air_in %g K (coolant 273.15-373.15 K, air 250-400 K, flow > 0)",
              in->air_speed_ms, in->coolant_kgs, in->T_coolant_in_K, in->T_air_in_K);
    return CLI_BADINPUT;
  }
  cli_error("radiator: %s at air speed %g m/s", ht_code_name(rc), in->air_speed_ms);
  return CLI_FAILED;
}

int cli_radiator(int argc, char** argv) {
  const char* method_name = NULL;
  const char* speed_text = "0:0.25:4";
  double m_c = 0.41, T_c_in = 360.0, T_a_in = 295.15;
  int json = 0, profile = 0;
  long npts = 11;
  const cli_opt opts[] = {
      {.name = "--method", .kind = CLI_STR, .target = &method_name, .arg = "entu|nusselt",
       .help = "heat-exchanger model (default: entu; --profile always uses nusselt)"},
      {.name = "--air-speed", .kind = CLI_STR, .target = &speed_text, .arg = "A[:S:B]",
       .help = "air face speed in m/s, one value or start:step:stop (default: 0:0.25:4)"},
      {.name = "--coolant-kgs", .kind = CLI_NUM, .target = &m_c, .arg = "M", .lo = -INFINITY,
       .hi = INFINITY, .help = "coolant mass flow, kg/s (default: 0.41)"},
      {.name = "--T-coolant-in-K", .kind = CLI_NUM, .target = &T_c_in, .arg = "T",
       .lo = -INFINITY, .hi = INFINITY, .help = "coolant inlet temperature, K (default: 360)"},
      {.name = "--T-air-in-K", .kind = CLI_NUM, .target = &T_a_in, .arg = "T", .lo = -INFINITY,
       .hi = INFINITY, .help = "air inlet temperature, K (default: 295.15)"},
      {.name = "--profile", .kind = CLI_FLAG, .target = &profile,
       .help = "temperature along the tube instead of the outlets"},
      {.name = "--profile-points", .kind = CLI_LONG, .target = &npts, .arg = "N", .lo = 2,
       .hi = RAD_MAX_PROFILE, .help = "points along the tube (default: 11)"},
      {.name = "--json", .kind = CLI_FLAG, .target = &json, .help = "JSON instead of a table"},
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "radiator",
                          .usage = "hydrotherm radiator [OPTIONS]",
                          .about = k_rad_about,
                          .tables = tables,
                          .epilog = k_rad_epilog};
  const int st = cli_opts_parse(&set, argc, argv);
  if (st != CLI_OK) return cli_opts_end(st, NULL, NULL);

  ht_radiator_method method = HT_RADIATOR_ENTU;
  if (method_name && ht_radiator_method_parse(method_name, &method) != HT_OK) {
    cli_error("radiator: --method '%s': expected entu or nusselt", method_name);
    return CLI_BADINPUT;
  }
  if (profile && method_name && method != HT_RADIATOR_NUSSELT) {
    cli_error("radiator: --profile needs the nusselt method (e-NTU is lumped)");
    return CLI_BADINPUT;
  }
  if (profile) method = HT_RADIATOR_NUSSELT;
  double a, s;
  long count;
  if (parse_range(speed_text, &a, &s, &count) != 0) return CLI_BADINPUT;

  ht_radiator_point_in in = {.air_speed_ms = a, .coolant_kgs = m_c,
                             .T_coolant_in_K = T_c_in, .T_air_in_K = T_a_in};
  /* Check every point before printing anything, so bad input writes nothing. */
  for (long k = 0; k < count; ++k) {
    ht_radiator_point pt;
    in.air_speed_ms = a + (double)k * s;
    const int rc = ht_radiator_solve(method, &in, &pt);
    if (rc != HT_OK) return report(rc, &in);
  }

  if (!profile) {
    if (json) {
      fputs("{\"method\": ", stdout);
      ht_json_string(stdout, ht_radiator_method_name(method));
      fputs(", \"points\": [", stdout);
    } else
      printf("# method %s, coolant %g kg/s at %g K, air at %g K\n"
             "# air_speed_ms  T_coolant_out_K  T_air_out_K        Q_W      UA_W_K     eps"
             "      NTU  terms\n",
             ht_radiator_method_name(method), m_c, T_c_in, T_a_in);
    for (long k = 0; k < count; ++k) {
      ht_radiator_point pt;
      in.air_speed_ms = a + (double)k * s;
      const int rc = ht_radiator_solve(method, &in, &pt);
      if (rc != HT_OK) return report(rc, &in);
      if (json) {
        const ht_json_num d[] = {{"air_speed_ms", in.air_speed_ms},
                                  {"T_coolant_out_K", pt.T_coolant_out_K},
                                  {"T_air_out_K", pt.T_air_out_K},
                                  {"Q_W", pt.Q_W},
                                  {"UA_W_K", pt.UA_W_K},
                                  {"eps", pt.eps},
                                  {"NTU", pt.NTU}};
        ht_json_numbers(stdout, k ? ", {" : "{", ", ", d, sizeof d / sizeof d[0]);
        printf(", \"terms\": %d}", pt.terms);
      } else {
        printf("%14.4f %16.4f %12.4f %10.1f %11.3f %7.4f %8.4f %6d\n", in.air_speed_ms,
               pt.T_coolant_out_K, pt.T_air_out_K, pt.Q_W, pt.UA_W_K, pt.eps, pt.NTU, pt.terms);
      }
    }
    if (json) fputs("]}\n", stdout);
    return CLI_OK;
  }

  /* Profile: one curve per air speed, computed once into a count x npts table. */
  if ((double)count * (double)(npts + 1) > 1e7) {
    cli_error("radiator: --profile with %ld speeds x %ld points is too large", count, npts);
    return CLI_BADINPUT;
  }
  double* x = malloc((size_t)npts * sizeof *x);
  double* T = malloc((size_t)count * (size_t)npts * sizeof *T);
  int* terms = malloc((size_t)count * sizeof *terms);
  if (!x || !T || !terms) {
    free(x), free(T), free(terms);
    cli_error("radiator: out of memory");
    return CLI_FAILED;
  }
  int status = CLI_OK;
  for (long k = 0; k < count && status == CLI_OK; ++k) {
    in.air_speed_ms = a + (double)k * s;
    const int rc = ht_radiator_profile(&in, (int)npts, x, T + k * npts, &terms[k]);
    if (rc != HT_OK) status = report(rc, &in);
  }
  if (status == CLI_OK && json) {
    fputs("{\"method\": \"nusselt\", \"x_m\": ", stdout);
    ht_json_array(stdout, x, npts);
    fputs(", \"profiles\": [", stdout);
    for (long k = 0; k < count; ++k) {
      fputs(k ? ", {\"air_speed_ms\": " : "{\"air_speed_ms\": ", stdout);
      ht_json_number(stdout, a + (double)k * s);
      printf(", \"terms\": %d, \"T_coolant_K\": ", terms[k]);
      ht_json_array(stdout, T + k * npts, npts);
      fputc('}', stdout);
    }
    fputs("]}\n", stdout);
  } else if (status == CLI_OK) {
    printf("# mean coolant temperature (K) along the tube, nusselt method, coolant %g kg/s at "
           "%g K, air at %g K\n# x_m  ",
           m_c, T_c_in, T_a_in);
    for (long k = 0; k < count; ++k) printf("  V=%-7.4g", a + (double)k * s);
    putchar('\n');
    for (long j = 0; j < npts; ++j) {
      printf("%7.4f", x[j]);
      for (long k = 0; k < count; ++k) printf("  %9.4f", T[k * npts + j]);
      putchar('\n');
    }
  }
  free(x);
  free(T);
  free(terms);
  return status;
}
