# render: EGL + OpenGL 4.5 core offscreen rasterisation (simulator, raster horizon). The only
# module with EGL/GL calls.
terranav_add_module(render
  SOURCES egl_context.cc heightfield_renderer.cc
  DEPS terranav_core
  PRIVATE_DEPS OpenGL::OpenGL OpenGL::EGL)
