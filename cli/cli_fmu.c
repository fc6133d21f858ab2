/* cli_fmu.c -- `hydrotherm fmu`: the scenario's plant as an FMI 2.0
 * co-simulation FMU (hydrotherm_fmu.h, docs/fmu.md).  Parses, calls
 * ht_fmu_write, prints. */
#include <string.h>

#include "cli.h"
#include "hydrotherm/hydrotherm_fmu.h"

static const char k_fmu_about[] =
    "Writes the scenario's plant (its configuration after --params and --set, its\n"
    "controller) as an FMI 2.0 (or 3.0) co-simulation FMU for x86_64-linux: modelDescription.xml,\n"
    "binaries/linux64/NAME.so with libhydrotherm beside it, and the scenario's files\n"
    "under resources/.  Inputs: the actuators (valve commands, coils, heater power),\n"
    "which drive the plant when the Boolean parameter external_control is true;\n"
    "outputs: every signal of the world and e_ss, e_max, P_avg so far; parameters:\n"
    "every continuous key of 'hydrotherm params' (docs/fmu.md).\n";
static const char k_fmu_epilog[] =
    "examples:\n"
    "  hydrotherm fmu examples/thesis/test01.yaml --out Test1.fmu\n"
    "  hydrotherm fmu examples/thesis/test08.yaml --set duration_s=400 --out Test8.fmu\n"
    "\n"
    "exit status: 0 written; 1 it could not be written; 2 bad input.\n";

int cmd_fmu(int argc, char** argv) {
  const char* pos[1] = {NULL};
  const char* out = NULL;
  int npos = 0, version = 2;
  cli_scenario_opts so = {0};
  const cli_opt opts[] = {
      CLI_SCENARIO_OPTS(&so),
      {.name = "--out", .kind = CLI_STR, .target = &out, .arg = "NAME.fmu",
       .help = "the FMU to write; NAME (letters, digits, _) is its model identifier, the name "
               "of its shared object (required)"},
      {.name = "--fmi-version", .kind = CLI_INT, .target = &version, .arg = "VERSION", .lo = 2, .hi = 3,
       .help = "2: FMI 2.0 co-simulation (binaries/linux64); 3: FMI 3.0 co-simulation "
               "(binaries/x86_64-linux) (default: 2)"},
      {0}};
  const cli_opt* const tables[] = {opts, NULL};
  const cli_optset set = {.command = "fmu",
                          .usage = "hydrotherm fmu [SCENARIO.yaml] --out NAME.fmu [OPTIONS]",
                          .about = k_fmu_about,
                          .tables = tables,
                          CLI_SCENARIO_POS(pos, &npos),
                          .epilog = k_fmu_epilog};
  int status = cli_opts_parse(&set, argc, argv);
  if (status == CLI_OK && !out) {
    cli_error("fmu: --out NAME.fmu is required");
    status = CLI_BADINPUT;
  }
  if (status != CLI_OK) return cli_opts_end(status, &so.sets, NULL);
  const ht_fmu_spec spec = {.scenario_path = pos[0],
                            .params_path = so.params,
                            .sets = so.sets.v,
                            .nsets = so.sets.n,
                            .out_path = out,
                            .fmi_version = version};
  char err[2048] = "";
  const int rc = ht_fmu_write(&spec, err, sizeof err);
  cli_list_free(&so.sets);
  if (rc != HT_OK) {
    cli_error("%s", err);
    /* a file, key or value refused (before anything is written) is bad input;
     * memory, the solver or a missing runtime is a failure */
    return rc == HT_ENOMEM || rc == HT_ESOLVER || rc == HT_ESTATE || rc == HT_EIO ? CLI_FAILED
                                                                                 : CLI_BADINPUT;
  }
  printf("wrote %s\n", out);
  return CLI_OK;
}
