# sim: procedural and real (GDAL) terrain, lander and rover scenarios with ground truth.
terranav_add_module(sim
  SOURCES terrain.cc dem_io.cc scene.cc lander.cc rover.cc operator_view.cc dataset.cc
  DEPS terranav_core terranav_render terranav_terrain terranav_stereo
  PRIVATE_DEPS GDAL::GDAL nlohmann_json::nlohmann_json opencv_imgproc)
