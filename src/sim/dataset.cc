// Dataset writing: manifest JSON and the truth files (README "Simulated datasets").
#include <filesystem>

#include "sim/internal/dataset.h"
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
nlohmann::json CameraJson(const PinholeCamera& c) { return nlohmann::json::parse(CameraToJsonText(c)); }
nlohmann::json RigJson(const StereoRig& r) { return nlohmann::json::parse(RigToJsonText(r)); }

nlohmann::json TerrainJson(const Terrain& t) {
  return {{"file", "true_terrain.tif"},
          {"albedo", "albedo.png"},
          {"width", t.width()},
          {"height", t.height()},
          {"posting_m", t.posting_m},
          {"origin_x_m", t.origin_x_m},
          {"origin_y_m", t.origin_y_m},
          {"body_radius_m", t.body_radius_m},
          {"surface", "triangulated grid, cells split from the north-west to the south-east post"}};
}

nlohmann::json RenderJson(const render::RenderOptions& r, const render::SensorOptions& s) {
  const Eigen::Vector3d sun = r.sun_direction_world.normalized();
  double az = std::atan2(sun.x(), sun.y()) * 180 / M_PI;
  if (az < 0) az += 360;
  return {{"sun_direction", Vec3Json(sun)},
          {"sun_azimuth_deg", az},
          {"sun_elevation_deg", std::asin(std::clamp(sun.z(), -1.0, 1.0)) * 180 / M_PI},
          {"sun_irradiance", r.sun_irradiance},
          {"ambient", r.ambient},
          {"sky_radiance", r.sky_radiance},
          {"shadows", r.shadows},
          {"body_radius_m", r.body_radius_m},
          {"lod_error_px", r.lod_error_px},
          {"sensor", {{"gain_dn", s.gain_dn}, {"vignetting", s.vignetting}, {"gradient_x", s.gradient_x},
                      {"noise_sigma_dn", s.noise_sigma_dn}}}};
}

void MakeDirs(const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  TN_CHECK(!ec && std::filesystem::is_directory(dir), IoError, dir << ": cannot create the directory (" << ec.message() << ")");
}

void WriteGray(const std::string& path, ImageView<const uint8_t> image) { WriteImage(path, image); }
void WriteFloat(const std::string& path, ImageView<const float> image) { WritePfm(path, image); }

void WriteManifest(const std::string& out_dir, const nlohmann::json& manifest) {
  WriteFileAtomic(out_dir + "/manifest.json", manifest.dump(2) + "\n");
}

void WriteStereoFrame(const std::string& out_dir, const std::string& stem, const StereoFrame& f,
                      bool rectified_images) {
  const std::string s = out_dir + "/" + stem;
  WriteGray(s + "left.png", f.left_image);
  WriteGray(s + "right.png", f.right_image);
  WriteFloat(s + "left_depth.pfm", f.left.depth_m);
  WriteFloat(s + "right_depth.pfm", f.right.depth_m);
  WriteGray(s + "left_sky.png", f.left.sky_mask);
  WriteGray(s + "right_sky.png", f.right.sky_mask);
  if (rectified_images) {
    WriteGray(s + "rect_left.png", f.rect_left_image);
    WriteGray(s + "rect_right.png", f.rect_right_image);
  }
  WriteFloat(s + "disp_left.pfm", f.disparity_left);
  WriteFloat(s + "disp_right.pfm", f.disparity_right);
}

}  // namespace internal

void WriteTerrainDataset(const Terrain& terrain, const std::string& out_dir, uint64_t seed, const std::string& source) {
  terrain.Validate("WriteTerrainDataset terrain");
  internal::MakeDirs(out_dir);
  WriteTerrainGeoTiff(out_dir + "/true_terrain.tif", terrain);
  if (!terrain.albedo.empty()) internal::WriteGray(out_dir + "/albedo.png", terrain.albedo);
  nlohmann::json m = {{"format", "terranav-sim-dataset"},
                      {"version", 1},
                      {"scenario", "terrain"},
                      {"seed", seed},
                      {"source", source},
                      {"frame_definitions", {{"site", "x east, y north, z up, metres; origin on the ground at the centre"}}},
                      {"terrain", internal::TerrainJson(terrain)}};
  if (terrain.albedo.empty()) m["terrain"].erase("albedo");
  internal::WriteManifest(out_dir, m);
}


}  // namespace terranav::sim
