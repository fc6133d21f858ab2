/* text_table.c -- the studies' text tables (text_table.h). */
#include "text_table.h"

static void sep(ht_text_table* t) {
  if (t->at > 0) fputs(t->sep, t->f);
}

void ht_text_header(ht_text_table* t) {
  if (!t->f) return;
  for (t->at = 0; t->at < t->ncols; ++t->at) {
    sep(t);
    fprintf(t->f, "%*s", t->cols[t->at].width, t->cols[t->at].name);
  }
  ht_text_end(t, "");
}

void ht_text_cell(ht_text_table* t, double v, const char* mark) {
  if (!t->f || t->at >= t->ncols) return;
  const ht_text_col* c = &t->cols[t->at];
  sep(t);
  fprintf(t->f, c->conv == 'g' ? "%*.*g%s" : "%*.*f%s", c->width, c->prec, v, mark ? mark : "");
  t->at++;
}

void ht_text_blank(ht_text_table* t) {
  if (!t->f || t->at >= t->ncols) return;
  sep(t);
  fprintf(t->f, "%*s", t->cols[t->at].width, "-");
  t->at++;
}

void ht_text_end(ht_text_table* t, const char* note) {
  t->at = 0;
  if (!t->f) return;
  fprintf(t->f, "%s\n", note ? note : "");
  fflush(t->f);
}
