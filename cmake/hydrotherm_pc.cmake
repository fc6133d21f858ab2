# Writes hydrotherm.pc and hydrotherm-core.pc at install time for the prefix
# actually installed to (cmake --install BUILD --prefix DIR sets
# CMAKE_INSTALL_PREFIX here; DESTDIR is honoured).  HT_PC_* are set by the
# install(CODE) just before this script.  A libdir outside the linker's own
# directories (HT_PC_SYSTEM_DIRS) gets -Wl,-rpath in Libs, so a program built
# with `pkg-config --libs` starts without LD_LIBRARY_PATH.
set(HT_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
get_filename_component(_libdir "${CMAKE_INSTALL_PREFIX}/${HT_PC_LIBDIR}" ABSOLUTE)
set(HT_PC_RPATH " -Wl,-rpath,\${libdir}")
foreach(_d ${HT_PC_SYSTEM_DIRS})
  get_filename_component(_d "${_d}" ABSOLUTE)
  if(_d STREQUAL _libdir)
    set(HT_PC_RPATH "")
  endif()
endforeach()
foreach(_pc hydrotherm hydrotherm-core)
  configure_file("${HT_PC_SRC}/${_pc}.pc.in" "${HT_PC_BIN}/${_pc}.pc.install" @ONLY)
  file(INSTALL "${HT_PC_BIN}/${_pc}.pc.install"
    DESTINATION "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/${HT_PC_LIBDIR}/pkgconfig"
    RENAME ${_pc}.pc)
endforeach()
