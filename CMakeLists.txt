# SPDX-License-Identifier: Apache-2.0
# sslbpinn-rt: SS-LbPINN adaptive controller runtime for CAN-driven robot arms.
cmake_minimum_required(VERSION 3.25)
project(sslbpinn-rt VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SSLBPINN_NATIVE "Tune for the build machine (-march=native); off for cross builds" ON)
option(SSLBPINN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SSLBPINN_TSAN "Build with ThreadSanitizer (for the tests labelled threads)" OFF)
option(SSLBPINN_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; with SSLBPINN_SANITIZE)" OFF)
option(SSLBPINN_BUILD_TESTS "Build the unit tests" ON)
option(SSLBPINN_BUILD_BENCHMARKS "Build the Catch2 benchmarks" ON)
option(SSLBPINN_NETWORK_SHAPES "Compile the network shapes other than the paper's ([network], two joints)" ON)
option(SSLBPINN_STATIC "Link executables statically (for the HIL initramfs and targets)" OFF)

include(cmake/Warnings.cmake)

if(NOT SSLBPINN_NETWORK_SHAPES)
  # The paper's network shape only: validation refuses the others (network_shape.hpp).
  add_compile_definitions(SSLBPINN_PAPER_SHAPE_ONLY=1)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(CMAKE_CROSSCOMPILING)
  include(cmake/CrossDeps.cmake)  # header-only toml++, host headers without /usr/include
else()
  find_package(tomlplusplus REQUIRED)
  if(SSLBPINN_FUZZ)
    # Header-only, so the TOML parser itself is instrumented and guides the configuration fuzzers.
    # (Debian's package file passes -DTOML_HEADER_ONLY=0 -DTOML_SHARED_LIB=1 as options.)
    set_target_properties(tomlplusplus::tomlplusplus PROPERTIES INTERFACE_COMPILE_OPTIONS -DTOML_HEADER_ONLY=1)
  endif()
endif()
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)

if(SSLBPINN_NATIVE AND NOT CMAKE_CROSSCOMPILING)
  add_compile_options(-march=native)
  # GCC 12 reports its own _mm512_undefined_* intrinsics as uninitialized (GCC PR105593) once
  # Eigen's AVX-512 packets are inlined; the diagnostic is a false positive in avx512fintrin.h.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
    add_compile_options(-Wno-uninitialized -Wno-maybe-uninitialized)
  endif()
endif()
# Release builds as Debian builds its packages: line tables and symbols (-g1, split off into the
# package's -dbgsym by CPack), checked libc calls (_FORTIFY_SOURCE), and every symbol bound at
# start (-z now: no lazy binding on the real-time path's first calls), read-only relocations.
option(SSLBPINN_HARDENING "Release builds with -g1, _FORTIFY_SOURCE=2 and -z relro -z now" ON)
if(SSLBPINN_HARDENING)
  add_compile_options("$<$<CONFIG:Release>:-g1;-U_FORTIFY_SOURCE;-D_FORTIFY_SOURCE=2>")
  add_link_options(-Wl,-z,relro -Wl,-z,now)
endif()
if(SSLBPINN_SANITIZE)
  # GCC's "undefined" leaves out float-cast-overflow (a NaN or out-of-range double converted to int).
  add_compile_options(-fsanitize=address,undefined,float-cast-overflow -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined,float-cast-overflow)
endif()
if(SSLBPINN_TSAN)
  if(SSLBPINN_SANITIZE)
    message(FATAL_ERROR "SSLBPINN_TSAN and SSLBPINN_SANITIZE cannot be combined")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(SSLBPINN_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SSLBPINN_FUZZ needs clang (libFuzzer): configure with the fuzz preset")
  endif()
  # Coverage instrumentation everywhere; only the fuzz targets link libFuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link
                      -fsanitize-ignorelist=${PROJECT_SOURCE_DIR}/tests/fuzz/ubsan_ignorelist.txt)
endif()

add_subdirectory(core)
add_subdirectory(hal)
add_subdirectory(sim_hal)
add_subdirectory(firmware)
# The programs' man pages (the deploy tests check them).
include(cmake/ManPages.cmake)

if(SSLBPINN_BUILD_TESTS OR SSLBPINN_BUILD_BENCHMARKS OR SSLBPINN_FUZZ)
  enable_testing()
  add_subdirectory(tests)
endif()

# Last, so that it sees the targets of every directory (sslbpinn-fw among them).
include(cmake/Install.cmake)
