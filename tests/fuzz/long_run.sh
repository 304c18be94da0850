#!/usr/bin/env bash
# SPDX-License-Identifier: Apache-2.0
# Long fuzz runs, one target at a time at the lowest priority (not in CI):
#
#   tests/fuzz/long_run.sh BUILD_DIR RUNS [TARGET...]
#   e.g. cmake --preset fuzz && cmake --build --preset fuzz
#        tests/fuzz/long_run.sh build/fuzz 10000000                 # every target, 10 M inputs each
#        tests/fuzz/long_run.sh build/fuzz 10000000 fuzz_mit_codec  # one
#
# Each target runs exactly as its ctest entry (fuzz.<target>: seeds, dictionary, limits), with
# -runs=RUNS instead of the time limit and nice -n 19. New inputs accumulate in
# BUILD_DIR/tests/fuzz/corpus/<target> (the next run starts from them), crashes go to
# BUILD_DIR/tests/fuzz/artifacts/<target>/, the full output to BUILD_DIR/tests/fuzz/long/<target>.log.
# Prints one line per target: executed inputs, inputs per second, corpus size, wall time, result.
# MAX_TIME=S (environment) also stops each target after S seconds.
# Exits non-zero if any target found a crash or a property violation.
set -euo pipefail

if (($# < 2)); then
  sed -n '2,14p' "$0" | sed 's/^# \{0,1\}//'
  exit 2
fi
build=$1
runs=$2
shift 2
[[ $runs =~ ^[0-9]+$ ]] || { echo "RUNS must be a number of inputs, not '$runs'" >&2; exit 2; }
[[ -f $build/CTestTestfile.cmake ]] || { echo "$build is not a configured build directory" >&2; exit 2; }

# The ctest commands of the fuzz targets, one per line: name, then the command's arguments,
# separated by tabs.
commands=$(ctest --test-dir "$build" -L '^fuzz$' --show-only=json-v1 | python3 -c '
import json, sys
for t in json.load(sys.stdin)["tests"]:
    print("\t".join([t["name"].removeprefix("fuzz.")] + t["command"]))
')
[[ -n $commands ]] || { echo "no fuzz targets in $build (configure it with the fuzz preset)" >&2; exit 2; }

mkdir -p "$build/tests/fuzz/long"
failed=0
printf '%-22s %12s %9s %9s %8s  %s\n' target executed exec/s corpus seconds result
while IFS=$'\t' read -r -a cmd; do
  name=${cmd[0]}
  if (($#)) && [[ " $* " != *" $name "* ]]; then continue; fi
  args=()
  for a in "${cmd[@]:1}"; do
    [[ $a == -max_total_time=* ]] || args+=("$a")
  done
  [[ -z ${MAX_TIME:-} ]] || args+=("-max_total_time=$MAX_TIME")
  log=$build/tests/fuzz/long/$name.log
  t0=$(date +%s)
  if nice -n 19 "${args[@]}" -runs="$runs" >"$log" 2>&1; then result=ok; else result="FAILED (see $log)"; failed=1; fi
  secs=$(($(date +%s) - t0))
  executed=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  corpus=$(sed -n 's/.* corp: \([0-9]*\)\/.*/\1/p' "$log" | tail -1)
  printf '%-22s %12s %9s %9s %8s  %s\n' "$name" "${executed:-?}" "${rate:-?}" "${corpus:-?}" "$secs" "$result"
done <<<"$commands"
exit "$failed"
