// The visual odometry pipeline (terranav/nav/visual_odometry.h): named stages, each timed.
#include "terranav/nav/visual_odometry.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <opencv2/calib3d.hpp>
#include <opencv2/features2d.hpp>
#include <sstream>

#include "terranav/core/error.h"
#include "terranav/core/opencv.h"

namespace terranav::nav {

std::string FeatureTypeName(FeatureType type) { return type == FeatureType::kOrb ? "orb" : "sift"; }
FeatureType ParseFeatureType(const std::string& s) {
  if (s == "orb") return FeatureType::kOrb;
  if (s == "sift") return FeatureType::kSift;
  TN_THROW(InvalidArgument, "features=" << s << ": must be orb or sift");
}
std::string DepthSourceName(DepthSource source) {
  return source == DepthSource::kStereoMatch ? "stereo-match" : "disparity-map";
}
DepthSource ParseDepthSource(const std::string& s) {
  if (s == "stereo-match") return DepthSource::kStereoMatch;
  if (s == "disparity-map") return DepthSource::kDisparityMap;
  TN_THROW(InvalidArgument, "depth=" << s << ": must be stereo-match or disparity-map");
}
std::string FrameStatusName(FrameStatus status) {
  switch (status) {
    case FrameStatus::kFirst:
      return "first";
    case FrameStatus::kTracked:
      return "tracked";
    case FrameStatus::kLost:
      return "lost";
  }
  return "lost";
}

void VisualOdometryOptions::Validate() const {
  TN_OPTIONS_SCOPE("VisualOdometryOptions");
  TN_CHECK_OPTION_IN(buckets_x, 1, 64);
  TN_CHECK_OPTION_IN(buckets_y, 1, 64);
  TN_CHECK_OPTION_IN(per_bucket, 1, 1000);
  TN_CHECK_OPTION_IN(fast_threshold, 1, 100);
  TN_CHECK_OPTION_IN(row_band_px, 0.0, 10.0);
  TN_CHECK_OPTION(min_disparity_px >= 0 && min_disparity_px < max_disparity_px, min_disparity_px,
                  "must be in [0, max_disparity_px=" << max_disparity_px << ")");
  TN_CHECK_OPTION_LE(max_disparity_px, 4096.0);
  TN_CHECK_OPTION_IN(max_descriptor_distance, 1, 256);
  TN_CHECK_OPTION(max_sift_distance > 0 && max_sift_distance <= 1000, max_sift_distance,
                  "must be in (0, 1000]");
  TN_CHECK_OPTION(ratio > 0 && ratio <= 1, ratio, "must be in (0, 1]");
  TN_CHECK_OPTION_IN(refine_window_px, 1, 15);
  TN_CHECK_OPTION_IN(homography_threshold_frac, 0.0, 1.0);
  TN_CHECK_OPTION(disparity_sigma_px > 0 && disparity_sigma_px <= 10, disparity_sigma_px,
                  "must be in (0, 10]");
  TN_CHECK_OPTION(rigidity_sigmas > 0 && rigidity_sigmas <= 100, rigidity_sigmas,
                  "must be in (0, 100]");
  TN_CHECK_OPTION_IN(rigidity_abs_m, 0.0, 10.0);
  TN_CHECK_OPTION(rigidity_min_share > 0 && rigidity_min_share <= 1, rigidity_min_share,
                  "must be in (0, 1]");
  TN_CHECK_OPTION_IN(ransac_iterations, 1, 100000);
  TN_CHECK_OPTION(inlier_threshold_px > 0 && inlier_threshold_px <= 100, inlier_threshold_px,
                  "must be in (0, 100]");
  TN_CHECK_OPTION(huber_px > 0 && huber_px <= 100, huber_px, "must be in (0, 100]");
  TN_CHECK_OPTION_IN(refine_max_iterations, 0, 1000);
  TN_CHECK_OPTION_IN(refine_rounds, 1, 20);
  TN_CHECK_OPTION(max_depth_m > 0 && max_depth_m <= 1e4, max_depth_m, "must be in (0, 1e4]");
  TN_CHECK_OPTION_IN(min_features, 3, 100000);
  TN_CHECK_OPTION_IN(min_inliers, 3, 100000);
  TN_CHECK_OPTION_IN(max_lost_before_reset, 0, 1000);
}

namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;

// A frame's keypoints that have a depth: the reference for the next frame.
struct StereoFeatures {
  std::vector<cv::Point2f> left_px;  // left image position
  std::vector<double> disparity_px;
  std::vector<Eigen::Vector3d> points;  // left camera frame [m]
  cv::Mat descriptors;                  // one row per point
};

struct Intrinsics {
  double f = 0, fy = 0, cx = 0, cy = 0, baseline_m = 0;
};

Eigen::Vector3d Triangulate(const Intrinsics& k, double u, double v, double d) {
  const double z = k.f * k.baseline_m / d;
  return {(u - k.cx) * z / k.f, (v - k.cy) * z / k.fy, z};
}

// The keypoints of strongest response, at most per_bucket in each cell of a buckets_x x
// buckets_y grid.
std::vector<cv::KeyPoint> Bucket(std::vector<cv::KeyPoint> kps, int width, int height,
                                 const VisualOdometryOptions& o) {
  std::stable_sort(kps.begin(), kps.end(), [](const cv::KeyPoint& a, const cv::KeyPoint& b) {
    return a.response > b.response;
  });
  std::vector<int> count(static_cast<size_t>(o.buckets_x) * o.buckets_y, 0);
  std::vector<cv::KeyPoint> kept;
  for (const cv::KeyPoint& kp : kps) {
    const int bx = std::clamp(static_cast<int>(kp.pt.x * o.buckets_x / width), 0, o.buckets_x - 1);
    const int by = std::clamp(static_cast<int>(kp.pt.y * o.buckets_y / height), 0, o.buckets_y - 1);
    int& c = count[static_cast<size_t>(by) * o.buckets_x + bx];
    if (c >= o.per_bucket) continue;
    ++c;
    kept.push_back(kp);
  }
  return kept;
}

double DescriptorDistance(const cv::Mat& a, int i, const cv::Mat& b, int j, bool hamming) {
  return cv::norm(a.row(i), b.row(j), hamming ? cv::NORM_HAMMING : cv::NORM_L2);
}

// Sum of absolute differences of (2w+1)^2 patches at integer positions (caller keeps both inside).
double Sad(const cv::Mat& left, const cv::Mat& right, int xl, int yl, int xr, int w) {
  double s = 0;
  for (int dy = -w; dy <= w; ++dy) {
    const uint8_t* pl = left.ptr<uint8_t>(yl + dy);
    const uint8_t* pr = right.ptr<uint8_t>(yl + dy);
    for (int dx = -w; dx <= w; ++dx) s += std::abs(int(pl[xl + dx]) - int(pr[xr + dx]));
  }
  return s;
}

// Disparity refined to sub-pixel by the SAD minimum over d0 +- 3 px and a parabola through it
// and its neighbours; NaN when the patch leaves the image or the minimum lies on the search edge.
double RefineDisparity(const cv::Mat& left, const cv::Mat& right, double xl, double yl, double d0,
                       int w) {
  const int x = static_cast<int>(std::lround(xl)), y = static_cast<int>(std::lround(yl));
  const int di0 = static_cast<int>(std::lround(d0));
  constexpr int kSearch = 3;
  if (y - w < 0 || y + w >= left.rows || x - w < 0 || x + w >= left.cols) return NAN;
  if (x - di0 - kSearch - w < 0 || x - di0 + kSearch + w >= right.cols) return NAN;
  double cost[2 * kSearch + 1];
  int best = 0;
  for (int k = 0; k <= 2 * kSearch; ++k) {
    cost[k] = Sad(left, right, x, y, x - (di0 - kSearch + k), w);
    if (cost[k] < cost[best]) best = k;
  }
  if (best == 0 || best == 2 * kSearch) return NAN;
  const double c0 = cost[best - 1], c1 = cost[best], c2 = cost[best + 1];
  const double denom = c0 - 2 * c1 + c2;
  const double offset = denom > 0 ? 0.5 * (c0 - c2) / denom : 0.0;
  // The left keypoint may sit off the pixel grid: its disparity moves with it.
  return (di0 - kSearch + best) + offset + (xl - x);
}

struct RigidContext {
  const Intrinsics* k;
  const std::vector<Eigen::Vector3d>* ref_points;
  const std::vector<cv::Point2f>* cur_left;
  const std::vector<double>* cur_disparity;
};

// Reprojection error [px] of reference point i moved by current_from_reference into the current
// left and right images: the larger of the two image distances.
double ReprojectionError(const Rigid3d& cur_from_ref, int i, const void* context) {
  const auto* c = static_cast<const RigidContext*>(context);
  const Eigen::Vector3d p = cur_from_ref * (*c->ref_points)[i];
  if (!(p.z() > 1e-6)) return std::numeric_limits<double>::infinity();
  const Intrinsics& k = *c->k;
  const double ul = k.f * p.x() / p.z() + k.cx, vl = k.fy * p.y() / p.z() + k.cy;
  const double ur = k.f * (p.x() - k.baseline_m) / p.z() + k.cx;
  const cv::Point2f& obs = (*c->cur_left)[i];
  const double obs_ur = obs.x - (*c->cur_disparity)[i];
  const double el = std::hypot(ul - obs.x, vl - obs.y);
  const double er = std::hypot(ur - obs_ur, vl - obs.y);
  return std::max(el, er);
}

// The three reprojection residuals of a point p in a rectified rig's left camera frame: its left
// column and row, and its right column, against the observed ul, vl and ur (pixels).
template <typename T>
void StereoResiduals(const Intrinsics& k, const T* p, double ul, double vl, double ur,
                     T* residual) {
  residual[0] = T(k.f) * p[0] / p[2] + T(k.cx) - T(ul);
  residual[1] = T(k.fy) * p[1] / p[2] + T(k.cy) - T(vl);
  residual[2] = T(k.f) * (p[0] - T(k.baseline_m)) / p[2] + T(k.cx) - T(ur);
}

// Reprojection residuals of one reference point in the current left image (u, v) and the right
// image (u; its row equals the left one in a rectified rig). Parameters: the rotation vector and
// translation of reference_from_current.
struct ReprojectionCost {
  ReprojectionCost(const Intrinsics& intrinsics, const Eigen::Vector3d& point, double u_left,
                   double v_left, double u_right)
      : k(intrinsics), ref_point(point), ul(u_left), vl(v_left), ur(u_right) {}
  template <typename T>
  bool operator()(const T* rotation, const T* translation, T* residual) const {
    // current = R^T (reference - t): rotate by the inverse rotation vector.
    const T minus_w[3] = {-rotation[0], -rotation[1], -rotation[2]};
    const T d[3] = {T(ref_point.x()) - translation[0], T(ref_point.y()) - translation[1],
                    T(ref_point.z()) - translation[2]};
    T p[3];
    ceres::AngleAxisRotatePoint(minus_w, d, p);
    StereoResiduals(k, p, ul, vl, ur, residual);
    return true;
  }
  Intrinsics k;
  Eigen::Vector3d ref_point;
  double ul, vl, ur;
};

// The same residuals the other way: a current point, moved into the reference frame by
// reference_from_current, against its reference observations. Used with `symmetric_refinement`.
struct ReverseReprojectionCost {
  ReverseReprojectionCost(const Intrinsics& intrinsics, const Eigen::Vector3d& point, double u_left,
                          double v_left, double u_right)
      : k(intrinsics), cur_point(point), ul(u_left), vl(v_left), ur(u_right) {}
  template <typename T>
  bool operator()(const T* rotation, const T* translation, T* residual) const {
    const T c[3] = {T(cur_point.x()), T(cur_point.y()), T(cur_point.z())};
    T p[3];
    ceres::AngleAxisRotatePoint(rotation, c, p);
    for (int i = 0; i < 3; ++i) p[i] += translation[i];
    StereoResiduals(k, p, ul, vl, ur, residual);
    return true;
  }
  Intrinsics k;
  Eigen::Vector3d cur_point;
  double ul, vl, ur;
};

Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
  return s;
}

}  // namespace

// ORB pyramid levels: 3 instead of OpenCV's 8, measured on KITTI seq06 (README.md, "Visual
// odometry"): 4.2 % instead of 4.8 % translation error and half the time; the coarse levels'
// keypoints sit on a grid too coarse for metric motion.
constexpr int kOrbLevels = 3;

struct VisualOdometry::Impl {
  Intrinsics k;
  cv::Ptr<cv::Feature2D> detector;        // left image, before bucketing
  cv::Ptr<cv::Feature2D> right_detector;  // right image (kStereoMatch)
  bool hamming = true;
  bool has_reference = false;
  StereoFeatures reference;
  Rigid3d first_from_reference;
  Mat6 reference_covariance = Mat6::Zero();
  int lost_in_row = 0;
  int frames_since_reference = 0;
  uint64_t frame_count = 0;

  std::vector<cv::KeyPoint> Detect(const cv::Mat& image, cv::Feature2D& det) const {
    std::vector<cv::KeyPoint> kps;
    det.detect(image, kps);
    return kps;
  }
};

VisualOdometry::VisualOdometry(const StereoRig& rig, const VisualOdometryOptions& options)
    : options_(options), rig_(rig), impl_(std::make_unique<Impl>()) {
  options_.Validate();
  rig_.Validate("rig");
  const PinholeCamera& l = rig.left;
  const PinholeCamera& r = rig.right;
  const Eigen::Vector3d t = rig.right_from_left.translation();
  TN_CHECK(l.width == r.width && l.height == r.height && l.fx == r.fx && l.fy == r.fy &&
               l.cx == r.cx && l.cy == r.cy,
           InvalidArgument,
           "VisualOdometry: rig.left and rig.right must have the same size and intrinsics (a "
           "rectified rig)");
  TN_CHECK(l.distortion.IsZero() && r.distortion.IsZero(), InvalidArgument,
           "VisualOdometry: rig distortion must be zero (a rectified rig)");
  TN_CHECK(rig.right_from_left.rotation().angularDistance(Eigen::Quaterniond::Identity()) < 1e-6 &&
               t.x() < 0 && std::abs(t.y()) < 1e-6 * -t.x() && std::abs(t.z()) < 1e-6 * -t.x(),
           InvalidArgument,
           "VisualOdometry: rig.right_from_left must be a translation along -x (a rectified rig "
           "with the right camera to the right), got t=("
               << t.x() << ", " << t.y() << ", " << t.z() << ")");
  impl_->k = {l.fx, l.fy, l.cx, l.cy, -t.x()};
  const int n = options_.buckets_x * options_.buckets_y * options_.per_bucket;
  if (options_.features == FeatureType::kOrb) {
    // Four times the kept number before bucketing, so that weak cells keep their best points.
    impl_->detector = cv::ORB::create(4 * n, 1.2f, kOrbLevels, 31, 0, 2, cv::ORB::HARRIS_SCORE, 31,
                                      options_.fast_threshold);
    impl_->right_detector = cv::ORB::create(2 * n, 1.2f, kOrbLevels, 31, 0, 2,
                                            cv::ORB::HARRIS_SCORE, 31, options_.fast_threshold);
    impl_->hamming = true;
  } else {
    impl_->detector = cv::SIFT::create(4 * n);
    impl_->right_detector = cv::SIFT::create(2 * n);
    impl_->hamming = false;
  }
}

VisualOdometry::~VisualOdometry() = default;

VisualOdometryResult VisualOdometry::Process(const StereoFrameInput& frame) {
  const PinholeCamera& cam = rig_.left;
  auto size_rule = [&](const char* what, int w, int h, int ch) {
    TN_CHECK(w == cam.width && h == cam.height && ch == 1, InvalidArgument,
             "VisualOdometry::Process: " << what << " is " << w << "x" << h << "x" << ch
                                         << ", the rig's cameras are " << cam.width << "x"
                                         << cam.height << " grey");
  };
  size_rule("frame.left", frame.left.width(), frame.left.height(), frame.left.channels());
  size_rule("frame.right", frame.right.width(), frame.right.height(), frame.right.channels());
  if (options_.depth == DepthSource::kDisparityMap) {
    size_rule("frame.disparity_px", frame.disparity_px.width(), frame.disparity_px.height(),
              frame.disparity_px.channels());
  }
  TN_CHECK(std::isfinite(frame.time_s), InvalidArgument,
           "VisualOdometry::Process: frame.time_s=" << frame.time_s << ": must be finite");

  Impl& m = *impl_;
  const VisualOdometryOptions& o = options_;
  VisualOdometryResult res;
  VisualOdometryDiagnostics& diag = res.diagnostics;
  const cv::Mat left = ToCvMat(frame.left), right = ToCvMat(frame.right);
  ++m.frame_count;

  // --- detect, describe (left), depth ---
  StereoFeatures cur;
  std::vector<cv::KeyPoint> left_kps;
  cv::Mat left_desc;
  {
    ScopedStageTimer t(diag.timing, "detect");
    left_kps = Bucket(m.Detect(left, *m.detector), cam.width, cam.height, o);
    if (!left_kps.empty()) m.detector->compute(left, left_kps, left_desc);
    diag.features_left = static_cast<int>(left_kps.size());
  }
  {
    ScopedStageTimer t(diag.timing, "stereo");
    std::vector<double> disparity(left_kps.size(), NAN);
    if (o.depth == DepthSource::kDisparityMap) {
      for (size_t i = 0; i < left_kps.size(); ++i) {
        const int x = static_cast<int>(std::lround(left_kps[i].pt.x));
        const int y = static_cast<int>(std::lround(left_kps[i].pt.y));
        if (x < 0 || y < 0 || x >= cam.width || y >= cam.height) continue;
        const float d = frame.disparity_px(x, y);
        if (std::isfinite(d)) disparity[i] = d;
      }
    } else if (!left_kps.empty()) {
      std::vector<cv::KeyPoint> right_kps = m.Detect(right, *m.right_detector);
      cv::Mat right_desc;
      if (!right_kps.empty()) m.right_detector->compute(right, right_kps, right_desc);
      diag.features_right = static_cast<int>(right_kps.size());
      // Right keypoints by row, for the row band.
      std::vector<int> order(right_kps.size());
      for (size_t j = 0; j < order.size(); ++j) order[j] = static_cast<int>(j);
      std::sort(order.begin(), order.end(),
                [&](int a, int b) { return right_kps[a].pt.y < right_kps[b].pt.y; });
      std::vector<float> rows(order.size());
      for (size_t j = 0; j < order.size(); ++j) rows[j] = right_kps[order[j]].pt.y;
      const double max_dist = m.hamming ? o.max_descriptor_distance : o.max_sift_distance;
      for (size_t i = 0; i < left_kps.size(); ++i) {
        const cv::Point2f pl = left_kps[i].pt;
        const auto lo =
            std::lower_bound(rows.begin(), rows.end(), static_cast<float>(pl.y - o.row_band_px));
        double best = std::numeric_limits<double>::infinity(), second = best;
        int best_j = -1;
        for (auto it = lo; it != rows.end() && *it <= pl.y + o.row_band_px; ++it) {
          const int j = order[it - rows.begin()];
          const double d = pl.x - right_kps[j].pt.x;
          if (d < o.min_disparity_px || d > o.max_disparity_px) continue;
          const double dist =
              DescriptorDistance(left_desc, static_cast<int>(i), right_desc, j, m.hamming);
          if (dist < best) {
            second = best;
            best = dist;
            best_j = j;
          } else if (dist < second) {
            second = dist;
          }
        }
        if (best_j < 0 || best > max_dist || best > o.ratio * second) continue;
        const double d0 = pl.x - right_kps[best_j].pt.x;
        const double d = RefineDisparity(left, right, pl.x, pl.y, d0, o.refine_window_px);
        // The refinement must agree with the descriptor match (else the patch is ambiguous).
        if (std::isfinite(d) && std::abs(d - d0) <= 3.5) disparity[i] = d;
      }
    }
    for (size_t i = 0; i < left_kps.size(); ++i) {
      const double d = disparity[i];
      if (!(d >= o.min_disparity_px && d <= o.max_disparity_px)) continue;
      const Eigen::Vector3d p = Triangulate(m.k, left_kps[i].pt.x, left_kps[i].pt.y, d);
      if (p.z() > o.max_depth_m) continue;
      cur.left_px.push_back(left_kps[i].pt);
      cur.disparity_px.push_back(d);
      cur.points.push_back(p);
      cur.descriptors.push_back(left_desc.row(static_cast<int>(i)));
    }
    diag.stereo_points = static_cast<int>(cur.points.size());
  }

  auto lose = [&](const std::string& reason) {
    res.status = FrameStatus::kLost;
    res.reason = reason;
    res.first_from_current = m.first_from_reference;
    res.accumulated_covariance = m.reference_covariance;
    ++m.lost_in_row;
    ++m.frames_since_reference;
    res.frames_since_reference = m.frames_since_reference;
    // A reset: after too many lost frames, a frame with enough features becomes the reference
    // (the track holds the last good pose across the gap).
    if (m.lost_in_row > o.max_lost_before_reset && diag.stereo_points >= o.min_features) {
      m.reference = std::move(cur);
      m.has_reference = true;
      m.frames_since_reference = 0;
      m.lost_in_row = 0;
      res.reason += "; this frame is the new reference";
    }
    return res;
  };

  if (diag.stereo_points < o.min_features) {
    std::ostringstream r;
    r << "too few keypoints with depth: " << diag.stereo_points << " < min_features "
      << o.min_features << " (" << diag.features_left
      << " detected: a textureless, black or blurred frame?)";
    if (!m.has_reference) {
      // No reference yet: nothing to hold; the next frame with features starts the track.
      res.status = FrameStatus::kLost;
      res.reason = r.str();
      return res;
    }
    return lose(r.str());
  }
  if (!m.has_reference) {
    m.reference = std::move(cur);
    m.has_reference = true;
    m.frames_since_reference = 0;
    m.lost_in_row = 0;
    res.status = FrameStatus::kFirst;
    res.first_from_current = m.first_from_reference;
    res.accumulated_covariance = m.reference_covariance;
    return res;
  }
  const StereoFeatures& ref = m.reference;

  // --- temporal matches, mutual ---
  std::vector<int> ri, ci;  // reference and current indices of each match
  {
    ScopedStageTimer t(diag.timing, "temporal");
    cv::BFMatcher matcher(m.hamming ? cv::NORM_HAMMING : cv::NORM_L2, /*crossCheck=*/true);
    std::vector<cv::DMatch> matches;
    matcher.match(cur.descriptors, ref.descriptors, matches);
    const double max_dist = m.hamming ? o.max_descriptor_distance : o.max_sift_distance;
    for (const cv::DMatch& mt : matches) {
      if (mt.distance > max_dist) continue;
      ci.push_back(mt.queryIdx);
      ri.push_back(mt.trainIdx);
    }
    diag.temporal_matches = static_cast<int>(ri.size());
  }
  auto keep = [&](const std::vector<uchar>& mask) {
    std::vector<int> r2, c2;
    for (size_t i = 0; i < mask.size(); ++i) {
      if (mask[i]) {
        r2.push_back(ri[i]);
        c2.push_back(ci[i]);
      }
    }
    ri.swap(r2);
    ci.swap(c2);
  };
  if (diag.temporal_matches < o.min_inliers) {
    std::ostringstream r;
    r << "too few mutual matches with the reference frame: " << diag.temporal_matches << " < "
      << "min_inliers " << o.min_inliers;
    return lose(r.str());
  }
  // --- homography RANSAC (the paper's gross-outlier filter) ---
  {
    ScopedStageTimer t(diag.timing, "homography");
    if (o.homography_threshold_frac > 0 && ri.size() >= 4) {
      std::vector<cv::Point2f> a, b;
      for (size_t i = 0; i < ri.size(); ++i) {
        a.push_back(ref.left_px[ri[i]]);
        b.push_back(cur.left_px[ci[i]]);
      }
      std::vector<uchar> mask;
      const cv::Mat h = cv::findHomography(
          a, b, cv::RANSAC, o.homography_threshold_frac * cam.width, mask, 2000, 0.995);
      // A degenerate set (no homography) is left to the 3D stages.
      if (!h.empty() && mask.size() == ri.size()) keep(mask);
    }
    diag.after_homography = static_cast<int>(ri.size());
  }
  // --- rigidity of 3D distances ---
  {
    ScopedStageTimer t(diag.timing, "rigidity");
    const size_t n = ri.size();
    const double fb = m.k.f * m.k.baseline_m;
    std::vector<double> sigma(n);
    for (size_t i = 0; i < n; ++i) {
      const double zr = ref.points[ri[i]].z(), zc = cur.points[ci[i]].z();
      sigma[i] = std::hypot(zr * zr, zc * zc) * o.disparity_sigma_px / fb;
    }
    std::vector<int> count(n, 0);
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = i + 1; j < n; ++j) {
        const double dr = (ref.points[ri[i]] - ref.points[ri[j]]).norm();
        const double dc = (cur.points[ci[i]] - cur.points[ci[j]]).norm();
        const double tol = o.rigidity_sigmas * std::hypot(sigma[i], sigma[j]) + o.rigidity_abs_m;
        if (std::abs(dr - dc) < tol) {
          ++count[i];
          ++count[j];
        }
      }
    }
    const int best = n ? *std::max_element(count.begin(), count.end()) : 0;
    std::vector<uchar> mask(n);
    for (size_t i = 0; i < n; ++i) mask[i] = count[i] >= o.rigidity_min_share * best && best > 0;
    keep(mask);
    diag.after_rigidity = static_cast<int>(ri.size());
  }
  if (diag.after_rigidity < o.min_inliers) {
    std::ostringstream r;
    r << "too few matches pass the homography and rigidity checks: " << diag.after_rigidity
      << " < min_inliers " << o.min_inliers;
    return lose(r.str());
  }
  // --- 3D-3D RANSAC, scored by reprojection ---
  std::vector<Eigen::Vector3d> a, b;
  std::vector<cv::Point2f> cur_px;
  std::vector<double> cur_d;
  for (size_t i = 0; i < ri.size(); ++i) {
    a.push_back(ref.points[ri[i]]);
    b.push_back(cur.points[ci[i]]);
    cur_px.push_back(cur.left_px[ci[i]]);
    cur_d.push_back(cur.disparity_px[ci[i]]);
  }
  const RigidContext ctx{&m.k, &a, &cur_px, &cur_d};
  RigidRansacResult rr;
  {
    ScopedStageTimer t(diag.timing, "ransac");
    RigidRansacOptions ro;
    ro.iterations = o.ransac_iterations;
    ro.threshold = o.inlier_threshold_px;
    ro.random_seed = o.random_seed + m.frame_count;
    rr = RansacRigid(a, b, ro, &ReprojectionError, &ctx);
    diag.ransac_inliers = static_cast<int>(rr.inliers.size());
  }
  if (!rr.success || diag.ransac_inliers < o.min_inliers) {
    std::ostringstream r;
    r << "3D-3D RANSAC: " << diag.ransac_inliers << " inliers < min_inliers " << o.min_inliers;
    return lose(r.str());
  }
  // --- Ceres refinement of reference_from_current, with covariance ---
  Rigid3d ref_from_cur = rr.b_from_a.Inverse();
  Mat6 cov = Mat6::Zero();
  {
    ScopedStageTimer t(diag.timing, "refine");
    const Eigen::AngleAxisd aa(ref_from_cur.rotation());
    double w[3], tr[3];
    const Eigen::Vector3d w0 = aa.angle() * aa.axis();
    const Eigen::Vector3d t0 = ref_from_cur.translation();
    for (int c = 0; c < 3; ++c) {
      w[c] = w0[c];
      tr[c] = t0[c];
    }
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.max_num_iterations = o.refine_max_iterations;
    so.num_threads = 1;
    so.logging_type = ceres::SILENT;
    ceres::Solver::Summary summary;
    bool ok = true;
    // Rounds: refine on the inliers, then take as inliers every match the refined pose reprojects
    // within the threshold (RANSAC's consensus comes from a fit to three points) and refine again,
    // until the set no longer changes or refine_rounds is reached.
    std::vector<int> inliers = rr.inliers;
    std::unique_ptr<ceres::Problem> problem;
    for (int round = 0;; ++round) {
      ceres::Problem::Options po;
      po.loss_function_ownership = ceres::TAKE_OWNERSHIP;
      problem = std::make_unique<ceres::Problem>(po);
      for (int i : inliers) {
        auto* cost = new ceres::AutoDiffCostFunction<ReprojectionCost, 3, 3, 3>(
            new ReprojectionCost(m.k, a[i], cur_px[i].x, cur_px[i].y, cur_px[i].x - cur_d[i]));
        problem->AddResidualBlock(cost, new ceres::HuberLoss(o.huber_px), w, tr);
        if (o.symmetric_refinement) {
          const cv::Point2f& rp = ref.left_px[ri[i]];
          auto* back = new ceres::AutoDiffCostFunction<ReverseReprojectionCost, 3, 3, 3>(
              new ReverseReprojectionCost(m.k, b[i], rp.x, rp.y, rp.x - ref.disparity_px[ri[i]]));
          problem->AddResidualBlock(back, new ceres::HuberLoss(o.huber_px), w, tr);
        }
      }
      if (o.refine_max_iterations > 0) {
        ceres::Solve(so, problem.get(), &summary);
        ok = summary.IsSolutionUsable() && std::isfinite(summary.final_cost);
      }
      if (!ok) break;
      const Eigen::Vector3d wv = Eigen::Map<Eigen::Vector3d>(w);
      const double angle = wv.norm();
      const Eigen::Matrix3d rot = angle > 0
                                      ? Eigen::AngleAxisd(angle, wv / angle).toRotationMatrix()
                                      : Eigen::Matrix3d::Identity();
      ref_from_cur = Rigid3d(rot, Eigen::Map<Eigen::Vector3d>(tr));
      if (round + 1 >= o.refine_rounds || o.refine_max_iterations == 0) break;
      const Rigid3d cur_from_ref = ref_from_cur.Inverse();
      std::vector<int> next;
      for (size_t i = 0; i < a.size(); ++i) {
        if (ReprojectionError(cur_from_ref, static_cast<int>(i), &ctx) < o.inlier_threshold_px) {
          next.push_back(static_cast<int>(i));
        }
      }
      if (next == inliers || static_cast<int>(next.size()) < o.min_inliers) break;
      inliers.swap(next);
    }
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;  // drop directions the data does not constrain instead of failing
    ceres::Covariance covariance(co);
    std::vector<std::pair<const double*, const double*>> blocks = {{w, w}, {w, tr}, {tr, tr}};
    if (ok && covariance.Compute(blocks, problem.get())) {
      Eigen::Matrix<double, 6, 6, Eigen::RowMajor> c;
      covariance.GetCovarianceMatrix({w, tr}, c.data());
      // A posteriori: residuals in pixels of unknown sigma; scale by their variance factor.
      double cost_value = 0;
      problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost_value, nullptr, nullptr, nullptr);
      const double dof = (o.symmetric_refinement ? 6.0 : 3.0) * inliers.size() - 6;
      const double s2 = dof > 0 ? 2 * cost_value / dof : 1.0;
      cov = c * s2;
    } else if (!ok) {
      std::ostringstream r;
      r << "refinement failed: " << summary.message;
      return lose(r.str());
    }
    // Final inliers and RMS with the refined pose.
    const Rigid3d cur_from_ref = ref_from_cur.Inverse();
    double sum2 = 0;
    int count = 0;
    for (size_t i = 0; i < a.size(); ++i) {
      const double e = ReprojectionError(cur_from_ref, static_cast<int>(i), &ctx);
      if (e < o.inlier_threshold_px) {
        sum2 += e * e;
        ++count;
      }
    }
    diag.final_inliers = count;
    diag.reprojection_rms_px = count ? std::sqrt(sum2 / count) : 0;
  }
  if (!cov.allFinite()) return lose("refinement: non-finite covariance");

  // --- accumulate: first_from_current = first_from_reference * reference_from_current ---
  // Perturbations (ARCHITECTURE.md, Conventions: frames named target_from_source): the first-frame
  // rotation and position errors of the reference propagate through the relative motion, whose
  // rotation-vector error acts on the right (first order for the small rotations between frames).
  const Eigen::Matrix3d r_prev = m.first_from_reference.RotationMatrix();
  const Rigid3d first_from_cur = m.first_from_reference * ref_from_cur;
  Mat6 j_prev = Mat6::Identity();
  j_prev.block<3, 3>(3, 0) = -Skew(r_prev * ref_from_cur.translation());
  Mat6 j_rel = Mat6::Zero();
  j_rel.block<3, 3>(0, 0) = first_from_cur.RotationMatrix();
  j_rel.block<3, 3>(3, 3) = r_prev;
  const Mat6 acc =
      j_prev * m.reference_covariance * j_prev.transpose() + j_rel * cov * j_rel.transpose();

  res.status = FrameStatus::kTracked;
  res.frames_since_reference = m.frames_since_reference + 1;
  res.reference_from_current = ref_from_cur;
  res.covariance = cov;
  res.first_from_current = first_from_cur;
  res.accumulated_covariance = acc;
  m.first_from_reference = first_from_cur;
  m.reference_covariance = acc;
  m.reference = std::move(cur);
  m.frames_since_reference = 0;
  m.lost_in_row = 0;
  return res;
}

}  // namespace terranav::nav
