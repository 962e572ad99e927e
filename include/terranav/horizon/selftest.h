// The horizon module's kernel self-tests (terranav/gpu/selftest.h): each Vulkan or fast CPU
// implementation against its CPU reference on generated data, as `terranav selftest` runs them.
#pragma once

#include <vector>

#include "terranav/gpu/selftest.h"

namespace terranav::horizon {

std::vector<gpu::SelftestCase> Selftests();

}  // namespace terranav::horizon
