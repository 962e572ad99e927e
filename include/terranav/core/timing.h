// Per-stage timings of one call of an algorithm, in milliseconds (wall clock on the CPU, GPU
// timestamps on Vulkan). Stages keep the order in which they were first recorded.
#pragma once

#include <chrono>
#include <string>
#include <vector>

namespace terranav {

struct StageTiming {
  std::string stage;
  double ms = 0.0;
};

class TimingReport {
 public:
  void Clear() { stages_.clear(); }
  // Adds ms to stage (accumulates when the stage repeats, e.g. per strip).
  void Add(const std::string& stage, double ms);
  double Get(const std::string& stage) const;  // 0 if absent
  double TotalMs() const;
  const std::vector<StageTiming>& stages() const { return stages_; }
  std::string ToString() const;  // "census 1.20 ms, cost 3.40 ms, total 4.60 ms"

 private:
  std::vector<StageTiming> stages_;
};

// Adds the wall time of its scope to report[stage] on destruction.
class ScopedStageTimer {
 public:
  ScopedStageTimer(TimingReport& report, std::string stage)
      : report_(report), stage_(std::move(stage)), start_(std::chrono::steady_clock::now()) {}
  ~ScopedStageTimer() {
    const auto end = std::chrono::steady_clock::now();
    report_.Add(stage_, std::chrono::duration<double, std::milli>(end - start_).count());
  }
  ScopedStageTimer(const ScopedStageTimer&) = delete;
  ScopedStageTimer& operator=(const ScopedStageTimer&) = delete;

 private:
  TimingReport& report_;
  std::string stage_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace terranav
