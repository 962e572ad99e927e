# Plan module tests: stage 1 against a plain Dijkstra and scikit-image on real DEMs, stage 2 and
# the whole planner on synthetic terrains, the drive evaluation, the CLI's bad input.
find_program(TERRANAV_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
# Oracle equality on real DEMs (seconds here, a minute under ASan): an accuracy test, not a unit
# test, so the ASan tree (unit and parity labels) leaves it out.
terranav_add_test(plan_grid_test
  SOURCES plan_grid_test.cc
  DEPS terranav_plan
  LABELS accuracy realdata)
target_compile_definitions(plan_grid_test PRIVATE TERRANAV_PYTHON3="${TERRANAV_PYTHON3}"
                           TERRANAV_SOURCE_DIR_TESTS="${PROJECT_SOURCE_DIR}/tests")
terranav_add_test(plan_planner_test
  SOURCES plan_planner_test.cc
  DEPS terranav_plan
  LABELS unit accuracy)
terranav_add_test(plan_cli_test
  SOURCES plan_cli_test.cc
  DEPS terranav_terrain GDAL::GDAL
  LABELS unit cli)
add_dependencies(plan_cli_test terranav)
target_compile_definitions(plan_cli_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>"
                           TERRANAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# A path planned on the DEM from a simulated acquisition's images, driven over its true terrain
# (simulate lander + dem + plan: about 10 s).
terranav_add_test(plan_dem_drive_test
  SOURCES plan_dem_drive_test.cc
  DEPS terranav_plan terranav_core nlohmann_json::nlohmann_json
  LABELS cli accuracy)
target_include_directories(plan_dem_drive_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(plan_dem_drive_test terranav)
target_compile_definitions(plan_dem_drive_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>"
                           TERRANAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
