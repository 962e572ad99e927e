// The DEM accuracy metrics of issue 12 (definitions in dem_metrics.h).
#include "dem_metrics.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "terranav/core/camera.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "terranav/core/transform.h"
#include "terranav/terrain/dem_reader.h"

namespace terranav::site::dem_eval {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

double Share(long long num, long long den) {
  return den > 0 ? static_cast<double>(num) / static_cast<double>(den) : kNaN;
}

// Distance [posts] from every post to the nearest post where `mask` is 0 (OpenCV's exact
// Euclidean transform; the outside of the grid counts as far away).
cv::Mat DistanceToZero(const cv::Mat& mask) {
  cv::Mat dist;
  cv::distanceTransform(mask, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE, CV_32F);
  return dist;
}

struct BandAccumulator {
  BandMetrics m;
  std::vector<double> abs_errors;
  double sum_sq = 0, sum_sq_visible = 0;
  long long n_visible_errors = 0;
};

}  // namespace

double DemTruth::HeightAt(double x_m, double y_m) const {
  const double u = (x_m - x0_m) / posting_m, v = (y0_m - y_m) / posting_m;
  const int w = height_m.width(), h = height_m.height();
  if (!(u >= 0 && v >= 0 && u <= w - 1 && v <= h - 1)) return kNaN;
  // The renderer's surface (sim/terrain.h, Terrain::HeightAt): the truth cell split along its
  // north-west (c, r) to south-east (c + 1, r + 1) diagonal, linear on each triangle.
  const int c = std::min(static_cast<int>(std::floor(u)), w - 2);
  const int r = std::min(static_cast<int>(std::floor(v)), h - 2);
  const double fu = u - c, fv = v - r;
  const double h00 = height_m(c, r), h10 = height_m(c + 1, r), h01 = height_m(c, r + 1),
               h11 = height_m(c + 1, r + 1);
  if (fu >= fv) return h00 + fu * (h10 - h00) + fv * (h11 - h10);
  return h00 + fv * (h01 - h00) + fu * (h11 - h01);
}

DemTruth ReadDemTruth(const std::string& dir) {
  const std::string truth_path = dir + "/truth.json";
  const nlohmann::json t = ParseJsonText(ReadFileToString(truth_path), truth_path);
  TN_CHECK(t.contains("terrain") && t.contains("visibility") && t.contains("head"), IoError,
           truth_path << ": needs 'terrain', 'visibility' and 'head' (a lander dataset)");
  DemTruth truth;
  const nlohmann::json& terrain = t["terrain"];
  truth.x0_m = terrain.at("origin_x_m").get<double>();
  truth.y0_m = terrain.at("origin_y_m").get<double>();
  truth.posting_m = terrain.at("posting_m").get<double>();
  TN_CHECK(truth.posting_m > 0, IoError,
           truth_path << ": field 'terrain.posting_m'=" << truth.posting_m << ": must be > 0");
  const nlohmann::json& axis_point = t["head"].at("pan_axis").at("point_m");
  truth.mast_x_m = axis_point.at(0).get<double>();
  truth.mast_y_m = axis_point.at(1).get<double>();

  auto read = [&](const std::string& rel) {
    const std::string path = dir + "/" + rel;
    terrain::DemReader reader(path);
    const terrain::DemInfo& info = reader.info();
    // Posts are pixel centres: the geotransform's corner is half a posting out.
    TN_CHECK(info.has_geotransform &&
                 std::abs(info.geotransform[0] + 0.5 * truth.posting_m - truth.x0_m) < 1e-6 &&
                 std::abs(info.geotransform[3] - 0.5 * truth.posting_m - truth.y0_m) < 1e-6 &&
                 std::abs(info.geotransform[1] - truth.posting_m) < 1e-9,
             IoError, path << ": geotransform disagrees with " << truth_path << " 'terrain'");
    return reader.ReadHeights();
  };
  const Image<double> heights = read(terrain.at("file").get<std::string>());
  const Image<double> visible = read(t["visibility"].at("file").get<std::string>());
  TN_CHECK(visible.width() == heights.width() && visible.height() == heights.height(), IoError,
           dir << "/truth: visibility " << visible.width() << "x" << visible.height()
               << " and terrain " << heights.width() << "x" << heights.height() << " differ");
  const int w = heights.width(), h = heights.height();
  truth.height_m = Image<float>(w, h);
  truth.visible = Image<uint8_t>(heights.width(), heights.height());
  for (int r = 0; r < heights.height(); ++r) {
    for (int c = 0; c < heights.width(); ++c) {
      truth.height_m(c, r) = static_cast<float>(heights(c, r));
      truth.visible(c, r) = visible(c, r) > 0.5 ? 1 : 0;
    }
  }

  // Imaged posts: the surface point inside either image of any pair (occlusion ignored).
  const StereoRig rig = RigFromJsonText(t["head"].at("rig").dump(), truth_path + " head.rig");
  truth.imaged = Image<uint8_t>(w, h, 1, 0);
  auto pose = [&](const nlohmann::json& j) {
    const nlohmann::json& q = j.at("rotation_wxyz");
    const nlohmann::json& tr = j.at("translation_m");
    return Rigid3d(
        Eigen::Quaterniond(q.at(0).get<double>(), q.at(1).get<double>(), q.at(2).get<double>(),
                           q.at(3).get<double>())
            .normalized(),
        Eigen::Vector3d(tr.at(0).get<double>(), tr.at(1).get<double>(), tr.at(2).get<double>()));
  };
  auto inside = [](const PinholeCamera& cam, const Rigid3d& cam_from_site,
                   const Eigen::Vector3d& p) {
    const Eigen::Vector3d q = cam_from_site * p;
    if (q.z() <= 0) return false;
    const Eigen::Vector2d px = cam.Project(q);
    return px.x() >= -0.5 && px.y() >= -0.5 && px.x() < cam.width - 0.5 &&
           px.y() < cam.height - 0.5;
  };
  for (const nlohmann::json& pair : t.at("pairs")) {
    const nlohmann::json& poses = pair.at("poses");
    const Rigid3d left_from_site = pose(poses.at("site_from_left_camera")).Inverse();
    const Rigid3d right_from_site = pose(poses.at("site_from_right_camera")).Inverse();
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        if (truth.imaged(c, r) || !std::isfinite(truth.height_m(c, r))) continue;
        const Eigen::Vector3d p(truth.x0_m + c * truth.posting_m, truth.y0_m - r * truth.posting_m,
                                truth.height_m(c, r));
        if (inside(rig.left, left_from_site, p) || inside(rig.right, right_from_site, p)) {
          truth.imaged(c, r) = 1;
        }
      }
    }
  }

  // The rectified overlap (the simulator's rectified views share one camera: cx_left = cx_right).
  const nlohmann::json& rect = t.at("rectified");
  const PinholeCamera rect_cam =
      CameraFromJsonText(rect.at("camera").dump(), truth_path + " rectified.camera");
  const double fb = rect_cam.fx * rect.at("baseline_m").get<double>(), border = 2;
  truth.rectified_overlap = Image<uint8_t>(w, h, 1, 0);
  for (const nlohmann::json& pair : t.at("pairs")) {
    const Rigid3d rect_from_site = pose(pair.at("poses").at("site_from_rect_left")).Inverse();
    for (int r = 0; r < h; ++r) {
      for (int c = 0; c < w; ++c) {
        if (truth.rectified_overlap(c, r) || !std::isfinite(truth.height_m(c, r))) continue;
        const Eigen::Vector3d q = rect_from_site * Eigen::Vector3d(truth.x0_m + c * truth.posting_m,
                                                                   truth.y0_m - r * truth.posting_m,
                                                                   truth.height_m(c, r));
        if (q.z() <= 0) continue;
        const double u = rect_cam.fx * q.x() / q.z() + rect_cam.cx;
        const double v = rect_cam.fy * q.y() / q.z() + rect_cam.cy;
        const double u_right = u - fb / q.z();
        const double u_max = rect_cam.width - 1 - border, v_max = rect_cam.height - 1 - border;
        if (u >= border && u <= u_max && u_right >= border && u_right <= u_max && v >= border &&
            v <= v_max) {
          truth.rectified_overlap(c, r) = 1;
        }
      }
    }
  }
  return truth;
}

double BandMetrics::completeness() const { return Share(visible_filled, visible); }
double BandMetrics::completeness_all() const { return Share(visible_all_filled, visible_all); }
double BandMetrics::completeness_overlap() const {
  return Share(visible_overlap_filled, visible_overlap);
}
double BandMetrics::occlusion() const { return Share(hidden_unseen, hidden); }
double BandMetrics::occlusion_all() const { return Share(hidden_all_unseen, hidden_all); }
double BandMetrics::sigma_calibration() const { return Share(within_sigma, sigma_cells); }

const BandMetrics& DemMetrics::Band(double r0_m, double r1_m) const {
  for (const BandMetrics& b : bands) {
    if (b.r0_m == r0_m && b.r1_m == r1_m) return b;
  }
  TN_CHECK(false, InvalidArgument, "DemMetrics: no band [" << r0_m << ", " << r1_m << ")");
  return bands.front();  // not reached
}

DemMetrics EvaluateDem(const terrain::SiteDem& dem, const DemTruth& truth,
                       const DemMetricsOptions& options) {
  const int tw = truth.height_m.width(), th = truth.height_m.height();
  TN_CHECK(tw >= 2 && th >= 2 && truth.visible.width() == tw && truth.visible.height() == th,
           InvalidArgument,
           "EvaluateDem: truth heights " << tw << "x" << th << " and visibility "
                                         << truth.visible.width() << "x" << truth.visible.height()
                                         << " must be equal and at least 2x2");
  TN_CHECK(truth.posting_m > 0, InvalidArgument,
           "EvaluateDem: truth.posting_m=" << truth.posting_m << ": must be > 0");
  TN_CHECK(options.visible_margin_m >= 0 && options.hidden_margin_m >= 0, InvalidArgument,
           "DemMetricsOptions: margins " << options.visible_margin_m << ", "
                                         << options.hidden_margin_m << " must be >= 0");
  TN_CHECK(dem.grid.posting_m > 0 && dem.grid.width > 0 && dem.grid.height > 0, InvalidArgument,
           "EvaluateDem: dem.grid posting " << dem.grid.posting_m << " m, " << dem.grid.width << "x"
                                            << dem.grid.height << " cells: must be > 0");
  const int dw = dem.grid.width, dh = dem.grid.height;
  TN_CHECK(dem.height_m.width() == dw && dem.height_m.height() == dh &&
               (dem.sigma_m.empty() || (dem.sigma_m.width() == dw && dem.sigma_m.height() == dh)),
           InvalidArgument, "EvaluateDem: dem bands must have the grid's size " << dw << "x" << dh);
  std::vector<BandAccumulator> acc(options.bands.size());
  for (size_t i = 0; i < options.bands.size(); ++i) {
    const auto [r0, r1] = options.bands[i];
    TN_CHECK(
        r1 > r0 && r0 >= 0, InvalidArgument,
        "DemMetricsOptions.bands[" << i << "]=[" << r0 << ", " << r1 << "): need 0 <= r0 < r1");
    acc[i].m.r0_m = r0;
    acc[i].m.r1_m = r1;
  }

  // Distances on the truth grid: for visible posts to the nearest hidden one, for hidden posts to
  // the nearest visible one.
  TN_CHECK(truth.rectified_overlap.empty() ||
               (truth.rectified_overlap.width() == tw && truth.rectified_overlap.height() == th),
           InvalidArgument,
           "EvaluateDem: truth.rectified_overlap must be empty or " << tw << "x" << th);
  TN_CHECK(truth.imaged.empty() || (truth.imaged.width() == tw && truth.imaged.height() == th),
           InvalidArgument,
           "EvaluateDem: truth.imaged " << truth.imaged.width() << "x" << truth.imaged.height()
                                        << " must be empty or " << tw << "x" << th);
  cv::Mat visible_mask(th, tw, CV_8U), hidden_mask(th, tw, CV_8U);
  DemMetrics out;
  auto post_range = [&](int c, int r) {
    return std::hypot(truth.x0_m + c * truth.posting_m - truth.mast_x_m,
                      truth.y0_m - r * truth.posting_m - truth.mast_y_m);
  };
  // The simulator's visibility square, |x|, |y| <= reach about the site origin (src/sim/lander.cc),
  // estimated by the visible post farthest from the origin in that norm.
  double reach_m = 0;
  for (int r = 0; r < th; ++r) {
    for (int c = 0; c < tw; ++c) {
      const bool v = truth.visible(c, r) != 0;
      visible_mask.at<uint8_t>(r, c) = v ? 1 : 0;
      hidden_mask.at<uint8_t>(r, c) = v ? 0 : 1;
      if (v) {
        out.field_radius_m = std::max(out.field_radius_m, post_range(c, r));
        reach_m = std::max({reach_m, std::abs(truth.x0_m + c * truth.posting_m),
                            std::abs(truth.y0_m - r * truth.posting_m)});
      }
    }
  }
  auto in_field = [&](int c, int r) {
    return std::abs(truth.x0_m + c * truth.posting_m) <= reach_m &&
           std::abs(truth.y0_m - r * truth.posting_m) <= reach_m &&
           post_range(c, r) <= out.field_radius_m && (truth.imaged.empty() || truth.imaged(c, r));
  };
  for (int r = 0; r < th; ++r) {
    for (int c = 0; c < tw; ++c) out.field_posts += in_field(c, r);
  }
  const cv::Mat visible_to_hidden = DistanceToZero(visible_mask);
  const cv::Mat hidden_to_visible = DistanceToZero(hidden_mask);

  for (int row = 0; row < dh; ++row) {
    for (int col = 0; col < dw; ++col) {
      const double x = dem.grid.X(col), y = dem.grid.Y(row);
      const double truth_h = truth.HeightAt(x, y);
      if (!std::isfinite(truth_h)) continue;
      const int pc = static_cast<int>(std::lround((x - truth.x0_m) / truth.posting_m));
      const int pr = static_cast<int>(std::lround((truth.y0_m - y) / truth.posting_m));
      const bool visible = truth.visible(pc, pr) != 0;
      const double margin_m =
          (visible ? visible_to_hidden : hidden_to_visible).at<float>(pr, pc) * truth.posting_m;
      const double range_m = std::hypot(x - truth.mast_x_m, y - truth.mast_y_m);
      const double h = dem.height_m(col, row);
      const bool seen = std::isfinite(h);
      const double err = h - truth_h;
      const double sigma = dem.sigma_m.empty() ? kNaN : dem.sigma_m(col, row);
      // A distance transform value is a distance between post centres; compare with a tolerance
      // so that 2 posts of 4 cm count as 8 cm despite float rounding.
      const bool core = margin_m >= (visible ? options.visible_margin_m : options.hidden_margin_m) -
                                        1e-6 * truth.posting_m;
      for (BandAccumulator& a : acc) {
        if (range_m < a.m.r0_m || range_m >= a.m.r1_m) continue;
        BandMetrics& m = a.m;
        if (seen) {
          ++m.height_cells;
          a.abs_errors.push_back(std::abs(err));
          a.sum_sq += err * err;
          if (std::isfinite(sigma)) {
            ++m.sigma_cells;
            if (std::abs(err) <= sigma) ++m.within_sigma;
          }
        }
        if (visible) {
          ++m.visible_all;
          m.visible_all_filled += seen;
          if (core) {
            ++m.visible;
            m.visible_filled += seen;
            if (!truth.rectified_overlap.empty() && truth.rectified_overlap(pc, pr)) {
              ++m.visible_overlap;
              m.visible_overlap_filled += seen;
            }
            if (seen) {
              a.sum_sq_visible += err * err;
              ++a.n_visible_errors;
            }
          }
        } else if (in_field(pc, pr)) {
          ++m.hidden_all;
          m.hidden_all_unseen += !seen;
          if (core) {
            ++m.hidden;
            m.hidden_unseen += !seen;
          }
        }
      }
    }
  }
  for (BandAccumulator& a : acc) {
    BandMetrics& m = a.m;
    const size_t n = a.abs_errors.size();
    if (n == 0) {
      m.rms_m = m.p95_m = m.max_m = kNaN;
    } else {
      m.rms_m = std::sqrt(a.sum_sq / static_cast<double>(n));
      const size_t rank = static_cast<size_t>(std::ceil(0.95 * static_cast<double>(n)));
      std::nth_element(a.abs_errors.begin(), a.abs_errors.begin() + (rank - 1), a.abs_errors.end());
      m.p95_m = a.abs_errors[rank - 1];
      m.max_m = *std::max_element(a.abs_errors.begin(), a.abs_errors.end());
    }
    m.rms_visible_m = a.n_visible_errors > 0
                          ? std::sqrt(a.sum_sq_visible / static_cast<double>(a.n_visible_errors))
                          : kNaN;
    out.bands.push_back(m);
  }
  return out;
}

std::string FormatDemTable(const std::string& method, const DemMetrics& m) {
  std::ostringstream s;
  auto pct = [&](double v) {
    std::ostringstream p;
    if (std::isfinite(v)) {
      p << std::fixed << std::setprecision(1) << 100 * v;
    } else {
      p << "-";
    }
    return p.str();
  };
  auto cm = [&](double v) {
    std::ostringstream p;
    if (std::isfinite(v)) {
      p << std::fixed << std::setprecision(2) << 100 * v;
    } else {
      p << "-";
    }
    return p.str();
  };
  s << "method " << method << " (field radius " << std::fixed << std::setprecision(2)
    << m.field_radius_m << " m)\n";
  s << std::left << std::setw(9) << "band_m" << std::right << std::setw(9) << "cells"
    << std::setw(9) << "rms_cm" << std::setw(9) << "p95_cm" << std::setw(9) << "max_cm"
    << std::setw(9) << "compl%" << std::setw(10) << "compl_all" << std::setw(9) << "occl%"
    << std::setw(10) << "occl_all" << std::setw(9) << "sigma%" << std::setw(9) << "compl_ov"
    << "\n";
  for (const BandMetrics& b : m.bands) {
    std::ostringstream band;
    band << b.r0_m << "-" << b.r1_m;
    s << std::left << std::setw(9) << band.str() << std::right << std::setw(9) << b.height_cells
      << std::setw(9) << cm(b.rms_m) << std::setw(9) << cm(b.p95_m) << std::setw(9) << cm(b.max_m)
      << std::setw(9) << pct(b.completeness()) << std::setw(10) << pct(b.completeness_all())
      << std::setw(9) << pct(b.occlusion()) << std::setw(10) << pct(b.occlusion_all())
      << std::setw(9) << pct(b.sigma_calibration()) << std::setw(9) << pct(b.completeness_overlap())
      << "\n";
  }
  return s.str();
}

std::string DemMetricsJson(const DemMetrics& m) {
  auto num = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(); };
  nlohmann::json bands = nlohmann::json::array();
  for (const BandMetrics& b : m.bands) {
    bands.push_back({{"r0_m", b.r0_m},
                     {"r1_m", b.r1_m},
                     {"height_cells", b.height_cells},
                     {"rms_m", num(b.rms_m)},
                     {"p95_m", num(b.p95_m)},
                     {"max_m", num(b.max_m)},
                     {"rms_visible_m", num(b.rms_visible_m)},
                     {"completeness", num(b.completeness())},
                     {"completeness_all", num(b.completeness_all())},
                     {"completeness_overlap", num(b.completeness_overlap())},
                     {"visible_cells_overlap", b.visible_overlap},
                     {"occlusion", num(b.occlusion())},
                     {"occlusion_all", num(b.occlusion_all())},
                     {"sigma_calibration", num(b.sigma_calibration())},
                     {"visible_cells", b.visible},
                     {"visible_cells_all", b.visible_all},
                     {"hidden_cells", b.hidden},
                     {"hidden_cells_all", b.hidden_all},
                     {"sigma_cells", b.sigma_cells}});
  }
  return nlohmann::json{
      {"field_radius_m", m.field_radius_m}, {"field_posts", m.field_posts}, {"bands", bands}}
      .dump();
}

}  // namespace terranav::site::dem_eval
