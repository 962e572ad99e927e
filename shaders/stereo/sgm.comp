// Semi-global matching, one path direction (Hirschmueller 2008). CPU reference: ref::AggregateSgm
// (src/stereo/sgm_cpu.cc), stages.h item 3. Parity class: bit-exact (tests/testing/tolerances.h,
// kSgmExact): integer costs and penalties, integer min/plus only.
//
// One path line per row of the workgroup (gl_LocalInvocationID.y); the line's disparities are
// spread over gl_WorkGroupSize.x invocations, DPT consecutive disparities each (spec constant 3,
// a multiple of 4, so every invocation owns whole words of C and S; at most
// vk::kMaxDisparitiesPerThread = 64, src/stereo/internal/stages_vk.h). Per step the previous L
// values at the invocation's edges and its minimum go through double-buffered shared memory:
// one barrier per step suffices, since a buffer is rewritten only two steps later, after every
// invocation passed the barrier in between. Where the workgroup is one subgroup (the default
// shape: one line of subgroup-size invocations) a subgroup barrier does; with one invocation per
// line there is nothing to exchange. The loop runs the longest line of the workgroup (barriers
// stay uniform); lines that ended idle.
//
// Strips: the line's predecessor of the strip's first row lies in the neighbouring strip; its L
// values come from carry_in (written by the previous strip through carry_out), so a strip chain
// reproduces the whole-image recursion exactly. Padding disparities (d >= D) hold kBig, which
// never wins a minimum.
#version 450
#extension GL_GOOGLE_include_directive : require
#include "sgm_body.glsl"
