# The fast stereo path's row kernels: one source per instruction set (stages_fast.h). The scalar
# table is always built; the AVX2 and AVX-512 tables only on x86-64, each source with its own -m
# flags (never the whole library), unless TERRANAV_SIMD_SCALAR_ONLY.
set(_stereo_kernel_sources fast_kernels_scalar.cc)
# GCC's -Wpsabi note on vector arguments is moot (the vectors stay inside always-inline helpers)
# and a #pragma cannot silence it for the included kernels: off for the kernel sources.
set(_psabi "-Wno-psabi")
set_source_files_properties(fast_kernels_scalar.cc PROPERTIES COMPILE_OPTIONS "${_psabi}")
if(NOT TERRANAV_SIMD_SCALAR_ONLY AND CMAKE_SYSTEM_PROCESSOR MATCHES "^(x86_64|AMD64|amd64|x64)$")
  list(APPEND _stereo_kernel_sources x86/fast_kernels_avx2.cc x86/fast_kernels_avx512.cc)
  set_source_files_properties(x86/fast_kernels_avx2.cc PROPERTIES COMPILE_OPTIONS "-mavx2;-mpopcnt;${_psabi}")
  set_source_files_properties(x86/fast_kernels_avx512.cc PROPERTIES COMPILE_OPTIONS
    "-mavx512f;-mavx512bw;-mavx512vl;-mavx512dq;-mavx512vpopcntdq;-mavx2;-mpopcnt;-mprefer-vector-width=512;${_psabi}")
  set_source_files_properties(stereo_fast_simd.cc x86/fast_kernels_avx2.cc x86/fast_kernels_avx512.cc
    PROPERTIES COMPILE_DEFINITIONS TERRANAV_STEREO_X86_KERNELS=1)
endif()

terranav_add_module(stereo
  SOURCES census_cpu.cc census_fast.cc census_vk.cc cost_vk.cc sgm_vk.cc disparity_vk.cc stereo_matcher_vk.cc
          cost_cpu.cc sgm_cpu.cc disparity_cpu.cc stereo_fast_cpu.cc stereo_fast_simd.cc
          ${_stereo_kernel_sources} stereo_matcher.cc
          rectify.cc point_cloud.cc selftest.cc
  DEPS terranav_core terranav_gpu
  PRIVATE_DEPS terranav_shaders opencv_calib3d nlohmann_json::nlohmann_json)
target_include_directories(terranav_stereo PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
terranav_use_internal(terranav_stereo gpu)
