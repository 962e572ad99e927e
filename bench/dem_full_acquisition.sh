#!/usr/bin/env bash
# The documented long run of issue 12 ("Accuracy", "Performance"): the paper's full lander
# acquisition (1024 px cameras, every ring out to 20 m, generated terrain with craters and rocks),
# `terranav dem --json` for both methods (vertical-line ray casting and the gridding baseline),
# with the nominal head of the manifest and with a head file holding the true head of truth.json
# (what miscalibration costs), each under /usr/bin/time -v for its peak memory; then the accuracy
# table of each DEM (terranav_dem_eval, tests/site/dem_metrics.h) and the stage timings.
#
#   bench/dem_full_acquisition.sh [BUILD_DIR] [WORK_DIR]
#     BUILD_DIR  default build/ci (needs tools/terranav and tests/site/terranav_dem_eval)
#     WORK_DIR   default a fresh temporary folder (kept: the dataset, DEMs, JSON and logs)
#   Environment: SIZE_PX (default 1024), MAX_RANGE_M (20), SEED (7), POSTING_M (0.02),
#   BACKEND (auto), HEADS ("true nominal"), METHODS ("vertical-line gridding").
#
# Not in CI (ctest label `long` only): at 1024 px the simulation renders ~60 pairs and stereo runs
# on every one; expect tens of minutes on two cores.
set -euo pipefail

BUILD=${1:-build/ci}
WORK=${2:-$(mktemp -d -t terranav_dem_full.XXXXXX)}
SIZE_PX=${SIZE_PX:-1024}
MAX_RANGE_M=${MAX_RANGE_M:-20}
SEED=${SEED:-7}
POSTING_M=${POSTING_M:-0.02}
BACKEND=${BACKEND:-auto}
HEADS=${HEADS:-"true nominal"}
METHODS=${METHODS:-"vertical-line gridding"}
TERRANAV=$BUILD/tools/terranav
EVAL=$BUILD/tests/site/terranav_dem_eval
for b in "$TERRANAV" "$EVAL"; do
  [[ -x $b ]] || { echo "dem_full_acquisition: $b not built (cmake --build $BUILD --target terranav terranav_dem_eval)" >&2; exit 2; }
done
mkdir -p "$WORK"
DATA=$WORK/dataset
echo "== work folder $WORK"

# Peak resident memory [MiB] and wall time of a /usr/bin/time -v log.
peak_mib() { awk -F: '/Maximum resident set size/ {printf "%.0f", $2 / 1024}' "$1"; }
wall() { awk '/Elapsed \(wall clock\)/ {print $NF}' "$1"; }

if [[ ! -f $DATA/manifest.json ]]; then
  echo "== simulate lander: ${SIZE_PX} px, rings to ${MAX_RANGE_M} m, seed ${SEED}"
  /usr/bin/time -v -o "$WORK/simulate.time" "$TERRANAV" simulate lander -o "$DATA" \
    --image-size-px "$SIZE_PX" --max-range-m "$MAX_RANGE_M" --seed "$SEED" \
    > "$WORK/simulate.log" 2>&1
  echo "   $(tail -n 1 "$WORK/simulate.log")"
  echo "   wall $(wall "$WORK/simulate.time"), peak $(peak_mib "$WORK/simulate.time") MiB"
fi

# The true head as a head-model file: truth.json's "head" object at the top level (the schema of
# the manifest's nominal head, README.md "Head model JSON").
python3 -c 'import json, sys; json.dump(json.load(open(sys.argv[1]))["head"], open(sys.argv[2], "w"), indent=1)' \
  "$DATA/truth.json" "$WORK/true_head.json"

evals=()
for head in $HEADS; do
  for method in $METHODS; do
    name=${method}_${head}
    head_args=()
    [[ $head == true ]] && head_args=(--head "$WORK/true_head.json")
    echo "== terranav dem --method $method, $head head, posting $POSTING_M m"
    /usr/bin/time -v -o "$WORK/$name.time" "$TERRANAV" dem "$DATA" -o "$WORK/$name.tif" \
      "${head_args[@]}" --method "$method" --resolution-m "$POSTING_M" \
      --max-range-m "$MAX_RANGE_M" --backend "$BACKEND" --json \
      > "$WORK/$name.json" 2> "$WORK/$name.log"
    python3 - "$WORK/$name.json" <<'EOF'
import json, sys
j = json.load(open(sys.argv[1]))
g = j["grid"]
print(f"   grid {g['width']}x{g['height']} at {g['posting_m']} m, {j['seen_cells']} cells seen, "
      f"stereo on {j['stereo_backend']} ({j['stereo_device']}), {len(j['pairs'])} pairs, "
      f"{j['clamped_pairs']} spans clamped")
print("   stages [s]: " + ", ".join(f"{k} {v / 1000:.2f}" for k, v in j["timing_ms"].items()))
print(f"   wall {j['wall_ms'] / 1000:.1f} s")
EOF
    echo "   peak $(peak_mib "$WORK/$name.time") MiB (time -v wall $(wall "$WORK/$name.time"))"
    evals+=("$method ($head head)=$WORK/$name.tif")
  done
done

echo "== accuracy (tests/site/dem_metrics.h; $DATA)"
"$EVAL" "$DATA" "${evals[@]}" | tee "$WORK/tables.txt"
"$EVAL" "$DATA" "${evals[@]}" --json > "$WORK/tables.json"
echo "== tables in $WORK/tables.txt and $WORK/tables.json"
