terranav_add_module(stereo
  SOURCES census_cpu.cc census_fast.cc census_vk.cc
  DEPS terranav_core terranav_gpu
  PRIVATE_DEPS terranav_shaders)
target_include_directories(terranav_stereo PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
