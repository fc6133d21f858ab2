/* run.h -- the run layer's inside: what a sink is (hydrotherm_run.h has the
 * contract). */
#ifndef HT_RUN_INTERNAL_H
#define HT_RUN_INTERNAL_H

#include "hydrotherm/hydrotherm_run.h"

struct ht_sink {
  const ht_sink_ops* ops; /* its callbacks (borrowed, static)               */
  void* content;          /* its data (owned when ops->free is given)       */
  long every;             /* samples it takes (0: the run's)                */
  int final_row;          /* it also takes the end state                    */
  long rows;              /* rows it took in the last run                   */
  char err[1024];         /* its last error ("" none)                       */
};

#endif
