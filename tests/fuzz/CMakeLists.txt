# SPDX-License-Identifier: Apache-2.0
# libFuzzer targets (fuzz preset: clang, ASan + UBSan). Each checks properties of a decoder or
# parser, not only that it does not crash; see the comment at the top of each source.
#   ctest --preset fuzz                      # every target for FUZZ_SECONDS (label fuzz)
#   tests/fuzz/long_run.sh build/fuzz 10000000   # the long runs, see there
# Each ctest run starts from the seed corpus tests/fuzz/corpus/<target> and writes what it finds
# to <build>/tests/fuzz/corpus/<target> (new inputs) and .../artifacts/<target>/ (crashes).
set(SSLBPINN_FUZZ_SECONDS 10 CACHE STRING "Time limit of each bounded fuzz run under ctest [s]")

add_custom_target(fuzzers)

# sslbpinn_add_fuzzer(<name> SOURCES ... [LIBS ...] [DICT file] [SEEDS dir...])
# SEEDS: more seed directories (the shipped configuration files) besides corpus/<name>.
function(sslbpinn_add_fuzzer name)
  cmake_parse_arguments(F "" "DICT" "SOURCES;LIBS;SEEDS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  sslbpinn_warnings(${name})
  target_link_libraries(${name} PRIVATE ${F_LIBS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})

  set(seeds ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  foreach(d IN LISTS F_SEEDS)
    list(APPEND seeds ${PROJECT_SOURCE_DIR}/${d})
  endforeach()
  set(found ${CMAKE_CURRENT_BINARY_DIR}/corpus/${name})
  set(artifacts ${CMAKE_CURRENT_BINARY_DIR}/artifacts/${name})
  file(MAKE_DIRECTORY ${found} ${artifacts})
  set(args -max_total_time=${SSLBPINN_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
           -artifact_prefix=${artifacts}/)
  if(F_DICT)
    list(APPEND args -dict=${CMAKE_CURRENT_SOURCE_DIR}/${F_DICT})
  endif()
  add_test(NAME fuzz.${name} COMMAND ${name} ${args} ${found} ${seeds})
  math(EXPR timeout "${SSLBPINN_FUZZ_SECONDS} + 120")
  set_tests_properties(fuzz.${name} PROPERTIES LABELS fuzz TIMEOUT ${timeout})
endfunction()

sslbpinn_add_fuzzer(fuzz_mit_codec SOURCES fuzz_mit_codec.cpp LIBS sslbpinn_hal)
sslbpinn_add_fuzzer(fuzz_odrive_codec SOURCES fuzz_odrive_codec.cpp LIBS sslbpinn_hal)
sslbpinn_add_fuzzer(fuzz_candump SOURCES fuzz_candump.cpp DICT candump.dict)
target_include_directories(fuzz_candump PRIVATE ${PROJECT_SOURCE_DIR}/tests/hil)
sslbpinn_add_fuzzer(fuzz_controller_toml SOURCES fuzz_controller_toml.cpp
  LIBS sslbpinn_config tomlplusplus::tomlplusplus DICT toml.dict SEEDS firmware/config)
sslbpinn_add_fuzzer(fuzz_fw_config SOURCES fuzz_fw_config.cpp LIBS sslbpinn_fw tomlplusplus::tomlplusplus
  DICT toml.dict SEEDS firmware/config tests/hil/config)
sslbpinn_add_fuzzer(fuzz_weights SOURCES fuzz_weights.cpp
  LIBS sslbpinn_config tomlplusplus::tomlplusplus DICT toml.dict)
sslbpinn_add_fuzzer(fuzz_seeds SOURCES fuzz_seeds.cpp LIBS sslbpinn_simapp)
sslbpinn_add_fuzzer(fuzz_study_file SOURCES fuzz_study_file.cpp LIBS sslbpinn_simapp DICT toml.dict SEEDS studies)
sslbpinn_add_fuzzer(fuzz_study_results SOURCES fuzz_study_results.cpp LIBS sslbpinn_simapp)
sslbpinn_add_fuzzer(fuzz_setpoint_datagram SOURCES fuzz_setpoint_datagram.cpp LIBS sslbpinn_trajectory)
sslbpinn_add_fuzzer(fuzz_trajectory_csv SOURCES fuzz_trajectory_csv.cpp LIBS sslbpinn_trajectory
  DICT trajectory_csv.dict)
target_include_directories(fuzz_trajectory_csv PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src)
