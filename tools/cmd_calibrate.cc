// terranav calibrate MANIFEST -o head.json [--report report.json] [--png residuals.png]
//   [--stage relative] [--route essential-5pt|fundamental] [--ransac-threshold-px 1]
//   [--max-rotation-error-deg 1] [--min-depth-m 1]
// The stereo head's relative calibration from a lander acquisition's terrain images
// (calib/relative.h; README.md "Stereo head calibration"): observations only (the raw images and
// the manifest's nominal head), never the dataset's truth. Writes the head model with the
// calibrated left-right pose (head_from_left_camera kept nominal); exit 3 when the calibration
// fails (too few matches, ill-conditioned), 2 for bad arguments.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>

#include "cli_common.h"
#include "commands.h"
#include "terranav/calib/relative.h"
#include "terranav/core/dataset.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/output_transaction.h"

namespace terranav::cli {
namespace {

struct CalibrateArgs {
  std::string manifest, out, report, png;
  std::string stage = "relative";
  std::string route = calib::RelativeRouteName(calib::RelativeCalibrationOptions{}.route);
  double ransac_threshold_px = calib::RelativeCalibrationOptions{}.ransac_threshold_px;
  double max_rotation_error_deg =
      features::EpipolarMatchOptions{}.max_rotation_error_rad * 180 / M_PI;
  double min_depth_m = features::EpipolarMatchOptions{}.min_depth_m;
};

constexpr double kDeg = 180 / M_PI;

nlohmann::json PoseJson(const Rigid3d& p) {
  const Eigen::Quaterniond& q = p.rotation();
  const Eigen::AngleAxisd aa(q);
  return {{"quaternion_wxyz", {q.w(), q.x(), q.y(), q.z()}},
          {"translation_m", {p.translation().x(), p.translation().y(), p.translation().z()}},
          {"rotation_angle_deg", aa.angle() * kDeg},
          {"rotation_axis", {aa.axis().x(), aa.axis().y(), aa.axis().z()}}};
}

nlohmann::json Report(const CalibrateArgs& a, const DatasetManifest& m,
                      const calib::RelativeCalibrationResult& r, double wall_ms) {
  nlohmann::json j;
  j["manifest"] = a.manifest;
  j["output"] = a.out;
  j["stage"] = a.stage;
  j["route"] = calib::RelativeRouteName(r.route);
  j["success"] = r.success;
  if (!r.success) j["reason"] = r.reason;
  j["correspondences"] = r.num_correspondences;
  j["ransac_inliers"] = r.num_ransac_inliers;
  j["inliers"] = r.num_inliers;
  nlohmann::json pairs = nlohmann::json::array();
  for (size_t i = 0; i < m.pairs.size(); ++i)
    pairs.push_back({{"ring", m.pairs[i].ring},
                     {"segment", m.pairs[i].segment},
                     {"correspondences", r.correspondences_per_pair[i]},
                     {"inliers", r.inliers_per_pair[i]}});
  j["pairs"] = pairs;
  j["rms_epipolar_px"] = {{"nominal", r.rms_epipolar_nominal_px},
                          {"calibrated", r.rms_epipolar_calibrated_px}};
  j["nominal_right_from_left"] = PoseJson(m.head.rig.right_from_left);
  j["calibrated_right_from_left"] = PoseJson(r.right_from_left);
  // The change as the covariance's tangent: calibrated = exp(delta) * nominal, delta about the
  // right camera's axes; the translation direction's change as one angle and its two tangent
  // components' sigmas.
  const Eigen::AngleAxisd delta(r.right_from_left.rotation() *
                                m.head.rig.right_from_left.rotation().conjugate());
  const Eigen::Vector3d dv = delta.axis() * delta.angle();
  const double cos_t = std::clamp(r.right_from_left.translation().normalized().dot(
                                      m.head.rig.right_from_left.translation().normalized()),
                                  -1.0, 1.0);
  nlohmann::json params = nlohmann::json::array();
  const char* names[3] = {"rotation_x", "rotation_y", "rotation_z"};
  for (int i = 0; i < 3; ++i)
    params.push_back({{"name", names[i]},
                      {"change_deg", dv[i] * kDeg},
                      {"sigma_deg", r.rotation_sigma_rad[i] * kDeg}});
  params.push_back({{"name", "translation_direction"},
                    {"change_deg", std::acos(cos_t) * kDeg},
                    {"sigma_deg",
                     {r.translation_direction_sigma_rad[0] * kDeg,
                      r.translation_direction_sigma_rad[1] * kDeg}}});
  j["parameters"] = params;
  j["baseline_m"] = r.right_from_left.translation().norm();
  j["condition_number"] = std::isfinite(r.condition_number) ? nlohmann::json(r.condition_number)
                                                            : nlohmann::json(nullptr);
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& s : r.timing.stages()) stages[s.stage] = s.ms;
  j["timing_ms"] = stages;
  j["wall_ms"] = wall_ms;
  return j;
}

int RunCalibrate(const CalibrateArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  TN_CHECK(
      a.stage == "relative", InvalidArgument,
      "--stage=" << a.stage << ": must be relative (pan-tilt calibration is not implemented yet)");
  calib::RelativeCalibrationOptions o;
  o.route = calib::ParseRelativeRoute(a.route, "--route");
  o.ransac_threshold_px = a.ransac_threshold_px;
  o.Validate();
  calib::PairMatchOptions mo;
  mo.matching.max_rotation_error_rad = a.max_rotation_error_deg / kDeg;
  mo.matching.min_depth_m = a.min_depth_m;
  mo.matching.Validate();

  OutputTransaction txn;
  std::string manifest_file = a.manifest;
  if (std::filesystem::path(a.manifest).extension() != ".json")
    manifest_file = (std::filesystem::path(a.manifest) / "manifest.json").string();
  txn.AddInput(manifest_file, "MANIFEST");
  const DatasetManifest manifest = ReadDatasetManifest(a.manifest);
  TN_CHECK(manifest.scenario == "lander", InvalidArgument,
           manifest_file << ": field 'scenario' = \"" << manifest.scenario
                         << "\": terranav calibrate needs a lander acquisition (\"lander\")");
  TN_CHECK(!manifest.pairs.empty(), InvalidArgument,
           manifest_file << ": field 'pairs' holds no stereo pair");
  for (const DatasetLanderPair& p : manifest.pairs) {
    txn.AddInput(p.left_image, "left image");
    txn.AddInput(p.right_image, "right image");
  }
  const std::string out_tmp = txn.AddFile(a.out, "-o", {".json"});
  const std::string report_tmp =
      a.report.empty() ? std::string() : txn.AddFile(a.report, "--report", {".json"});
  const std::string png_tmp = a.png.empty() ? std::string() : txn.AddFile(a.png, "--png", {".png"});

  const StereoRig& rig = manifest.head.rig;
  TimingReport timing;
  std::vector<calib::PairCorrespondences> pairs;
  for (const DatasetLanderPair& p : manifest.pairs) {
    const Image<uint8_t> left = ReadGray8(p.left_image), right = ReadGray8(p.right_image);
    TN_CHECK(left.width() == rig.left.width && left.height() == rig.left.height, IoError,
             p.left_image << ": " << left.width() << "x" << left.height()
                          << " px, the nominal head's left camera is " << rig.left.width << "x"
                          << rig.left.height);
    TN_CHECK(right.width() == rig.right.width && right.height() == rig.right.height, IoError,
             p.right_image << ": " << right.width() << "x" << right.height()
                           << " px, the nominal head's right camera is " << rig.right.width << "x"
                           << rig.right.height);
    pairs.push_back(calib::MatchPair(left.view(), right.view(), rig, mo, &timing));
  }
  calib::RelativeCalibrationResult r = calib::CalibrateRelative(rig, pairs, o);
  for (const auto& s : r.timing.stages()) timing.Add(s.stage, s.ms);
  r.timing = timing;
  const double wall_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (!r.success) {
    std::cerr << "terranav: calibration failed: " << r.reason << "\n";
    return kExitIo;  // 3: the images do not determine the head (README.md "calibrate")
  }
  DatasetPanTiltHead head = manifest.head;
  head.rig.right_from_left = r.right_from_left;
  // head_from_left stays nominal (the relative stage cannot see it); the right camera follows.
  head.head_from_right_camera = head.head_from_left_camera * r.right_from_left.Inverse();
  WriteHeadModelJson(out_tmp, head);
  if (!report_tmp.empty()) {
    std::ofstream f(report_tmp);
    f << Report(a, manifest, r, wall_ms).dump(2) << "\n";
    TN_CHECK(f.good(), IoError, a.report << ": could not be written");
  }
  if (!png_tmp.empty()) {
    const Image<uint8_t> plot = calib::DrawEpipolarResiduals(r, pairs, rig.left.width);
    WriteImage(png_tmp, plot.view());
  }
  txn.Commit();
  const Eigen::AngleAxisd change(r.right_from_left.rotation() *
                                 rig.right_from_left.rotation().conjugate());
  char line[400];
  std::snprintf(line, sizeof(line),
                "%s: relative pose from %d inliers of %d correspondences over %zu pairs (%s); "
                "rotation changed by %.4f deg (largest sigma %.4f deg); epipolar RMS %.3f -> %.3f "
                "px; %.0f ms (%s)",
                a.out.c_str(), r.num_inliers, r.num_correspondences, pairs.size(),
                calib::RelativeRouteName(r.route), change.angle() * kDeg,
                r.rotation_sigma_rad.maxCoeff() * kDeg, r.rms_epipolar_nominal_px,
                r.rms_epipolar_calibrated_px, wall_ms, r.timing.ToString().c_str());
  PrintLine(line);
  return kExitOk;
}

}  // namespace

void AddCalibrateCommand(CLI::App& app, Runner* run) {
  auto a = std::make_shared<CalibrateArgs>();
  auto* c = app.add_subcommand(
      "calibrate", "Stereo head self-calibration from a lander acquisition's terrain images");
  c->add_option("manifest", a->manifest, "Lander dataset folder or its manifest.json")->required();
  c->add_option("-o,--output", a->out,
                "Head-model JSON (the manifest's head schema) with the calibrated relative pose")
      ->required();
  c->add_option("--report", a->report,
                "Report JSON: inliers per pair, epipolar RMS before/after, each parameter's "
                "change and sigma");
  c->add_option("--png", a->png, "PNG of the epipolar residuals before (top) and after (bottom)");
  c->add_option("--stage", a->stage, "relative (the cameras' relative pose)")
      ->capture_default_str();
  c->add_option("--route", a->route, "essential-5pt or fundamental (the paper's)")
      ->capture_default_str();
  c->add_option("--ransac-threshold-px", a->ransac_threshold_px,
                "RANSAC's inlier threshold on the epipolar distance [px]")
      ->check(Positive())
      ->capture_default_str();
  c->add_option("--max-rotation-error-deg", a->max_rotation_error_deg,
                "Largest rotation error of the nominal rig the matching's band supports [deg]")
      ->check(InRange(0, 20))
      ->capture_default_str();
  c->add_option("--min-depth-m", a->min_depth_m,
                "Nearest scene depth the matching searches [m] (left camera z)")
      ->check(Positive())
      ->capture_default_str();
  c->callback([run, a] { *run = [a] { return RunCalibrate(*a); }; });
}

}  // namespace terranav::cli
