// Travel cost map (terranav/plan/cost_map.h): the lander paper's TCM from a DEM.
#include "terranav/plan/cost_map.h"

#include <gdal_priv.h>
#include <ogr_spatialref.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <memory>
#include <opencv2/imgproc.hpp>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/opencv.h"
#include "terranav/core/thread_pool.h"
#include "terranav/terrain/dem_reader.h"

namespace terranav::plan {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
}

bool ElevationGrid::Contains(double x_m, double y_m) const {
  const double c = Col(x_m), r = Row(y_m);
  return c >= 0 && r >= 0 && c <= width() - 1 && r <= height() - 1;
}

double ElevationGrid::HeightAt(double x_m, double y_m) const {
  if (!Contains(x_m, y_m)) return kNaN;
  const double c = Col(x_m), r = Row(y_m);
  const int c0 = std::min(static_cast<int>(c), width() - 2 < 0 ? 0 : width() - 2);
  const int r0 = std::min(static_cast<int>(r), height() - 2 < 0 ? 0 : height() - 2);
  const int c1 = std::min(c0 + 1, width() - 1), r1 = std::min(r0 + 1, height() - 1);
  const double fc = c - c0, fr = r - r0;
  const double h[4] = {height_m(c0, r0), height_m(c1, r0), height_m(c0, r1), height_m(c1, r1)};
  const double wt[4] = {(1 - fr) * (1 - fc), (1 - fr) * fc, fr * (1 - fc), fr * fc};
  double sum = 0, wsum = 0;
  for (int k = 0; k < 4; ++k) {
    if (std::isfinite(h[k])) sum += wt[k] * h[k], wsum += wt[k];
  }
  return wsum > 0 ? sum / wsum : kNaN;
}

ElevationGrid ReadElevationGrid(const std::string& path) {
  const terrain::DemReader dem(path);
  GDALDataset* ds = &dem.dataset();
  const terrain::DemInfo& info = dem.info();
  TN_CHECK(info.has_geotransform, IoError, path << ": has no geotransform (georeferencing)");
  const auto& gt = info.geotransform;
  TN_CHECK(
      gt[2] == 0 && gt[4] == 0 && gt[1] > 0 && gt[5] < 0 && std::abs(gt[1] + gt[5]) <= 1e-6 * gt[1],
      IoError,
      path << ": must be north-up with square cells (geotransform " << gt[1] << ", " << gt[2]
           << ", " << gt[4] << ", " << gt[5] << ")");
  const OGRSpatialReference* srs = ds->GetSpatialRef();
  TN_CHECK(srs != nullptr, IoError,
           path << ": has no CRS; planning needs metres (a projected CRS or the site frame)");
  TN_CHECK(!srs->IsGeographic(), IoError,
           path << ": CRS is geographic (degrees); planning needs metres: reproject it to a "
                   "projected CRS (e.g. gdalwarp -t_srs with a UTM zone or the site frame)");
  TN_CHECK(srs->IsProjected() || srs->IsLocal(), IoError,
           path << ": CRS is neither projected nor local; planning needs metres");
  const double unit_m = srs->GetLinearUnits();
  TN_CHECK(std::abs(unit_m - 1) < 1e-9, IoError,
           path << ": CRS linear unit is " << unit_m << " m, not metres; reproject it to metres");
  ElevationGrid g;
  g.posting_m = gt[1];
  g.x0_m = gt[0] + 0.5 * gt[1];
  g.y0_m = gt[3] + 0.5 * gt[5];
  g.height_m = dem.ReadHeights();
  size_t valid = 0;
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) valid += std::isfinite(g.height_m(x, y)) ? 1 : 0;
  }
  TN_CHECK(valid > 0, IoError, path << ": band 1 holds no valid height (all nodata)");
  if (ds->GetRasterCount() >= 2) {
    GDALRasterBand* band = ds->GetRasterBand(2);
    std::string desc = band->GetDescription();
    std::transform(desc.begin(), desc.end(), desc.begin(), ::tolower);
    if (desc.find("sigma") != std::string::npos) {
      g.sigma_m = Image<double>(g.width(), g.height());
      TN_CHECK(band->RasterIO(GF_Read, 0, 0, g.width(), g.height(), g.sigma_m.data(), g.width(),
                              g.height(), GDT_Float64, 0, 0) == CE_None,
               IoError, path << ": band 2 (sigma) unreadable (" << terrain::LastGdalError() << ")");
      int has_nd = 0;
      const double nd = band->GetNoDataValue(&has_nd);
      for (int y = 0; y < g.height(); ++y) {
        for (int x = 0; x < g.width(); ++x) {
          double& s = g.sigma_m(x, y);
          if ((has_nd && s == nd) || !std::isfinite(s) || s < 0) s = kNaN;
        }
      }
    }
  }
  if (char* wkt = nullptr; srs->exportToWkt(&wkt) == OGRERR_NONE && wkt != nullptr) {
    g.crs_wkt = wkt;
    CPLFree(wkt);
  }
  return g;
}

int FillSmallGaps(ElevationGrid* dem, int min_seen_neighbours, int max_passes) {
  TN_CHECK(min_seen_neighbours >= 1 && min_seen_neighbours <= 8, InvalidArgument,
           "FillSmallGaps: min_seen_neighbours=" << min_seen_neighbours << ": must be in [1, 8]");
  TN_CHECK(max_passes >= 1, InvalidArgument,
           "FillSmallGaps: max_passes=" << max_passes << ": must be >= 1");
  const int w = dem->width(), h = dem->height();
  const bool has_sigma = !dem->sigma_m.empty();
  if (!has_sigma) dem->sigma_m = Image<double>(w, h, 1, 0.0);
  int filled = 0;
  for (int pass = 0; pass < max_passes; ++pass) {
    const Image<double> z = dem->height_m;  // each pass reads the previous one's result
    const int filled_before = filled;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        if (std::isfinite(z(x, y))) continue;
        double sum = 0, sum2 = 0, sigma_sum = 0;
        int n = 0;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int xk = x + dx, yk = y + dy;
            if ((dx == 0 && dy == 0) || xk < 0 || yk < 0 || xk >= w || yk >= h) continue;
            const double v = z(xk, yk);
            if (!std::isfinite(v)) continue;
            sum += v;
            sum2 += v * v;
            const double s = dem->sigma_m(xk, yk);
            sigma_sum += std::isfinite(s) ? s : 0.0;
            ++n;
          }
        }
        if (n < min_seen_neighbours) continue;
        const double mean = sum / n;
        const double spread = std::sqrt(std::max(0.0, sum2 / n - mean * mean));
        dem->height_m(x, y) = mean;
        dem->sigma_m(x, y) = std::hypot(sigma_sum / n, spread);
        ++filled;
      }
    }
    if (filled == filled_before) break;
  }
  return filled;
}

void TravelCostOptions::Validate() const {
  TN_OPTIONS_SCOPE("TravelCostOptions");
  TN_CHECK_OPTION_GE(slope_weight, 0);
  TN_CHECK_OPTION_GE(roughness_weight, 0);
  TN_CHECK_OPTION_GE(step_weight, 0);
  TN_CHECK_OPTION_GE(uncertainty_weight, 0);
  TN_CHECK_OPTION(max_roughness_of_clearance > 0 && max_roughness_of_clearance <= 1,
                  max_roughness_of_clearance, "must be in (0, 1]");
  TN_CHECK_OPTION_GE(range_sigma_coefficient, 0);
  TN_CHECK(mast_xy_m.allFinite(), InvalidArgument, "TravelCostOptions.mast_xy_m: must be finite");
  TN_CHECK_OPTION_GT(unseen_sigma_m, 0);
}

namespace {

// Separable running maximum (sign = +1) or minimum (sign = -1) over a (2r+1)^2 square of the
// valid cells; NaN where the square holds none.
Image<double> SquareExtremum(const Image<double>& z, int r, double sign) {
  const int w = z.width(), h = z.height();
  Image<double> rows(w, h, 1, kNaN), out(w, h, 1, kNaN);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double best = kNaN;
      for (int k = std::max(0, x - r); k <= std::min(w - 1, x + r); ++k) {
        const double v = sign * z(k, y);
        if (std::isfinite(v) && !(best >= v)) best = v;
      }
      rows(x, y) = best;
    }
  }
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      double best = kNaN;
      for (int k = std::max(0, y - r); k <= std::min(h - 1, y + r); ++k) {
        const double v = rows(x, k);
        if (std::isfinite(v) && !(best >= v)) best = v;
      }
      out(x, y) = std::isfinite(best) ? sign * best : kNaN;
    }
  }
  return out;
}

}  // namespace

TravelCostMap ComputeTravelCostMap(const ElevationGrid& dem, const RoverModel& rover,
                                   const TravelCostOptions& options) {
  rover.Validate();
  options.Validate();
  const int w = dem.width(), h = dem.height();
  TN_CHECK(w >= 2 && h >= 2, InvalidArgument,
           "ComputeTravelCostMap: DEM " << w << "x" << h << " is smaller than 2x2");
  const double post = dem.posting_m;
  const double extent_m = std::min(w, h) * post;
  TN_CHECK(std::max(rover.length_m, rover.width_m) < extent_m, InvalidArgument,
           "rover '" << rover.name << "' (" << rover.length_m << " x " << rover.width_m
                     << " m) is larger than the map (" << w * post << " x " << h * post << " m)");
  TravelCostMap m;
  m.x0_m = dem.x0_m;
  m.y0_m = dem.y0_m;
  m.posting_m = post;
  m.crs_wkt = dem.crs_wkt;
  m.cost = Image<float>(w, h, 1, std::numeric_limits<float>::infinity());
  m.impassable = Image<uint8_t>(w, h, 1, 1);
  m.obstacle = Image<uint8_t>(w, h, 1, 1);
  m.point_cost = Image<float>(w, h, 1, std::numeric_limits<float>::infinity());
  m.slope_rad = Image<float>(w, h, 1, NAN);
  m.roughness_m = Image<float>(w, h, 1, NAN);
  m.step_m = Image<float>(w, h, 1, NAN);
  m.sigma_m = Image<float>(w, h, 1, NAN);

  // Footprint plane: least squares over the square of the larger footprint side, on at most
  // 9 x 9 samples (the plane's slope and residual are footprint-scale quantities; narrow spikes
  // between the samples are the step term's, which looks at every cell).
  const int r_fp = std::max(
      1, static_cast<int>(std::lround(0.5 * std::max(rover.length_m, rover.width_m) / post)));
  const int stride_fp = std::max(1, (2 * r_fp + 7) / 8);
  const double tan_max = std::tan(rover.max_slope_rad);
  // Step: the height jump between neighbouring cells beyond what a ramp at the rover's slope
  // limit explains (scale-free: a slope is never a step), at its largest over a window as wide as
  // the step height (a step steeper than about 45 degrees spreads over no more than its height),
  // at least 3 x 3 cells.
  Image<double> jump(w, h, 1, kNaN);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double z = dem.height_m(x, y);
      if (!std::isfinite(z)) continue;
      double best = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          const int xk = x + dx, yk = y + dy;
          if ((dx == 0 && dy == 0) || xk < 0 || yk < 0 || xk >= w || yk >= h) continue;
          const double zk = dem.height_m(xk, yk);
          if (!std::isfinite(zk)) continue;
          best = std::max(best, std::abs(zk - z) - std::hypot(dx, dy) * post * tan_max);
        }
      }
      jump(x, y) = best;
    }
  }
  const int r_st = std::max(1, static_cast<int>(std::lround(0.5 * rover.max_step_m / post)));
  const Image<double> zmax = SquareExtremum(jump, r_st, +1);
  // Roughness is a limit only where the DEM resolves the footprint (two cells or more per half
  // side); on a coarser DEM the residual of a plane over 3 x 3 cells measures relief far larger
  // than the rover, and it stays a cost term.
  const bool roughness_limit = post <= 0.25 * std::max(rover.length_m, rover.width_m);
  const double max_rough = options.max_roughness_of_clearance * rover.clearance_m;

  ParallelFor(0, h, [&](int64_t yy, int) {
    const int y = static_cast<int>(yy);
    for (int x = 0; x < w; ++x) {
      const double z0 = dem.height_m(x, y);
      const bool seen = std::isfinite(z0);
      // Plane z = a + b dx + c dy through the valid samples (dx east, dy north, metres).
      Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
      Eigen::Vector3d atz = Eigen::Vector3d::Zero();
      int n = 0, n_total = 0;
      double zref = seen ? z0 : kNaN;
      for (int dyc = -r_fp; dyc <= r_fp; dyc += stride_fp) {
        const int yk = y + dyc;
        if (yk < 0 || yk >= h) continue;
        for (int dxc = -r_fp; dxc <= r_fp; dxc += stride_fp) {
          const int xk = x + dxc;
          if (xk < 0 || xk >= w) continue;
          ++n_total;
          const double z = dem.height_m(xk, yk);
          if (!std::isfinite(z)) continue;
          if (!std::isfinite(zref)) zref = z;
          const Eigen::Vector3d row(1, dxc * post, -dyc * post);
          ata += row * row.transpose();
          atz += row * (z - zref);
          ++n;
        }
      }
      double slope = kNaN, rough = kNaN;
      if (n >= 6 && 2 * n >= n_total) {
        const Eigen::Vector3d p = ata.ldlt().solve(atz);
        slope = std::atan(std::hypot(p(1), p(2)));
        double ssr = 0;
        for (int dyc = -r_fp; dyc <= r_fp; dyc += stride_fp) {
          const int yk = y + dyc;
          if (yk < 0 || yk >= h) continue;
          for (int dxc = -r_fp; dxc <= r_fp; dxc += stride_fp) {
            const int xk = x + dxc;
            if (xk < 0 || xk >= w) continue;
            const double z = dem.height_m(xk, yk);
            if (!std::isfinite(z)) continue;
            const double e = z - zref - (p(0) + p(1) * dxc * post - p(2) * dyc * post);
            ssr += e * e;
          }
        }
        rough = std::sqrt(ssr / n);
      }
      const double step = zmax(x, y);
      const double d =
          std::hypot(dem.X(x) - options.mast_xy_m.x(), dem.Y(y) - options.mast_xy_m.y());
      const double range_sigma = options.range_sigma_coefficient * d * d;
      double band_sigma = dem.sigma_m.empty() ? 0.0 : dem.sigma_m(x, y);
      if (!std::isfinite(band_sigma)) band_sigma = seen ? 0.0 : options.unseen_sigma_m;
      if (!seen) band_sigma = std::max(band_sigma, options.unseen_sigma_m);
      const double sigma = std::hypot(band_sigma, range_sigma);
      m.slope_rad(x, y) = static_cast<float>(slope);
      m.roughness_m(x, y) = static_cast<float>(rough);
      m.step_m(x, y) = static_cast<float>(step);
      m.sigma_m(x, y) = static_cast<float>(sigma);
      // Obstacles at the cell itself; then the limits of the footprint centred on it.
      const bool obstacle =
          (!seen && options.unseen_forbidden) || (std::isfinite(step) && step > rover.max_step_m);
      bool blocked = obstacle;
      if (seen && !std::isfinite(slope)) blocked = true;  // too few heights around to judge it
      if (std::isfinite(slope) && std::tan(slope) > tan_max) blocked = true;
      if (roughness_limit && std::isfinite(rough) && rough > max_rough) blocked = true;
      if (obstacle) continue;
      double cost = 1;
      if (std::isfinite(slope)) {
        const double s = std::tan(slope) / tan_max;
        cost += options.slope_weight * s * s;
      }
      if (std::isfinite(rough)) cost += options.roughness_weight * rough / rover.clearance_m;
      if (std::isfinite(step)) cost += options.step_weight * step / rover.max_step_m;
      cost += options.uncertainty_weight * sigma / rover.clearance_m;
      m.point_cost(x, y) = static_cast<float>(cost);
      m.obstacle(x, y) = 0;
      if (blocked) continue;
      m.cost(x, y) = static_cast<float>(cost);
      m.impassable(x, y) = 0;
    }
  });
  return m;
}

void WriteCostMapGeoTiff(const std::string& path, const TravelCostMap& map) {
  terrain::InitGdal();
  GDALDriver* drv = GetGDALDriverManager()->GetDriverByName("GTiff");
  TN_CHECK(drv != nullptr, IoError, path << ": GDAL has no GTiff driver");
  const std::string tmp = path + ".tmp-write.tif";
  char** opts = CSLSetNameValue(nullptr, "COMPRESS", "DEFLATE");
  GDALDataset* ds = drv->Create(tmp.c_str(), map.width(), map.height(), 2, GDT_Float32, opts);
  CSLDestroy(opts);
  TN_CHECK(ds != nullptr, IoError, path << ": cannot create (" << terrain::LastGdalError() << ")");
  double gt[6] = {map.x0_m - 0.5 * map.posting_m,
                  map.posting_m,
                  0,
                  map.y0_m + 0.5 * map.posting_m,
                  0,
                  -map.posting_m};
  ds->SetGeoTransform(gt);
  if (!map.crs_wkt.empty()) ds->SetProjection(map.crs_wkt.c_str());
  Image<float> band1(map.width(), map.height()), band2(map.width(), map.height());
  for (int y = 0; y < map.height(); ++y) {
    for (int x = 0; x < map.width(); ++x) {
      band1(x, y) = map.impassable(x, y) ? -1.0f : map.cost(x, y);
      band2(x, y) = map.impassable(x, y) ? 1.0f : 0.0f;
    }
  }
  GDALRasterBand* b1 = ds->GetRasterBand(1);
  GDALRasterBand* b2 = ds->GetRasterBand(2);
  b1->SetNoDataValue(-1);
  b1->SetDescription("cost");
  b2->SetDescription("impassable");
  bool ok = b1->RasterIO(GF_Write, 0, 0, map.width(), map.height(), band1.data(), map.width(),
                         map.height(), GDT_Float32, 0, 0) == CE_None;
  ok = ok && b2->RasterIO(GF_Write, 0, 0, map.width(), map.height(), band2.data(), map.width(),
                          map.height(), GDT_Float32, 0, 0) == CE_None;
  const std::string err = ok ? "" : terrain::LastGdalError();
  GDALClose(ds);
  std::error_code ec;
  if (!ok) {
    std::filesystem::remove(tmp, ec);
    TN_THROW(IoError, path << ": writing failed (" << err << ")");
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    TN_THROW(IoError, path << ": cannot rename the temporary file into place");
  }
}

void WriteCostMapPng(const std::string& path, const TravelCostMap& map) {
  const int w = map.width(), h = map.height();
  float lo = std::numeric_limits<float>::infinity(), hi = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (map.impassable(x, y)) continue;
      lo = std::min(lo, map.cost(x, y));
      hi = std::max(hi, map.cost(x, y));
    }
  }
  if (!(hi > lo)) hi = lo + 1;
  if (!std::isfinite(lo)) lo = 1, hi = 2;
  const int legend_w = std::max(80, w / 6);
  cv::Mat grey(h, w, CV_8UC1), bar(h, 24, CV_8UC1);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const float c = map.impassable(x, y) ? lo : map.cost(x, y);
      grey.at<uint8_t>(y, x) = static_cast<uint8_t>(std::lround(255.0 * (c - lo) / (hi - lo)));
    }
    for (int x = 0; x < 24; ++x) {
      bar.at<uint8_t>(y, x) =
          static_cast<uint8_t>(std::lround(255.0 * (h - 1 - y) / std::max(1, h - 1)));
    }
  }
  cv::Mat colour, bar_colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_VIRIDIS);
  cv::applyColorMap(bar, bar_colour, cv::COLORMAP_VIRIDIS);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (map.impassable(x, y)) colour.at<cv::Vec3b>(y, x) = cv::Vec3b(0, 0, 110);
    }
  }
  cv::Mat out(h, w + legend_w, CV_8UC3, cv::Scalar(255, 255, 255));
  colour.copyTo(out(cv::Rect(0, 0, w, h)));
  bar_colour.copyTo(out(cv::Rect(w + 8, 0, 24, h)));
  const double font = std::max(0.3, h / 900.0);
  char label[64];
  std::snprintf(label, sizeof(label), "%.2f", hi);
  cv::putText(out, label, cv::Point(w + 36, std::max(12, static_cast<int>(14 * font * 2))),
              cv::FONT_HERSHEY_SIMPLEX, font, cv::Scalar(0, 0, 0), 1);
  std::snprintf(label, sizeof(label), "%.2f", lo);
  cv::putText(out, label, cv::Point(w + 36, h - 4), cv::FONT_HERSHEY_SIMPLEX, font,
              cv::Scalar(0, 0, 0), 1);
  cv::putText(out, "cost", cv::Point(w + 36, h / 2), cv::FONT_HERSHEY_SIMPLEX, font,
              cv::Scalar(0, 0, 0), 1);
  cv::putText(out, "red: impassable", cv::Point(w + 4, h / 2 + static_cast<int>(30 * font)),
              cv::FONT_HERSHEY_SIMPLEX, font * 0.8, cv::Scalar(0, 0, 110), 1);
  WriteImage(path, FromCvMat<uint8_t>(out));
}

}  // namespace terranav::plan
