# Standalone build of the C examples against an installed hydrotherm:
#   cmake -S examples/c -B build-ex -DCMAKE_PREFIX_PATH=/opt/hydrotherm
#   cmake --build build-ex && build-ex/thesis_test1 300
cmake_minimum_required(VERSION 3.18)
project(hydrotherm_examples LANGUAGES C)
find_package(hydrotherm REQUIRED)
# an installed example keeps the path to the prefix's libraries (the build
# tree's programs have it from CMake's build RPATH)
set(CMAKE_INSTALL_RPATH_USE_LINK_PATH ON)
add_executable(thesis_test1 thesis_test1.c)
target_link_libraries(thesis_test1 PRIVATE hydrotherm::hydrotherm m)
set_target_properties(thesis_test1 PROPERTIES C_STANDARD 11)
enable_testing()
add_test(NAME thesis_test1 COMMAND thesis_test1 300)
add_executable(own_controller own_controller.c)
target_link_libraries(own_controller PRIVATE hydrotherm::hydrotherm m)
set_target_properties(own_controller PROPERTIES C_STANDARD 11)
add_test(NAME own_controller COMMAND own_controller 1500)
install(TARGETS thesis_test1 own_controller)
