terranav_add_test(render_heightfield_test SOURCES heightfield_renderer_test.cc
                  DEPS terranav_render LABELS unit accuracy)
