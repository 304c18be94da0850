# SPDX-License-Identifier: Apache-2.0
# hal unit tests: codecs, bus helpers, clock, SocketCAN error paths, the drive groups and CanArm over the
# virtual bus.
sslbpinn_add_test(hal_mit_codec_test SOURCES mit_codec_test.cpp LIBS sslbpinn_hal)
sslbpinn_add_test(hal_odrive_codec_test SOURCES odrive_codec_test.cpp LIBS sslbpinn_hal)
sslbpinn_add_test(hal_mit_drives_test SOURCES mit_drives_test.cpp LIBS sslbpinn_hal sslbpinn_sim_can
  LABELS unit threads)
sslbpinn_add_test(hal_odrive_drives_test SOURCES odrive_drives_test.cpp LIBS sslbpinn_hal sslbpinn_sim_can
  LABELS unit threads)
sslbpinn_add_test(hal_can_arm_test SOURCES can_arm_test.cpp LIBS sslbpinn_hal sslbpinn_sim_can
  LABELS unit threads)
sslbpinn_add_test(hal_drives_alloc_test SOURCES drives_alloc_test.cpp LIBS sslbpinn_hal sslbpinn_sim_can
  LABELS unit threads)
sslbpinn_add_test(hal_socketcan_bus_test SOURCES socketcan_bus_test.cpp LIBS sslbpinn_hal)
sslbpinn_add_test(hal_can_bus_test SOURCES can_bus_test.cpp LIBS sslbpinn_hal)
sslbpinn_add_test(hal_clock_test SOURCES clock_test.cpp LIBS sslbpinn_hal)
# The virtual bus and drive emulators live in sim_hal/can; their tests sit here with the driver's.
sslbpinn_add_test(hal_virtual_can_bus_test SOURCES virtual_can_bus_test.cpp LIBS sslbpinn_sim_can
  LABELS unit threads)
sslbpinn_add_test(hal_drive_emulators_test SOURCES drive_emulators_test.cpp LIBS sslbpinn_sim_can)
sslbpinn_add_test(hal_stop_frames_test SOURCES stop_frames_test.cpp LIBS sslbpinn_hal sslbpinn_sim_can)
sslbpinn_add_test(hal_can_link_test SOURCES can_link_test.cpp LIBS sslbpinn_hal)
if(CMAKE_CROSSCOMPILING)
  target_compile_definitions(hal_can_link_test PRIVATE SSLBPINN_TEST_EMULATED=1)
endif()
sslbpinn_add_test(hal_bus_load_test SOURCES bus_load_test.cpp LIBS sslbpinn_hal)
