/* cli_lin.h -- the two halves of cli_lin_point (cli.h) for linearize and bode,
 * so that their outputs are checked after the scenario (an input of the run)
 * is read and before the run to the operating point. */
#ifndef HT_CLI_LIN_H
#define HT_CLI_LIN_H

#include "cli.h"

/* Reads the scenario, --params and --set into a new configuration (the files
 * read are noted as inputs) and checks --at-time against its duration_s
 * (0 <= S <= duration_s).  CLI_OK with *c, else reported (CLI_BADINPUT). */
int cli_lin_load(const cli_lin_spec* s, ht_config** c);

/* Builds c's bench, runs it to the operating point (polling cli_interrupted:
 * an interrupt stops it, reported, CLI_FAILED) and linearizes there.  Frees
 * *c. */
int cli_lin_run(const cli_lin_spec* s, ht_config** c, struct ht_linear* L);

#endif
