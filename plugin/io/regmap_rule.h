/* regmap_rule.h -- inside plugin/io: the register map's rule, shared by
 * regmap.c (the built-in map, checks, encoding, map files: no world) and
 * regmap_model.c (a model's map: the world's channels). */
#ifndef HT_REGMAP_RULE_H
#define HT_REGMAP_RULE_H

#include "hydrotherm/hydrotherm_bench.h"

/* How a channel kind goes on the wire (regmap.c's table; NULL: not carried). */
typedef struct wire {
  int sensor, kind;
  ht_reg_type type;
  double scale, lo, hi;
} wire;
const wire* ht_regmap_wire_(int sensor, int kind);
/* The kind and role of a named signal through the thesis binding (-1: the
 * bench's own signal). */
int ht_regmap_named_kind_(int sig, int* role);
int ht_regmap_is_sensor_(const ht_regmap* m, int sig);
int ht_regmap_width_(ht_reg_type t);
void ht_regmap_put_(ht_regmap* m, int sig, ht_reg_table t, int addr, ht_reg_type type, double scale,
                    double offset, double lo, double hi);
/* The lines of a map file over m as it is (not checked); a name that is no
 * entry of m and for which is_channel says yes becomes a channel entry. */
int ht_regmap_load_(ht_regmap* m, const char* path, int (*is_channel)(const void* ctx, const char* name),
                    const void* ctx, char* err, size_t n);

/* Where the layout puts inject (outside the command block; after the
 * block when a model's commands reach it) and a model's channel commands
 * (after seq); the most registers one write (FC16) carries, so the longest
 * command block. */
enum { HT_REG_INJECT_ADDR = 16, HT_REG_CHANNEL_CMD_LO = 8, HT_REG_MAX_WRITE = 123 };

#endif
