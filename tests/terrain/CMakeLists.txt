# Terrain module tests: the tile pyramid.
terranav_add_test(terrain_tile_pyramid_test
  SOURCES tile_pyramid_test.cc tile_index_test.cc
  DEPS terranav_terrain GDAL::GDAL
  LABELS unit accuracy)
target_include_directories(terrain_tile_pyramid_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
terranav_add_test(terrain_contact_plane_test
  SOURCES contact_plane_test.cc
  DEPS terranav_terrain
  LABELS unit accuracy)
