# sslbpinn-sim: the paper's simulation over many seeds (library for the tests, thin executable).
add_library(sslbpinn_simapp STATIC cli.cpp experiment.cpp report.cpp seeds.cpp)
target_include_directories(sslbpinn_simapp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sslbpinn_simapp
  PUBLIC sslbpinn_fw sslbpinn_config sslbpinn_core sslbpinn_sim_hal
  PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads)
target_compile_definitions(sslbpinn_simapp PRIVATE
  SSLBPINN_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_results.py")
sslbpinn_warnings(sslbpinn_simapp)

add_executable(sslbpinn-sim main.cpp)
target_link_libraries(sslbpinn-sim PRIVATE sslbpinn_simapp)
sslbpinn_warnings(sslbpinn-sim)
if(SSLBPINN_STATIC)
  target_link_options(sslbpinn-sim PRIVATE -static)
endif()
