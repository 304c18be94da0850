# SPDX-License-Identifier: Apache-2.0
# Deployment checks (label unit): the install tree and a consumer of the exported package, the
# .deb, the systemd unit. They read the install rules of cmake/Install.cmake.
set(_deploy ${CMAKE_CURRENT_SOURCE_DIR}/check_deploy.sh)
set(_scratch ${CMAKE_CURRENT_BINARY_DIR}/scratch)
# The programs that must be installed; sslbpinn-fw once it exists (evaluated at generate time).
set(_programs sslbpinn-sim sslbpinn-plant $<$<TARGET_EXISTS:sslbpinn-fw>:sslbpinn-fw>)
if(CMAKE_TOOLCHAIN_FILE)
  get_filename_component(_toolchain ${CMAKE_TOOLCHAIN_FILE} ABSOLUTE BASE_DIR ${CMAKE_BINARY_DIR})
else()
  set(_toolchain -)
endif()
if(CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR)
  string(REPLACE ";" "\\;" _emulator "${CMAKE_CROSSCOMPILING_EMULATOR}")
else()
  set(_emulator -)
endif()

add_test(NAME deploy.install_and_consumer
         COMMAND bash ${_deploy} install ${CMAKE_BINARY_DIR} ${_scratch}/install ${CMAKE_COMMAND}
                 ${_toolchain} ${_emulator} ${_programs})
set_tests_properties(deploy.install_and_consumer PROPERTIES LABELS unit TIMEOUT 600
                     ENVIRONMENT "SRC=${PROJECT_SOURCE_DIR}")

include(${PROJECT_SOURCE_DIR}/cmake/DebArch.cmake)
find_program(SSLBPINN_DPKG_DEB dpkg-deb)
if(SSLBPINN_DPKG_DEB AND SSLBPINN_DEB_ARCH)
  add_test(NAME deploy.deb
           COMMAND bash ${_deploy} deb ${CMAKE_BINARY_DIR} ${_scratch}/deb ${CMAKE_CPACK_COMMAND} ${_programs})
  if(SSLBPINN_MAN_PAGES)
    set(_man 1)
  else()
    set(_man 0)
  endif()
  if(SSLBPINN_HARDENING AND CMAKE_BUILD_TYPE STREQUAL "Release")
    set(_debug_info 1)
  else()
    set(_debug_info 0)
  endif()
  set_tests_properties(deploy.deb PROPERTIES LABELS unit TIMEOUT 600 FIXTURES_SETUP deb_packages
                       ENVIRONMENT "DEB_ARCH=${SSLBPINN_DEB_ARCH};VERSION=${PROJECT_VERSION};MAN_PAGES=${_man};DEBUG_INFO=${_debug_info}")
  add_test(NAME deploy.lintian COMMAND bash ${_deploy} lint ${_scratch}/deb)
  set_tests_properties(deploy.lintian PROPERTIES LABELS unit TIMEOUT 600 FIXTURES_REQUIRED deb_packages
                       SKIP_RETURN_CODE 77)
else()
  message(STATUS "deploy.deb: skipped (no dpkg-deb or unknown Debian architecture)")
endif()

# Every program says its version, the one of project(VERSION), in the form help2man reads.
foreach(_p sslbpinn-sim sslbpinn-plant sslbpinn-fw)
  if(TARGET ${_p})
    add_test(NAME deploy.version.${_p} COMMAND ${_p} --version)
    string(REPLACE "." "\\." _v ${PROJECT_VERSION})
    set_tests_properties(deploy.version.${_p} PROPERTIES LABELS unit PASS_REGULAR_EXPRESSION "^${_p} ${_v}\n$")
  endif()
endforeach()

add_test(NAME deploy.systemd_unit
         COMMAND bash ${_deploy} unit ${PROJECT_SOURCE_DIR}/firmware/systemd/sslbpinn-fw.service
                 ${_scratch}/unit)
set_tests_properties(deploy.systemd_unit PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
