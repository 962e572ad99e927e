// Helpers shared by the compute shaders.
#ifndef TERRANAV_COMMON_GLSL_
#define TERRANAV_COMMON_GLSL_

// Byte i of a buffer of uints holding 8-bit pixels (little-endian packing, as on the host).
#define TN_LOAD_U8(buf, i) ((buf[(i) >> 2] >> (((i) & 3u) * 8u)) & 0xffu)

#endif
