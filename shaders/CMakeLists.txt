# Every compute shader, by module. Add new shaders here (no file(GLOB)).
terranav_add_shaders(SOURCES
    gpu/add_u32.comp
    stereo/census.comp
)
