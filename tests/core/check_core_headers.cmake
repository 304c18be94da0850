# SPDX-License-Identifier: Apache-2.0
# Fails if a core header pulls in an OS interface (POSIX, Linux, sockets, threads) beyond what
# Eigen and the C++ standard library headers it uses already bring.
file(GLOB headers ${SRC}/sslbpinn/core/*.hpp)
set(baseline_src "#include <Eigen/Core>\n#include <Eigen/Cholesky>\n#include <algorithm>\n#include <array>\n#include <cmath>\n#include <numbers>\n#include <utility>\n")
file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/core_baseline.cpp "${baseline_src}")
execute_process(COMMAND ${CXX} -std=c++20 -M -I${EIGEN} ${CMAKE_CURRENT_BINARY_DIR}/core_baseline.cpp
                OUTPUT_VARIABLE base_deps RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "baseline translation unit does not compile")
endif()
string(REGEX MATCHALL "[^ \\\\\n]+\\.h[^ \\\\\n]*|[^ \\\\\n]+/[a-z_]+" base_list "${base_deps}")
foreach(h ${headers})
  execute_process(COMMAND ${CXX} -std=c++20 -M -I${SRC} -I${EIGEN} -x c++ ${h}
                  OUTPUT_VARIABLE deps RESULT_VARIABLE rc)
  if(NOT rc EQUAL 0)
    message(FATAL_ERROR "${h} does not compile on its own")
  endif()
  string(REGEX MATCHALL "[^ \\\\\n]+\\.h[^ \\\\\n]*|[^ \\\\\n]+/[a-z_]+" list "${deps}")
  list(REMOVE_ITEM list ${base_list})
  foreach(dep ${list})
    if(dep MATCHES "(unistd|pthread|sched|fcntl|poll|signal|socket|mman|ioctl|time)\\.h$|/linux/|/sys/|/(thread|mutex|condition_variable|chrono|iostream|fstream|cstdio)$")
      message(FATAL_ERROR "${h} includes an OS or I/O header: ${dep}")
    endif()
  endforeach()
endforeach()
list(LENGTH headers n)
message(STATUS "${n} core headers checked")
