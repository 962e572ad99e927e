# features: corners and epipolar NCC matching on synthetic images with known correspondences.
terranav_add_test(features_test SOURCES features_test.cc DEPS terranav_features opencv_imgproc
                  LABELS unit accuracy)
