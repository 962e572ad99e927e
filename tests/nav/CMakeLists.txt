# Nav module tests: the rigid fit and its RANSAC, the odometry's covariance and lost-frame
# behaviour (unit), KITTI relative errors (realdata accuracy), a simulated traverse's drift against
# the truth and the wheel odometry (accuracy), the CLI (outputs, truth-free copy, bad input).
# KITTI with ORB (a few seconds) in CI; SIFT (about 1 s a frame on 2 cores, 34 s for the binary)
# and the depth-source comparison with the long label, which CI never runs (README.md, "Visual
# odometry", has the command); the held-out simulated traverse (about 20 s of CPU) with slow.
terranav_add_test(nav_kitti_test
  SOURCES nav_kitti_test.cc
  DEPS terranav_nav terranav_stereo
  LABELS accuracy realdata)
terranav_add_test(nav_kitti_sift_test
  SOURCES nav_kitti_test.cc
  DEPS terranav_nav terranav_stereo
  LABELS accuracy realdata long)
target_compile_definitions(nav_kitti_sift_test PRIVATE TN_KITTI_SIFT=1)
terranav_add_test(nav_vo_test
  SOURCES nav_vo_test.cc
  DEPS terranav_nav opencv_imgproc
  LABELS unit)
terranav_add_test(nav_cli_test
  SOURCES nav_cli_test.cc
  DEPS terranav_nav opencv_imgcodecs opencv_imgproc
  LABELS unit realdata cli)
add_dependencies(nav_cli_test terranav)
target_compile_definitions(nav_cli_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>")
if(TERRANAV_WITH_EGL)
  terranav_add_test(nav_traverse_test
    SOURCES nav_traverse_test.cc
    DEPS terranav_nav
    LABELS accuracy slow)
  add_dependencies(nav_traverse_test terranav)
  target_compile_definitions(nav_traverse_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>")
endif()
