# bench/: ht_bench (Test 1 + campaign, Simbody vs the plain-C yardstick) and
# ht_rhs_cost (RHS cost per path, for callgrind).  bench/run.sh drives both.
# Nothing here is a test: no timing is ever asserted.
set(HT_BENCH_INCLUDES
  ${PROJECT_SOURCE_DIR}/plugin/base ${PROJECT_SOURCE_DIR}/plugin/control ${PROJECT_SOURCE_DIR}/plugin/scenario
  ${PROJECT_SOURCE_DIR}/plugin/rig ${PROJECT_SOURCE_DIR}/plugin/cvode ${PROJECT_SOURCE_DIR}/include
  ${PROJECT_SOURCE_DIR}/hydraulics ${PROJECT_SOURCE_DIR}/thermal)

# The yardstick calls CVODE only through libht_cvode (never -lsundials_*: the
# program also links libhydrotherm, i.e. Simbody's old SUNDIALS copy).
add_library(ht_yardstick STATIC yardstick.c)
target_include_directories(ht_yardstick PUBLIC ${HT_BENCH_INCLUDES})
target_compile_options(ht_yardstick PRIVATE ${HT_WARN})
target_link_libraries(ht_yardstick PUBLIC hydrotherm_internal ${M_LIB})

add_executable(ht_bench bench_main.c)
target_compile_options(ht_bench PRIVATE ${HT_WARN})
target_compile_definitions(ht_bench PRIVATE
  HT_BENCH_EXAMPLES_DIR="${PROJECT_SOURCE_DIR}/examples/thesis")
target_link_libraries(ht_bench PRIVATE ht_yardstick hydrotherm_internal ${M_LIB})

add_executable(ht_rhs_cost rhs_cost.c)
target_compile_options(ht_rhs_cost PRIVATE ${HT_WARN})
target_link_libraries(ht_rhs_cost PRIVATE ht_yardstick hydrotherm_internal ${M_LIB})

add_executable(ht_model_cost model_cost.c)
target_compile_options(ht_model_cost PRIVATE ${HT_WARN})
target_link_libraries(ht_model_cost PRIVATE hydrotherm_lib ${M_LIB})

# the MPC's solve time per sample (plugin/linear/mpc.h for the solve count)
add_executable(ht_mpc_cost mpc_cost.c)
target_compile_options(ht_mpc_cost PRIVATE ${HT_WARN})
target_include_directories(ht_mpc_cost PRIVATE ${PROJECT_SOURCE_DIR}/plugin/linear)
target_link_libraries(ht_mpc_cost PRIVATE hydrotherm_internal ${M_LIB})

# a scheduled MPC's point model against the plant from a run's state (a step
# of each command; docs/control.md, the preview across a switch)
add_executable(ht_mpc_step_gain mpc_step_gain.c)
target_compile_options(ht_mpc_step_gain PRIVATE ${HT_WARN})
target_include_directories(ht_mpc_step_gain PRIVATE ${PROJECT_SOURCE_DIR}/plugin/linear)
target_link_libraries(ht_mpc_step_gain PRIVATE hydrotherm_internal ${M_LIB})

# what a sweep point costs besides its run: new data on a shared model, a new
# model (bench/README.md)
add_executable(ht_sweep_cost sweep_cost.c)
target_compile_options(ht_sweep_cost PRIVATE ${HT_WARN})
target_link_libraries(ht_sweep_cost PRIVATE hydrotherm_lib ${M_LIB})

# its timed MPC is the law (the PWM edges and the reference forwarded):
# tests/mpc_cost_events.sh
if(HT_BUILD_TESTS)
  add_test(NAME mpc_cost_events COMMAND bash ${PROJECT_SOURCE_DIR}/tests/mpc_cost_events.sh
    $<TARGET_FILE:ht_mpc_cost> $<TARGET_FILE:hydrotherm> ${PROJECT_SOURCE_DIR})
  set_tests_properties(mpc_cost_events PROPERTIES COST 10) # a long one starts first (tests/CMakeLists.txt)
endif()
