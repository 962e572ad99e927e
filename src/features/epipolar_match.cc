// NCC matching in the nominal rig's epipolar band, mutual best matches (features/epipolar_match.h).
#include "terranav/features/epipolar_match.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "terranav/core/error.h"

namespace terranav::features {
namespace {

// A zero-mean, unit-norm window around the rounded corner position; empty when it does not fit
// or is flat (its NCC is undefined).
std::vector<float> Patch(ImageView<const uint8_t> image, const Eigen::Vector2d& px, int half) {
  const int cx = static_cast<int>(std::lround(px.x())), cy = static_cast<int>(std::lround(px.y()));
  if (cx - half < 0 || cy - half < 0 || cx + half >= image.width() || cy + half >= image.height())
    return {};
  std::vector<float> p;
  p.reserve((2 * half + 1) * (2 * half + 1));
  double sum = 0;
  for (int y = cy - half; y <= cy + half; ++y)
    for (int x = cx - half; x <= cx + half; ++x) {
      p.push_back(image(x, y));
      sum += image(x, y);
    }
  const double mean = sum / p.size();
  double sq = 0;
  for (float& v : p) {
    v = static_cast<float>(v - mean);
    sq += static_cast<double>(v) * v;
  }
  if (sq < 1e-6) return {};
  const float inv = static_cast<float>(1 / std::sqrt(sq));
  for (float& v : p) v *= inv;
  return p;
}

// The ideal (undistorted) pixel of a camera-frame direction through the camera's K.
Eigen::Vector2d IdealPixel(const PinholeCamera& c, const Eigen::Vector3d& d) {
  return {c.fx * d.x() / d.z() + c.cx, c.fy * d.y() / d.z() + c.cy};
}

double DistanceToSegment(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + s * ab - p).norm();
}

}  // namespace

void EpipolarMatchOptions::Validate() const {
  TN_OPTIONS_SCOPE("EpipolarMatchOptions");
  TN_CHECK_OPTION(window_px >= 3 && window_px % 2 == 1 && window_px <= 63, window_px,
                  "must be odd and in [3, 63]");
  TN_CHECK_OPTION(min_ncc > -1 && min_ncc <= 1, min_ncc, "must be in (-1, 1]");
  TN_CHECK_OPTION(max_rotation_error_rad >= 0 && max_rotation_error_rad < 0.5,
                  max_rotation_error_rad, "must be in [0, 0.5) rad");
  TN_CHECK_OPTION_GE(max_translation_error_m, 0);
  TN_CHECK_OPTION_GE(band_margin_px, 0);
  TN_CHECK_OPTION_GT(min_depth_m, 0);
}

double EpipolarBandHalfWidthPx(const StereoRig& rig, const EpipolarMatchOptions& o) {
  const double f = std::max(rig.right.fx, rig.right.fy);
  return o.band_margin_px + f * std::tan(o.max_rotation_error_rad) +
         f * o.max_translation_error_m / o.min_depth_m;
}

std::vector<Correspondence> MatchEpipolarNcc(ImageView<const uint8_t> left,
                                             ImageView<const uint8_t> right,
                                             const std::vector<Eigen::Vector2d>& left_corners,
                                             const std::vector<Eigen::Vector2d>& right_corners,
                                             const StereoRig& rig, const EpipolarMatchOptions& o) {
  o.Validate();
  rig.Validate("nominal rig");
  TN_CHECK(left.channels() == 1 && right.channels() == 1, InvalidArgument,
           "MatchEpipolarNcc: images must have one channel");
  const int half = o.window_px / 2;
  const double band = EpipolarBandHalfWidthPx(rig, o);
  const Eigen::Matrix3d r = rig.right_from_left.RotationMatrix();
  const Eigen::Vector3d t = rig.right_from_left.translation();

  std::vector<std::vector<float>> rp(right_corners.size());
  std::vector<Eigen::Vector2d> r_ideal(right_corners.size());
  for (size_t j = 0; j < right_corners.size(); ++j) {
    rp[j] = Patch(right, right_corners[j], half);
    r_ideal[j] = IdealPixel(rig.right, rig.right.Unproject(right_corners[j]));
  }
  const double kNone = -std::numeric_limits<double>::infinity();
  std::vector<int> best_right(left_corners.size(), -1);
  std::vector<double> best_right_score(left_corners.size(), kNone);
  std::vector<int> best_left(right_corners.size(), -1);
  std::vector<double> best_left_score(right_corners.size(), kNone);
  for (size_t i = 0; i < left_corners.size(); ++i) {
    const std::vector<float> lp = Patch(left, left_corners[i], half);
    if (lp.empty()) continue;
    const Eigen::Vector3d ray = rig.left.Unproject(left_corners[i]);
    const Eigen::Vector3d far_dir = r * ray;
    const Eigen::Vector3d near_pt = r * (ray / ray.z() * o.min_depth_m) + t;
    // A segment end behind the right camera (a rig that looks apart) is cut at a tiny depth.
    if (far_dir.z() <= 1e-9) continue;
    const Eigen::Vector2d a = IdealPixel(rig.right, far_dir);
    Eigen::Vector2d b = a;
    if (near_pt.z() > 1e-9) {
      b = IdealPixel(rig.right, near_pt);
    } else {
      // Walk from infinity towards the near point only while it stays in front of the camera.
      const Eigen::Vector3d d = near_pt - far_dir;
      const double s = (1e-6 - far_dir.z()) / d.z();
      b = IdealPixel(rig.right, far_dir + s * d);
    }
    for (size_t j = 0; j < right_corners.size(); ++j) {
      if (rp[j].empty() || DistanceToSegment(r_ideal[j], a, b) > band) continue;
      double ncc = 0;
      for (size_t k = 0; k < lp.size(); ++k) ncc += lp[k] * rp[j][k];
      if (ncc < o.min_ncc) continue;
      if (ncc > best_right_score[i]) {
        best_right_score[i] = ncc;
        best_right[i] = static_cast<int>(j);
      }
      if (ncc > best_left_score[j]) {
        best_left_score[j] = ncc;
        best_left[j] = static_cast<int>(i);
      }
    }
  }
  std::vector<Correspondence> out;
  for (size_t i = 0; i < left_corners.size(); ++i) {
    const int j = best_right[i];
    if (j < 0 || best_left[j] != static_cast<int>(i)) continue;
    out.push_back({left_corners[i], right_corners[j], best_right_score[i]});
  }
  return out;
}

}  // namespace terranav::features
