# sim_hal plant tests.
sslbpinn_add_test(plant_test SOURCES plant_test.cpp LIBS sslbpinn_sim_hal)
