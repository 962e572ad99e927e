# site: the lander's site model: vertical-line ray casting (reference, fast CPU, Vulkan), the
# point-gridding baseline, the lander DEM pipeline, the textured mesh and the DEM's pictures.
terranav_add_module(site
  SOURCES dem_pictures.cc gridding.cc lander_dem.cc mesh.cc pair.cc raycast.cc raycast_cpu.cc
          raycast_fast.cc raycast_vk.cc
  DEPS terranav_core terranav_gpu terranav_stereo terranav_terrain
  PRIVATE_DEPS GDAL::GDAL nlohmann_json::nlohmann_json opencv_imgproc terranav_shaders)
target_include_directories(terranav_site PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
terranav_use_internal(terranav_site gpu)
