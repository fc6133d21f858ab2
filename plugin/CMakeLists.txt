# plugin/: the library, one target per folder.
#
# Each folder is an OBJECT library whose include path names only the folders
# it may use (USES), so a wrong include fails the build:
#   base      error formatting, version                     uses: -
#   control   the control law objects, PID, schedules        uses: base
#   world     the Simbody plant, the model and run data,
#             the runners, the Simbody plugin (C++)          uses: control, base,
#                                                            mechanics, hydraulics, thermal, cvode
#   scenario  the key table, --set, ht_config (no YAML)      uses: control, base
#   rig       the thesis bench assembled from a scenario     uses: scenario, control, base, world/api
#   yaml      scenario files (libyaml)                       uses: scenario, control, base
#   io        bench I/O: Modbus, replay, register maps,
#             the bench loop, the virtual bench              uses: rig, scenario, control, base
#   output    results files (libmatio) and plots             uses: base
#   linear    the linear plant, Bode, the LQI law (LAPACK)   uses: world/api, rig, scenario, control, base
#   studies   lag, characterization, campaign, --jobs pool   uses: world/api, rig, scenario, output,
#                                                            control, base
#   calib     targets files, the least-squares fit (GSL)     uses: scenario, control, base
# They make two shared libraries:
#   libhydrotherm_core  base, control, world, scenario, rig with mechanics/,
#                       hydraulics/, thermal/ and libht_cvode: needs Simbody only
#   libhydrotherm       all of them (yaml, io, output, linear, studies, calib too)
# A program that uses only the physics links hydrotherm::core: no libyaml,
# libmodbus or libmatio.  Both export only ht_* (and the C++ hydrotherm::
# plugin classes).
set(P ${CMAKE_CURRENT_SOURCE_DIR})
set(HT_PUB ${PROJECT_SOURCE_DIR}/include)

function(ht_part name)
  cmake_parse_arguments(A "" "" "SOURCES;USES;LINK" ${ARGN})
  add_library(${name} OBJECT ${A_SOURCES})
  target_include_directories(${name} PRIVATE ${HT_PUB} ${A_USES})
  target_compile_options(${name} PRIVATE ${HT_WARN})
  if(A_LINK)
    target_link_libraries(${name} PRIVATE ${A_LINK})
  endif()
endfunction()

# Debian builds Simbody without NDEBUG, and Simbody's inline StateImpl code
# changes struct layout with NDEBUG (CacheEntryInfo's debug members).  C++ that
# includes Simbody headers must therefore be compiled without NDEBUG, whatever
# the build type, or Simbody's own calls land on our inline copies with the
# other layout and crash in realizeTopology.  Only ht_* symbols are exported,
# so no inline Simbody code of ours can interpose on Simbody's.
set(HT_SIMBODY_CXX $<$<COMPILE_LANGUAGE:CXX>:-UNDEBUG> $<$<COMPILE_LANGUAGE:CXX>:-fvisibility-inlines-hidden>)

ht_part(ht_base SOURCES ${P}/base/base.c ${P}/base/files.c ${P}/base/json.c USES ${P}/base)
ht_part(ht_control SOURCES ${P}/control/controller.c ${P}/control/pid.c ${P}/control/schedule.c
  USES ${P}/control ${P}/base)
ht_part(ht_mechanics SOURCES ${PROJECT_SOURCE_DIR}/mechanics/ht_rotors.cpp
  USES ${PROJECT_SOURCE_DIR}/mechanics ${PROJECT_SOURCE_DIR}/hydraulics LINK ${Simbody_LIBRARIES})
target_compile_options(ht_mechanics PRIVATE ${HT_SIMBODY_CXX})
ht_part(ht_world SOURCES ${P}/world/world.cpp ${P}/world/plant.cpp ${P}/world/simbody_plugin.cpp
  ${P}/world/radiator_api.c
  USES ${P}/world ${P}/world/api ${P}/control ${P}/base ${P}/cvode ${PROJECT_SOURCE_DIR}/mechanics
  ${PROJECT_SOURCE_DIR}/hydraulics ${PROJECT_SOURCE_DIR}/thermal LINK ${Simbody_LIBRARIES})
target_compile_options(ht_world PRIVATE ${HT_SIMBODY_CXX})
ht_part(ht_scenario SOURCES ${P}/scenario/config.c USES ${P}/scenario ${P}/control ${P}/base)
ht_part(ht_rig SOURCES ${P}/rig/bench.c USES ${P}/rig ${P}/scenario ${P}/control ${P}/base ${P}/world/api)
ht_part(ht_yaml SOURCES ${P}/scenario/config_yaml.c USES ${P}/scenario ${P}/control ${P}/base
  LINK PkgConfig::YAML)
ht_part(ht_io SOURCES ${P}/io/regmap.c ${P}/io/io_modbus.c ${P}/io/io_replay.c ${P}/io/bench_loop.c
  ${P}/io/virtual_bench.c USES ${P}/io ${P}/rig ${P}/scenario ${P}/control ${P}/base)
ht_part(ht_output SOURCES ${P}/output/results.c ${P}/output/plot.c USES ${P}/output ${P}/base)
# LAPACK (liblapack-dev): dgeev/zgesv of the linear model, the LQI design
find_package(LAPACK REQUIRED)
ht_part(ht_linear SOURCES ${P}/linear/linear.c ${P}/linear/lq.c ${P}/linear/lqi.c ${P}/linear/mpc.c
  ${P}/linear/boxqp.c
  USES ${P}/linear ${P}/world/api ${P}/rig ${P}/scenario ${P}/control ${P}/base)
# studies: lag (Figure 3.6), characterization (Figure 3.5), the campaign of
# Tables 4.3/4.4, and the worker pool of --jobs
ht_part(ht_studies SOURCES ${P}/studies/pool.c ${P}/studies/study.c ${P}/studies/lag.c
  ${P}/studies/characterize.c ${P}/studies/campaign.c
  USES ${P}/studies ${P}/world/api ${P}/rig ${P}/scenario ${P}/output ${P}/control ${P}/base)
# GSL (libgsl-dev): the calibration's nonlinear least squares (plugin/calib)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
ht_part(ht_calib SOURCES ${P}/calib/targets.c ${P}/calib/fit.c
  USES ${P}/calib ${P}/scenario ${P}/control ${P}/base LINK PkgConfig::YAML PkgConfig::GSL)
if(MODBUS_FOUND)
  target_link_libraries(ht_io PRIVATE PkgConfig::MODBUS)
  target_compile_definitions(ht_io PRIVATE HT_HAVE_MODBUS=1)
endif()
if(MATIO_FOUND)
  target_link_libraries(ht_output PRIVATE PkgConfig::MATIO)
  target_compile_definitions(ht_output PRIVATE HT_HAVE_MATIO=1)
  target_link_libraries(ht_linear PRIVATE PkgConfig::MATIO)
  target_compile_definitions(ht_linear PRIVATE HT_HAVE_MATIO=1)
endif()

# The ABI: exactly the functions the public headers declare (and the C++
# plugin classes of simbody.hpp), listed from the headers at configure time;
# internal ht_* functions stay local.
file(GLOB HT_PUBLIC_H CONFIGURE_DEPENDS ${HT_PUB}/hydrotherm/*.h)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${HT_PUBLIC_H})  # a changed header re-lists
set(HT_ABI)
foreach(h ${HT_PUBLIC_H})
  file(READ ${h} _text)
  string(REGEX MATCHALL "[^a-zA-Z0-9_]ht_[a-z0-9_]+[ \t]*\\(" _calls "${_text}")
  foreach(c ${_calls})
    string(REGEX REPLACE "^[^h]*(ht_[a-z0-9_]+).*" "\\1" c "${c}")
    list(APPEND HT_ABI ${c})
  endforeach()
endforeach()
list(REMOVE_DUPLICATES HT_ABI)
list(SORT HT_ABI)
list(JOIN HT_ABI ";\n    " _abi)
set(HT_EXPORTS ${CMAKE_CURRENT_BINARY_DIR}/exports.map)
file(WRITE ${HT_EXPORTS}.in "/* generated from include/hydrotherm/*.h by plugin/CMakeLists.txt */\n{\n  global:\n    ${_abi};\n    extern \"C++\" {\n      hydrotherm::*;\n    };\n  local:\n    *;\n};\n")
configure_file(${HT_EXPORTS}.in ${HT_EXPORTS} COPYONLY)

set(HT_CORE_OBJECTS $<TARGET_OBJECTS:ht_base> $<TARGET_OBJECTS:ht_control> $<TARGET_OBJECTS:ht_mechanics>
  $<TARGET_OBJECTS:ht_world> $<TARGET_OBJECTS:ht_scenario> $<TARGET_OBJECTS:ht_rig>)
set(HT_REST_OBJECTS $<TARGET_OBJECTS:ht_yaml> $<TARGET_OBJECTS:ht_io> $<TARGET_OBJECTS:ht_output>
  $<TARGET_OBJECTS:ht_linear> $<TARGET_OBJECTS:ht_studies> $<TARGET_OBJECTS:ht_calib>)
# libhydrotherm_core: the physics and the control law alone.  libhydrotherm:
# everything (it carries the core's objects too, so that no internal function
# has to cross a library boundary); a program links one of them.
add_library(hydrotherm_core SHARED ${HT_CORE_OBJECTS})
add_library(hydrotherm_lib SHARED ${HT_CORE_OBJECTS} ${HT_REST_OBJECTS})
# The same objects as a static archive for the tests and benchmarks, which
# also call internal functions.
add_library(hydrotherm_internal STATIC ${HT_CORE_OBJECTS} ${HT_REST_OBJECTS})
target_include_directories(hydrotherm_internal PUBLIC ${HT_PUB})
target_link_libraries(hydrotherm_internal PUBLIC ht_cvode ht_hydraulics ht_thermal ${Simbody_LIBRARIES}
  PkgConfig::YAML LAPACK::LAPACK PkgConfig::GSL ${M_LIB})
set_target_properties(hydrotherm_core PROPERTIES OUTPUT_NAME hydrotherm_core
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} LINK_DEPENDS ${HT_EXPORTS})
set_target_properties(hydrotherm_lib PROPERTIES OUTPUT_NAME hydrotherm
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} LINK_DEPENDS ${HT_EXPORTS})
foreach(t hydrotherm_core hydrotherm_lib)
  target_include_directories(${t} PUBLIC $<BUILD_INTERFACE:${HT_PUB}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_options(${t} PRIVATE -Wl,--version-script=${HT_EXPORTS} -Wl,--no-undefined)
  target_link_libraries(${t} PRIVATE ht_cvode ht_hydraulics ht_thermal ${Simbody_LIBRARIES} ${M_LIB})
endforeach()
target_link_libraries(hydrotherm_lib PRIVATE PkgConfig::YAML LAPACK::LAPACK PkgConfig::GSL)
if(MODBUS_FOUND)
  target_link_libraries(hydrotherm_lib PRIVATE PkgConfig::MODBUS)
  target_link_libraries(hydrotherm_internal PUBLIC PkgConfig::MODBUS)
endif()
if(MATIO_FOUND)
  target_link_libraries(hydrotherm_lib PRIVATE PkgConfig::MATIO)
  target_link_libraries(hydrotherm_internal PUBLIC PkgConfig::MATIO)
endif()
