#!/bin/sh
# SPDX-License-Identifier: Apache-2.0
# Guest script of the hil.fw_* tests: sslbpinn-fw (the firmware, real-time loop on absolute
# deadlines) against sslbpinn-plant (lock step, no noise) on $HIL_IFACE while candump records the
# bus, with one fault injected. Leaves candump.log, stats.json, fw.log, fw.csv, events.txt and the
# plants' logs and summaries in $HIL_OUT for hil_fw_check.
# Arguments: SCENARIO PROTOCOL SECONDS
#   kill_restart  the plant is killed (SIGKILL) 0.5 s after the firmware runs; once the firmware is
#                 in safe-stop a new plant is started; after 0.3 s of it the firmware gets SIGUSR1
#                 (re-enable) and runs to the end of SECONDS.
#   delay         from plant time 1.0 s every frame of the plant is held 5 ms (more than
#                 stale_ticks periods).
#   delay_short   the same with 2.5 ms, within the stale budget.
#   bus_off       the plant sends a bus-off error frame at plant time 1.0 s; link-monitor records
#                 the interface going down and up (the firmware's TX-queue flush) in link.log.
#   bus_off_unit  the same with sslbpinn-fw under the service unit's restrictions (unit-sandbox reads
#                 them from sslbpinn-fw.service: uid 65534, its capabilities, no_new_privs,
#                 RestrictAddressFamilies as a seccomp filter).
#   bus_off_unit_nocap  the same without CAP_NET_ADMIN: the flush must say what is missing.
#   crash         the test build sslbpinn-fw-crash crashes (SIGSEGV) writing joint 1's command of
#                 tick 1000; its crash handler sends the stop frames.
# What the script does is also put on the bus as marker frames (ID 0x7F0, one byte: 1 plant
# killed, 2 new plant started, 3 re-enable requested), so candump.log orders them with the traffic;
# no program under test receives that ID. events.txt lists them for a reader.
set -eu
. "$HIL_LIB"

scenario=$1
protocol=$2
seconds=$3
cfg="$HIL_DATA/fw-hil-$protocol.toml"

event() { echo "$*" >>"$HIL_OUT/events.txt"; hil_log "$*"; }
mark() { cansend "$HIL_IFACE" "7F0#0$1"; }  # mark CODE: a marker frame
# wait_log FILE TEXT [TIMEOUT_S]: until FILE contains TEXT.
wait_log() {
  _i=0
  while ! grep -q "$2" "$1" 2>/dev/null; do
    _i=$((_i + 1))
    [ "$_i" -le $(( ${3:-10} * 100 )) ] || { hil_log "timeout waiting for '$2' in $1"; return 1; }
    sleep 0.01
  done
}
start_plant() {  # start_plant NAME [fault options]
  _name=$1
  shift
  _n=$(hil_receivers "$HIL_IFACE")
  sslbpinn-plant --bus "can:$HIL_IFACE" --protocol "$protocol" --lockstep --no-noise --t-max 80 \
    --summary "$HIL_OUT/$_name.summary" "$@" >"$HIL_OUT/$_name.log" 2>&1 &
  plant=$!
  hil_wait_receivers "$HIL_IFACE" $((_n + 1)) 30
  event "$_name started"
  [ "$_name" = plant ] || mark 2
}

: >"$HIL_OUT/events.txt"
case $scenario in
  kill_restart) start_plant plant ;;
  delay)        start_plant plant --delay-us 5000 --delay-from-s 1.0 ;;
  delay_short)  start_plant plant --delay-us 2500 --delay-from-s 1.0 ;;
  bus_off*)     start_plant plant --error-frame-at-s 1.0 ;;
  crash)        start_plant plant ;;
  *)            hil_log "unknown scenario '$scenario'"; exit 2 ;;
esac
monitor=
case $scenario in
  bus_off*)
    link-monitor "$HIL_IFACE" >"$HIL_OUT/link.log" 2>&1 &
    monitor=$!
    wait_log "$HIL_OUT/link.log" ready 10 ;;
esac
# -D: the firmware's TX-queue flush takes the link down and up; candump keeps recording.
hil_candump_start "$HIL_OUT/candump.log" --errors -D

out=$HIL_OUT
case $scenario in
  crash)
    # Its K-th CAN frame: after the enable's frames (MIT 2, ODrive 6) and 1000 rounds of two
    # commands, joint 0's command of round 1000 goes out and joint 1's crashes.
    enable_frames=2
    [ "$protocol" = mit ] || enable_frames=6
    export SSLBPINN_TEST_CRASH_AT_FRAME=$((enable_frames + 2 * 1000 + 2))
    event "crash at CAN frame $SSLBPINN_TEST_CRASH_AT_FRAME"
    set -- sslbpinn-fw-crash ;;
  bus_off_unit*)
    out=$HIL_OUT/run  # written by the service's user
    mkdir -p "$out"
    chown 65534:65534 "$out"
    without=
    [ "$scenario" = bus_off_unit ] || without="--without CAP_NET_ADMIN"
    # shellcheck disable=SC2086
    set -- unit-sandbox --unit "$HIL_DATA/sslbpinn-fw.service" --uid 65534 --gid 65534 $without -- \
      "$HIL_BIN/sslbpinn-fw" ;;
  *)
    set -- sslbpinn-fw ;;
esac
"$@" --config "$cfg" --bus "can:$HIL_IFACE" --duration "$seconds" \
  --stats-json "$out/stats.json" --csv "$out/fw.csv" >"$HIL_OUT/fw.log" 2>&1 &
fw=$!
event "firmware started"
wait_log "$HIL_OUT/fw.log" "enabling -> running" 20

if [ "$scenario" = kill_restart ]; then
  sleep 0.5
  kill -KILL "$plant"
  wait "$plant" 2>/dev/null || true
  mark 1
  event "plant killed"
  wait_log "$HIL_OUT/fw.log" "running -> safe-stop" 10
  # The unconfirmed disable is logged right before the TX-queue flush (link down and up).
  wait_log "$HIL_OUT/fw.log" "disable not confirmed" 10
  sleep 0.1
  start_plant plant2
  sleep 0.3
  mark 3
  kill -USR1 "$fw"
  event "re-enable requested"
fi

rc=0
wait "$fw" || rc=$?
event "firmware exited with status $rc"
hil_candump_stop
kill "$plant" 2>/dev/null || true
wait "$plant" 2>/dev/null || true
if [ -n "$monitor" ]; then
  kill "$monitor" 2>/dev/null || true
  wait "$monitor" 2>/dev/null || true
  cat "$HIL_OUT/link.log"
fi
if [ "$out" != "$HIL_OUT" ]; then
  for f in "$out"/*; do
    if [ -e "$f" ]; then mv "$f" "$HIL_OUT/"; fi
  done
  rmdir "$out"
fi
echo "$rc" >"$HIL_OUT/fw.status"
cat "$HIL_OUT/fw.log"
hil_log "$(wc -l <"$HIL_OUT/candump.log") frames recorded by candump"
# A crash leaves no statistics: the checker looks at the bus and the exit status.
[ "$scenario" = crash ] || [ -s "$HIL_OUT/stats.json" ] || { hil_log "the firmware wrote no stats.json"; exit 1; }
# The verdict on the firmware's exit status is the checker's (a safe stop exits with 3).
exit 0
