// JSON encodings of the simulated dataset manifest (README "Simulated datasets").
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/transform.h"
#include "terranav/render/heightfield_renderer.h"
#include "terranav/sim/scenario.h"
#include "terranav/sim/terrain.h"

namespace terranav::sim::internal {

// {"rotation_wxyz": [w, x, y, z], "translation_m": [x, y, z]}
nlohmann::json PoseJson(const Rigid3d& target_from_source);
nlohmann::json CameraJson(const PinholeCamera& camera);
nlohmann::json RigJson(const StereoRig& rig);
nlohmann::json TerrainJson(const Terrain& terrain);
nlohmann::json RenderJson(const render::RenderOptions& render, const render::SensorOptions& sensor);
nlohmann::json Vec3Json(const Eigen::Vector3d& v);

// Writers used by the scenarios (atomic). Depth and disparity as PFM, masks and images as PNG.
void WriteGray(const std::string& path, ImageView<const uint8_t> image);
void WriteFloat(const std::string& path, ImageView<const float> image);
void WriteManifest(const std::string& out_dir, const nlohmann::json& manifest);
// The per-view files of one stereo frame under out_dir/stem: {left,right}.png,
// {left,right}_depth.pfm, {left,right}_sky.png, disp_{left,right}.pfm and, with
// rectified_images, rect_{left,right}.png (the lander's rig is verged; the rover's is rectified).
void WriteStereoFrame(const std::string& out_dir, const std::string& stem, const StereoFrame& frame,
                      bool rectified_images);
// Creates out_dir (and sub) if needed; throws IoError naming it.
void MakeDirs(const std::string& dir);

}  // namespace terranav::sim::internal
