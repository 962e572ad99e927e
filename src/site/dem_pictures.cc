// The site DEM's pictures (terranav/site/mesh.h): gdaldem's hillshade and a colour relief with
// its legend and scale bar, drawn with OpenCV's imgproc.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <string>

#include "site/internal/mesh_internal.h"
#include "terranav/core/error.h"
#include "terranav/core/opencv.h"
#include "terranav/site/mesh.h"

namespace terranav::site {

namespace internal {

double HillshadeValue(const std::array<double, 9>& w, double posting_m, double azimuth_deg,
                      double elevation_deg, double z_factor) {
  // gdaldem's Horn gradient and shade (README.md, "Site DEM GeoTIFF and mesh files"): x is the
  // west-minus-east difference, y the south-minus-north one over the (negative) north-south
  // resolution, z_factor folded into both; the shade is 1 + 254 cos(angle between the surface
  // normal and the sun), 1 where the cosine is not positive.
  const double kDeg = M_PI / 180;
  const double ewres = posting_m, nsres = -posting_m;
  const double x = z_factor * ((w[0] + 2 * w[3] + w[6]) - (w[2] + 2 * w[5] + w[8])) / (8 * ewres);
  const double y = z_factor * ((w[6] + 2 * w[7] + w[8]) - (w[0] + 2 * w[1] + w[2])) / (8 * nsres);
  const double az = azimuth_deg * kDeg, alt = elevation_deg * kDeg;
  const double cang =
      (std::sin(alt) - (y * std::cos(az) * std::cos(alt) - x * std::sin(az) * std::cos(alt))) /
      std::sqrt(1 + x * x + y * y);
  return cang <= 0 ? 1.0 : 1.0 + 254.0 * cang;
}

std::array<uint8_t, 3> ReliefRampBgr(double t) {
  // Low to high: blue, green, yellow, brown, white (hypsometric tints); RGB stops.
  static constexpr double kStops[5][4] = {{0.00, 44, 123, 182},
                                          {0.25, 120, 198, 121},
                                          {0.50, 255, 255, 191},
                                          {0.75, 166, 97, 26},
                                          {1.00, 255, 255, 255}};
  t = std::clamp(std::isfinite(t) ? t : 0.0, 0.0, 1.0);
  int i = 0;
  while (i < 3 && t > kStops[i + 1][0]) ++i;
  const double f = (t - kStops[i][0]) / (kStops[i + 1][0] - kStops[i][0]);
  std::array<uint8_t, 3> bgr{};
  for (int c = 0; c < 3; ++c) {
    const double v = kStops[i][1 + c] + f * (kStops[i + 1][1 + c] - kStops[i][1 + c]);
    bgr[2 - c] = static_cast<uint8_t>(std::lround(v));
  }
  return bgr;
}

ReliefLayout ComputeReliefLayout(const terrain::DemGrid& grid) {
  ReliefLayout l;
  // At least 400 px on the longer side, so that the legend's text is not larger than the map;
  // at most 16x (a 25-cell DEM), beyond which cells are just flat squares.
  const int longer = std::max(grid.width, grid.height);
  l.magnification = std::clamp((400 + longer - 1) / longer, 1, 16);
  l.map_width_px = grid.width * l.magnification;
  l.map_height_px = grid.height * l.magnification;
  l.legend_x_px = l.map_width_px;
  l.width_px = l.map_width_px + 150;  // the legend panel: bar, ticks and labels
  l.height_px = std::max(l.map_height_px, 320);
  l.bar_x0_px = l.legend_x_px + 16;
  l.bar_width_px = 24;
  l.bar_y0_px = 34;
  l.bar_y1_px = l.height_px - 60;  // room below for the UNSEEN swatch
  // A round length near a quarter of the map's width.
  const double target_m = 0.25 * grid.width * grid.posting_m;
  const double decade = std::pow(10.0, std::floor(std::log10(target_m)));
  l.scale_bar_m = decade;
  for (const double m : {2.0, 5.0}) {
    if (m * decade <= target_m) l.scale_bar_m = m * decade;
  }
  l.scale_bar_px = static_cast<int>(std::lround(l.scale_bar_m / grid.posting_m * l.magnification));
  l.scale_bar_x0_px = 10;
  l.scale_bar_y_px = l.map_height_px - 12;
  return l;
}

}  // namespace internal

void DemPictureOptions::Validate() const {
  TN_OPTIONS_SCOPE("DemPictureOptions");
  TN_CHECK_OPTION_IN(sun_azimuth_deg, -360, 360);
  TN_CHECK_OPTION(sun_elevation_deg > 0 && sun_elevation_deg <= 90, sun_elevation_deg,
                  "must be in (0, 90]");
  TN_CHECK_OPTION_GT(z_factor, 0);
}

namespace {

// Hillshade value of every seen cell (UNSEEN: NaN), before rounding.
Image<double> ShadeValues(const terrain::SiteDem& dem, const DemPictureOptions& o) {
  const int w = dem.grid.width, h = dem.grid.height;
  Image<double> shade(w, h, 1, std::nan(""));
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double centre = dem.height_m(x, y);
      if (!std::isfinite(centre)) continue;
      std::array<double, 9> win;
      for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
          const int xx = x + i, yy = y + j;
          const bool in = xx >= 0 && yy >= 0 && xx < w && yy < h;
          const double v = in ? dem.height_m(xx, yy) : NAN;
          win[(j + 1) * 3 + (i + 1)] = std::isfinite(v) ? v : centre;
        }
      }
      shade(x, y) = internal::HillshadeValue(win, dem.grid.posting_m, o.sun_azimuth_deg,
                                             o.sun_elevation_deg, o.z_factor);
    }
  }
  return shade;
}

// gdaldem computes in float and GDAL rounds to the nearest byte when it writes a Byte band.
uint8_t ShadeByte(double v) {
  return static_cast<uint8_t>(std::clamp(std::floor(static_cast<float>(v) + 0.5), 0.0, 255.0));
}

std::string FormatValue(double v, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  std::string s = buf;
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);  // "-0.00"
  return s;
}

}  // namespace

Image<uint8_t> HillshadeImage(const terrain::SiteDem& dem, const DemPictureOptions& options) {
  options.Validate();
  dem.Validate("HillshadeImage dem");
  const Image<double> shade = ShadeValues(dem, options);
  Image<uint8_t> out(dem.grid.width, dem.grid.height, 3);
  for (int y = 0; y < dem.grid.height; ++y) {
    for (int x = 0; x < dem.grid.width; ++x) {
      for (int c = 0; c < 3; ++c)
        out(x, y, c) = std::isnan(shade(x, y)) ? kUnseenBgr[c] : ShadeByte(shade(x, y));
    }
  }
  return out;
}

Image<uint8_t> ColourReliefImage(const terrain::SiteDem& dem, const DemPictureOptions& options) {
  options.Validate();
  dem.Validate("ColourReliefImage dem");
  const internal::ReliefLayout l = internal::ComputeReliefLayout(dem.grid);
  const Image<double> shade = ShadeValues(dem, options);
  double lo = INFINITY, hi = -INFINITY;
  for (int y = 0; y < dem.grid.height; ++y) {
    for (int x = 0; x < dem.grid.width; ++x) {
      const double z = dem.height_m(x, y);
      if (std::isfinite(z)) {
        lo = std::min(lo, z);
        hi = std::max(hi, z);
      }
    }
  }
  const bool any = lo <= hi;
  const double span = any && hi > lo ? hi - lo : 1.0;
  Image<uint8_t> out(l.width_px, l.height_px, 3, 255);
  cv::Mat img = ToCvMat(out.view());
  // The map: ramp colour times the shade, lifted so that a cell facing away keeps a quarter of
  // its colour (its height stays readable).
  for (int y = 0; y < dem.grid.height; ++y) {
    for (int x = 0; x < dem.grid.width; ++x) {
      const double z = dem.height_m(x, y);
      std::array<uint8_t, 3> c{kUnseenBgr[0], kUnseenBgr[1], kUnseenBgr[2]};
      if (std::isfinite(z)) {
        const std::array<uint8_t, 3> ramp = internal::ReliefRampBgr((z - lo) / span);
        const double f = 0.25 + 0.75 * ShadeByte(shade(x, y)) / 255.0;
        for (int k = 0; k < 3; ++k) c[k] = static_cast<uint8_t>(std::lround(ramp[k] * f));
      }
      cv::rectangle(
          img, cv::Rect(x * l.magnification, y * l.magnification, l.magnification, l.magnification),
          cv::Scalar(c[0], c[1], c[2]), cv::FILLED);
    }
  }
  const cv::Scalar black(0, 0, 0), white(255, 255, 255);
  const int font = cv::FONT_HERSHEY_SIMPLEX;
  // The legend: the ramp from the highest (top) to the lowest height, ticks at round heights.
  cv::putText(img, "height [m]", cv::Point(l.legend_x_px + 8, 20), font, 0.45, black, 1,
              cv::LINE_AA);
  const int bar_h = l.bar_y1_px - l.bar_y0_px;
  for (int y = l.bar_y0_px; y <= l.bar_y1_px; ++y) {
    const std::array<uint8_t, 3> c =
        internal::ReliefRampBgr(1.0 - static_cast<double>(y - l.bar_y0_px) / bar_h);
    cv::line(img, cv::Point(l.bar_x0_px, y), cv::Point(l.bar_x0_px + l.bar_width_px - 1, y),
             cv::Scalar(c[0], c[1], c[2]));
  }
  cv::rectangle(img, cv::Rect(l.bar_x0_px, l.bar_y0_px, l.bar_width_px, bar_h + 1), black);
  if (any) {
    const double raw = hi > lo ? (hi - lo) / 5 : std::max(std::abs(hi), 1.0);
    const double decade = std::pow(10.0, std::floor(std::log10(raw)));
    double step = decade;
    for (const double m : {2.0, 5.0, 10.0}) {
      if (step < raw) step = m * decade;
    }
    const int decimals = std::max(0, -static_cast<int>(std::floor(std::log10(step))));
    for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) {
      const int y = hi > lo ? static_cast<int>(std::lround(l.bar_y1_px - (v - lo) / span * bar_h))
                            : (l.bar_y0_px + l.bar_y1_px) / 2;
      const int x1 = l.bar_x0_px + l.bar_width_px;
      cv::line(img, cv::Point(x1, y), cv::Point(x1 + 5, y), black);
      cv::putText(img, FormatValue(v, decimals), cv::Point(x1 + 9, y + 5), font, 0.4, black, 1,
                  cv::LINE_AA);
    }
  }
  const int sw_y = l.height_px - 40;
  cv::rectangle(img, cv::Rect(l.bar_x0_px, sw_y, l.bar_width_px, 16),
                cv::Scalar(kUnseenBgr[0], kUnseenBgr[1], kUnseenBgr[2]), cv::FILLED);
  cv::putText(img, "UNSEEN", cv::Point(l.bar_x0_px + l.bar_width_px + 9, sw_y + 13), font, 0.4,
              black, 1, cv::LINE_AA);
  // The scale bar on a white box, its label above it.
  const double decimals_m = std::max(0.0, -std::floor(std::log10(l.scale_bar_m)));
  const std::string label = FormatValue(l.scale_bar_m, static_cast<int>(decimals_m)) + " m";
  const int x0 = l.scale_bar_x0_px, yb = l.scale_bar_y_px;
  cv::rectangle(img, cv::Point(x0 - 4, yb - 20),
                cv::Point(x0 + std::max(l.scale_bar_px, 40) + 3, yb + 5), white, cv::FILLED);
  cv::rectangle(img, cv::Point(x0, yb - 1), cv::Point(x0 + l.scale_bar_px - 1, yb + 1), black,
                cv::FILLED);
  cv::putText(img, label, cv::Point(x0, yb - 6), font, 0.4, black, 1, cv::LINE_AA);
  return out;
}

}  // namespace terranav::site
