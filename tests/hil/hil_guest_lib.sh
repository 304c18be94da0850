# SPDX-License-Identifier: Apache-2.0
# hil_guest_lib.sh -- helpers for HIL guest scripts (POSIX sh; busybox ash in the VM, /bin/sh
# natively). A guest script loads it with:  . "$HIL_LIB"
# Needs HIL_IFACE (set by vcan_vm.sh / run_hil.sh) and /proc/net/can (the can module).

hil_log() { echo "[hil] $*"; }

# hil_receivers IFACE: number of CAN receivers (socket filters) registered on IFACE.
hil_receivers() {
  cat /proc/net/can/rcvlist_* 2>/dev/null | awk -v d="$1" '$1 == d {n++} END {print n + 0}'
}

# hil_wait_receivers IFACE N [TIMEOUT_S]: wait until IFACE has at least N receivers, e.g.
# until a background plant has bound its sockets. Returns 1 on timeout.
hil_wait_receivers() {
  _hil_i=0
  _hil_max=$(( ${3:-10} * 100 ))
  while [ "$(hil_receivers "$1")" -lt "$2" ]; do
    _hil_i=$((_hil_i + 1))
    if [ "$_hil_i" -gt "$_hil_max" ]; then
      echo "[hil] timeout: $1 has $(hil_receivers "$1") receivers, expected $2" >&2
      return 1
    fi
    sleep 0.01
  done
}

# hil_candump_start FILE [--errors] [candump options]: record every frame on $HIL_IFACE (or
# $HIL_CANDUMP_IFACE when set: call it once per bus to record several) in
# candump -L format (-d: socket drops are reported as DROPCOUNT lines, which a log parser
# rejects); --errors records error frames too. Returns once candump's socket is bound, so no
# frame sent afterwards is missed.
hil_candump_start() {
  _hil_file=$1
  shift
  _hil_if=${HIL_CANDUMP_IFACE:-$HIL_IFACE}
  _hil_spec=$_hil_if
  if [ "${1:-}" = --errors ]; then
    _hil_spec="$_hil_if,0:0,#FFFFFFFF"  # all data frames and every error class
    shift
  fi
  _hil_before=$(hil_receivers "$_hil_if")
  if [ "$(id -u)" = 0 ]; then
    set -- -r 8388608 "$@"  # a big receive buffer (SO_RCVBUFFORCE needs CAP_NET_ADMIN)
  fi
  candump -L -d "$@" "$_hil_spec" >"$_hil_file" &
  HIL_CANDUMP_PID=$!
  HIL_CANDUMP_PIDS="${HIL_CANDUMP_PIDS:-} $HIL_CANDUMP_PID"
  if ! hil_wait_receivers "$_hil_if" $((_hil_before + 1)) 10; then
    kill "$HIL_CANDUMP_PID" 2>/dev/null
    HIL_CANDUMP_PID=
    echo "[hil] candump did not start" >&2
    return 1
  fi
}

# hil_candump_stop: once the bus is quiet, wait until candump has drained its socket (it is
# asleep in select(), which it only is with an empty queue), then stop it with SIGINT (it
# flushes its output on exit) and wait for it. Call it after the traffic has ended.
hil_candump_stop() {
  for _hil_pid in ${HIL_CANDUMP_PIDS:-}; do hil_candump_stop_one "$_hil_pid"; done
  HIL_CANDUMP_PIDS=
  HIL_CANDUMP_PID=
}
hil_candump_stop_one() {
  sleep 0.05
  _hil_i=0
  _hil_idle=0
  while [ "$_hil_i" -lt 500 ] && [ "$_hil_idle" -lt 3 ]; do
    _hil_state=$(cut -d' ' -f3 "/proc/$1/stat" 2>/dev/null) || break
    if [ "$_hil_state" = S ]; then _hil_idle=$((_hil_idle + 1)); else _hil_idle=0; fi
    _hil_i=$((_hil_i + 1))
    sleep 0.01
  done
  kill -INT "$1" 2>/dev/null || true
  wait "$1" 2>/dev/null || true
}
