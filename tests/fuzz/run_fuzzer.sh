#!/usr/bin/env bash
# Runs one libFuzzer harness over its seed corpus (README.md, "Fuzzing"):
#   run_fuzzer.sh BINARY NAME RUNS WORK_DIR [libFuzzer flags...]
# Seeds: the small generated files in tests/fuzz/seeds/NAME/ and real files from the test data
# (TERRANAV_DATA_DIR, else ../shared/data next to the repository), copied at run time into
# WORK_DIR/NAME/seeds (never into the repository; without the data the run says so and uses
# the generated seeds only). New inputs go to WORK_DIR/NAME/corpus, crashes to
# WORK_DIR/NAME/crash-*. RUNS is libFuzzer's -runs (-1: until -max_total_time).
set -euo pipefail
[[ $# -ge 4 ]] || { echo "usage: $0 BINARY NAME RUNS WORK_DIR [libFuzzer flags...]" >&2; exit 2; }
bin=$(realpath "$1") name=$2 runs=$3 work=$(realpath -m "$4")
shift 4
here=$(cd "$(dirname "$0")" && pwd)
data=${TERRANAV_DATA_DIR:-$here/../../../shared/data}

# Real inputs of each reader, small enough that one run of each takes milliseconds.
case "$name" in
  image) real=(middlebury2003-cones/disp2.png opencv-chessboard-stereo-calib/left01.jpg
               pandora-cones-float-gt/disp_left.tif
               mmgis-gale-hirise-dem-tiles/Gale_HiRISE_DEM/16/57775/31917.png) ;;
  geotiff) real=(geotiff-test-data-dems/LisbonElevation.tif geotiff-test-data-dems/vestfold.tif
                 usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem pandora-cones-float-gt/disp_left.tif) ;;
  *) real=() ;;
esac
# Inputs are cut at max_len: the headers and first strips of the big real files stay.
case "$name" in
  image|geotiff) max_len=65536 ;;
  *) max_len=8192 ;;
esac

dir=$work/$name
# A fixed number of runs starts from the seeds alone (repeatable); a campaign (RUNS -1) keeps
# the corpus earlier campaigns grew.
rm -rf "$dir/seeds"
if [[ "$runs" != "-1" ]]; then rm -rf "$dir/corpus"; fi
mkdir -p "$dir/seeds" "$dir/corpus"
cp "$here/seeds/$name"/* "$dir/seeds/"
missing=0
for f in "${real[@]}"; do
  if [[ -f "$data/$f" ]]; then cp "$data/$f" "$dir/seeds/$(echo "$f" | tr / _)"; else missing=1; fi
done
if ((missing)); then
  echo "run_fuzzer: test data not found under $data (set TERRANAV_DATA_DIR): generated seeds only"
fi
cd "$dir"
# Fixed -seed and -runs: the same inputs every run. Leaks are reported (detect_leaks=1); the
# 2.5 GiB RSS limit is above the readers' largest accepted allocation (1 GiB of samples plus
# OpenCV's and GDAL's copies).
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:allocator_may_return_null=0}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
exec "$bin" -runs="$runs" -seed=1 -max_len="$max_len" -timeout=10 -rss_limit_mb=2560 \
  -print_final_stats=1 -artifact_prefix="$dir/" "$@" "$dir/corpus" "$dir/seeds"
