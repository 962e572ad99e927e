# Site module tests: ray casting (reference accuracy, fast CPU and Vulkan parity), the gridding
# baseline, the lander DEM pipeline and CLI, the mesh and the DEM's pictures.
# The hillshade's oracle is gdaldem's own code, GDALDEMProcessing in libgdal (gdal_utils.h).
terranav_add_test(site_mesh_test
  SOURCES mesh_test.cc
  DEPS terranav_site terranav_terrain GDAL::GDAL
  LABELS unit accuracy)
target_include_directories(site_mesh_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
