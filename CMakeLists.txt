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
# `mpirun -n R hydrotherm sweep ...` (cli/cli_sweep.c, docs/scaling.md): on where MPI is found
option(HT_MPI "Build the MPI sweep (mpirun -n R hydrotherm sweep) where MPI is found" ON)
if(HT_MPI)
  find_package(MPI COMPONENTS C)
  if(MPI_C_FOUND)
    target_link_libraries(hydrotherm PRIVATE MPI::MPI_C)
    target_compile_definitions(hydrotherm PRIVATE HT_HAVE_MPI=1)
  endif()
endif()

# --- install and export --------------------------------------------------------
# find_package(hydrotherm) gives the imported target hydrotherm::hydrotherm (the C
# library; its headers are include/hydrotherm/*.h, a C program includes
# hydrotherm/hydrotherm.h); pkg-config hydrotherm gives the same flags.  Simbody,
# SUNDIALS and the other dependencies are private to the shared library: a user
# needs none of them.  The installed library finds libht_cvode beside itself
# ($ORIGIN), the program finds both in ../lib.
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
file(GLOB HT_PUBLIC_HEADERS ${CMAKE_CURRENT_SOURCE_DIR}/include/hydrotherm/*.h ${CMAKE_CURRENT_SOURCE_DIR}/include/hydrotherm/*.hpp)
install(FILES ${HT_PUBLIC_HEADERS} DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/hydrotherm)
install(DIRECTORY examples/thesis examples/simbody DESTINATION ${CMAKE_INSTALL_DATADIR}/hydrotherm/examples)
install(FILES examples/c/thesis_test1.c examples/c/own_controller.c examples/c/CMakeLists.txt
  DESTINATION ${CMAKE_INSTALL_DATADIR}/hydrotherm/examples/c)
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
# hydrotherm.pc: the prefix is taken at install time (cmake --install --prefix)
install(CODE "set(HT_PC_LIBDIR \"${CMAKE_INSTALL_LIBDIR}\")
  set(HT_PC_INCLUDEDIR \"${CMAKE_INSTALL_INCLUDEDIR}\")
  set(HT_PC_VERSION \"${PROJECT_VERSION}\")
  set(HT_PC_IN \"${CMAKE_CURRENT_SOURCE_DIR}/cmake/hydrotherm.pc.in\")
  set(HT_PC_OUT \"${CMAKE_CURRENT_BINARY_DIR}/hydrotherm.pc.install\")")
install(SCRIPT ${CMAKE_CURRENT_SOURCE_DIR}/cmake/hydrotherm_pc.cmake)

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
