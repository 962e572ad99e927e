terranav_add_test(gpu_test
  SOURCES gpu_test.cc
  DEPS terranav_gpu terranav_shaders
  LABELS unit gpu)
target_include_directories(gpu_test PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
target_compile_definitions(gpu_test PRIVATE TERRANAV_SPIRV_VAL="${TERRANAV_SPIRV_VAL}")
