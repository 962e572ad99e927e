// terranav horizon render (--tiles DIR | --dem FILE) (--at E,N | --poses poses.csv) ... -o OUT.csv
// Horizon profiles (azimuth_deg, elevation_deg, distance_m) or, with --camera, camera horizon
// curves (the horizon CSV of horizon_curve.h) rendered from an elevation model (horizon/render.h).
#include <cmath>
#include <fstream>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <sstream>

#include "cli_common.h"
#include "commands.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "terranav/core/log.h"
#include "terranav/core/opencv.h"
#include "terranav/core/output_transaction.h"
#include "terranav/gpu/context.h"
#include "terranav/horizon/poses_csv.h"
#include "terranav/horizon/render.h"
#ifdef TERRANAV_HORIZON_RASTER
#include "terranav/horizon/render_raster.h"
#endif

namespace terranav::cli {
namespace {

constexpr double kDeg = M_PI / 180.0;

struct RenderArgs {
  std::string tiles, dem, at, poses, camera, output, png;
  std::string body = "mars", method = "raycast", backend = "auto";
  double observer_height_m = 1.5, azimuth_step_deg = 0.1, max_range_m = 10000, lod_error_deg = 0.01;
  double roll_deg = 0, pitch_deg = 0, azimuth_deg = 0;
  double host_budget_mib = 1024;
  // Most horizon samples of one run (observers x azimuths, or poses x camera columns), checked
  // before rendering: 1e8 samples hold 800 MB of profiles (elevation and distance, float32).
  double max_samples = 1e8;
  int raster_level = 0;
  bool local = false;
  CLI::Option* raster_level_opt = nullptr;
};

std::vector<double> SplitNumbers(const std::string& line, const std::string& where) {
  std::vector<double> v;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(item, &used));
      while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
      TN_CHECK(used == item.size(), InvalidArgument, where << ": '" << item << "' is not a number");
    } catch (const std::logic_error&) {
      TN_THROW(InvalidArgument, where << ": '" << item << "' is not a number");
    }
  }
  return v;
}

std::string Fmt(double v, int prec) {
  if (std::isnan(v)) return "nan";
  std::ostringstream s;
  s.setf(std::ios::fixed);
  s.precision(prec);
  s << v;
  return s.str();
}

// Elevation against azimuth, one colour per observer, grid every 30 degrees / 5 degrees.
void PlotProfiles(const std::string& path, const std::vector<horizon::HorizonProfile>& profiles) {
  double lo = 1e9, hi = -1e9;
  for (const auto& p : profiles)
    for (float e : p.elevation_rad)
      if (!std::isnan(e)) {
        lo = std::min(lo, e / kDeg);
        hi = std::max(hi, e / kDeg);
      }
  if (lo > hi) lo = -1, hi = 1;
  lo = std::floor(lo / 5) * 5 - 5;
  hi = std::ceil(hi / 5) * 5 + 5;
  const int w = 1440, h = 480, m = 40;
  cv::Mat img(h, w, CV_8UC3, cv::Scalar(255, 255, 255));
  auto px = [&](double az_deg, double el_deg) {
    return cv::Point(static_cast<int>(m + az_deg / 360.0 * (w - 2 * m)),
                     static_cast<int>(h - m - (el_deg - lo) / (hi - lo) * (h - 2 * m)));
  };
  for (int a = 0; a <= 360; a += 30) {
    cv::line(img, px(a, lo), px(a, hi), cv::Scalar(220, 220, 220));
    cv::putText(img, std::to_string(a), px(a, lo) + cv::Point(-10, 18), cv::FONT_HERSHEY_SIMPLEX,
                0.4, cv::Scalar(0, 0, 0));
  }
  for (double e = lo; e <= hi + 1e-9; e += 5) {
    cv::line(img, px(0, e), px(360, e),
             e == 0 ? cv::Scalar(120, 120, 120) : cv::Scalar(220, 220, 220));
    cv::putText(img, Fmt(e, 0), px(0, e) + cv::Point(-34, 4), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 0));
  }
  const cv::Scalar colours[] = {
      {200, 80, 0}, {0, 120, 0}, {0, 0, 200}, {150, 0, 150}, {0, 140, 200}};
  for (size_t k = 0; k < profiles.size(); ++k) {
    const auto& p = profiles[k];
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < p.size(); ++i) {
      const double az =
          std::fmod((p.start_azimuth_rad + i * p.azimuth_step_rad) / kDeg + 360.0, 360.0);
      if (std::isnan(p.elevation_rad[i])) continue;
      if (!pts.empty() && px(az, 0).x < pts.back().x) {
        cv::polylines(img, pts, false, colours[k % 5], 1, cv::LINE_AA);
        pts.clear();
      }
      pts.push_back(px(az, p.elevation_rad[i] / kDeg));
    }
    cv::polylines(img, pts, false, colours[k % 5], 1, cv::LINE_AA);
  }
  cv::putText(img, "horizon elevation [deg] vs azimuth [deg, clockwise from north]",
              cv::Point(m, 24), cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0));
  WriteImage(path, FromCvMat<const uint8_t>(img));
}

// The implied sky mask (sky blue, ground brown) with the curve drawn over it.
void PlotCurve(const std::string& path, const horizon::HorizonCurve& curve,
               const PinholeCamera& cam) {
  const Image<uint8_t> mask = horizon::SkyMaskFromCurve(curve);
  cv::Mat img(cam.height, cam.width, CV_8UC3);
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u)
      img.at<cv::Vec3b>(v, u) = mask(u, v) ? cv::Vec3b(235, 206, 135) : cv::Vec3b(60, 90, 140);
  std::vector<cv::Point> pts;
  for (int u = 0; u < cam.width; ++u) {
    if (curve.HasBoundary(u)) pts.emplace_back(u, static_cast<int>(std::lround(curve.row_px[u])));
  }
  if (!pts.empty()) cv::polylines(img, pts, false, cv::Scalar(0, 0, 255), 2, cv::LINE_AA);
  WriteImage(path, FromCvMat<const uint8_t>(img));
}

int RunRender(const RenderArgs& a) {
  TN_CHECK(a.tiles.empty() != a.dem.empty(), InvalidArgument,
           "give exactly one of --tiles DIR or --dem FILE");
  TN_CHECK(a.at.empty() != a.poses.empty(), InvalidArgument,
           "give exactly one of --at E,N or --poses poses.csv");
  TN_CHECK(a.method == "raycast" || a.method == "raster", InvalidArgument,
           "--method=" << a.method << ": must be raycast or raster");
#ifndef TERRANAV_HORIZON_RASTER
  TN_CHECK(a.method == "raycast", InvalidArgument,
           "--method=raster: the EGL rasterisation path is not part of this build "
           "(TERRANAV_WITH_EGL=OFF); "
           "use --method raycast");
#endif
  TN_CHECK(a.method == "raycast" || !a.camera.empty(), InvalidArgument,
           "--method=raster renders camera horizon curves only: give --camera cam.json, or use "
           "--method raycast "
           "for profiles");
  TN_CHECK(a.raster_level_opt->count() == 0 || a.method == "raster", InvalidArgument,
           "--raster-level=" << a.raster_level << ": only means something with --method raster");
  // In [1, 2^20] MiB by its validator, so the byte count fits a size_t.
  terrain::TileCacheOptions cache;
  cache.host_budget_bytes = static_cast<size_t>(a.host_budget_mib * 1024 * 1024);
  horizon::HorizonRenderOptions o;
  // deg * M_PI / 180 as the library converted before its options were in radians (same steps).
  o.azimuth_step_rad = a.azimuth_step_deg * M_PI / 180.0;
  o.max_range_m = a.max_range_m;
  o.body_radius_m = horizon::ParseBodyRadius(a.body, "--body");
  o.lod_error_rad = a.lod_error_deg * M_PI / 180.0;
  o.Validate();
  const horizon::CameraPose at_pose = [&] {
    horizon::CameraPose p;
    if (a.at.empty()) return p;
    const std::vector<double> en = SplitNumbers(a.at, "--at");
    TN_CHECK(en.size() == 2 && std::isfinite(en[0]) && std::isfinite(en[1]), InvalidArgument,
             "--at=" << a.at << ": expected E,N (two finite numbers)");
    p.position = {en[0], en[1], a.observer_height_m, true};
    p.roll_rad = a.roll_deg * kDeg;
    p.pitch_rad = a.pitch_deg * kDeg;
    p.heading_rad = a.azimuth_deg * kDeg;
    return p;
  }();

  // Paths and extensions before any work; the outputs are renamed into place together.
  OutputTransaction out;
  out.AddInput(a.tiles, "--tiles");
  out.AddInput(a.dem, "--dem");
  out.AddInput(a.poses, "--poses");
  out.AddInput(a.camera, "--camera");
  const std::string csv_path = out.AddFile(a.output, "-o");
  const std::string png_path =
      a.png.empty() ? "" : out.AddFile(a.png, "--png", ImageWriteExtensions());

  std::optional<PinholeCamera> cam;
  if (!a.camera.empty()) cam = ReadCameraJson(a.camera);

  std::shared_ptr<terrain::TilePyramid> pyr = a.tiles.empty()
                                                  ? terrain::TilePyramid::FromDem(a.dem, 256, cache)
                                                  : terrain::TilePyramid::Open(a.tiles, cache);
  // Map coordinates need a CRS (as `simulate --dem` requires); --local takes the grid as metres.
  TN_CHECK(a.dem.empty() || a.local || !pyr->index().crs_wkt.empty(), InvalidArgument,
           "--dem " << a.dem
                    << ": has no CRS, so map coordinates (--at, --poses) mean nothing; give a DEM "
                       "with a CRS, or --local to take its grid as metres");
  std::unique_ptr<horizon::HorizonRenderer> renderer;
  if (a.method == "raycast")
    renderer = horizon::HorizonRenderer::Create(pyr, o, ParseBackend(a.backend, "--backend"));

  std::vector<horizon::CameraPose> poses;
  if (!a.at.empty()) {
    poses.push_back(at_pose);
  } else {
    poses = horizon::ReadPosesCsv(a.poses, a.observer_height_m);
  }
  // The work, estimated before any profile is allocated.
  const double per_pose = cam ? static_cast<double>(cam->width) * 4  // a camera fan, padded
                              : std::ceil(360.0 / a.azimuth_step_deg);
  const double samples = per_pose * static_cast<double>(poses.size());
  TN_CHECK(samples <= a.max_samples, InvalidArgument,
           poses.size() << " pose(s) x " << static_cast<long long>(per_pose)
                        << (cam ? " samples per camera" : " azimuths") << " = "
                        << static_cast<long long>(samples) << " horizon samples, over the limit of "
                        << static_cast<long long>(a.max_samples)
                        << " (raise it with --max-samples)");
  if (!a.local) {
    for (auto& p : poses) {
      p.position.x_m = pyr->LocalX(p.position.x_m);
      p.position.y_m = pyr->LocalY(p.position.y_m);
    }
  }
  const bool batch = poses.size() > 1;
  std::ostringstream csv;
  if (a.camera.empty()) {
    std::vector<horizon::Observer> obs;
    for (const auto& p : poses) obs.push_back(p.position);
    const std::vector<horizon::HorizonProfile> profiles = renderer->Profiles(obs);
    csv << (batch ? "observer," : "") << "azimuth_deg,elevation_deg,distance_m\n";
    for (size_t k = 0; k < profiles.size(); ++k) {
      const auto& p = profiles[k];
      for (size_t i = 0; i < p.size(); ++i) {
        if (batch) csv << k << ",";
        csv << Fmt((p.start_azimuth_rad + i * p.azimuth_step_rad) / kDeg, 4) << ","
            << Fmt(p.elevation_rad[i] / kDeg, 5) << "," << Fmt(p.distance_m[i], 2) << "\n";
      }
    }
    WriteFileAtomic(csv_path, csv.str());
    if (!png_path.empty()) PlotProfiles(png_path, profiles);
    out.Commit();
    PrintLine("wrote " + std::to_string(profiles.size()) + " profile(s) of " +
              std::to_string(profiles[0].size()) + " azimuths to " + a.output + " (" +
              std::string(BackendName(renderer->backend())) + ", " +
              renderer->last_timing().ToString() + ")");
  } else {
    std::vector<horizon::HorizonCurve> curves;
    std::string method_info;
    if (renderer) {
      curves = renderer->CameraCurves(*cam, poses);
      method_info =
          std::string(BackendName(renderer->backend())) + ", " + renderer->last_timing().ToString();
    } else {
#ifdef TERRANAV_HORIZON_RASTER
      horizon::RasterHorizonOptions ro;
      ro.level = a.raster_level;
      auto raster = horizon::RasterHorizonRenderer::Create(pyr, o, ro);
      curves = raster->CameraCurves(*cam, poses);
      method_info = "raster, level " + std::to_string(a.raster_level) + ", " +
                    raster->last_timing().ToString();
#endif
    }
    horizon::WriteHorizonCurveCsv(csv_path, curves);
    if (!png_path.empty()) PlotCurve(png_path, curves[0], *cam);
    out.Commit();
    PrintLine("wrote " + std::to_string(curves.size()) + " camera curve(s) of " +
              std::to_string(cam->width) + " columns to " + a.output + " (" + method_info + ")");
  }
  return kExitOk;
}

}  // namespace

void AddHorizonRenderSubcommand(CLI::App* horizon, Runner* run) {
  auto* cmd = horizon->add_subcommand(
      "render", "Render horizon profiles or camera horizon curves from a DEM");
  auto a = std::make_shared<RenderArgs>();
  cmd->add_option("--tiles", a->tiles, "Tile pyramid directory (terranav tiles build)");
  cmd->add_option("--dem", a->dem,
                  "A single DEM with square north-up pixels, used whole at its resolution");
  cmd->add_option("--at", a->at, "Observer E,N in the map CRS (with --local: local frame metres)");
  CLI::Option* poses_opt = cmd->add_option(
      "--poses", a->poses, "CSV: east_m,north_m[,height_m|z_m][,azimuth_deg,pitch_deg,roll_deg]");
  cmd->add_flag("--local", a->local,
                "Coordinates are in the pyramid's local frame, not map coordinates");
  cmd->add_option("--observer-height-m", a->observer_height_m, "Eye height above ground [m]")
      ->check(NonNegative())
      ->capture_default_str();
  cmd->add_option("--azimuth-step-deg", a->azimuth_step_deg, "Profile azimuth step [deg]")
      ->check(InRange(0.001, 90))
      ->capture_default_str();
  cmd->add_option("--max-range-m", a->max_range_m, "Maximum range [m]")
      ->check(InRange(1, horizon::HorizonRenderOptions::kMaxRangeM))
      ->capture_default_str();
  cmd->add_option("--body", a->body, "mars, moon, earth, none, or a radius in metres")
      ->capture_default_str();
  cmd->add_option("--lod-error-deg", a->lod_error_deg, "Level-of-detail angular error budget [deg]")
      ->check(InRange(1e-9, 10))
      ->capture_default_str();
  CLI::Option* camera = cmd->add_option(
      "--camera", a->camera, "Camera intrinsics JSON: render camera curves instead of profiles");
  // The orientation is the camera's with --at: without --camera, or with --poses (whose columns
  // hold it), it would be ignored, so it is an error.
  for (CLI::Option* opt :
       {cmd->add_option("--roll-deg", a->roll_deg, "Camera roll with --at [deg]")->check(Finite()),
        cmd->add_option("--pitch-deg", a->pitch_deg, "Camera pitch with --at [deg]")
            ->check(InRange(-90, 90)),
        cmd->add_option(
               "--azimuth-deg", a->azimuth_deg,
               "Camera azimuth (of the optical axis, clockwise from north) with --at [deg]")
            ->check(Finite()),
        AddDeprecatedAlias(cmd, "--yaw-deg", "--azimuth-deg", a->azimuth_deg)->check(Finite())}) {
    opt->capture_default_str()->needs(camera)->excludes(poses_opt);
  }
  cmd->add_option("--method", a->method,
                  "raycast, or raster (EGL rasterisation of one pyramid level; camera curves only)")
      ->capture_default_str();
  a->raster_level_opt =
      cmd->add_option("--raster-level", a->raster_level, "Pyramid level drawn by --method raster")
          ->check(CLI::Range(0, 23))
          ->capture_default_str();
  cmd->add_option("--backend", a->backend, "auto, cpu, cpu-reference or vulkan")
      ->capture_default_str();
  cmd->add_option("--host-budget-mib", a->host_budget_mib, "Host tile cache budget [MiB]")
      ->check(InRange(1, 1048576))
      ->capture_default_str();
  cmd->add_option("--max-samples", a->max_samples,
                  "Most horizon samples (poses x azimuths or camera columns), a limit on the work")
      ->check(Positive())
      ->capture_default_str();
  cmd->add_option("-o,--output", a->output,
                  "Output CSV: a profile, or with --camera the horizon CSV (README.md)")
      ->required();
  cmd->add_option("--png", a->png, "Plot of the profile (or the camera's sky mask and curve)");
  cmd->callback([run, a] { *run = [a]() -> int { return RunRender(*a); }; });
}

}  // namespace terranav::cli
