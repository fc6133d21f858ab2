/* fuzz_set_arg.c -- the --set parser (ht_config_set_arg).
 *
 * The input is split at newlines into arguments applied in turn.  Properties:
 * a refused argument changes nothing and says why in one line; an accepted
 * one leaves its key inside the documented range (an enumeration at an
 * integer code) and ht_config_get returns it. */
#include "fuzz_util.h"

#include "config.h"

#include <math.h>

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 4096) return 0;
  char* text = malloc(size + 1);
  if (!text) return 0;
  memcpy(text, data, size);
  text[size] = '\0';
  ht_config* c = ht_config_create();
  ht_config* before = ht_config_clone(c);
  char* save = NULL;
  for (char* arg = strtok_r(text, "\n", &save); arg; arg = strtok_r(NULL, "\n", &save)) {
    char err[512] = "";
    memcpy(before, c, sizeof *c);
    const int rc = ht_config_set_arg(c, arg, err, sizeof err);
    if (rc != HT_OK) {
      HT_FUZZ_CHECK(memcmp(c, before, sizeof *c) == 0, "'%s' refused but changed", arg);
      HT_FUZZ_CHECK(err[0] != '\0', "'%s' refused without a message", arg);
      /* the message quotes the argument; it is one line when the argument is */
      HT_FUZZ_CHECK(strchr(arg, '\r') || ht_fuzz_one_line(err), "message '%s'", err);
      continue;
    }
    const char* eq = strchr(arg, '=');
    HT_FUZZ_CHECK(eq != NULL, "'%s' accepted without '='", arg);
    char key[128];
    snprintf(key, sizeof key, "%.*s", (int)(eq - arg), arg);
    const ht_key_info* k = ht_key_find(key);
    HT_FUZZ_CHECK(k != NULL, "'%s' accepted an unknown key", arg);
    double v = NAN;
    HT_FUZZ_CHECK(ht_config_get(c, key, &v) == HT_OK, "get %s", key);
    HT_FUZZ_CHECK(isfinite(v) && v >= k->min && v <= k->max, "'%s' gave %g", arg, v);
    const int id = (int)(k - ht_key_at(0));
    if (ht_key_enum_count(id)) HT_FUZZ_CHECK(v == floor(v), "'%s' gave %g", arg, v);
  }
  ht_config_free(&before);
  ht_config_free(&c);
  free(text);
  return 0;
}
