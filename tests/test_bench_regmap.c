/* test_bench_regmap.c -- the register map and the replay backend.
 *
 * Subtests: the built-in map is valid; values round-trip within half a count;
 * 32-bit values honour the word order; a raw full scale (open thermocouple)
 * and a value outside the valid range decode as not ok; commands are clamped
 * to their range before encoding; maps that overlap, put a signal in the
 * wrong table, or would write outside a command's range are refused; the
 * example map file loads; a replay file is served as a step function.
 */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cmocka.h>

#include "hydrotherm/hydrotherm.h"

static void test_default_valid(void** st) {
  (void)st;
  ht_regmap m;
  char err[512] = "";
  ht_regmap_default(&m);
  assert_int_equal(ht_regmap_check(&m, err, sizeof err), HT_OK);
  assert_int_equal(ht_regmap_table_size(&m, HT_REG_INPUT), 15);
  assert_int_equal(ht_regmap_table_size(&m, HT_REG_HOLDING), 17);
}

static void test_roundtrip(void** st) {
  (void)st;
  ht_regmap m;
  ht_regmap_default(&m);
  uint16_t in[32] = {0}, hold[32] = {0};
  int ok = 0;
  assert_int_equal(ht_regmap_encode(&m, HT_RS_T_ENGINE, 322.123, in), 0);
  assert_true(fabs(ht_regmap_decode(&m, HT_RS_T_ENGINE, in, &ok) - 322.123) <= 0.005 + 1e-12);
  assert_true(ok);
  ht_regmap_encode(&m, HT_RS_T_S, 1234.567, in);
  assert_int_equal(in[0], (uint16_t)(1234567u >> 16)); /* high word first */
  assert_int_equal(in[1], (uint16_t)(1234567u & 0xFFFF));
  assert_true(fabs(ht_regmap_decode(&m, HT_RS_T_S, in, NULL) - 1234.567) < 1e-9);
  m.low_word_first = 1;
  ht_regmap_encode(&m, HT_RS_T_S, 1234.567, in);
  assert_int_equal(in[1], (uint16_t)(1234567u >> 16));
  assert_true(fabs(ht_regmap_decode(&m, HT_RS_T_S, in, NULL) - 1234.567) < 1e-9);
  m.low_word_first = 0;
  /* commands: clamped to [lo, hi] before encoding */
  assert_int_equal(ht_regmap_encode(&m, HT_RC_U_FAN, 12.0, hold), 1);
  assert_int_equal(hold[0], 10000);
  assert_int_equal(ht_regmap_encode(&m, HT_RC_U_PUMP, -1.0, hold), 1);
  assert_int_equal(hold[1], 0);
  assert_int_equal(ht_regmap_encode(&m, HT_RC_U_PUMP, NAN, hold), 1);
  assert_int_equal(hold[1], 0);
  assert_int_equal(ht_regmap_encode(&m, HT_RC_U_PUMP, 7.5, hold), 0);
  assert_true(fabs(ht_regmap_decode(&m, HT_RC_U_PUMP, hold, NULL) - 7.5) < 1e-12);
}

static void test_out_of_range(void** st) {
  (void)st;
  ht_regmap m;
  ht_regmap_default(&m);
  uint16_t in[32] = {0};
  int ok = 1;
  ht_regmap_encode_full_scale(&m, HT_RS_T_ENGINE, in);
  assert_int_equal(in[2], 0xFFFF);
  ht_regmap_decode(&m, HT_RS_T_ENGINE, in, &ok);
  assert_false(ok); /* an open thermocouple */
  ht_regmap_encode(&m, HT_RS_T_ENGINE, 100.0, in); /* below the valid 250 K */
  ht_regmap_decode(&m, HT_RS_T_ENGINE, in, &ok);
  assert_false(ok);
  ht_regmap_encode(&m, HT_RS_T_ENGINE, 300.0, in);
  ht_regmap_decode(&m, HT_RS_T_ENGINE, in, &ok);
  assert_true(ok);
}

static int load_text(const char* text, char* err, size_t n) {
  char path[] = "/tmp/ht_regmap_XXXXXX";
  const int fd = mkstemp(path);
  if (fd < 0) return -100;
  FILE* f = fdopen(fd, "w");
  fputs(text, f);
  fclose(f);
  ht_regmap m;
  const int rc = ht_regmap_load(&m, path, err, n);
  unlink(path);
  return rc;
}

static void test_refused(void** st) {
  (void)st;
  char err[512];
  /* 10 V at 0.1 mV per count needs 100000 counts: outside u16 */
  assert_int_equal(load_text("u_fan_V holding 0 u16 0.0001 0 0 10\n", err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "outside the register type"));
  /* 12 V is outside the command's 0-10 V */
  assert_int_equal(load_text("u_pump_V holding 1 u16 0.001 0 0 12\n", err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "outside the command's range"));
  /* overlap with T_engine_K at input 2 */
  assert_int_equal(load_text("T_radiator_K input 2 u16 0.01 0 250 450\n", err, sizeof err), HT_EINVAL);
  assert_non_null(strstr(err, "overlap"));
  /* a sensor in the holding registers */
  assert_int_equal(load_text("fan_rpm holding 40 u16 0.1 0 0 5000\n", err, sizeof err), HT_EINVAL);
  /* injection inside the command block */
  assert_int_equal(load_text("inject holding 7 u16 1 0 0 65535\nseq holding 8 u32 1 0 0 4294967295\n", err,
                             sizeof err),
                   HT_EINVAL);
  assert_int_equal(load_text("T_engine_K none\n", err, sizeof err), HT_EINVAL); /* required */
  assert_int_equal(load_text("bogus input 1 u16 1 0 0 1\n", err, sizeof err), HT_EPARSE);
  assert_int_equal(load_text("fan_rpm input 40 u17 0.1 0 0 5000\n", err, sizeof err), HT_EPARSE);
  assert_int_equal(load_text("# a valid override\nfan_rpm input 40 u32 0.01 0 0 5000\n", err, sizeof err), HT_OK);
}

static void test_example_map(void** st) {
  (void)st;
  const char* src = getenv("HT_SOURCE_DIR");
  char path[4096], err[512] = "";
  snprintf(path, sizeof path, "%s/examples/bench/io-module.map", src ? src : ".");
  ht_regmap m;
  assert_int_equal(ht_regmap_load(&m, path, err, sizeof err), HT_OK);
  assert_int_equal(m.low_word_first, 1);
  uint16_t in[200] = {0}, hold[400] = {0};
  int ok = 0;
  ht_regmap_encode(&m, HT_RS_T_ENGINE, 322.15, in); /* 0.1 degC counts */
  assert_int_equal((int16_t)in[100], 490);
  assert_true(fabs(ht_regmap_decode(&m, HT_RS_T_ENGINE, in, &ok) - 322.15) < 1e-9 && ok);
  ht_regmap_encode(&m, HT_RC_Q_HEATER, 7000.0, hold); /* 2 kW heater stages */
  assert_int_equal(hold[202], 4);
}

static void test_replay(void** st) {
  (void)st;
  char path[] = "/tmp/ht_replay_XXXXXX";
  const int fd = mkstemp(path);
  assert_true(fd >= 0);
  FILE* f = fdopen(fd, "w");
  fputs("# a bench log\nt_s,T_engine_K,other,fan_rpm\n0,300,1,0\n1,301,1,100\n2,302,1,200\n", f);
  fclose(f);
  char uri[64], err[512] = "";
  snprintf(uri, sizeof uri, "replay:%s", path);
  ht_io io;
  assert_int_equal(ht_io_open(uri, NULL, &io, err, sizeof err), HT_OK);
  ht_sensors s;
  assert_int_equal(io.ops->read_sensors(io.content, 0.5, &s), 0);
  assert_true(s.T_engine_K == 300 && s.fan_rpm == 0);
  io.ops->read_sensors(io.content, 1.0, &s);
  assert_true(s.T_engine_K == 301 && s.fan_rpm == 100);
  io.ops->read_sensors(io.content, 99, &s);
  assert_true(s.T_engine_K == 302);
  ht_actuators a;
  memset(&a, 0, sizeof a);
  assert_int_equal(io.ops->write_actuators(io.content, 1.0, &a), 0);
  ht_io_close(&io);
  assert_null(io.ops);
  unlink(path);
  assert_int_equal(ht_io_open("replay:/nonexistent/x.csv", NULL, &io, err, sizeof err), HT_EFILE);
  assert_int_equal(ht_io_open("serial:/dev/ttyS0", NULL, &io, err, sizeof err), HT_EINVAL);
  assert_int_equal(ht_io_open("modbus-tcp://127.0.0.1", NULL, &io, err, sizeof err), HT_EINVAL);
}

/* Writes text to a temporary file; path receives its name. */
static void write_tmp(char* path, const char* text) {
  const int fd = mkstemp(path);
  assert_true(fd >= 0);
  FILE* f = fdopen(fd, "w");
  fputs(text, f);
  fclose(f);
}

/* Each bad row is refused at open, naming the file, the line and the column
 * (or the field count); a good file with a missing column reads NaN there. */
static void test_replay_strict(void** st) {
  (void)st;
  static const struct {
    const char* row;
    const char* says;
  } bad[] = {
      {"0,330,,302,0,600", ":3: column 3 (T_radiator_K): '' is not a finite number"},
      {"0,330,320,302,0", ":3: 5 fields, the header has 6 columns"},
      {"0,330,320,302,0,600,7", ":3: 7 fields, the header has 6 columns"},
      {"0,330abc,320,302,0,600", ":3: column 2 (T_engine_K): '330abc' is not a finite number"},
      {"0,1e400,320,302,0,600", ":3: column 2 (T_engine_K): '1e400' is not a finite number"},
      {"0,inf,320,302,0,600", ":3: column 2 (T_engine_K): 'inf' is not a finite number"},
      {"0,330,320,302,0,9000", ":3: column 6 (pump_rpm): 9000 is outside the valid range [0, 5000]"},
      {"0,100,320,302,0,600", ":3: column 2 (T_engine_K): 100 is outside the valid range [250, 450]"},
      {"-1,330,320,302,0,600", ":3: column 1 (t_s): '-1': expected a finite time >= 0"},
      {"nan,330,320,302,0,600", ":3: column 1 (t_s): 'nan': expected a finite time >= 0"},
  };
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; ++i) {
    char path[] = "/tmp/ht_replay_XXXXXX", text[256], uri[64], err[512] = "";
    snprintf(text, sizeof text, "# log\nt_s,T_engine_K,T_radiator_K,T_ambient_K,fan_rpm,pump_rpm\n%s\n",
             bad[i].row);
    write_tmp(path, text);
    snprintf(uri, sizeof uri, "replay:%s", path);
    ht_io io;
    assert_int_equal(ht_io_open(uri, NULL, &io, err, sizeof err), HT_EPARSE);
    print_message("%s\n", err);
    assert_non_null(strstr(err, path));
    assert_non_null(strstr(err, bad[i].says));
    unlink(path);
  }
  /* a header without T_engine_K, a header named twice */
  const char* hdr[] = {"t_s,fan_rpm\n0,0\n", "t_s,T_engine_K,T_engine_K\n0,300,300\n"};
  for (int i = 0; i < 2; ++i) {
    char path[] = "/tmp/ht_replay_XXXXXX", uri[64], err[512] = "";
    write_tmp(path, hdr[i]);
    snprintf(uri, sizeof uri, "replay:%s", path);
    ht_io io;
    assert_int_equal(ht_io_open(uri, NULL, &io, err, sizeof err), HT_EPARSE);
    assert_non_null(strstr(err, i == 0 ? "no T_engine_K column" : "appears twice"));
    unlink(path);
  }
  /* nan (a period without a reading in a bench log) is kept; absent columns read NaN */
  char path[] = "/tmp/ht_replay_XXXXXX", uri[64], err[512] = "";
  write_tmp(path, "t_s,T_engine_K,fan_rpm\n0,330,600\n1,nan,610\n");
  snprintf(uri, sizeof uri, "replay:%s", path);
  ht_io io;
  assert_int_equal(ht_io_open(uri, NULL, &io, err, sizeof err), HT_OK);
  ht_sensors s;
  assert_int_equal(io.ops->read_sensors(io.content, 0, &s), 0);
  assert_true(s.T_engine_K == 330 && s.fan_rpm == 600 && isnan(s.T_radiator_K) && isnan(s.pump_rpm));
  assert_int_equal(io.ops->read_sensors(io.content, 1, &s), 0);
  assert_true(isnan(s.T_engine_K) && s.fan_rpm == 610);
  ht_io_close(&io);
  unlink(path);
}

static void test_map_directory_refused(void** st) {
  (void)st;
  ht_regmap m;
  char err[512] = "";
  assert_int_equal(ht_regmap_load(&m, "/tmp", err, sizeof err), HT_EFILE);
  assert_non_null(strstr(err, "/tmp: is a directory"));
}

int main(void) {
  const struct CMUnitTest tests[] = {
      cmocka_unit_test(test_default_valid), cmocka_unit_test(test_roundtrip),
      cmocka_unit_test(test_out_of_range),  cmocka_unit_test(test_refused),
      cmocka_unit_test(test_example_map),   cmocka_unit_test(test_replay),
      cmocka_unit_test(test_replay_strict), cmocka_unit_test(test_map_directory_refused),
  };
  return cmocka_run_group_tests(tests, NULL, NULL);
}
