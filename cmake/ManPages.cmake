# SPDX-License-Identifier: Apache-2.0
# Man pages of the programs, made at build time by help2man from their own --help and --version
# (so they cannot drift from the programs) plus the sections of docs/man/<program>.h2m, then
# compressed as Debian wants them (gzip -9n) and installed. A cross build runs the programs under
# CMAKE_CROSSCOMPILING_EMULATOR. Without help2man the pages are left out, with a message.
include(GNUInstallDirs)
set(SSLBPINN_MAN_PAGES "")
find_program(SSLBPINN_HELP2MAN help2man)
find_program(SSLBPINN_GZIP gzip)
set(_sslbpinn_man_names
    "sslbpinn-fw=SS-LbPINN adaptive controller of a robot arm in a real-time loop"
    "sslbpinn-sim=simulation of the SS-LbPINN controller and its baseline, and studies"
    "sslbpinn-plant=simulated robot arm behind MIT-mode or ODrive drives on CAN")
if(NOT SSLBPINN_HELP2MAN OR NOT SSLBPINN_GZIP)
  message(STATUS "man pages: skipped (help2man or gzip not found; apt-get install help2man)")
  return()
endif()
if(CMAKE_CROSSCOMPILING AND NOT CMAKE_CROSSCOMPILING_EMULATOR)
  message(STATUS "man pages: skipped (a cross build without an emulator cannot run the programs)")
  return()
endif()
foreach(_entry IN LISTS _sslbpinn_man_names)
  string(REGEX REPLACE "=.*" "" _prog "${_entry}")
  string(REGEX REPLACE "^[^=]*=" "" _name "${_entry}")
  if(NOT TARGET ${_prog})
    continue()
  endif()
  set(_page ${PROJECT_BINARY_DIR}/man/${_prog}.1)
  set(_include ${PROJECT_SOURCE_DIR}/docs/man/${_prog}.h2m)
  set(_run $<TARGET_FILE:${_prog}>)
  if(CMAKE_CROSSCOMPILING)
    # help2man runs a path: a script that starts the program under the emulator.
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " _emulator)
    set(_run ${PROJECT_BINARY_DIR}/man/run-${_prog})
    file(GENERATE OUTPUT ${_run} CONTENT "#!/bin/sh\nexec ${_emulator} $<TARGET_FILE:${_prog}> \"$@\"\n"
         FILE_PERMISSIONS OWNER_READ OWNER_WRITE OWNER_EXECUTE GROUP_READ GROUP_EXECUTE WORLD_READ WORLD_EXECUTE)
  endif()
  add_custom_command(
    OUTPUT ${_page}.gz
    COMMAND ${SSLBPINN_HELP2MAN} --no-info --section=1 --name=${_name} --include=${_include}
            "--source=sslbpinn-rt ${PROJECT_VERSION}" --manual=sslbpinn-rt --output=${_page} ${_run}
    COMMAND ${SSLBPINN_GZIP} -9nf ${_page}
    DEPENDS ${_prog} ${_include}
    COMMENT "man page ${_prog}.1"
    VERBATIM)
  list(APPEND SSLBPINN_MAN_PAGES ${_page}.gz)
  install(FILES ${_page}.gz DESTINATION ${CMAKE_INSTALL_MANDIR}/man1 COMPONENT runtime)
endforeach()
add_custom_target(sslbpinn_man_pages ALL DEPENDS ${SSLBPINN_MAN_PAGES})
