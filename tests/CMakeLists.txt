# Every tests/test_*.c is a cmocka program run by ctest.  They may use the
# public API and the internal headers: they link hydrotherm_internal, the
# library's objects as a static archive (the shared libraries export the
# public API only).
find_package(cmocka REQUIRED)
find_package(Threads REQUIRED)
file(GLOB HT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
# the internal C headers tests may use (the C++ world headers are not among them)
set(HT_TEST_INTERNAL_INCLUDES ${PROJECT_SOURCE_DIR}/plugin/base ${PROJECT_SOURCE_DIR}/plugin/control
  ${PROJECT_SOURCE_DIR}/plugin/scenario ${PROJECT_SOURCE_DIR}/plugin/rig ${PROJECT_SOURCE_DIR}/plugin/world/api
  ${PROJECT_SOURCE_DIR}/plugin/io ${PROJECT_SOURCE_DIR}/plugin/output ${PROJECT_SOURCE_DIR}/plugin/linear
  ${PROJECT_SOURCE_DIR}/plugin/view)
foreach(src ${HT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${HT_TEST_INTERNAL_INCLUDES} ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${HT_WARN})
  target_link_libraries(${name} PRIVATE hydrotherm_internal cmocka Threads::Threads ${M_LIB})
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT
    "HT_SOURCE_DIR=${PROJECT_SOURCE_DIR};HT_BINARY_DIR=${PROJECT_BINARY_DIR};HT_CLI=$<TARGET_FILE:hydrotherm>")
endforeach()
# Shell-level tests of the command-line program: tests/cli_*.sh
file(GLOB HT_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli_*.sh)
# Their Python (tests/lib.sh's HT_PY) is the one CMake found (Debian's
# /usr/bin/python3): a python3 first on the PATH may be a pyenv shim, which
# costs 0.35 CPU s a start against 0.02 s, and the tests start about 100.
set(HT_SH_ENV)
if(Python3_EXECUTABLE)
  list(APPEND HT_SH_ENV "HT_PY=${Python3_EXECUTABLE}")
endif()
if(HT_SANITIZE)  # programs built by the tests against the library need the same runtime
  list(APPEND HT_SH_ENV "HT_EXAMPLE_CFLAGS=-fsanitize=address,undefined")
endif()
foreach(src ${HT_CLI_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${src} $<TARGET_FILE:hydrotherm> ${PROJECT_SOURCE_DIR})
  if(HT_SH_ENV)
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "${HT_SH_ENV}")
  endif()
endforeach()
# test_results and test_run read MAT files back with libmatio's own reader.
foreach(t test_results test_run)
  if(TARGET ${t})
    if(MATIO_FOUND)
      target_link_libraries(${t} PRIVATE PkgConfig::MATIO)
    else()
      set_tests_properties(${t} PROPERTIES DISABLED TRUE)
    endif()
  endif()
endforeach()
# The Simbody plugin (include/hydrotherm/simbody.hpp): C++ programs that
# include Simbody headers are compiled without NDEBUG (see the top-level
# CMakeLists.txt), as a user's would be.
add_executable(test_simbody_plugin test_simbody_plugin.cpp)
target_include_directories(test_simbody_plugin PRIVATE ${PROJECT_SOURCE_DIR}/include ${Simbody_INCLUDE_DIR})
target_compile_options(test_simbody_plugin PRIVATE ${HT_WARN} -UNDEBUG)
target_link_libraries(test_simbody_plugin PRIVATE hydrotherm_lib ${Simbody_LIBRARIES} cmocka)
add_test(NAME test_simbody_plugin COMMAND test_simbody_plugin)
# examples/simbody: the fan through a gear stage and a compliant shaft; checks itself
# (hydrotherm_core alone: it brings Simbody and -UNDEBUG, as the installed
# hydrotherm::core does for examples/simbody/CMakeLists.txt)
add_executable(example_fan_gear ${PROJECT_SOURCE_DIR}/examples/simbody/fan_gear.cpp)
target_compile_options(example_fan_gear PRIVATE ${HT_WARN})
target_link_libraries(example_fan_gear PRIVATE hydrotherm_core)
# 200 s: Test 1 starts the fan at about 175 s; at 200 s its motor turns 228 rpm
# (the check wants > 100 rpm and the gear ratio within 2 %)
add_test(NAME example_fan_gear COMMAND example_fan_gear 200 1.5 50 0.1)
# test_vbench_server talks to the virtual bench through libmodbus's own client;
# test_vbench_batch sends it requests that arrive in one segment (the same client)
foreach(t test_vbench_server test_vbench_batch)
  if(TARGET ${t})
    if(MODBUS_FOUND)
      target_link_libraries(${t} PRIVATE PkgConfig::MODBUS)
    else()
      set_target_properties(${t} PROPERTIES EXCLUDE_FROM_ALL TRUE)
      set_tests_properties(${t} PROPERTIES DISABLED TRUE)
    endif()
  endif()
endforeach()
# test_io_modbus drives the libmodbus client backend (not built without libmodbus).
if(TARGET test_io_modbus AND NOT MODBUS_FOUND)
  set_tests_properties(test_io_modbus PROPERTIES DISABLED TRUE)
endif()
# The layers (plugin/CMakeLists.txt): include paths per folder, and the physics
# library without libyaml/libmodbus/libmatio.
set(HT_LAYER_ENV)
foreach(part base control world scenario rig io output linear studies calib fmu fmi2)
  list(APPEND HT_LAYER_ENV "INC_${part}=$<JOIN:$<TARGET_PROPERTY:ht_${part},INCLUDE_DIRECTORIES>,:>")
endforeach()
# the program: its own include path and what the library hands it
list(APPEND HT_LAYER_ENV "INC_cli=$<JOIN:$<TARGET_PROPERTY:hydrotherm,INCLUDE_DIRECTORIES>;$<TARGET_PROPERTY:hydrotherm_lib,INTERFACE_INCLUDE_DIRECTORIES>,:>")
add_test(NAME cli_layers COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers.sh ${CMAKE_C_COMPILER}
  $<TARGET_FILE:hydrotherm_core> ${PROJECT_SOURCE_DIR})
if(HT_SANITIZE)
  list(APPEND HT_LAYER_ENV "HT_EXAMPLE_CFLAGS=-fsanitize=address,undefined")
endif()
set_tests_properties(cli_layers PROPERTIES ENVIRONMENT "${HT_LAYER_ENV}")
# The layer table's edges on the objects (nm: each layer calls only the layers
# it may use) and in docs/architecture.md
add_test(NAME cli_layers_symbols COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/layers_symbols.sh
  ${PROJECT_BINARY_DIR}/plugin/layers.txt ${PROJECT_SOURCE_DIR})
# test_linear reads the linear model's MAT file back with libmatio.
if(TARGET test_linear AND MATIO_FOUND)
  target_link_libraries(test_linear PRIVATE PkgConfig::MATIO)
  target_compile_definitions(test_linear PRIVATE HT_HAVE_MATIO=1)
endif()
# test_bench_hostile runs `hydrotherm bench` against a hostile Modbus/TCP bench
# of its own (raw sockets): nothing to run without libmodbus.
if(TARGET test_bench_hostile AND NOT MODBUS_FOUND)
  set_tests_properties(test_bench_hostile PROPERTIES DISABLED TRUE)
endif()
# test_bench_roles serves a model on the virtual bench: libmodbus on both sides.
if(TARGET test_bench_roles AND NOT MODBUS_FOUND)
  set_tests_properties(test_bench_roles PROPERTIES DISABLED TRUE)
endif()

# The slow tests: `tools/test.sh` leaves them out for a quick run (about 120 s
# of ctest on a quiet 2-core machine); `tools/test.sh --all` (CI and the
# README's test command) runs them.  They are the LQI/MPC designs on every test
# of the campaign (test_lqi, cli_lqi), the robustness matrix and the poppet
# cycle, and three checks of the build and the install rather than of the
# code a developer changes most (cli_install: an install and its examples
# built against it; cli_layers: every layer's include path compiled; the
# browser test of the bench console, below).
set(HT_SLOW_TESTS test_lqi test_margins_delay cli_lqi cli_poppet_cycle cli_robust cli_install cli_layers)
set_tests_properties(${HT_SLOW_TESTS} PROPERTIES LABELS slow)

# The Python package (python/): pytest on Debian's python3 against the module
# in build/python and the program built here (python/tests: the package's
# results against the CLI's, bit for bit).  The full-length runs are slow.
# One entry, not one per file: each pytest pays about 1 CPU s of start-up
# (python3, pytest, the module, pandas, matplotlib), and with COST (below) the
# entry starts first, so that its length is no bound on the suite's.
if(HT_PYTHON)
  set(HT_PY_TEST_ENV "PYTHONPATH=${PROJECT_BINARY_DIR}/python;HT_CLI=$<TARGET_FILE:hydrotherm>;HT_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONDONTWRITEBYTECODE=1;MPLBACKEND=Agg")
  add_test(NAME python_pytest COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
    -m "not slow" ${PROJECT_SOURCE_DIR}/python/tests)
  add_test(NAME python_pytest_slow COMMAND ${Python3_EXECUTABLE} -m pytest -q -p no:cacheprovider
    -m slow ${PROJECT_SOURCE_DIR}/python/tests)
  set_tests_properties(python_pytest python_pytest_slow PROPERTIES ENVIRONMENT "${HT_PY_TEST_ENV}")
  set_tests_properties(python_pytest_slow PROPERTIES LABELS slow)
endif()
# The notebook (examples/python/tour.ipynb) executed cell by cell by Debian's
# jupyter-nbconvert (kernel: /usr/bin/python3); a failing cell fails the test.
if(HT_PYTHON)
  find_program(HT_NBCONVERT jupyter-nbconvert)
  if(HT_NBCONVERT)
    add_test(NAME python_notebook COMMAND ${HT_NBCONVERT} --to notebook --execute
      --ExecutePreprocessor.timeout=900 --output-dir ${PROJECT_BINARY_DIR}/python/notebooks
      ${PROJECT_SOURCE_DIR}/examples/python/tour.ipynb)
    set_tests_properties(python_notebook PROPERTIES LABELS slow ENVIRONMENT
      "PYTHONPATH=${PROJECT_BINARY_DIR}/python;PYDEVD_DISABLE_FILE_VALIDATION=1;PYTHONDONTWRITEBYTECODE=1")
  else()
    message(STATUS "jupyter-nbconvert not found: the notebook test (python_notebook) is left out")
  endif()
endif()
# cli_dl hides libmatio and libmicrohttpd in a mount namespace: skips (77) where unshare -m is refused
if(TEST cli_dl)
  set_tests_properties(cli_dl PROPERTIES SKIP_RETURN_CODE 77)
endif()
# the browser test of the bench console skips (77) without chromium and selenium
if(TEST cli_view)
  set_tests_properties(cli_view PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS slow)
endif()

# The FMU (fmu/, docs/fmu.md): Test 1's FMU written at build time by
# hydrotherm_add_fmu (cmake/hydrotherm_fmu.cmake); tests/fmu.sh copies it out
# of the build tree, checks the archive and its XML against the standard's
# rules (fmu_check.py), the libraries it resolves (ldd, LD_LIBRARY_PATH
# empty), and runs it through a test importer of its own (fmu_importer.c:
# dlopen, nothing of hydrotherm linked) against `hydrotherm run`.  fmu: 300 s
# of Test 1; fmu_full: the whole 2000 s (slow).
add_executable(fmu_importer fmu_importer.c)
target_include_directories(fmu_importer PRIVATE ${PROJECT_SOURCE_DIR}/fmu/fmi)
target_compile_options(fmu_importer PRIVATE ${HT_WARN})
target_link_libraries(fmu_importer PRIVATE ${CMAKE_DL_LIBS} Threads::Threads ${M_LIB})
add_executable(fmu3_importer fmu3_importer.c)
target_include_directories(fmu3_importer PRIVATE ${PROJECT_SOURCE_DIR}/fmu/fmi)
target_compile_options(fmu3_importer PRIVATE ${HT_WARN})
target_link_libraries(fmu3_importer PRIVATE ${CMAKE_DL_LIBS} ${M_LIB})
hydrotherm_add_fmu(fmu_test1 SCENARIO ${PROJECT_SOURCE_DIR}/examples/thesis/test01.yaml
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/Test1.fmu)
hydrotherm_add_fmu(fmu3_test1 SCENARIO ${PROJECT_SOURCE_DIR}/examples/thesis/test01.yaml FMI_VERSION 3
  OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/fmi3/Test1.fmu)
foreach(t fmu fmu_full)
  add_test(NAME ${t} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fmu.sh $<TARGET_FILE:hydrotherm>
    ${PROJECT_SOURCE_DIR} $<TARGET_FILE:fmu_importer> ${CMAKE_CURRENT_BINARY_DIR}/Test1.fmu
    ${PROJECT_BINARY_DIR} $<IF:$<STREQUAL:${t},fmu>,300,2000>
    $<TARGET_FILE:fmu3_importer> ${CMAKE_CURRENT_BINARY_DIR}/fmi3/Test1.fmu)
endforeach()
set_tests_properties(fmu_full PROPERTIES LABELS slow TIMEOUT 1500)

# The longest quick tests start first: ctest -j starts tests in decreasing
# COST when it has no timings of its own yet (a new build tree; later it uses
# Testing/Temporary/CTestCostData.txt), so that none of them is left to run
# alone at the end.  The values: CPU seconds of each test measured on a loaded
# 2-core machine (/usr/bin/time around ctest -R), rounded.  mpc_cost_events
# (bench/) and fuzz_smoke (fuzz/) get theirs where they are added.
foreach(tc python_pytest:23 cli_one_controller:14 test_mpc:12 test_calib:11 cli_sweep:9 fmu:8
    cli_options:7 cli_figures:7 cli_one_law:6 cli_margins:6 cli_studies_hostile:6 cli_bench_modbus:6)
  string(REPLACE ":" ";" tc ${tc})
  list(GET tc 0 t)
  list(GET tc 1 c)
  if(TEST ${t})
    set_tests_properties(${t} PROPERTIES COST ${c})
  endif()
endforeach()
