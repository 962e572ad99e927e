// The shared horizon curve: angles, sky masks and the one horizon CSV (horizon_curve.h).
#include "terranav/horizon/horizon_curve.h"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"

namespace terranav::horizon {

int HorizonCurve::FirstGroundRow(size_t u) const {
  const float b = row_px[u];
  if (b == kNoSky) return 0;
  if (b == kNoGround) return height;
  return std::clamp(static_cast<int>(std::ceil(b)), 0, height);
}

HorizonCurve HorizonCurveFromFirstGroundRows(const std::vector<int>& first_ground_row, int height) {
  HorizonCurve c;
  c.width = static_cast<int>(first_ground_row.size());
  c.height = height;
  c.row_px.reserve(first_ground_row.size());
  for (int v0 : first_ground_row) {
    TN_CHECK(v0 >= 0 && v0 <= height, InvalidArgument,
             "HorizonCurveFromFirstGroundRows: first ground row " << v0 << " outside [0, " << height
                                                                  << "]");
    c.row_px.push_back(v0 == 0        ? HorizonCurve::kNoSky
                       : v0 == height ? HorizonCurve::kNoGround
                                      : static_cast<float>(v0) - 0.5f);
  }
  return c;
}

void SetCurveAngles(HorizonCurve& curve, const PinholeCamera& camera,
                    const Rigid3d& world_from_camera) {
  camera.Validate("camera");
  TN_CHECK(camera.width == curve.width && camera.height == curve.height, InvalidArgument,
           "SetCurveAngles: camera is " << camera.width << "x" << camera.height << ", curve "
                                        << curve.width << "x" << curve.height);
  const Eigen::Matrix3d rot = world_from_camera.RotationMatrix();
  const size_t n = curve.row_px.size();
  curve.azimuth_rad.assign(n, std::numeric_limits<double>::quiet_NaN());
  curve.elevation_rad.assign(n, std::numeric_limits<double>::quiet_NaN());
  for (size_t u = 0; u < n; ++u) {
    if (!curve.HasBoundary(u)) continue;
    const Eigen::Vector3d ray =
        rot * camera.Unproject(Eigen::Vector2d(static_cast<double>(u), curve.row_px[u]));
    curve.azimuth_rad[u] = std::atan2(ray.x(), ray.y());
    curve.elevation_rad[u] = std::atan2(ray.z(), std::hypot(ray.x(), ray.y()));
  }
}

Image<uint8_t> SkyMaskFromCurve(const HorizonCurve& curve) {
  TN_CHECK(
      static_cast<int>(curve.row_px.size()) == curve.width, InvalidArgument,
      "SkyMaskFromCurve: curve has " << curve.row_px.size() << " rows for width " << curve.width);
  Image<uint8_t> mask(curve.width, curve.height, 1, 0);
  for (int u = 0; u < curve.width; ++u) {
    const float b = curve.row_px[static_cast<size_t>(u)];
    for (int v = 0; v < curve.height && v < b; ++v) mask(u, v) = 255;
  }
  return mask;
}

namespace {

constexpr double kDeg = M_PI / 180.0;

std::string Number(double v, const char* format) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v < 0 ? "-inf" : "inf";
  char buf[64];
  std::snprintf(buf, sizeof(buf), format, v);
  return buf;
}

}  // namespace

void WriteHorizonCurveCsv(const std::string& path, const std::vector<HorizonCurve>& curves) {
  const bool batch = curves.size() > 1;
  std::ostringstream out;
  out << (batch ? "pose," : "") << "column,row_px,confidence,azimuth_deg,elevation_deg\n";
  for (size_t k = 0; k < curves.size(); ++k) {
    const HorizonCurve& c = curves[k];
    TN_CHECK(c.confidence.empty() || c.confidence.size() == c.row_px.size(), InvalidArgument,
             "WriteHorizonCurveCsv: " << c.confidence.size() << " confidences for "
                                      << c.row_px.size() << " columns");
    TN_CHECK(!c.HasAngles() || (c.azimuth_rad.size() == c.row_px.size() &&
                                c.elevation_rad.size() == c.row_px.size()),
             InvalidArgument,
             "WriteHorizonCurveCsv: angles for " << c.azimuth_rad.size() << " of "
                                                 << c.row_px.size() << " columns");
    for (size_t u = 0; u < c.row_px.size(); ++u) {
      if (batch) out << k << ',';
      out << u << ',' << Number(c.row_px[u], "%.3f") << ','
          << Number(c.confidence.empty() ? std::nan("") : c.confidence[u], "%.3f") << ','
          << Number(c.HasAngles() ? c.azimuth_rad[u] / kDeg : std::nan(""), "%.4f") << ','
          << Number(c.HasAngles() ? c.elevation_rad[u] / kDeg : std::nan(""), "%.4f") << '\n';
    }
  }
  WriteFileAtomic(path, out.str());
}

void WriteHorizonCurveCsv(const std::string& path, const HorizonCurve& curve) {
  WriteHorizonCurveCsv(path, std::vector<HorizonCurve>{curve});
}

std::vector<HorizonCurve> ReadHorizonCurveCsv(const std::string& path, int height) {
  std::ifstream in(path);
  TN_CHECK(in.good(), IoError, path << ": cannot open");
  std::string line;
  TN_CHECK(static_cast<bool>(std::getline(in, line)), IoError,
           path << ": empty file (need a header line)");
  std::vector<std::string> cols;
  {
    std::stringstream ss(line);
    std::string c;
    while (std::getline(ss, c, ',')) {
      while (!c.empty() && std::isspace(static_cast<unsigned char>(c.back()))) c.pop_back();
      cols.push_back(c);
    }
  }
  auto find = [&](const char* name) {
    const auto it = std::find(cols.begin(), cols.end(), name);
    return it == cols.end() ? -1 : static_cast<int>(it - cols.begin());
  };
  const int ip = find("pose"), iu = find("column"), ir = find("row_px"), ic = find("confidence");
  const int ia = find("azimuth_deg"), ie = find("elevation_deg");
  TN_CHECK(
      iu >= 0 && ir >= 0, IoError,
      path << ": header '" << line << "' must name column,row_px (README.md \"Horizon CSVs\")");
  std::vector<HorizonCurve> curves;
  std::vector<std::vector<bool>> has_conf, has_angle;
  int lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::vector<double> v;
    std::stringstream ss(line);
    std::string item;
    while (std::getline(ss, item, ',')) {
      char* end = nullptr;
      const double x = std::strtod(item.c_str(), &end);
      while (end && std::isspace(static_cast<unsigned char>(*end))) ++end;
      TN_CHECK(!item.empty() && end && *end == '\0', IoError,
               path << ":" << lineno << ": '" << item << "' is not a number");
      v.push_back(x);
    }
    TN_CHECK(
        v.size() == cols.size(), IoError,
        path << ":" << lineno << ": " << v.size() << " values for " << cols.size() << " columns");
    const size_t k = ip >= 0 ? static_cast<size_t>(v[ip]) : 0;
    TN_CHECK(ip < 0 || (v[ip] >= 0 && v[ip] == std::floor(v[ip]) && k <= curves.size()), IoError,
             path << ":" << lineno << ": pose " << v[ip] << " out of order");
    if (k == curves.size()) {
      curves.emplace_back();
      curves.back().height = height;
      has_conf.emplace_back();
      has_angle.emplace_back();
    }
    HorizonCurve& c = curves[k];
    TN_CHECK(v[iu] == static_cast<double>(c.row_px.size()), IoError,
             path << ":" << lineno << ": column " << v[iu] << ", expected " << c.row_px.size());
    c.row_px.push_back(static_cast<float>(v[ir]));
    const double conf = ic >= 0 ? v[ic] : std::nan("");
    c.confidence.push_back(static_cast<float>(conf));
    has_conf[k].push_back(!std::isnan(conf));
    const double az = ia >= 0 ? v[ia] * kDeg : std::nan(""),
                 el = ie >= 0 ? v[ie] * kDeg : std::nan("");
    c.azimuth_rad.push_back(az);
    c.elevation_rad.push_back(el);
    has_angle[k].push_back(!std::isnan(az));
  }
  TN_CHECK(!curves.empty(), IoError, path << ": no columns");
  for (size_t k = 0; k < curves.size(); ++k) {
    HorizonCurve& c = curves[k];
    c.width = static_cast<int>(c.row_px.size());
    // A curve without any confidence or any angle has none (the writer's "nan" columns).
    if (std::none_of(has_conf[k].begin(), has_conf[k].end(), [](bool b) { return b; }))
      c.confidence.clear();
    if (std::none_of(has_angle[k].begin(), has_angle[k].end(), [](bool b) { return b; })) {
      c.azimuth_rad.clear();
      c.elevation_rad.clear();
    }
  }
  return curves;
}

}  // namespace terranav::horizon
