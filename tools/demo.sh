#!/usr/bin/env bash
# The demo run by `tools/quickstart demo`: tools/demo.sh BUILD_DIR OUT_DIR. Every step does real
# work, on the real data in ../shared/data where present (or TERRANAV_DATA_DIR), otherwise on
# simulated data, and writes under OUT_DIR.
set -euo pipefail
BUILD=$1
OUT=$2
TN="$BUILD/tools/terranav"
DATA=${TERRANAV_DATA_DIR:-$(cd "$(dirname "$0")/../.." && pwd)/shared/data}
mkdir -p "$OUT"
step() { echo; echo "== $*"; }

step "Vulkan devices"
if "$TN" devices; then HAVE_VK=1; else HAVE_VK=0; echo "(no Vulkan device: the CPU backends still run)"; fi

step "selftest: every Vulkan kernel and fast CPU path against its CPU reference"
if [[ $HAVE_VK == 1 ]]; then "$TN" selftest --backend vulkan | tee "$OUT/selftest-vulkan.txt"; fi
"$TN" selftest --backend cpu | tee "$OUT/selftest-cpu.txt"

step "simulator: operator view and a short rover traverse over generated terrain"
"$TN" simulate view -o "$OUT/sim-view" --seed 1
"$TN" simulate traverse -o "$OUT/sim-traverse" --seed 1 --duration-s 1

step "lander site DEM: a simulated acquisition turned into a DEM, a hillshade and a textured mesh"
# 256 px cameras, two rings (38 pairs), the DEM out to 12 m. `terranav calibrate` recalibrates the
# cameras' relative pose from the images; the pan-tilt calibration is not built yet, so the
# simulator's true head, cut out of truth.json in the head-model schema (README.md "Head model
# JSON"), stands in for the full calibration's output; `terranav dem` itself reads only the
# manifest and the images. The other runs use the relative calibration's head (nominal axes) and
# the manifest's nominal head, to show what miscalibration costs.
"$TN" simulate lander -o "$OUT/sim-lander" --seed 1 --image-size-px 256 --rings 2 --max-range-m 10 \
  --extent-m 24
awk '/^  "head": \{/ { p = 1; print "{"; next } p && /^  \}/ { print "}"; exit } p { print }' \
  "$OUT/sim-lander/truth.json" > "$OUT/lander_head.json"
"$TN" dem "$OUT/sim-lander" -o "$OUT/lander_dem.tif" --head "$OUT/lander_head.json" \
  --resolution-m 0.05 --max-range-m 12 --hillshade "$OUT/lander_dem.png" \
  --relief "$OUT/lander_relief.png" --mesh "$OUT/lander_mesh.obj"
"$TN" dem "$OUT/sim-lander" -o "$OUT/lander_dem_nominal_head.tif" --resolution-m 0.05 \
  --max-range-m 12 --hillshade "$OUT/lander_dem_nominal_head.png"
"$TN" calibrate "$OUT/sim-lander" -o "$OUT/lander_head_relative.json" \
  --report "$OUT/lander_calibration.json" --png "$OUT/lander_calibration_residuals.png"
"$TN" dem "$OUT/sim-lander" -o "$OUT/lander_dem_relative_head.tif" --head "$OUT/lander_head_relative.json" \
  --resolution-m 0.05 --max-range-m 12 --hillshade "$OUT/lander_dem_relative_head.png"
echo "lander DEM: $OUT/lander_dem.tif (gdalinfo, QGIS), $OUT/lander_dem.png (hillshade, UNSEEN in"
echo "  magenta), $OUT/lander_relief.png, $OUT/lander_mesh.obj (+ .mtl and .png: MeshLab opens it"
echo "  textured); with the nominal head: $OUT/lander_dem_nominal_head.png; the relative calibration:"
echo "  $OUT/lander_calibration.json, $OUT/lander_calibration_residuals.png (epipolar residuals before"
echo "  and after), its DEM $OUT/lander_dem_relative_head.png"

step "path planning on the lander DEM from the images (travel cost map, hierarchical A*)"
# The simulator's rover along the outer ring's view at pan 56.9 degrees (the acquisition's 4th
# segment, sim-lander/manifest.json), 4.5 m to 8 m from the mast: unseen ground is forbidden, so
# the path stays inside the wedge of ground that pair saw. Then driven over the acquisition's TRUE
# terrain (truth, for evaluation only) with the contact-plane model.
PLAN_RC=0
"$TN" plan --dem "$OUT/lander_dem.tif" --start 3.77,2.45,57 --goal 6.71,4.36,57 \
  --rover "$(dirname "$0")/rovers/sim_rover.json" \
  -o "$OUT/plan_path.json" --csv "$OUT/plan_path.csv" --png "$OUT/plan_path.png" \
  --cost-map "$OUT/plan_cost.tif" --cost-png "$OUT/plan_cost.png" || PLAN_RC=$?
if [[ $PLAN_RC == 0 ]]; then
  "$TN" simulate traverse -o "$OUT/plan-drive" --terrain "$OUT/sim-lander/truth/terrain.tif" \
    --path-json "$OUT/plan_path.json" --no-render || true
fi
echo "path: $OUT/plan_path.png (on the DEM's hillshade), $OUT/plan_path.json, $OUT/plan_cost.png"

step "dense stereo"
if [[ -f "$DATA/middlebury2003-cones/im2.png" ]]; then
  "$TN" stereo "$DATA/middlebury2003-cones/im2.png" "$DATA/middlebury2003-cones/im6.png" \
    -o "$OUT/cones_disp.pfm" --num-disparities 64 --png "$OUT/cones_disp.png" --timing
  cat > "$OUT/motorcycle_rig.json" <<'JSON'
{"left":  {"width": 741, "height": 500, "fx": 994.978, "fy": 994.978, "cx": 311.193, "cy": 254.877},
 "right": {"width": 741, "height": 500, "fx": 994.978, "fy": 994.978, "cx": 342.279, "cy": 254.877},
 "right_from_left": {"rotation_wxyz": [1, 0, 0, 0], "translation_m": [-0.193001, 0, 0]}}
JSON
  M="$DATA/middlebury2014-motorcycle-skimage"
  "$TN" stereo "$M/motorcycle_left.png" "$M/motorcycle_right.png" -o "$OUT/motorcycle_disp.pfm" \
    --num-disparities 80 --rig "$OUT/motorcycle_rig.json" --png "$OUT/motorcycle_disp.png" \
    --points "$OUT/motorcycle_cloud.ply" --max-range-m 5 --timing
else
  echo "(no ../shared/data: matching the simulated rover pair instead)"
  F="$OUT/sim-traverse/frames"
  "$TN" stereo "$F/f0000_left.png" "$F/f0000_right.png" -o "$OUT/sim_disp.pfm" \
    --num-disparities 128 --png "$OUT/sim_disp.png" --timing
fi

step "horizon detection"
if [[ -f "$DATA/stellarium-mars-spirit-husband-hill/mars.png" ]]; then
  # A 1388x1038, 60 degree pinhole view of Spirit's Husband Hill panorama at azimuth 180 as
  # Stellarium shows it (no angle_rotatez: the texture's left edge is east); its alpha matte gives
  # the true horizon. Then the detector on it, with the camera, so that the curve also comes out
  # in azimuth and elevation.
  "$TN" horizon view "$DATA/stellarium-mars-spirit-husband-hill" -o "$OUT/mars_view.png" \
    --azimuth-deg 180 --pitch-deg 0 --hfov-deg 60 --width-px 1388 --height-px 1038 \
    --mask "$OUT/mars_view_sky.png" --truth-csv "$OUT/mars_view_truth.csv" --camera-json "$OUT/mars_view_camera.json"
  "$TN" horizon detect "$OUT/mars_view.png" --camera "$OUT/mars_view_camera.json" --azimuth-deg 180 \
    -o "$OUT/mars_horizon.csv" --png "$OUT/mars_horizon.png"
  # Mean |detected first ground row - true first ground row| over the columns. Both files are
  # horizon CSVs (README.md "Horizon CSVs"): row_px in pixel-centre rows, -inf no sky, inf no
  # ground; the first ground row is row_px + 0.5, the detector's rounded half up.
  awk -F, -v H=1038 'function first(r, round) { return r == "-inf" ? 0 : r == "inf" ? H : int(r + 0.5 + round) }
           FNR == 1 { next }
           NR == FNR { truth[$1] = first($2, 0); next }
           ($1 in truth) { d = first($2, 0.5) - truth[$1]; s += (d < 0 ? -d : d); n++ }
           END { if (n) printf "mars view: mean abs row error %.2f px over %d columns\n", s / n, n }' \
    "$OUT/mars_view_truth.csv" "$OUT/mars_horizon.csv"
else
  "$TN" horizon detect "$OUT/sim-traverse/frames/f0000_left.png" \
    -o "$OUT/sim_horizon.csv" --png "$OUT/sim_horizon.png"
fi

step "horizon rendering from an elevation model"
if [[ -f "$DATA/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem" ]]; then
  DEM="$DATA/usgs-dem-mt-st-helens-vtkdata/SainteHelens.dem"
  AT=562710,5114985
  BODY=earth
else
  # The simulated site's true terrain stands in for an orbital map (truth, read here as a map).
  DEM="$OUT/sim-traverse/truth/terrain.tif"
  AT=0,0
  BODY=mars
fi
"$TN" horizon render --dem "$DEM" --at "$AT" --body "$BODY" -o "$OUT/horizon_profile.csv" \
  --png "$OUT/horizon_profile.png"
cat > "$OUT/camera_640x480.json" <<'JSON'
{"width": 640, "height": 480, "fx": 554.26, "fy": 554.26, "cx": 319.5, "cy": 239.5}
JSON
"$TN" horizon render --dem "$DEM" --at "$AT" --body "$BODY" --camera "$OUT/camera_640x480.json" \
  --azimuth-deg 45 -o "$OUT/horizon_camera.csv" --png "$OUT/horizon_camera.png"

step "visual odometry: a simulated 20 s traverse, its track against the truth and the wheel odometry"
# A traverse of its own at 320x240 (the one above is a second long, at full size): 41 frames along
# a corner rounded in 22.5 degree steps (a turn on the spot between two frames leaves no view in
# common), with the default odometry model (slip, gyro bias). `terranav odometry` reads the images,
# the rig and the start pose; the truth is only drawn (and compared here, at the end point).
"$TN" simulate traverse -o "$OUT/sim-traverse-vo" --seed 1 --width-px 320 --height-px 240 \
  --duration-s 20 --path-xy-m '-8,-8;0,-8;1.15,-7.77;2.12,-7.12;2.77,-6.15;3,-5;3,8' > /dev/null
"$TN" odometry "$OUT/sim-traverse-vo" -o "$OUT/odometry_track.csv" --png "$OUT/odometry_track.png"
# End-point error of the visual and the wheel odometry against the truth (track CSVs: x_m, y_m in
# columns 3 and 4).
awk -F, 'FNR == 1 { f++; next } { x[f] = $3; y[f] = $4 }
         END { printf "odometry end-point error: visual %.2f m, wheel %.2f m\n",
                 sqrt((x[1] - x[3]) ^ 2 + (y[1] - y[3]) ^ 2), sqrt((x[2] - x[3]) ^ 2 + (y[2] - y[3]) ^ 2) }' \
  "$OUT/odometry_track.csv" "$OUT/sim-traverse-vo/odometry.csv" "$OUT/sim-traverse-vo/truth/track.csv"
echo "odometry track: $OUT/odometry_track.png (visual odometry, wheel odometry, truth)"

echo
echo "demo outputs are in $OUT:"
ls -1 "$OUT"
