// Factories of the StereoMatcher implementations, chosen by StereoMatcher::Create
// (stereo_matcher.cc). Each is defined next to its class.
#pragma once

#include <memory>

#include "stereo/internal/stages_fast.h"
#include "terranav/core/backend.h"
#include "terranav/stereo/census.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::stereo {

// The plain reference loops of stages_cpu.h (stereo_matcher.cc).
std::unique_ptr<StereoMatcher> CreateStereoMatcherCpuReference(const StereoMatcherOptions& options);
// The fast CPU path: threads over rows/columns, vectorised loops, row blocks (stereo_fast_cpu.cc),
// at fast::DefaultSimdLevel() (TERRANAV_SIMD, else the widest available), or at a given level
// (InvalidArgument where it is not available; parity tests run every level).
std::unique_ptr<StereoMatcher> CreateStereoMatcherCpuFast(const StereoMatcherOptions& options);
std::unique_ptr<StereoMatcher> CreateStereoMatcherCpuFast(const StereoMatcherOptions& options,
                                                          fast::SimdLevel level);
// The census window of a census cost, for every implementation (k9x7 for kNcc, which has none).
CensusWindow CensusWindowOf(MatchingCost cost);
// Vulkan (stereo_matcher_vk.cc).
std::unique_ptr<StereoMatcher> CreateStereoMatcherVk(const StereoMatcherOptions& options,
                                                     std::shared_ptr<gpu::Context> context,
                                                     const VulkanTuning& tuning);

}  // namespace terranav::stereo
