// Semi-global matching, one path direction, with subgroup operations (subgroupMin and
// subgroupShuffle replace the shared-memory exchange where a workgroup is one subgroup; chosen
// when the device supports subgroup arithmetic and shuffles in compute). CPU reference:
// ref::AggregateSgm (src/stereo/sgm_cpu.cc), stages.h item 3. Parity class: bit-exact
// (tests/testing/tolerances.h, kSgmExact). Otherwise identical to sgm.comp (sgm_body.glsl).
#version 450
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_arithmetic : require
#extension GL_KHR_shader_subgroup_shuffle : require
#define TN_SGM_SUBGROUP_OPS 1
#include "sgm_body.glsl"
