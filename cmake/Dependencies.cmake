# Every find_package of the project. A missing dependency fails at configure time and names the
# Debian package that provides it (tools/install-deps.sh installs them all).
macro(terranav_require pkg debian)
  find_package(${pkg} ${ARGN} QUIET)
  if(NOT ${pkg}_FOUND)
    message(FATAL_ERROR "terranav: ${pkg} not found. Install the Debian package '${debian}' "
                        "(or run tools/install-deps.sh).")
  endif()
endmacro()

find_package(Threads REQUIRED)
terranav_require(Eigen3 libeigen3-dev 3.4 NO_MODULE)
terranav_require(OpenCV libopencv-dev COMPONENTS core imgproc imgcodecs calib3d features2d)
terranav_require(nlohmann_json nlohmann-json3-dev)
terranav_require(CLI11 libcli11-dev)
# GDAL: the simulator and the tile pyramid read elevation models through it.
terranav_require(GDAL libgdal-dev)
# Ceres: the visual odometry's refinement and its covariance (nav).
terranav_require(Ceres libceres-dev)

terranav_require(Vulkan "libvulkan-dev glslang-tools" COMPONENTS glslangValidator)
find_program(TERRANAV_SPIRV_VAL spirv-val)
if(NOT TERRANAV_SPIRV_VAL)
    message(FATAL_ERROR "terranav: spirv-val not found. Install the Debian package 'spirv-tools'.")
endif()

if(TERRANAV_WITH_EGL)
  set(OpenGL_GL_PREFERENCE GLVND)
  terranav_require(OpenGL "libegl-dev libopengl-dev libgles-dev" COMPONENTS OpenGL EGL)
endif()

if(TERRANAV_BUILD_TESTS)
  terranav_require(GTest libgtest-dev)
endif()
if(TERRANAV_BUILD_BENCH)
  terranav_require(benchmark libbenchmark-dev)
endif()
