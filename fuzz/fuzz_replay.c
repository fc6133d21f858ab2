/* fuzz_replay.c -- the replay reader (ht_io_open("replay:FILE")), through a
 * scratch file.
 *
 * Properties: a refused file says why in one line and leaves the ht_io
 * empty; an accepted one serves reads at any time (before, inside and after
 * the data, and going back), takes commands and closes. */
#include "fuzz_util.h"
#include "hydrotherm/hydrotherm.h"
#include "hydrotherm/hydrotherm_bench.h"

#include <math.h>

int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size > 262144) return 0;
  const char* path = ht_fuzz_scratch("replay", data, size);
  char uri[300], err[512] = "";
  snprintf(uri, sizeof uri, "replay:%s", path);
  ht_io io = {0};
  const int rc = ht_io_open(uri, NULL, &io, err, sizeof err);
  if (rc != HT_OK) {
    HT_FUZZ_CHECK(ht_fuzz_one_line(err), "message '%s'", err);
    HT_FUZZ_CHECK(io.ops == NULL, "refused but left ops");
    return 0;
  }
  HT_FUZZ_CHECK(io.ops && io.ops->read_sensors && io.ops->close, "accepted without ops");
  const double times[] = {-1e300, 0.0, 0.5, 1.0, 10.0, 1e3, 1e300, 2.0, NAN, -INFINITY, INFINITY};
  for (size_t i = 0; i < sizeof times / sizeof times[0]; ++i) {
    ht_sensors s;
    memset(&s, 0, sizeof s);
    (void)io.ops->read_sensors(io.content, times[i], &s);
  }
  ht_actuators a;
  memset(&a, 0, sizeof a);
  if (io.ops->write_actuators) (void)io.ops->write_actuators(io.content, 1.0, &a);
  (void)ht_io_errmsg(&io);
  ht_io_close(&io);
  HT_FUZZ_CHECK(io.ops == NULL, "close left ops");
  return 0;
}
