# plan: travel cost map, hierarchical A* (corridor, then rover poses), drive evaluation.
terranav_add_module(plan
  SOURCES rover.cc cost_map.cc grid_astar.cc planner.cc drive.cc path_io.cc
  DEPS terranav_core terranav_terrain
  PRIVATE_DEPS GDAL::GDAL nlohmann_json::nlohmann_json opencv_imgproc)
