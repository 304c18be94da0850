# SPDX-License-Identifier: Apache-2.0
# firmware unit tests: configuration, weight and output files, and the sslbpinn-sim pieces.
sslbpinn_add_test(controller_toml_test SOURCES controller_toml_test.cpp LIBS sslbpinn_config)
sslbpinn_add_test(weights_file_test SOURCES weights_file_test.cpp LIBS sslbpinn_config)
sslbpinn_add_test(output_file_test SOURCES output_file_test.cpp LIBS sslbpinn_config)
sslbpinn_add_test(process_lock_test SOURCES process_lock_test.cpp LIBS sslbpinn_config)
sslbpinn_add_test(sim_metrics_test SOURCES sim_metrics_test.cpp LIBS sslbpinn_simapp)
sslbpinn_add_test(sim_experiment_test SOURCES sim_experiment_test.cpp LIBS sslbpinn_simapp)
sslbpinn_add_test(sim_cli_test SOURCES sim_cli_test.cpp LIBS sslbpinn_simapp LABELS unit threads)  # the runs' thread pool
sslbpinn_add_test(study_statistics_test SOURCES study_statistics_test.cpp LIBS sslbpinn_simapp)
sslbpinn_add_test(study_test SOURCES study_test.cpp LIBS sslbpinn_simapp LABELS unit threads)
sslbpinn_add_test(study_figures_test SOURCES study_figures_test.cpp LIBS sslbpinn_simapp LABELS unit closed_loop)
target_compile_definitions(study_figures_test PRIVATE SSLBPINN_STUDIES_DIR="${PROJECT_SOURCE_DIR}/studies")
target_compile_definitions(sim_cli_test PRIVATE SSLBPINN_FW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/firmware/config")
target_compile_definitions(controller_toml_test PRIVATE
  SSLBPINN_PAPER_TOML="${PROJECT_SOURCE_DIR}/firmware/config/paper.toml")
sslbpinn_add_test(trajectory_test SOURCES trajectory_test.cpp LIBS sslbpinn_trajectory)
sslbpinn_add_test(fw_config_test SOURCES fw_config_test.cpp LIBS sslbpinn_fw)
target_compile_definitions(fw_config_test PRIVATE SSLBPINN_FW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/firmware/config")
# The programs' command lines, run as processes.
# The programs run as processes: native builds only (a cross build's test under qemu-user cannot
# exec a target binary without binfmt_misc).
if(NOT CMAKE_CROSSCOMPILING)
  sslbpinn_add_test(study_process_test SOURCES study_process_test.cpp)
  add_dependencies(study_process_test sslbpinn-sim)
  target_compile_definitions(study_process_test PRIVATE SSLBPINN_SIM_BIN="$<TARGET_FILE:sslbpinn-sim>")
  sslbpinn_add_test(program_usage_test SOURCES program_usage_test.cpp LIBS sslbpinn_config)
  add_dependencies(program_usage_test sslbpinn-fw sslbpinn-plant)
  target_compile_definitions(program_usage_test PRIVATE SSLBPINN_FW_BIN="$<TARGET_FILE:sslbpinn-fw>"
    SSLBPINN_PLANT_BIN="$<TARGET_FILE:sslbpinn-plant>" SSLBPINN_FW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/firmware/config"
    SSLBPINN_HIL_CONFIG_DIR="${PROJECT_SOURCE_DIR}/tests/hil/config" SSLBPINN_FW_BENCH_DIR="${PROJECT_SOURCE_DIR}/firmware/bench")
endif()
sslbpinn_add_test(safety_supervisor_test SOURCES safety_supervisor_test.cpp LIBS sslbpinn_fw)
sslbpinn_add_test(telemetry_ring_test SOURCES telemetry_ring_test.cpp LIBS sslbpinn_fw Threads::Threads
  LABELS unit threads)
# The live link: set-points in (receiver thread on loopback, the stream trajectory), state out.
sslbpinn_add_test(setpoint_stream_test SOURCES setpoint_stream_test.cpp LIBS sslbpinn_trajectory LABELS unit threads)
sslbpinn_add_test(udp_state_sender_test SOURCES udp_state_sender_test.cpp LIBS sslbpinn_fw nlohmann_json::nlohmann_json
  LABELS unit threads)
sslbpinn_add_test(loop_stats_test SOURCES loop_stats_test.cpp LIBS sslbpinn_fw nlohmann_json::nlohmann_json)
sslbpinn_add_test(control_loop_test SOURCES control_loop_test.cpp LIBS sslbpinn_fw nlohmann_json::nlohmann_json
  LABELS unit threads)
target_compile_definitions(control_loop_test PRIVATE SSLBPINN_FW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/firmware/config")
sslbpinn_add_test(can_arm_loop_test SOURCES can_arm_loop_test.cpp LIBS sslbpinn_fw sslbpinn_can_plant
  LABELS unit threads)
target_compile_definitions(can_arm_loop_test PRIVATE SSLBPINN_FW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/firmware/config")
sslbpinn_add_test(control_loop_trajectory_test SOURCES control_loop_trajectory_test.cpp LIBS sslbpinn_fw
  LABELS unit threads)  # one test runs both live links
target_compile_definitions(control_loop_trajectory_test PRIVATE SSLBPINN_FW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/firmware/config")
sslbpinn_add_test(control_loop_hold_test SOURCES control_loop_hold_test.cpp LIBS sslbpinn_fw)
target_compile_definitions(control_loop_hold_test PRIVATE SSLBPINN_FW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/firmware/config")
sslbpinn_add_test(telemetry_writer_test SOURCES telemetry_writer_test.cpp LIBS sslbpinn_fw)
target_compile_definitions(telemetry_writer_test PRIVATE SSLBPINN_FW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/firmware/config")
# sslbpinn-fw run as a process: native builds only, like program_usage_test (what it checks of
# files and locks does not depend on the ISA; the unit tests of the pieces run everywhere).
if(NOT CMAKE_CROSSCOMPILING)
  sslbpinn_add_test(fw_live_link_test SOURCES fw_live_link_test.cpp LIBS nlohmann_json::nlohmann_json)
  add_dependencies(fw_live_link_test sslbpinn-fw)
  target_compile_definitions(fw_live_link_test PRIVATE SSLBPINN_FW_BIN="$<TARGET_FILE:sslbpinn-fw>")
  sslbpinn_add_test(fw_outputs_test SOURCES fw_outputs_test.cpp LIBS sslbpinn_config nlohmann_json::nlohmann_json)
  add_dependencies(fw_outputs_test sslbpinn-fw)
  target_compile_definitions(fw_outputs_test PRIVATE SSLBPINN_FW_COMMAND="$<TARGET_FILE:sslbpinn-fw>"
    SSLBPINN_FW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/firmware/config")
endif()
# Tests whose premise is real-time speed (1 and 10 kHz on the wall clock, a plant thread on real
# time) carry the label realtime as well and run alone (RUN_SERIAL): the sanitizer and emulated
# test presets leave them out
# (under load the emulated 1 kHz run once skipped 50 periods on its third tick and hit the torque
# limit). The discovered tests exist only at ctest time, so the label is set by a script ctest
# reads after their lists.
file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/realtime_labels.cmake CONTENT [[
set_tests_properties(ControlLoop.SimTwoSecondsAt1kHz ControlLoop.SimHalfASecondAt10kHz
                     CanArmLoop.PlantGoesSilentSafeStopWithinFiveTicks
                     FwLiveLink.FollowsTheStreamDropsTheBadSetPointsHoldsAfterTheTimeoutAndSendsTheState
                     PROPERTIES LABELS "unit;threads;realtime" RUN_SERIAL TRUE)
]])
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${CMAKE_CURRENT_BINARY_DIR}/realtime_labels.cmake)
sslbpinn_add_test(fault_matrix_test SOURCES fault_matrix_test.cpp LIBS sslbpinn_fw sslbpinn_can_plant)
target_compile_definitions(fault_matrix_test PRIVATE SSLBPINN_FW_CONFIG_DIR="${PROJECT_SOURCE_DIR}/firmware/config")
# Signals: roles, flags and real crashes in forked children (signal_guard_test); sslbpinn-fw as a
# child process stopped by each terminating signal, its log pipe closed (fw_signals_test). The
# latter runs the native program, so not in cross builds.
sslbpinn_add_test(signal_guard_test SOURCES signal_guard_test.cpp LIBS sslbpinn_fw Threads::Threads)
if(CMAKE_CROSSCOMPILING)
  target_compile_definitions(signal_guard_test PRIVATE SSLBPINN_TEST_EMULATED=1)
else()
  sslbpinn_add_test(fw_signals_test SOURCES fw_signals_test.cpp LIBS sslbpinn_fw sslbpinn_simapp nlohmann_json::nlohmann_json Threads::Threads TIMEOUT 120)
  target_compile_definitions(fw_signals_test PRIVATE SSLBPINN_FW_PROGRAM="$<TARGET_FILE:sslbpinn-fw>")
  add_dependencies(fw_signals_test sslbpinn-fw)
endif()
sslbpinn_add_test(control_loop_joints_test SOURCES control_loop_joints_test.cpp LIBS sslbpinn_fw LABELS unit closed_loop)
