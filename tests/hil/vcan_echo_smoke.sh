#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Guest script of the hil.vcan_echo_smoke test (in the VM through vcan_vm.sh, or natively
# through run_hil.sh): vcan_echo's 1 kHz request/response loop while candump records the bus.
# Leaves candump.log and vcan_echo.summary in $HIL_OUT for vcan_echo_check.
# Argument: [SECONDS] of 1 kHz traffic (default 5).
set -eu
. "$HIL_LIB"

seconds=${1:-5}
max_late=-1                                  # real time: late replies are only reported
[ "$HIL_MODE" = vm-icount ] && max_late=0    # virtual time is deterministic: none may be late

hil_candump_start "$HIL_OUT/candump.log"
rc=0
vcan_echo --iface "$HIL_IFACE" --seconds "$seconds" --period-us 1000 --max-late "$max_late" \
  --summary "$HIL_OUT/vcan_echo.summary" || rc=$?
hil_candump_stop
hil_log "vcan_echo exit status $rc, $(wc -l <"$HIL_OUT/candump.log") lines recorded by candump"
exit "$rc"
