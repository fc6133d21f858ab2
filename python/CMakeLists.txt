# python/: `import hydrotherm` -- the pybind11 module _hydrotherm over the
# public C API (libhydrotherm) and the pure-Python package around it.
#
# In the build tree the package is assembled in build/python/hydrotherm/
# (PYTHONPATH=build/python); `cmake --install` puts it in HT_PYTHON_INSTALL_DIR
# (default: the Debian python3's dist-packages under the prefix), with an
# RPATH to the installed libhydrotherm.
pybind11_add_module(_hydrotherm MODULE src/module.cpp)
target_compile_options(_hydrotherm PRIVATE ${HT_WARN})
target_link_libraries(_hydrotherm PRIVATE hydrotherm_lib)
set(HT_PY_BUILD_DIR ${PROJECT_BINARY_DIR}/python/hydrotherm)
set_target_properties(_hydrotherm PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${HT_PY_BUILD_DIR})

file(GLOB HT_PY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/hydrotherm/*.py)
set(HT_PY_COPIES)
foreach(src ${HT_PY_SOURCES})
  get_filename_component(name ${src} NAME)
  add_custom_command(OUTPUT ${HT_PY_BUILD_DIR}/${name}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${src} ${HT_PY_BUILD_DIR}/${name}
    DEPENDS ${src} COMMENT "python/hydrotherm/${name}")
  list(APPEND HT_PY_COPIES ${HT_PY_BUILD_DIR}/${name})
endforeach()
add_custom_target(hydrotherm_python ALL DEPENDS ${HT_PY_COPIES} _hydrotherm)

# where `cmake --install` puts the package: /usr -> lib/python3/dist-packages
# (Debian's own), any other prefix -> lib/python3.X/dist-packages (which
# Debian's python3 reads under /usr/local; elsewhere set PYTHONPATH)
if(CMAKE_INSTALL_PREFIX STREQUAL "/usr")
  set(_py_dir lib/python3/dist-packages)
else()
  set(_py_dir lib/python${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}/dist-packages)
endif()
set(HT_PYTHON_INSTALL_DIR ${_py_dir} CACHE STRING "where cmake --install puts the hydrotherm package (relative to the prefix)")
file(RELATIVE_PATH _rel /${HT_PYTHON_INSTALL_DIR}/hydrotherm /${CMAKE_INSTALL_LIBDIR})
set_target_properties(_hydrotherm PROPERTIES INSTALL_RPATH "$ORIGIN/${_rel}")
install(TARGETS _hydrotherm LIBRARY DESTINATION ${HT_PYTHON_INSTALL_DIR}/hydrotherm)
install(FILES ${HT_PY_SOURCES} DESTINATION ${HT_PYTHON_INSTALL_DIR}/hydrotherm)
