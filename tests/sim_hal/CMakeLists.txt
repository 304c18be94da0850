# SPDX-License-Identifier: Apache-2.0
# sim_hal plant tests.
sslbpinn_add_test(plant_test SOURCES plant_test.cpp LIBS sslbpinn_sim_hal)
sslbpinn_add_test(can_plant_test SOURCES can_plant_test.cpp LIBS sslbpinn_can_plant LABELS unit threads)
sslbpinn_add_test(can_plant_alloc_test SOURCES can_plant_alloc_test.cpp LIBS sslbpinn_can_plant)
# sslbpinn-plant run as a process: native builds only (a cross build's test under qemu-user cannot
# exec a target binary without binfmt_misc).
if(NOT CMAKE_CROSSCOMPILING)
  sslbpinn_add_test(plant_cli_test SOURCES plant_cli_test.cpp)
  add_dependencies(plant_cli_test sslbpinn-plant)
  target_compile_definitions(plant_cli_test PRIVATE SSLBPINN_PLANT_BIN="$<TARGET_FILE:sslbpinn-plant>")
endif()
