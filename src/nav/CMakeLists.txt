# nav: stereo visual odometry (keypoints, depth, matching, 3D-3D RANSAC, Ceres refinement with
# covariance), the track CSV and its drawing, the KITTI folder reader, evaluation measures.
terranav_add_module(nav
  SOURCES rigid.cc visual_odometry.cc track.cc
  DEPS terranav_core
  PRIVATE_DEPS Ceres::ceres opencv_features2d opencv_calib3d opencv_imgproc opencv_imgcodecs)
