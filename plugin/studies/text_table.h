/* text_table.h -- inside plugin/studies: the text tables the studies print
 * as their points come (lag's sweep, characterize's grid): right-aligned
 * columns of fixed width, a separator before every column but the first, a
 * cell's mark right after its number ('?' for a point that did not settle),
 * '-' for a cell without a value, a row's note at its end; each row flushed
 * as it ends.  A table on no stream (f NULL) prints nothing. */
#ifndef HT_TEXT_TABLE_H
#define HT_TEXT_TABLE_H

#include <stdio.h>

typedef struct ht_text_col {
  const char* name; /* the header's word                               */
  int width, prec;  /* the cell's printf width and precision            */
  char conv;        /* 'f' or 'g'                                        */
} ht_text_col;

typedef struct ht_text_table {
  FILE* f;
  const char* sep;  /* between two columns                               */
  const ht_text_col* cols;
  int ncols;
  int at;           /* the next cell's column in the row                 */
} ht_text_table;

/* The header: each column's name right-aligned in its width. */
void ht_text_header(ht_text_table* t);
/* The row's next cell: v (its column's width, precision, conversion), then mark. */
void ht_text_cell(ht_text_table* t, double v, const char* mark);
/* The row's next cell without a value: '-'. */
void ht_text_blank(ht_text_table* t);
/* Ends the row (a short row ends where it is): note, a new line, flushed. */
void ht_text_end(ht_text_table* t, const char* note);

#endif
