# sim_hal plant tests.
sslbpinn_add_test(plant_test SOURCES plant_test.cpp LIBS sslbpinn_sim_hal)
sslbpinn_add_test(can_plant_test SOURCES can_plant_test.cpp LIBS sslbpinn_can_plant LABELS unit threads)
target_include_directories(can_plant_test PRIVATE ${PROJECT_SOURCE_DIR}/tests/hil)
sslbpinn_add_test(can_plant_alloc_test SOURCES can_plant_alloc_test.cpp LIBS sslbpinn_can_plant)
