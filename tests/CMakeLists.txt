# SPDX-License-Identifier: Apache-2.0
# Unit, closed-loop and HIL tests (GoogleTest, run by ctest) and the Catch2 benchmarks.
if(CMAKE_CROSSCOMPILING)
  # Debian's libgtest-dev has libraries for the build machine only: build GoogleTest for the
  # target from the sources of the googletest package.
  set(SSLBPINN_GTEST_SOURCE_DIR /usr/src/googletest CACHE PATH "GoogleTest sources for cross builds")
  if(NOT EXISTS ${SSLBPINN_GTEST_SOURCE_DIR}/CMakeLists.txt)
    message(FATAL_ERROR "cross build: GoogleTest sources not found in ${SSLBPINN_GTEST_SOURCE_DIR} "
                        "(apt-get install googletest)")
  endif()
  set(BUILD_GMOCK OFF CACHE BOOL "" FORCE)
  set(INSTALL_GTEST OFF CACHE BOOL "" FORCE)
  add_subdirectory(${SSLBPINN_GTEST_SOURCE_DIR} ${CMAKE_BINARY_DIR}/googletest EXCLUDE_FROM_ALL SYSTEM)
  foreach(t gtest gtest_main)
    if(NOT TARGET GTest::${t})
      add_library(GTest::${t} ALIAS ${t})
    endif()
  endforeach()
else()
  find_package(GTest REQUIRED)
endif()
find_package(nlohmann_json REQUIRED)
include(GoogleTest)

# The executables of the tests labelled threads (they run more than one thread): what the tsan
# preset builds.
add_custom_target(threaded_tests)

# The license identifier in every source file.
add_test(NAME license.spdx_headers COMMAND ${CMAKE_COMMAND} -DSRC=${PROJECT_SOURCE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_spdx.cmake)
set_tests_properties(license.spdx_headers PROPERTIES LABELS unit)

# sslbpinn_add_test(<name> SOURCES ... [LIBS ...] [LABELS ...] [TIMEOUT s])
# One GoogleTest executable; each TEST becomes its own ctest entry with the given labels
# (default "unit").
function(sslbpinn_add_test name)
  cmake_parse_arguments(T "" "TIMEOUT" "SOURCES;LIBS;LABELS" ${ARGN})
  if(NOT T_LABELS)
    set(T_LABELS unit)
  endif()
  if(NOT T_TIMEOUT)
    set(T_TIMEOUT 300)
  endif()
  add_executable(${name} ${T_SOURCES})
  sslbpinn_warnings(${name})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest GTest::gtest_main)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_FUNCTION_LIST_DIR}/support)
  target_compile_definitions(${name} PRIVATE
    SSLBPINN_TEST_DATA_DIR="${PROJECT_SOURCE_DIR}/tests/data")
  gtest_discover_tests(${name} PROPERTIES TIMEOUT ${T_TIMEOUT} DISCOVERY_TIMEOUT 60)
  # The labels are set by a script ctest reads after the discovered list: CMake 3.25 splits a
  # list-valued property given to gtest_discover_tests (LABELS "unit;threads") into two words.
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake @ONLY CONTENT [[
if(DEFINED @name@_TESTS)
  set_tests_properties(${@name@_TESTS} PROPERTIES LABELS "@T_LABELS@")
endif()
]])
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake)
  if("threads" IN_LIST T_LABELS)
    add_dependencies(threaded_tests ${name})
  endif()
endfunction()

if(SSLBPINN_BUILD_TESTS)
  foreach(layer core sim_hal hal firmware hil deploy)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/CMakeLists.txt)
      add_subdirectory(${layer})
    endif()
  endforeach()
endif()
if(SSLBPINN_FUZZ)
  add_subdirectory(fuzz)
endif()
if(SSLBPINN_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench/CMakeLists.txt)
  add_subdirectory(bench)
endif()
