terranav_add_test(census_test
  SOURCES census_test.cc
  DEPS terranav_stereo
  LABELS unit accuracy)
terranav_add_test(census_parity_test
  SOURCES census_parity_test.cc
  DEPS terranav_stereo terranav_shaders
  LABELS gpu parity)
target_include_directories(census_parity_test PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
