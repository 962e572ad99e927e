# The fuzzing tree: the readers of untrusted bytes and one libFuzzer harness per reader, built on
# their own with clang (-fsanitize=fuzzer,address,undefined), so CI pays for a dozen files, not a
# third build of the library (README.md, "Fuzzing"). No Vulkan, EGL or GoogleTest.
#   cmake -S tests/fuzz -B build/fuzz -G Ninja -DCMAKE_CXX_COMPILER=clang++-14
#   cmake --build build/fuzz && ctest --test-dir build/fuzz        # the CI runs (label slow)
cmake_minimum_required(VERSION 3.25)
project(terranav_fuzz LANGUAGES CXX)
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "tests/fuzz needs clang (libFuzzer): configure with "
                      "-DCMAKE_CXX_COMPILER=clang++-14 (Debian packages clang-14, libfuzzer-14-dev)")
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo)
endif()
set(CMAKE_CXX_FLAGS_RELWITHDEBINFO "-O1 -g1")
get_filename_component(ROOT "${CMAKE_CURRENT_SOURCE_DIR}/../.." ABSOLUTE)

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(nlohmann_json REQUIRED)
find_package(GDAL REQUIRED)

# UBSan stops at the first finding, as a crash: libFuzzer then keeps the input.
set(SANITIZE -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)

# Only the readers' sources (and what they call: the log sink, camera checks).
add_library(fuzz_readers STATIC
  ${ROOT}/src/core/camera.cc
  ${ROOT}/src/core/dataset.cc
  ${ROOT}/src/core/image_io.cc
  ${ROOT}/src/core/json_io.cc
  ${ROOT}/src/core/log.cc
  ${ROOT}/src/terrain/dem_reader.cc
  ${ROOT}/src/terrain/gdal_util.cc
  ${ROOT}/src/terrain/tile_pyramid.cc
  ${ROOT}/src/horizon/poses_csv.cc)
# src/ itself stands in for the modules' forwarding directories ("terrain/internal/x.h").
target_include_directories(fuzz_readers PUBLIC ${ROOT}/include PRIVATE ${ROOT}/src)
target_compile_options(fuzz_readers PUBLIC ${SANITIZE} PRIVATE -fsanitize=fuzzer-no-link)
target_link_options(fuzz_readers PUBLIC ${SANITIZE})
target_link_libraries(fuzz_readers PUBLIC Eigen3::Eigen opencv_core opencv_imgproc
                      opencv_imgcodecs nlohmann_json::nlohmann_json GDAL::GDAL Threads::Threads)

# Iterations per harness in CI: fixed, with a fixed -seed, so a run is repeatable; sized so that
# the build and every run together stay under 3 minutes on 2 cores (README.md, "Fuzzing"): the
# text readers run about 2000 inputs a second under the sanitizers, the image decoders 500 and
# GDAL 100, so each gets a few seconds.
set(TERRANAV_FUZZ_RUNS_SCALE 1 CACHE STRING "multiplies the libFuzzer -runs of every ctest run")
set(RUNS_pfm 20000)
set(RUNS_image 3000)
set(RUNS_geotiff 1500)
set(RUNS_camera_rig_json 8000)
set(RUNS_dataset_manifest 8000)
set(RUNS_tile_index 8000)
set(RUNS_poses_csv 20000)
enable_testing()
set(HARNESSES pfm image geotiff camera_rig_json dataset_manifest tile_index poses_csv)
foreach(h IN LISTS HARNESSES)
  add_executable(fuzz_${h} fuzz_${h}.cc)
  target_link_libraries(fuzz_${h} PRIVATE fuzz_readers)
  target_compile_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_${h} PRIVATE -fsanitize=fuzzer)
  math(EXPR runs "${RUNS_${h}} * ${TERRANAV_FUZZ_RUNS_SCALE}")
  add_test(NAME fuzz_${h}_test
           COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.sh $<TARGET_FILE:fuzz_${h}> ${h} ${runs}
                   ${CMAKE_CURRENT_BINARY_DIR}/work)
  set_tests_properties(fuzz_${h}_test PROPERTIES LABELS "slow;fuzz" TIMEOUT 120)
endforeach()
