# terranav: planetary lander and rover vision. See README.md and ARCHITECTURE.md.
cmake_minimum_required(VERSION 3.25)
project(terranav VERSION 0.1.0 LANGUAGES CXX C
        DESCRIPTION "Stereo, elevation models, horizons and navigation for planetary landers and rovers")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Vulkan is not optional: every kernel has a Vulkan path and the CPU fallback is chosen at run
# time (Backend::kAuto), so one build serves machines with and without a device. Hence no
# TERRANAV_WITH_VULKAN option.
option(TERRANAV_WITH_EGL "Build the EGL/OpenGL renderer" ON)
option(TERRANAV_BUILD_TESTS "Build the tests" ON)
option(TERRANAV_BUILD_BENCH "Build the benchmarks" ON)
option(TERRANAV_WERROR "Treat warnings as errors" OFF)
# The fast CPU stereo path has AVX2 and AVX-512 kernels on x86-64 (src/stereo/x86/) and a scalar
# one everywhere; ON builds the scalar one only, as on aarch64, to test that configuration here.
option(TERRANAV_SIMD_SCALAR_ONLY "Build only the scalar SIMD kernels (as on non-x86-64 targets)" OFF)
set(TERRANAV_SANITIZE "" CACHE STRING "Sanitizers, e.g. address,undefined")

list(APPEND CMAKE_MODULE_PATH ${PROJECT_SOURCE_DIR}/cmake)
include(GNUInstallDirs)
include(Dependencies)
include(Helpers)
include(Shaders)

# Reference arithmetic must be reproducible by the shaders: no contraction of a*b+c into FMA.
add_library(terranav_warnings INTERFACE)
target_compile_options(terranav_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -ffp-contract=off
  $<$<BOOL:${TERRANAV_WERROR}>:-Werror>)
if(TERRANAV_SANITIZE)
  target_compile_options(terranav_warnings INTERFACE -fsanitize=${TERRANAV_SANITIZE} -fno-omit-frame-pointer
                         -fno-sanitize-recover=all)
  target_link_options(terranav_warnings INTERFACE -fsanitize=${TERRANAV_SANITIZE})
endif()
install(TARGETS terranav_warnings EXPORT terranavTargets)

add_subdirectory(shaders)
add_subdirectory(src)
add_subdirectory(tools)

if(TERRANAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TERRANAV_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Installed CMake package: find_package(terranav) -> terranav::terranav
include(CMakePackageConfigHelpers)
install(DIRECTORY include/terranav DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
install(EXPORT terranavTargets NAMESPACE terranav:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/terranav)
configure_package_config_file(cmake/terranavConfig.cmake.in
  ${PROJECT_BINARY_DIR}/terranavConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/terranav)
write_basic_package_version_file(${PROJECT_BINARY_DIR}/terranavConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/terranavConfig.cmake ${PROJECT_BINARY_DIR}/terranavConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/terranav)
