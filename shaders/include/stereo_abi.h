// Push constants of the stereo shaders (shaders/stereo/). Include "abi.h", not this file.
TN_ABI_BEGIN

// census.comp: 8-bit image (4 pixels per uint, row stride in bytes) -> 64-bit codes as uvec2
// (low word first), row stride in codes.
struct CensusPush {
  uint width;
  uint height;
  uint in_stride_bytes;
  uint out_stride;
  uint window_w;
  uint window_h;
  uint pad0;
  uint pad1;
};
TN_ABI_SIZE(CensusPush, 32)

// cost_census.comp: census codes (uvec2 per pixel) of left and right -> matching cost strip,
// uint8 C[(yl * width + x) * dp + d] (4 per uint), rows y0 .. y0 + rows - 1 of the image.
struct CostCensusPush {
  uint width;
  uint rows;
  uint y0;
  uint codes_stride;  // [codes] per row, both images
  uint num_disparities;
  uint dp;  // padded disparity count (multiple of 4) of the strip layout
  int min_disparity;
  uint max_cost;  // the window's bit count, the cost where x - disparity leaves the image
};
TN_ABI_SIZE(CostCensusPush, 32)

// cost_ncc.comp: left and right 8-bit images -> NCC cost strip (same layout as census).
struct CostNccPush {
  uint width;
  uint height;
  uint rows;
  uint y0;
  uint left_stride_bytes;
  uint right_stride_bytes;
  uint num_disparities;
  uint dp;
  int min_disparity;
  uint radius;
  uint pad0;
  uint pad1;
};
TN_ABI_SIZE(CostNccPush, 48)

// ncc_stats.comp: per-pixel window sums of an 8-bit image (sum, sum of squares) as uvec2.
struct NccStatsPush {
  uint width;
  uint height;
  uint stride_bytes;
  uint radius;
};
TN_ABI_SIZE(NccStatsPush, 16)

// sgm.comp: one path direction (dx, dy) over a strip of the cost volume; S (uint16, 2 per uint)
// written (sum_mode 1), accumulated (2) or untouched (0); path state carried across strips.
struct SgmPush {
  uint width;
  uint height;
  uint y0;
  uint rows;
  uint num_disparities;
  uint dp;
  int dx;
  int dy;
  uint p1;
  uint p2;
  uint edge_adaptive;
  uint image_stride_bytes;
  uint has_carry_in;  // the line's predecessor row (outside this strip) is in carry_in
  uint write_carry_out;
  uint sum_mode;
  uint pad0;
};
TN_ABI_SIZE(SgmPush, 64)

// wta.comp: S strip -> rows y0 .. y0 + rows - 1 of the left and right q4 maps (int16, 2 per
// uint, even strides).
struct WtaPush {
  uint width;
  uint rows;
  uint y0;
  uint num_disparities;
  uint dp;
  int min_disparity;
  uint uniqueness_ratio;
  uint disp_stride;  // [int16] per row, even
  uint subpixel;
  uint pad0;
  uint pad1;
  uint pad2;
};
TN_ABI_SIZE(WtaPush, 48)

// median3x3.comp: q4 map -> q4 map (int16, 2 per uint, even strides).
struct MedianPush {
  uint width;
  uint height;
  uint in_stride;
  uint out_stride;
};
TN_ABI_SIZE(MedianPush, 16)

// lr_check.comp: left and right q4 maps -> checked left map (int16, 2 per uint, even strides).
struct LrCheckPush {
  uint width;
  uint height;
  uint left_stride;
  uint right_stride;
  uint out_stride;
  uint max_diff_q4;
  uint pad0;
  uint pad1;
};
TN_ABI_SIZE(LrCheckPush, 32)

TN_ABI_END
