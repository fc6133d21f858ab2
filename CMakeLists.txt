cmake_minimum_required(VERSION 3.18)
project(hydrotherm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(HT_WERROR "Treat warnings as errors" OFF)
option(HT_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(HT_BUILD_TESTS "Build the tests" ON)
option(HT_BUILD_BENCH "Build the benchmarks" ON)

set(HT_WARN -Wall -Wextra -Wshadow -Wno-unused-parameter)
if(HT_WERROR)
  list(APPEND HT_WARN -Werror)
endif()
if(HT_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

include(GNUInstallDirs)
find_package(Simbody REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1)
pkg_check_modules(MODBUS IMPORTED_TARGET libmodbus)
pkg_check_modules(MATIO IMPORTED_TARGET matio)
find_library(M_LIB m)

# --- SUNDIALS 6, static, inside its own shared library -----------------------
# Debian's libSimTKmath exports old SUNDIALS symbols (N_VNew_Serial, ...) for
# CPodes.  The code that calls SUNDIALS 6 lives in libht_cvode.so, which links
# SUNDIALS' static archives with hidden visibility, --exclude-libs,ALL and
# -Bsymbolic and exports only ht_cv_* (docs/design-notes.md, "Linking SUNDIALS 6
# beside Simbody").
foreach(_lib cvode nvecserial sunmatrixdense sunlinsoldense sunnonlinsolnewton generic)
  find_library(SUNDIALS_${_lib}_STATIC NAMES libsundials_${_lib}.a REQUIRED)
  list(APPEND SUNDIALS_STATIC_LIBS ${SUNDIALS_${_lib}_STATIC})
endforeach()
find_path(SUNDIALS_INCLUDE_DIR cvode/cvode.h REQUIRED)

add_library(ht_cvode SHARED plugin/cvode/ht_cvode.c)
target_include_directories(ht_cvode PRIVATE ${SUNDIALS_INCLUDE_DIR} ${CMAKE_CURRENT_SOURCE_DIR}/plugin/cvode)
target_compile_options(ht_cvode PRIVATE ${HT_WARN} -fvisibility=hidden)
target_compile_definitions(ht_cvode PRIVATE HT_CV_BUILD)
target_link_libraries(ht_cvode PRIVATE ${SUNDIALS_STATIC_LIBS} ${M_LIB})
target_link_options(ht_cvode PRIVATE -Wl,--exclude-libs,ALL -Wl,-Bsymbolic)

# --- pure C models -----------------------------------------------------------
add_library(ht_hydraulics STATIC hydraulics/hy_hydraulics.c hydraulics/hy_servo_linear.c)
target_include_directories(ht_hydraulics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/hydraulics)
target_compile_options(ht_hydraulics PRIVATE ${HT_WARN})
target_link_libraries(ht_hydraulics PUBLIC ${M_LIB})

add_library(ht_thermal STATIC thermal/th_thermal.c thermal/th_radiator.c)
target_include_directories(ht_thermal PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/thermal)
target_compile_options(ht_thermal PRIVATE ${HT_WARN})
target_link_libraries(ht_thermal PUBLIC ${M_LIB})

# --- the library (Simbody behind a C API): plugin/CMakeLists.txt -------------
add_subdirectory(plugin)

# --- the command-line program (public C API only) ----------------------------
file(GLOB HT_CLI_SRC CONFIGURE_DEPENDS cli/*.c)
add_executable(hydrotherm ${HT_CLI_SRC})
target_compile_options(hydrotherm PRIVATE ${HT_WARN})
target_link_libraries(hydrotherm PRIVATE hydrotherm_lib ${M_LIB})
# `campaign` finds examples/thesis in the source tree it was built from, wherever
# the build directory is (cli/cli_campaign.c)
set_property(SOURCE cli/cli_campaign.c APPEND PROPERTY COMPILE_DEFINITIONS
             "HT_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}\"")
# `hydrotherm fmu` copies the FMU's shared object (plugin/CMakeLists.txt)
add_dependencies(hydrotherm hydrotherm_fmi2 hydrotherm_fmi3)
# hydrotherm_add_fmu(): an FMU written at build time
include(cmake/hydrotherm_fmu.cmake)
# `mpirun -n R hydrotherm sweep ...` (cli/cli_sweep.c, docs/scaling.md): on where MPI is found
option(HT_MPI "Build the MPI sweep (mpirun -n R hydrotherm sweep) where MPI is found" ON)
if(HT_MPI)
  find_package(MPI COMPONENTS C)
  if(MPI_C_FOUND)
    target_link_libraries(hydrotherm PRIVATE MPI::MPI_C)
    target_compile_definitions(hydrotherm PRIVATE HT_HAVE_MPI=1)
  endif()
endif()

# --- the Python package (python/: `import hydrotherm`, public C API only) -----
# On by default where Debian's python3 with numpy and pybind11 are found
# (python3-dev, python3-pybind11, python3-numpy; tools/debian-packages.txt).
# The package needs the system python3 (/usr/bin/python3), not one first on a
# PATH without numpy: -DPython3_EXECUTABLE=/usr/bin/python3 chooses it.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
set(_ht_py_ok OFF)
if(Python3_FOUND AND Python3_NumPy_FOUND)
  find_package(pybind11 CONFIG HINTS ${Python3_SITELIB}/pybind11/share/cmake/pybind11
    /usr/lib/python3/dist-packages/pybind11/share/cmake/pybind11)
  if(pybind11_FOUND)
    set(_ht_py_ok ON)
  endif()
endif()
# a sanitized module would need the sanitizer runtime loaded before python3 starts
if(HT_SANITIZE)
  set(_ht_py_ok OFF)
endif()
option(HT_PYTHON "Build the Python package (import hydrotherm)" ${_ht_py_ok})
if(HT_PYTHON)
  if(NOT _ht_py_ok)
    message(FATAL_ERROR "HT_PYTHON: needs python3 with numpy (python3-dev, python3-numpy) and pybind11 (python3-pybind11)")
  endif()
  add_subdirectory(python)
endif()

# --- install and export --------------------------------------------------------
# find_package(hydrotherm) gives the imported target hydrotherm::hydrotherm (the C
# library; its headers are include/hydrotherm/*.h, a C program includes
# hydrotherm/hydrotherm.h) and hydrotherm::core (the physics and the control
# law alone).  Both hand a C++ program that includes
# hydrotherm/simbody.hpp what it needs: Simbody's include directories and
# libraries (its imported targets; hydrothermConfig.cmake finds Simbody) and
# -UNDEBUG (Debian's Simbody is built without NDEBUG; simbody.hpp's build
# note).  SUNDIALS, libyaml, LAPACK and the others stay private to the shared
# libraries.  pkg-config: hydrotherm (C), hydrotherm-core (a Simbody program:
# Requires: simbody).  The installed libraries find libht_cvode beside them
# ($ORIGIN), the program finds them in ../lib; a program built with
# pkg-config gets -rpath to the prefix's libdir unless that is a system
# directory (docs/install.md).
foreach(t hydrotherm_core hydrotherm_lib)
  target_link_libraries(${t} INTERFACE ${Simbody_LIBRARIES})
  target_compile_options(${t} INTERFACE $<$<COMPILE_LANGUAGE:CXX>:-UNDEBUG>)
endforeach()
set_target_properties(hydrotherm_lib PROPERTIES EXPORT_NAME hydrotherm INSTALL_RPATH "$ORIGIN")
set_target_properties(hydrotherm_core PROPERTIES EXPORT_NAME core INSTALL_RPATH "$ORIGIN")
set_target_properties(ht_cvode PROPERTIES INSTALL_RPATH "$ORIGIN")
set_target_properties(hydrotherm PROPERTIES EXPORT_NAME hydrotherm_cli
  INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
install(TARGETS hydrotherm hydrotherm_lib hydrotherm_core ht_cvode
  EXPORT hydrothermTargets
  RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR}
  LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
# the FMU's shared object, where `hydrotherm fmu` looks for it (beside libhydrotherm)
install(TARGETS hydrotherm_fmi2 hydrotherm_fmi3 LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/hydrotherm-fmu)
install(FILES cmake/hydrotherm_fmu.cmake DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/hydrotherm)
file(GLOB HT_PUBLIC_HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include/hydrotherm/*.h ${CMAKE_CURRENT_SOURCE_DIR}/include/hydrotherm/*.hpp)
install(FILES ${HT_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hydrotherm)
# the examples, each folder with the CMakeLists.txt that builds it against the prefix
install(DIRECTORY examples/thesis examples/beyond examples/calibrate examples/bench
  DESTINATION ${CMAKE_INSTALL_DATADIR}/hydrotherm/examples)
install(FILES examples/c/thesis_test1.c examples/c/own_controller.c examples/c/CMakeLists.txt
  DESTINATION ${CMAKE_INSTALL_DATADIR}/hydrotherm/examples/c)
install(FILES examples/simbody/fan_gear.cpp examples/simbody/CMakeLists.txt
  DESTINATION ${CMAKE_INSTALL_DATADIR}/hydrotherm/examples/simbody)
# the documents (the manual page and the completion: below)
install(FILES README.md LICENSE NOTICE CHANGELOG.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(DIRECTORY docs/ DESTINATION ${CMAKE_INSTALL_DOCDIR}/docs)
set(HT_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/hydrotherm)
install(EXPORT hydrothermTargets NAMESPACE hydrotherm:: FILE hydrothermTargets.cmake
  DESTINATION ${HT_CMAKE_DIR})
include(CMakePackageConfigHelpers)
configure_package_config_file(cmake/hydrothermConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/hydrothermConfig.cmake INSTALL_DESTINATION ${HT_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/hydrothermConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/hydrothermConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/hydrothermConfigVersion.cmake DESTINATION ${HT_CMAKE_DIR})
# hydrotherm.pc and hydrotherm-core.pc: the prefix is taken at install time
# (cmake --install --prefix); the linker's own directories need no -rpath
install(CODE "set(HT_PC_LIBDIR \"${CMAKE_INSTALL_LIBDIR}\")
  set(HT_PC_INCLUDEDIR \"${CMAKE_INSTALL_INCLUDEDIR}\")
  set(HT_PC_VERSION \"${PROJECT_VERSION}\")
  set(HT_PC_SYSTEM_DIRS \"${CMAKE_C_IMPLICIT_LINK_DIRECTORIES};${CMAKE_PLATFORM_IMPLICIT_LINK_DIRECTORIES}\")
  set(HT_PC_SRC \"${CMAKE_CURRENT_SOURCE_DIR}/cmake\")
  set(HT_PC_BIN \"${CMAKE_CURRENT_BINARY_DIR}\")")
install(SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/cmake/hydrotherm_pc.cmake)

# --- the manual page and the bash completion -----------------------------------
# Written by the program from its option tables (cli/cli_doc.c), the ones
# `hydrotherm COMMAND --help` prints: one source for --help, man and completion.
set(HT_MAN ${CMAKE_CURRENT_BINARY_DIR}/hydrotherm.1)
set(HT_COMPLETION ${CMAKE_CURRENT_BINARY_DIR}/hydrotherm.bash)
foreach(_doc "HT_MAN;--man" "HT_COMPLETION;--completion;bash")
  list(POP_FRONT _doc _var)
  add_custom_command(OUTPUT ${${_var}}
    COMMAND ${CMAKE_COMMAND} -DHT_EXE=$<TARGET_FILE:hydrotherm> "-DHT_ARGS=${_doc}" -DHT_OUT=${${_var}}
      -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/ht_doc_gen.cmake
    DEPENDS hydrotherm ${CMAKE_CURRENT_SOURCE_DIR}/cmake/ht_doc_gen.cmake VERBATIM)
endforeach()
add_custom_target(ht_docs ALL DEPENDS ${HT_MAN} ${HT_COMPLETION})
# the bash-completion package loads it by the command's name
install(FILES ${HT_MAN} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
install(FILES ${HT_COMPLETION} DESTINATION ${CMAKE_INSTALL_DATADIR}/bash-completion/completions
  RENAME hydrotherm)
# --version compares the library's revision with its own (plugin/CMakeLists.txt: ht_revision)
target_include_directories(hydrotherm PRIVATE ${PROJECT_BINARY_DIR}/generated)
add_dependencies(hydrotherm ht_revision)

if(HT_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
# libFuzzer targets of the parsers (fuzz/, clang) and their ctest smoke run
option(HT_FUZZ "Build the fuzz/ targets with clang and test them briefly" ON)
if(HT_FUZZ AND HT_BUILD_TESTS)
  add_subdirectory(fuzz)
endif()
if(HT_BUILD_BENCH AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
