# SPDX-License-Identifier: Apache-2.0
# sim_hal/can: in-process virtual CAN bus and drive emulators (MIT mode, ODrive CAN Simple 0.6).
find_package(Threads REQUIRED)
add_library(sslbpinn_sim_can STATIC
  virtual_can_bus.cpp
  mit_motor_emulator.cpp
  odrive_axis_emulator.cpp)
add_library(sslbpinn::sim_can ALIAS sslbpinn_sim_can)
target_include_directories(sslbpinn_sim_can PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/../include> $<INSTALL_INTERFACE:include>)
target_link_libraries(sslbpinn_sim_can PUBLIC sslbpinn_hal Threads::Threads)
sslbpinn_warnings(sslbpinn_sim_can)
