// The one writer of simulated datasets (README.md, "Simulated dataset"):
// manifest.json holds what the vehicle observes, truth.json and truth/ everything else, with the
// same keys where the two mirror each other.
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
nlohmann::json RenderJson(const render::RenderOptions& render, const render::SensorOptions& sensor);
nlohmann::json Vec3Json(const Eigen::Vector3d& v);

// Heading of a horizontal direction (x east, y north) in degrees clockwise from north, [0, 360).
double HeadingDeg(double east, double north);
// heading_deg, pitch_deg (elevation of the forward axis, nose up positive) and roll_deg (about
// the forward axis, positive lifts the left side) of a rover frame (x forward, y left, z up).
Eigen::Vector3d HeadingPitchRollDeg(const Rigid3d& site_from_rover);

// Creates dir (and its parents) if needed; throws IoError naming it.
void MakeDirs(const std::string& dir);

class DatasetWriter {
 public:
  // Creates out_dir and starts manifest.json (format, schema_version, scenario, site_frame) and
  // truth.json (format, schema_version, scenario, seed). site_definition: the site frame in words.
  DatasetWriter(std::string out_dir, const std::string& scenario, const Terrain& terrain,
                const std::string& site_definition, uint64_t seed);

  nlohmann::json& manifest() { return manifest_; }
  nlohmann::json& truth() { return truth_; }

  // truth/terrain.tif (+ truth/albedo.png) and truth["terrain"].
  void WriteTerrain(const Terrain& terrain);
  // An 8-bit mask on the terrain grid as truth/<name>; returns the path relative to the folder.
  std::string WriteTruthMask(const std::string& name, const Terrain& terrain,
                             ImageView<const uint8_t> mask);
  // The raw images of one stereo frame as <stem>left.png / <stem>right.png (observations, into
  // observed["left"]["image"], ...) and under truth/<stem>: {left,right}_depth.pfm,
  // {left,right}_sky.png, disp_{left,right}.pfm and, with rectified_images,
  // rect_{left,right}.png (the lander's rig is verged; the rover's is rectified), into truth.
  void WriteStereoFrame(const std::string& stem, const StereoFrame& frame, bool rectified_images,
                        nlohmann::json& observed, nlohmann::json& truth);
  // An observed image at <name> (relative to the folder).
  void WriteObservedImage(const std::string& name, ImageView<const uint8_t> image);
  // A text file at <name> (observed) or truth/<name>; returns the path relative to the folder.
  std::string WriteText(const std::string& name, const std::string& text, bool is_truth);

  // truth.json first, then manifest.json: a folder with a manifest holds a complete dataset.
  void Finish();

 private:
  std::string Full(const std::string& relative) const;
  std::string out_dir_;
  nlohmann::json manifest_, truth_;
};

}  // namespace terranav::sim::internal
