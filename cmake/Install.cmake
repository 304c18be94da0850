# SPDX-License-Identifier: Apache-2.0
# Install rules and the Debian package (included at the end of the top-level CMakeLists.txt, so
# every target of the tree is known here).
#   cmake --install build/<preset> --prefix /usr        # or: cpack -G DEB --config build/<preset>/CPackConfig.cmake
# Installs the programs, the core controller as the CMake package `sslbpinn` (target
# sslbpinn::core, header-only), the example configurations in share/sslbpinn and the systemd unit.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(SSLBPINN_SYSTEMD_UNITDIR "lib/systemd/system" CACHE STRING
    "Where the systemd unit is installed (relative to the prefix)")

# Programs.
set(_sslbpinn_programs sslbpinn-sim sslbpinn-plant)
if(TARGET sslbpinn-fw)
  list(APPEND _sslbpinn_programs sslbpinn-fw)
endif()
install(TARGETS ${_sslbpinn_programs} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR} COMPONENT runtime)

# The controller: headers and the exported package.
set_target_properties(sslbpinn_core PROPERTIES EXPORT_NAME core)
target_compile_features(sslbpinn_core INTERFACE cxx_std_20)
install(TARGETS sslbpinn_core EXPORT sslbpinnTargets)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/core/include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}
        COMPONENT dev FILES_MATCHING PATTERN "*.hpp")
install(FILES ${PROJECT_BINARY_DIR}/generated/include/sslbpinn/version.hpp
        DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/sslbpinn COMPONENT dev)
set(_sslbpinn_cmakedir ${CMAKE_INSTALL_LIBDIR}/cmake/sslbpinn)
install(EXPORT sslbpinnTargets NAMESPACE sslbpinn:: DESTINATION ${_sslbpinn_cmakedir} COMPONENT dev)
configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/sslbpinnConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/sslbpinnConfig.cmake INSTALL_DESTINATION ${_sslbpinn_cmakedir})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/sslbpinnConfigVersion.cmake
  COMPATIBILITY SameMinorVersion ARCH_INDEPENDENT)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/sslbpinnConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/sslbpinnConfigVersion.cmake
        DESTINATION ${_sslbpinn_cmakedir} COMPONENT dev)

# Example configurations, the unit, the README.
file(GLOB _sslbpinn_configs CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/firmware/config/*.toml)
install(FILES ${_sslbpinn_configs} DESTINATION ${CMAKE_INSTALL_DATADIR}/sslbpinn COMPONENT runtime)
install(FILES ${PROJECT_SOURCE_DIR}/firmware/sim/plot_results.py ${PROJECT_SOURCE_DIR}/studies/plot_study.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/sslbpinn COMPONENT runtime)
file(GLOB _sslbpinn_studies CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/studies/*.toml)
install(FILES ${_sslbpinn_studies} DESTINATION ${CMAKE_INSTALL_DATADIR}/sslbpinn/studies COMPONENT runtime)
install(FILES ${PROJECT_SOURCE_DIR}/firmware/systemd/sslbpinn-fw.service
        DESTINATION ${SSLBPINN_SYSTEMD_UNITDIR} COMPONENT runtime)
install(FILES ${PROJECT_SOURCE_DIR}/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)

# The package's copyright (Debian's machine-readable format) and changelog (made from CHANGELOG.md;
# the build fails if its newest release is not project(VERSION)).
set(SSLBPINN_MAINTAINER "sslbpinn-rt maintainers <maintainers@sslbpinn-rt.org>" CACHE STRING
    "Maintainer field of the .deb and signature of its changelog: set your own to distribute packages")
find_program(SSLBPINN_GZIP gzip)
set(_sslbpinn_changelog ${PROJECT_BINARY_DIR}/deb/changelog)
add_custom_command(
  OUTPUT ${_sslbpinn_changelog}.gz
  COMMAND ${CMAKE_COMMAND} -DIN=${PROJECT_SOURCE_DIR}/CHANGELOG.md -DOUT=${_sslbpinn_changelog}
          -DPACKAGE=sslbpinn-rt -DVERSION=${PROJECT_VERSION} -DMAINTAINER=${SSLBPINN_MAINTAINER}
          -P ${CMAKE_CURRENT_LIST_DIR}/DebChangelog.cmake
  COMMAND ${SSLBPINN_GZIP} -9nf ${_sslbpinn_changelog}
  DEPENDS ${PROJECT_SOURCE_DIR}/CHANGELOG.md ${CMAKE_CURRENT_LIST_DIR}/DebChangelog.cmake
  COMMENT "Debian changelog from CHANGELOG.md"
  VERBATIM)
add_custom_target(sslbpinn_deb_changelog ALL DEPENDS ${_sslbpinn_changelog}.gz)
install(FILES ${_sslbpinn_changelog}.gz ${CMAKE_CURRENT_LIST_DIR}/deb/copyright
        DESTINATION ${CMAKE_INSTALL_DOCDIR} COMPONENT runtime)

# ------------------------------------------------------------------------------ CPack: .deb
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME sslbpinn-rt)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_CONTACT "${SSLBPINN_MAINTAINER}")
set(CPACK_DEBIAN_PACKAGE_MAINTAINER "${SSLBPINN_MAINTAINER}")
# Debian policy 3.4: a synopsis under 80 characters that the long description does not repeat,
# long lines under 80 columns.
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "adaptive neural-network controller runtime for CAN-driven robot arms")
# CPack writes the synopsis as the field's first line and this below it.
set(CPACK_DEBIAN_PACKAGE_DESCRIPTION "sslbpinn-fw runs the SS-LbPINN controller (skew-symmetric, Lyapunov-based,
physics-informed deep neural networks whose weights adapt online) at 1 kHz
on SocketCAN with MIT-mode and ODrive drives, and comes with a systemd unit
for an unprivileged real-time service.

The package also holds the simulation (sslbpinn-sim), a simulated arm
behind drives on CAN (sslbpinn-plant), example configurations, and the
header-only controller as the CMake package sslbpinn.")
# Stripped programs; their debug symbols go to the sslbpinn-rt-dbgsym package (.ddeb).
set(CPACK_DEBIAN_DEBUGINFO_PACKAGE ON)
set(CPACK_POST_BUILD_SCRIPTS ${CMAKE_CURRENT_LIST_DIR}/deb/fix_dbgsym.cmake)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_PACKAGE_CONTROL_EXTRA ${CMAKE_CURRENT_LIST_DIR}/deb/postinst)
set(CPACK_DEBIAN_PACKAGE_CONTROL_STRICT_PERMISSION ON)
# Headers need Eigen; the postinst needs adduser; the unit's queue flush needs ip.
set(_sslbpinn_deb_depends "adduser, iproute2, libeigen3-dev (>= 3.4)")
set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "can-utils, rt-tests")
include(${CMAKE_CURRENT_LIST_DIR}/DebArch.cmake)
if(SSLBPINN_DEB_ARCH)
  set(CPACK_DEBIAN_PACKAGE_ARCHITECTURE ${SSLBPINN_DEB_ARCH})
endif()
# dpkg-shlibdeps maps the linked libraries to packages through the dpkg database, which holds
# the build machine's architecture only: natively it works, for a cross build the run-time
# dependencies are stated (the versions of Debian 12's cross toolchain).
find_program(SSLBPINN_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(SSLBPINN_DPKG_SHLIBDEPS AND NOT CMAKE_CROSSCOMPILING AND NOT SSLBPINN_STATIC)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
  set(CPACK_DEBIAN_PACKAGE_DEPENDS "${_sslbpinn_deb_depends}")
else()
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS OFF)
  set(CPACK_DEBIAN_PACKAGE_DEPENDS
      "${_sslbpinn_deb_depends}, libc6 (>= 2.36), libstdc++6 (>= 12), libgcc-s1 (>= 3.0)")
endif()
include(CPack)
