# Test suites by module. Labels: unit, gpu, parity, accuracy, realdata, slow.
add_library(terranav_testing STATIC testing/testing.cc)
target_include_directories(terranav_testing PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_compile_definitions(terranav_testing PRIVATE TERRANAV_SOURCE_DIR_DEFAULT="${PROJECT_SOURCE_DIR}")
target_link_libraries(terranav_testing PUBLIC terranav_core terranav_gpu GTest::gtest GTest::gmock)

add_subdirectory(core)
add_subdirectory(gpu)
add_subdirectory(stereo)
add_subdirectory(terrain)
add_subdirectory(horizon)
add_subdirectory(plan)
add_subdirectory(site)
add_subdirectory(nav)
add_subdirectory(features)
add_subdirectory(calib)
if(TERRANAV_WITH_EGL)
  add_subdirectory(render)
  add_subdirectory(sim)
endif()
add_subdirectory(tools)
add_subdirectory(layering)

# An outside project finds and links the installed package (cmake --install + find_package).
add_test(NAME install_consumer_test
         COMMAND ${CMAKE_COMMAND} -D BINARY_DIR=${PROJECT_BINARY_DIR}
                 -D SOURCE_DIR=${CMAKE_CURRENT_SOURCE_DIR}/consumer
                 -D WORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer_work
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(install_consumer_test PROPERTIES LABELS "slow" TIMEOUT 300)
