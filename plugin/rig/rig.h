/* rig.h -- the thesis bench assembled from a configuration (internal; programs
 * call ht_bench_build and ht_bench_controller_create of the public API). */
#ifndef HT_RIG_H
#define HT_RIG_H

#include "config.h"
#include "hydrotherm/hydrotherm_rig.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The controller parameters of the thesis bench from a configuration. */
void ht_bench_controller_params(const ht_config* c, ht_controller_params* p);

#ifdef __cplusplus
}
#endif
#endif
