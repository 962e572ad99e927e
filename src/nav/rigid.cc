// Kabsch/Umeyama rigid fit (Umeyama 1991, without scale) and its RANSAC over minimal sets of 3.
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "terranav/core/error.h"
#include "terranav/nav/visual_odometry.h"

namespace terranav::nav {

bool EstimateRigidKabsch(const std::vector<Eigen::Vector3d>& a,
                         const std::vector<Eigen::Vector3d>& b, Rigid3d* b_from_a) {
  TN_CHECK(a.size() == b.size(), InvalidArgument,
           "EstimateRigidKabsch: " << a.size() << " points a but " << b.size() << " points b");
  const size_t n = a.size();
  if (n < 3) return false;
  Eigen::Vector3d ca = Eigen::Vector3d::Zero(), cb = Eigen::Vector3d::Zero();
  for (size_t i = 0; i < n; ++i) {
    ca += a[i];
    cb += b[i];
  }
  ca /= static_cast<double>(n);
  cb /= static_cast<double>(n);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  double spread = 0;
  for (size_t i = 0; i < n; ++i) {
    cov += (b[i] - cb) * (a[i] - ca).transpose();
    spread += (a[i] - ca).squaredNorm();
  }
  if (!(spread > 0) || !std::isfinite(spread)) return false;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(cov, Eigen::ComputeFullU | Eigen::ComputeFullV);
  // Collinear (or coincident) points leave a rotation about their line undetermined: the second
  // singular value vanishes relative to the first.
  const Eigen::Vector3d s = svd.singularValues();
  if (!(s(1) > 1e-9 * s(0))) return false;
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  // Umeyama's sign correction: a reflection is never a rotation.
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0) d(2, 2) = -1;
  const Eigen::Matrix3d r = svd.matrixU() * d * svd.matrixV().transpose();
  *b_from_a = Rigid3d(r, cb - r * ca);
  return true;
}

namespace {
double DistanceError(const Rigid3d& b_from_a, int i, const void* context) {
  const auto* ab = static_cast<
      const std::pair<const std::vector<Eigen::Vector3d>*, const std::vector<Eigen::Vector3d>*>*>(
      context);
  return ((*ab->second)[i] - b_from_a * (*ab->first)[i]).norm();
}
}  // namespace

RigidRansacResult RansacRigid(const std::vector<Eigen::Vector3d>& a,
                              const std::vector<Eigen::Vector3d>& b,
                              const RigidRansacOptions& options, RigidErrorFn error,
                              const void* context) {
  TN_CHECK(a.size() == b.size(), InvalidArgument,
           "RansacRigid: " << a.size() << " points a but " << b.size() << " points b");
  TN_CHECK(options.iterations >= 1 && options.iterations <= 100000, InvalidArgument,
           "RigidRansacOptions.iterations=" << options.iterations << ": must be in [1, 100000]");
  TN_CHECK(options.threshold > 0 && std::isfinite(options.threshold), InvalidArgument,
           "RigidRansacOptions.threshold=" << options.threshold << ": must be > 0");
  RigidRansacResult best;
  const int n = static_cast<int>(a.size());
  if (n < 3) return best;
  const std::pair<const std::vector<Eigen::Vector3d>*, const std::vector<Eigen::Vector3d>*> ab{&a,
                                                                                               &b};
  if (error == nullptr) {
    error = &DistanceError;
    context = &ab;
  }
  std::mt19937_64 rng(options.random_seed);
  std::uniform_int_distribution<int> pick(0, n - 1);
  std::vector<int> inliers;
  std::vector<Eigen::Vector3d> sa(3), sb(3);
  // Adaptive stop (Fischler & Bolles' bound at 99.9 % confidence), never beyond `iterations`.
  int needed = options.iterations;
  for (int it = 0; it < std::min(needed, options.iterations); ++it) {
    int idx[3];
    idx[0] = pick(rng);
    do idx[1] = pick(rng);
    while (idx[1] == idx[0]);
    do idx[2] = pick(rng);
    while (idx[2] == idx[0] || idx[2] == idx[1]);
    for (int k = 0; k < 3; ++k) {
      sa[k] = a[idx[k]];
      sb[k] = b[idx[k]];
    }
    Rigid3d model;
    if (!EstimateRigidKabsch(sa, sb, &model)) continue;
    inliers.clear();
    for (int i = 0; i < n; ++i) {
      if (error(model, i, context) < options.threshold) inliers.push_back(i);
    }
    if (inliers.size() > best.inliers.size()) {
      best.inliers = inliers;
      best.b_from_a = model;
      best.success = true;
      const double w = static_cast<double>(inliers.size()) / n;
      const double p_fail = 1 - w * w * w;
      if (p_fail <= 0) {
        needed = 0;
      } else if (p_fail < 1) {
        needed = static_cast<int>(std::ceil(std::log(1e-3) / std::log(p_fail)));
      }
    }
  }
  if (!best.success || best.inliers.size() < 3) {
    best.success = false;
    return best;
  }
  // Re-fit on the inliers, then take the inliers of the re-fitted model (kept if not fewer).
  std::vector<Eigen::Vector3d> ia, ib;
  for (int i : best.inliers) {
    ia.push_back(a[i]);
    ib.push_back(b[i]);
  }
  Rigid3d refit;
  if (EstimateRigidKabsch(ia, ib, &refit)) {
    inliers.clear();
    for (int i = 0; i < n; ++i) {
      if (error(refit, i, context) < options.threshold) inliers.push_back(i);
    }
    if (inliers.size() >= best.inliers.size()) {
      best.inliers = inliers;
      best.b_from_a = refit;
    }
  }
  return best;
}

}  // namespace terranav::nav
