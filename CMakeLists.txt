# sslbpinn-rt: SS-LbPINN adaptive controller runtime for CAN-driven robot arms.
cmake_minimum_required(VERSION 3.25)
project(sslbpinn-rt VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SSLBPINN_NATIVE "Tune for the build machine (-march=native); off for cross builds" ON)
option(SSLBPINN_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SSLBPINN_BUILD_TESTS "Build the unit tests" ON)
option(SSLBPINN_BUILD_BENCHMARKS "Build the Catch2 benchmarks" ON)
option(SSLBPINN_STATIC "Link executables statically (for the HIL initramfs and targets)" OFF)

include(cmake/Warnings.cmake)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
if(CMAKE_CROSSCOMPILING)
  include(cmake/CrossDeps.cmake)  # header-only toml++, host headers without /usr/include
else()
  find_package(tomlplusplus REQUIRED)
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
if(SSLBPINN_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()

add_subdirectory(core)
add_subdirectory(hal)
add_subdirectory(sim_hal)
add_subdirectory(firmware)

if(SSLBPINN_BUILD_TESTS OR SSLBPINN_BUILD_BENCHMARKS)
  enable_testing()
  add_subdirectory(tests)
endif()

# Last, so that it sees the targets of every directory (sslbpinn-fw among them).
include(cmake/Install.cmake)
