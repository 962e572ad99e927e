// Issue 12's real-data check: a calibrated Middlebury pair (middlebury2014-motorcycle-skimage,
// ../shared/data/README.md: f, cx, cy, doffs, baseline) turned into a depth grid by vertical-line
// ray casting, from terranav's matcher and from the ground-truth disparity converted the same way,
// and the same for the gridding baseline on the same disparities.
//
// The rectified left camera is put in a site frame whose z axis is its optical axis reversed
// (site x = camera x, site y = -camera y, site z = -depth): "vertical" lines are the camera's lines
// of constant (X, Y), and the DEM is a depth grid over the camera's X-Y plane (height = -Z).
// Middlebury's Z = B f / (d + doffs) is the rectified pair's d_line = f B / Z + cx_left - cx_right
// with cx_right = cx_left + doffs (raycast.h).
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <vector>

#include "../stereo/middlebury.h"
#include "terranav/site/raycast.h"
#include "testing/data.h"
#include "testing/tolerances.h"

namespace terranav::site {
namespace {

// data/README.md, middlebury2014-motorcycle-skimage.
constexpr double kFocalPx = 994.978, kCxPx = 311.193, kCyPx = 254.877, kDoffsPx = 31.086;
constexpr double kBaselineM = 0.193001;

struct Scene {
  stereo::middlebury::Scene images;
  RayCastPair gt_pair, matched_pair;
  RayCastOptions options;
  double z_min_m = 0, z_max_m = 0;                        // depth range of the ground truth [m]
  double xmin_m = 0, xmax_m = 0, ymin_m = 0, ymax_m = 0;  // its footprint in site x, y [m]
};

double DepthM(double d_px) { return kBaselineM * kFocalPx / (d_px + kDoffsPx); }

RayCastPair MakePair(const Scene& s, Image<float> left, Image<float> right) {
  RayCastPair p;
  p.rig.width = s.images.left.width();
  p.rig.height = s.images.left.height();
  p.rig.f_px = kFocalPx;
  p.rig.cx_left_px = kCxPx;
  p.rig.cx_right_px = kCxPx + kDoffsPx;
  p.rig.cy_px = kCyPx;
  p.rig.baseline_m = kBaselineM;
  p.rig.UpdateQ();
  Eigen::Matrix3d site_from_camera = Eigen::Matrix3d::Zero();
  site_from_camera.diagonal() << 1, -1, -1;
  p.site_from_rect_left = Rigid3d(site_from_camera, Eigen::Vector3d::Zero());
  p.disparity_left_px = std::move(left);
  p.disparity_right_px = std::move(right);
  return p;
}

// Loaded once for the binary: the images, both pairs (the matcher's run is the slow part).
const Scene* LoadScene() {
  static Scene* scene = [] {
    const std::string dir = terranav::testing::DataDir();
    if (dir.empty()) return static_cast<Scene*>(nullptr);
    auto* s = new Scene;
    for (auto& sc : stereo::middlebury::LoadAll(dir, false)) {
      if (sc.name == "motorcycle") s->images = std::move(sc);
    }
    if (s->images.left.empty()) return static_cast<Scene*>(nullptr);
    // The depth range and the X-Y footprint of the ground truth fix the search band and the grid.
    const Image<float>& gt = s->images.gt;
    double xmin = 1e9, xmax = -1e9, ymin = 1e9, ymax = -1e9;
    s->z_min_m = 1e9;
    s->z_max_m = 0;
    for (int v = 0; v < gt.height(); ++v) {
      for (int u = 0; u < gt.width(); ++u) {
        if (!std::isfinite(gt(u, v))) continue;
        const double z = DepthM(gt(u, v));
        s->z_min_m = std::min(s->z_min_m, z);
        s->z_max_m = std::max(s->z_max_m, z);
        const double x = (u - kCxPx) * z / kFocalPx, y = -(v - kCyPx) * z / kFocalPx;
        xmin = std::min(xmin, x);
        xmax = std::max(xmax, x);
        ymin = std::min(ymin, y);
        ymax = std::max(ymax, y);
      }
    }
    s->xmin_m = xmin;
    s->xmax_m = xmax;
    s->ymin_m = ymin;
    s->ymax_m = ymax;
    s->options.height_max_m = -0.95 * s->z_min_m;
    s->options.height_min_m = -1.05 * s->z_max_m;
    // A point at (X, Y) projects to u = f X / Z + cx: the farther, the nearer the image centre,
    // so a line in view at some depth is in view at every larger one. The candidate test at the
    // far end of the band keeps every line that can meet the surface (at the band's middle, the
    // periphery seen only on the far wall would be dropped).
    s->options.reference_height_m = s->options.height_min_m;
    s->gt_pair = MakePair(*s, s->images.gt, {});

    stereo::StereoMatcherOptions mo;
    mo.num_disparities = s->images.num_disparities;
    auto matcher = stereo::StereoMatcher::Create(mo, Backend::kCpu);
    Image<int16_t> left_q4(gt.width(), gt.height()), right_q4(gt.width(), gt.height());
    matcher->Compute(s->images.left, s->images.right, left_q4, right_q4);
    s->matched_pair =
        MakePair(*s, stereo::DisparityQ4ToFloat(left_q4), stereo::DisparityQ4ToFloat(right_q4));
    return s;
  }();
  return scene;
}

struct Agreement {
  long long reference_cells = 0, both = 0;
  double rms_m = 0, median_m = 0;
  double completeness() const { return reference_cells ? double(both) / reference_cells : 0; }
};

// `test` against `reference` on the cells the reference fills.
Agreement Compare(const terrain::SiteDem& test, const terrain::SiteDem& reference) {
  Agreement a;
  std::vector<double> abs_diff;
  double sum_sq = 0;
  for (int r = 0; r < reference.grid.height; ++r) {
    for (int c = 0; c < reference.grid.width; ++c) {
      if (!std::isfinite(reference.height_m(c, r))) continue;
      ++a.reference_cells;
      if (!std::isfinite(test.height_m(c, r))) continue;
      ++a.both;
      const double d = test.height_m(c, r) - reference.height_m(c, r);
      sum_sq += d * d;
      abs_diff.push_back(std::abs(d));
    }
  }
  if (a.both > 0) {
    a.rms_m = std::sqrt(sum_sq / a.both);
    std::nth_element(abs_diff.begin(), abs_diff.begin() + abs_diff.size() / 2, abs_diff.end());
    a.median_m = abs_diff[abs_diff.size() / 2];
  }
  return a;
}

void Print(const char* what, const Agreement& a) {
  std::printf("%-44s rms %.2f cm, median %.2f cm, completeness %.1f %% (%lld of %lld cells)\n",
              what, 100 * a.rms_m, 100 * a.median_m, 100 * a.completeness(), a.both,
              a.reference_cells);
}

// The mean depth of the ground-truth pixels triangulated into each cell (an oracle independent of
// both methods: Z = B f / (d + doffs) per pixel), as a DEM of heights -Z.
terrain::SiteDem TriangulatedCellMeans(const Scene& s, const terrain::DemGrid& grid) {
  terrain::SiteDem out = terrain::SiteDem::Empty(grid);
  Image<double> sum(grid.width, grid.height, 1, 0.0);
  Image<int> n(grid.width, grid.height, 1, 0);
  const Image<float>& gt = s.images.gt;
  for (int v = 0; v < gt.height(); ++v) {
    for (int u = 0; u < gt.width(); ++u) {
      if (!std::isfinite(gt(u, v))) continue;
      const double z = DepthM(gt(u, v));
      const long c = std::lround(grid.Col((u - kCxPx) * z / kFocalPx));
      const long r = std::lround(grid.Row(-(v - kCyPx) * z / kFocalPx));
      if (c < 0 || r < 0 || c >= grid.width || r >= grid.height) continue;
      sum(c, r) += -z;
      ++n(c, r);
    }
  }
  for (int r = 0; r < grid.height; ++r) {
    for (int c = 0; c < grid.width; ++c) {
      if (n(c, r) > 0) out.height_m(c, r) = static_cast<float>(sum(c, r) / n(c, r));
    }
  }
  return out;
}

// Depth change of a disparity change of `px` at the scene's middle depth.
double DepthOfPx(const Scene& s, double px) {
  const double z = 0.5 * (s.z_min_m + s.z_max_m);
  return z * z / (kFocalPx * kBaselineM) * px;
}

// 1 cm, coarser than the pixels' footprint (2-5 mm at 2.1-5 m), and 3 mm, finer than it beyond
// 3 m (where the gridding baseline starts to leave holes between the points).
class DemRealDataPosting : public ::testing::TestWithParam<double> {};

TEST_P(DemRealDataPosting, MotorcycleDepthGrids) {
  TN_REQUIRE_DATA_DIR();
  const Scene* s = LoadScene();
  ASSERT_NE(s, nullptr) << "motorcycle not found in " << terranav::testing::DataDir();
  const terrain::DemGrid grid =
      terrain::DemGrid::FromBounds(s->xmin_m, s->ymin_m, s->xmax_m, s->ymax_m, GetParam(), 1 << 22);
  std::printf("motorcycle %dx%d, depth %.2f..%.2f m, grid %dx%d at %.3f m\n",
              s->images.left.width(), s->images.left.height(), s->z_min_m, s->z_max_m, grid.width,
              grid.height, grid.posting_m);
  const auto t0 = std::chrono::steady_clock::now();
  const terrain::SiteDem vl_gt = RayCastDem({s->gt_pair}, grid, s->options, Backend::kCpu);
  const terrain::SiteDem vl_match = RayCastDem({s->matched_pair}, grid, s->options, Backend::kCpu);
  const auto t1 = std::chrono::steady_clock::now();
  const terrain::SiteDem gr_gt = GridPointsDem({s->gt_pair}, grid);
  const terrain::SiteDem gr_match = GridPointsDem({s->matched_pair}, grid);
  const auto t2 = std::chrono::steady_clock::now();
  std::printf("ray cast %.2f s, gridding %.2f s (two runs each)\n",
              std::chrono::duration<double>(t1 - t0).count(),
              std::chrono::duration<double>(t2 - t1).count());

  // The geometry: the ground truth's depth grid against its own pixels triangulated.
  const terrain::SiteDem oracle = TriangulatedCellMeans(*s, grid);
  const Agreement vl_geometry = Compare(vl_gt, oracle), gr_geometry = Compare(gr_gt, oracle);
  Print("vertical-line (gt) vs triangulated gt pixels", vl_geometry);
  Print("gridding (gt) vs triangulated gt pixels", gr_geometry);
  EXPECT_LE(vl_geometry.median_m, DepthOfPx(*s, terranav::testing::kDepthGridGeometryMedianPx));
  EXPECT_LE(gr_geometry.median_m, DepthOfPx(*s, terranav::testing::kDepthGridGeometryMedianPx));

  // The matcher against the ground truth converted the same way, per method; and both methods
  // against the one method-independent reference (the triangulated pixels), for the report.
  const Agreement vl = Compare(vl_match, vl_gt), gr = Compare(gr_match, gr_gt);
  Print("vertical-line: matcher vs its gt grid", vl);
  Print("gridding: matcher vs its gt grid", gr);
  Print("vertical-line (matcher) vs triangulated gt pixels", Compare(vl_match, oracle));
  Print("gridding (matcher) vs triangulated gt pixels", Compare(gr_match, oracle));
  EXPECT_LE(vl.median_m, DepthOfPx(*s, terranav::testing::kDepthGridMatcherMedianPx));
  EXPECT_LE(gr.median_m, DepthOfPx(*s, terranav::testing::kDepthGridMatcherMedianPx));
  // Issue 12: the vertical-line method ahead of the baseline, here on RMS and completeness.
  EXPECT_LT(vl.rms_m, gr.rms_m);
  EXPECT_GT(vl.completeness(), gr.completeness());
}

INSTANTIATE_TEST_SUITE_P(Postings, DemRealDataPosting, ::testing::Values(0.01, 0.003));

}  // namespace
}  // namespace terranav::site
