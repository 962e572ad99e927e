#!/usr/bin/env bash
# The longer fuzzing campaign (README.md, "Fuzzing"): every harness for SECONDS each (default
# 85: about 10 minutes for the seven), from the seeds plus what earlier campaigns in the same
# work folder found (WORK_DIR/NAME/corpus is kept). Builds the fuzzing tree first.
#   tests/fuzz/campaign.sh [SECONDS] [BUILD_DIR]      # BUILD_DIR default build/fuzz
# Prints one line per harness; a crash, leak, sanitizer report or timeout leaves its input in
# WORK_DIR/NAME/ (crash-*, leak-*, timeout-*, oom-*) and makes the script exit 1 at the end.
set -euo pipefail
cd "$(dirname "$0")/../.."
seconds=${1:-85}
build=${2:-build/fuzz}
cmake -S tests/fuzz -B "$build" -G Ninja -DCMAKE_CXX_COMPILER=clang++-14 >/dev/null
cmake --build "$build" -j "$(nproc)"
work=$build/campaign
failed=0
for h in pfm image geotiff camera_rig_json dataset_manifest tile_index poses_csv; do
  log=$work/$h.log
  mkdir -p "$work"
  if tests/fuzz/run_fuzzer.sh "$build/fuzz_$h" "$h" -1 "$work" -max_total_time="$seconds" \
      >"$log" 2>&1; then
    status=clean
  else
    status="FOUND A DEFECT (see $log and $work/$h/)"
    failed=1
  fi
  runs=$(grep -o 'stat::number_of_executed_units: [0-9]*' "$log" | grep -o '[0-9]*$' || echo "?")
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*$' || echo "?")
  echo "fuzz_$h: $runs runs in ${seconds} s, coverage $cov edges: $status"
done
exit $failed
