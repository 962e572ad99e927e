terranav_add_test(census_test
  SOURCES census_test.cc
  DEPS terranav_stereo
  LABELS unit accuracy)
terranav_add_test(census_parity_test
  SOURCES census_parity_test.cc
  DEPS terranav_stereo terranav_shaders
  LABELS gpu parity)
target_include_directories(census_parity_test PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)

# Dense stereo, CPU side: stage unit tests, fast-path parity, synthetic accuracy,
# Middlebury accuracy against OpenCV StereoSGBM, and the CLI.
terranav_add_test(stereo_stages_test
  SOURCES stereo_stages_test.cc
  DEPS terranav_stereo
  LABELS unit)
terranav_add_test(stereo_fast_parity_test
  SOURCES stereo_fast_parity_test.cc
  DEPS terranav_stereo
  LABELS unit parity)
if(TERRANAV_SIMD_SCALAR_ONLY)  # the build that stands for aarch64 must hold the scalar level only
  target_compile_definitions(stereo_fast_parity_test PRIVATE TERRANAV_EXPECT_SCALAR_ONLY=1)
endif()

# Dense stereo, Vulkan side: every vk:: stage against its ref:: stage, then the chain.
terranav_add_test(stereo_parity_test
  SOURCES stereo_parity_test.cc
  DEPS terranav_stereo terranav_shaders
  LABELS gpu parity)
target_include_directories(stereo_parity_test PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
find_package(ZLIB REQUIRED)  # the motorcycle ground truth is a deflated NumPy .npz
add_library(terranav_middlebury STATIC middlebury.cc)
target_link_libraries(terranav_middlebury PUBLIC terranav_stereo opencv_calib3d ZLIB::ZLIB)
terranav_add_test(stereo_realdata_test
  SOURCES stereo_realdata_test.cc
  DEPS terranav_middlebury opencv_calib3d
  LABELS realdata accuracy)
terranav_add_test(stereo_realdata_slow_test
  SOURCES stereo_realdata_test.cc
  DEPS terranav_middlebury opencv_calib3d
  LABELS realdata accuracy slow)
target_compile_definitions(stereo_realdata_slow_test PRIVATE TERRANAV_REALDATA_SLOW=1)
terranav_add_test(stereo_accuracy_test
  SOURCES stereo_accuracy_test.cc
  DEPS terranav_stereo
  LABELS accuracy)
terranav_add_test(rectify_point_cloud_test
  SOURCES rectify_point_cloud_test.cc
  DEPS terranav_stereo
  LABELS accuracy)
terranav_add_test(stereo_cli_test
  SOURCES stereo_cli_test.cc
  DEPS terranav_core
  LABELS unit cli)
add_dependencies(stereo_cli_test terranav)
target_compile_definitions(stereo_cli_test PRIVATE TERRANAV_BINARY_DIR_DEFAULT="${PROJECT_BINARY_DIR}")
