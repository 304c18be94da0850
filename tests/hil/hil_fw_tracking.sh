#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Guest script of the hil.tracking_* tests: sslbpinn-fw drives the arm of CONFIG for SECONDS against
# sslbpinn-plant (lock step, no noise) on one or two buses while candump records each bus. Leaves
# fw.toml (CONFIG on this run's interfaces), candump_bus<i>.log, fw.csv, stats.json, plant.summary
# and both programs' logs in $HIL_OUT for hil_fw_tracking_check.
# Arguments: CONFIG BUSES SECONDS [sslbpinn-plant options: the arm's drives and model]
set -eu
. "$HIL_LIB"

config=$HIL_DATA/$1
buses=$2
seconds=$3
shift 3
if [ "$buses" = 2 ] && [ -z "${HIL_IFACE2:-}" ]; then
  hil_log "this test needs a second vcan interface (SSLBPINN_HIL_IFACE2, or vcan1 up)"
  exit 1
fi
# The configuration names vcan0 and vcan1: this run's interfaces.
sed -e 's/"vcan0"/"@bus0@"/g' -e 's/vcan1/@bus1@/g' -e "s/@bus0@/$HIL_IFACE/g" -e "s/@bus1@/${HIL_IFACE2:-vcan1}/g" \
  "$config" >"$HIL_OUT/fw.toml"
# A trajectory file the configuration names sits beside it.
for f in "$HIL_DATA"/*.csv; do
  [ -e "$f" ] && cp "$f" "$HIL_OUT/"
done

ifaces=$HIL_IFACE
[ "$buses" = 2 ] && ifaces="$HIL_IFACE $HIL_IFACE2"
bus_args=""
before=""
for i in $ifaces; do
  bus_args="$bus_args --bus can:$i"
  before="$before $(hil_receivers "$i")"
done
# shellcheck disable=SC2086
sslbpinn-plant $bus_args --lockstep --no-noise --t-max 80 --summary "$HIL_OUT/plant.summary" "$@" \
  >"$HIL_OUT/plant.log" 2>&1 &
plant=$!
set -- $before
k=0
for i in $ifaces; do
  hil_wait_receivers "$i" $(($1 + 1)) 30
  shift
  HIL_CANDUMP_IFACE=$i hil_candump_start "$HIL_OUT/candump_bus$k.log"
  k=$((k + 1))
done
rc=0
sslbpinn-fw --config "$HIL_OUT/fw.toml" --duration "$seconds" --csv "$HIL_OUT/fw.csv" \
  --stats-json "$HIL_OUT/stats.json" --quiet >"$HIL_OUT/fw.log" 2>&1 || rc=$?
hil_candump_stop
kill "$plant" 2>/dev/null || true
wait "$plant" || true
cat "$HIL_OUT/fw.log"
for f in "$HIL_OUT"/candump_bus*.log; do hil_log "$(basename "$f"): $(wc -l <"$f") frames"; done
hil_log "sslbpinn-fw exit status $rc"
[ -s "$HIL_OUT/plant.summary" ] || { hil_log "plant wrote no summary"; cat "$HIL_OUT/plant.log"; exit 1; }
exit "$rc"
