/* fmu_internal.h -- what the FMU writer's files share (fmu/, layer fmu) */
#ifndef HT_FMU_INTERNAL_H
#define HT_FMU_INTERNAL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "hydrotherm/hydrotherm_config.h"
#include "hydrotherm/hydrotherm_world.h"

/* 1 for the key the Boolean parameter external_control stands for
 * (control: the scenario's law or external commands), which is no p.KEY. */
int ht_fmu_key_is_switch(const ht_key_info* k);
/* Metric i of HT_FMU_METRIC_LIST. */
double ht_fmu_metric_value(const ht_metrics* m, int i);

/* A store-only ZIP archive (PKWARE APPNOTE: local headers, central
 * directory, end record; CRC-32 of each member), written to f. */
typedef struct ht_zip ht_zip;
ht_zip* ht_zip_open(FILE* f);
/* Adds a member; HT_OK or HT_EFILE / HT_ENOMEM. */
int ht_zip_add(ht_zip* z, const char* name, const void* data, size_t len);
/* Writes the central directory and frees z (not f). */
int ht_zip_close(ht_zip* z);
uint32_t ht_crc32(const void* data, size_t len);

/* Sets the DT_RUNPATH (or DT_RPATH) of an ELF64 shared object held in
 * memory to "$ORIGIN" (the string is shortened in place).  HT_OK, or
 * HT_EINVAL when the bytes are not such an object. */
int ht_elf_set_origin_runpath(unsigned char* elf, size_t len);

#endif
