# plugin/: the library, one target per folder.
#
# The layers: ONE table (ht_layer below).  Each row is a layer:
#   HEADERS  its public headers (include/hydrotherm/)
#   DIR      its folder of internal headers (plugin/DIR unless absolute),
#            which a layer that USES it gets; OWN: more folders of its own
#   USES     the layers whose internal and public headers it may include and
#            whose functions it may call
#   API      the layers whose public headers only it may include and whose
#            public functions it may call
# A layer's include path (ht_part) is its own folders, the DIRs of its USES,
# and build/plugin/include-<layer>/ holding exactly the public headers of
# itself, its USES and its API (symlinks made at configure time), never
# include/ itself: a wrong include fails to compile.  tests/layers.sh checks
# the include paths; tests/layers_symbols.sh checks that each layer's objects
# call only functions of itself, its USES and its API, and that
# docs/architecture.md ("Layers") lists these edges.  The edges are the real
# graph: every one is a call or a type a layer's sources use.
#
# They make two shared libraries:
#   libhydrotherm_core  base, control, world, scenario, rig with mechanics/,
#                       hydraulics/, thermal/ and libht_cvode: needs Simbody
#                       only; its header is hydrotherm_core.h
#   libhydrotherm       all of them (yaml, io, output, linear, studies, calib
#                       too); hydrotherm.h and the feature headers
# A program that uses only the physics links hydrotherm::core: no libyaml,
# libmodbus or libmatio.  Both export only ht_* (and the C++ hydrotherm::
# plugin classes).
set(P ${CMAKE_CURRENT_SOURCE_DIR})
set(HT_PUB ${PROJECT_SOURCE_DIR}/include)
set(HT_LAYERS)
macro(ht_layer name)
  cmake_parse_arguments(L "" "" "HEADERS;DIR;OWN;USES;API" ${ARGN})
  list(APPEND HT_LAYERS ${name})
  set(HT_LAYER_${name}_HEADERS ${L_HEADERS})
  set(HT_LAYER_${name}_USES ${L_USES})
  set(HT_LAYER_${name}_API ${L_API})
  foreach(_v DIR OWN)
    set(HT_LAYER_${name}_${_v})
    foreach(_d ${L_${_v}})
      if(NOT IS_ABSOLUTE ${_d})
        set(_d ${P}/${_d})
      endif()
      list(APPEND HT_LAYER_${name}_${_v} ${_d})
    endforeach()
  endforeach()
endmacro()

#        layer      public headers (HEADERS), internal headers (DIR, OWN)
#                   USES: may use (internal and public)
#                   API:  may use (public only)
ht_layer(hydraulics DIR ${PROJECT_SOURCE_DIR}/hydraulics)
ht_layer(thermal    DIR ${PROJECT_SOURCE_DIR}/thermal)
ht_layer(cvode      DIR cvode)
ht_layer(mechanics  DIR ${PROJECT_SOURCE_DIR}/mechanics
                    USES hydraulics)
ht_layer(base       HEADERS hydrotherm_base.h hydrotherm_files.h       DIR base)
ht_layer(control    HEADERS hydrotherm_controller.h                    DIR control
                    USES base)
ht_layer(world      HEADERS hydrotherm_world.h hydrotherm_radiator.h simbody.hpp DIR world/api OWN world
                    USES control base cvode mechanics hydraulics thermal)
ht_layer(scenario   HEADERS hydrotherm_config.h                        DIR scenario
                    USES control base)
ht_layer(yaml       HEADERS hydrotherm_config_yaml.h                   DIR scenario
                    USES scenario control base)
ht_layer(rig        HEADERS hydrotherm_rig.h                           DIR rig
                    USES world scenario control base)
ht_layer(io         HEADERS hydrotherm_bench.h                         DIR io
                    USES rig scenario control base
                    API world)
ht_layer(output     HEADERS hydrotherm_results.h                       DIR output
                    USES base)
ht_layer(linear     HEADERS hydrotherm_linear.h hydrotherm_control.h   DIR linear
                    USES world rig scenario control base)
ht_layer(studies    HEADERS hydrotherm_studies.h                       DIR studies
                    USES world rig scenario control base
                    API yaml linear run output)
ht_layer(run        HEADERS hydrotherm_run.h                           DIR run
                    USES base
                    API world scenario control output linear)
ht_layer(calib      HEADERS hydrotherm_calib.h                         DIR calib
                    USES yaml scenario control base
                    API world linear studies)
ht_layer(view       HEADERS hydrotherm_view.h                          DIR view
                    USES base)
# fmu/: the FMU writer (in libhydrotherm) and the FMU's own shared object
# (libhydrotherm_fmi2, linked to libhydrotherm): public API only
ht_layer(fmu        HEADERS hydrotherm_fmu.h                           DIR ${PROJECT_SOURCE_DIR}/fmu
                    API world scenario yaml control linear run base)
ht_layer(fmi2       DIR ${PROJECT_SOURCE_DIR}/fmu/fmi
                    API fmu world scenario yaml control linear run base)
ht_layer(fmi3       DIR ${PROJECT_SOURCE_DIR}/fmu/fmi
                    API fmu world scenario yaml control linear run base)

# Every public header belongs to exactly one layer.
file(GLOB _all_pub RELATIVE ${HT_PUB}/hydrotherm CONFIGURE_DEPENDS ${HT_PUB}/hydrotherm/*.h ${HT_PUB}/hydrotherm/*.hpp)
set(_owned)
foreach(l ${HT_LAYERS})
  list(APPEND _owned ${HT_LAYER_${l}_HEADERS})
endforeach()
# the umbrellas: hydrotherm.h (everything a program has always included) and
# hydrotherm_core.h (libhydrotherm_core's); no layer's include path has them
list(APPEND _owned hydrotherm.h hydrotherm_core.h)
foreach(h ${_all_pub})
  list(FIND _owned ${h} _i)
  if(_i LESS 0)
    message(FATAL_ERROR "include/hydrotherm/${h} is in no layer of plugin/CMakeLists.txt")
  endif()
endforeach()

# ht_part(LAYER SOURCES ... [LINK ...]): the OBJECT library ht_LAYER, with the
# include path of its row of the table.
function(ht_part name)
  cmake_parse_arguments(A "" "" "SOURCES;LINK" ${ARGN})
  set(_inc ${CMAKE_CURRENT_BINARY_DIR}/include-${name})
  file(REMOVE_RECURSE ${_inc})
  file(MAKE_DIRECTORY ${_inc}/hydrotherm)
  set(_dirs ${HT_LAYER_${name}_DIR} ${HT_LAYER_${name}_OWN})
  set(_headers ${HT_LAYER_${name}_HEADERS})
  foreach(u ${HT_LAYER_${name}_USES})
    list(APPEND _dirs ${HT_LAYER_${u}_DIR})
    list(APPEND _headers ${HT_LAYER_${u}_HEADERS})
  endforeach()
  foreach(u ${HT_LAYER_${name}_API})
    list(APPEND _headers ${HT_LAYER_${u}_HEADERS})
  endforeach()
  list(REMOVE_DUPLICATES _dirs)
  foreach(h ${_headers})
    file(CREATE_LINK ${HT_PUB}/hydrotherm/${h} ${_inc}/hydrotherm/${h} SYMBOLIC)
  endforeach()
  add_library(ht_${name} OBJECT ${A_SOURCES})
  target_include_directories(ht_${name} PRIVATE ${_inc} ${_dirs})
  target_compile_options(ht_${name} PRIVATE ${HT_WARN})
  if(A_LINK)
    target_link_libraries(ht_${name} PRIVATE ${A_LINK})
  endif()
endfunction()

# Debian builds Simbody without NDEBUG, and Simbody's inline StateImpl code
# changes struct layout with NDEBUG (CacheEntryInfo's debug members).  C++ that
# includes Simbody headers must therefore be compiled without NDEBUG, whatever
# the build type, or Simbody's own calls land on our inline copies with the
# other layout and crash in realizeTopology.  Only ht_* symbols are exported,
# so no inline Simbody code of ours can interpose on Simbody's.
set(HT_SIMBODY_CXX $<$<COMPILE_LANGUAGE:CXX>:-UNDEBUG> $<$<COMPILE_LANGUAGE:CXX>:-fvisibility-inlines-hidden>)

ht_part(base SOURCES ${P}/base/base.c ${P}/base/version.c ${P}/base/files.c ${P}/base/json.c
                     ${P}/base/meta.c ${P}/base/dl.c)
# Libraries that one feature needs are opened at its first use (base/dl.c):
# the stubs of plugin/dl/, compiled into the layer that calls the library,
# have the library header's prototypes and call through dlopen/dlsym.  Not
# linked, libmatio (MAT files) and libmicrohttpd (the bench console) with
# their HDF5, curl and GnuTLS chains are 40 of the 64 libraries the program
# loaded at every start.  ht_dl_soname(VAR LIB): the soname dlopen asks for,
# read from the library the build found.
function(ht_dl_soname var lib)
  execute_process(COMMAND ${CMAKE_OBJDUMP} -p ${lib} OUTPUT_VARIABLE _p RESULT_VARIABLE _rc)
  string(REGEX MATCH "SONAME +([^ \n]+)" _m "${_p}")
  if(NOT _rc EQUAL 0 OR NOT CMAKE_MATCH_1)
    message(FATAL_ERROR "ht_dl_soname: no SONAME in ${lib} (${CMAKE_OBJDUMP} -p)")
  endif()
  set(${var} ${CMAKE_MATCH_1} PARENT_SCOPE)
endfunction()
# the one library of an imported pkg-config target LIB named NAME
function(ht_dl_lib_of var target name)
  get_target_property(_libs ${target} INTERFACE_LINK_LIBRARIES)
  foreach(l ${_libs})
    if(l MATCHES "/lib${name}\\.so")
      ht_dl_soname(_s ${l})
      set(${var} ${_s} PARENT_SCOPE)
      return()
    endif()
  endforeach()
  message(FATAL_ERROR "ht_dl_lib_of: ${target} links no lib${name}.so (${_libs})")
endfunction()
# version.c's header (HT_VERSION, HT_REVISION): cmake/ht_revision.cmake runs at
# every build and rewrites it only when the git revision changed
find_package(Git QUIET)
set(HT_VERSION_INFO ${PROJECT_BINARY_DIR}/generated/ht_version_info.h)
add_custom_target(ht_revision
  COMMAND ${CMAKE_COMMAND} -DHT_SOURCE_DIR=${PROJECT_SOURCE_DIR} -DHT_GIT=${GIT_EXECUTABLE}
    -DHT_VERSION=${PROJECT_VERSION} -DHT_OUT=${HT_VERSION_INFO} -P ${PROJECT_SOURCE_DIR}/cmake/ht_revision.cmake
  BYPRODUCTS ${HT_VERSION_INFO} VERBATIM)
add_dependencies(ht_base ht_revision)
target_include_directories(ht_base PRIVATE ${PROJECT_BINARY_DIR}/generated)
ht_part(control SOURCES ${P}/control/controller.c ${P}/control/pid.c ${P}/control/schedule.c)
ht_part(mechanics SOURCES ${PROJECT_SOURCE_DIR}/mechanics/ht_rotors.cpp LINK ${Simbody_LIBRARIES})
target_compile_options(ht_mechanics PRIVATE ${HT_SIMBODY_CXX})
ht_part(world SOURCES ${P}/world/world.cpp ${P}/world/plant.cpp ${P}/world/channels.cpp ${P}/world/simbody_plugin.cpp
  ${P}/world/radiator_api.c LINK ${Simbody_LIBRARIES})
target_compile_options(ht_world PRIVATE ${HT_SIMBODY_CXX})
ht_part(scenario SOURCES ${P}/scenario/config.c)
ht_part(rig SOURCES ${P}/rig/bench.c)
ht_part(yaml SOURCES ${P}/scenario/config_yaml.c LINK PkgConfig::YAML)
ht_part(io SOURCES ${P}/io/regmap.c ${P}/io/regmap_model.c ${P}/io/io_modbus.c ${P}/io/io_replay.c ${P}/io/bench_loop.c
  ${P}/io/virtual_bench.c ${P}/io/realtime.c)
ht_part(output SOURCES ${P}/output/results.c ${P}/output/plot.c ${P}/output/plot_run.c)
# LAPACK (liblapack-dev) through its C interface (liblapacke-dev, lapacke.h):
# dgeev/zgesv of the linear model, dgesv of the LQ design, dpotrf/dpotrs/dsyev
# of the MPC
find_package(LAPACK REQUIRED)
find_path(LAPACKE_INCLUDE_DIR lapacke.h REQUIRED)
find_library(LAPACKE_LIBRARY lapacke REQUIRED)
ht_part(linear SOURCES ${P}/linear/linear.c ${P}/linear/lq.c ${P}/linear/lqi.c ${P}/linear/mpc.c
  ${P}/linear/boxqp.c ${P}/linear/margins.c)
# GSL (libgsl-dev): the calibration's nonlinear least squares (plugin/calib),
# the sweep's random points (generator, quantiles, shuffle; plugin/studies)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
# NLopt (libnlopt-dev): tune's derivative-free optimizer (plugin/studies/tune.c)
pkg_check_modules(NLOPT REQUIRED IMPORTED_TARGET nlopt)
# studies: lag (Figure 3.6), characterization (Figure 3.5), the campaign of
# Tables 4.3/4.4, sweep and tune, and the worker pool of --jobs
ht_part(studies SOURCES ${P}/studies/pool.c ${P}/studies/study.c ${P}/studies/lag.c
  ${P}/studies/characterize.c ${P}/studies/campaign.c ${P}/studies/sweep.c
  ${P}/studies/sweep_row.c ${P}/studies/sweep_out.c ${P}/studies/tune.c ${P}/studies/text_table.c LINK PkgConfig::GSL PkgConfig::NLOPT)
# the frequency response of a linear model (bode)
target_sources(ht_studies PRIVATE ${P}/studies/bode.c)
# run: one scenario's run into sinks (results files on a writer thread,
# progress, live samples, metrics)
ht_part(run SOURCES ${P}/run/run.c ${P}/run/sink_results.c ${P}/run/run_plot.c)
ht_part(calib SOURCES ${P}/calib/targets.c ${P}/calib/fit.c LINK PkgConfig::YAML PkgConfig::GSL)
# view: the live bench console (the sample ring, the request policy, the HTTP
# server on libmicrohttpd); its page (plugin/view/page.html) is embedded
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)
find_package(Threads REQUIRED)
set(HT_VIEW_PAGE_H ${CMAKE_CURRENT_BINARY_DIR}/generated-view/view_page.h)
add_custom_command(OUTPUT ${HT_VIEW_PAGE_H}
  COMMAND ${CMAKE_COMMAND} -DIN=${P}/view/page.html -DOUT=${HT_VIEW_PAGE_H} -DNAME=k_view_page
    -P ${PROJECT_SOURCE_DIR}/cmake/ht_embed.cmake
  DEPENDS ${P}/view/page.html ${PROJECT_SOURCE_DIR}/cmake/ht_embed.cmake VERBATIM)
ht_part(view SOURCES ${P}/view/ring.c ${P}/view/policy.c ${P}/view/store.c ${P}/view/view.c ${HT_VIEW_PAGE_H}
  ${P}/dl/mhd.c)
# libmicrohttpd's header only: the library is opened when a console starts (dl/mhd.c)
target_include_directories(ht_view PRIVATE ${P}/dl $<TARGET_PROPERTY:PkgConfig::MHD,INTERFACE_INCLUDE_DIRECTORIES>)
ht_dl_lib_of(HT_MHD_SONAME PkgConfig::MHD microhttpd)
set_property(SOURCE ${P}/dl/mhd.c APPEND PROPERTY COMPILE_DEFINITIONS "HT_MHD_SONAME=\"${HT_MHD_SONAME}\"")
target_include_directories(ht_view PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated-view)
# fmu: the variables, the model description, the store-only ZIP and the
# writer of `hydrotherm fmu` (docs/fmu.md)
set(F ${PROJECT_SOURCE_DIR}/fmu)
ht_part(fmu SOURCES ${F}/fmu_vars.c ${F}/fmu_zip.c ${F}/fmu_write.c)
# fmi2: the FMU's shared object (FMI 2.0 co-simulation), which the writer
# copies into the FMU as binaries/linux64/NAME.so; it is built beside
# libhydrotherm in hydrotherm-fmu/ (HT_FMU_RUNTIME_DIR), where the writer
# finds it, and exports only the fmi2* functions
ht_part(fmi2 SOURCES ${F}/fmi/fmi2_cs.c)
target_compile_options(ht_fmi2 PRIVATE -fvisibility=hidden)
# fmi3: FMI 3.0 co-simulation, the same instance behind the fmi3* functions
ht_part(fmi3 SOURCES ${F}/fmi/fmi3_cs.c)
target_compile_options(ht_fmi3 PRIVATE -fvisibility=hidden)

# The table for tests/layers_symbols.sh, one line per layer:
#   LAYER|USES|API|its public headers|the files of its objects
set(_rows)
foreach(l ${HT_LAYERS})
  if(TARGET ht_${l})
    get_target_property(_type ht_${l} TYPE)
    if(_type STREQUAL "OBJECT_LIBRARY")
      set(_files "$<JOIN:$<TARGET_OBJECTS:ht_${l}>, >")
    else()
      set(_files "$<TARGET_FILE:ht_${l}>")
    endif()
  else()
    set(_files "")
  endif()
  string(JOIN " " _u ${HT_LAYER_${l}_USES})
  string(JOIN " " _a ${HT_LAYER_${l}_API})
  string(JOIN " " _h ${HT_LAYER_${l}_HEADERS})
  list(APPEND _rows "${l}|${_u}|${_a}|${_h}|${_files}")
endforeach()
string(JOIN "\n" _rows ${_rows})
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/layers.txt CONTENT "${_rows}\n")
if(MODBUS_FOUND)
  target_link_libraries(ht_io PRIVATE PkgConfig::MODBUS)
  target_compile_definitions(ht_io PRIVATE HT_HAVE_MODBUS=1)
endif()
# libmatio's header only: the library is opened at the first MAT file
# (dl/matio.c, in output's objects; linear's MAT file calls the same stubs)
if(MATIO_FOUND)
  ht_dl_lib_of(HT_MATIO_SONAME PkgConfig::MATIO matio)
  target_sources(ht_output PRIVATE ${P}/dl/matio.c)
  set_property(SOURCE ${P}/dl/matio.c APPEND PROPERTY COMPILE_DEFINITIONS "HT_MATIO_SONAME=\"${HT_MATIO_SONAME}\"")
  foreach(l output linear)
    target_include_directories(ht_${l} PRIVATE ${P}/dl $<TARGET_PROPERTY:PkgConfig::MATIO,INTERFACE_INCLUDE_DIRECTORIES>)
    target_compile_definitions(ht_${l} PRIVATE HT_HAVE_MATIO=1)
  endforeach()
endif()

# The ABI: exactly the functions the public headers declare (and the C++
# plugin classes of simbody.hpp), listed from the headers at configure time;
# internal ht_* functions stay local.
file(GLOB HT_PUBLIC_H CONFIGURE_DEPENDS ${HT_PUB}/hydrotherm/*.h)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${HT_PUBLIC_H})  # a changed header re-lists
set(HT_ABI)
foreach(h ${HT_PUBLIC_H})
  file(READ ${h} _text)
  # a list element with an unbalanced [ or ] joins the elements after it
  # (CMake keeps ; inside square brackets): "[ht_f(" in a comment dropped
  # every function after it from the ABI
  string(REPLACE "[" " " _text "${_text}")
  string(REPLACE "]" " " _text "${_text}")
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
  $<TARGET_OBJECTS:ht_linear> $<TARGET_OBJECTS:ht_studies> $<TARGET_OBJECTS:ht_run>
  $<TARGET_OBJECTS:ht_calib> $<TARGET_OBJECTS:ht_view> $<TARGET_OBJECTS:ht_fmu>)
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
  PkgConfig::YAML ${LAPACKE_LIBRARY} LAPACK::LAPACK PkgConfig::GSL PkgConfig::NLOPT Threads::Threads ${CMAKE_DL_LIBS} ${M_LIB})
set_target_properties(hydrotherm_core PROPERTIES OUTPUT_NAME hydrotherm_core
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} LINK_DEPENDS ${HT_EXPORTS})
set_target_properties(hydrotherm_lib PROPERTIES OUTPUT_NAME hydrotherm
  VERSION ${PROJECT_VERSION} SOVERSION ${PROJECT_VERSION_MAJOR} LINK_DEPENDS ${HT_EXPORTS})
foreach(t hydrotherm_core hydrotherm_lib)
  target_include_directories(${t} PUBLIC $<BUILD_INTERFACE:${HT_PUB}> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_options(${t} PRIVATE -Wl,--version-script=${HT_EXPORTS} -Wl,--no-undefined)
  target_link_libraries(${t} PRIVATE ht_cvode ht_hydraulics ht_thermal ${Simbody_LIBRARIES} ${CMAKE_DL_LIBS} ${M_LIB})
endforeach()
# no libmatio, no libmicrohttpd: opened at first use (dl/)
target_link_libraries(hydrotherm_lib PRIVATE PkgConfig::YAML ${LAPACKE_LIBRARY} LAPACK::LAPACK PkgConfig::GSL
  PkgConfig::NLOPT Threads::Threads)
if(MODBUS_FOUND)
  target_link_libraries(hydrotherm_lib PRIVATE PkgConfig::MODBUS)
  target_link_libraries(hydrotherm_internal PUBLIC PkgConfig::MODBUS)
endif()

# The FMU's shared objects (fmu/fmi): the fmi2* / fmi3* functions on libhydrotherm.
foreach(v 2 3)
  add_library(hydrotherm_fmi${v} SHARED $<TARGET_OBJECTS:ht_fmi${v}>)
  target_link_libraries(hydrotherm_fmi${v} PRIVATE hydrotherm_lib ${M_LIB})
  target_link_options(hydrotherm_fmi${v} PRIVATE -Wl,--no-undefined)
  set_target_properties(hydrotherm_fmi${v} PROPERTIES OUTPUT_NAME hydrotherm_fmi${v}
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/hydrotherm-fmu INSTALL_RPATH "$ORIGIN/..")
endforeach()
