terranav_add_module(stereo
  SOURCES census_cpu.cc census_fast.cc census_vk.cc cost_vk.cc sgm_vk.cc disparity_vk.cc stereo_matcher_vk.cc
          cost_cpu.cc sgm_cpu.cc disparity_cpu.cc stereo_fast_cpu.cc stereo_matcher.cc
          rectify.cc point_cloud.cc selftest.cc
  DEPS terranav_core terranav_gpu
  PRIVATE_DEPS terranav_shaders opencv_calib3d nlohmann_json::nlohmann_json)
target_include_directories(terranav_stereo PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
terranav_use_internal(terranav_stereo gpu)
