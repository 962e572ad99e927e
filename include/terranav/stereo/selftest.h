// The stereo module's kernel self-tests (terranav/gpu/selftest.h): each Vulkan or fast CPU
// implementation against its CPU reference on generated data, as `terranav selftest` runs them.
#pragma once

#include <vector>

#include "terranav/gpu/selftest.h"

namespace terranav::stereo {

std::vector<gpu::SelftestCase> Selftests();

}  // namespace terranav::stereo
