# Every tests/test_*.c is a cmocka program run by ctest.  They may use the
# public API (hydrotherm_lib) and the pure C modules and internal headers.
find_package(cmocka REQUIRED)
find_package(Threads REQUIRED)
file(GLOB HT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.c)
foreach(src ${HT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/plugin ${PROJECT_SOURCE_DIR}/include ${CMAKE_CURRENT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${HT_WARN})
  target_link_libraries(${name} PRIVATE hydrotherm_lib ht_hydraulics ht_thermal cmocka Threads::Threads ${M_LIB})
  add_test(NAME ${name} COMMAND ${name} WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT
    "HT_SOURCE_DIR=${PROJECT_SOURCE_DIR};HT_BINARY_DIR=${PROJECT_BINARY_DIR};HT_CLI=$<TARGET_FILE:hydrotherm>")
endforeach()
# Shell-level tests of the command-line program: tests/cli_*.sh
file(GLOB HT_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli_*.sh)
foreach(src ${HT_CLI_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${src} $<TARGET_FILE:hydrotherm> ${PROJECT_SOURCE_DIR})
  if(HT_SANITIZE)  # programs built by the tests against the library need the same runtime
    set_tests_properties(${name} PROPERTIES ENVIRONMENT "HT_EXAMPLE_CFLAGS=-fsanitize=address,undefined")
  endif()
endforeach()
# test_results reads MAT files back with libmatio's own reader.
if(TARGET test_results)
  if(MATIO_FOUND)
    target_link_libraries(test_results PRIVATE PkgConfig::MATIO)
  else()
    set_tests_properties(test_results PROPERTIES DISABLED TRUE)
  endif()
endif()
# The Simbody plugin (include/hydrotherm/simbody.hpp): C++ programs that
# include Simbody headers are compiled without NDEBUG (see the top-level
# CMakeLists.txt), as a user's would be.
add_executable(test_simbody_plugin test_simbody_plugin.cpp)
target_include_directories(test_simbody_plugin PRIVATE ${PROJECT_SOURCE_DIR}/include ${Simbody_INCLUDE_DIR})
target_compile_options(test_simbody_plugin PRIVATE ${HT_WARN} -UNDEBUG)
target_link_libraries(test_simbody_plugin PRIVATE hydrotherm_lib ${Simbody_LIBRARIES} cmocka)
add_test(NAME test_simbody_plugin COMMAND test_simbody_plugin)
# examples/simbody: the fan through a gear stage and a compliant shaft; checks itself
add_executable(example_fan_gear ${PROJECT_SOURCE_DIR}/examples/simbody/fan_gear.cpp)
target_include_directories(example_fan_gear PRIVATE ${PROJECT_SOURCE_DIR}/include ${Simbody_INCLUDE_DIR})
target_compile_options(example_fan_gear PRIVATE ${HT_WARN} -UNDEBUG)
target_link_libraries(example_fan_gear PRIVATE hydrotherm_lib ${Simbody_LIBRARIES})
add_test(NAME example_fan_gear COMMAND example_fan_gear 250 1.5 50 0.1)
# test_linear reads the linear model's MAT file back with libmatio.
if(TARGET test_linear AND MATIO_FOUND)
  target_link_libraries(test_linear PRIVATE PkgConfig::MATIO)
  target_compile_definitions(test_linear PRIVATE HT_HAVE_MATIO=1)
endif()
