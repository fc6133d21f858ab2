/* hydrotherm_core.h -- what libhydrotherm_core provides (CMake hydrotherm::core):
 * the world and its components, the control law as an object, the parameters
 * and scenarios (ht_config, without YAML files), the thesis bench's assembly
 * and the radiator models.  A program that needs only the physics includes
 * this header and links libhydrotherm_core.  hydrotherm.h includes it. */
#ifndef HYDROTHERM_CORE_H
#define HYDROTHERM_CORE_H

#include "hydrotherm/hydrotherm_base.h"
#include "hydrotherm/hydrotherm_controller.h"
#include "hydrotherm/hydrotherm_world.h"
#include "hydrotherm/hydrotherm_radiator.h"
#include "hydrotherm/hydrotherm_config.h"
#include "hydrotherm/hydrotherm_rig.h"

#endif /* HYDROTHERM_CORE_H */
