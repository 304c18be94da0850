# SPDX-License-Identifier: Apache-2.0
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

# sslbpinn_hil_baseline_isa(<target>): compile for the baseline x86-64 ISA, because
# -march=native may emit AVX-512, which qemu's TCG cannot run.
# sslbpinn_hil_static(<target>): a program that runs inside the HIL VM. Static, so the guest
# needs no libraries, and baseline ISA.
function(sslbpinn_hil_baseline_isa target)
  if(CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64)$")
    target_compile_options(${target} PRIVATE -march=x86-64 -mtune=generic)
  endif()
endfunction()
function(sslbpinn_hil_static target)
  target_link_options(${target} PRIVATE -static)
  target_link_libraries(${target} PRIVATE Threads::Threads)
  sslbpinn_hil_baseline_isa(${target})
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
#                       [ARGS <arg>...] [ENV <K=V>...] [REALTIME] [ICOUNT_SHIFT <n>]
#                       [TIMEOUT <s>] [CHECK <target|program> [<arg>...]])
# Registers ctest "hil.<name>" (label hil): run_hil.sh runs GUEST_SCRIPT with the BINS on a
# vcan interface, natively or in the VM, collects $HIL_OUT into
# ${CMAKE_CURRENT_BINARY_DIR}/hil-results/<name>, then runs CHECK there (relative arguments are
# relative to that directory). BINS must be static executables (see sslbpinn_hil_static).
# TIMEOUT (default 600) is ctest's limit; the VM run gets TIMEOUT - 120 s, the rest is for a
# cold package download. ICOUNT_SHIFT (VM virtual time: 2^n ns per guest instruction, default 3)
# makes the guest CPU faster in virtual time for tests with a heavy per-tick load.
function(sslbpinn_add_hil_test name)
  cmake_parse_arguments(H "REALTIME" "GUEST_SCRIPT;TIMEOUT;ICOUNT_SHIFT" "BINS;DATA;ARGS;ENV;CHECK" ${ARGN})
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
  if(DEFINED H_ICOUNT_SHIFT)
    list(APPEND args --icount-shift ${H_ICOUNT_SHIFT})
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

# sslbpinn_hil_sources(<var> <library>...): the absolute paths of the libraries' sources, to
# compile them again for the VM.
function(sslbpinn_hil_sources var)
  set(out)
  foreach(lib IN LISTS ARGN)
    get_target_property(src ${lib} SOURCES)
    get_target_property(dir ${lib} SOURCE_DIR)
    foreach(s IN LISTS src)
      if(IS_ABSOLUTE "${s}")
        list(APPEND out ${s})
      else()
        list(APPEND out ${dir}/${s})
      endif()
    endforeach()
  endforeach()
  set(${var} ${out} PARENT_SCOPE)
endfunction()

# ------------------------------------------------------------------ tracking: plant + controller
if(TARGET sslbpinn_can_plant)
  # Baseline-ISA copies of the libraries the VM programs link (the regular ones may be built
  # with -march=native, which qemu's CPU cannot run).
  sslbpinn_hil_sources(_hil_portable_src sslbpinn_hal sslbpinn_sim_can sslbpinn_can_plant)
  add_library(hil_portable STATIC ${_hil_portable_src})
  target_include_directories(hil_portable PUBLIC
    $<TARGET_PROPERTY:sslbpinn_hal,INTERFACE_INCLUDE_DIRECTORIES>
    $<TARGET_PROPERTY:sslbpinn_sim_can,INTERFACE_INCLUDE_DIRECTORIES>
    $<TARGET_PROPERTY:sslbpinn_can_plant,INTERFACE_INCLUDE_DIRECTORIES>)
  target_link_libraries(hil_portable PUBLIC sslbpinn_sim_hal Threads::Threads)
  sslbpinn_warnings(hil_portable)
  sslbpinn_hil_baseline_isa(hil_portable)

  # sslbpinn-plant, static, for the VM.
  add_executable(hil_sslbpinn_plant ${PROJECT_SOURCE_DIR}/sim_hal/plant/main.cpp)
  set_target_properties(hil_sslbpinn_plant PROPERTIES OUTPUT_NAME sslbpinn-plant)
  target_link_libraries(hil_sslbpinn_plant PRIVATE hil_portable CLI11::CLI11)
  sslbpinn_warnings(hil_sslbpinn_plant)
  sslbpinn_hil_static(hil_sslbpinn_plant)

endif()

# ------------------------------------------------------------------ the firmware end to end
if(TARGET hil_portable AND TARGET sslbpinn_fw)
  # Baseline-ISA copies of the configuration and runtime libraries for a static sslbpinn-fw.
  # toml++ is used header-only: the build machine has no static libtomlplusplus.
  sslbpinn_hil_sources(_hil_fw_src sslbpinn_config sslbpinn_trajectory sslbpinn_fw)
  # The guest's firmware runs the paper's network shape only (the HIL configurations'): the other
  # shapes' loops are left out of its build (SSLBPINN_PAPER_SHAPE_ONLY in control_loop.cpp).
  list(FILTER _hil_fw_src EXCLUDE REGEX "control_loop_[0-9]+_(appended|inside)_[0-9]+\\.cpp$")
  get_target_property(_toml_inc tomlplusplus::tomlplusplus INTERFACE_INCLUDE_DIRECTORIES)
  add_library(hil_portable_fw STATIC ${_hil_fw_src})
  target_include_directories(hil_portable_fw PUBLIC
    $<TARGET_PROPERTY:sslbpinn_fw,INTERFACE_INCLUDE_DIRECTORIES>)
  target_include_directories(hil_portable_fw SYSTEM PRIVATE ${_toml_inc})
  target_include_directories(hil_portable_fw PRIVATE ${PROJECT_SOURCE_DIR}/firmware/src)
  target_compile_definitions(hil_portable_fw PRIVATE TOML_HEADER_ONLY=1 SSLBPINN_PAPER_SHAPE_ONLY=1)
  target_link_libraries(hil_portable_fw PUBLIC hil_portable PRIVATE nlohmann_json::nlohmann_json CLI11::CLI11)
  sslbpinn_warnings(hil_portable_fw)
  sslbpinn_hil_baseline_isa(hil_portable_fw)

  add_executable(hil_sslbpinn_fw ${PROJECT_SOURCE_DIR}/firmware/fw/main.cpp)
  set_target_properties(hil_sslbpinn_fw PROPERTIES OUTPUT_NAME sslbpinn-fw)
  target_link_libraries(hil_sslbpinn_fw PRIVATE hil_portable_fw)
  sslbpinn_warnings(hil_sslbpinn_fw)
  sslbpinn_hil_static(hil_sslbpinn_fw)

  # Test-only: sslbpinn-fw whose K-th CAN frame write crashes ($SSLBPINN_TEST_CRASH_AT_FRAME, see
  # fw_crash_hook.cpp); the crash trigger exists in this program only.
  add_executable(hil_sslbpinn_fw_crash ${PROJECT_SOURCE_DIR}/firmware/fw/main.cpp fw_crash_hook.cpp)
  set_target_properties(hil_sslbpinn_fw_crash PROPERTIES OUTPUT_NAME sslbpinn-fw-crash)
  target_link_libraries(hil_sslbpinn_fw_crash PRIVATE hil_portable_fw)
  target_link_options(hil_sslbpinn_fw_crash PRIVATE -Wl,--wrap=write)
  sslbpinn_warnings(hil_sslbpinn_fw_crash)
  sslbpinn_hil_static(hil_sslbpinn_fw_crash)

  # Prints the interface's link down/up changes (rtnetlink): the TX-queue flush seen from outside.
  add_executable(hil_link_monitor link_monitor.cpp)
  set_target_properties(hil_link_monitor PROPERTIES OUTPUT_NAME link-monitor)
  sslbpinn_warnings(hil_link_monitor)
  sslbpinn_hil_static(hil_link_monitor)

  # Runs a program under the service unit's restrictions, read from the unit file (seccomp for
  # RestrictAddressFamilies: libseccomp, linked statically for the VM).
  find_library(SSLBPINN_SECCOMP_STATIC NAMES libseccomp.a)
  find_path(SSLBPINN_SECCOMP_INCLUDE_DIR seccomp.h)
  if(SSLBPINN_SECCOMP_STATIC AND SSLBPINN_SECCOMP_INCLUDE_DIR)
    add_executable(hil_unit_sandbox unit_sandbox.cpp)
    set_target_properties(hil_unit_sandbox PROPERTIES OUTPUT_NAME unit-sandbox)
    target_include_directories(hil_unit_sandbox SYSTEM PRIVATE ${SSLBPINN_SECCOMP_INCLUDE_DIR})
    target_link_libraries(hil_unit_sandbox PRIVATE ${SSLBPINN_SECCOMP_STATIC})
    sslbpinn_warnings(hil_unit_sandbox)
    sslbpinn_hil_static(hil_unit_sandbox)
  else()
    message(STATUS "hil.fw_bus_off_unit*: skipped (no static libseccomp: apt-get install libseccomp-dev)")
  endif()

  add_executable(hil_fw_tracking_check hil_fw_tracking_check.cpp)
  target_include_directories(hil_fw_tracking_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(hil_fw_tracking_check PRIVATE sslbpinn_fw nlohmann_json::nlohmann_json)
  sslbpinn_warnings(hil_fw_tracking_check)

  # sslbpinn-fw tracking the paper's trajectory over vcan against sslbpinn-plant in lock step, one
  # test per arm: <test name> <config> <buses> <sslbpinn-plant options>. Virtual time with 2 ns per
  # guest instruction: at the default 8 ns a tick plus the plant's round does not fit in 1 ms.
  set(_hil_cfg ${CMAKE_CURRENT_SOURCE_DIR}/config)
  # The links of the configurations' [plant], one --planar-links each (a ';' would split the list).
  set(_planar3 "--planar-links|6,0.6,0.3,0.25,5,0|--planar-links|4,0.5,0.25,0.12,2,0|--planar-links|2.5,0.4,0.2,0.08,1,0")
  set(_planar4 "--planar-links|6,0.6,0.3,0.25,5,0|--planar-links|4.5,0.5,0.25,0.15,3,0|--planar-links|3,0.45,0.22,0.1,2,0|--planar-links|2,0.4,0.2,0.06,1,0")
  set(_tracking
    "mit|fw-hil-mit.toml|1|--protocol|mit"
    "odrive|fw-hil-odrive.toml|1|--protocol|odrive"
    "three_mit|fw-hil-3mit.toml|1|--joint|mit:0:1|--joint|mit:0:2|--joint|mit:0:3|${_planar3}|--q0|0.4,-0.3,0.2"
    "four_two_buses|fw-hil-4-two-buses.toml|2|--joint|mit:0:1|--joint|mit:0:2|--joint|mit:1:3|--joint|odrive:1:4|${_planar4}|--q0|0.4,-0.3,0.2,-0.1")
  foreach(t IN LISTS _tracking)
    string(REPLACE "|" ";" t "${t}")
    list(POP_FRONT t name config buses)
    # Three and four links cost the plant three and four times one link's integration: at 1 ns per
    # guest instruction its round fits the read deadline with room (at 2 ns three links left a
    # stale tick now and then).
    set(_shift 1)
    if(name STREQUAL "four_two_buses" OR name STREQUAL "three_mit")
      set(_shift 0)
    endif()
    sslbpinn_add_hil_test(tracking_${name}
      GUEST_SCRIPT hil_fw_tracking.sh
      BINS hil_sslbpinn_plant hil_sslbpinn_fw
      DATA ${_hil_cfg}/${config}
      ARGS ${config} ${buses} 5 ${t}
      ICOUNT_SHIFT ${_shift}
      CHECK hil_fw_tracking_check --seconds 5)
    # Exact lock step (no stale tick, no missed reply): alone, as a loaded host stretches the
    # guest's idle time (one stale tick of three joints beside other tests and two busy loops).
    set_tests_properties(hil.tracking_${name} PROPERTIES RUN_SERIAL TRUE)
  endforeach()

  # A trajectory from a file, from a start pose away from it: the approach is on the bus, every
  # torque within torque_max from the first command.
  sslbpinn_add_hil_test(tracking_csv_from_away
    GUEST_SCRIPT hil_fw_tracking.sh
    BINS hil_sslbpinn_plant hil_sslbpinn_fw
    DATA ${_hil_cfg}/fw-hil-csv.toml ${_hil_cfg}/hil-trajectory.csv
    ARGS fw-hil-csv.toml 1 5 --protocol mit --q0 0.7,-0.5
    ICOUNT_SHIFT 1
    CHECK hil_fw_tracking_check --seconds 5)
  set_tests_properties(hil.tracking_csv_from_away PROPERTIES RUN_SERIAL TRUE)

  add_executable(hil_fw_check hil_fw_check.cpp)
  target_include_directories(hil_fw_check PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(hil_fw_check PRIVATE sslbpinn_hal nlohmann_json::nlohmann_json)
  sslbpinn_warnings(hil_fw_check)

  # The firmware against the plant over vcan, one fault each (virtual time, 1 kHz):
  # <test name> <scenario> <protocol> <seconds>. crash_*: the test build crashes inside a tick;
  # bus_off_unit*: sslbpinn-fw under the service unit's restrictions (unit-sandbox), with and
  # without CAP_NET_ADMIN.
  set(_fw_data ${CMAKE_CURRENT_SOURCE_DIR}/config/fw-hil-mit.toml ${CMAKE_CURRENT_SOURCE_DIR}/config/fw-hil-odrive.toml
               ${PROJECT_SOURCE_DIR}/firmware/systemd/sslbpinn-fw.service)
  set(_fw_tests kill_restart_mit|kill_restart|mit|3 kill_restart_odrive|kill_restart|odrive|3
                delay_mit|delay|mit|2 delay_short_mit|delay_short|mit|2 bus_off_mit|bus_off|mit|2
                crash_mit|crash|mit|2 crash_odrive|crash|odrive|2)
  if(TARGET hil_unit_sandbox)
    list(APPEND _fw_tests bus_off_unit_mit|bus_off_unit|mit|2 bus_off_unit_nocap_mit|bus_off_unit_nocap|mit|2)
  endif()
  foreach(t IN LISTS _fw_tests)
    string(REPLACE "|" ";" t "${t}")
    list(GET t 0 name)
    list(GET t 1 scenario)
    list(GET t 2 proto)
    list(GET t 3 seconds)
    set(_bins hil_sslbpinn_plant hil_sslbpinn_fw hil_link_monitor)
    if(scenario STREQUAL "crash")
      list(APPEND _bins hil_sslbpinn_fw_crash)
    elseif(scenario MATCHES "^bus_off_unit")
      list(APPEND _bins hil_unit_sandbox)
    endif()
    sslbpinn_add_hil_test(fw_${name}
      GUEST_SCRIPT hil_fw_faults.sh
      BINS ${_bins}
      DATA ${_fw_data}
      ARGS ${scenario} ${proto} ${seconds}
      ICOUNT_SHIFT 1
      CHECK hil_fw_check --scenario ${scenario} --protocol ${proto} --seconds ${seconds})
  endforeach()
endif()
