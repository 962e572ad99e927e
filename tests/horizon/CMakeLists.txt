# Horizon module tests. Detection: detect_*; rendering adds its render_* tests below.
add_library(terranav_horizon_scenes STATIC scenes.cc)
target_include_directories(terranav_horizon_scenes PUBLIC ${PROJECT_SOURCE_DIR}/tests)
target_link_libraries(terranav_horizon_scenes PUBLIC terranav_horizon terranav_testing
                      PRIVATE terranav_warnings)

terranav_add_test(horizon_detect_accuracy_test SOURCES detect_accuracy_test.cc
  DEPS terranav_horizon terranav_horizon_scenes LABELS accuracy)
terranav_add_test(horizon_detect_realdata_test SOURCES detect_realdata_test.cc
  DEPS terranav_horizon terranav_horizon_scenes LABELS accuracy realdata)

# Equirectangular panoramas and the pinhole view cutter (panorama.h), and `terranav horizon view`
# end to end (view_cli_test.sh; exit 77 = skipped without ../shared/data).
terranav_add_test(horizon_panorama_test SOURCES panorama_test.cc DEPS terranav_horizon LABELS unit)
foreach(_case bad-path bad-args mars)
  add_test(NAME horizon_cli_view_${_case}
           COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/view_cli_test.sh ${_case} $<TARGET_FILE:terranav>
                   ${PROJECT_SOURCE_DIR}/../shared/data ${CMAKE_CURRENT_BINARY_DIR}/cli_view_${_case})
  set_tests_properties(horizon_cli_view_${_case} PROPERTIES LABELS "unit;cli" TIMEOUT 120 SKIP_RETURN_CODE 77)
endforeach()

# Horizon rendering: analytic accuracy, CPU paths, seams, bad input, Vulkan parity,
# and the comparison with GRASS r.horizon on real DEMs.
terranav_add_test(horizon_render_accuracy_test SOURCES render_accuracy_test.cc
  DEPS terranav_horizon GDAL::GDAL LABELS accuracy)
target_include_directories(horizon_render_accuracy_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
terranav_add_test(horizon_render_test SOURCES render_test.cc
  DEPS terranav_horizon GDAL::GDAL LABELS unit accuracy)
target_include_directories(horizon_render_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
terranav_add_test(horizon_render_rhorizon_test SOURCES render_rhorizon_test.cc
  DEPS terranav_horizon GDAL::GDAL LABELS accuracy realdata slow TIMEOUT 300)
target_include_directories(horizon_render_rhorizon_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# The shared horizon curve: convention, sentinels, CSV, rendered vs detected (horizon_curve.h).
terranav_add_test(horizon_curve_test SOURCES horizon_curve_test.cc DEPS terranav_horizon LABELS unit accuracy)
target_include_directories(horizon_curve_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
terranav_add_test(horizon_detect_test SOURCES detect_test.cc
  DEPS terranav_horizon opencv_imgproc opencv_imgcodecs LABELS unit)
terranav_add_test(horizon_detect_parity_test SOURCES detect_parity_test.cc
  DEPS terranav_horizon terranav_shaders LABELS gpu parity)
target_include_directories(horizon_detect_parity_test PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
terranav_add_test(horizon_render_parity_test SOURCES render_parity_test.cc
  DEPS terranav_horizon GDAL::GDAL LABELS gpu parity)
target_include_directories(horizon_render_parity_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
# Raster horizon method (EGL) vs the CPU reference ray cast: one pixel per column.
if(TERRANAV_WITH_EGL)
  terranav_add_test(horizon_render_raster_test SOURCES render_raster_test.cc
    DEPS terranav_horizon GDAL::GDAL LABELS accuracy parity)
  target_include_directories(horizon_render_raster_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  # Detection on simulator views (generated terrain and the Mt St Helens DEM) vs the baselines.
  terranav_add_test(horizon_detect_sim_accuracy_test SOURCES detect_sim_accuracy_test.cc
    DEPS terranav_horizon terranav_sim LABELS accuracy)
  target_include_directories(horizon_detect_sim_accuracy_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
endif()
# The poses CSV reader (poses_csv.h): columns, old names, one exit code for bad content.
terranav_add_test(horizon_poses_csv_test SOURCES poses_csv_test.cc DEPS terranav_horizon LABELS unit)
