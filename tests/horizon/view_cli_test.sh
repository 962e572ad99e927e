#!/bin/sh
# `terranav horizon view` end to end (tests/horizon/CMakeLists.txt): view_cli_test.sh CASE TERRANAV DATA OUT
#   bad-path: a missing panorama exits 3 and writes nothing; bad-args: a bad size exits 2;
#   mars: a view of the Mars panorama with mask, truth CSV and camera JSON, then `horizon detect`
#   on it with that camera (exit 77 = skipped when ../shared/data is absent).
set -u
CASE=$1 TN=$2 DATA=${TERRANAV_DATA_DIR:-$3} OUT=$4
rm -rf "$OUT"
mkdir -p "$OUT"
fail() { echo "FAIL: $*"; exit 1; }
case "$CASE" in
  bad-path)
    "$TN" horizon view "$OUT/no-such-panorama" -o "$OUT/v.png" --truth-csv "$OUT/t.csv"
    rc=$?
    [ $rc -eq 3 ] || fail "exit $rc, expected 3"
    [ ! -e "$OUT/v.png" ] && [ ! -e "$OUT/t.csv" ] || fail "an output was written"
    ;;
  bad-args)
    M="$DATA/stellarium-mars-spirit-husband-hill"
    [ -d "$M" ] || { echo "skipped: no $M"; exit 77; }
    out=$("$TN" horizon view "$M" -o "$OUT/v.png" --width 0 2>&1)
    rc=$?
    [ $rc -eq 2 ] || fail "--width 0: exit $rc, expected 2"
    echo "$out" | grep -q "width" || fail "message does not name the width: $out"
    "$TN" horizon view "$M" -o "$OUT/v.png" --hfov-deg 180
    rc=$?
    [ $rc -eq 2 ] || fail "--hfov-deg 180: exit $rc, expected 2"
    [ ! -e "$OUT/v.png" ] || fail "an output was written"
    ;;
  mars)
    M="$DATA/stellarium-mars-spirit-husband-hill"
    [ -d "$M" ] || { echo "skipped: no $M"; exit 77; }
    "$TN" horizon view "$M" -o "$OUT/view.png" --azimuth-deg 200 --pitch-deg 2 --hfov-deg 60 \
      --width 320 --height 240 --mask "$OUT/mask.png" --truth-csv "$OUT/truth.csv" \
      --camera-out "$OUT/cam.json" || fail "horizon view: exit $?"
    for f in view.png mask.png truth.csv cam.json; do [ -s "$OUT/$f" ] || fail "$f missing"; done
    [ "$(head -n 1 "$OUT/truth.csv")" = "column,row" ] || fail "truth.csv header"
    [ "$(wc -l < "$OUT/truth.csv")" -eq 321 ] || fail "truth.csv: expected 320 columns"
    # Every truth row is inside [0, 240]; a level-ish view has ground in every column.
    awk -F, 'NR > 1 && ($2 < 1 || $2 > 239) { bad = 1 } END { exit bad }' "$OUT/truth.csv" \
      || fail "truth rows outside the image"
    "$TN" horizon detect "$OUT/view.png" -o "$OUT/curve.csv" --camera "$OUT/cam.json" \
      --azimuth-deg 200 --pitch-deg 2 || fail "horizon detect: exit $?"
    head -n 1 "$OUT/curve.csv" | grep -q azimuth_deg || fail "curve.csv has no azimuth column"
    ;;
  *) fail "unknown case $CASE" ;;
esac
echo PASS
