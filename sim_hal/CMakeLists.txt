# SPDX-License-Identifier: Apache-2.0
# sim_hal: simulated arms behind the same interfaces as the hardware (in process, and on CAN).
add_library(sslbpinn_sim_hal INTERFACE)
add_library(sslbpinn::sim_hal ALIAS sslbpinn_sim_hal)
target_include_directories(sslbpinn_sim_hal INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(sslbpinn_sim_hal INTERFACE sslbpinn_core)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/can/CMakeLists.txt)
  add_subdirectory(can)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/plant/CMakeLists.txt)
  add_subdirectory(plant)
endif()
