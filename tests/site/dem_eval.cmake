# The DEM's accuracy as issue 12 defines it (dem_metrics.h): a test support library for the
# accuracy and real-data tests and the table tool terranav_dem_eval (not installed). Included from
# CMakeLists.txt, kept apart so the module's other test lists merge cleanly.
add_library(terranav_dem_metrics STATIC dem_metrics.cc)
target_link_libraries(terranav_dem_metrics PUBLIC terranav_terrain
                      PRIVATE terranav_core opencv_imgproc nlohmann_json::nlohmann_json
                              terranav_warnings)
terranav_add_test(dem_metrics_test
  SOURCES dem_metrics_test.cc
  DEPS terranav_dem_metrics
  LABELS unit)
add_executable(terranav_dem_eval dem_eval_main.cc)
target_link_libraries(terranav_dem_eval PRIVATE terranav_dem_metrics terranav_terrain terranav_core
                      nlohmann_json::nlohmann_json terranav_warnings)
terranav_add_test(dem_realdata_test
  SOURCES dem_realdata_test.cc
  DEPS terranav_dem_metrics terranav_site terranav_middlebury
  LABELS realdata accuracy)
if(TERRANAV_WITH_EGL)  # the acquisitions are simulated at test time (EGL renderer)
  terranav_add_test(dem_accuracy_test
    SOURCES dem_accuracy_test.cc
    DEPS terranav_dem_metrics terranav_site terranav_site_testing
    LABELS accuracy slow)
  add_dependencies(dem_accuracy_test terranav)
  target_compile_definitions(dem_accuracy_test PRIVATE
                             TERRANAV_BINARY_DIR_DEFAULT="${PROJECT_BINARY_DIR}")
endif()
# The documented long run (bench/dem_full_acquisition.sh): label `long` only, which no CI preset
# runs (ctest -L long runs it by hand).
if(TERRANAV_WITH_EGL)
  add_test(NAME dem_full_acquisition
           COMMAND ${PROJECT_SOURCE_DIR}/bench/dem_full_acquisition.sh ${PROJECT_BINARY_DIR})
  set_tests_properties(dem_full_acquisition PROPERTIES LABELS "long" TIMEOUT 14400)
endif()
