# SPDX-License-Identifier: Apache-2.0
# core unit tests.
sslbpinn_add_test(tanh_net_test SOURCES tanh_net_test.cpp LIBS sslbpinn_core)
sslbpinn_add_test(projection_test SOURCES projection_test.cpp LIBS sslbpinn_core)
sslbpinn_add_test(controller_test SOURCES controller_test.cpp LIBS sslbpinn_core sslbpinn_sim_hal)
sslbpinn_add_test(no_allocation_test SOURCES no_allocation_test.cpp LIBS sslbpinn_core)
sslbpinn_add_test(golden_vectors_test SOURCES golden_vectors_test.cpp
                  LIBS sslbpinn_core sslbpinn_sim_hal nlohmann_json::nlohmann_json)
# The literal dynamic-size form (also the benchmark's anchor) against the core.
sslbpinn_add_test(literal_controller_test SOURCES literal_controller_test.cpp LIBS sslbpinn_core sslbpinn_sim_hal)
sslbpinn_add_test(closed_loop_test SOURCES closed_loop_test.cpp LIBS sslbpinn_core sslbpinn_sim_hal
                  LABELS unit closed_loop)

# core must build without any OS header: preprocess every public header and reject OS includes.
add_test(NAME core_includes_no_os_header
         COMMAND ${CMAKE_COMMAND} -DCXX=${CMAKE_CXX_COMPILER} -DSRC=${PROJECT_SOURCE_DIR}/core/include
                 -DEIGEN=${EIGEN3_INCLUDE_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/check_core_headers.cmake)
set_tests_properties(core_includes_no_os_header PROPERTIES LABELS unit)
