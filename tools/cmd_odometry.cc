// terranav odometry MANIFEST -o track.csv | --kitti DIR -o track.csv: stereo visual odometry over
// a simulated traverse (observations only: images, rig, start pose) or a KITTI odometry folder,
// written as the one track CSV (README.md, "Visual odometry").
#include <cmath>
#include <filesystem>
#include <memory>
#include <sstream>

#include "cli_common.h"
#include "commands.h"
#include "terranav/core/dataset.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/output_transaction.h"
#include "terranav/nav/track.h"
#include "terranav/nav/visual_odometry.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::cli {
namespace {

using Mat6 = Eigen::Matrix<double, 6, 6>;

struct OdometryArgs {
  std::string manifest, kitti, out, png, features = "orb", depth = "disparity-map";
};

// The level camera's rover frame (x forward = camera z, y left = -camera x, z up = -camera y):
// KITTI has no rover, so the track follows the first camera (README.md, "Visual odometry").
Rigid3d RoverFromLevelCamera() {
  Eigen::Matrix3d r;
  r.col(0) = Eigen::Vector3d(0, -1, 0);
  r.col(1) = Eigen::Vector3d(0, 0, -1);
  r.col(2) = Eigen::Vector3d(1, 0, 0);
  return Rigid3d(r, Eigen::Vector3d::Zero());
}

// Covariance of the rover pose in the site frame from the odometry's accumulated covariance
// (first camera frame: rotation perturbation, then camera position): rotated into the site frame,
// the lever arm from the camera to the rover origin added to first order.
Mat6 RoverCovarianceInSite(const Mat6& first_cov, const Rigid3d& site_from_first,
                           const Rigid3d& site_from_camera, const Rigid3d& camera_from_rover) {
  Mat6 rot = Mat6::Zero();
  rot.block<3, 3>(0, 0) = site_from_first.RotationMatrix();
  rot.block<3, 3>(3, 3) = site_from_first.RotationMatrix();
  const Mat6 site_cov = rot * first_cov * rot.transpose();
  const Eigen::Vector3d arm = site_from_camera.RotationMatrix() * camera_from_rover.translation();
  Eigen::Matrix3d skew;
  skew << 0, -arm.z(), arm.y(), arm.z(), 0, -arm.x(), -arm.y(), arm.x(), 0;
  Mat6 j = Mat6::Identity();
  j.block<3, 3>(3, 0) = -skew;
  return j * site_cov * j.transpose();
}

std::string StatusName(nav::FrameStatus s) { return "vo_" + nav::FrameStatusName(s); }

struct FrameSource {
  std::string left, right;
  double time_s = 0;
};

int RunOdometry(const OdometryArgs& a) {
  TN_CHECK(a.manifest.empty() != a.kitti.empty(), InvalidArgument,
           "give either a dataset MANIFEST (folder or manifest.json) or --kitti DIR, not "
               << (a.manifest.empty() ? "neither" : "both"));
  TN_CHECK(!a.out.empty(), InvalidArgument, "-o/--output track.csv is required");
  nav::VisualOdometryOptions vo_options;
  vo_options.features = nav::ParseFeatureType(a.features);
  vo_options.depth = nav::ParseDepthSource(a.depth);
  vo_options.Validate();

  OutputTransaction txn;
  const bool kitti = !a.kitti.empty();
  txn.AddInput(kitti ? a.kitti : a.manifest, kitti ? "--kitti" : "MANIFEST");
  const std::string out_tmp = txn.AddFile(a.out, "-o", {".csv"});
  const std::string png_tmp = a.png.empty() ? "" : txn.AddFile(a.png, "--png", {".png"});

  // What the rover has: the rig, the start pose, the images (never the truth).
  StereoRig rig;
  Rigid3d site_from_first;    // the first left camera in the site frame
  Rigid3d camera_from_rover;  // the rover origin seen from the left camera
  std::vector<FrameSource> frames;
  std::vector<nav::TrackRow> wheel;  // the rover's own wheel odometry, for the drawing
  std::string dataset_folder;
  if (kitti) {
    const nav::KittiSequence seq = nav::ReadKittiSequence(a.kitti);
    rig = seq.rig;
    // Site frame of a KITTI run: x right, y forward, z up of the first camera (README.md).
    site_from_first = WorldFromCamera(0, 0, 0);
    camera_from_rover = RoverFromLevelCamera().Inverse();
    for (size_t i = 0; i < seq.left_images.size(); ++i) {
      // KITTI's odometry images come at 10 Hz; times.txt is not part of the folder layout.
      frames.push_back({seq.left_images[i], seq.right_images[i], 0.1 * i});
    }
    dataset_folder = a.kitti;
  } else {
    const DatasetManifest m = ReadDatasetManifest(a.manifest);
    TN_CHECK(m.scenario == "traverse", IoError,
             a.manifest << ": scenario=" << m.scenario << ": odometry needs a traverse dataset");
    TN_CHECK(!m.frames.empty(), IoError, a.manifest << ": frames: the traverse has no frames");
    rig = m.rig;
    site_from_first = m.site_from_rover_start * m.rover_from_left_camera;
    camera_from_rover = m.rover_from_left_camera.Inverse();
    for (const DatasetTraverseFrame& f : m.frames) {
      frames.push_back({f.left_image, f.right_image, f.time_s});
      nav::TrackRow w;
      w.index = f.index;
      w.time_s = f.time_s;
      w.x_m = f.odometry.x_m;
      w.y_m = f.odometry.y_m;
      w.heading_deg = f.odometry.heading_rad * 180 / M_PI;
      wheel.push_back(w);
    }
    dataset_folder = m.folder;
  }

  nav::VisualOdometry vo(rig, vo_options);
  std::unique_ptr<stereo::StereoMatcher> matcher;
  if (vo_options.depth == nav::DepthSource::kDisparityMap) {
    stereo::StereoMatcherOptions so;
    so.num_disparities = std::min(128, (rig.left.width / 16) * 16);
    matcher = stereo::StereoMatcher::Create(so, Backend::kAuto);
  }
  std::vector<nav::TrackRow> rows;
  int tracked = 0, lost = 0;
  TimingReport total;
  for (size_t i = 0; i < frames.size(); ++i) {
    const Image<uint8_t> left = ReadGray8(frames[i].left);
    const Image<uint8_t> right = ReadGray8(frames[i].right);
    for (const auto& [img, path] :
         {std::pair{&left, &frames[i].left}, {&right, &frames[i].right}}) {
      TN_CHECK(img->width() == rig.left.width && img->height() == rig.left.height, IoError,
               *path << ": image is " << img->width() << "x" << img->height()
                     << ", the rig's cameras are " << rig.left.width << "x" << rig.left.height);
    }
    nav::StereoFrameInput in;
    in.time_s = frames[i].time_s;
    in.left = left;
    in.right = right;
    Image<float> disparity;
    if (matcher) {
      Image<int16_t> q4(left.width(), left.height());
      matcher->Compute(left, right, q4);
      disparity = stereo::DisparityQ4ToFloat(q4);
      total.Add("disparity", matcher->last_timing().TotalMs());
      in.disparity_px = disparity;
    }
    const nav::VisualOdometryResult r = vo.Process(in);
    for (const StageTiming& s : r.diagnostics.timing.stages()) total.Add(s.stage, s.ms);
    if (r.status == nav::FrameStatus::kLost) {
      ++lost;
      PrintLine("odometry: frame " + std::to_string(i) + " lost: " + r.reason);
    } else if (r.status == nav::FrameStatus::kTracked) {
      ++tracked;
    }
    const Rigid3d site_from_camera = site_from_first * r.first_from_current;
    const Rigid3d site_from_rover = site_from_camera * camera_from_rover;
    const Mat6 cov = RoverCovarianceInSite(r.accumulated_covariance, site_from_first,
                                           site_from_camera, camera_from_rover);
    rows.push_back(nav::TrackRowFromPose(static_cast<int>(i), frames[i].time_s, site_from_rover,
                                         &cov, StatusName(r.status)));
  }
  WriteFileAtomic(out_tmp, nav::TrackCsvText(rows));

  if (!a.png.empty()) {
    std::vector<nav::TrackPlot> plots;
    nav::TrackPlot vo_plot{"visual odometry (" + a.features + ")", rows, {200, 60, 20}};
    plots.push_back(vo_plot);
    if (!wheel.empty()) plots.push_back({"wheel odometry", wheel, {20, 140, 230}});
    // Evaluation drawing only: the truth is drawn where the dataset has it, never read otherwise.
    std::error_code ec;
    if (!kitti && std::filesystem::exists(dataset_folder + "/truth.json", ec)) {
      plots.push_back({"truth (evaluation only)",
                       nav::ReadTrackCsv(dataset_folder + "/truth/track.csv"),
                       {40, 160, 40}});
    } else if (kitti && std::filesystem::exists(a.kitti + "/poses.txt", ec)) {
      std::vector<nav::TrackRow> truth;
      const std::vector<Rigid3d> poses = nav::ReadKittiPoses(a.kitti + "/poses.txt");
      for (size_t i = 0; i < poses.size() && i < frames.size(); ++i) {
        truth.push_back(nav::TrackRowFromPose(static_cast<int>(i), frames[i].time_s,
                                              site_from_first * poses[i] * camera_from_rover,
                                              nullptr, "truth"));
      }
      plots.push_back({"truth, poses.txt (evaluation only)", truth, {40, 160, 40}});
    }
    nav::WriteTrackPng(png_tmp, plots,
                       "terranav odometry: " + std::to_string(frames.size()) + " frames, " +
                           std::to_string(lost) + " lost");
  }
  txn.Commit();
  std::ostringstream line;
  line.precision(1);
  line << std::fixed << "odometry: " << frames.size() << " frames, " << tracked << " tracked, "
       << lost << " lost; per frame";
  for (const StageTiming& s : total.stages()) line << " " << s.stage << " " << s.ms / frames.size();
  line << " ms, total " << total.TotalMs() / frames.size() << " ms";
  PrintLine(line.str());
  PrintLine("wrote " + a.out + (a.png.empty() ? "" : " and " + a.png));
  return kExitOk;
}

}  // namespace

void AddOdometryCommand(CLI::App& app, Runner* run) {
  auto a = std::make_shared<OdometryArgs>();
  auto* cmd = app.add_subcommand(
      "odometry", "Stereo visual odometry of a simulated traverse or a KITTI sequence: track CSV");
  cmd->add_option("MANIFEST", a->manifest, "Traverse dataset folder or its manifest.json");
  cmd->add_option("--kitti", a->kitti,
                  "KITTI odometry folder (image_l/, image_r/, calib.txt; poses.txt only drawn)");
  cmd->add_option("-o,--output", a->out, "Track CSV (README.md, \"Visual odometry\")");
  cmd->add_option("--png", a->png,
                  "The track drawn with the wheel odometry (and the truth, where the dataset "
                  "has it: an evaluation drawing)");
  cmd->add_option("--features", a->features, "Keypoints: orb (fast) or sift")
      ->check(CLI::IsMember({"orb", "sift"}))
      ->capture_default_str();
  cmd->add_option("--depth", a->depth,
                  "Keypoint depth: stereo-match (descriptors along the rows) or disparity-map "
                  "(terranav's dense stereo matcher)")
      ->check(CLI::IsMember({"stereo-match", "disparity-map"}))
      ->capture_default_str();
  cmd->callback([run, a] { *run = [a] { return RunOdometry(*a); }; });
}

}  // namespace terranav::cli
