#!/bin/sh
# `terranav horizon view` end to end (tests/horizon/CMakeLists.txt): view_cli_test.sh CASE TERRANAV DATA OUT
#   bad-path: a missing panorama exits 3 and writes nothing; bad-args: a bad size exits 2 (under
#   the new name and under its deprecated alias, which prints one deprecation line);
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
    out=$("$TN" horizon view "$M" -o "$OUT/v.png" --width-px 0 2>&1)
    rc=$?
    [ $rc -eq 2 ] || fail "--width-px 0: exit $rc, expected 2"
    echo "$out" | grep -q -- "--width-px=0" || fail "message does not name the width: $out"
    echo "$out" | grep -q "deprecated" && fail "a new name printed a deprecation line: $out"
    out=$("$TN" horizon view "$M" -o "$OUT/v.png" --width 0 2>&1)
    rc=$?
    [ $rc -eq 2 ] || fail "--width 0 (deprecated alias): exit $rc, expected 2"
    [ "$(echo "$out" | grep -c "terranav: --width is deprecated and will be removed; use --width-px")" -eq 1 ] \
      || fail "no single deprecation line for --width: $out"
    "$TN" horizon view "$M" -o "$OUT/v.png" --hfov-deg 180
    rc=$?
    [ $rc -eq 2 ] || fail "--hfov-deg 180: exit $rc, expected 2"
    [ ! -e "$OUT/v.png" ] || fail "an output was written"
    ;;
  mars)
    M="$DATA/stellarium-mars-spirit-husband-hill"
    [ -d "$M" ] || { echo "skipped: no $M"; exit 77; }
    "$TN" horizon view "$M" -o "$OUT/view.png" --azimuth-deg 200 --pitch-deg 2 --hfov-deg 60 \
      --width-px 320 --height-px 240 --mask "$OUT/mask.png" --truth-csv "$OUT/truth.csv" \
      --camera-json "$OUT/cam.json" || fail "horizon view: exit $?"
    for f in view.png mask.png truth.csv cam.json; do [ -s "$OUT/$f" ] || fail "$f missing"; done
    [ "$(head -n 1 "$OUT/truth.csv")" = "column,row_px,confidence,azimuth_deg,elevation_deg" ] \
      || fail "truth.csv header"
    [ "$(wc -l < "$OUT/truth.csv")" -eq 321 ] || fail "truth.csv: expected 320 columns"
    # Pixel-centre rows: the first ground row v0 in [1, 239] is the boundary v0 - 0.5; a level-ish
    # view has sky and ground in every column (no -inf / inf sentinel), and angles.
    awk -F, 'NR > 1 && ($2 !~ /^[0-9.]+$/ || $2 < 0.5 || $2 > 238.5 || $5 == "nan") { bad = 1 } END { exit bad }' \
      "$OUT/truth.csv" || fail "truth rows outside the image"
    awk -F, 'NR > 1 && $2 * 2 != int($2 * 2) { bad = 1 } END { exit bad }' "$OUT/truth.csv" \
      || fail "truth rows are not pixel boundaries (v0 - 0.5)"
    "$TN" horizon detect "$OUT/view.png" -o "$OUT/curve.csv" --camera "$OUT/cam.json" \
      --azimuth-deg 200 --pitch-deg 2 || fail "horizon detect: exit $?"
    [ "$(head -n 1 "$OUT/curve.csv")" = "column,row_px,confidence,azimuth_deg,elevation_deg" ] \
      || fail "curve.csv: not the horizon CSV header"
    # Detected and true curves in the same convention: the mean |row difference| is small.
    paste -d, "$OUT/truth.csv" "$OUT/curve.csv" | awk -F, 'NR > 1 { d = $2 - $7; s += (d < 0 ? -d : d); n++ }
      END { printf "mean |detected - truth| %.3f px over %d columns\n", s / n, n; exit !(n == 320 && s / n < 2) }' \
      || fail "detected curve far from the truth"
    ;;
  *) fail "unknown case $CASE" ;;
esac
echo PASS
