// GLSL 4.50 sources of the heightfield renderer. OpenGL compiles GLSL in the driver at run time
// (unlike the Vulkan kernels, which are SPIR-V built at build time); the sources stay here.
#pragma once

namespace terranav::render::internal {

// Terrain: posts fetched from an R32F height texture; positions relative to the camera centre so
// that float precision is spent near the camera.
inline constexpr const char* kTerrainVertex = R"(#version 450 core
layout(location = 0) in ivec2 a_ij;
layout(location = 1) in float a_skirt;
uniform sampler2D u_height;
uniform ivec2 u_chunk0;
uniform int u_step;
uniform ivec2 u_size;
uniform vec3 u_chunk_rel;    // post u_chunk0 relative to the camera: (x - cam_x, y - cam_y, -cam_z)
uniform float u_posting;
uniform float u_skirt_m;
uniform float u_inv_2r;      // 1 / (2 R), 0 for a flat world
uniform vec2 u_curv_rel;     // curvature centre - cam xy
uniform mat4 u_clip_from_rel;
uniform vec3 u_cam_z_axis;   // camera z axis in world coordinates
out vec3 v_rel;
out vec2 v_colrow;
out float v_zcam;
void main() {
  ivec2 cr = min(u_chunk0 + a_ij * u_step, u_size - ivec2(1));
  float h = texelFetch(u_height, cr, 0).r;
  // Small offsets from a chunk corner computed in double on the CPU keep float precision on
  // wide terrains (10 km at 9 m).
  vec3 p = vec3(u_chunk_rel.x + float(cr.x - u_chunk0.x) * u_posting,
                u_chunk_rel.y - float(cr.y - u_chunk0.y) * u_posting, h + u_chunk_rel.z);
  vec2 dc = p.xy - u_curv_rel;
  p.z -= dot(dc, dc) * u_inv_2r + a_skirt * u_skirt_m;
  v_rel = p;
  v_colrow = vec2(cr);
  v_zcam = dot(u_cam_z_axis, p);
  gl_Position = u_clip_from_rel * vec4(p, 1.0);
}
)";

// The start of both fragment shaders (CompileShader takes it as the first source string): the
// version, cast shadows and aerial perspective, shared by the terrain and the meshes.
inline constexpr const char* kFragmentCommon = R"(#version 450 core
uniform float u_haze_inv_visibility;  // 1 / visibility [1/m]; 0: no haze
uniform float u_haze_radiance;        // the sky's radiance at the horizon
uniform int u_shadows;
uniform mat4 u_light_from_rel;
uniform float u_shadow_offset_m;
uniform sampler2DShadow u_shadow;
// Aerial perspective: range along the ray (v_rel is relative to the camera centre).
float Haze(float radiance, float range_m) {
  if (u_haze_inv_visibility <= 0.0) return radiance;
  float f = exp(-range_m * u_haze_inv_visibility);
  return radiance * f + u_haze_radiance * (1.0 - f);
}
// Sunlit share lit of a surface point rel (relative to the camera) with normal n, times the
// shadow map's visibility of the point moved off the surface by u_shadow_offset_m.
float Shadowed(float lit, vec3 rel, vec3 n) {
  if (u_shadows == 0 || lit <= 0.0) return lit;
  vec4 l = u_light_from_rel * vec4(rel + n * u_shadow_offset_m, 1.0);
  vec3 s = vec3(l.xy * 0.5 + 0.5, l.z);
  if (all(greaterThan(s.xy, vec2(0.0))) && all(lessThan(s.xy, vec2(1.0)))) {
    lit *= texture(u_shadow, s);
  }
  return lit;
}
)";

inline constexpr const char* kTerrainFragment = R"(
in vec3 v_rel;
in vec2 v_colrow;
in float v_zcam;
uniform sampler2D u_height;
uniform sampler2D u_albedo;
uniform ivec2 u_size;
uniform float u_posting;
uniform int u_has_albedo;
uniform float u_albedo_const;
uniform vec2 u_albedo_scale;  // texture coordinate = colrow * scale + offset
uniform vec2 u_albedo_offset;
uniform int u_has_hole;
uniform vec4 u_hole_rel;      // xmin, ymin, xmax, ymax relative to the camera
uniform int u_radiance;
uniform vec3 u_sun;
uniform float u_irradiance;
uniform float u_ambient;
layout(location = 0) out float o_radiance;
layout(location = 1) out float o_zcam;
void main() {
  if (u_has_hole != 0 && v_rel.x > u_hole_rel.x && v_rel.y > u_hole_rel.y &&
      v_rel.x < u_hole_rel.z && v_rel.y < u_hole_rel.w) {
    discard;
  }
  o_zcam = v_zcam;
  if (u_radiance == 0) { o_radiance = 0.0; return; }
  vec2 inv = 1.0 / vec2(u_size);
  vec2 t = (v_colrow + 0.5) * inv;
  float he = texture(u_height, t + vec2(inv.x, 0.0)).r;
  float hw = texture(u_height, t - vec2(inv.x, 0.0)).r;
  float hs = texture(u_height, t + vec2(0.0, inv.y)).r;
  float hn = texture(u_height, t - vec2(0.0, inv.y)).r;
  vec3 n = normalize(vec3(-(he - hw) / (2.0 * u_posting), -(hn - hs) / (2.0 * u_posting), 1.0));
  float albedo = u_has_albedo != 0 ? texture(u_albedo, v_colrow * u_albedo_scale + u_albedo_offset).r
                                   : u_albedo_const;
  float lit = max(dot(n, u_sun), 0.0);
  lit = Shadowed(lit, v_rel, n);
  o_radiance = Haze(albedo * (u_ambient + u_irradiance * lit), length(v_rel));
}
)";

// Meshes: one model matrix per object (world_from_object with the camera centre subtracted).
inline constexpr const char* kMeshVertex = R"(#version 450 core
layout(location = 0) in vec3 a_pos;
uniform mat4 u_rel_from_object;
uniform mat4 u_clip_from_rel;
uniform vec3 u_cam_z_axis;
out vec3 v_rel;
out float v_zcam;
void main() {
  vec4 p = u_rel_from_object * vec4(a_pos, 1.0);
  v_rel = p.xyz;
  v_zcam = dot(u_cam_z_axis, p.xyz);
  gl_Position = u_clip_from_rel * p;
}
)";

inline constexpr const char* kMeshFragment = R"(
in vec3 v_rel;
in float v_zcam;
uniform float u_albedo_const;
uniform int u_radiance;
uniform vec3 u_sun;
uniform float u_irradiance;
uniform float u_ambient;
layout(location = 0) out float o_radiance;
layout(location = 1) out float o_zcam;
void main() {
  o_zcam = v_zcam;
  if (u_radiance == 0) { o_radiance = 0.0; return; }
  vec3 n = normalize(cross(dFdx(v_rel), dFdy(v_rel)));
  if (dot(n, v_rel) > 0.0) n = -n;
  float lit = max(dot(n, u_sun), 0.0);
  lit = Shadowed(lit, v_rel, n);
  o_radiance = Haze(u_albedo_const * (u_ambient + u_irradiance * lit), length(v_rel));
}
)";

}  // namespace terranav::render::internal
