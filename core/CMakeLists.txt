# SPDX-License-Identifier: Apache-2.0
# core: the SS-LbPINN controller, header-only, fixed-size, heap-free. Links nothing but Eigen.
add_library(sslbpinn_core INTERFACE)
add_library(sslbpinn::core ALIAS sslbpinn_core)
target_include_directories(sslbpinn_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(sslbpinn_core INTERFACE Eigen3::Eigen)
target_compile_definitions(sslbpinn_core INTERFACE EIGEN_MPL2_ONLY)
# sslbpinn/version.hpp: the version of project(VERSION), for the programs, their JSON and users.
configure_file(${PROJECT_SOURCE_DIR}/cmake/version.hpp.in ${PROJECT_BINARY_DIR}/generated/include/sslbpinn/version.hpp
               @ONLY)
target_include_directories(sslbpinn_core INTERFACE $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated/include>)
