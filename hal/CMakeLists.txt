# SPDX-License-Identifier: Apache-2.0
# hal: bus/actuator/clock interfaces, the SocketCAN driver, motor protocol codecs, the drive groups
# (MitDrives, OdriveDrives) and CanArm.
add_library(sslbpinn_hal STATIC
  src/can_arm.cpp
  src/can_bus.cpp
  src/can_link.cpp
  src/clock.cpp
  src/decode.cpp
  src/drive_group.cpp
  src/joint_actuators.cpp
  src/mit_codec.cpp
  src/mit_drives.cpp
  src/mit_limits.cpp
  src/odrive_codec.cpp
  src/odrive_drives.cpp
  src/socketcan_bus.cpp
  src/stop_frames.cpp)
add_library(sslbpinn::hal ALIAS sslbpinn_hal)
target_include_directories(sslbpinn_hal PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_compile_features(sslbpinn_hal PUBLIC cxx_std_20)
sslbpinn_warnings(sslbpinn_hal)
