// Push constants and buffer records of the horizon ray-casting shader
// (shaders/horizon/render_raycast.comp). Include "abi.h", not this file.
TN_ABI_BEGIN

// One level of the pyramid as the shader sees it (binding 3, std430: eight 4-byte scalars).
struct TerrainLevelGpu {
  float spacing_m;
  float inv_spacing;
  int width;  // [posts]
  int height;
  int tiles_x;
  int tiles_y;
  int table_offset;  // first entry of this level in the indirection table (binding 2)
  int pad0;
};
TN_ABI_SIZE(TerrainLevelGpu, 32)

// One band of the march table (binding 4).
struct MarchBandGpu {
  int level;
  float start_m;
  float end_m;
  float step_m;
  int first;  // first sample index
  int count;
  int k0;
  int pad0;
};
TN_ABI_SIZE(MarchBandGpu, 32)

struct HorizonRayPush {
  uint rays_per_observer;
  uint num_observers;
  uint num_samples;
  uint num_levels;
  uint tile_size;
  uint tile_shift;
  uint slot_heights;  // floats per atlas slot of heights, (tile_size + 1)^2
  uint slot_mips;     // floats per atlas slot of max mips, sum over m of (tile_size >> m)^2
  float radius_m;     // 0: flat
  float skip_margin_m;
  uint skipping;  // 0: evaluate every sample
  uint coarsen;   // contract 1b: coarse data at its own step (0 with a fixed step)
};
TN_ABI_SIZE(HorizonRayPush, 48)

TN_ABI_END
