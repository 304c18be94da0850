# hal unit tests: codecs, bus helpers, clock, SocketCAN error paths, MotorDriver over the virtual bus.
sslbpinn_add_test(hal_mit_codec_test SOURCES mit_codec_test.cpp LIBS sslbpinn_hal)
sslbpinn_add_test(hal_odrive_codec_test SOURCES odrive_codec_test.cpp LIBS sslbpinn_hal)
sslbpinn_add_test(hal_motor_driver_mit_test SOURCES motor_driver_mit_test.cpp LIBS sslbpinn_hal sslbpinn_sim_can)
sslbpinn_add_test(hal_motor_driver_odrive_test SOURCES motor_driver_odrive_test.cpp LIBS sslbpinn_hal sslbpinn_sim_can)
sslbpinn_add_test(hal_motor_driver_alloc_test SOURCES motor_driver_alloc_test.cpp LIBS sslbpinn_hal sslbpinn_sim_can)
