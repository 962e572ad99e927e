// Accuracy bookkeeping shared by the horizon accuracy tests. Every curve is compared in the
// library's convention (horizon_curve.h: pixel-centre float rows, pixel v is sky iff v < row);
// the truth is sub-pixel: per column, where the ground coverage of the matte crosses one half,
// interpolated linearly between the two pixel centres around the crossing (HalfCoverageRows). The
// summary per method over the columns of many views: mean signed error (positive: the detected
// boundary lies below the true one), mean absolute error, 95th percentile and share within 2 px.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/horizon/horizon_curve.h"

namespace terranav::horizon::testing {

// Per column, the sub-pixel truth in pixel-centre rows: the first row v whose ground coverage
// reaches 1/2; the crossing between the centres v - 1 and v, (v - 1) + (1/2 - c(v-1)) /
// (c(v) - c(v-1)); HorizonCurve::kNoSky when v = 0 (no sky), kNoGround when no row reaches 1/2.
// A binary matte (coverage 0 or 1) gives v - 1/2, the edge between the last sky and the first
// ground pixel.
inline std::vector<double> HalfCoverageRows(ImageView<const float> ground_coverage) {
  const double one = 1.0;
  std::vector<double> rows(ground_coverage.width(), HorizonCurve::kNoGround);
  for (int x = 0; x < ground_coverage.width(); ++x) {
    for (int y = 0; y < ground_coverage.height(); ++y) {
      const double c = ground_coverage(x, y) / one;
      if (c < 0.5) continue;
      if (y == 0) {
        rows[x] = HorizonCurve::kNoSky;
      } else {
        const double c0 = ground_coverage(x, y - 1) / one;
        rows[x] = (y - 1) + (0.5 - c0) / (c - c0);
      }
      break;
    }
  }
  return rows;
}
// The same for a binary sky mask (nonzero = sky): coverage 1 - [sky].
inline std::vector<double> HalfCoverageRowsOfSkyMask(ImageView<const uint8_t> sky_mask) {
  Image<float> ground(sky_mask.width(), sky_mask.height());
  for (int y = 0; y < sky_mask.height(); ++y) {
    for (int x = 0; x < sky_mask.width(); ++x) ground(x, y) = sky_mask(x, y) ? 0.0f : 1.0f;
  }
  return HalfCoverageRows(ground.view());
}

// A sentinel counts as the image edge it stands for (kNoSky: -0.5, kNoGround: height - 0.5), so
// that a missed column is scored by how far the truth is from that edge.
inline double ClampedRow(double row_px, int height) {
  return std::clamp(row_px, -0.5, height - 0.5);
}

// A baseline's first ground rows (detect_baselines.h) as a curve: the edge above each, r - 1/2.
inline std::vector<double> RowsFromFirstGround(const std::vector<int>& first_ground) {
  std::vector<double> rows(first_ground.size());
  for (size_t i = 0; i < rows.size(); ++i) rows[i] = first_ground[i] - 0.5;
  return rows;
}
inline std::vector<double> RowsOf(const HorizonCurve& curve) {
  return std::vector<double>(curve.row_px.begin(), curve.row_px.end());
}

struct ErrorStats {
  std::vector<double> errors;  // absolute
  double signed_sum = 0;
  // rows and truth in pixel-centre rows (sentinels allowed), one per column.
  void Add(const std::vector<double>& rows, const std::vector<double>& truth, int height) {
    for (size_t i = 0; i < truth.size(); ++i) {
      const double d = ClampedRow(rows[i], height) - ClampedRow(truth[i], height);
      errors.push_back(std::abs(d));
      signed_sum += d;
    }
  }
  double Bias() const { return errors.empty() ? 0 : signed_sum / errors.size(); }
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

// Absolute bounds on the detector's figures over one data set's test views.
struct AccuracyBounds {
  double max_mean_px, max_p95_px, min_within_2px, max_abs_bias_px;
};

inline void PrintRow(const std::string& set, const char* method, const ErrorStats& s) {
  std::printf("| %-40s | %-14s | %7.2f | %7.2f | %7.2f | %7.2f%% |\n", set.c_str(), method,
              s.Bias(), s.Mean(), s.Percentile(0.95), 100.0 * s.ShareWithin(2.0));
}
inline void PrintHeader() {
  std::printf("| %-40s | %-14s | %7s | %7s | %7s | %8s |\n", "data set", "method", "bias px",
              "mean px", "p95 px", "<=2 px");
  std::printf("|%s|%s|%s|%s|%s|%s|\n", std::string(42, '-').c_str(), std::string(16, '-').c_str(),
              std::string(9, '-').c_str(), std::string(9, '-').c_str(), std::string(9, '-').c_str(),
              std::string(10, '-').c_str());
}
inline void PrintSet(const std::string& set, const MethodStats& m) {
  PrintRow(set, "viterbi (ours)", m.viterbi);
  PrintRow(set, "max gradient", m.gradient);
  PrintRow(set, "otsu + region", m.otsu);
}

// The detector's figures within the bounds, and a lower mean error than both baselines.
inline void ExpectWithinBounds(const std::string& label, const MethodStats& m,
                               const AccuracyBounds& b) {
  EXPECT_LE(m.viterbi.Mean(), b.max_mean_px) << label;
  EXPECT_LE(m.viterbi.Percentile(0.95), b.max_p95_px) << label;
  EXPECT_GE(m.viterbi.ShareWithin(2), b.min_within_2px) << label;
  EXPECT_LE(std::abs(m.viterbi.Bias()), b.max_abs_bias_px) << label;
  EXPECT_LT(m.viterbi.Mean(), m.gradient.Mean()) << label;
  EXPECT_LT(m.viterbi.Mean(), m.otsu.Mean()) << label;
}

// The views of every accuracy test come in two sets of different seeds: `dev`, on which the
// detector's defaults were chosen, and `test`, held apart (README.md, "Horizon detection").
// TERRANAV_HORIZON_SET=dev|test picks one; otherwise each test binary runs its default
// (default_dev): the panorama and ray-cast tests the test set, the simulator test its
// development set as a regression guard (its test set still fails bounds, README.md says
// which).
inline bool DevSetRequested(bool default_dev = false) {
  const char* v = std::getenv("TERRANAV_HORIZON_SET");
  if (v == nullptr || std::string(v).empty()) return default_dev;
  return std::string(v) == "dev";
}

}  // namespace terranav::horizon::testing
