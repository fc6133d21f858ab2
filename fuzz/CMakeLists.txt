# fuzz/ -- libFuzzer targets of the parsers (clang only).
#
# Standalone (what tools/test.sh --fuzz and docs/testing.md use):
#   cmake -S fuzz -B build-fuzz -DCMAKE_C_COMPILER=clang && cmake --build build-fuzz
# From the top-level project (HT_FUZZ, with the tests): builds this directory
# with clang as an external project and adds the ctest `fuzz_smoke`, a few
# thousand executions per target; it is skipped when clang or libFuzzer is absent.
cmake_minimum_required(VERSION 3.18)

if(CMAKE_SOURCE_DIR STREQUAL CMAKE_CURRENT_SOURCE_DIR)
  project(hydrotherm_fuzz C)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "fuzz/ needs clang (libFuzzer): -DCMAKE_C_COMPILER=clang")
  endif()
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1)
  pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
  set(CMAKE_C_STANDARD 11)
  if(NOT CMAKE_BUILD_TYPE)
    set(CMAKE_BUILD_TYPE RelWithDebInfo)
  endif()
  set(src ${CMAKE_CURRENT_SOURCE_DIR}/..)
  set(san -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  # the code under test, instrumented for coverage; io_modbus.c only for
  # ht_io_open (built without libmodbus: the network side is not fuzzed here)
  add_library(ht_fuzz_parsers STATIC ${src}/plugin/scenario/config.c ${src}/plugin/scenario/config_yaml.c
    ${src}/plugin/io/regmap.c ${src}/plugin/io/io_replay.c ${src}/plugin/io/io_modbus.c
    ${src}/plugin/base/base.c ${src}/plugin/base/files.c ${src}/plugin/control/schedule.c
    ${src}/plugin/calib/targets.c)
  target_include_directories(ht_fuzz_parsers PUBLIC ${src}/include ${src}/plugin/scenario ${src}/plugin/io
    ${src}/plugin/control ${src}/plugin/base ${src}/plugin/calib)
  target_compile_options(ht_fuzz_parsers PUBLIC ${san} -fsanitize=fuzzer-no-link
    PRIVATE -Wall -Wextra -Wno-unused-parameter -Wno-unused-function)
  find_package(Threads REQUIRED)
  target_link_libraries(ht_fuzz_parsers PUBLIC PkgConfig::YAML Threads::Threads m)
  # calib: the targets-file reader and its series reader (plugin/calib/targets.c)
  foreach(t scenario set_arg regmap replay calib)
    add_executable(fuzz_${t} fuzz_${t}.c)
    target_compile_options(fuzz_${t} PRIVATE -Wall -Wextra -Werror)
    target_link_libraries(fuzz_${t} PRIVATE ht_fuzz_parsers)
    target_link_options(fuzz_${t} PRIVATE ${san} -fsanitize=fuzzer)
  endforeach()
  # the sweep's journal rows (plugin/studies/sweep_row.c, with the number format of plugin/base/json.c)
  add_executable(fuzz_sweep_journal fuzz_sweep_journal.c ${src}/plugin/studies/sweep_row.c
                 ${src}/plugin/base/json.c)
  target_compile_options(fuzz_sweep_journal PRIVATE -Wall -Wextra -Werror)
  target_link_libraries(fuzz_sweep_journal PRIVATE ht_fuzz_parsers)
  target_link_options(fuzz_sweep_journal PRIVATE ${san} -fsanitize=fuzzer)
  # the bench console's request policy (plugin/view/policy.c: plain C)
  add_executable(fuzz_view fuzz_view.c ${src}/plugin/view/policy.c)
  target_compile_options(fuzz_view PRIVATE -Wall -Wextra -Werror)
  target_link_libraries(fuzz_view PRIVATE ht_fuzz_parsers)
  target_link_options(fuzz_view PRIVATE ${san} -fsanitize=fuzzer)
  # the virtual bench's request policy: fuzz_vbench.c includes
  # plugin/io/virtual_bench.c with HT_VBENCH_POLICY_ONLY (no plant, no
  # server); libmodbus answers on a socketpair
  add_executable(fuzz_vbench fuzz_vbench.c)
  target_compile_options(fuzz_vbench PRIVATE -Wall -Wextra -Werror -Wno-unused-parameter)
  target_compile_definitions(fuzz_vbench PRIVATE HT_HAVE_MODBUS=1)
  target_link_libraries(fuzz_vbench PRIVATE ht_fuzz_parsers PkgConfig::MODBUS)
  target_link_options(fuzz_vbench PRIVATE ${san} -fsanitize=fuzzer)
  return()
endif()

# --- from the top-level project ------------------------------------------------
find_program(HT_CLANG NAMES clang clang-16 clang-15 clang-14)
set(HT_FUZZ_OK OFF)
if(HT_CLANG)
  # libFuzzer is a separate package on Debian (libclang-rt-*-dev): try a link
  set(_probe ${CMAKE_CURRENT_BINARY_DIR}/probe.c)
  file(WRITE ${_probe} "#include <stdint.h>\n#include <stddef.h>\nint LLVMFuzzerTestOneInput(const uint8_t* d, size_t n) { (void)d; (void)n; return 0; }\n")
  execute_process(COMMAND ${HT_CLANG} -fsanitize=fuzzer,address,undefined ${_probe}
      -o ${CMAKE_CURRENT_BINARY_DIR}/probe
    RESULT_VARIABLE _rc OUTPUT_QUIET ERROR_QUIET)
  if(_rc EQUAL 0)
    set(HT_FUZZ_OK ON)
  endif()
endif()
if(HT_FUZZ_OK)
  include(ExternalProject)
  ExternalProject_Add(ht_fuzz_targets
    SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}
    BINARY_DIR ${CMAKE_CURRENT_BINARY_DIR}/targets
    CMAKE_ARGS -DCMAKE_C_COMPILER=${HT_CLANG} -DCMAKE_BUILD_TYPE=RelWithDebInfo
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON)
  add_test(NAME fuzz_smoke
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run.sh ${CMAKE_CURRENT_BINARY_DIR}/targets -runs=3000)
  set_tests_properties(fuzz_smoke PROPERTIES COST 7) # a long one starts first (tests/CMakeLists.txt)
else()
  message(STATUS "fuzz: no clang with libFuzzer (packages clang, libclang-rt-14-dev): fuzz_smoke is skipped")
  add_test(NAME fuzz_smoke COMMAND sh -c "echo 'skipped: no clang with libFuzzer (install clang and libclang-rt-14-dev)'; exit 77")
  set_tests_properties(fuzz_smoke PROPERTIES SKIP_RETURN_CODE 77)
endif()
