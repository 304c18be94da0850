# SPDX-License-Identifier: Apache-2.0
# Project-wide warning set, applied per target with sslbpinn_warnings(<target>).
function(sslbpinn_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow
    -Wnon-virtual-dtor -Wold-style-cast -Wcast-align -Woverloaded-virtual
    -Wnull-dereference -Wdouble-promotion -Wformat=2)
endfunction()
