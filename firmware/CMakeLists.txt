# SPDX-License-Identifier: Apache-2.0
# firmware: the runtime layer. Configuration, weight and output files (sslbpinn_config), the simulation
# program sslbpinn-sim and the real-time runtime sslbpinn-fw (sslbpinn_fw + fw/main.cpp).
find_package(nlohmann_json REQUIRED)

add_library(sslbpinn_config STATIC
  src/config_error.cpp
  src/controller_toml.cpp
  src/value_range.cpp
  src/weights_file.cpp
  src/run_metrics.cpp
  src/output_file.cpp
  src/process_lock.cpp)
add_library(sslbpinn::config ALIAS sslbpinn_config)
target_include_directories(sslbpinn_config PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(sslbpinn_config PUBLIC sslbpinn_core sslbpinn_sim_hal PRIVATE tomlplusplus::tomlplusplus)
target_compile_features(sslbpinn_config PUBLIC cxx_std_20)
sslbpinn_warnings(sslbpinn_config)

# Trajectories: the sources of [trajectory], the quintic segment, the set-point stream.
add_library(sslbpinn_trajectory STATIC
  src/setpoint.cpp
  src/cubic_spline.cpp
  src/trajectory_limits.cpp
  src/trajectory_csv.cpp
  src/trajectory.cpp
  src/udp_endpoint.cpp
  src/setpoint_stream.cpp)
add_library(sslbpinn::trajectory ALIAS sslbpinn_trajectory)
target_include_directories(sslbpinn_trajectory PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(sslbpinn_trajectory PUBLIC sslbpinn_config Threads::Threads PRIVATE nlohmann_json::nlohmann_json)
sslbpinn_warnings(sslbpinn_trajectory)

# The real-time runtime: configuration, supervisor, telemetry, statistics, loop and backends.
add_library(sslbpinn_fw STATIC
  src/fw_config.cpp
  src/config_plan.cpp
  src/joint_limits.cpp
  src/safety_supervisor.cpp
  src/loop_stats.cpp
  src/rt_setup.cpp
  src/signal_guard.cpp
  src/control_loop.cpp
  src/tick_csv.cpp
  src/telemetry_writer.cpp
  src/udp_state_sender.cpp
  src/fw_resources.cpp
  src/fw_app.cpp)
add_library(sslbpinn::fw ALIAS sslbpinn_fw)
# The loop for each number of joints in its own translation unit: the fixed-size controller of
# every N compiles once, and in parallel.
foreach(N RANGE 1 8)
  configure_file(src/control_loop_n.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/control_loop_${N}.cpp @ONLY)
  target_sources(sslbpinn_fw PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/control_loop_${N}.cpp)
endforeach()
# The network shapes other than the paper's ([network], network_shape.hpp), for two joints.
if(SSLBPINN_NETWORK_SHAPES)
  set(N 2)
  foreach(_shape "inside;7" "appended;16" "inside;16" "appended;32" "inside;32")
    list(GET _shape 0 BIAS)
    list(GET _shape 1 WIDTH)
    configure_file(src/control_loop_shape.cpp.in ${CMAKE_CURRENT_BINARY_DIR}/control_loop_${N}_${BIAS}_${WIDTH}.cpp @ONLY)
    target_sources(sslbpinn_fw PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/control_loop_${N}_${BIAS}_${WIDTH}.cpp)
  endforeach()
endif()
target_include_directories(sslbpinn_fw PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(sslbpinn_fw PUBLIC sslbpinn_config sslbpinn_trajectory sslbpinn_hal Threads::Threads
  PRIVATE tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json CLI11::CLI11)
sslbpinn_warnings(sslbpinn_fw)

add_executable(sslbpinn-fw fw/main.cpp)
target_link_libraries(sslbpinn-fw PRIVATE sslbpinn_fw)
sslbpinn_warnings(sslbpinn-fw)
if(SSLBPINN_STATIC)
  target_link_options(sslbpinn-fw PRIVATE -static)
endif()

# The timing comparison with cyclictest (rt-tests); run by hand, not in CI: 5 alternated pairs of
# 20 s each, SCHED_FIFO 80, 1 kHz, both on CPU 1.
add_custom_target(fw-bench-cyclictest
  COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/bench/loop_vs_cyclictest.sh $<TARGET_FILE:sslbpinn-fw> 5 20 80 1000 1
  DEPENDS sslbpinn-fw USES_TERMINAL)

add_subdirectory(sim)

# The README's main command (cmake --workflow --preset demo): the full default run with plots.
add_custom_target(demo
  COMMAND sslbpinn-sim --plots ${CMAKE_BINARY_DIR}/plots --summary-json ${CMAKE_BINARY_DIR}/summary.json
  USES_TERMINAL)
