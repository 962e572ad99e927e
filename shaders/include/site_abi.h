// Push constants and buffer records of the site module's vertical-line ray casting
// (shaders/site/raycast.comp). Include "abi.h", not this file. The fields are the host's
// per-pair and per-call constants of the stage contract (src/site/internal/raycast_stages.h:
// PairConstants, CastParams), rounded to float once on the host.
TN_ABI_BEGIN

// One stereo pair (binding 0, std430: 4-byte scalars only, so the C++ and GLSL layouts agree):
// PairConstants field by field, then where its maps lie in bindings 2 and 3.
struct RayCastPairGpu {
  float r0, r1, r2, r3, r4, r5, r6, r7, r8;  // rect_left_from_site rotation, row-major
  float t0, t1, t2;                          // its translation [m]
  float f_px;
  float cx_px;
  float cy_px;
  float fb_px_m;  // f_px * baseline_m
  float dcx_px;   // cx_left_px - cx_right_px
  float cam_z_m;  // site z of the rectified left camera centre
  int width;      // [px] both maps
  int height;
  int has_right;  // 1: the right map is checked (contract step 7e)
  int col0;       // first-choice cell box [col0, col1) x [row0, row1) (PairConstants)
  int col1;
  int row0;
  int row1;
  int fcol0;  // line cell box [fcol0, fcol1) x [frow0, frow1) (PairConstants)
  int fcol1;
  int frow0;
  int frow1;
  uint left_offset;   // first float of the left map in binding 2
  uint right_offset;  // first float of the right map in binding 3
  int index;          // the pair's index in the caller's list (SiteDem::pair)
};
TN_ABI_SIZE(RayCastPairGpu, 128)

// Per-cell state carried between batches of pairs (binding 4): the contract's CellAccumulator
// (step 9) over the pairs so far, in pair index order, and how many first-choice pairs gave a
// height (a cell with none goes on to the second-choice pass). Six scalars (std430 stride 24).
struct RayCastAccumGpu {
  float sw;          // sum of 1 / sigma^2
  float swh;         // sum of height / sigma^2
  float best_sigma;  // smallest sigma so far
  int best_pair;     // its pair index; -1: none yet
  int count;
  int first_count;  // count after the first-choice pass
};
TN_ABI_SIZE(RayCastAccumGpu, 24)

// The grid is cast in strips of whole rows; each strip's accumulators and bands are their own
// buffers (under maxStorageBufferRange), its rows under maxComputeWorkGroupCount. Cells are
// indexed within the strip: (row - row0) * grid_width + col.
struct RayCastPush {
  uint grid_width;   // [cells]
  uint grid_height;  // [cells] (binding 1 holds grid_width x, then grid_height y coordinates)
  uint row0;         // the strip's first grid row
  uint strip_rows;   // rows of this strip
  uint num_pairs;    // pairs of this batch (binding 0 holds exactly these)
  uint first_batch;  // 1: the accumulators start empty (binding 4 is not read)
  uint last_batch;   // 1: write the DEM bands (binding 5: four planes of the strip's cells)
  // Contract steps 2 and 9: 1 first-choice candidates only (every batch in turn), 2 the other
  // pairs for cells no first-choice pair saw (every batch again), 3 both (all pairs resident).
  uint pass;
  // The contract's constants kMinDepthM and kMinSigmaM, from the C++ ones (a GLSL literal would
  // round through double and might land on another float).
  float min_depth_m;
  float min_sigma_m;
  // CastParams
  float ref_z_m;
  float z_min_m;
  float z_max_m;
  float step_px;
  float sigma_px;
  float max_jump_px;
  float max_lr_diff_px;
  float border_px;
  uint second_choice;  // CastParams::second_choice: 1 the second-choice pairs are tried
};
TN_ABI_SIZE(RayCastPush, 76)

TN_ABI_END
