# SPDX-License-Identifier: Apache-2.0
# sslbpinn-sim: the paper's simulation over many seeds, and studies over configuration keys
# (library for the tests, thin executable).
if(NOT TARGET Boost::headers)  # a cross build defines it (cmake/CrossDeps.cmake)
  find_package(Boost 1.71 REQUIRED)  # Boost.Math (header-only): the Student t and binomial distributions
endif()
add_library(sslbpinn_simapp STATIC
  cli.cpp experiment.cpp report.cpp seeds.cpp plot_script.cpp run_pool.cpp
  statistics.cpp study_file.cpp study_results.cpp study_report.cpp study_runner.cpp)
target_include_directories(sslbpinn_simapp PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
# The configuration's table reader (toml_reader.hpp): a study applies its values as tables.
target_include_directories(sslbpinn_simapp PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src)
target_link_libraries(sslbpinn_simapp
  PUBLIC sslbpinn_fw sslbpinn_config sslbpinn_core sslbpinn_sim_hal
  PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json tomlplusplus::tomlplusplus Boost::headers Threads::Threads)
target_compile_definitions(sslbpinn_simapp PRIVATE
  SSLBPINN_PLOT_SCRIPT="${CMAKE_CURRENT_SOURCE_DIR}/plot_results.py"
  SSLBPINN_STUDY_PLOT_SCRIPT="${PROJECT_SOURCE_DIR}/studies/plot_study.py")
sslbpinn_warnings(sslbpinn_simapp)

add_executable(sslbpinn-sim main.cpp)
target_link_libraries(sslbpinn-sim PRIVATE sslbpinn_simapp)
sslbpinn_warnings(sslbpinn-sim)
if(SSLBPINN_STATIC)
  target_link_options(sslbpinn-sim PRIVATE -static)
endif()
