/* hydrotherm_radiator.h -- Radiator heat-exchanger models: effectiveness-NTU and Nusselt cross-flow.
 * Included by hydrotherm.h; programs include hydrotherm.h only. */
#ifndef HYDROTHERM_RADIATOR_H
#define HYDROTHERM_RADIATOR_H

#include "hydrotherm/hydrotherm.h"

#ifdef __cplusplus
extern "C" {
#endif

#ifdef __cplusplus
}
#endif
#endif
