terranav_add_test(gpu_test
  SOURCES gpu_test.cc
  DEPS terranav_gpu terranav_shaders
  LABELS unit gpu)
target_include_directories(gpu_test PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
target_compile_definitions(gpu_test PRIVATE TERRANAV_SPIRV_VAL="${TERRANAV_SPIRV_VAL}")
terranav_add_test(require_gpu_test
  SOURCES require_gpu_test.cc
  DEPS terranav_core
  LABELS unit)
add_dependencies(require_gpu_test census_parity_test)
target_compile_definitions(require_gpu_test PRIVATE TERRANAV_PARITY_BINARY="$<TARGET_FILE:census_parity_test>")
