# terranav_add_module(NAME SOURCES ... DEPS ...): static library terranav_<NAME>, alias
# terranav::<NAME>, public headers in include/, internal headers in src/ (build tree only).
function(terranav_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(terranav_${name} STATIC ${ARG_SOURCES})
  add_library(terranav::${name} ALIAS terranav_${name})
  set_target_properties(terranav_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(terranav_${name} PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/src>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(terranav_${name} PUBLIC ${ARG_DEPS} PRIVATE terranav_warnings ${ARG_PRIVATE_DEPS})
  install(TARGETS terranav_${name} EXPORT terranavTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
endfunction()

# terranav_add_test(NAME SOURCES ... DEPS ... LABELS ... [TIMEOUT s]): one GoogleTest binary.
# Labels and environment are applied after discovery through a TEST_INCLUDE_FILES script, since
# gtest_discover_tests in CMake 3.25 keeps only the first element of list-valued PROPERTIES.
include(GoogleTest)
function(terranav_add_test name)
  cmake_parse_arguments(ARG "" "TIMEOUT" "SOURCES;DEPS;LABELS" ${ARGN})
  if(NOT ARG_TIMEOUT)
    set(ARG_TIMEOUT 600)
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} terranav_testing GTest::gtest_main GTest::gmock terranav_warnings)
  set(prefix "${name}.")
  gtest_discover_tests(${name} TEST_PREFIX ${prefix} DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  set(labels "${ARG_LABELS}")
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${name}_props.cmake")
  file(WRITE ${script}
    "# generated: labels and environment for ${name}\n"
    "foreach(t IN LISTS ${name}_TESTS)\n"
    "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${labels}\"\n"
    "    ENVIRONMENT \"TERRANAV_SOURCE_DIR=${PROJECT_SOURCE_DIR};TERRANAV_BINARY_DIR=${PROJECT_BINARY_DIR}\")\n"
    "endforeach()\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${script})
endfunction()

# terranav_add_bench(NAME SOURCES ... DEPS ...): one Google Benchmark binary.
function(terranav_add_bench name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark terranav_warnings)
endfunction()

# terranav_mark_known_failure(BINARY TEST LABELS ...): gives one discovered test of BINARY (e.g.
# "Suite.Name") the label known_failure in addition to LABELS. The CI presets exclude that label:
# such a test states a goal the code does not meet yet (recorded in the issue notes); it stays
# runnable with `ctest -L known_failure` and is never weakened to pass.
function(terranav_mark_known_failure binary test)
  cmake_parse_arguments(ARG "" "" "LABELS" ${ARGN})
  set(script "${CMAKE_CURRENT_BINARY_DIR}/${binary}_known_failure_${test}.cmake")
  file(WRITE ${script}
    "set_tests_properties(\"${binary}.${test}\" PROPERTIES LABELS \"${ARG_LABELS};known_failure\")\n")
  set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${script})
endfunction()
