#include "bench_common.h"

#include <fstream>
#include <mutex>
#include <sstream>

namespace terranav::bench {

std::shared_ptr<gpu::Context> BenchContext() {
  static std::once_flag once;
  static std::shared_ptr<gpu::Context> ctx;
  std::call_once(once, [] {
    gpu::ContextOptions o;
    o.validation = 0;
    ctx = gpu::Context::TryCreate(o);
  });
  return ctx;
}

std::string DeviceLabel(bool vulkan) {
  if (vulkan) {
    auto ctx = BenchContext();
    return ctx ? ctx->info().name : "no vulkan device";
  }
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("model name", 0) == 0) return "cpu: " + line.substr(line.find(':') + 2);
  }
  return "cpu";
}

double PeakRssMiB() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) {
      std::istringstream ss(line.substr(6));
      double kb = 0;
      ss >> kb;
      return kb / 1024.0;
    }
  }
  return 0;
}

}  // namespace terranav::bench
