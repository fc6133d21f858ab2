/* cli_doc.h -- the manual page and the bash completion of the program,
 * written from the tables --help prints: main.c's command table and top-level
 * options, and each command's option set (cli_opts.h), which a command hands
 * over when it is asked for its --help while cli_opts_doc is set.  The build
 * runs `hydrotherm --man` and `hydrotherm --completion bash` and installs
 * their output (share/man/man1/hydrotherm.1,
 * share/bash-completion/completions/hydrotherm), so an option added to a
 * table is in --help, the manual and the completion at once.
 */
#ifndef HT_CLI_DOC_H
#define HT_CLI_DOC_H

#include <stdio.h>

#include "cli_opts.h"

/* A subcommand: its name, its function (argv[0] is the name) and its one-line
 * help (it may run over several lines, each indented like the first). */
typedef struct cli_command {
  const char* name;
  int (*fn)(int argc, char** argv);
  const char* help;
} cli_command;

/* The program, as its top-level --help shows it. */
typedef struct cli_program {
  const char* summary;         /* the manual's NAME line after "hydrotherm - " */
  const char* about;           /* what it is (paragraphs)                      */
  const cli_command* commands;
  int ncommands;
  const cli_opt* opts;         /* the top-level options (CLI_END ends them)    */
  const char* exit_status;     /* the exit statuses                            */
} cli_program;

/* Writes the manual page (roff, man(7)) to f: NAME, SYNOPSIS, DESCRIPTION,
 * COMMANDS, OPTIONS, one section per command (its usage, text and option
 * tables), EXIT STATUS, SEE ALSO.  CLI_OK, or CLI_FAILED (reported). */
int cli_doc_man(const cli_program* p, FILE* f);
/* Writes the bash completion script (function _hydrotherm): commands, each
 * command's options, the choices of a choice option, files for FILE/FIG
 * values and positional files, directories for DIR, parameter keys for
 * --set KEY=VALUE and the other KEY=... values.  CLI_OK, or CLI_FAILED. */
int cli_doc_bash(const cli_program* p, FILE* f);

#endif
