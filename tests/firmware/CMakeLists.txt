# firmware unit tests: configuration and weight files, and the sslbpinn-sim pieces.
sslbpinn_add_test(controller_toml_test SOURCES controller_toml_test.cpp LIBS sslbpinn_config)
sslbpinn_add_test(weights_file_test SOURCES weights_file_test.cpp LIBS sslbpinn_config)
sslbpinn_add_test(sim_metrics_test SOURCES sim_metrics_test.cpp LIBS sslbpinn_simapp)
sslbpinn_add_test(sim_experiment_test SOURCES sim_experiment_test.cpp LIBS sslbpinn_simapp)
sslbpinn_add_test(sim_cli_test SOURCES sim_cli_test.cpp LIBS sslbpinn_simapp)
target_compile_definitions(controller_toml_test PRIVATE
  SSLBPINN_PAPER_TOML="${PROJECT_SOURCE_DIR}/firmware/config/paper.toml")
