// Reader of a simulated dataset's manifest.json (README.md, "Simulated datasets").
#include "terranav/core/dataset.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"

namespace terranav {
namespace {

using nlohmann::json;

constexpr double kDeg = M_PI / 180;

// A JSON value with the file it came from and its dotted path, for error messages.
struct Node {
  const json& value;
  const std::string& file;
  std::string path;

  std::string Name() const { return path.empty() ? "(root)" : path; }
  std::string Describe() const {
    std::string text = value.dump();
    if (text.size() > 80) text = text.substr(0, 77) + "...";
    return text;
  }
  [[noreturn]] void Fail(const std::string& what) const {
    TN_THROW(IoError, file << ": field '" << Name() << "' = " << Describe() << ": " << what);
  }
  bool Has(const std::string& key) const { return value.is_object() && value.contains(key); }
  Node operator[](const std::string& key) const {
    if (!value.is_object()) Fail("expected an object");
    auto it = value.find(key);
    const std::string child = path.empty() ? key : path + "." + key;
    TN_CHECK(it != value.end(), IoError, file << ": missing field '" << child << "'");
    return Node{*it, file, child};
  }
  Node At(size_t i) const { return Node{value[i], file, path + "[" + std::to_string(i) + "]"}; }
  size_t ArraySize() const {
    if (!value.is_array()) Fail("expected an array");
    return value.size();
  }
  double Number() const {
    if (!value.is_number()) Fail("expected a number");
    const double d = value.get<double>();
    if (!std::isfinite(d)) Fail("must be finite");
    return d;
  }
  double Positive() const {
    const double d = Number();
    if (!(d > 0)) Fail("must be > 0");
    return d;
  }
  int Int(int lo, int hi) const {
    if (!value.is_number_integer()) Fail("expected an integer");
    const long long v = value.get<long long>();
    if (v < lo || v > hi)
      Fail("must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return static_cast<int>(v);
  }
  std::string String() const {
    if (!value.is_string()) Fail("expected a string");
    return value.get<std::string>();
  }
  Eigen::Vector3d Vec3() const {
    if (!value.is_array() || value.size() != 3) Fail("expected an array of 3 numbers");
    Eigen::Vector3d v;
    for (int i = 0; i < 3; ++i) v(i) = At(i).Number();
    return v;
  }
  Eigen::Vector3d UnitVec3() const {
    const Eigen::Vector3d v = Vec3();
    if (std::abs(v.norm() - 1) > 1e-6) Fail("must be a unit vector (norm 1 within 1e-6)");
    return v;
  }
  Rigid3d Pose() const {
    const Node q = (*this)["rotation_wxyz"];
    if (!q.value.is_array() || q.value.size() != 4) q.Fail("expected an array of 4 numbers");
    double w[4];
    for (int i = 0; i < 4; ++i) w[i] = q.At(i).Number();
    const double norm = std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3]);
    if (std::abs(norm - 1) > 1e-6) q.Fail("must be a unit quaternion (|q| = 1 within 1e-6)");
    return Rigid3d(Eigen::Quaterniond(w[0], w[1], w[2], w[3]), (*this)["translation_m"].Vec3());
  }
  StereoRig Rig() const {
    // The rig JSON of README "File formats", embedded: its own reader checks it.
    if (!value.is_object()) Fail("expected an object");
    return RigFromJsonText(value.dump(), file + " (field '" + Name() + "')");
  }
  // A path relative to the dataset folder that must name an existing file.
  std::string File(const std::string& folder) const {
    const std::string rel = String();
    if (rel.empty() || std::filesystem::path(rel).is_absolute())
      Fail("expected a path relative to the dataset folder");
    const std::string full = (std::filesystem::path(folder) / rel).string();
    if (!std::filesystem::is_regular_file(full)) Fail("no such file (" + full + ")");
    return full;
  }
};

double HeadingDeg(const Node& n) {
  const double deg = n.Number();
  if (deg < 0 || deg >= 360) n.Fail("must be in [0, 360) degrees clockwise from north");
  return deg;
}

double NonNegative(const Node& n) {
  const double d = n.Number();
  if (d < 0) n.Fail("must be >= 0");
  return d;
}

DatasetAxis ReadAxis(const Node& n) {
  DatasetAxis a;
  a.direction = n["direction"].UnitVec3();
  a.point_m = n["point_m"].Vec3();
  return a;
}

// The head object of a manifest and of a head-model JSON: one parser for both.
DatasetPanTiltHead ReadHead(const Node& head) {
  DatasetPanTiltHead h;
  h.mast_height_m = head["mast_height_m"].Number();
  h.pan_axis = ReadAxis(head["pan_axis"]);
  h.tilt_axis = ReadAxis(head["tilt_axis"]);
  h.head_from_left_camera = head["head_from_left_camera"].Pose();
  const Node right = head["head_from_right_camera"];
  h.head_from_right_camera = right.Pose();
  h.rig = head["rig"].Rig();
  // The two cameras' mountings and the rig state one left-right transform twice; a head whose
  // two statements disagree has no one geometry. 1e-6 rad and 1e-6 m: the unit-quaternion rule's
  // tolerance, far above the rounding of the writers' 17 significant digits and far below any
  // calibration's precision (the paper's rotation errors are 1e-3 rad).
  const Rigid3d stated = h.head_from_right_camera.Inverse() * h.head_from_left_camera;
  const double angle_rad = stated.rotation().angularDistance(h.rig.right_from_left.rotation());
  const double offset_m = (stated.translation() - h.rig.right_from_left.translation()).norm();
  if (!(angle_rad <= 1e-6 && offset_m <= 1e-6)) {
    char what[200];
    std::snprintf(what, sizeof(what),
                  "head_from_right_camera^-1 * head_from_left_camera differs from "
                  "rig.right_from_left by %.3g rad and %.3g m (must agree within 1e-6)",
                  angle_rad, offset_m);
    right.Fail(what);
  }
  return h;
}

void ReadLander(const Node& root, DatasetManifest& m) {
  m.head = ReadHead(root["head"]);
  m.rig = m.head.rig;
  const Node sigma = root["encoder_sigma_deg"];
  m.encoder_sigma_rad = sigma.Number() * kDeg;
  if (m.encoder_sigma_rad < 0) sigma.Fail("must be >= 0");
  m.rings = root["rings"].Int(1, 1000);
  m.segments_per_ring = root["segments_per_ring"].Int(1, 100000);
  const Node pairs = root["pairs"];
  const size_t n = pairs.ArraySize();
  // The whole layout, or a part of it (`simulate lander --pairs N`): each pair at most once.
  if (n < 1 || n > static_cast<size_t>(m.rings) * m.segments_per_ring) {
    pairs.Fail("has " + std::to_string(n) + " entries: expected 1 to rings x segments_per_ring = " +
               std::to_string(m.rings * m.segments_per_ring));
  }
  std::set<std::pair<int, int>> seen;
  for (size_t i = 0; i < n; ++i) {
    const Node p = pairs.At(i);
    DatasetLanderPair pair;
    pair.ring = p["ring"].Int(0, m.rings - 1);
    pair.segment = p["segment"].Int(0, m.segments_per_ring - 1);
    if (!seen.insert({pair.ring, pair.segment}).second) {
      p["segment"].Fail("repeats ring " + std::to_string(pair.ring) + ", segment " +
                        std::to_string(pair.segment));
    }
    pair.pan_encoder_rad = p["encoder"]["pan_deg"].Number() * kDeg;
    pair.tilt_encoder_rad = p["encoder"]["tilt_deg"].Number() * kDeg;
    pair.left_image = p["left"]["image"].File(m.folder);
    pair.right_image = p["right"]["image"].File(m.folder);
    m.pairs.push_back(pair);
  }
}

void ReadTraverse(const Node& root, DatasetManifest& m) {
  m.rig = root["rig"].Rig();
  m.rover_from_left_camera = root["rover_from_left_camera"].Pose();
  m.wheelbase_m = root["chassis"]["wheelbase_m"].Positive();
  m.track_m = root["chassis"]["track_m"].Positive();
  m.frame_rate_hz = root["frame_rate_hz"].Positive();
  m.site_from_rover_start = root["start_pose"]["site_from_rover"].Pose();
  const bool v3 = m.schema_version >= 3;
  if (v3) {
    const Node model = root["odometry_model"];
    DatasetOdometryModel& om = m.odometry_model;
    om.has_odometry_model = true;
    om.slip_mean = NonNegative(model["slip_mean"]);
    if (om.slip_mean >= 0.9) model["slip_mean"].Fail("must be in [0, 0.9)");
    om.slip_sigma = NonNegative(model["slip_sigma"]);
    om.slip_slope_gain_per_deg = NonNegative(model["slip_slope_gain_per_deg"]);
    om.gyro_bias_rad_per_s = NonNegative(model["gyro_bias_deg_per_s"]) * kDeg;
    om.gyro_noise_rad_per_sqrt_s = NonNegative(model["gyro_noise_deg_per_sqrt_s"]) * kDeg;
    om.gravity_noise_rad = NonNegative(model["gravity_noise_deg"]) * kDeg;
  }
  const Node frames = root["frames"];
  const size_t n = frames.ArraySize();
  if (n == 0) frames.Fail("must hold at least one frame");
  for (size_t i = 0; i < n; ++i) {
    const Node f = frames.At(i);
    DatasetTraverseFrame fr;
    fr.index = f["index"].Int(0, 1 << 30);
    if (fr.index != static_cast<int>(i))
      f["index"].Fail("expected " + std::to_string(i) + " (frames in order)");
    fr.time_s = f["time_s"].Number();
    if (i > 0 && !(fr.time_s > m.frames.back().time_s))
      f["time_s"].Fail("must increase from frame to frame");
    fr.left_image = f["left"]["image"].File(m.folder);
    fr.right_image = f["right"]["image"].File(m.folder);
    const Node odo = f["odometry"];
    fr.odometry.x_m = odo["x_m"].Number();
    fr.odometry.y_m = odo["y_m"].Number();
    fr.odometry.heading_rad = HeadingDeg(odo["heading_deg"]) * kDeg;
    fr.gravity_direction_rover = f["gravity_direction_rover"].UnitVec3();
    if (v3) {
      fr.gyro_heading_rad = HeadingDeg(f["gyro_heading_deg"]) * kDeg;
      const Node wheel = f["wheel_distance_m"];
      fr.wheel_distance_m = NonNegative(wheel);
      if (i > 0 && fr.wheel_distance_m < m.frames.back().wheel_distance_m)
        wheel.Fail("must not decrease from frame to frame");
    }
    m.frames.push_back(fr);
  }
}

void ReadView(const Node& root, DatasetManifest& m) {
  m.rig = root["rig"].Rig();
  m.rover_from_left_camera = root["rover_from_left_camera"].Pose();
  const Node rover = root["rover"];
  m.rover_command.x_m = rover["x_m"].Number();
  m.rover_command.y_m = rover["y_m"].Number();
  m.rover_command.heading_rad = HeadingDeg(rover["heading_deg"]) * kDeg;
  m.operator_view_image = root["operator_view"]["image"].File(m.folder);
}

Rigid3d RotationAbout(const DatasetAxis& axis, double angle_rad) {
  const Eigen::Matrix3d r =
      Eigen::AngleAxisd(angle_rad, axis.direction.normalized()).toRotationMatrix();
  // x -> point + R (x - point): a rotation about the line, not about the origin.
  return Rigid3d(r, axis.point_m - r * axis.point_m);
}

json Vec3Json(const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); }

json PoseJson(const Rigid3d& pose) {
  const Eigen::Quaterniond& q = pose.rotation();
  return json{{"rotation_wxyz", json::array({q.w(), q.x(), q.y(), q.z()})},
              {"translation_m", Vec3Json(pose.translation())}};
}

json AxisJson(const DatasetAxis& axis) {
  return json{{"direction", Vec3Json(axis.direction)}, {"point_m", Vec3Json(axis.point_m)}};
}

}  // namespace

Rigid3d SiteFromHead(const DatasetPanTiltHead& head, double pan_rad, double tilt_rad) {
  const Rigid3d site_from_mast(Eigen::Quaterniond::Identity(),
                               Eigen::Vector3d(0, 0, head.mast_height_m));
  return site_from_mast * RotationAbout(head.pan_axis, pan_rad) *
         RotationAbout(head.tilt_axis, tilt_rad);
}

DatasetPanTiltHead HeadModelFromJsonText(const std::string& text, const std::string& file) {
  const json j = ParseJsonText(text, file);
  const Node root{j, file, ""};
  if (!j.is_object()) root.Fail("expected an object (the manifest's \"head\" schema)");
  return ReadHead(root);
}

DatasetPanTiltHead ReadHeadModelJson(const std::string& path) {
  return HeadModelFromJsonText(ReadFileToString(path), path);
}

std::string HeadModelToJsonText(const DatasetPanTiltHead& head) {
  const json j{{"mast_height_m", head.mast_height_m},
               {"pan_axis", AxisJson(head.pan_axis)},
               {"tilt_axis", AxisJson(head.tilt_axis)},
               {"head_from_left_camera", PoseJson(head.head_from_left_camera)},
               {"head_from_right_camera", PoseJson(head.head_from_right_camera)},
               {"rig", ParseJsonText(RigToJsonText(head.rig), "HeadModelToJsonText rig")}};
  return j.dump(2) + "\n";
}

void WriteHeadModelJson(const std::string& path, const DatasetPanTiltHead& head) {
  WriteFileAtomic(path, HeadModelToJsonText(head));
}

DatasetManifest ReadDatasetManifest(const std::string& folder_or_manifest) {
  namespace fs = std::filesystem;
  std::string file, folder;
  if (fs::path(folder_or_manifest).extension() == ".json") {
    file = folder_or_manifest;
    folder = fs::path(folder_or_manifest).parent_path().string();
    if (folder.empty()) folder = ".";
  } else {
    folder = folder_or_manifest;
    file = (fs::path(folder_or_manifest) / "manifest.json").string();
  }
  return DatasetManifestFromJsonText(ReadFileToString(file), file, folder);
}

DatasetManifest DatasetManifestFromJsonText(const std::string& text, const std::string& file,
                                            const std::string& folder) {
  DatasetManifest m;
  m.folder = folder;
  const json j = ParseJsonText(text, file);
  const Node root{j, file, ""};
  const Node format = root["format"];
  if (format.String() != "terranav-sim-dataset") format.Fail("expected \"terranav-sim-dataset\"");
  const Node version = root["schema_version"];
  m.schema_version = version.Int(0, 1 << 30);
  if (m.schema_version < kDatasetOldestSchemaVersion || m.schema_version > kDatasetSchemaVersion) {
    version.Fail("this reader reads schema_version " + std::to_string(kDatasetOldestSchemaVersion) +
                 " to " + std::to_string(kDatasetSchemaVersion));
  }
  const Node site = root["site_frame"];
  m.site_frame_definition = site["definition"].String();
  m.site_crs_wkt = site["crs_wkt"].String();
  m.body_radius_m = site["body_radius_m"].Number();
  if (m.body_radius_m < 0) site["body_radius_m"].Fail("must be >= 0 (0: flat)");
  const Node scenario = root["scenario"];
  m.scenario = scenario.String();
  if (m.scenario == "lander") {
    ReadLander(root, m);
  } else if (m.scenario == "traverse") {
    ReadTraverse(root, m);
  } else if (m.scenario == "view") {
    ReadView(root, m);
  } else if (m.scenario != "terrain") {
    scenario.Fail("expected \"terrain\", \"lander\", \"traverse\" or \"view\"");
  }
  return m;
}

}  // namespace terranav
