# SPDX-License-Identifier: Apache-2.0
# sim_hal/plant: sslbpinn-plant, the simulated arm on a CAN interface (CanPlant + SocketCAN).
add_library(sslbpinn_can_plant STATIC can_plant.cpp arm_simulation.cpp)
add_library(sslbpinn::can_plant ALIAS sslbpinn_can_plant)
target_include_directories(sslbpinn_can_plant PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(sslbpinn_can_plant PUBLIC sslbpinn_sim_hal sslbpinn_sim_can)
sslbpinn_warnings(sslbpinn_can_plant)

add_executable(sslbpinn-plant main.cpp)
target_link_libraries(sslbpinn-plant PRIVATE sslbpinn_can_plant CLI11::CLI11)
sslbpinn_warnings(sslbpinn-plant)
