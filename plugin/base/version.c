/* version.c -- the version and the git revision (hydrotherm_base.h), from the
 * header cmake/ht_revision.cmake writes at build time: the version is the top
 * CMakeLists.txt's project(VERSION), the one place it is written. */
#include "hydrotherm/hydrotherm_base.h"
#include "ht_version_info.h"

const char* ht_version(void) { return HT_VERSION; }
const char* ht_revision(void) { return HT_REVISION; }
