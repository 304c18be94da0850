#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# run_hil.sh -- entry point of the HIL tests: run a guest script on a vcan interface, natively
# when the host kernel has vcan, otherwise in a qemu VM (vcan_vm.sh), then run a host-side
# checker on the results. The guest-script interface is documented at the top of vcan_vm.sh;
# the same script runs both ways.
#
# Usage:
#   run_hil.sh [--mode auto|native|vm] --guest-script FILE [--bin FILE]... [--data FILE]...
#              [--arg ARG]... [--env K=V]... [--out DIR] [--timeout S]
#              [VM options: --cache DIR --realtime --icount-shift N --cpu M --memory MIB
#               --module NAME --verbose --keep-work]
#              [-- CHECKER [ARGS...]]
#
#   --mode   auto (default, or $SSLBPINN_HIL_MODE): native if a vcan interface is usable,
#            else the VM. native / vm force one (native fails if vcan is unusable).
#   CHECKER  host command run after the guest script passed, with OUT as working directory
#            (relative ARGS are relative to OUT) and HIL_OUT, HIL_MODE set; e.g. a program
#            asserting frame counts in candump.log. Its exit status decides the verdict.
#
# Native vcan: as root, a private interface vcanhil<pid> is created for the run and deleted
# afterwards (parallel runs do not share a bus); without root, an existing vcan interface that
# is up is used: $SSLBPINN_HIL_IFACE, else vcan0. Only interfaces of type vcan are accepted,
# never a real CAN bus.
#
# Exit status: 0 pass; 1 guest script or checker failed; 2 usage error; 3 setup failure;
# 4 VM failure (see vcan_vm.sh).
set -euo pipefail

PROG=run_hil.sh
HERE=$(cd "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")" && pwd)
die()  { local code=$1; shift; echo "$PROG: error: $*" >&2; exit "$code"; }
info() { echo "$PROG: $*" >&2; }
us_now() { echo "${EPOCHREALTIME/./}"; }
fmt_s()  { printf '%d.%03d' $(( $1 / 1000000 )) $(( ($1 % 1000000) / 1000 )); }

MODE=${SSLBPINN_HIL_MODE:-auto}
GUEST_SCRIPT="" OUT=./hil-out TIMEOUT=300
BINS=() DATAS=() GARGS=() GENVS=() VM_ARGS=() CHECKER=()
need_val() { [ $# -ge 2 ] || die 2 "option $1 needs a value"; }
while [ $# -gt 0 ]; do
  case $1 in
    --mode)         need_val "$@"; MODE=$2; shift 2 ;;
    --guest-script) need_val "$@"; GUEST_SCRIPT=$2; shift 2 ;;
    --bin)          need_val "$@"; BINS+=("$2"); shift 2 ;;
    --data)         need_val "$@"; DATAS+=("$2"); shift 2 ;;
    --arg)          need_val "$@"; GARGS+=("$2"); shift 2 ;;
    --env)          need_val "$@"; GENVS+=("$2"); shift 2 ;;
    --out)          need_val "$@"; OUT=$2; shift 2 ;;
    --timeout)      need_val "$@"; TIMEOUT=$2; shift 2 ;;
    --cache|--icount-shift|--cpu|--memory|--module)
                    need_val "$@"; VM_ARGS+=("$1" "$2"); shift 2 ;;
    --realtime|--verbose|--keep-work)
                    VM_ARGS+=("$1"); shift ;;
    --)             shift; CHECKER=("$@"); break ;;
    -h|--help)      sed -n '/^# Usage:/,/^# Exit status/p' "$0" | sed '$d; s/^# \{0,1\}//'; exit 0 ;;
    *)              die 2 "unknown argument '$1' (see --help)" ;;
  esac
done
case $MODE in auto|native|vm) ;; *) die 2 "--mode must be auto, native or vm" ;; esac
[ -n "$GUEST_SCRIPT" ] && [ -f "$GUEST_SCRIPT" ] || die 2 "--guest-script FILE is required and must exist"
[[ $TIMEOUT =~ ^[0-9]+$ ]] && [ "$TIMEOUT" -gt 0 ] || die 2 "--timeout must be a positive integer"
if [ ${#CHECKER[@]} -gt 0 ]; then
  command -v "${CHECKER[0]}" >/dev/null || die 2 "checker '${CHECKER[0]}' not found"
  # It runs in OUT: make a relative program path absolute (its arguments are relative to OUT).
  [[ ${CHECKER[0]} != */* ]] || CHECKER[0]=$(readlink -f "${CHECKER[0]}")
fi

# ------------------------------------------------------------------------------- native vcan?
NATIVE_IFACE="" CREATED_IFACE=""
is_usable_vcan() {  # is_usable_vcan IFACE: exists, is a vcan (not a real bus) and is up
  local details
  [ -e "/sys/class/net/$1" ] || return 1
  details=$(ip -d link show dev "$1" 2>/dev/null) || return 1
  grep -qw vcan <<<"$details" || return 1
  (( $(cat "/sys/class/net/$1/flags") & 0x1 ))
}
cleanup_iface() {
  if [ -n "$CREATED_IFACE" ]; then ip link del dev "$CREATED_IFACE" 2>/dev/null || true; fi
}
find_native_vcan() {
  command -v ip >/dev/null || return 1
  if [ -n "${SSLBPINN_HIL_IFACE:-}" ]; then
    is_usable_vcan "$SSLBPINN_HIL_IFACE" || { info "SSLBPINN_HIL_IFACE=$SSLBPINN_HIL_IFACE is not a vcan interface that is up"; return 1; }
    NATIVE_IFACE=$SSLBPINN_HIL_IFACE
    return 0
  fi
  if [ "$(id -u)" = 0 ]; then
    local name=vcanhil$$
    name=${name:0:15}
    if ip link add dev "$name" type vcan 2>/dev/null; then
      CREATED_IFACE=$name
      trap cleanup_iface EXIT
      ip link set dev "$name" up || return 1
      NATIVE_IFACE=$name
      return 0
    fi
  fi
  if is_usable_vcan vcan0; then NATIVE_IFACE=vcan0; return 0; fi
  return 1
}

if [ "$MODE" != vm ] && find_native_vcan; then
  MODE=native
elif [ "$MODE" = native ]; then
  die 3 "no usable vcan interface on this host (need root to create one, or an existing vcan0 that is up)"
else
  MODE=vm
fi

# ------------------------------------------------------------------------------- run
if [ "$MODE" = vm ]; then
  info "host kernel has no usable vcan: running the guest script in a VM"
  args=(--guest-script "$GUEST_SCRIPT" --out "$OUT" --timeout "$TIMEOUT" "${VM_ARGS[@]}")
  for f in "${BINS[@]}"; do args+=(--bin "$f"); done
  for f in "${DATAS[@]}"; do args+=(--data "$f"); done
  for a in "${GARGS[@]}"; do args+=(--arg "$a"); done
  for e in "${GENVS[@]}"; do args+=(--env "$e"); done
  bash "$HERE/vcan_vm.sh" "${args[@]}" || exit $?
  HIL_MODE=vm-icount
  for a in "${VM_ARGS[@]}"; do [ "$a" != --realtime ] || HIL_MODE=vm-realtime; done
  OUT=$(cd "$OUT" && pwd)
else
  info "running the guest script natively on $NATIVE_IFACE"
  HIL_MODE=native
  command -v candump >/dev/null || die 3 "candump not found: install can-utils"
  [ -f "$HERE/hil_guest_lib.sh" ] || die 3 "$HERE/hil_guest_lib.sh missing"
  for f in "${BINS[@]}"; do [ -f "$f" ] && [ -x "$f" ] || die 2 "--bin '$f' is not an executable file"; done
  for f in "${DATAS[@]}"; do [ -f "$f" ] || die 2 "--data '$f' not found"; done
  for e in "${GENVS[@]}"; do [[ $e =~ ^[A-Za-z_][A-Za-z0-9_]*= ]] || die 2 "--env '$e' is not NAME=VALUE"; done
  if [ -e "$OUT" ]; then
    [ -d "$OUT" ] || die 2 "--out '$OUT' exists and is not a directory"
    if [ -n "$(ls -A "$OUT")" ] && [ ! -e "$OUT/.hil-out" ]; then
      die 2 "--out '$OUT' is not empty and not a previous HIL result directory; refusing to clear it"
    fi
    find "$OUT" -mindepth 1 -delete
  fi
  mkdir -p "$OUT"
  OUT=$(cd "$OUT" && pwd)
  touch "$OUT/.hil-out"
  STAGE=$(mktemp -d "${TMPDIR:-/tmp}/hil-native.XXXXXX")
  trap 'cleanup_iface; rm -rf "$STAGE"' EXIT
  mkdir -p "$STAGE/bin" "$STAGE/data" "$STAGE/work"
  for f in "${BINS[@]}"; do ln -s "$(readlink -f "$f")" "$STAGE/bin/$(basename "$f")"; done
  for f in "${DATAS[@]}"; do ln -s "$(readlink -f "$f")" "$STAGE/data/$(basename "$f")"; done
  GUEST_ABS=$(readlink -f "$GUEST_SCRIPT")
  t0=$(us_now)
  set +e
  (
    cd "$STAGE/work"
    for e in "${GENVS[@]}"; do export "${e?}"; done
    # A second bus for the multi-bus tests: $SSLBPINN_HIL_IFACE2, else vcan1 if it is a usable vcan.
    HIL_IFACE2=${SSLBPINN_HIL_IFACE2:-}
    [ -n "$HIL_IFACE2" ] || { is_usable_vcan vcan1 && [ "$NATIVE_IFACE" != vcan1 ] && HIL_IFACE2=vcan1; } || true
    export HIL_IFACE=$NATIVE_IFACE HIL_IFACE2 HIL_BIN=$STAGE/bin HIL_DATA=$STAGE/data HIL_OUT=$OUT \
           HIL_LIB=$HERE/hil_guest_lib.sh HIL_MODE=native PATH=$STAGE/bin:$PATH
    exec timeout -k 5 "$TIMEOUT" sh "$GUEST_ABS" "${GARGS[@]}"
  ) </dev/null 2>&1 | tee "$OUT/guest.log"
  rc=${PIPESTATUS[0]}
  set -e
  echo "mode=native iface=$NATIVE_IFACE test=$(fmt_s $(( $(us_now) - t0 )))s" >"$OUT/native-timings.txt"
  info "timings: $(cat "$OUT/native-timings.txt")"
  [ "$rc" != 124 ] && [ "$rc" != 137 ] || die 4 "guest script timed out after ${TIMEOUT}s"
  [ "$rc" = 0 ] || { echo "$PROG: guest script failed with exit status $rc" >&2; exit 1; }
fi

# ------------------------------------------------------------------------------- check
if [ ${#CHECKER[@]} -gt 0 ]; then
  info "checking the results: ${CHECKER[*]}"
  set +e
  (cd "$OUT" && HIL_OUT=$OUT HIL_MODE=$HIL_MODE "${CHECKER[@]}")
  rc=$?
  set -e
  [ "$rc" = 0 ] || { echo "$PROG: checker failed with exit status $rc (results in $OUT)" >&2; exit 1; }
fi
info "PASS ($HIL_MODE, results in $OUT)"
