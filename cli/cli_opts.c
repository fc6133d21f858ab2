/* cli_opts.c -- the table-driven option parser and the --help it writes
 * (cli_opts.h). */
#define _POSIX_C_SOURCE 200809L
#include "cli.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

/* The command being parsed, for the messages (parsing is single-threaded). */
static const char* g_command = "";
/* The manual's and the completion's writer (cli_opts_doc), or NULL. */
static void (*g_doc)(const cli_optset* s, void* ctx);
static void* g_doc_ctx;

void cli_opts_doc(void (*fn)(const cli_optset* s, void* ctx), void* ctx) {
  g_doc = fn;
  g_doc_ctx = ctx;
}

void cli_list_free(cli_list* l) {
  free(l->v);
  l->v = NULL;
  l->n = 0;
}

int cli_opts_end(int status, cli_list* a, cli_list* b) {
  if (a) cli_list_free(a);
  if (b) cli_list_free(b);
  return status == CLI_OPTS_HELP ? CLI_OK : status;
}

int cli_opt_bad(const cli_opt* o, const char* value, const char* what) {
  cli_error("%s: %s: expected %s, got '%s'", g_command, o->name, what, value ? value : "");
  return -1;
}

/* "an integer >= 1", "an integer in [2, 201]", "a number in [0, 10]" */
static void range_text(const cli_opt* o, char* buf, size_t n) {
  const char* what = o->kind == CLI_NUM ? "a number" : "an integer";
  const int open_hi = !(o->hi < 1e9);
  const int open_lo = !(o->lo > -1e9);
  if (open_hi && open_lo)
    snprintf(buf, n, "%s", what);
  else if (open_hi)
    snprintf(buf, n, "%s >= %g", what, o->lo);
  else if (open_lo)
    snprintf(buf, n, "%s <= %g", what, o->hi);
  else
    snprintf(buf, n, "%s in [%g, %g]", what, o->lo, o->hi);
}

/* The choice index of value among "a|b|c", or -1. */
static int choice_index(const char* choices, const char* value) {
  int k = 0;
  const char* p = choices;
  const size_t n = strlen(value);
  while (*p) {
    const char* bar = strchr(p, '|');
    const size_t len = bar ? (size_t)(bar - p) : strlen(p);
    if (len == n && strncmp(p, value, n) == 0) return k;
    ++k;
    if (!bar) break;
    p = bar + 1;
  }
  return -1;
}

/* "a, b or c" from "a|b|c" */
static void choice_text(const char* choices, char* buf, size_t n) {
  size_t k = 0;
  int parts = 1;
  for (const char* p = choices; *p; ++p) parts += *p == '|';
  int seen = 0;
  buf[0] = '\0';
  for (const char* p = choices; *p && k + 8 < n; ++p) {
    if (*p == '|') {
      ++seen;
      const char* sep = seen == parts - 1 ? " or " : ", ";
      for (const char* s = sep; *s && k + 1 < n; ++s) buf[k++] = *s;
    } else {
      buf[k++] = *p;
    }
  }
  buf[k] = '\0';
}

static int set_value(const cli_opt* o, const char* v, int argc) {
  char buf[256];
  switch (o->kind) {
    case CLI_STR:
      *(const char**)o->target = v;
      return 0;
    case CLI_LIST: {
      cli_list* l = o->target;
      if (!l->v) {
        l->v = malloc(sizeof(char*) * (size_t)(argc > 0 ? argc : 1));
        if (!l->v) {
          cli_error("out of memory");
          return -1;
        }
      }
      l->v[l->n++] = v;
      return 0;
    }
    case CLI_LONG:
    case CLI_INT: {
      char* end = NULL;
      errno = 0;
      const long x = strtol(v, &end, 10);
      if (end == v || *end != '\0' || errno == ERANGE || (double)x < o->lo || (double)x > o->hi) {
        range_text(o, buf, sizeof buf);
        return cli_opt_bad(o, v, buf);
      }
      if (o->kind == CLI_LONG)
        *(long*)o->target = x;
      else
        *(int*)o->target = (int)x;
      return 0;
    }
    case CLI_NUM: {
      char* end = NULL;
      const double x = strtod(v, &end);
      if (end == v || *end != '\0' || !isfinite(x) || !(x >= o->lo && x <= o->hi)) {
        range_text(o, buf, sizeof buf);
        return cli_opt_bad(o, v, buf);
      }
      *(double*)o->target = x;
      return 0;
    }
    case CLI_CHOICE: {
      const int k = choice_index(o->arg, v);
      if (k < 0) {
        choice_text(o->arg, buf, sizeof buf);
        return cli_opt_bad(o, v, buf);
      }
      *(int*)o->target = k;
      return 0;
    }
    case CLI_CALL:
      return o->call(o, v, o->target);
    default:
      return -1;
  }
}

/* Edit distance of two short strings (case-sensitive). */
static size_t distance(const char* a, const char* b) {
  const size_t n = strlen(a), m = strlen(b);
  if (n > 63 || m > 63) return 99;
  size_t d[64][64];
  for (size_t i = 0; i <= n; ++i) d[i][0] = i;
  for (size_t j = 0; j <= m; ++j) d[0][j] = j;
  for (size_t i = 1; i <= n; ++i)
    for (size_t j = 1; j <= m; ++j) {
      const size_t sub = d[i - 1][j - 1] + (a[i - 1] != b[j - 1]);
      const size_t del = d[i - 1][j] + 1, ins = d[i][j - 1] + 1;
      d[i][j] = sub < del ? (sub < ins ? sub : ins) : (del < ins ? del : ins);
    }
  return d[n][m];
}

static void unknown_option(const cli_optset* s, const char* a) {
  char word[128];
  const char* eq = strchr(a, '=');
  const size_t len = eq ? (size_t)(eq - a) : strlen(a);
  snprintf(word, sizeof word, "%.*s", (int)(len < sizeof word ? len : sizeof word - 1), a);
  const char* best = NULL;
  size_t bd = 99;
  for (int t = 0; s->tables[t]; ++t)
    for (const cli_opt* o = s->tables[t]; o->kind != CLI_END; ++o) {
      size_t d = distance(word, o->name);
      /* a prefix of an option is one of it */
      if (strlen(word) >= 4 && strncmp(o->name, word, strlen(word)) == 0) d = 1;
      if (d < bd) {
        bd = d;
        best = o->name;
      }
    }
  const size_t limit = strlen(word) / 3 + 1;
  if (best && bd <= limit)
    cli_error("%s: unknown option '%s'; did you mean '%s'? (see 'hydrotherm %s --help')",
              s->command, a, best, s->command);
  else
    cli_error("%s: unknown option '%s' (see 'hydrotherm %s --help')", s->command, a, s->command);
}

int cli_opts_parse(const cli_optset* s, int argc, char** argv) {
  g_command = s->command;
  if (s->npos) *s->npos = 0;
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    if (!strcmp(a, "-h") || !strcmp(a, "--help")) {
      /* one write: a reader that stops early (grep -q) does not cut it */
      static char buf[1 << 16];
      if (g_doc) {
        g_doc(s, g_doc_ctx);
        return CLI_OPTS_HELP;
      }
      if (s->mute) return CLI_OPTS_HELP;
      setvbuf(stdout, buf, _IOFBF, sizeof buf);
      cli_opts_help(s, stdout);
      return CLI_OPTS_HELP;
    }
    if (a[0] != '-' || a[1] == '\0') {
      if (!s->pos || s->max_pos == 0) {
        cli_error("%s: unexpected argument '%s' (see 'hydrotherm %s --help')", s->command, a,
                  s->command);
        return CLI_BADINPUT;
      }
      if (*s->npos >= s->max_pos) {
        if (s->max_pos == 1)
          cli_error("%s: more than one %s ('%s' and '%s'): expected one", s->command,
                    s->pos_name ? s->pos_name : "argument", s->pos[0], a);
        else
          cli_error("%s: more than %d %ss: '%s'", s->command, s->max_pos,
                    s->pos_name ? s->pos_name : "argument", a);
        return CLI_BADINPUT;
      }
      s->pos[(*s->npos)++] = a;
      continue;
    }
    const cli_opt* hit = NULL;
    const char* value = NULL;
    for (int t = 0; s->tables[t] && !hit; ++t)
      for (const cli_opt* o = s->tables[t]; o->kind != CLI_END; ++o) {
        const size_t n = strlen(o->name);
        if (!strcmp(a, o->name) || (o->alias && !strcmp(a, o->alias))) {
          hit = o;
          break;
        }
        if (o->kind == CLI_FLAG && !strncmp(a, o->name, n) && a[n] == '=') {
          cli_error("%s: %s: takes no value, got '%s'", s->command, o->name, a + n + 1);
          return CLI_BADINPUT;
        }
        if (o->kind != CLI_FLAG && !strncmp(a, o->name, n) && a[n] == '=') {
          hit = o;
          value = a + n + 1;
          break;
        }
      }
    if (!hit) {
      unknown_option(s, a);
      return CLI_BADINPUT;
    }
    if (hit->kind == CLI_FLAG) {
      *(int*)hit->target = 1;
      continue;
    }
    if (!value) {
      if (i + 1 >= argc) {
        cli_error("%s: %s: expected a value (%s)", s->command, hit->name,
                  hit->arg ? hit->arg : "VALUE");
        return CLI_BADINPUT;
      }
      value = argv[++i];
    }
    if (set_value(hit, value, argc)) return CLI_BADINPUT;
  }
  return CLI_OK;
}

/* Writes text from column col, wrapped at 80; "\n" breaks the line. */
static void wrap(FILE* f, const char* text, int col, int at) {
  const int width = 80;
  int x = at;
  const char* p = text;
  while (*p) {
    if (*p == '\n') {
      fputc('\n', f);
      fprintf(f, "%*s", col, "");
      x = col;
      ++p;
      continue;
    }
    if (*p == ' ') {
      ++p;
      continue;
    }
    size_t len = strcspn(p, " \n");
    /* "default: VALUE" stays on one line (it is what one greps for) */
    if (len >= 8 && !strncmp(p + len - 8, "default:", 8) && p[len] == ' ')
      len += 1 + strcspn(p + len + 1, " \n");
    if (x > col && x + 1 + (int)len > width) {
      fprintf(f, "\n%*s", col, "");
      x = col;
    } else if (x > col) {
      fputc(' ', f);
      ++x;
    }
    fwrite(p, 1, len, f);
    x += (int)len;
    p += len;
  }
  fputc('\n', f);
}

void cli_opts_help(const cli_optset* s, FILE* f) {
  fprintf(f, "usage: %s\n\n", s->usage);
  if (s->about) fprintf(f, "%s\n", s->about);
  const int col = 25;
  if (!s->titles) fputs("options:\n", f);
  for (int t = 0; s->tables[t]; ++t) {
    if (s->titles && s->titles[t]) fprintf(f, "%s%s:\n", t ? "\n" : "", s->titles[t]);
    for (const cli_opt* o = s->tables[t]; o->kind != CLI_END; ++o) {
      char label[128];
      snprintf(label, sizeof label, "  %s%s%s%s%s", o->alias ? o->alias : "", o->alias ? ", " : "",
               o->name, o->arg ? " " : "", o->arg ? o->arg : "");
      const int n = (int)strlen(label);
      fputs(label, f);
      if (n + 2 > col) {
        fprintf(f, "\n%*s", col, "");
        wrap(f, o->help ? o->help : "", col, col);
      } else {
        fprintf(f, "%*s", col - n, "");
        wrap(f, o->help ? o->help : "", col, col);
      }
    }
  }
  fprintf(f, "  -h, --help%*sthis help\n", col - 12, "");
  if (s->more) {
    fputc('\n', f);
    s->more(f);
  }
  if (s->epilog) fprintf(f, "\n%s", s->epilog);
}

int cli_design_config(const char* yaml_path, const cli_design_opts* d, ht_config** out) {
  *out = NULL;
  if (!d->params && d->sets.n == 0) return CLI_OK;
  const cli_run_spec spec = {.yaml_path = yaml_path, .params_path = d->params, .sets = d->sets.v,
                             .nsets = d->sets.n, .set_opt = "--design-set", .params_opt = "--design-params"};
  return cli_run_make_config(&spec, out);
}
