#!/usr/bin/env bash
# The demo run by `tools/quickstart demo`: BUILD_DIR OUT_DIR. Each step does real work on real
# data from ../shared/data where present, or on simulated data, and writes under OUT_DIR.
set -euo pipefail
BUILD=$1
OUT=$2
TN="$BUILD/tools/terranav"
DATA=${TERRANAV_DATA_DIR:-$(cd "$(dirname "$0")/../.." && pwd)/shared/data}
mkdir -p "$OUT"

echo "== terranav devices"
"$TN" devices || echo "(no Vulkan device: the CPU backends still run)"
echo
echo "== terranav selftest (Vulkan kernels vs their CPU references)"
if "$TN" devices >/dev/null 2>&1; then
  "$TN" selftest --backend vulkan | tee "$OUT/selftest-vulkan.txt"
fi
"$TN" selftest --backend cpu | tee "$OUT/selftest-cpu.txt"
echo
echo "demo outputs are in $OUT"
ls -1 "$OUT"
