# calib tests: relative calibration on simulated lander pairs (accuracy against the true head),
# on real rectified pairs and the OpenCV chessboard set (realdata).
terranav_add_test(calib_relative_test SOURCES calib_relative_test.cc DEPS terranav_calib LABELS unit)
terranav_add_test(calib_realdata_test SOURCES calib_realdata_test.cc
                  DEPS terranav_calib opencv_calib3d opencv_imgcodecs opencv_imgproc
                  LABELS accuracy realdata)
if(TERRANAV_WITH_EGL)
  # Held-out seed and the planar scene: about 8 s each (rendering 38 pairs dominates); the paper's
  # experiment (9 pairs at 1024 px, two seeds): about 18 s; slow.
  terranav_add_test(calib_lander_test SOURCES calib_lander_test.cc DEPS terranav_calib terranav_sim
                    LABELS accuracy slow)
  # The development seeds of both routes and the disabled held-out target (about 30 s each), long:
  # build/ci/tests/calib/calib_lander_long_test --gtest_also_run_disabled_tests (README.md).
  terranav_add_test(calib_lander_long_test SOURCES calib_lander_test.cc
                    DEPS terranav_calib terranav_sim LABELS accuracy long)
  target_compile_definitions(calib_lander_long_test PRIVATE TN_CALIB_LONG=1)
endif()

# The CLI end to end on a small simulated lander acquisition (two rings at 192 px: one ring is near-planar, calib_lander_test): calibrate with
# its report and picture, `dem --head` accepts the head model, a truth-free copy gives the same
# bytes, and bad input exits with the documented codes (2 arguments, 3 I/O or a failed
# calibration). The dataset is made once (a fixture), each step is its own test of a few seconds.
set(_calib_out ${CMAKE_CURRENT_BINARY_DIR}/cli_out)
add_test(NAME calib_cli_dataset COMMAND sh -c "rm -rf ${_calib_out} && mkdir -p ${_calib_out} && $<TARGET_FILE:terranav> simulate lander -o ${_calib_out}/ds --seed 5 --extent-m 16 --posting-m 0.04 --image-size-px 192 --rings 2 && $<TARGET_FILE:terranav> simulate lander -o ${_calib_out}/tiny --seed 5 --extent-m 16 --posting-m 0.05 --image-size-px 32 --rings 1")
set_tests_properties(calib_cli_dataset PROPERTIES FIXTURES_SETUP calib_cli_ds LABELS "unit;cli" TIMEOUT 120)
add_test(NAME calib_cli_calibrate COMMAND sh -c "set -e; $<TARGET_FILE:terranav> calibrate ${_calib_out}/ds -o ${_calib_out}/head.json --report ${_calib_out}/report.json --png ${_calib_out}/residuals.png; test -s ${_calib_out}/residuals.png; for k in '\"inliers\"' '\"rms_epipolar_px\"' '\"sigma_deg\"' '\"change_deg\"' '\"rotation_y\"' '\"translation_direction\"'; do grep -q \"$k\" ${_calib_out}/report.json; done")
set_tests_properties(calib_cli_calibrate PROPERTIES FIXTURES_REQUIRED calib_cli_ds FIXTURES_SETUP calib_cli_head LABELS "unit;cli" TIMEOUT 120)
add_test(NAME calib_cli_dem_reads_head COMMAND $<TARGET_FILE:terranav> dem ${_calib_out}/ds --head ${_calib_out}/head.json -o ${_calib_out}/dem.tif --resolution-m 0.2 --bounds-m=-2,-2,2,2)
set_tests_properties(calib_cli_dem_reads_head PROPERTIES FIXTURES_REQUIRED "calib_cli_ds;calib_cli_head" LABELS "unit;cli" TIMEOUT 120)
# The truth-free copy: the manifest and the raw images only (no truth.json, no truth/).
add_test(NAME calib_cli_truth_free COMMAND sh -c "set -e; rm -rf ${_calib_out}/copy; mkdir -p ${_calib_out}/copy; cd ${_calib_out}/ds; cp manifest.json ${_calib_out}/copy/; for d in */; do test \"$d\" = truth/ || cp -r \"$d\" ${_calib_out}/copy/; done; test ! -e ${_calib_out}/copy/truth.json; $<TARGET_FILE:terranav> calibrate ${_calib_out}/copy -o ${_calib_out}/head_copy.json; cmp ${_calib_out}/head.json ${_calib_out}/head_copy.json")
set_tests_properties(calib_cli_truth_free PROPERTIES FIXTURES_REQUIRED "calib_cli_ds;calib_cli_head" LABELS "unit;cli" TIMEOUT 120)
# Bad input: a stage this version lacks (2), a missing manifest (3), 32 px images whose few
# corners cannot calibrate (3, the reason on stderr, no output written).
add_test(NAME calib_cli_bad_input COMMAND sh -c "$<TARGET_FILE:terranav> calibrate ${_calib_out}/ds -o ${_calib_out}/bad.json --stage pan-tilt 2>${_calib_out}/bad1.err; test $? -eq 2 && grep -q -- '--stage' ${_calib_out}/bad1.err || exit 1; $<TARGET_FILE:terranav> calibrate ${_calib_out}/nothing -o ${_calib_out}/bad.json; test $? -eq 3 || exit 1; $<TARGET_FILE:terranav> calibrate ${_calib_out}/tiny -o ${_calib_out}/bad.json 2>${_calib_out}/bad3.err; test $? -eq 3 && grep -q 'calibration failed' ${_calib_out}/bad3.err && test ! -e ${_calib_out}/bad.json")
set_tests_properties(calib_cli_bad_input PROPERTIES FIXTURES_REQUIRED calib_cli_ds LABELS "unit;cli" TIMEOUT 120)
