#!/bin/sh
# Guest script of the hil.tracking_* tests: sslbpinn-plant (lock step, no noise) and
# sslbpinn-hil-driver on $HIL_IFACE while candump records the bus. Leaves candump.log,
# hil_driver.txt, ticks.csv, weights.txt, plant.summary and the two programs' logs in $HIL_OUT
# for hil_tracking_check.
# Arguments: PROTOCOL (mit|odrive) SECONDS [extra sslbpinn-plant options, e.g. fault injection]
set -eu
. "$HIL_LIB"

protocol=$1
seconds=$2
shift 2
allow=""
[ $# -gt 0 ] && allow=--allow-missing   # a fault scenario: missing replies are the expected outcome

n=$(hil_receivers "$HIL_IFACE")
sslbpinn-plant --bus "can:$HIL_IFACE" --protocol "$protocol" --lockstep --no-noise --t-max 80 \
  --summary "$HIL_OUT/plant.summary" "$@" >"$HIL_OUT/plant.log" 2>&1 &
plant=$!
hil_wait_receivers "$HIL_IFACE" $((n + 1)) 30
hil_candump_start "$HIL_OUT/candump.log"
rc=0
sslbpinn-hil-driver --iface "$HIL_IFACE" --protocol "$protocol" --seconds "$seconds" --t-max 80 \
  --out "$HIL_OUT" $allow >"$HIL_OUT/driver.log" 2>&1 || rc=$?
hil_candump_stop
kill "$plant" 2>/dev/null || true
wait "$plant" || true
cat "$HIL_OUT/driver.log"
hil_log "driver exit status $rc, $(wc -l <"$HIL_OUT/candump.log") frames recorded by candump"
[ -s "$HIL_OUT/plant.summary" ] || { hil_log "plant wrote no summary"; cat "$HIL_OUT/plant.log"; exit 1; }
exit "$rc"
