#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Wake-up latency of sslbpinn-fw (--bus sim) against cyclictest on this machine: both pinned to the
# same CPU at the same SCHED_FIFO priority and period, run alternately (cyclictest, firmware,
# cyclictest, firmware, ...) so slow drifts of a shared or virtual machine fall on both alike.
# Prints per pair and over all pairs: p50, p99, p99.9 and max of each, and the ratio
# firmware / cyclictest of each figure, with the median ratio over the pairs. Not run in CI
# (needs rt-tests and, for SCHED_FIFO, root or CAP_SYS_NICE).
#
# Usage: loop_vs_cyclictest.sh [SSLBPINN_FW] [PAIRS] [SECONDS] [PRIORITY] [INTERVAL_US] [CPU]
#   e.g. firmware/bench/loop_vs_cyclictest.sh build/release/firmware/sslbpinn-fw 5 20 80 1000 1
# Environment: CONFIG=FILE (default firmware/config/fw-sim.toml), KEEP=DIR keeps every output.
set -euo pipefail
FW=${1:-build/release/firmware/sslbpinn-fw}
PAIRS=${2:-5}
SECONDS_PER_RUN=${3:-20}
PRIO=${4:-80}
INTERVAL=${5:-1000}
CPU=${6:-1}
CONFIG=${CONFIG:-$(dirname "$0")/../config/fw-sim.toml}
command -v cyclictest >/dev/null || { echo "cyclictest not found (apt-get install rt-tests)" >&2; exit 1; }
command -v python3 >/dev/null || { echo "python3 is needed to read the histograms" >&2; exit 1; }
[[ -x $FW ]] || { echo "sslbpinn-fw not found at $FW" >&2; exit 1; }
for v in PAIRS SECONDS_PER_RUN PRIO INTERVAL CPU; do
  [[ ${!v} =~ ^[0-9]+$ ]] || { echo "$v must be a whole number, not '${!v}'" >&2; exit 2; }
done
((PAIRS >= 1 && SECONDS_PER_RUN >= 1 && PRIO >= 1 && PRIO <= 99 && INTERVAL >= 50)) ||
  { echo "need PAIRS >= 1, SECONDS >= 1, PRIORITY in [1, 99], INTERVAL_US >= 50" >&2; exit 2; }
((CPU < $(nproc))) || { echo "CPU $CPU: this machine has CPUs 0..$(($(nproc) - 1))" >&2; exit 2; }
if [[ -n ${KEEP:-} ]]; then
  OUT=$KEEP
  mkdir -p "$OUT"
else
  OUT=$(mktemp -d)
  trap 'rm -rf "$OUT"' EXIT
fi

RATE=$(python3 -c "print(1e6 / $INTERVAL)")
# The firmware at the same priority on the same CPU; the rest of its configuration as shipped.
sed -e "s/^priority = .*/priority = $PRIO/" -e "s/^cpu = .*/cpu = $CPU/" "$CONFIG" >"$OUT/fw.toml"
grep -q "^cpu = $CPU" "$OUT/fw.toml" || { echo "$CONFIG has no 'cpu = ' line to pin the loop with" >&2; exit 2; }

# Histograms in 1 us bins up to 20 ms: p99.9 stays exact on a machine that pauses for milliseconds.
for ((i = 1; i <= PAIRS; i++)); do
  cyclictest -q -m -a "$CPU" -p "$PRIO" -i "$INTERVAL" -D "$SECONDS_PER_RUN" -h 20000 >"$OUT/ct$i.txt" 2>&1
  "$FW" --config "$OUT/fw.toml" --rate "$RATE" --duration "$SECONDS_PER_RUN" --quiet \
    --stats-json "$OUT/fw$i.json" >"$OUT/fw$i.log" 2>&1 || true
  echo "pair $i of $PAIRS done" >&2
done

python3 - "$OUT" "$PAIRS" <<'EOF'
import json, statistics, sys
out, pairs = sys.argv[1], int(sys.argv[2])

def cyclictest(path):
    bins, over, mx = {}, 0, None
    for line in open(path):
        f = line.split()
        if line.startswith("# Max Latencies:"):
            mx = float(f[3])
        elif line.startswith("# Histogram Overflows:"):
            over = int(f[3])
        elif len(f) == 2 and not line.startswith("#"):
            bins[int(f[0])] = int(f[1])
    n = sum(bins.values()) + over
    def pct(q):
        acc = 0
        for us in sorted(bins):
            acc += bins[us]
            if acc >= q * n:
                return float(us)
        return float("inf")  # inside the overflow: beyond the histogram
    return {"n": n, "p50": pct(0.5), "p99": pct(0.99), "p999": pct(0.999), "max": mx}

def firmware(path):
    try:
        s = json.load(open(path))
    except (OSError, ValueError):
        return None
    lat = s.get("latency_us", {})
    return {"n": s.get("ticks"), "p50": lat.get("p50"), "p99": lat.get("p99"), "p999": lat.get("p999"),
            "max": lat.get("max"), "stop": s.get("safe_stop_reason")}

keys = ["p50", "p99", "p999", "max"]
ratios = {k: [] for k in keys}
print(f"{'pair':>4}  {'program':<11} {'samples':>8} " + " ".join(f"{k + ' [us]':>11}" for k in keys))
for i in range(1, pairs + 1):
    c, f = cyclictest(f"{out}/ct{i}.txt"), firmware(f"{out}/fw{i}.json")
    print(f"{i:>4}  {'cyclictest':<11} {c['n']:>8} " + " ".join(f"{c[k]:>11.1f}" for k in keys))
    if f is None:
        print(f"{i:>4}  {'sslbpinn-fw':<11} no statistics (see {out}/fw{i}.log)")
        continue
    print(f"{i:>4}  {'sslbpinn-fw':<11} {f['n']:>8} " +
          " ".join(f"{f[k]:>11.1f}" if f[k] is not None else f"{'-':>11}" for k in keys) +
          (f"  (stopped: {f['stop']})" if f["stop"] not in (None, "shutdown") else ""))
    row = []
    for k in keys:
        if f[k] is not None and c[k] and c[k] != float("inf"):
            r = f[k] / c[k]
            ratios[k].append(r)
            row.append(f"{r:>11.2f}")
        else:
            row.append(f"{'-':>11}")
    print(f"{i:>4}  {'fw / ct':<11} {'':>8} " + " ".join(row))
print("median ratio firmware / cyclictest over the pairs: " +
      "  ".join(f"{k} {statistics.median(v):.2f}" if v else f"{k} -" for k, v in ratios.items()))
EOF
grep -h "^rt: " "$OUT/fw1.log" || true
