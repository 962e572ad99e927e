# features: bucketed Harris corners with sub-pixel refinement, NCC matching in the nominal rig's
# epipolar band (mutual best matches).
terranav_add_module(features
  SOURCES corners.cc epipolar_match.cc
  DEPS terranav_core
  PRIVATE_DEPS opencv_imgproc)
