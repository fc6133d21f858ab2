# Writes hydrotherm.pc at install time for the prefix actually installed to
# (cmake --install BUILD --prefix DIR sets CMAKE_INSTALL_PREFIX here; DESTDIR
# is honoured).  HT_PC_* are set by the install(CODE) just before this script.
set(HT_PC_PREFIX "${CMAKE_INSTALL_PREFIX}")
configure_file("${HT_PC_IN}" "${HT_PC_OUT}" @ONLY)
file(INSTALL "${HT_PC_OUT}"
  DESTINATION "$ENV{DESTDIR}${CMAKE_INSTALL_PREFIX}/${HT_PC_LIBDIR}/pkgconfig"
  RENAME hydrotherm.pc)
