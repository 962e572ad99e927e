# Site module tests: ray casting (reference accuracy, fast CPU and Vulkan parity), the gridding
# baseline, the lander DEM pipeline and CLI, the mesh and the DEM's pictures.
# gdaldem (gdal-bin, tools/install-deps.sh) is the hillshade's oracle; its test is left out, not
# faked, where it is missing.
find_program(TERRANAV_GDALDEM NAMES gdaldem)
terranav_add_test(site_mesh_test
  SOURCES mesh_test.cc
  DEPS terranav_site terranav_terrain GDAL::GDAL
  LABELS unit accuracy)
target_include_directories(site_mesh_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
if(TERRANAV_GDALDEM)
  target_compile_definitions(site_mesh_test PRIVATE TERRANAV_GDALDEM="${TERRANAV_GDALDEM}")
endif()
