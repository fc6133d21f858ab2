# Standalone build of the Simbody example against an installed hydrotherm
# (it is installed in PREFIX/share/hydrotherm/examples/simbody):
#   cmake -S examples/simbody -B build-fan -DCMAKE_PREFIX_PATH=/opt/hydrotherm
#   cmake --build build-fan && build-fan/fan_gear 400
# hydrotherm::core brings Simbody's headers and libraries and -UNDEBUG (the
# build note of hydrotherm/simbody.hpp): nothing else to find.
cmake_minimum_required(VERSION 3.18)
project(hydrotherm_simbody_example LANGUAGES CXX)
find_package(hydrotherm REQUIRED)
# an installed fan_gear keeps the path to the prefix's libraries
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)
add_executable(fan_gear fan_gear.cpp)
target_link_libraries(fan_gear PRIVATE hydrotherm::core)
set_target_properties(fan_gear PROPERTIES CXX_STANDARD 17)
install(TARGETS fan_gear)
enable_testing()
add_test(NAME fan_gear COMMAND fan_gear 250 1.5 50 0.1)
