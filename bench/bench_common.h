// Shared by the benchmark binaries: device labels and the process's peak memory.
#pragma once

#include <benchmark/benchmark.h>

#include <memory>
#include <string>

#include "terranav/gpu/context.h"

namespace terranav::bench {

// The Vulkan context of the benchmark process (no validation), or null.
std::shared_ptr<gpu::Context> BenchContext();
// "llvmpipe (LLVM 15.0.6, 256 bits)" or "cpu: <model name>".
std::string DeviceLabel(bool vulkan);
// Peak resident set size of the process so far [MiB] (VmHWM).
double PeakRssMiB();

}  // namespace terranav::bench
