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

TN_ABI_END
