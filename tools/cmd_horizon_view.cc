// terranav horizon view PANORAMA -o view.png: a pinhole view cut from an equirectangular panorama
// (a Stellarium spherical landscape folder or a plain image; horizon/panorama.h), with the sky
// mask, the per-column truth rows and the camera JSON, so that `horizon detect` can follow:
//
//   terranav horizon view PANORAMA_DIR_OR_IMAGE -o view.png [--azimuth-deg A] [--pitch-deg P]
//       [--roll-deg R] [--hfov-deg F] [--width-px W] [--height-px H] [--mask mask.png]
//       [--truth-csv truth.csv] [--camera-json cam.json] [--sky file|gradient|constant]
//       [--sky-grey-dn G] [--noise-sigma-dn S] [--seed N] [--top-elevation-deg T]
//       [--bottom-elevation-deg B] [--left-azimuth-deg L]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "cli_common.h"
#include "commands.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "terranav/core/output_transaction.h"
#include "terranav/horizon/detect.h"
#include "terranav/horizon/horizon_curve.h"
#include "terranav/horizon/panorama.h"

namespace terranav::cli {

namespace {

struct ViewArgs {
  std::string panorama, output, mask, truth_csv, camera_json, sky = "file";
  double azimuth_deg = 0, pitch_deg = 0, roll_deg = 0, hfov_deg = 60;
  int width = 640, height = 480;
  double sky_grey = 128, noise_sigma = 0;
  uint32_t seed = 1;
  double top_elevation_deg = 90, bottom_elevation_deg = -90, left_azimuth_deg = 90;
  // Set when the option was given (geometry overrides).
  CLI::Option *top_opt = nullptr, *bottom_opt = nullptr, *left_opt = nullptr;
  CLI::Option *top_alias = nullptr, *bottom_alias = nullptr;  // the names before the naming rule
  CLI::Option *sky_grey_opt = nullptr, *sky_grey_alias = nullptr;
};

horizon::PanoramaSky ParseSky(const std::string& s) {
  if (s == "file") return horizon::PanoramaSky::kFile;
  if (s == "gradient") return horizon::PanoramaSky::kBrightGradient;
  if (s == "constant") return horizon::PanoramaSky::kConstant;
  TN_THROW(InvalidArgument, "--sky=" << s << ": must be file, gradient or constant");
}

int RunView(const ViewArgs& a) {
  // Arguments first, so that a usage error touches no file.
  TN_CHECK(a.width >= 1 && a.width <= 16384, InvalidArgument,
           "--width-px=" << a.width << ": must be in [1, 16384]");
  TN_CHECK(a.height >= 1 && a.height <= 16384, InvalidArgument,
           "--height-px=" << a.height << ": must be in [1, 16384]");
  TN_CHECK(std::isfinite(a.hfov_deg) && a.hfov_deg > 0 && a.hfov_deg < 175, InvalidArgument,
           "--hfov-deg=" << a.hfov_deg << ": must be in (0, 175)");
  for (const auto& [name, v] :
       {std::pair{"--azimuth-deg", a.azimuth_deg}, std::pair{"--pitch-deg", a.pitch_deg},
        std::pair{"--roll-deg", a.roll_deg}}) {
    TN_CHECK(std::isfinite(v), InvalidArgument, name << "=" << v << ": must be finite");
  }
  horizon::PanoramaViewOptions options;
  options.sky = ParseSky(a.sky);
  TN_CHECK(a.sky_grey_opt->count() + a.sky_grey_alias->count() == 0 ||
               options.sky == horizon::PanoramaSky::kConstant,
           InvalidArgument,
           "--sky-grey-dn=" << a.sky_grey << ": only means something with --sky constant");
  options.sky_grey = a.sky_grey;
  options.noise_sigma = a.noise_sigma;
  options.noise_seed = a.seed;
  options.Validate();
  // Paths and extensions before any work; the outputs are renamed into place together.
  OutputTransaction out;
  out.AddInput(a.panorama, "panorama");
  const std::string view_path = out.AddFile(a.output, "-o", ImageWriteExtensions());
  const std::string mask_path =
      a.mask.empty() ? "" : out.AddFile(a.mask, "--mask", ImageWriteExtensions());
  const std::string truth_path = a.truth_csv.empty() ? "" : out.AddFile(a.truth_csv, "--truth-csv");
  const std::string camera_path =
      a.camera_json.empty() ? "" : out.AddFile(a.camera_json, "--camera-json", {".json"});

  horizon::EquirectPanorama pano = horizon::LoadPanorama(a.panorama);
  if (a.top_opt->count() + a.top_alias->count() > 0) pano.top_alt_deg = a.top_elevation_deg;
  if (a.bottom_opt->count() + a.bottom_alias->count() > 0)
    pano.bottom_alt_deg = a.bottom_elevation_deg;
  if (a.left_opt->count() > 0) pano.left_azimuth_deg = a.left_azimuth_deg;
  pano.Validate();
  TN_CHECK(pano.has_alpha() || (a.mask.empty() && a.truth_csv.empty()), InvalidArgument,
           a.panorama << " has no alpha channel (" << pano.image.channels()
                      << " channels), so there is no sky mask for --mask / --truth-csv");

  const double k = M_PI / 180.0;
  const PinholeCamera camera = PinholeCamera::FromFov(a.width, a.height, a.hfov_deg * k);
  const Rigid3d world_from_camera =
      WorldFromCamera(a.azimuth_deg * k, a.pitch_deg * k, a.roll_deg * k);
  const horizon::PanoramaView v =
      horizon::CutPanoramaView(pano, camera, world_from_camera, options);

  WriteImage(view_path, v.grey.view());
  if (!a.mask.empty()) {
    Image<uint8_t> mask(v.sky_mask.width(), v.sky_mask.height());
    for (int y = 0; y < mask.height(); ++y)
      for (int x = 0; x < mask.width(); ++x) mask(x, y) = v.sky_mask(x, y) ? 255 : 0;
    WriteImage(mask_path, mask.view());
  }
  if (!a.truth_csv.empty()) {
    // The true curve in the horizon CSV (README.md "Horizon CSVs"), with its angles.
    horizon::HorizonCurve truth =
        horizon::HorizonCurveFromFirstGroundRows(v.first_ground_row, a.height);
    horizon::SetCurveAngles(truth, camera, world_from_camera);
    horizon::WriteHorizonCurveCsv(truth_path, truth);
  }
  if (!a.camera_json.empty()) WriteCameraJson(camera_path, camera);
  out.Commit();

  char buf[512];
  std::snprintf(
      buf, sizeof(buf),
      "%s: %dx%d view of %s (%dx%d, elevation %.2f..%.2f, left edge at azimuth %.2f), azimuth %.2f "
      "pitch %.2f roll %.2f hfov %.2f deg, fx %.2f px, sky %s",
      a.output.c_str(), a.width, a.height, a.panorama.c_str(), pano.image.width(),
      pano.image.height(), pano.bottom_alt_deg, pano.top_alt_deg, pano.left_azimuth_deg,
      a.azimuth_deg, a.pitch_deg, a.roll_deg, a.hfov_deg, camera.fx,
      horizon::PanoramaSkyName(options.sky));
  PrintLine(buf);
  if (!v.first_ground_row.empty()) {
    const auto [lo, hi] = std::minmax_element(v.first_ground_row.begin(), v.first_ground_row.end());
    std::snprintf(buf, sizeof(buf), "truth horizon rows %d..%d of %d", *lo, *hi, a.height);
    PrintLine(buf);
  }
  return kExitOk;
}

}  // namespace

void AddHorizonViewSubcommand(CLI::App* horizon, Runner* run) {
  auto* cmd = horizon->add_subcommand(
      "view", "Cut a pinhole view (and its true sky mask) from an equirectangular panorama");
  auto a = std::make_shared<ViewArgs>();
  cmd->add_option(
         "panorama", a->panorama,
         "Stellarium spherical landscape folder (landscape.ini) or an equirectangular image")
      ->required();
  cmd->add_option("-o,--output", a->output,
                  "Output grey view (PNG, or any format of the extension)")
      ->required();
  cmd->add_option("--azimuth-deg", a->azimuth_deg, "Camera azimuth, degrees clockwise from north")
      ->check(Finite())
      ->capture_default_str();
  cmd->add_option("--pitch-deg", a->pitch_deg, "Camera pitch, degrees, up positive")
      ->check(InRange(-90, 90))
      ->capture_default_str();
  cmd->add_option("--roll-deg", a->roll_deg, "Camera roll about the optical axis, degrees")
      ->check(Finite())
      ->capture_default_str();
  cmd->add_option("--hfov-deg", a->hfov_deg, "Horizontal field of view, degrees, (0, 175)")
      ->check(InRange(1e-3, 175))
      ->capture_default_str();
  cmd->add_option("--width-px", a->width, "View width [px]")->capture_default_str();
  cmd->add_option("--height-px", a->height, "View height [px]")->capture_default_str();
  AddDeprecatedAlias(cmd, "--width", "--width-px", a->width);
  AddDeprecatedAlias(cmd, "--height", "--height-px", a->height);
  cmd->add_option("--mask", a->mask,
                  "Sky mask PNG: 255 sky, 0 ground (needs a panorama with alpha)");
  cmd->add_option(
      "--truth-csv", a->truth_csv,
      "The true horizon from the alpha matte, as a horizon CSV (README.md \"Horizon CSVs\")");
  cmd->add_option("--camera-json", a->camera_json,
                  "Camera JSON of the view (for horizon detect --camera)");
  AddDeprecatedAlias(cmd, "--camera-out", "--camera-json", a->camera_json);
  cmd->add_option("--sky", a->sky,
                  "Sky behind the alpha matte: file (the texture's own), gradient, constant")
      ->capture_default_str();
  a->sky_grey_opt =
      cmd->add_option("--sky-grey-dn", a->sky_grey, "Grey level of --sky constant [DN], [0, 255]")
          ->check(InRange(0, 255))
          ->capture_default_str();
  cmd->add_option("--noise-sigma-dn", a->noise_sigma, "Gaussian noise [DN, grey levels], [0, 100]")
      ->check(InRange(0, 100))
      ->capture_default_str();
  a->sky_grey_alias =
      AddDeprecatedAlias(cmd, "--sky-grey", "--sky-grey-dn", a->sky_grey)->check(InRange(0, 255));
  AddDeprecatedAlias(cmd, "--noise-sigma", "--noise-sigma-dn", a->noise_sigma)
      ->check(InRange(0, 100));
  cmd->add_option("--seed", a->seed, "Noise seed")->capture_default_str();
  a->top_opt =
      cmd->add_option("--top-elevation-deg", a->top_elevation_deg,
                      "Elevation of the texture's top edge (default: landscape.ini, else 90)")
          ->check(InRange(-90, 90));
  a->bottom_opt =
      cmd->add_option("--bottom-elevation-deg", a->bottom_elevation_deg,
                      "Elevation of the texture's bottom edge (default: landscape.ini, else -90)")
          ->check(InRange(-90, 90));
  a->top_alias =
      AddDeprecatedAlias(cmd, "--top-alt-deg", "--top-elevation-deg", a->top_elevation_deg);
  a->bottom_alias = AddDeprecatedAlias(cmd, "--bottom-alt-deg", "--bottom-elevation-deg",
                                       a->bottom_elevation_deg);
  a->top_alias->check(InRange(-90, 90));
  a->bottom_alias->check(InRange(-90, 90));
  a->left_opt =
      cmd->add_option("--left-azimuth-deg", a->left_azimuth_deg,
                      "Azimuth of the texture's left edge (default: 90 + angle_rotatez, else 90)")
          ->check(Finite());
  cmd->callback([run, a] { *run = [a]() { return RunView(*a); }; });
}

}  // namespace terranav::cli
