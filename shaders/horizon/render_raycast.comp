// Horizon ray casting through the GPU tile atlas with maximum-mipmap skipping.
// CPU reference: internal::ref::MarchRays (src/horizon/render_cpu.cc), contract in
// src/horizon/internal/render_stages.h. Parity class: kHorizonParityRad (tests/testing/
// tolerances.h): float here, double there, same samples, same skipping rule.
// One invocation per ray: x = azimuth index, y = observer.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "abi.h"

layout(local_size_x_id = 0, local_size_y_id = 1, local_size_z_id = 2) in;

layout(std430, set = 0, binding = 0) readonly buffer Heights { float heights[]; };
layout(std430, set = 0, binding = 1) readonly buffer Mips { float mips[]; };
layout(std430, set = 0, binding = 2) readonly buffer Table { int slot_of[]; };
layout(std430, set = 0, binding = 3) readonly buffer Levels { TerrainLevelGpu levels[]; };
layout(std430, set = 0, binding = 4) readonly buffer Bands { MarchBandGpu bands[]; };
layout(std430, set = 0, binding = 5) readonly buffer Samples { vec4 samples[]; };  // t, cos, 1 - cos, sin or t
layout(std430, set = 0, binding = 6) readonly buffer SampleBand { int band_of[]; };
// Per observer: (i, f_m, j, g_m) with x - x0 = i * s0 + f_m, y0 - y = j * s0 + g_m (i, j whole
// level-0 posts, exact in float), then (z0, 0, 0, 0): positions relative to the observer stay
// exact to float precision of the short offsets, not of the map coordinates.
layout(std430, set = 0, binding = 7) readonly buffer Observers { vec4 observers[]; };
layout(std430, set = 0, binding = 8) readonly buffer Rays { vec2 dirs[]; };  // sin, cos of the azimuth
layout(std430, set = 0, binding = 9) writeonly buffer Result { vec2 result[]; };  // elevation, distance
layout(push_constant) uniform Push { HorizonRayPush p; };

const float kInf = 1.0 / 0.0;

// Contract step 2: first level >= `level` with a resident tile and four valid posts. (oi, oj)
// observer post, (du, dv) metres east / south of it plus the ray offset.
// Returns 0 ok, 1 no data, 2 outside every level.
// h is returned relative to the eye (z0 subtracted from each post first: near the observer the
// angle is a small difference of two large heights, which float keeps only this way).
int SampleHeight(int level, vec2 opost, float du, float dv, float z0, out float h, out int hit_level, out int hit_slot,
                 out int hi, out int hj) {
  bool inside_any = false;
  const int n = int(p.tile_size) + 1;
  const int mask = int(p.tile_size) - 1;
  for (int l = level; l < int(p.num_levels); ++l) {
    const TerrainLevelGpu lv = levels[l];
    // Whole posts and the short remainder apart: a float post index near 300 would keep only
    // 3e-5 posts, which a steep slope next to the observer turns into 1e-5 rad.
    const vec2 scaled = opost * exp2(-float(l));
    const vec2 whole = floor(scaled);
    const vec2 u = (scaled - whole) + vec2(du, dv) * lv.inv_spacing;
    const vec2 fu = floor(u);
    const float fx = whole.x + u.x, fy = whole.y + u.y;
    if (!(fx >= 0.0 && fy >= 0.0 && fx < float(lv.width - 1) && fy < float(lv.height - 1))) continue;
    inside_any = true;
    const int i = int(whole.x + fu.x), j = int(whole.y + fu.y);
    const int slot = slot_of[lv.table_offset + (j >> p.tile_shift) * lv.tiles_x + (i >> p.tile_shift)];
    if (slot < 0) continue;
    const uint base = uint(slot) * p.slot_heights + uint((j & mask) * n + (i & mask));
    const float h00 = heights[base] - z0, h10 = heights[base + 1u] - z0;
    const float h01 = heights[base + uint(n)] - z0, h11 = heights[base + uint(n) + 1u] - z0;
    const float ax = u.x - fu.x, ay = u.y - fu.y;
    precise float v = (1.0 - ay) * ((1.0 - ax) * h00 + ax * h10) + ay * ((1.0 - ax) * h01 + ax * h11);
    if (isnan(v)) continue;
    h = v;
    hit_level = l;
    hit_slot = slot;
    hi = i;
    hj = j;
    return 0;
  }
  return inside_any ? 1 : 2;
}

// Metres from the observer to post coordinate `post` of level l (east or south).
float RelMetres(float post, float opost, float ofrac, int l) {
  return (post - opost * exp2(-float(l))) * levels[l].spacing_m - ofrac;
}

float RequiredHeight(float best, float z0, float ta, float tb) {
  const float r = p.radius_m;
  if (r <= 0.0) return best >= 0.0 ? z0 + best * ta : z0 + best * tb;
  const float phi = clamp(-atan(best), ta / r, tb / r);
  const float sn = sin(phi), sh = sin(0.5 * phi);
  const float den = cos(phi) - best * sn;
  if (den <= 0.0) return kInf;
  return (z0 + r * (2.0 * sh * sh + best * sn)) / den;
}

// First sample of `band` after s with t > t_exit (the band's end at most).
int NextSampleAfter(MarchBandGpu band, int s, float t_exit) {
  const int band_end = band.first + band.count;
  const int k = int(floor((t_exit - band.start_m) / band.step_m)) + 1;
  int next = clamp(band.first + (k - band.k0), s + 1, band_end);
  while (next < band_end && samples[next].x <= t_exit) ++next;
  while (next > s + 1 && samples[next - 1].x > t_exit) --next;
  return next;
}

uint MipOffset(int m) {
  // Floats before mip m in a slot: sum over k < m of (T >> k)^2.
  uint off = 0u;
  for (int k = 0; k < m; ++k) {
    const uint c = p.tile_size >> uint(k);
    off += c * c;
  }
  return off;
}

void main() {
  const uint a = gl_GlobalInvocationID.x;
  const uint o = gl_GlobalInvocationID.y;
  if (a >= p.rays_per_observer || o >= p.num_observers) return;
  const vec4 ob = observers[2u * o];
  const vec2 opost = vec2(ob.x, ob.z);
  const vec2 dir = dirs[o * p.rays_per_observer + a];
  const float sa = dir.x, ca = dir.y;
  const float z0 = observers[2u * o + 1u].x;
  const float r = p.radius_m;
  float best = -kInf, best_t = 0.0;
  bool have = false;
  const int ts = int(p.tile_size);
  int start_mip = 0;
  int s = 0;
  while (s < int(p.num_samples)) {
    const vec4 smp = samples[s];
    const float t = smp.x;
    const MarchBandGpu band = bands[band_of[s]];
    const float du = ob.y + t * sa;  // metres east of the observer's post
    const float dv = ob.w - t * ca;  // metres south of it
    float h;
    int hl, hs, hi, hj;
    const int st = SampleHeight(band.level, opost, du, dv, z0, h, hl, hs, hi, hj);
    if (st == 2) break;
    if (st == 1) {
      ++s;
      continue;
    }
    // Footprint of the band level's tile where it and every level down to the hit's are absent
    // (contract 1b and 4), in metres east / south of the observer.
    bool absent = hl > band.level;
    float fx0 = -kInf, fx1 = kInf, fy0 = -kInf, fy1 = kInf;
    for (int l = band.level; l < hl && absent; ++l) {
      const TerrainLevelGpu lv = levels[l];
      const float scale = exp2(-float(l));
      const float gx = opost.x * scale + du * lv.inv_spacing, gy = opost.y * scale + dv * lv.inv_spacing;
      if (!(gx >= 0.0 && gy >= 0.0 && gx < float(lv.width - 1) && gy < float(lv.height - 1))) {
        absent = false;
        break;
      }
      const int ti = int(gx) >> p.tile_shift, tj = int(gy) >> p.tile_shift;
      if (slot_of[lv.table_offset + tj * lv.tiles_x + ti] >= 0) {
        absent = false;
        break;
      }
      if (l == band.level) {
        fx0 = RelMetres(float(ti * ts), opost.x, ob.y, l);
        fx1 = RelMetres(float((ti + 1) * ts), opost.x, ob.y, l);
        fy0 = RelMetres(float(tj * ts), opost.y, ob.w, l);
        fy1 = RelMetres(float((tj + 1) * ts), opost.y, ob.w, l);
      }
    }
    if (absent && p.coarsen != 0u) {
      const int stride = 1 << (hl - band.level);
      const int k = s - band.first + band.k0;
      if (k % stride != 0) {  // not evaluated; the next sample is decided on its own (1b)
        ++s;
        continue;
      }
    }
    if (p.skipping != 0u && have) {
      const bool allowed = hl == band.level || absent;
      if (allowed) {
        const int ci = hi & (ts - 1), cj = hj & (ts - 1);
        const int ti0 = hi - ci, tj0 = hj - cj;
        bool skipped = false;
        for (int m = min(start_mip, int(p.tile_shift)); m >= 0; --m) {
          const int cells = ts >> m;
          const int bi = ci >> m, bj = cj >> m;
          const float mx = mips[uint(hs) * p.slot_mips + MipOffset(m) + uint(bj * cells + bi)];
          const float bx0 = max(fx0, RelMetres(float(ti0 + (bi << m)), opost.x, ob.y, hl));
          const float bx1 = min(fx1, RelMetres(float(ti0 + ((bi + 1) << m)), opost.x, ob.y, hl));
          const float by0 = max(fy0, RelMetres(float(tj0 + (bj << m)), opost.y, ob.w, hl));
          const float by1 = min(fy1, RelMetres(float(tj0 + ((bj + 1) << m)), opost.y, ob.w, hl));
          const float tx_exit = sa > 0.0 ? bx1 / sa : sa < 0.0 ? bx0 / sa : kInf;
          const float ty_exit = ca > 0.0 ? -by0 / ca : ca < 0.0 ? -by1 / ca : kInf;
          const float t_exit = max(t, min(min(tx_exit, ty_exit), band.end_m));
          if (mx < RequiredHeight(best, z0, t, t_exit) - p.skip_margin_m) {
            s = NextSampleAfter(band, s, t_exit);
            start_mip = m + 1;
            skipped = true;
            break;
          }
        }
        if (skipped) continue;
        start_mip = 0;
      }
    }
    precise float num, den;
    if (r > 0.0) {
      num = h * smp.y - (r + z0) * smp.z;
      den = smp.w + (h + z0) * (smp.w / r);
    } else {
      num = h;
      den = t;
    }
    const float ratio = num / den;
    if (!have || ratio > best) {
      best = ratio;
      best_t = t;
      have = true;
    }
    ++s;
  }
  const float nan_v = uintBitsToFloat(0x7fc00000u);
  result[o * p.rays_per_observer + a] = have ? vec2(atan(best), best_t) : vec2(nan_v, nan_v);
}
