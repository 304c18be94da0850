# SPDX-License-Identifier: Apache-2.0
# Dependencies of a cross build (included by the top-level CMakeLists.txt when
# CMAKE_CROSSCOMPILING). Debian ships the header-only libraries (Eigen, toml++, CLI11,
# nlohmann-json, Boost) for the build machine only, in /usr/include; the toolchain files let CMake find
# their package files there. Adding /usr/include itself to a cross compiler's search path would
# mix the build machine's C library headers into the target build, so the headers are exposed
# through a directory that holds nothing but links to them.
#   toml++: always header-only here (TOML_HEADER_ONLY=1): the build machine's libtomlplusplus.so
#           cannot be linked into a target binary.
#   GoogleTest: built from Debian's sources in /usr/src/googletest (package googletest), see
#           tests/CMakeLists.txt.

set(SSLBPINN_CROSS_INCLUDE "${CMAKE_BINARY_DIR}/cross-include")
file(MAKE_DIRECTORY "${SSLBPINN_CROSS_INCLUDE}")

# sslbpinn_cross_header_dir(<dir under /usr/include>): link it into SSLBPINN_CROSS_INCLUDE.
function(sslbpinn_cross_header_dir name)
  find_path(_hdr_root NAMES ${name} PATHS /usr/include NO_DEFAULT_PATH NO_CMAKE_FIND_ROOT_PATH)
  if(NOT _hdr_root)
    message(FATAL_ERROR "cross build: /usr/include/${name} not found (see .ci/deps)")
  endif()
  if(NOT EXISTS "${SSLBPINN_CROSS_INCLUDE}/${name}")
    file(CREATE_LINK "${_hdr_root}/${name}" "${SSLBPINN_CROSS_INCLUDE}/${name}" SYMBOLIC)
  endif()
  unset(_hdr_root CACHE)
endfunction()

# sslbpinn_cross_retarget_includes(<imported target>): replace /usr/include in its include
# directories with SSLBPINN_CROSS_INCLUDE.
function(sslbpinn_cross_retarget_includes target)
  get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT dirs)
    return()
  endif()
  list(TRANSFORM dirs REPLACE "^/usr/include/?$" "${SSLBPINN_CROSS_INCLUDE}")
  list(REMOVE_DUPLICATES dirs)
  set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${dirs}")
endfunction()

foreach(d toml++ CLI nlohmann boost)
  sslbpinn_cross_header_dir(${d})
endforeach()

# Boost.Math, header-only (sslbpinn-sim's statistics).
add_library(Boost::headers INTERFACE IMPORTED GLOBAL)
set_target_properties(Boost::headers PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${SSLBPINN_CROSS_INCLUDE}")

add_library(tomlplusplus::tomlplusplus INTERFACE IMPORTED GLOBAL)
set_target_properties(tomlplusplus::tomlplusplus PROPERTIES
  INTERFACE_INCLUDE_DIRECTORIES "${SSLBPINN_CROSS_INCLUDE}"
  INTERFACE_COMPILE_DEFINITIONS "TOML_HEADER_ONLY=1"
  INTERFACE_COMPILE_FEATURES cxx_std_17)
set(tomlplusplus_FOUND TRUE)

find_package(CLI11 REQUIRED)
sslbpinn_cross_retarget_includes(CLI11::CLI11)
find_package(nlohmann_json REQUIRED)
sslbpinn_cross_retarget_includes(nlohmann_json::nlohmann_json)
