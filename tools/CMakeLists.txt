# The terranav CLI: one cmd_<name>.cc per subcommand, registered in main.cc.
add_executable(terranav
  main.cc
  cli_common.cc
  cmd_devices.cc
  cmd_selftest.cc
  cmd_stereo.cc
  cmd_simulate.cc
  cmd_tiles.cc
  cmd_horizon.cc
  cmd_horizon_render.cc
  cmd_horizon_view.cc
  cmd_plan.cc
  cmd_odometry.cc
  cmd_dem.cc
  cmd_calibrate.cc
)
target_compile_definitions(terranav PRIVATE TERRANAV_VERSION="${PROJECT_VERSION}")
# The shipped rover JSONs (cmd_plan.cc finds them beside the installed binary, else here).
target_compile_definitions(terranav PRIVATE TERRANAV_ROVERS_DIR="${CMAKE_CURRENT_SOURCE_DIR}/rovers")
target_link_libraries(terranav PRIVATE terranav::terranav CLI11::CLI11 nlohmann_json::nlohmann_json terranav_warnings)
# Public headers only: the CLI sees what a user of the installed library sees.
target_include_directories(terranav PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
# The sanitizer build (the asan preset) leaves the binary out of `all`: its tests carry the cli
# label, which that preset skips. The binary's code is option parsing and glue over the library;
# the library runs under the sanitizers in the unit and parity tests, its readers in the fuzz tree
# (README.md "Continuous integration"), and the release build runs every cli test. Building it
# with the sanitizers cost about 2 min of CI's 30.
if(TERRANAV_SANITIZE)
  set_target_properties(terranav PROPERTIES EXCLUDE_FROM_ALL TRUE)
endif()
install(TARGETS terranav RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(FILES rovers/nanokhod.json rovers/sim_rover.json DESTINATION ${CMAKE_INSTALL_DATADIR}/terranav/rovers)
