# Nav module tests: the rigid fit and its RANSAC, the odometry's covariance and lost-frame
# behaviour (unit), KITTI relative errors (realdata accuracy), a simulated traverse's drift against
# the truth and the wheel odometry (accuracy), the CLI (outputs, truth-free copy, bad input).
terranav_add_test(nav_kitti_test
  SOURCES nav_kitti_test.cc
  DEPS terranav_nav
  LABELS accuracy realdata)
