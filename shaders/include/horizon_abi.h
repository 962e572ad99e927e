// Push constants of the horizon-detection shaders (shaders/horizon/detect_*.comp). Include
// "abi.h", not this file. 8-bit images are packed 4 pixels per uint; strides are in elements of
// the buffer as the shader indexes it (bytes for 8-bit images, floats or uints otherwise).
TN_ABI_BEGIN

// detect_edges.comp: grey (bytes) -> edge flag per pixel (uint 0/1).
struct HorizonEdgePush {
  uint width;
  uint height;
  uint in_stride_bytes;
  uint out_stride;
  uint threshold;  // Sobel |gx| + |gy| of an edge pixel
  uint pad0;
  uint pad1;
  uint pad2;
};
TN_ABI_SIZE(HorizonEdgePush, 32)

// detect_box_h.comp: uint per pixel -> horizontal sum over 2r+1 clamped columns (uint);
// detect_box_v.comp: uint per pixel -> vertical sum over 2r+1 clamped rows, packed as bytes
// (4 pixels per invocation, out_stride in bytes, a multiple of 4).
struct HorizonBoxPush {
  uint width;
  uint height;
  uint in_stride;
  uint out_stride;
  uint radius;
  uint pad0;
  uint pad1;
  uint pad2;
};
TN_ABI_SIZE(HorizonBoxPush, 32)

// detect_llr.comp: grey and edge counts (bytes), table (float, v * 50 + count, v the grey level
// relative to the sky trend), row_base (int per row) -> llr float.
struct HorizonLlrPush {
  uint width;
  uint height;
  uint grey_stride_bytes;
  uint count_stride_bytes;
  uint out_stride;
  uint table_levels;  // 50 edge-count levels per grey value
  int trend_bx_q16;   // sky trend x slope (SkyTrend, 16.16 fixed point); row_base is a buffer
  uint pad0;
};
TN_ABI_SIZE(HorizonLlrPush, 32)

// detect_prefix.comp: llr (W x H floats) -> prefix (W x (H + 1) floats), one invocation per column.
struct HorizonPrefixPush {
  uint width;
  uint height;
  uint in_stride;
  uint out_stride;
};
TN_ABI_SIZE(HorizonPrefixPush, 16)

TN_ABI_END
