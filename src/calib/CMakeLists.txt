# calib: the stereo head's relative calibration from terrain images (pooled RANSAC, F or 5-point
# E, cheirality, Ceres refinement of the 5 degrees of freedom with covariance).
terranav_add_module(calib
  SOURCES relative.cc
  DEPS terranav_core terranav_features
  PRIVATE_DEPS Ceres::ceres opencv_calib3d opencv_imgproc)
