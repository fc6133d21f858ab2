/* cli_doc.c -- the manual page and the bash completion, written from the
 * program's tables (cli_doc.h): each command is asked for its --help with
 * cli_opts_doc set, and hands its option set here instead of printing it. */
#define _POSIX_C_SOURCE 200809L
#include "cli_doc.h"

#include <stdlib.h>
#include <string.h>

#include "cli.h"

/*------------------------------------------------------- the commands' sets */

typedef struct doc_walk {
  void (*write)(const cli_optset* s, void* ctx); /* what is done with a set */
  void* ctx;
  int seen; /* the command handed over its set */
} doc_walk;

static void doc_take(const cli_optset* s, void* ctx) {
  doc_walk* w = ctx;
  if (w->seen) return; /* the command's own set is the first it parses */
  w->seen = 1;
  w->write(s, w->ctx);
}

/* Asks command c for its --help, its option set going to write(set, ctx).
 * 0 ok; -1 (reported) when the command handed over none. */
static int doc_command(const char* what, const cli_command* c,
                       void (*write)(const cli_optset* s, void* ctx), void* ctx) {
  doc_walk w = {.write = write, .ctx = ctx, .seen = 0};
  char name[64], help[] = "--help";
  snprintf(name, sizeof name, "%s", c->name);
  char* argv[] = {name, help, NULL};
  cli_opts_doc(doc_take, &w);
  (void)c->fn(2, argv);
  cli_opts_doc(NULL, NULL);
  if (!w.seen) {
    cli_error("%s: the command '%s' gave no option table for its --help", what, c->name);
    return -1;
  }
  return 0;
}

static int doc_finish(const char* what, FILE* f) {
  if (fflush(f) != 0 || ferror(f)) {
    cli_error("%s: writing the output failed", what);
    return CLI_FAILED;
  }
  return CLI_OK;
}

/*------------------------------------------------------------- the manual */

/* n bytes of text on one roff line: backslashes and minus signs escaped, a
 * leading '.' or '\'' kept from being a request. */
static void roff_text(FILE* f, const char* s, size_t n) {
  if (n > 0 && (s[0] == '.' || s[0] == '\'')) fputs("\\&", f);
  for (size_t i = 0; i < n; ++i) {
    if (s[i] == '\\')
      fputs("\\e", f);
    else if (s[i] == '-')
      fputs("\\-", f);
    else
      fputc(s[i], f);
  }
}

static void roff_str(FILE* f, const char* s) { roff_text(f, s, strlen(s)); }

static int blank(const char* s, size_t n) {
  for (size_t i = 0; i < n; ++i)
    if (s[i] != ' ' && s[i] != '\t') return 0;
  return 1;
}

/* Text written for an 80-column terminal as man(7) paragraphs: a blank line
 * starts a paragraph, lines that begin with a space (examples, lists, the
 * columns of a table) or '|' (a Markdown table) are kept as they are, the
 * others are filled. */
static void roff_prose(FILE* f, const char* text) {
  if (!text) return;
  int nf = 0, fresh = 1;
  fputs(".PP\n", f);
  for (const char* p = text; *p;) {
    const char* e = strchr(p, '\n');
    const size_t n = e ? (size_t)(e - p) : strlen(p);
    if (blank(p, n)) {
      if (nf) fputs(".fi\n", f);
      nf = 0;
      if (!fresh) fputs(".PP\n", f);
      fresh = 1;
    } else {
      const int pre = p[0] == ' ' || p[0] == '\t' || p[0] == '|';
      if (pre != nf) fputs(pre ? ".nf\n" : ".fi\n", f);
      nf = pre;
      roff_text(f, p, n);
      fputc('\n', f);
      fresh = 0;
    }
    p += n + (e != NULL);
  }
  if (nf) fputs(".fi\n", f);
}

/* An option's help: its "\n" breaks become .br (fill: the lines are filled,
 * for help wrapped by hand for the terminal). */
static void roff_help(FILE* f, const char* help, int fill) {
  if (!help) help = "";
  for (const char* p = help;;) {
    while (*p == ' ') ++p;
    const char* e = strchr(p, '\n');
    const size_t n = e ? (size_t)(e - p) : strlen(p);
    roff_text(f, p, n);
    fputc('\n', f);
    if (!e) break;
    if (!fill) fputs(".br\n", f);
    p = e + 1;
  }
}

static void roff_opt(FILE* f, const cli_opt* o, int fill) {
  fputs(".TP\n", f);
  if (o->alias) {
    fputs("\\fB", f);
    roff_str(f, o->alias);
    fputs("\\fR, ", f);
  }
  fputs("\\fB", f);
  roff_str(f, o->name);
  fputs("\\fR", f);
  if (o->arg) {
    fputs(" \\fI", f);
    roff_str(f, o->arg);
    fputs("\\fR", f);
  }
  fputc('\n', f);
  roff_help(f, o->help, fill);
}

static const cli_opt k_help_opt = {.name = "--help", .alias = "-h", .kind = CLI_FLAG,
                                   .help = "this help"};

typedef struct man_out {
  FILE* f;
  int failed; /* a command's further help could not be taken (reported) */
} man_out;

/* A command's section: its usage, text and options, as its --help has them. */
static void man_command(const cli_optset* s, void* ctx) {
  man_out* out = ctx;
  FILE* f = out->f;
  fprintf(f, ".SH \"hydrotherm %s\"\n", s->command);
  fputs(".nf\n", f);
  for (const char* p = s->usage; p && *p;) {
    const char* e = strchr(p, '\n');
    const size_t n = e ? (size_t)(e - p) : strlen(p);
    roff_text(f, p, n);
    fputc('\n', f);
    p += n + (e != NULL);
  }
  fputs(".fi\n", f);
  roff_prose(f, s->about);
  for (int t = 0; s->tables[t]; ++t) {
    const char* title = s->titles && s->titles[t] ? s->titles[t] : "options";
    if (t == 0 || (s->titles && s->titles[t])) {
      fputs(".SS ", f);
      roff_str(f, title);
      fputc('\n', f);
    }
    for (const cli_opt* o = s->tables[t]; o->kind != CLI_END; ++o) roff_opt(f, o, 0);
  }
  roff_opt(f, &k_help_opt, 0);
  if (s->more) {
    char* buf = NULL;
    size_t len = 0;
    FILE* m = open_memstream(&buf, &len);
    if (m) s->more(m);
    if (!m || fclose(m) != 0 || !buf) {
      cli_error("--man: %s: its further help could not be taken (out of memory)", s->command);
      out->failed = 1;
    } else {
      roff_prose(f, buf);
    }
    free(buf);
  }
  roff_prose(f, s->epilog);
}

int cli_doc_man(const cli_program* p, FILE* f) {
  fputs(".\\\" hydrotherm.1 -- written by `hydrotherm --man` from the program's option\n"
        ".\\\" tables (those of `hydrotherm COMMAND --help`): do not edit.\n",
        f);
  fprintf(f, ".TH HYDROTHERM 1 \"\" \"hydrotherm %s\" \"User Commands\"\n", ht_version());
  fputs(".nh\n.ad l\n", f); /* option and key names are not hyphenated or spread */
  fputs(".SH NAME\nhydrotherm \\- ", f);
  roff_str(f, p->summary);
  fputs("\n.SH SYNOPSIS\n.B hydrotherm\n.I COMMAND\n.RI [ OPTIONS ]\n.br\n"
        ".B hydrotherm help\n.I COMMAND\n",
        f);
  for (const cli_opt* o = p->opts; o->kind != CLI_END; ++o) {
    fputs(".br\n.B hydrotherm ", f);
    roff_str(f, o->name);
    if (o->arg) {
      fputc(' ', f);
      roff_str(f, o->arg);
    }
    fputc('\n', f);
  }
  fputs(".SH DESCRIPTION\n", f);
  roff_prose(f, p->about);
  roff_prose(f, "Each command's options follow, with their units and defaults, as\n"
                "'hydrotherm COMMAND --help' prints them.\n");
  fputs(".SH COMMANDS\n", f);
  for (int i = 0; i < p->ncommands; ++i) {
    fputs(".TP\n\\fB", f);
    roff_str(f, p->commands[i].name);
    fputs("\\fR\n", f);
    roff_help(f, p->commands[i].help, 1); /* wrapped by hand for the terminal */
  }
  fputs(".SH OPTIONS\n", f);
  /* their help is wrapped by hand for the terminal, as the commands' */
  for (const cli_opt* o = p->opts; o->kind != CLI_END; ++o) roff_opt(f, o, 1);
  man_out out = {.f = f, .failed = 0};
  for (int i = 0; i < p->ncommands; ++i)
    if (doc_command("--man", &p->commands[i], man_command, &out) || out.failed) return CLI_FAILED;
  fputs(".SH \"EXIT STATUS\"\n", f);
  roff_prose(f, p->exit_status);
  fputs(".SH \"SEE ALSO\"\n", f);
  roff_prose(f, "The README and the pages of docs/ (installed in share/doc/hydrotherm of the\n"
                "prefix); 'hydrotherm params' for every parameter with its unit, default,\n"
                "range and source; the examples in share/hydrotherm/examples.\n");
  return doc_finish("--man", f);
}

/*--------------------------------------------------------- the completion */

/* What follows an option that takes a value. */
typedef enum doc_value { V_NONE, V_FILE, V_DIR, V_KEY, V_CHOICE } doc_value;

static doc_value value_of(const cli_opt* o) {
  if (o->kind == CLI_FLAG) return V_NONE;
  if (o->kind == CLI_CHOICE) return V_CHOICE;
  if (!o->arg) return V_NONE;
  if (!strcmp(o->arg, "FILE") || !strcmp(o->arg, "FIG")) return V_FILE;
  if (!strcmp(o->arg, "DIR")) return V_DIR;
  if (!strncmp(o->arg, "KEY=", 4)) return V_KEY;
  return V_NONE;
}

/* The arm "--out|-o) ACTION ;;" of the options whose value is v, if any. */
static void bash_arm(FILE* f, const cli_optset* s, doc_value v, const char* action) {
  int any = 0;
  for (int t = 0; s->tables[t]; ++t)
    for (const cli_opt* o = s->tables[t]; o->kind != CLI_END; ++o) {
      if (o->kind == CLI_FLAG || value_of(o) != v) continue;
      fprintf(f, "%s%s", any ? "|" : "        ", o->name);
      if (o->alias) fprintf(f, "|%s", o->alias);
      any = 1;
    }
  if (any) fprintf(f, ") %s ;;\n", action);
}

/* One command's arm of the case on the command: its options, whether it
 * takes files as arguments, then what the word after each option that takes
 * a value completes to. */
static void bash_command(const cli_optset* s, void* ctx) {
  FILE* f = ctx;
  fprintf(f, "    %s)\n      opts='", s->command);
  for (int t = 0; s->tables[t]; ++t)
    for (const cli_opt* o = s->tables[t]; o->kind != CLI_END; ++o) {
      if (o->alias) fprintf(f, "%s ", o->alias);
      fprintf(f, "%s ", o->name);
    }
  fputs("-h --help'\n", f);
  fprintf(f, "      pos=%d\n", s->pos && s->max_pos > 0);
  fputs("      case $prev in\n", f);
  for (int t = 0; s->tables[t]; ++t)
    for (const cli_opt* o = s->tables[t]; o->kind != CLI_END; ++o) {
      if (o->kind != CLI_CHOICE) continue;
      fprintf(f, "        %s%s%s) _hydrotherm_words '", o->name, o->alias ? "|" : "",
              o->alias ? o->alias : "");
      for (const char* c = o->arg; *c; ++c) fputc(*c == '|' ? ' ' : *c, f);
      fputs("' \"$cur\"; return 0 ;;\n", f);
    }
  bash_arm(f, s, V_FILE, "_hydrotherm_files \"$cur\"; return 0");
  bash_arm(f, s, V_DIR, "_hydrotherm_dirs \"$cur\"; return 0");
  bash_arm(f, s, V_KEY, "_hydrotherm_keys \"$cur\"; return 0");
  bash_arm(f, s, V_NONE, "return 0"); /* a value with nothing to offer */
  fputs("      esac ;;\n", f);
}

int cli_doc_bash(const cli_program* p, FILE* f) {
  fputs("# bash completion of hydrotherm -- written by `hydrotherm --completion bash`\n"
        "# from the program's option tables (those of `hydrotherm COMMAND --help`):\n"
        "# do not edit.  Installed as share/bash-completion/completions/hydrotherm;\n"
        "# or: source <(hydrotherm --completion bash)\n",
        f);
  fprintf(f, "# hydrotherm %s\n", ht_version());
  fputs("_hydrotherm_words() {\n"
        "  COMPREPLY=($(compgen -W \"$1\" -- \"$2\"))\n"
        "}\n"
        "_hydrotherm_files() {\n"
        "  local IFS=$'\\n'\n"
        "  COMPREPLY=($(compgen -f -- \"$1\"))\n"
        "  compopt -o filenames 2>/dev/null || :\n"
        "}\n"
        "_hydrotherm_dirs() {\n"
        "  local IFS=$'\\n'\n"
        "  COMPREPLY=($(compgen -d -- \"$1\"))\n"
        "  compopt -o filenames 2>/dev/null || :\n"
        "}\n"
        "# the parameter and scenario keys (hydrotherm params), each with its '='\n"
        "_hydrotherm_keys() {\n"
        "  COMPREPLY=($(compgen -S = -W '",
        f);
  for (int i = 0; i < ht_key_count(); ++i) fprintf(f, "%s%s", i ? " " : "", ht_key_at(i)->name);
  fputs("' -- \"$1\"))\n"
        "  compopt -o nospace 2>/dev/null || :\n"
        "}\n"
        "_hydrotherm() {\n"
        "  local cur=${COMP_WORDS[COMP_CWORD]} prev= opts= pos=0\n"
        "  ((COMP_CWORD > 0)) && prev=${COMP_WORDS[COMP_CWORD-1]}\n"
        "  COMPREPLY=()\n"
        "  # --name=VALUE: bash splits the word at '=' (COMP_WORDBREAKS)\n"
        "  if [[ $cur == = ]]; then\n"
        "    cur=\n"
        "    [[ $prev == -* ]] || return 0\n"
        "  elif [[ $prev == = ]]; then\n"
        "    prev=${COMP_WORDS[COMP_CWORD-2]}\n"
        "    [[ $prev == -* ]] || return 0 # the VALUE of a KEY=VALUE\n"
        "  fi\n"
        "  local commands='",
        f);
  for (int i = 0; i < p->ncommands; ++i) fprintf(f, "%s%s", i ? " " : "", p->commands[i].name);
  fputs("'\n  if ((COMP_CWORD == 1)); then\n    _hydrotherm_words \"$commands help", f);
  for (const cli_opt* o = p->opts; o->kind != CLI_END; ++o) {
    if (o->alias) fprintf(f, " %s", o->alias);
    fprintf(f, " %s", o->name);
  }
  fputs("\" \"$cur\"\n    return 0\n  fi\n"
        "  case ${COMP_WORDS[1]} in\n"
        "    help) ((COMP_CWORD == 2)) && _hydrotherm_words \"$commands\" \"$cur\"; return 0 ;;\n",
        f);
  for (const cli_opt* o = p->opts; o->kind != CLI_END; ++o)
    if (o->kind == CLI_CHOICE) {
      fprintf(f, "    %s) ((COMP_CWORD == 2)) && _hydrotherm_words '", o->name);
      for (const char* c = o->arg; *c; ++c) fputc(*c == '|' ? ' ' : *c, f);
      fputs("' \"$cur\"; return 0 ;;\n", f);
    }
  for (int i = 0; i < p->ncommands; ++i)
    if (doc_command("--completion", &p->commands[i], bash_command, f)) return CLI_FAILED;
  fputs("    *) return 0 ;;\n"
        "  esac\n"
        "  if [[ $cur == -* ]]; then\n"
        "    _hydrotherm_words \"$opts\" \"$cur\"\n"
        "  elif ((pos)); then\n"
        "    _hydrotherm_files \"$cur\"\n"
        "  fi\n"
        "  return 0\n"
        "}\n"
        "complete -F _hydrotherm hydrotherm\n",
        f);
  return doc_finish("--completion", f);
}
