# Horizon module: detection in rover images (detect_*, features_*, viterbi_*, baselines_*).
# Horizon rendering adds its render_* files to the list below.
set(TERRANAV_HORIZON_SOURCES
  features_cpu.cc
  viterbi_cpu.cc
  detect_model.cc
  detect_cpu.cc
  detect_vk.cc
  detect.cc
  detect_io.cc
  horizon_curve.cc
  baselines_cpu.cc
  panorama.cc
  poses_csv.cc
  selftest.cc
  render.cc
  render_cpu.cc
  render_camera.cc
  render_vk.cc
)
# The raster horizon method (render_raster.h) draws through the EGL renderer (module render).
if(TERRANAV_WITH_EGL)
  list(APPEND TERRANAV_HORIZON_SOURCES render_raster.cc)
endif()
terranav_add_module(horizon
  SOURCES ${TERRANAV_HORIZON_SOURCES}
  DEPS terranav_core terranav_gpu terranav_terrain
  PRIVATE_DEPS terranav_shaders)
target_include_directories(terranav_horizon PRIVATE ${PROJECT_SOURCE_DIR}/shaders/include)
terranav_use_internal(terranav_horizon gpu)
if(TERRANAV_WITH_EGL)
  target_link_libraries(terranav_horizon PUBLIC terranav_render)
  target_compile_definitions(terranav_horizon PUBLIC TERRANAV_HORIZON_RASTER=1)
endif()
