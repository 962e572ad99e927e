// Accuracy bookkeeping shared by the horizon accuracy tests: absolute row errors of a method over
// the columns of many views, summarised as mean, 95th percentile and share within 2 px.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace terranav::horizon::testing {

struct ErrorStats {
  std::vector<double> errors;
  void Add(const std::vector<double>& rows, const std::vector<int>& truth) {
    for (size_t i = 0; i < truth.size(); ++i) errors.push_back(std::abs(rows[i] - truth[i]));
  }
  void Add(const std::vector<int>& rows, const std::vector<int>& truth) {
    for (size_t i = 0; i < truth.size(); ++i) errors.push_back(std::abs(rows[i] - truth[i]));
  }
  double Mean() const {
    double s = 0;
    for (double e : errors) s += e;
    return errors.empty() ? 0 : s / errors.size();
  }
  double Percentile(double p) const {
    if (errors.empty()) return 0;
    std::vector<double> e = errors;
    const size_t k = std::min(e.size() - 1, static_cast<size_t>(p * (e.size() - 1) + 0.5));
    std::nth_element(e.begin(), e.begin() + k, e.end());
    return e[k];
  }
  double ShareWithin(double px) const {
    size_t n = 0;
    for (double e : errors) n += e <= px ? 1 : 0;
    return errors.empty() ? 0 : static_cast<double>(n) / errors.size();
  }
};

struct MethodStats {
  ErrorStats viterbi, gradient, otsu;
};

inline void PrintRow(const std::string& set, const char* method, const ErrorStats& s) {
  std::printf("| %-34s | %-16s | %8.2f | %8.2f | %7.2f%% |\n", set.c_str(), method, s.Mean(),
              s.Percentile(0.95), 100.0 * s.ShareWithin(2.0));
}
inline void PrintHeader() {
  std::printf("| %-34s | %-16s | %8s | %8s | %8s |\n", "data set", "method", "mean px", "p95 px",
              "<=2 px");
  std::printf("|%s|%s|%s|%s|%s|\n", std::string(36, '-').c_str(), std::string(18, '-').c_str(),
              std::string(10, '-').c_str(), std::string(10, '-').c_str(),
              std::string(10, '-').c_str());
}
inline void PrintSet(const std::string& set, const MethodStats& m) {
  PrintRow(set, "viterbi (ours)", m.viterbi);
  PrintRow(set, "max gradient", m.gradient);
  PrintRow(set, "otsu + region", m.otsu);
}

}  // namespace terranav::horizon::testing
