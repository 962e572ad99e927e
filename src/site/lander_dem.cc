// The lander DEM pipeline (terranav/site/lander_dem.h): poses from encoders through the head
// model, rectification, disparity ranges from the geometry, matching, ray casting or gridding.
#include "terranav/site/lander_dem.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/log.h"
#include "terranav/core/opencv.h"

namespace terranav::site {
namespace {

// Disparities (x16) of `own` invalid where its view has no raw pixel under it (coverage below
// full) or where its match, x + sign * d in the other view, has none.
void InvalidateUncovered(const Image<uint8_t>& own, const Image<uint8_t>& other, int sign,
                         Image<int16_t>& disparity_q4) {
  const int w = disparity_q4.width(), h = disparity_q4.height();
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      int16_t& d = disparity_q4(x, y);
      if (d == stereo::kInvalidDisparityQ4) continue;
      const int xm = static_cast<int>(std::lround(x + sign * (d / 16.0)));
      if (own(x, y) < 255 || xm < 0 || xm >= w || other(xm, y) < 255)
        d = stereo::kInvalidDisparityQ4;
    }
  }
}

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

// What the rectified left view of a pair sees inside a height band, within a ground range cap.
struct Footprint {
  double nearest_m = kInf, farthest_m = -kInf;  // ground range from the mast
  double disparity_min_px = kInf, disparity_max_px = -kInf;
  bool any() const { return disparity_max_px >= disparity_min_px; }
};

// Horizontal distance from the site origin of o + t d.
double GroundRange(const Eigen::Vector3d& o, const Eigen::Vector3d& d, double t) {
  return std::hypot(o.x() + t * d.x(), o.y() + t * d.y());
}

// Samples the rectified left image on a grid that includes every border pixel's row and column
// ends (the footprint's extremes lie on the border for a convex band, the interior samples guard
// the rest): each pixel's ray, the part of it with site z in [z_lo, z_hi] at ground range at most
// cap_m, its depths along the rectified optical axis and so its disparities
// d = f B / Z + (cx_left - cx_right).
Footprint FootprintOf(const Rigid3d& site_from_rect, const stereo::RectifiedRig& r, double z_lo,
                      double z_hi, double cap_m) {
  Footprint fp;
  const Eigen::Matrix3d rot = site_from_rect.RotationMatrix();
  const Eigen::Vector3d o = site_from_rect.translation();
  const double fb = r.f_px * r.baseline_m, offset = r.cx_left_px - r.cx_right_px;
  // 64 intervals a side: the footprint's ranges change smoothly over the image, so a finer grid
  // moves them by far less than the margin; every sample is two plane intersections.
  const int steps = 64;
  for (int iv = 0; iv <= steps; ++iv) {
    const double v = (r.height - 1) * static_cast<double>(iv) / steps;
    for (int iu = 0; iu <= steps; ++iu) {
      const double u = (r.width - 1) * static_cast<double>(iu) / steps;
      const Eigen::Vector3d d =
          rot * Eigen::Vector3d((u - r.cx_left_px) / r.f_px, (v - r.cy_px) / r.f_px, 1.0);
      // t is the depth along the rectified optical axis: the camera-frame direction has z = 1.
      double ta = 0, tb = kInf;
      if (std::abs(d.z()) < 1e-12) {
        if (o.z() < z_lo || o.z() > z_hi) continue;
      } else {
        const double t1 = (z_lo - o.z()) / d.z(), t2 = (z_hi - o.z()) / d.z();
        ta = std::max(0.0, std::min(t1, t2));
        tb = std::max(t1, t2);
      }
      // Ground range <= cap_m: |o_xy + t d_xy|^2 <= cap^2, a quadratic in t.
      const double a = d.x() * d.x() + d.y() * d.y();
      const double b = o.x() * d.x() + o.y() * d.y();
      const double c = o.x() * o.x() + o.y() * o.y() - cap_m * cap_m;
      if (a < 1e-18) {
        if (c > 0) continue;
      } else {
        const double disc = b * b - a * c;
        if (disc < 0) continue;
        const double root = std::sqrt(disc);
        ta = std::max(ta, (-b - root) / a);
        tb = std::min(tb, (-b + root) / a);
      }
      if (!(tb > ta) || !(tb > 0)) continue;
      ta = std::max(ta, 1e-6);  // the camera centre itself has no disparity
      fp.disparity_max_px = std::max(fp.disparity_max_px, fb / ta + offset);
      fp.disparity_min_px = std::min(fp.disparity_min_px, fb / tb + offset);
      // The ground range is convex in t: its maximum is at an end, its minimum at an end or at
      // the vertex -b / a.
      double nearest = std::min(GroundRange(o, d, ta), GroundRange(o, d, tb));
      if (a >= 1e-18) {
        const double tv = -b / a;
        if (tv > ta && tv < tb) nearest = std::min(nearest, GroundRange(o, d, tv));
      }
      fp.nearest_m = std::min(fp.nearest_m, nearest);
      fp.farthest_m =
          std::max(fp.farthest_m, std::max(GroundRange(o, d, ta), GroundRange(o, d, tb)));
    }
  }
  return fp;
}

// The matcher's largest span for images `width_px` wide: its options' own rule
// (StereoMatcherOptions::Validate, up to stereo::kMaxNumDisparities), asked rather than copied so
// that the pipeline follows the matcher.
int LargestSpan(const stereo::StereoMatcherOptions& base, int width_px) {
  int best = 0;
  for (int n = 16; n <= width_px; n += 16) {
    stereo::StereoMatcherOptions o = base;
    o.min_disparity = 0;
    o.num_disparities = n;
    try {
      o.Validate();
    } catch (const InvalidArgument&) {
      break;
    }
    best = n;
  }
  return best;
}

// 8-bit grey for the matcher (OpenCV's BGR2GRAY weights, as ReadGray8); grey passes through.
Image<uint8_t> ToGrey(const Image<uint8_t>& image) {
  if (image.channels() == 1) return image;
  Image<uint8_t> grey(image.width(), image.height());
  cv::Mat out = ToCvMat(grey.view());
  cv::cvtColor(ToCvMat(image.view()), out,
               image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

int FloorTo16(double v) { return static_cast<int>(std::floor(v / 16.0)) * 16; }
int CeilTo16(double v) { return static_cast<int>(std::ceil(v / 16.0)) * 16; }

// The pair's matcher range from its footprint (issue item 5): the band's disparities widened by
// the margin, not below the disparity at infinity, not above the image width (a larger disparity
// leaves the right image), min floored and the count rounded up to multiples of 16; a span over
// the matcher's limit is cut to the limit around the reference height's range.
void ChooseRange(const Footprint& band, const Footprint& reference, const stereo::RectifiedRig& r,
                 const LanderDemOptions& o, int max_span, LanderPairPlan& p) {
  const double offset = r.cx_left_px - r.cx_right_px;
  const double lo = std::max(band.disparity_min_px - o.disparity_margin_px, std::floor(offset));
  const double hi = std::min(band.disparity_max_px + o.disparity_margin_px, r.width - 1.0);
  TN_CHECK(hi >= lo, InvalidArgument,
           "pair r" << p.ring << " s" << p.segment << ": disparity range [" << lo << ", " << hi
                    << "] px is empty (the image is " << r.width << " px wide)");
  int min_d = FloorTo16(lo);
  int num = std::max(16, CeilTo16(hi - min_d + 1));
  if (min_d + num > r.width) min_d = r.width - num;  // keeps hi inside; min no longer a multiple
  p.needed_num_disparities = num;
  if (num > max_span) {
    const double centre = reference.any()
                              ? 0.5 * (reference.disparity_min_px + reference.disparity_max_px)
                              : 0.5 * (lo + hi);
    int clamped = FloorTo16(centre - 0.5 * max_span + 8);
    clamped = std::clamp(clamped, min_d, min_d + num - max_span);
    clamped = std::min(clamped, r.width - max_span);
    char line[320];
    std::snprintf(line, sizeof(line),
                  "lander DEM: pair r%d s%02d needs disparities [%d, %d) for heights [%g, %g] m "
                  "but the matcher spans at most %d px: matching [%d, %d), centred on the "
                  "reference height's range; ground outside it may stay UNSEEN",
                  p.ring, p.segment, min_d, min_d + num, o.band_min_m, o.band_max_m, max_span,
                  clamped, clamped + max_span);
    TN_LOG(kWarning, line);
    p.span_clamped = true;
    min_d = clamped;
    num = max_span;
  }
  p.min_disparity_px = min_d;
  p.num_disparities = num;
}

}  // namespace

std::string_view DemMethodName(DemMethod method) {
  switch (method) {
    case DemMethod::kVerticalLine:
      return "vertical-line";
    case DemMethod::kGridding:
      return "gridding";
  }
  return "?";
}

DemMethod ParseDemMethod(std::string_view text, std::string_view field) {
  for (DemMethod m : {DemMethod::kVerticalLine, DemMethod::kGridding}) {
    if (text == DemMethodName(m)) return m;
  }
  TN_THROW(InvalidArgument, field << "=" << text << ": must be vertical-line or gridding");
}

void LanderDemOptions::Validate() const {
  TN_OPTIONS_SCOPE("LanderDemOptions");
  TN_CHECK_OPTION_GT(posting_m, 0);
  TN_CHECK_OPTION_GT(max_range_m, 0);
  TN_CHECK_OPTION(band_min_m < band_max_m, band_min_m, "must be below band_max_m=" << band_max_m);
  TN_CHECK_OPTION(std::isfinite(band_max_m), band_max_m, "must be finite");
  TN_CHECK_OPTION_GE(disparity_margin_px, 0);
  TN_CHECK_OPTION_IN(max_cells, 1, 1ll << 40);
  if (bounds_m) {
    const std::array<double, 4>& b = *bounds_m;
    TN_CHECK(std::isfinite(b[0]) && std::isfinite(b[1]) && std::isfinite(b[2]) &&
                 std::isfinite(b[3]) && b[0] < b[2] && b[1] < b[3],
             InvalidArgument,
             "LanderDemOptions.bounds_m=" << b[0] << "," << b[1] << "," << b[2] << "," << b[3]
                                          << ": must be finite xmin,ymin,xmax,ymax with xmin < "
                                             "xmax and ymin < ymax");
  }
  stereo.Validate();
  raycast.Validate();
  gridding.Validate();
}

LanderDemPlan PlanLanderDem(const DatasetManifest& manifest, const DatasetPanTiltHead& head,
                            const LanderDemOptions& options) {
  options.Validate();
  const std::string& file = manifest.folder;
  TN_CHECK(manifest.scenario == "lander", InvalidArgument,
           file << ": scenario '" << manifest.scenario
                << "' is not a lander acquisition (terranav dem needs scenario 'lander')");
  TN_CHECK(!manifest.pairs.empty(), InvalidArgument, file << ": field 'pairs' holds no pair");
  LanderDemPlan plan;
  plan.head = head;
  try {
    head.rig.Validate("head.rig");
    plan.rectified = stereo::ComputeRectifiedRig(head.rig, options.rectify);
  } catch (const InvalidArgument& e) {
    TN_THROW(InvalidArgument, "head model: " << e.what());
  }
  const stereo::RectifiedRig& r = plan.rectified;
  plan.max_num_disparities = LargestSpan(options.stereo, r.width);
  TN_CHECK(plan.max_num_disparities >= 16, InvalidArgument,
           "head.rig: rectified images " << r.width << " px wide leave no disparity range");
  const Rigid3d left_from_rect(Eigen::Matrix3d(r.rectified_from_left.transpose()),
                               Eigen::Vector3d::Zero());
  double farthest_m = 0;
  for (const DatasetLanderPair& pair : manifest.pairs) {
    LanderPairPlan p;
    p.ring = pair.ring;
    p.segment = pair.segment;
    p.pan_encoder_rad = pair.pan_encoder_rad;
    p.tilt_encoder_rad = pair.tilt_encoder_rad;
    const Rigid3d site_from_head = SiteFromHead(head, pair.pan_encoder_rad, pair.tilt_encoder_rad);
    p.site_from_left_camera = site_from_head * head.head_from_left_camera;
    p.site_from_right_camera = site_from_head * head.head_from_right_camera;
    p.site_from_rect_left = p.site_from_left_camera * left_from_rect;
    const Footprint band = FootprintOf(p.site_from_rect_left, r, options.band_min_m,
                                       options.band_max_m, options.max_range_m);
    const double ref_z = options.raycast.reference_height_m;
    const Footprint reference = FootprintOf(p.site_from_rect_left, r, std::min(ref_z, ref_z - 1e-3),
                                            ref_z + 1e-3, options.max_range_m);
    p.nearest_range_m = band.any() ? band.nearest_m : kNaN;
    p.farthest_range_m = band.any() ? band.farthest_m : kNaN;
    p.reference_farthest_range_m = reference.any() ? reference.farthest_m : kNaN;
    if (reference.any()) farthest_m = std::max(farthest_m, reference.farthest_m);
    if (band.any()) {
      p.disparity_min_px = band.disparity_min_px;
      p.disparity_max_px = band.disparity_max_px;
      ChooseRange(band, reference, r, options, plan.max_num_disparities, p);
    } else {
      // Sees no ground in the band (it looks above the horizon): match the smallest range at
      // infinity; its disparities fall outside the grid's heights and are not used.
      p.disparity_min_px = p.disparity_max_px = kNaN;
      p.min_disparity_px = FloorTo16(r.cx_left_px - r.cx_right_px);
      p.num_disparities = 16;
      p.needed_num_disparities = 16;
    }
    plan.pairs.push_back(p);
  }
  if (options.bounds_m) {
    const std::array<double, 4>& b = *options.bounds_m;
    plan.grid =
        terrain::DemGrid::FromBounds(b[0], b[1], b[2], b[3], options.posting_m, options.max_cells);
  } else {
    TN_CHECK(farthest_m > 0, InvalidArgument,
             file << ": no pair sees the ground at the reference height "
                  << options.raycast.reference_height_m << " m within " << options.max_range_m
                  << " m of the mast (give --bounds-m)");
    plan.grid = terrain::DemGrid::FromBounds(-farthest_m, -farthest_m, farthest_m, farthest_m,
                                             options.posting_m, options.max_cells);
  }
  return plan;
}

LanderDemResult ComputeLanderDem(const DatasetManifest& manifest, const LanderDemPlan& plan,
                                 const LanderDemOptions& options, Backend backend,
                                 std::shared_ptr<gpu::Context> context,
                                 const LanderDemProgress& progress) {
  options.Validate();
  TN_CHECK(plan.pairs.size() == manifest.pairs.size(), InvalidArgument,
           "ComputeLanderDem: the plan has " << plan.pairs.size() << " pairs, the manifest "
                                             << manifest.pairs.size());
  auto say = [&](const std::string& line) {
    if (progress) progress(line);
  };
  LanderDemResult res;
  const stereo::StereoRectifier rectifier(plan.head.rig,
                                          options.rectify);  // built once for every pair
  const stereo::RectifiedRig& rect = rectifier.rectified();
  const int w = plan.head.rig.left.width, h = plan.head.rig.left.height;
  // One matcher per distinct range, kept for the pairs that share it (a Vulkan matcher builds its
  // kernels when it is created).
  std::map<std::pair<int, int>, std::unique_ptr<stereo::StereoMatcher>> matchers;
  // Where each rectified view has raw pixels under it: with alpha > 0 the rectified images carry
  // borders that no raw pixel covers, uniform black that the matcher would match with anything
  // (outliers of metres in both methods). Disparities there, or whose match falls there, are
  // invalid.
  Image<uint8_t> covered_left, covered_right;
  if (!rectifier.passthrough()) {
    const Image<uint8_t> full(w, h, 1, 255);
    rectifier.Rectify(full, full, covered_left, covered_right);
  }
  std::vector<RayCastPair> pairs(plan.pairs.size());
  for (size_t i = 0; i < plan.pairs.size(); ++i) {
    const LanderPairPlan& p = plan.pairs[i];
    const DatasetLanderPair& in = manifest.pairs[i];
    Image<uint8_t> left, right;
    {
      ScopedStageTimer t(res.timing, "read");
      left = ReadImage8(in.left_image);
      right = ReadImage8(in.right_image);
    }
    for (const auto& [image, path] :
         {std::pair<const Image<uint8_t>*, const std::string*>{&left, &in.left_image},
          {&right, &in.right_image}}) {
      TN_CHECK(image->width() == w && image->height() == h, InvalidArgument,
               *path << ": " << image->width() << "x" << image->height()
                     << " px, but the head model's rig is calibrated for " << w << "x" << h);
    }
    Image<uint8_t> grey_left = ToGrey(left), grey_right = ToGrey(right);
    right = Image<uint8_t>();  // only the left raw image may be kept (the texture)
    Image<uint8_t> rect_left, rect_right;
    {
      ScopedStageTimer t(res.timing, "rectify");
      if (rectifier.passthrough()) {
        rect_left = std::move(grey_left);
        rect_right = std::move(grey_right);
      } else {
        rectifier.Rectify(grey_left, grey_right, rect_left, rect_right);
      }
    }
    Image<int16_t> disp_left(rect.width, rect.height), disp_right(rect.width, rect.height);
    {
      ScopedStageTimer t(res.timing, "stereo");
      std::unique_ptr<stereo::StereoMatcher>& m = matchers[{p.min_disparity_px, p.num_disparities}];
      if (!m) {
        stereo::StereoMatcherOptions so = options.stereo;
        so.min_disparity = p.min_disparity_px;
        so.num_disparities = p.num_disparities;
        m = stereo::StereoMatcher::Create(so, backend, context);
      }
      m->Compute(rect_left, rect_right, disp_left, disp_right.view());
      if (!covered_left.empty()) {
        InvalidateUncovered(covered_left, covered_right, -1, disp_left);
        InvalidateUncovered(covered_right, covered_left, +1, disp_right);
      }
      res.stereo_backend = m->backend();
      res.stereo_device = m->device_name();
    }
    RayCastPair& rp = pairs[i];
    rp.ring = p.ring;
    rp.segment = p.segment;
    rp.rig = rect;
    rp.site_from_rect_left = p.site_from_rect_left;
    rp.disparity_left_px = stereo::DisparityQ4ToFloat(disp_left);
    rp.disparity_right_px = stereo::DisparityQ4ToFloat(disp_right);
    res.density.push_back(stereo::DisparityDensity(disp_left));
    if (options.texture_views) {
      TextureView v;
      v.image = std::move(left);
      v.camera = plan.head.rig.left;
      v.site_from_camera = p.site_from_left_camera;
      res.views.push_back(std::move(v));
    }
    char line[200];
    std::snprintf(line, sizeof(line),
                  "dem: pair %zu/%zu (r%d s%02d): disparities [%d, %d)%s, density %.1f%%", i + 1,
                  plan.pairs.size(), p.ring, p.segment, p.min_disparity_px,
                  p.min_disparity_px + p.num_disparities, p.span_clamped ? " (clamped)" : "",
                  100.0 * res.density.back());
    say(line);
  }
  {
    char line[200];
    std::snprintf(line, sizeof(line),
                  "dem: rectified and matched %zu pairs (read %.0f ms, rectify %.0f ms, stereo "
                  "%.0f ms on %s)",
                  pairs.size(), res.timing.Get("read"), res.timing.Get("rectify"),
                  res.timing.Get("stereo"), res.stereo_device.c_str());
    say(line);
  }
  const std::string stage = options.method == DemMethod::kVerticalLine ? "raycast" : "gridding";
  {
    char line[200];
    std::snprintf(line, sizeof(line), "dem: %s on %dx%d cells at %.3f m", stage.c_str(),
                  plan.grid.width, plan.grid.height, plan.grid.posting_m);
    say(line);
  }
  TimingReport inner;
  {
    ScopedStageTimer t(res.timing, stage);
    if (options.method == DemMethod::kVerticalLine) {
      res.dem = RayCastDem(pairs, plan.grid, options.raycast, backend, context, &inner);
    } else {
      res.dem = GridPointsDem(pairs, plan.grid, options.gridding, &inner);
    }
  }
  for (const StageTiming& s : inner.stages()) res.timing.Add(stage + "/" + s.stage, s.ms);
  res.dem.crs_wkt = manifest.site_crs_wkt;
  {
    char line[200];
    std::snprintf(line, sizeof(line), "dem: %s %.0f ms, %lld of %lld cells seen", stage.c_str(),
                  res.timing.Get(stage), res.dem.seen_cells(), plan.grid.cells());
    say(line);
  }
  return res;
}

}  // namespace terranav::site
