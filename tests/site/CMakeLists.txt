# Site module tests: ray casting (reference accuracy, fast CPU and Vulkan parity), the gridding
# baseline, the lander DEM pipeline and CLI, the mesh and the DEM's pictures.
# Test and evaluation support: analytic scenes, and a simulated lander dataset's truth as
# ray-casting input and reference (lander_truth.h), for every site test and the evaluation.
add_library(terranav_site_testing STATIC analytic_scene.cc lander_truth.cc)
target_include_directories(terranav_site_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(terranav_site_testing PUBLIC terranav_site PRIVATE terranav_warnings
                      nlohmann_json::nlohmann_json)

terranav_add_test(site_raycast_test
  SOURCES raycast_test.cc
  DEPS terranav_site terranav_site_testing
  LABELS unit accuracy)
terranav_add_test(site_gridding_test
  SOURCES gridding_test.cc
  DEPS terranav_site terranav_site_testing
  LABELS unit accuracy)
terranav_add_test(site_raycast_fast_parity_test
  SOURCES raycast_fast_parity_test.cc
  DEPS terranav_site terranav_site_testing
  LABELS parity)
# The simulated acquisition is rendered by the simulator (EGL/OpenGL): only where it is built.
if(TERRANAV_WITH_EGL)
  terranav_add_test(site_raycast_lander_accuracy_test
    SOURCES raycast_lander_accuracy_test.cc
    DEPS terranav_site terranav_site_testing terranav_sim
    LABELS accuracy)
endif()
# The hillshade's oracle is gdaldem's own code, GDALDEMProcessing in libgdal (gdal_utils.h).
terranav_add_test(site_mesh_test
  SOURCES mesh_test.cc
  DEPS terranav_site terranav_terrain GDAL::GDAL
  LABELS unit accuracy)
target_include_directories(site_mesh_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)

# Vulkan ray casting against the CPU reference and against itself batched and in strips.
terranav_add_test(site_raycast_parity_test SOURCES raycast_parity_test.cc
  DEPS terranav_site terranav_site_testing LABELS gpu parity)

# The lander DEM pipeline on a small simulated acquisition (made with the CLI): poses from the
# encoders against the true poses, disparity ranges against the true disparities, both methods'
# heights against the true terrain near the mast.
terranav_add_test(site_lander_dem_test
  SOURCES lander_dem_test.cc
  DEPS terranav_site nlohmann_json::nlohmann_json
  LABELS accuracy)
add_dependencies(site_lander_dem_test terranav)
target_compile_definitions(site_lander_dem_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>")

include(${CMAKE_CURRENT_SOURCE_DIR}/dem_eval.cmake)
