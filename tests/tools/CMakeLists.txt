# End-to-end tests of the terranav binary (exit codes, messages, no partial outputs).
terranav_add_test(cli_test
  SOURCES cli_test.cc
  DEPS terranav_core
  LABELS unit cli)
add_dependencies(cli_test terranav)
target_compile_definitions(cli_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>")

# Pipeline commands on a simulated dataset with and without its truth (README "Simulated datasets").
terranav_add_test(dataset_cli_test
  SOURCES dataset_cli_test.cc
  DEPS terranav_core
  LABELS unit cli)
add_dependencies(dataset_cli_test terranav)
target_compile_definitions(dataset_cli_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>")

# Bad input through the CLI, class by class: exit code, one line naming file, field and value,
# no new file, inputs and previous outputs unchanged (README.md "Errors, exit codes and limits").
terranav_add_test(bad_input_cli_test
  SOURCES bad_input_cli_test.cc
  DEPS terranav_core terranav_terrain GDAL::GDAL
  LABELS unit cli)
target_include_directories(bad_input_cli_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(bad_input_cli_test terranav)
target_compile_definitions(bad_input_cli_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>")

# The readers' bad-content cases through the CLI: exit 3, file and field named, nothing written.
terranav_add_test(readers_cli_test
  SOURCES readers_cli_test.cc
  DEPS terranav_core
  LABELS unit cli)
add_dependencies(readers_cli_test terranav)
target_compile_definitions(readers_cli_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>")

# terranav dem on a small simulated acquisition: the truth-free copy gives the same DEM and mesh,
# the true and nominal heads both run, bad input exits with its code and writes nothing. About
# 20 s (one simulation, seven pipeline runs): not a unit test (unit tests also run under ASan).
terranav_add_test(dem_cli_test
  SOURCES dem_cli_test.cc
  DEPS terranav_core terranav_terrain nlohmann_json::nlohmann_json
  LABELS cli accuracy)
target_include_directories(dem_cli_test PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(dem_cli_test terranav)
# The dataset is simulated once (the setup test DemCliSetup.SimulatesTheDataset, a ctest fixture
# every other test of the binary requires) and read by the others from the build tree: ctest runs
# each test in its own process, and each used to simulate its own.
set(dem_cli_data "${CMAKE_CURRENT_BINARY_DIR}/dem_cli_data")
target_compile_definitions(dem_cli_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>"
                                                TERRANAV_DEM_CLI_DATA="${dem_cli_data}")
set(dem_cli_fixture "${CMAKE_CURRENT_BINARY_DIR}/dem_cli_test_fixture.cmake")
file(WRITE ${dem_cli_fixture}
  "# generated: the dataset fixture of dem_cli_test\n"
  "foreach(t IN LISTS dem_cli_test_TESTS)\n"
  "  if(t MATCHES \"DemCliSetup\\\\.\")\n"
  "    set_tests_properties(\"\${t}\" PROPERTIES FIXTURES_SETUP dem_cli_data)\n"
  "  else()\n"
  "    set_tests_properties(\"\${t}\" PROPERTIES FIXTURES_REQUIRED dem_cli_data)\n"
  "  endif()\n"
  "endforeach()\n")
set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${dem_cli_fixture})
