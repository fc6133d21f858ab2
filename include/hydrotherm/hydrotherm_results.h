/* hydrotherm_results.h -- Result files: CSV, MAT (libmatio) and plots (gnuplot).
 * Included by hydrotherm.h; programs include hydrotherm.h only. */
#ifndef HYDROTHERM_RESULTS_H
#define HYDROTHERM_RESULTS_H

#include "hydrotherm/hydrotherm.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef __cplusplus
}
#endif
#endif
