// Reading a simulated lander dataset's truth (lander_truth.h).
#include "lander_truth.h"

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "terranav/terrain/dem_reader.h"

namespace terranav::testing {

namespace {

std::string Slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  TN_CHECK(f.good(), IoError, path << ": cannot open");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

const nlohmann::json& Field(const nlohmann::json& j, const std::string& key,
                            const std::string& where) {
  TN_CHECK(j.is_object() && j.contains(key), IoError, where << ": field '" << key << "' missing");
  return j.at(key);
}

Rigid3d PoseFrom(const nlohmann::json& j, const std::string& where) {
  const nlohmann::json& q = Field(j, "rotation_wxyz", where);
  const nlohmann::json& t = Field(j, "translation_m", where);
  TN_CHECK(q.is_array() && q.size() == 4 && t.is_array() && t.size() == 3, IoError,
           where << ": a pose needs rotation_wxyz[4] and translation_m[3]");
  const Eigen::Quaterniond rot(q[0].get<double>(), q[1].get<double>(), q[2].get<double>(),
                               q[3].get<double>());
  TN_CHECK(std::abs(rot.norm() - 1) < 1e-6, IoError,
           where << ".rotation_wxyz: norm " << rot.norm() << " is not 1");
  return Rigid3d(rot, Eigen::Vector3d(t[0].get<double>(), t[1].get<double>(), t[2].get<double>()));
}

}  // namespace

double TruthRaster::Bilinear(double x_m, double y_m) const {
  const double c = grid.Col(x_m), r = grid.Row(y_m);
  if (!(c >= 0 && r >= 0 && c <= grid.width - 1 && r <= grid.height - 1)) return NAN;
  const int c0 = std::min(static_cast<int>(c), grid.width - 2);
  const int r0 = std::min(static_cast<int>(r), grid.height - 2);
  const double fc = c - c0, fr = r - r0;
  const double a = values(c0, r0) * (1 - fc) + values(c0 + 1, r0) * fc;
  const double b = values(c0, r0 + 1) * (1 - fc) + values(c0 + 1, r0 + 1) * fc;
  return a * (1 - fr) + b * fr;
}

double TruthRaster::Nearest(double x_m, double y_m) const {
  const long c = std::lround(grid.Col(x_m)), r = std::lround(grid.Row(y_m));
  if (c < 0 || r < 0 || c >= grid.width || r >= grid.height) return NAN;
  return values(static_cast<int>(c), static_cast<int>(r));
}

TruthRaster ReadTruthRaster(const std::string& path) {
  terrain::DemReader reader(path);
  const terrain::DemInfo& info = reader.info();
  TN_CHECK(info.has_geotransform && info.geotransform[2] == 0 && info.geotransform[4] == 0 &&
               info.geotransform[1] > 0 &&
               std::abs(info.geotransform[5] + info.geotransform[1]) < 1e-9 * info.geotransform[1],
           IoError, path << ": geotransform is not north-up with square posts");
  TruthRaster out;
  out.grid.posting_m = info.geotransform[1];
  out.grid.x0_m = info.geotransform[0] + 0.5 * info.geotransform[1];
  out.grid.y0_m = info.geotransform[3] + 0.5 * info.geotransform[5];
  out.grid.width = info.width;
  out.grid.height = info.height;
  out.values = reader.ReadHeights();
  return out;
}

Image<uint8_t> RectifiedVisibility(const LanderTruth& truth, const terrain::DemGrid& grid) {
  Image<uint8_t> out(grid.width, grid.height, 1, 0);
  const double posting = truth.terrain.grid.posting_m;
  for (const site::RayCastPair& pair : truth.pairs) {
    const Rigid3d rect_from_site = pair.site_from_rect_left.Inverse();
    const stereo::RectifiedRig& rig = pair.rig;
    for (int row = 0; row < grid.height; ++row) {
      for (int col = 0; col < grid.width; ++col) {
        if (out(col, row)) continue;
        const double x = grid.X(col), y = grid.Y(row), z = truth.terrain.Bilinear(x, y);
        if (!std::isfinite(z)) continue;
        const Eigen::Vector3d c = rect_from_site * Eigen::Vector3d(x, y, z);
        if (c.z() <= 0.05) continue;
        const double d = rig.f_px * rig.baseline_m / c.z() + rig.cx_left_px - rig.cx_right_px;
        const long u = std::lround(rig.f_px * c.x() / c.z() + rig.cx_left_px);
        const long v = std::lround(rig.f_px * c.y() / c.z() + rig.cy_px);
        const long ur = std::lround(rig.f_px * (c.x() - rig.baseline_m) / c.z() + rig.cx_right_px);
        if (u < 0 || ur < 0 || v < 0 || u >= rig.width || ur >= rig.width || v >= rig.height) {
          continue;
        }
        const double tol = d * (0.01 + 2 * posting / c.z());
        const double dl = pair.disparity_left_px(static_cast<int>(u), static_cast<int>(v));
        if (!(std::abs(dl - d) <= tol)) continue;
        if (!pair.disparity_right_px.empty()) {
          const double dr = pair.disparity_right_px(static_cast<int>(ur), static_cast<int>(v));
          if (!(std::abs(dr - d) <= tol)) continue;
        }
        out(col, row) = 1;
      }
    }
  }
  return out;
}

LanderTruth ReadLanderTruth(const std::string& dir, bool with_right) {
  const std::string truth_path = dir + "/truth.json";
  const nlohmann::json truth = ParseJsonText(Slurp(truth_path), truth_path);
  const nlohmann::json& rect = Field(truth, "rectified", truth_path);
  const PinholeCamera cam = CameraFromJsonText(
      Field(rect, "camera", truth_path + ": rectified").dump(), truth_path + ": rectified.camera");
  stereo::RectifiedRig rig;
  rig.width = cam.width;
  rig.height = cam.height;
  rig.f_px = cam.fx;
  rig.cx_left_px = rig.cx_right_px = cam.cx;  // both rectified views share the camera
  rig.cy_px = cam.cy;
  rig.baseline_m = Field(rect, "baseline_m", truth_path + ": rectified").get<double>();
  rig.UpdateQ();
  LanderTruth out;
  const nlohmann::json& pairs = Field(truth, "pairs", truth_path);
  for (size_t i = 0; i < pairs.size(); ++i) {
    const std::string where = truth_path + ": pairs[" + std::to_string(i) + "]";
    const nlohmann::json& p = pairs[i];
    site::RayCastPair pair;
    pair.ring = Field(p, "ring", where).get<int>();
    pair.segment = Field(p, "segment", where).get<int>();
    pair.rig = rig;
    pair.site_from_rect_left =
        PoseFrom(Field(Field(p, "poses", where), "site_from_rect_left", where + ".poses"),
                 where + ".poses.site_from_rect_left");
    const nlohmann::json& r = Field(p, "rectified", where);
    pair.disparity_left_px =
        ReadPfm(dir + "/" + Field(r, "disparity_left", where + ".rectified").get<std::string>());
    if (with_right) {
      pair.disparity_right_px =
          ReadPfm(dir + "/" + Field(r, "disparity_right", where + ".rectified").get<std::string>());
    }
    pair.Validate(where);
    out.pairs.push_back(std::move(pair));
  }
  out.terrain =
      ReadTruthRaster(dir + "/" +
                      Field(Field(truth, "terrain", truth_path), "file", truth_path + ": terrain")
                          .get<std::string>());
  out.visibility = ReadTruthRaster(
      dir + "/" +
      Field(Field(truth, "visibility", truth_path), "file", truth_path + ": visibility")
          .get<std::string>());
  return out;
}

}  // namespace terranav::testing
