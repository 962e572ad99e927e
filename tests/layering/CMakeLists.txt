# The layers are enforced by the build (ARCHITECTURE.md, "Modules and layers"): a target that links
# the umbrella terranav::terranav, as the CLI and an outside consumer do, cannot include a
# module's internal headers. Each case is a translation unit that is not part of the normal
# build; its test builds it and passes only if the compiler stops at that very include. A control
# case with public headers only must build, so that the failures are not due to something else.
foreach(case IN ITEMS stereo_internal gpu_internal horizon_internal public_only)
  add_executable(layering_${case} EXCLUDE_FROM_ALL ${case}.cc)
  target_link_libraries(layering_${case} PRIVATE terranav::terranav)
  add_test(NAME layering_${case}
           COMMAND ${CMAKE_COMMAND} --build ${PROJECT_BINARY_DIR} --target layering_${case})
  set_tests_properties(layering_${case} PROPERTIES LABELS "unit" TIMEOUT 300
                       RESOURCE_LOCK terranav_build_tree)
endforeach()
set_tests_properties(layering_stereo_internal PROPERTIES
  PASS_REGULAR_EXPRESSION "stereo/internal/stages.h: No such file or directory")
set_tests_properties(layering_gpu_internal PROPERTIES
  PASS_REGULAR_EXPRESSION "gpu/recorder.h: No such file or directory")
set_tests_properties(layering_horizon_internal PROPERTIES
  PASS_REGULAR_EXPRESSION "horizon/internal/detect_stages.h: No such file or directory")
