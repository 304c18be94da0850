# Hardware-in-the-loop tests on virtual CAN (label "hil"): natively when the host kernel has
# vcan (root), otherwise in a qemu VM booting Debian's kernel (see vcan_vm.sh, run_hil.sh).
#   ctest -L hil          # first run downloads about 85 MiB of Debian packages into the cache
# The package cache defaults to <build>/hil-cache; set SSLBPINN_HIL_CACHE (environment at
# configure time, or -D) to share it between build trees or CI runs.

# Host-side candump log parser (header-only), also used by the HIL checkers.
sslbpinn_add_test(hil_candump_log_test SOURCES candump_log_test.cpp LABELS unit)
target_include_directories(hil_candump_log_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

if(NOT CMAKE_SYSTEM_NAME STREQUAL "Linux" OR CMAKE_CROSSCOMPILING)
  message(STATUS "HIL tests: skipped (need a native Linux build)")
  return()
endif()
if(SSLBPINN_SANITIZE)
  message(STATUS "HIL tests: skipped with SSLBPINN_SANITIZE (the HIL programs link statically)")
  return()
endif()

if(DEFINED ENV{SSLBPINN_HIL_CACHE} AND NOT "$ENV{SSLBPINN_HIL_CACHE}" STREQUAL "")
  set(_hil_cache_default "$ENV{SSLBPINN_HIL_CACHE}")
else()
  set(_hil_cache_default "${CMAKE_BINARY_DIR}/hil-cache")
endif()
set(SSLBPINN_HIL_CACHE "${_hil_cache_default}" CACHE PATH
    "Cache of the Debian packages (kernel, qemu, busybox, can-utils) for the HIL VM")
set(SSLBPINN_HIL_MODE "auto" CACHE STRING
    "HIL runner: auto (native if the host has vcan, else the VM), native or vm")
set_property(CACHE SSLBPINN_HIL_MODE PROPERTY STRINGS auto native vm)
set(_hil_mode_args)
if(NOT SSLBPINN_HIL_MODE STREQUAL "auto")  # else run_hil.sh honours $SSLBPINN_HIL_MODE
  set(_hil_mode_args --mode ${SSLBPINN_HIL_MODE})
endif()

# sslbpinn_hil_static(<target>): a program that runs inside the HIL VM. Static, so the guest
# needs no libraries; the baseline x86-64 ISA, because -march=native may emit AVX-512, which
# qemu's TCG cannot run.
function(sslbpinn_hil_static target)
  target_link_options(${target} PRIVATE -static)
  target_link_libraries(${target} PRIVATE Threads::Threads)
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
    target_compile_options(${target} PRIVATE -march=x86-64 -mtune=generic)
  endif()
endfunction()

add_executable(hil_vcan_echo vcan_echo.cpp)
set_target_properties(hil_vcan_echo PROPERTIES OUTPUT_NAME vcan_echo)
sslbpinn_warnings(hil_vcan_echo)
sslbpinn_hil_static(hil_vcan_echo)

add_executable(hil_vcan_echo_check vcan_echo_check.cpp)
set_target_properties(hil_vcan_echo_check PROPERTIES OUTPUT_NAME vcan_echo_check)
sslbpinn_warnings(hil_vcan_echo_check)
target_include_directories(hil_vcan_echo_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})

# Smoke test: 5 s of 1 kHz request/response on vcan0 recorded by candump, checked on the host.
add_test(NAME hil.vcan_echo_smoke
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_hil.sh
    ${_hil_mode_args}
    --cache ${SSLBPINN_HIL_CACHE}
    --out ${CMAKE_CURRENT_BINARY_DIR}/vcan_echo_smoke
    --bin $<TARGET_FILE:hil_vcan_echo>
    --guest-script ${CMAKE_CURRENT_SOURCE_DIR}/vcan_echo_smoke.sh
    --arg 5
    --timeout 400
    -- $<TARGET_FILE:hil_vcan_echo_check>
       --log ${CMAKE_CURRENT_BINARY_DIR}/vcan_echo_smoke/candump.log
       --summary ${CMAKE_CURRENT_BINARY_DIR}/vcan_echo_smoke/vcan_echo.summary)
set_tests_properties(hil.vcan_echo_smoke PROPERTIES LABELS hil TIMEOUT 600)
