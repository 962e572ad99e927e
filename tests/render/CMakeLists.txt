terranav_add_test(render_heightfield_test SOURCES heightfield_renderer_test.cc
                  DEPS terranav_render LABELS unit accuracy)
terranav_add_test(require_egl_test SOURCES require_egl_test.cc DEPS terranav_core LABELS unit)
add_dependencies(require_egl_test render_heightfield_test)
target_compile_definitions(require_egl_test PRIVATE TERRANAV_EGL_BINARY="$<TARGET_FILE:render_heightfield_test>")
