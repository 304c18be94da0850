# core: the SS-LbPINN controller, header-only, fixed-size, heap-free. Links nothing but Eigen.
add_library(sslbpinn_core INTERFACE)
add_library(sslbpinn::core ALIAS sslbpinn_core)
target_include_directories(sslbpinn_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:include>)
target_link_libraries(sslbpinn_core INTERFACE Eigen3::Eigen)
target_compile_definitions(sslbpinn_core INTERFACE EIGEN_MPL2_ONLY)
