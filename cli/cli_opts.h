/* cli_opts.h -- the one option parser of the hydrotherm program.
 *
 * A command's options are a table (cli_opt: name, value kind, target, range,
 * help text); cli_opts_parse parses argv against it and cli_opts_help writes
 * the command's --help from the same table, so an option and its help live
 * once.  Values are given as "--name VALUE" or "--name=VALUE".  Errors are one
 * line, "hydrotherm CMD: --name: expected ..., got 'x'", and the command exits
 * 2; an unknown option gets the nearest known one ("did you mean").
 */
#ifndef HT_CLI_OPTS_H
#define HT_CLI_OPTS_H

#include <stdio.h>

#include "hydrotherm/hydrotherm_config.h"

typedef enum cli_kind {
  CLI_END = 0, /* ends a table                                              */
  CLI_FLAG,    /* int* target = 1                                           */
  CLI_STR,     /* const char** target = the value (the last one given)      */
  CLI_LONG,    /* long* target, an integer in [lo, hi]                      */
  CLI_INT,     /* int* target, an integer in [lo, hi]                       */
  CLI_NUM,     /* double* target, a number in [lo, hi]                      */
  CLI_LIST,    /* cli_list* target: every value, in order (repeatable)      */
  CLI_CHOICE,  /* int* target = the index of the value among arg "a|b|c"    */
  CLI_CALL     /* call(opt, value, target): 0 ok, -1 reported (cli_opt_bad) */
} cli_kind;

/* The values of a repeatable option (pointers into argv). */
typedef struct cli_list {
  const char** v;
  int n;
} cli_list;
void cli_list_free(cli_list* l);

typedef struct cli_opt {
  const char* name;  /* "--every"                                            */
  const char* alias; /* "-q", or NULL                                        */
  cli_kind kind;
  void* target;
  const char* arg;   /* the value's name in the help ("N", "FILE"); CLI_CHOICE:
                        the choices "fan|pump"; NULL for a flag              */
  const char* help;  /* wrapped to the terminal's 80 columns; "\n" breaks    */
  double lo, hi;     /* CLI_LONG, CLI_INT, CLI_NUM: the accepted range       */
  int (*call)(const struct cli_opt* o, const char* value, void* target);
} cli_opt;

/* A command: its usage, its tables and its positional arguments. */
typedef struct cli_optset {
  const char* command;            /* "run"                                      */
  const char* usage;              /* "hydrotherm run [FILE.yaml] [OPTIONS]"     */
  const char* about;              /* the paragraph(s) before the options        */
  const cli_opt* const* tables;   /* NULL-terminated; each ends with CLI_END    */
  const char* const* titles;      /* each table's heading in the help (NULL:
                                     one "options:" for all)                    */
  int mute;                       /* parse without printing the help (MPI ranks
                                     other than 0)                              */
  const char** pos;               /* positional arguments go here ...           */
  int max_pos;                    /* ... at most this many (0: none accepted)   */
  int* npos;
  const char* pos_name;           /* what one is, for errors ("scenario file")  */
  void (*more)(FILE* f);          /* further help after the options, or NULL    */
  const char* epilog;             /* the last paragraph(s): examples, exit status */
} cli_optset;

/* The positional argument of a command that takes at most one scenario file
 * (FILE.yaml): into *Y, the count into *N (cli_optset's pos ...
 * pos_name). */
#define CLI_SCENARIO_POS(Y, N) .pos = (Y), .max_pos = 1, .npos = (N), .pos_name = "scenario file"

enum { CLI_OPTS_HELP = 3 }; /* --help was given and printed: exit 0 */

/* Parses argv[1..argc-1]: CLI_OK, CLI_BADINPUT (reported), or CLI_OPTS_HELP. */
int cli_opts_parse(const cli_optset* s, int argc, char** argv);
/* A command that ends before it runs (status not CLI_OK: its options did not
 * parse, --help, or bad input found after them): the lists it collected (a,
 * b; NULL: none) freed, and its exit status (0 after --help). */
int cli_opts_end(int status, cli_list* a, cli_list* b);
/* Writes the command's help. */
void cli_opts_help(const cli_optset* s, FILE* f);
/* While fn is set (cli_doc.c), a command's --help hands its option set to fn
 * instead of printing the help (and returns CLI_OPTS_HELP as for --help): the
 * manual page and the completion are written from the tables --help prints.
 * NULL ends it. */
void cli_opts_doc(void (*fn)(const cli_optset* s, void* ctx), void* ctx);
/* For CLI_CALL: reports "hydrotherm CMD: --name: expected WHAT, got 'value'"
 * and returns -1. */
int cli_opt_bad(const cli_opt* o, const char* value, const char* what);

/* The options every command that runs a scenario shares: --set and --params.
 * A run's configuration is built as: the defaults, the scenario file (or the
 * study's own set-up), --params FILE, then the --set values in order. */
typedef struct cli_scenario_opts {
  cli_list sets;
  const char* params;
} cli_scenario_opts;
#define CLI_SCENARIO_OPTS(s)                                                                    \
  {.name = "--params", .kind = CLI_STR, .target = &(s)->params, .arg = "FILE",                  \
   .help = "a parameter overlay, a YAML file of 'params: {key: value, ...}' (the --out of "     \
           "'hydrotherm calibrate'), applied after the scenario file and before --set "         \
           "(default: none)"},                                                                  \
  {.name = "--set", .kind = CLI_LIST, .target = &(s)->sets, .arg = "KEY=VALUE",                 \
   .help = "override a parameter or scenario key in its SI unit (list: 'hydrotherm params'); "  \
           "repeatable, applied in order after the file and --params, e.g. --set "              \
           "duration_s=400 (default: none)"}
/* Design and plant apart, on every command that runs a law: --design-params
 * and --design-set make the configuration the law is designed on (the
 * scenario file, then these in place of the run's --params and --set;
 * ht_design_options.design: the law's own keys stay the run's); without
 * them the law is designed on the run's configuration. */
typedef struct cli_design_opts {
  cli_list sets;
  const char* params;
} cli_design_opts;
#define CLI_DESIGN_OPTS(s)                                                                      \
  {.name = "--design-params", .kind = CLI_STR, .target = &(s)->params, .arg = "FILE",           \
   .help = "design the control law on the scenario with this overlay in place of --params "     \
           "and --set; the plant runs with them (lqi, mpc: the operating point and linear "    \
           "model; the law's own keys, its reference and heat stay the run's) (default: the "  \
           "law is designed on the run's plant)"},                                              \
  {.name = "--design-set", .kind = CLI_LIST, .target = &(s)->sets, .arg = "KEY=VALUE",          \
   .help = "as --set, for the plant the law is designed on (with --design-params, in place "    \
           "of the run's --params and --set); repeatable (default: none)"}
/* The design configuration of a scenario file (NULL: the defaults) and d:
 * *out NULL when d names nothing.  CLI_OK or CLI_BADINPUT / CLI_FAILED
 * (reported). */
int cli_design_config(const char* yaml_path, const cli_design_opts* d, ht_config** out);

#define CLI_JOBS_HELP                                                                           \
  "run N at a time, one world per thread; the results are the same for every N, bit for bit "   \
  "(default: the machine's cores)"

#endif
