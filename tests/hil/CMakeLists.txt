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
set(_hil_dir ${CMAKE_CURRENT_SOURCE_DIR})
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

# sslbpinn_add_hil_test(<name> GUEST_SCRIPT <file> [BINS <target|file>...] [DATA <file>...]
#                       [ARGS <arg>...] [ENV <K=V>...] [REALTIME] [TIMEOUT <s>]
#                       [CHECK <target|program> [<arg>...]])
# Registers ctest "hil.<name>" (label hil): run_hil.sh runs GUEST_SCRIPT with the BINS on a
# vcan interface, natively or in the VM, collects $HIL_OUT into
# ${CMAKE_CURRENT_BINARY_DIR}/hil-results/<name>, then runs CHECK there (relative arguments are
# relative to that directory). BINS must be static executables (see sslbpinn_hil_static).
# TIMEOUT (default 600) is ctest's limit; the VM run gets TIMEOUT - 120 s, the rest is for a
# cold package download.
function(sslbpinn_add_hil_test name)
  cmake_parse_arguments(H "REALTIME" "GUEST_SCRIPT;TIMEOUT" "BINS;DATA;ARGS;ENV;CHECK" ${ARGN})
  if(NOT H_GUEST_SCRIPT)
    message(FATAL_ERROR "sslbpinn_add_hil_test(${name}): GUEST_SCRIPT is required")
  endif()
  if(NOT H_TIMEOUT)
    set(H_TIMEOUT 600)
  endif()
  math(EXPR vm_timeout "${H_TIMEOUT} - 120")
  if(vm_timeout LESS 60)
    message(FATAL_ERROR "sslbpinn_add_hil_test(${name}): TIMEOUT must be at least 180")
  endif()
  get_filename_component(script "${H_GUEST_SCRIPT}" ABSOLUTE)
  set(args --cache ${SSLBPINN_HIL_CACHE} --out ${CMAKE_CURRENT_BINARY_DIR}/hil-results/${name}
           --guest-script ${script} --timeout ${vm_timeout} ${_hil_mode_args})
  foreach(b IN LISTS H_BINS)
    if(TARGET ${b})
      list(APPEND args --bin $<TARGET_FILE:${b}>)
    else()
      get_filename_component(b "${b}" ABSOLUTE)
      list(APPEND args --bin ${b})
    endif()
  endforeach()
  foreach(d IN LISTS H_DATA)
    get_filename_component(d "${d}" ABSOLUTE)
    list(APPEND args --data ${d})
  endforeach()
  foreach(a IN LISTS H_ARGS)
    list(APPEND args --arg ${a})
  endforeach()
  foreach(e IN LISTS H_ENV)
    list(APPEND args --env ${e})
  endforeach()
  if(H_REALTIME)
    list(APPEND args --realtime)
  endif()
  if(H_CHECK)
    list(POP_FRONT H_CHECK check_cmd)
    if(TARGET ${check_cmd})
      set(check_cmd $<TARGET_FILE:${check_cmd}>)
    endif()
    list(APPEND args -- ${check_cmd} ${H_CHECK})
  endif()
  add_test(NAME hil.${name} COMMAND bash ${_hil_dir}/run_hil.sh ${args})
  set_tests_properties(hil.${name} PROPERTIES LABELS hil TIMEOUT ${H_TIMEOUT})
endfunction()

# Smoke test: 5 s of 1 kHz request/response on vcan recorded by candump, checked on the host.
sslbpinn_add_hil_test(vcan_echo_smoke
  GUEST_SCRIPT vcan_echo_smoke.sh
  BINS hil_vcan_echo
  ARGS 5
  CHECK hil_vcan_echo_check --log candump.log --summary vcan_echo.summary)
