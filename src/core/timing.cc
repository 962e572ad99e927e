#include "terranav/core/timing.h"

#include <cstdio>

namespace terranav {

void TimingReport::Add(const std::string& stage, double ms) {
  for (StageTiming& s : stages_) {
    if (s.stage == stage) {
      s.ms += ms;
      return;
    }
  }
  stages_.push_back({stage, ms});
}

double TimingReport::Get(const std::string& stage) const {
  for (const StageTiming& s : stages_) {
    if (s.stage == stage) return s.ms;
  }
  return 0.0;
}

double TimingReport::TotalMs() const {
  double total = 0.0;
  for (const StageTiming& s : stages_) total += s.ms;
  return total;
}

std::string TimingReport::ToString() const {
  std::string out;
  char buf[64];
  for (const StageTiming& s : stages_) {
    std::snprintf(buf, sizeof(buf), "%.2f ms", s.ms);
    out += s.stage + " " + buf + ", ";
  }
  std::snprintf(buf, sizeof(buf), "total %.2f ms", TotalMs());
  return out + buf;
}

}  // namespace terranav
