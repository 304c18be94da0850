# firmware: the runtime layer. Configuration and weight files (sslbpinn_config) and the
# simulation program sslbpinn-sim; the real-time loop will sit beside them.
find_package(nlohmann_json REQUIRED)

add_library(sslbpinn_config STATIC
  src/config_error.cpp
  src/controller_toml.cpp
  src/weights_file.cpp)
add_library(sslbpinn::config ALIAS sslbpinn_config)
target_include_directories(sslbpinn_config PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(sslbpinn_config PUBLIC sslbpinn_core sslbpinn_sim_hal PRIVATE tomlplusplus::tomlplusplus)
target_compile_features(sslbpinn_config PUBLIC cxx_std_20)
sslbpinn_warnings(sslbpinn_config)

add_subdirectory(sim)

# The README's main command (cmake --workflow --preset demo): the full default run with plots.
add_custom_target(demo
  COMMAND sslbpinn-sim --plots ${CMAKE_BINARY_DIR}/plots --summary-json ${CMAKE_BINARY_DIR}/summary.json
  USES_TERMINAL)
