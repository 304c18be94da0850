#!/bin/sh
# Wake-up latency of cyclictest and of sslbpinn-fw (--bus sim) on this machine, same period and
# priority, one after the other, side by side. Not run in CI (needs rt-tests and, for SCHED_FIFO, root).
# Usage: loop_vs_cyclictest.sh [SSLBPINN_FW] [LOOPS] [PRIORITY] [INTERVAL_US]
set -eu
FW=${1:-build/fw/firmware/sslbpinn-fw}
LOOPS=${2:-10000}
PRIO=${3:-80}
INTERVAL=${4:-1000}
CONFIG=${CONFIG:-$(dirname "$0")/../config/fw-sim.toml}
command -v cyclictest >/dev/null || { echo "cyclictest not found (apt-get install rt-tests)" >&2; exit 1; }
[ -x "$FW" ] || { echo "sslbpinn-fw not found at $FW" >&2; exit 1; }
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

cyclictest -m -p "$PRIO" -i "$INTERVAL" -l "$LOOPS" -q -h 200 > "$TMP/cyclictest.txt"
RATE=$(awk -v i="$INTERVAL" 'BEGIN { printf "%.6f", 1e6 / i }')
DURATION=$(awk -v i="$INTERVAL" -v n="$LOOPS" 'BEGIN { printf "%.6f", i * n / 1e6 }')
sed "s/^priority = .*/priority = $PRIO/" "$CONFIG" > "$TMP/fw.toml"
"$FW" --config "$TMP/fw.toml" --rate "$RATE" --duration "$DURATION" --quiet \
  --stats-json "$TMP/fw.json" > "$TMP/fw.log" 2>&1 || true

# cyclictest -h: "# Min Latencies: 00001", "# Avg ...", "# Max ...", and bins "NNNNNN CCCCCC".
awk -v fwjson="$TMP/fw.json" '
  /^# Min Latencies/ { cmin = $4 + 0 } /^# Avg Latencies/ { cavg = $4 + 0 } /^# Max Latencies/ { cmax = $4 + 0 }
  /^# Histogram Overflows/ { over = $4 + 0 }
  /^[0-9]+[ \t]+[0-9]+/ { bin[$1 + 0] = $2 + 0; n += $2 + 0; if ($1 + 0 > top) top = $1 + 0 }
  END {
    n += over; bin[top + 1] = over; top = top + 1  # samples >= 200 us count in one last bin
    acc = 0; p50 = -1; p99 = -1
    for (i = 0; i <= top; i++) { acc += bin[i]; if (p50 < 0 && acc >= 0.5 * n) p50 = i; if (p99 < 0 && acc >= 0.99 * n) p99 = i }
    while ((getline line < fwjson) > 0) {
      if (line ~ /"latency_us"/) sect = "lat"; else if (line ~ /"compute_us"/) sect = "cmp"; else if (line ~ /"jitter_us"/) sect = "jit"
      if (line ~ /"(p50|p99|max|ticks|overruns)"/) { gsub(/[",]/, "", line); split(line, kv, ":"); k = kv[1]; gsub(/ /, "", k); v[sect k] = kv[2] + 0; if (k == "ticks" || k == "overruns") v[k] = kv[2] + 0 }
    }
    printf "wake-up latency [us]   %12s %14s\n", "cyclictest", "sslbpinn-fw"
    printf "samples                %12d %14d\n", n, v["ticks"]
    printf "p50                    %12d %14.0f\n", p50, v["latp50"]
    printf "p99                    %12s %14.0f\n", (p99 >= 200 ? ">=200" : p99), v["latp99"]
    printf "max                    %12d %14.1f\n", cmax, v["latmax"]
    printf "min / avg (cyclictest) %6d / %d\n", cmin, cavg
    printf "sslbpinn-fw compute per tick [us]: p50 %.0f p99 %.0f max %.1f; overruns %d\n", v["cmpp50"], v["cmpp99"], v["cmpmax"], v["overruns"]
  }' "$TMP/cyclictest.txt"
grep "^rt: " "$TMP/fw.log" || true
