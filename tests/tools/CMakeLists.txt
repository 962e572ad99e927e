# End-to-end tests of the terranav binary (exit codes, messages, no partial outputs).
terranav_add_test(cli_test
  SOURCES cli_test.cc
  DEPS terranav_core
  LABELS unit)
add_dependencies(cli_test terranav)
target_compile_definitions(cli_test PRIVATE TERRANAV_CLI="$<TARGET_FILE:terranav>")
