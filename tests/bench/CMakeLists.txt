# SPDX-License-Identifier: Apache-2.0
# Catch2 timing benchmarks: built with everything, run by hand (`sslbpinn_bench`), never timed in CI.
find_package(Catch2 2 REQUIRED)
add_executable(sslbpinn_bench bench_main.cpp controller_bench.cpp scaling_bench.cpp scaling_rows_a.cpp scaling_rows_b.cpp
               scaling_rows_c.cpp)
sslbpinn_warnings(sslbpinn_bench)
target_link_libraries(sslbpinn_bench PRIVATE sslbpinn_core sslbpinn_sim_hal Catch2::Catch2)
target_compile_definitions(sslbpinn_bench PRIVATE CATCH_CONFIG_ENABLE_BENCHMARKING)
# literal_controller.hpp, shared with the core's agreement test.
target_include_directories(sslbpinn_bench PRIVATE ${PROJECT_SOURCE_DIR}/tests/core)
