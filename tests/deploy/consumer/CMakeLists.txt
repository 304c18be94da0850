# SPDX-License-Identifier: Apache-2.0
# A user's project: the installed controller through find_package(sslbpinn).
cmake_minimum_required(VERSION 3.25)
project(sslbpinn_consumer LANGUAGES CXX)
find_package(sslbpinn 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE sslbpinn::core)
target_compile_definitions(consumer PRIVATE SSLBPINN_PACKAGE_VERSION="${sslbpinn_VERSION}")
