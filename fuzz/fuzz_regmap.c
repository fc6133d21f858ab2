/* fuzz_regmap.c -- the register-map loader (ht_regmap_load), through a
 * scratch file.
 *
 * Properties: a refused map says why in one line; an accepted map passes
 * ht_regmap_check, fits HT_REG_MAX_ADDR, and every signal it places encodes
 * and decodes inside its table without touching registers past its size. */
#include "fuzz_util.h"
#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_bench.h"

#include <math.h>

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 65536) return 0;
  const char* path = ht_fuzz_scratch("regmap", data, size);
  ht_regmap m;
  ht_regmap_default(&m);
  char err[512] = "";
  const int rc = ht_regmap_load(&m, path, err, sizeof err);
  if (rc != HT_OK) {
    HT_FUZZ_CHECK(ht_fuzz_one_line(err), "message '%s'", err);
    return 0;
  }
  HT_FUZZ_CHECK(ht_regmap_check(&m, err, sizeof err) == HT_OK, "loaded but check says %s", err);
  for (int t = 0; t < 2; ++t) {
    const int n = ht_regmap_table_size(&m, (ht_reg_table)t);
    HT_FUZZ_CHECK(n >= 0 && n <= HT_REG_MAX_ADDR + 2, "table %d size %d", t, n);
  }
  for (int sig = 0; sig < HT_REG_NSIGNALS; ++sig) {
    const ht_reg_entry* e = &m.e[sig];
    if (!e->present) continue;
    const int n = ht_regmap_table_size(&m, e->table);
    /* exactly the table's registers, so ASan sees any write past them */
    uint16_t* regs = calloc((size_t)n ? (size_t)n : 1, sizeof *regs);
    if (!regs) abort();
    const double probe[] = {e->lo, e->hi, 0.5 * (e->lo + e->hi), -1e300, 1e300, NAN};
    for (size_t i = 0; i < sizeof probe / sizeof probe[0]; ++i) {
      ht_regmap_encode(&m, sig, probe[i], regs);
      int ok = 0;
      (void)ht_regmap_decode(&m, sig, regs, &ok);
    }
    ht_regmap_encode_full_scale(&m, sig, regs);
    int ok = 1;
    (void)ht_regmap_decode(&m, sig, regs, &ok);
    free(regs);
  }
  return 0;
}
