// Kernel self-tests, as `terranav selftest` runs them: each case runs one implementation (Vulkan
// on the current device, or the fast CPU path) against its CPU reference on generated data. Each
// module with kernels exposes its cases (stereo/selftest.h, horizon/selftest.h), so that the CLI
// needs none of their internal stages.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "terranav/core/backend.h"
#include "terranav/gpu/context.h"

namespace terranav::gpu {

struct SelftestOutcome {
  bool pass = false;
  std::string detail;       // e.g. "0 of 307200 codes differ"
  double reference_ms = 0;  // CPU reference wall time
  double tested_ms = 0;     // the implementation under test (GPU: wall time incl. transfers)
};

struct SelftestCase {
  std::string name;
  // backend is kVulkan (ctx non-null) or kCpu.
  std::function<SelftestOutcome(Backend backend, const std::shared_ptr<Context>& ctx)> run;
  bool vulkan_only = false;  // no separate fast CPU path: nothing to check with --backend cpu
};

}  // namespace terranav::gpu
