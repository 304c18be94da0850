#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Soak test of sslbpinn-fw at 1 kHz (not run in CI): DURATION seconds on the in-process plant
# (--bus sim), then, where the kernel has vcan (ip link add ... type vcan works: root and the vcan
# module), DURATION seconds against sslbpinn-plant on a vcan interface of its own (MIT drives,
# lock step, as in the HIL tests). Where vcan is missing it says so and runs the sim part only.
# Reports per part: ticks against the expected count, overruns and their causes as the stats
# JSON has them (skipped periods, late and stale ticks, ...), compute time and wake-up latency
# percentiles, the backend's counters, and the process's memory (VmRSS, VmHWM) and open file
# descriptors at the start and at the end of the run (sampled every second). Where cyclictest
# (rt-tests) is installed and the loop runs real-time, cyclictest runs beside each part for the
# same time at the same priority, so a stop for a stall can be laid against the host's own
# wake-up latency in the same run.
#
# Usage: soak.sh [DURATION_S] [SSLBPINN_FW] [SSLBPINN_PLANT]
#   e.g. firmware/bench/soak.sh 3600 build/release/firmware/sslbpinn-fw build/release/sim_hal/plant/sslbpinn-plant
# Environment: NO_RT=1 passes --no-rt (no mlockall/SCHED_FIFO); KEEP=DIR keeps the logs, the
# stats JSON and the samples in DIR (default: a temporary directory, removed at exit);
# SIM_CONFIG=FILE the configuration of the sim part (default firmware/config/fw-sim.toml; on a
# host that pauses for tens of ms, firmware/bench/fw-soak.toml rides through the pauses).
set -euo pipefail
DURATION=${1:-60}
FW=${2:-build/release/firmware/sslbpinn-fw}
PLANT=${3:-build/release/sim_hal/plant/sslbpinn-plant}
HERE=$(cd "$(dirname "$0")" && pwd)
SIM_CONFIG=${SIM_CONFIG:-$HERE/../config/fw-sim.toml}
CAN_CONFIG=${CAN_CONFIG:-$HERE/../../tests/hil/config/fw-hil-mit.toml}
IFACE=${IFACE:-vcansoak0}

[[ $DURATION =~ ^[0-9]+([.][0-9]+)?$ ]] || { echo "DURATION_S must be a number of seconds, not '$DURATION'" >&2; exit 2; }
[[ -x $FW ]] || { echo "sslbpinn-fw not found at $FW" >&2; exit 2; }
command -v python3 >/dev/null || { echo "python3 is needed to read the stats JSON" >&2; exit 2; }
if [[ -n ${KEEP:-} ]]; then
  OUT=$KEEP
  mkdir -p "$OUT"
else
  OUT=$(mktemp -d)
fi
created_iface=0
cleanup() {
  if ((created_iface)); then ip link delete dev "$IFACE" 2>/dev/null || true; fi
  [[ -n ${KEEP:-} ]] || rm -rf "$OUT"
}
trap cleanup EXIT
rt_args=()
[[ -z ${NO_RT:-} ]] || rt_args=(--no-rt)

# sample PID FILE: one line a second while PID lives: seconds VmRSS_kB VmHWM_kB open_fds threads.
sample() {
  local pid=$1 file=$2 t0 rss hwm thr fds
  t0=$(date +%s.%N)
  while [[ -r /proc/$pid/status ]]; do
    rss=$(awk '/^VmRSS:/ {print $2}' "/proc/$pid/status" 2>/dev/null) || break
    hwm=$(awk '/^VmHWM:/ {print $2}' "/proc/$pid/status" 2>/dev/null) || break
    thr=$(awk '/^Threads:/ {print $2}' "/proc/$pid/status" 2>/dev/null) || break
    fds=$(find "/proc/$pid/fd" -mindepth 1 -maxdepth 1 2>/dev/null | wc -l) || break
    [[ -n $rss ]] || break  # a zombie has no memory lines
    echo "$(awk -v a="$(date +%s.%N)" -v b="$t0" 'BEGIN {printf "%.1f", a - b}') $rss $hwm $fds $thr" >>"$file"
    sleep 1
  done
}

# run_fw NAME ARGS...: sslbpinn-fw for DURATION s with --stats-json, sampled; prints the report.
run_fw() {
  local name=$1 pid rc
  shift
  : >"$OUT/$name.samples"
  "$FW" "$@" --duration "$DURATION" --quiet "${rt_args[@]}" --stats-json "$OUT/$name.json" \
    >"$OUT/$name.log" 2>&1 &
  pid=$!
  sample "$pid" "$OUT/$name.samples" &
  local ct=
  if [[ -z ${NO_RT:-} ]] && command -v cyclictest >/dev/null; then
    # Histogram in 1 us buckets up to 10 ms; beyond it only the count and the maximum.
    cyclictest -q -m -p 80 -i 1000 -D "${DURATION%.*}" -h 10000 >"$OUT/$name.cyclictest" 2>&1 &
    ct=$!
  fi
  rc=0
  wait "$pid" || rc=$?
  # The loop may stop early (a safe stop): so does cyclictest, for the same span.
  [[ -z $ct ]] || kill -INT "$ct" 2>/dev/null || true
  wait || true
  report "$name" "$rc"
}

report() {
  python3 - "$1" "$2" "$OUT" "$DURATION" <<'EOF'
import json, sys
name, rc, out, duration = sys.argv[1], int(sys.argv[2]), sys.argv[3], float(sys.argv[4])
try:
    s = json.load(open(f"{out}/{name}.json"))
except (OSError, ValueError) as e:
    s = {}
    print(f"[{name}] no statistics ({e}); exit code {rc}; last lines of the log:")
    print("".join(open(f"{out}/{name}.log").readlines()[-10:]), end="")

def num(d, *path):
    for k in path:
        if not isinstance(d, dict) or k not in d:
            return None
        d = d[k]
    return d

def fmt(v):
    if v is None: return "-"
    if isinstance(v, float): return f"{v:.1f}"
    return str(v)

rate = num(s, "rate_hz") or 1000.0
print(f"[{name}] exit code {rc}, supervisor {fmt(num(s, 'supervisor_state'))} ({fmt(num(s, 'safe_stop_reason'))}), "
      f"ticks {fmt(num(s, 'ticks'))} of {int(duration * rate)} expected")
# Overruns and their causes: the known counters first, then any other top-level count (fields
# other changes add show up without touching this script).
known = ["overruns", "skipped_periods", "late_ticks", "stale_ticks", "telemetry_dropped", "transitions_dropped"]
shown = {"ticks", "rate_hz", "rms_e", "supervisor_state", "safe_stop_reason", "bus", "backend", "transitions",
         "latency_us", "compute_us", "jitter_us"}
counts = [(k, s[k]) for k in known if k in s]
counts += [(k, v) for k, v in s.items() if k not in shown and k not in known and isinstance(v, (int, float))]
print("  counts:  " + "  ".join(f"{k} {fmt(v)}" for k, v in counts))
for k, v in s.items():  # nested counters (e.g. overruns by cause) other changes may add
    if k not in shown and isinstance(v, dict):
        print(f"  {k}: " + "  ".join(f"{a} {fmt(b)}" for a, b in v.items() if not isinstance(b, (dict, list))))
for k, label in (("latency_us", "wake-up latency [us]"), ("compute_us", "compute per tick [us]")):
    if isinstance(s.get(k), dict):
        print(f"  {label}: " + "  ".join(f"{a} {fmt(b)}" for a, b in s[k].items()))
if isinstance(s.get("backend"), dict):
    print("  backend: " + "  ".join(f"{a} {fmt(b)}" for a, b in s["backend"].items() if not isinstance(b, (dict, list))))
stops = [t for t in s.get("transitions", []) if t.get("to") in ("safe-stop", "fault")]
for t in stops[:3]:
    print(f"  stop at tick {t.get('tick')}: {t.get('from')} -> {t.get('to')} ({t.get('reason')}): {t.get('detail')}")
rows = [l.split() for l in open(f"{out}/{name}.samples") if len(l.split()) == 5]
if rows:
    # The start is the first sample after 2 s (enabled, memory locked), or the first one.
    first = next((r for r in rows if float(r[0]) >= 2.0), rows[0])
    last = rows[-1]
    mb = lambda kb: f"{int(kb) / 1024:.1f} MiB"
    print(f"  memory:  VmRSS {mb(first[1])} at {first[0]} s -> {mb(last[1])} at {last[0]} s "
          f"(growth {int(last[1]) - int(first[1])} kB), VmHWM {mb(first[2])} -> {mb(last[2])}")
    print(f"  fds:     {first[3]} -> {last[3]}, threads {first[4]} -> {last[4]} ({len(rows)} samples)")
else:
    print("  memory:  no samples (the process ended within a second)")
try:
    buckets, total, over, mx = [], 0, 0, None
    for l in open(f"{out}/{name}.cyclictest"):
        f = l.split()
        if l.startswith("# Max Latencies:"): mx = int(f[3])
        elif l.startswith("# Histogram Overflows:"): over = int(f[3])
        elif l.startswith("# Total:"): total = int(f[2])
        elif len(f) == 2 and not l.startswith("#"): buckets.append((int(f[0]), int(f[1])))
    n, acc, p99 = sum(c for _, c in buckets) + over, 0, None
    for us, c in buckets:
        acc += c
        if p99 is None and acc >= 0.99 * n: p99 = us
    late = sum(c for us, c in buckets if us >= 1000) + over
    print(f"  cyclictest beside it: {n} wake-ups, p99 {p99} us, max {mx} us, {late} at 1 ms or later "
          f"({over} beyond 10 ms)")
except (OSError, ValueError, IndexError):
    pass
EOF
}

echo "soak: sslbpinn-fw ${DURATION} s per part at 1 kHz ($FW)"
run_fw sim --config "$SIM_CONFIG" --bus sim --rate 1000

if ip link add dev "$IFACE" type vcan 2>"$OUT/vcan.err"; then
  created_iface=1
  ip link set "$IFACE" up
  [[ -x $PLANT ]] || { echo "sslbpinn-plant not found at $PLANT" >&2; exit 2; }
  "$PLANT" --bus "can:$IFACE" --protocol mit --lockstep --no-noise --t-max 80 \
    --summary "$OUT/plant.summary" >"$OUT/plant.log" 2>&1 &
  plant=$!
  sleep 0.5
  if kill -0 "$plant" 2>/dev/null; then
    run_fw can --config "$CAN_CONFIG" --bus "can:$IFACE" --rate 1000
    kill -TERM "$plant" 2>/dev/null || true
  fi
  wait "$plant" 2>/dev/null || true
  if [[ -s $OUT/plant.summary ]]; then
    echo "  plant: $(tr '\n' ' ' <"$OUT/plant.summary" | cut -c1-300)"
  else
    echo "[can] sslbpinn-plant ended without a summary:"
    tail -5 "$OUT/plant.log"
  fi
else
  echo "[can] skipped: no vcan here (ip link add dev $IFACE type vcan: $(tr -d '\n' <"$OUT/vcan.err"))"
  echo "      the CAN part needs a kernel with the vcan module and root; tests/hil runs it in a VM"
fi
[[ -z ${KEEP:-} ]] || echo "logs, stats JSON and samples in $OUT"
