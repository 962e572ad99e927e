# Terrain module tests: the tile pyramid, the contact plane, the site DEM and its GeoTIFF.
terranav_add_test(terrain_tile_pyramid_test
  SOURCES tile_pyramid_test.cc tile_index_test.cc
  DEPS terranav_terrain GDAL::GDAL
  LABELS unit accuracy)
target_include_directories(terrain_tile_pyramid_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
terranav_add_test(terrain_contact_plane_test
  SOURCES contact_plane_test.cc
  DEPS terranav_terrain
  LABELS unit accuracy)
# The site DEM's GeoTIFF, checked against independent readers: GDAL's command-line tools
# (gdal-bin, tools/install-deps.sh; their tests are left out, not faked, where they are missing)
# and terranav plan's DEM reader.
find_program(TERRANAV_GDALINFO NAMES gdalinfo)
find_program(TERRANAV_GDALDEM NAMES gdaldem)
terranav_add_test(terrain_site_dem_test
  SOURCES site_dem_test.cc
  DEPS terranav_terrain terranav_plan GDAL::GDAL nlohmann_json::nlohmann_json
  LABELS unit accuracy)
target_include_directories(terrain_site_dem_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
if(TERRANAV_GDALINFO)
  target_compile_definitions(terrain_site_dem_test PRIVATE TERRANAV_GDALINFO="${TERRANAV_GDALINFO}")
endif()
if(TERRANAV_GDALDEM)
  target_compile_definitions(terrain_site_dem_test PRIVATE TERRANAV_GDALDEM="${TERRANAV_GDALDEM}")
endif()
