// terranav stereo LEFT RIGHT -o DISP.pfm [--rig rig.json] [--min-disparity-px N] [--num-disparities
// N]
//   [--cost census9x7|census7x7|census5x5|ncc] [--paths 1|4|8] [--backend
//   auto|cpu|vulkan|cpu-reference]
//   [--right-disparity DISP_R.pfm] [--png preview.png] [--points cloud.ply] [--max-range-m R]
//   [--rectified DIR] [--timing] [--json]
// Dense stereo (stereo/stereo_matcher.h): Middlebury PFM disparities (+inf invalid), a colour
// preview with a legend, and a coloured PLY point cloud through the (rectified) rig.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgproc.hpp>

#include "cli_common.h"
#include "commands.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "terranav/core/opencv.h"
#include "terranav/core/output_transaction.h"
#include "terranav/stereo/point_cloud.h"
#include "terranav/stereo/rectify.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::cli {
namespace {

struct StereoArgs {
  std::string left, right, out, rig, right_disparity, png, points, rectified;
  int min_disparity = 0;
  int num_disparities = 128;
  std::string cost = "census9x7";
  int paths = stereo::StereoMatcherOptions{}.paths;
  std::string backend = "auto";
  double max_range_m = 30.0;
  // Most cost-volume cells (width x height x disparities) of one run, checked before matching:
  // 2^31 holds a full-size Middlebury 2014 pair (about 3000 x 2000 px) at 256 disparities.
  double max_cells = 2147483648.0;
  bool timing = false, json = false;
};

Image<uint8_t> ToGrey(const Image<uint8_t>& image) {
  if (image.channels() == 1) return image;
  Image<uint8_t> grey(image.width(), image.height());
  cv::Mat g = ToCvMat(grey.view());
  cv::cvtColor(ToCvMat(image.view()), g,
               image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
  return grey;
}

// Turbo colour map of the valid disparities over [lo, hi], invalid black, with a legend bar and
// its end values below the map.
Image<uint8_t> Preview(ImageView<const int16_t> d, double lo, double hi) {
  const int w = d.width(), h = d.height(), legend = 36;
  cv::Mat grey(h + legend, w, CV_8UC1, cv::Scalar(0)), mask(h + legend, w, CV_8UC1, cv::Scalar(0));
  const double span = std::max(hi - lo, 1e-6);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      if (d(x, y) == stereo::kInvalidDisparityQ4) continue;
      grey.at<uint8_t>(y, x) = cv::saturate_cast<uint8_t>(255.0 * (d(x, y) / 16.0 - lo) / span);
      mask.at<uint8_t>(y, x) = 255;
    }
  const int bar_x0 = std::min(w / 4, 80), bar_x1 = std::max(bar_x0 + 1, w - std::min(w / 4, 80));
  for (int y = h + 4; y < h + 16; ++y)
    for (int x = bar_x0; x < bar_x1; ++x) {
      grey.at<uint8_t>(y, x) =
          cv::saturate_cast<uint8_t>(255.0 * (x - bar_x0) / std::max(1, bar_x1 - bar_x0 - 1));
      mask.at<uint8_t>(y, x) = 255;
    }
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar::all(0), ~mask);
  char text[64];
  std::snprintf(text, sizeof(text), "%.1f px", lo);
  cv::putText(colour, text, cv::Point(2, h + 30), cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar::all(255), 1);
  std::snprintf(text, sizeof(text), "%.1f px", hi);
  cv::putText(colour, text, cv::Point(std::max(0, bar_x1 - 40), h + 30), cv::FONT_HERSHEY_SIMPLEX,
              0.4, cv::Scalar::all(255), 1);
  cv::putText(colour, "disparity (black: invalid)", cv::Point(std::max(0, w / 2 - 80), h + 30),
              cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar::all(255), 1);
  Image<uint8_t> out(colour.cols, colour.rows, 3);
  colour.copyTo(ToCvMat(out.view()));
  return out;
}

int RunStereo(const StereoArgs& a) {
  // Every argument, path and extension before any work (README.md "Errors, exit codes and
  // limits"); the outputs are renamed into place together at the end.
  TN_CHECK(a.points.empty() || !a.rig.empty(), InvalidArgument,
           "--points " << a.points << ": needs --rig (the geometry for depth)");
  TN_CHECK(a.rectified.empty() || !a.rig.empty(), InvalidArgument,
           "--rectified " << a.rectified << ": needs --rig (nothing to rectify without one)");
  stereo::StereoMatcherOptions o;
  o.min_disparity = a.min_disparity;
  o.num_disparities = a.num_disparities;
  o.cost = stereo::ParseMatchingCost(a.cost);
  o.paths = a.paths;
  o.Validate();
  const Backend backend = ParseBackend(a.backend, "--backend");
  stereo::PointCloudOptions pco;
  pco.max_range_m = a.max_range_m;
  pco.Validate();

  OutputTransaction out;
  out.AddInput(a.left, "left image");
  out.AddInput(a.right, "right image");
  out.AddInput(a.rig, "--rig");
  const std::string disp_path = out.AddFile(a.out, "-o", {".pfm"});
  const std::string right_path =
      a.right_disparity.empty() ? ""
                                : out.AddFile(a.right_disparity, "--right-disparity", {".pfm"});
  const std::string png_path =
      a.png.empty() ? "" : out.AddFile(a.png, "--png", ImageWriteExtensions());
  const std::string points_path =
      a.points.empty() ? "" : out.AddFile(a.points, "--points", {".ply"});
  // --rectified DIR: three files in an existing folder, or a new folder built whole.
  std::string rect_left, rect_right, rect_json;
  if (!a.rectified.empty()) {
    std::error_code ec;
    if (std::filesystem::is_directory(a.rectified, ec)) {
      const std::filesystem::path d(a.rectified);
      rect_left = out.AddFile((d / "left_rectified.png").string(), "--rectified");
      rect_right = out.AddFile((d / "right_rectified.png").string(), "--rectified");
      rect_json = out.AddFile((d / "rig_rectified.json").string(), "--rectified");
    } else {
      const std::filesystem::path d(
          out.AddFolder(a.rectified, "--rectified", "rig_rectified.json"));
      rect_left = (d / "left_rectified.png").string();
      rect_right = (d / "right_rectified.png").string();
      rect_json = (d / "rig_rectified.json").string();
    }
  }

  Image<uint8_t> left = ReadImage8(a.left), right = ReadImage8(a.right);
  TN_CHECK(left.width() == right.width() && left.height() == right.height(), InvalidArgument,
           "left " << a.left << " is " << left.width() << "x" << left.height() << " but right "
                   << a.right << " is " << right.width() << "x" << right.height()
                   << ": the pair must have one size");
  const double cells = static_cast<double>(left.width()) * left.height() * o.num_disparities;
  TN_CHECK(cells <= a.max_cells, InvalidArgument,
           a.left << ": " << left.width() << "x" << left.height() << " px x " << o.num_disparities
                  << " disparities = " << static_cast<long long>(cells)
                  << " cost-volume cells, over the limit of " << static_cast<long long>(a.max_cells)
                  << " (raise it with --max-cells)");
  std::unique_ptr<stereo::StereoRectifier> rectifier;
  if (!a.rig.empty()) {
    const StereoRig rig = ReadRigJson(a.rig);
    TN_CHECK(rig.left.width == left.width() && rig.left.height == left.height(), InvalidArgument,
             "--rig " << a.rig << ": calibrated for " << rig.left.width << "x" << rig.left.height
                      << " images but " << a.left << " is " << left.width() << "x"
                      << left.height());
    try {
      rectifier = std::make_unique<stereo::StereoRectifier>(rig);
    } catch (const InvalidArgument& e) {
      TN_THROW(InvalidArgument, "--rig " << a.rig << ": " << e.what());
    }
    if (!rectifier->passthrough()) {
      Image<uint8_t> l2, r2;
      rectifier->Rectify(left, right, l2, r2);
      left = std::move(l2);
      right = std::move(r2);
    }
  }
  const Image<uint8_t> grey_left = ToGrey(left), grey_right = ToGrey(right);

  auto matcher = stereo::StereoMatcher::Create(o, backend);
  Image<int16_t> disp(left.width(), left.height()), disp_right;
  if (!a.right_disparity.empty()) disp_right = Image<int16_t>(left.width(), left.height());
  const auto t0 = std::chrono::steady_clock::now();
  matcher->Compute(grey_left, grey_right, disp, disp_right.view());
  const double wall_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();

  stereo::PointCloud cloud;
  if (!a.points.empty())
    cloud = stereo::DisparityToPointCloud(disp, rectifier->rectified(), left, pco);

  // Every output under its temporary name, then all renamed into place together.
  WritePfm(disp_path, stereo::DisparityQ4ToFloat(disp));
  if (!right_path.empty()) WritePfm(right_path, stereo::DisparityQ4ToFloat(disp_right));
  if (!png_path.empty())
    WriteImage(png_path, Preview(disp, o.min_disparity, o.min_disparity + o.num_disparities - 1));
  if (!points_path.empty()) stereo::WritePly(points_path, cloud);
  if (!rect_json.empty()) {
    WriteImage(rect_left, left);
    WriteImage(rect_right, right);
    WriteFileAtomic(rect_json, rectifier->rectified().ToJson());
  }
  out.Commit();

  const double density = stereo::DisparityDensity(disp);
  if (a.json) {
    nlohmann::json j;
    j["left"] = a.left;
    j["right"] = a.right;
    j["output"] = a.out;
    j["width_px"] = left.width();
    j["height_px"] = left.height();
    j["backend"] = std::string(BackendName(matcher->backend()));
    j["device"] = matcher->device_name();
    j["settings"] = {{"min_disparity_px", o.min_disparity},
                     {"num_disparities", o.num_disparities},
                     {"cost", std::string(stereo::MatchingCostName(o.cost))},
                     {"paths", o.paths},
                     {"p1", o.p1},
                     {"p2", o.p2},
                     {"p2_edge_adaptive", o.p2_edge_adaptive},
                     {"uniqueness_ratio", o.uniqueness_ratio},
                     {"lr_check", o.lr_check},
                     {"lr_max_diff_px", o.lr_max_diff_px},
                     {"median", o.median},
                     {"speckle_window_size_px", o.speckle_window_size},
                     {"speckle_range_px", o.speckle_range},
                     {"rectified", rectifier != nullptr && !rectifier->passthrough()}};
    j["density"] = density;
    j["wall_ms"] = wall_ms;
    nlohmann::json stages = nlohmann::json::object();
    for (const auto& s : matcher->last_timing().stages()) stages[s.stage] = s.ms;
    j["timing_ms"] = stages;
    if (!a.points.empty()) j["points"] = cloud.points_m.size();
    PrintLine(j.dump(2));
  } else {
    char line[256];
    std::snprintf(line, sizeof(line),
                  "%s: %dx%d, disparities [%d, %d], %s, %d paths, density %.1f%%, %.1f ms (%s)",
                  a.out.c_str(), left.width(), left.height(), o.min_disparity,
                  o.min_disparity + o.num_disparities - 1,
                  std::string(stereo::MatchingCostName(o.cost)).c_str(), o.paths, 100.0 * density,
                  wall_ms, matcher->device_name().c_str());
    PrintLine(line);
    if (!a.points.empty())
      PrintLine(a.points + ": " + std::to_string(cloud.points_m.size()) + " points");
    if (a.timing) PrintLine("timing: " + matcher->last_timing().ToString());
  }
  return kExitOk;
}

}  // namespace

void AddStereoCommand(CLI::App& app, Runner* run) {
  auto a = std::make_shared<StereoArgs>();
  auto* c =
      app.add_subcommand("stereo", "Dense stereo disparity (census/NCC + semi-global matching)");
  c->add_option("left", a->left, "Left image (grey or colour; converted to grey)")->required();
  c->add_option("right", a->right, "Right image, same size")->required();
  c->add_option("-o,--output", a->out,
                "Left disparity map, Middlebury PFM (float px, +inf invalid)")
      ->required();
  c->add_option("--rig", a->rig,
                "Stereo rig JSON; the pair is rectified unless the rig already is");
  c->add_option("--min-disparity-px", a->min_disparity, "Smallest disparity [px]");
  AddDeprecatedAlias(c, "--min-disparity", "--min-disparity-px", a->min_disparity);
  c->add_option("--num-disparities", a->num_disparities,
                "Number of disparities, multiple of 16 in [16, " +
                    std::to_string(stereo::kMaxNumDisparities) + "]")
      ->check(InRange(16, stereo::kMaxNumDisparities));  // the multiple: Validate()
  c->add_option("--cost", a->cost, "census9x7|census7x7|census5x5|ncc");
  c->add_option("--paths", a->paths, "SGM paths: 1, 4 or 8");
  c->add_option("--backend", a->backend, "auto|cpu|vulkan|cpu-reference");
  c->add_option("--right-disparity", a->right_disparity, "Right disparity map, PFM");
  AddDeprecatedAlias(c, "--right-out", "--right-disparity", a->right_disparity);
  c->add_option("--png", a->png, "Colour-mapped preview with a legend (PNG)");
  CLI::Option* points =
      c->add_option("--points", a->points, "Coloured point cloud, binary PLY (needs --rig)");
  c->add_option("--max-range-m", a->max_range_m, "Point cloud range limit [m]")
      ->check(Positive())
      ->needs(points)
      ->capture_default_str();
  c->add_option("--max-cells", a->max_cells,
                "Most cost-volume cells, width x height x disparities (a limit on the work)")
      ->check(Positive())
      ->capture_default_str();
  c->add_option("--rectified", a->rectified,
                "Folder for the rectified pair and rig_rectified.json");
  AddDeprecatedAlias(c, "--rectified-out", "--rectified", a->rectified);
  c->add_flag("--timing", a->timing, "Print per-stage timings");
  c->add_flag("--json", a->json, "Print settings, timings and density as JSON");
  c->callback([run, a] { *run = [a] { return RunStereo(*a); }; });
}

}  // namespace terranav::cli
