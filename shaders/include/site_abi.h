// Push constants and buffer records of the site module's vertical-line ray casting
// (shaders/site/raycast.comp). Include "abi.h", not this file.
TN_ABI_BEGIN

// One stereo pair as the shader sees it (binding 0, std430: 4-byte scalars only, so the C++ and
// GLSL layouts agree). The rectified left camera's point of site point P is
// q = camera_from_site * P + t: rows r0, r1, r2 and the translation, all rounded from the host's
// double geometry once.
struct RayCastPairGpu {
  float r00, r01, r02, t0;
  float r10, r11, r12, t1;
  float r20, r21, r22, t2;
  float f_px;
  float cx_left_px;
  float cx_right_px;
  float cy_px;
  float fb_px_m;       // f_px * baseline_m
  float d_offset_px;   // cx_left_px - cx_right_px
  int width;           // [px] both maps
  int height;
  uint left_offset;    // first float of the left map in binding 1
  uint right_offset;   // first float of the right map in binding 2
  uint has_right;      // 0: no right-visibility check
  int index;           // the pair's index in the caller's list (SiteDem::pair)
};
TN_ABI_SIZE(RayCastPairGpu, 96)

// Per-cell state carried between batches of pairs (binding 3): the inverse-variance sums over
// the pairs so far, in pair order, and the pair with the smallest sigma. Five scalars (std430
// array stride 20): the buffer of a 2000 x 2000 grid stays under maxStorageBufferRange.
struct RayCastAccumGpu {
  float sum_w;   // sum of 1 / sigma^2
  float sum_wh;  // sum of h / sigma^2
  float best_sigma_m;
  int best_pair;  // -1: none yet
  uint count;
};
TN_ABI_SIZE(RayCastAccumGpu, 20)

// The grid is cast in strips of whole rows (each strip's accumulators and bands are their own
// buffers, under maxStorageBufferRange and maxComputeWorkGroupCount); cells are indexed within
// the strip, (row - row0) * grid_width + col.
struct RayCastPush {
  uint grid_width;   // [cells]
  uint row0;         // the strip's first grid row
  uint strip_rows;   // rows of this strip
  uint num_pairs;    // pairs of this batch (binding 0 holds exactly these)
  uint first_batch;  // 1: the accumulators start empty (not read)
  uint last_batch;   // 1: write the DEM bands (binding 4: four planes of the strip's cells)
  uint pad0;
  uint pad1;
  float x0_m;        // centre of cell (0, 0) [m], DemGrid
  float y0_m;
  float posting_m;
  float reference_height_m;
  float height_min_m;
  float height_max_m;
  float step_px;
  float disparity_sigma_px;
  float max_jump_px;
  float max_lr_diff_px;
  float border_px;
  float pad2;
};
TN_ABI_SIZE(RayCastPush, 80)

TN_ABI_END
