terranav_add_module(terrain
  SOURCES contact_plane.cc dem_reader.cc gdal_util.cc site_dem.cc tile_pyramid.cc
          tile_pyramid_build.cc
  DEPS terranav_core GDAL::GDAL
  PRIVATE_DEPS nlohmann_json::nlohmann_json)
