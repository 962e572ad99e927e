# Google Benchmark binaries, one per module, and comparison tools against peers.
add_library(terranav_bench_common STATIC bench_common.cc)
target_include_directories(terranav_bench_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(terranav_bench_common PUBLIC terranav_core terranav_gpu benchmark::benchmark)

terranav_add_bench(bench_census SOURCES bench_census.cc DEPS terranav_stereo terranav_bench_common terranav_shaders)
target_include_directories(bench_census PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
terranav_add_bench(bench_stereo SOURCES bench_stereo.cc DEPS terranav_stereo terranav_bench_common opencv_calib3d)
terranav_add_bench(bench_horizon_detect SOURCES bench_horizon_detect.cc
  DEPS terranav_horizon terranav_bench_common terranav_shaders)
target_include_directories(bench_horizon_detect PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
if(TERRANAV_WITH_EGL)
  terranav_add_bench(bench_sim SOURCES bench_sim.cc DEPS terranav_sim terranav_bench_common)
  # Relative calibration: seconds per stage on a simulated two-ring acquisition (320 and 512 px).
  terranav_add_bench(bench_calib SOURCES bench_calib.cc DEPS terranav_calib terranav_sim)
endif()
terranav_add_bench(bench_horizon_render SOURCES bench_horizon_render.cc
  DEPS terranav_horizon terranav_terrain terranav_bench_common GDAL::GDAL)
target_compile_definitions(bench_horizon_render PRIVATE TERRANAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
terranav_add_bench(bench_plan SOURCES bench_plan.cc DEPS terranav_plan)
target_compile_definitions(bench_plan PRIVATE TERRANAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
terranav_add_bench(bench_nav SOURCES bench_nav.cc DEPS terranav_nav terranav_stereo opencv_imgcodecs opencv_imgproc)
target_compile_definitions(bench_nav PRIVATE TERRANAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# The lander DEM: ray casting (reference, fast CPU, Vulkan) beside the point-gridding baseline on
# the analytic scenes of the site tests (their scene library, built with the tests).
if(TARGET terranav_site_testing)
  terranav_add_bench(bench_dem SOURCES bench_dem.cc DEPS terranav_site terranav_site_testing terranav_bench_common)
endif()
