# terranav_add_module(NAME SOURCES ... DEPS ... PRIVATE_DEPS ...): static library terranav_<NAME>,
# alias terranav::<NAME>. Its public headers are include/terranav/<NAME>/ (installed); its
# internal headers stay in src/<NAME>/ and are visible only to the module itself and to targets
# that link terranav_<NAME>_internal (tests, benchmarks, and for gpu the Vulkan stages of other
# modules). They are included as "<NAME>/internal/x.h" through a forwarding directory in the
# build tree that holds one symbolic link, <NAME> -> src/<NAME>: exporting src/ itself would make
# every module's internals visible to everything (ARCHITECTURE.md, "Modules and layers").
function(terranav_add_module name)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(terranav_${name} STATIC ${ARG_SOURCES})
  add_library(terranav::${name} ALIAS terranav_${name})
  set_target_properties(terranav_${name} PROPERTIES EXPORT_NAME ${name})
  set(forward ${PROJECT_BINARY_DIR}/internal_include/${name})
  if(NOT IS_SYMLINK ${forward}/${name})
    file(MAKE_DIRECTORY ${forward})
    file(CREATE_LINK ${PROJECT_SOURCE_DIR}/src/${name} ${forward}/${name} SYMBOLIC)
  endif()
  target_include_directories(terranav_${name}
    PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>
    PRIVATE ${forward})
  target_link_libraries(terranav_${name} PUBLIC ${ARG_DEPS} PRIVATE terranav_warnings ${ARG_PRIVATE_DEPS})
  install(TARGETS terranav_${name} EXPORT terranavTargets
          ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
  # The internal headers' include path alone (build tree only, never installed or exported);
  # whoever uses it links the module itself as well.
  add_library(terranav_${name}_internal INTERFACE)
  target_include_directories(terranav_${name}_internal INTERFACE ${forward})
  set_property(GLOBAL APPEND PROPERTY TERRANAV_INTERNAL_TARGETS terranav_${name}_internal)
endfunction()

# terranav_use_internal(TARGET MODULE ...): TARGET (a module, test or benchmark) may include the
# internal headers of each MODULE. Modules use it only for gpu (their *_vk.cc stages record
# through the Vulkan layer's Buffer, Kernel and Recorder).
function(terranav_use_internal target)
  foreach(module IN LISTS ARGN)
    target_link_libraries(${target} PRIVATE $<BUILD_INTERFACE:terranav_${module}_internal>)
  endforeach()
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
  # Tests are white-box: they call the internal stages of every module (terranav_all_internal).
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} terranav_testing GTest::gtest_main GTest::gmock terranav_warnings
                        terranav_all_internal)
  set(prefix "${name}.")
  gtest_discover_tests(${name} TEST_PREFIX ${prefix} DISCOVERY_TIMEOUT 60
                       PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  set(labels "${ARG_LABELS}")
  # A sanitizer build runs only the unit and parity labels, less the cli label (the asan test
  # preset): the accuracy, realdata and slow-only binaries, and the tests of the terranav binary
  # (which the sanitizer build does not link: tools/CMakeLists.txt), are left out of its `all` to
  # save CI build time. Their tests then show as NOT_BUILT placeholders without labels, which the
  # preset's label filter skips.
  if(TERRANAV_SANITIZE AND (NOT "${labels}" MATCHES "(^|;| )(unit|parity)(;| |$)"
                            OR "${labels}" MATCHES "(^|;| )cli(;| |$)"))
    set_target_properties(${name} PROPERTIES EXCLUDE_FROM_ALL TRUE)
  endif()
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
  # Benchmarks time internal stages too (terranav_all_internal), as the tests do.
  target_link_libraries(${name} PRIVATE ${ARG_DEPS} benchmark::benchmark terranav_warnings terranav_all_internal)
endfunction()
