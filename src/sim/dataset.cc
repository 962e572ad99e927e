// The dataset writer: manifest.json (observations), truth.json and truth/ (README "Simulated
// datasets"). Every file is written to a temporary name and renamed into place.
#include "sim/internal/dataset.h"

#include <cmath>
#include <filesystem>

#include "terranav/core/dataset.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "terranav/sim/scenario.h"

namespace terranav::sim {
namespace internal {

nlohmann::json PoseJson(const Rigid3d& p) {
  const Eigen::Quaterniond& q = p.rotation();
  return {{"rotation_wxyz", {q.w(), q.x(), q.y(), q.z()}},
          {"translation_m", {p.translation().x(), p.translation().y(), p.translation().z()}}};
}
nlohmann::json Vec3Json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }
nlohmann::json CameraJson(const PinholeCamera& c) {
  return nlohmann::json::parse(CameraToJsonText(c));
}
nlohmann::json RigJson(const StereoRig& r) { return nlohmann::json::parse(RigToJsonText(r)); }

double HeadingDeg(double east, double north) {
  double deg = std::atan2(east, north) * 180 / M_PI;
  if (deg < 0) deg += 360;
  return deg >= 360 ? 0.0 : deg;
}

Eigen::Vector3d HeadingPitchRollDeg(const Rigid3d& site_from_rover) {
  const Eigen::Matrix3d r = site_from_rover.RotationMatrix();
  const Eigen::Vector3d forward = r.col(0), left = r.col(1), up = r.col(2);
  return {HeadingDeg(forward.x(), forward.y()),
          std::asin(std::clamp(forward.z(), -1.0, 1.0)) * 180 / M_PI,
          std::atan2(left.z(), up.z()) * 180 / M_PI};
}

nlohmann::json RenderJson(const render::RenderOptions& r, const render::SensorOptions& s) {
  const Eigen::Vector3d sun = r.sun_direction_world.normalized();
  return {{"sun_direction", Vec3Json(sun)},
          {"sun_azimuth_deg", HeadingDeg(sun.x(), sun.y())},
          {"sun_elevation_deg", std::asin(std::clamp(sun.z(), -1.0, 1.0)) * 180 / M_PI},
          {"sun_irradiance", r.sun_irradiance},
          {"ambient", r.ambient},
          {"sky_radiance", r.sky_radiance},
          {"shadows", r.shadows},
          {"body_radius_m", r.body_radius_m},
          {"lod_error_px", r.lod_error_px},
          {"sensor",
           {{"gain_dn", s.gain_dn},
            {"vignetting", s.vignetting},
            {"gradient_x", s.gradient_x},
            {"noise_sigma_dn", s.noise_sigma_dn}}}};
}

void MakeDirs(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  TN_CHECK(!ec && std::filesystem::is_directory(dir), IoError,
           dir << ": cannot create the directory (" << ec.message() << ")");
}

DatasetWriter::DatasetWriter(std::string out_dir, const std::string& scenario,
                             const Terrain& terrain, const std::string& site_definition,
                             uint64_t seed)
    : out_dir_(std::move(out_dir)) {
  MakeDirs(out_dir_);
  manifest_ = {{"format", "terranav-sim-dataset"},
               {"schema_version", kDatasetSchemaVersion},
               {"scenario", scenario},
               {"site_frame",
                {{"definition", site_definition},
                 {"crs_wkt", terrain.crs_wkt},
                 {"body_radius_m", terrain.body_radius_m}}}};
  truth_ = {{"format", "terranav-sim-truth"},
            {"schema_version", kDatasetSchemaVersion},
            {"scenario", scenario},
            {"seed", seed}};
}

std::string DatasetWriter::Full(const std::string& relative) const {
  const std::string full = out_dir_ + "/" + relative;
  MakeDirs(std::filesystem::path(full).parent_path().string());
  return full;
}

void DatasetWriter::WriteTerrain(const Terrain& t) {
  WriteTerrainGeoTiff(Full("truth/terrain.tif"), t);
  nlohmann::json j = {
      {"file", "truth/terrain.tif"},
      {"width", t.width()},
      {"height", t.height()},
      {"posting_m", t.posting_m},
      {"origin_x_m", t.origin_x_m},
      {"origin_y_m", t.origin_y_m},
      {"body_radius_m", t.body_radius_m},
      {"surface", "triangulated grid, cells split from the north-west to the south-east post"}};
  if (!t.albedo.empty()) {
    WriteImage(Full("truth/albedo.png"), t.albedo);
    j["albedo"] = "truth/albedo.png";
  }
  truth_["terrain"] = j;
}

std::string DatasetWriter::WriteTruthMask(const std::string& name, const Terrain& terrain,
                                          ImageView<const uint8_t> mask) {
  const std::string rel = "truth/" + name;
  WriteMaskGeoTiff(Full(rel), terrain, mask);
  return rel;
}

void DatasetWriter::WriteObservedImage(const std::string& name, ImageView<const uint8_t> image) {
  WriteImage(Full(name), image);
}

std::string DatasetWriter::WriteText(const std::string& name, const std::string& text,
                                     bool is_truth) {
  const std::string rel = is_truth ? "truth/" + name : name;
  WriteFileAtomic(Full(rel), text);
  return rel;
}

void DatasetWriter::WriteStereoFrame(const std::string& stem, const StereoFrame& f,
                                     bool rectified_images, nlohmann::json& observed,
                                     nlohmann::json& truth) {
  WriteImage(Full(stem + "left.png"), f.left_image);
  WriteImage(Full(stem + "right.png"), f.right_image);
  observed["left"] = {{"image", stem + "left.png"}};
  observed["right"] = {{"image", stem + "right.png"}};
  const std::string t = "truth/" + stem;
  WritePfm(Full(t + "left_depth.pfm"), f.left.depth_m);
  WritePfm(Full(t + "right_depth.pfm"), f.right.depth_m);
  WriteImage(Full(t + "left_sky.png"), f.left.sky_mask);
  WriteImage(Full(t + "right_sky.png"), f.right.sky_mask);
  WritePfm(Full(t + "disp_left.pfm"), f.disparity_left);
  WritePfm(Full(t + "disp_right.pfm"), f.disparity_right);
  truth["left"] = {{"depth", t + "left_depth.pfm"}, {"sky_mask", t + "left_sky.png"}};
  truth["right"] = {{"depth", t + "right_depth.pfm"}, {"sky_mask", t + "right_sky.png"}};
  if (rectified_images) {
    WriteImage(Full(t + "rect_left.png"), f.rect_left_image);
    WriteImage(Full(t + "rect_right.png"), f.rect_right_image);
    truth["rectified"] = {{"left", t + "rect_left.png"},
                          {"right", t + "rect_right.png"},
                          {"disparity_left", t + "disp_left.pfm"},
                          {"disparity_right", t + "disp_right.pfm"}};
  } else {  // the raw views are the rectified ones
    truth["left"]["disparity"] = t + "disp_left.pfm";
    truth["right"]["disparity"] = t + "disp_right.pfm";
  }
}

void DatasetWriter::Finish() {
  WriteFileAtomic(Full("truth.json"), truth_.dump(2) + "\n");
  WriteFileAtomic(Full("manifest.json"), manifest_.dump(2) + "\n");
}

}  // namespace internal

void WriteTerrainDataset(const Terrain& terrain, const std::string& out_dir, uint64_t seed,
                         const std::string& source) {
  terrain.Validate("WriteTerrainDataset terrain");
  internal::DatasetWriter w(out_dir, "terrain", terrain,
                            "x east, y north, z up, metres; origin on the ground at the centre",
                            seed);
  w.WriteTerrain(terrain);
  w.truth()["source"] = source;
  w.Finish();
}

}  // namespace terranav::sim
