# core unit tests.
sslbpinn_add_test(tanh_net_test SOURCES tanh_net_test.cpp LIBS sslbpinn_core)
sslbpinn_add_test(golden_vectors_test SOURCES golden_vectors_test.cpp LIBS sslbpinn_core nlohmann_json::nlohmann_json sslbpinn_sim_hal)
