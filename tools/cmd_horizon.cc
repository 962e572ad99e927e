// terranav horizon: the `horizon` subcommand group. `horizon detect` finds the skyline in a rover
// image (Bayesian sky/ground model + Viterbi, src/horizon/detect.cc); `horizon render` lives in
// cmd_horizon_render.cc and `horizon view` in cmd_horizon_view.cc; both are added to the group
// below.
//
//   terranav horizon detect IMAGE -o curve.csv [--camera cam.json] [--azimuth-deg A]
//       [--pitch-deg P] [--roll-deg R] [--max-jump-px N] [--png overlay.png]
//       [--backend auto|cpu|vulkan|cpu-reference]
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "cli_common.h"
#include "commands.h"
#include "terranav/core/backend.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"
#include "terranav/core/log.h"
#include "terranav/core/output_transaction.h"
#include "terranav/horizon/detect.h"

namespace terranav::cli {

namespace {

struct DetectArgs {
  std::string image, output, camera, png, backend = "auto";
  int max_jump_px = horizon::HorizonDetectorOptions{}.max_jump_px;
  double azimuth_deg = 0, pitch_deg = 0, roll_deg = 0;
};

int RunDetect(const DetectArgs& a) {
  horizon::HorizonDetectorOptions options;
  options.max_jump_px = a.max_jump_px;
  options.Validate();
  // Paths and extensions before any work; the outputs are renamed into place together.
  OutputTransaction out;
  out.AddInput(a.image, "image");
  out.AddInput(a.camera, "--camera");
  const std::string csv_path = out.AddFile(a.output, "-o");
  const std::string png_path =
      a.png.empty() ? "" : out.AddFile(a.png, "--png", ImageWriteExtensions());
  // Any 8/16-bit grey, colour or alpha image becomes 8-bit grey (ReadGray8 converts and names
  // the file when it cannot be read).
  const Image<uint8_t> grey = ReadGray8(a.image);
  auto detector = horizon::HorizonDetector::Create(options, ParseBackend(a.backend, "--backend"));
  const horizon::HorizonDetectionResult r = detector->Detect(grey.view());
  horizon::HorizonCurve curve = r.curve;
  if (!a.camera.empty()) {
    const PinholeCamera camera = ReadCameraJson(a.camera);
    TN_CHECK(camera.width == grey.width() && camera.height == grey.height(), InvalidArgument,
             "--camera " << a.camera << ": camera is " << camera.width << "x" << camera.height
                         << " but " << a.image << " is " << grey.width() << "x" << grey.height());
    const double k = M_PI / 180.0;
    horizon::SetCurveAngles(curve, camera,
                            WorldFromCamera(a.azimuth_deg * k, a.pitch_deg * k, a.roll_deg * k));
  }
  horizon::WriteHorizonCurveCsv(csv_path, curve);
  if (!png_path.empty()) horizon::WriteHorizonOverlayPng(png_path, grey.view(), r);
  out.Commit();
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%s: %s, %dx%d, mean confidence %.2f, %s (%s)", a.image.c_str(),
                horizon::HorizonTerminationName(r.termination), grey.width(), grey.height(),
                r.mean_confidence, detector->last_timing().ToString().c_str(),
                std::string(BackendName(detector->backend())).c_str());
  PrintLine(buf);
  // An image without a horizon is a result, not an error: the CSV says so (row_px -inf or inf).
  return kExitOk;
}

}  // namespace

void AddHorizonCommand(CLI::App& app, Runner* run) {
  CLI::App* horizon =
      app.add_subcommand("horizon", "Horizon detection in images and rendering from DEMs");
  horizon->require_subcommand(1);

  auto* detect = horizon->add_subcommand(
      "detect", "Find the sky/ground boundary of a rover image (Bayesian model + Viterbi)");
  auto a = std::make_shared<DetectArgs>();
  detect->add_option("image", a->image, "Input image (8/16-bit grey or colour; converted to grey)")
      ->required();
  detect
      ->add_option(
          "-o,--output", a->output,
          "Output horizon CSV: column,row_px,confidence,azimuth_deg,elevation_deg (README.md)")
      ->required();
  CLI::Option* camera = detect->add_option(
      "--camera", a->camera, "Camera JSON (intrinsics); adds azimuth/elevation columns");
  // The orientation means something only with --camera: without it, an error, not ignored.
  detect
      ->add_option("--azimuth-deg", a->azimuth_deg, "Camera azimuth, degrees clockwise from north")
      ->check(Finite())
      ->needs(camera);
  detect->add_option("--pitch-deg", a->pitch_deg, "Camera pitch, degrees, up positive")
      ->check(InRange(-90, 90))
      ->needs(camera);
  detect->add_option("--roll-deg", a->roll_deg, "Camera roll about the optical axis, degrees")
      ->check(Finite())
      ->needs(camera);
  detect->add_option("--max-jump-px", a->max_jump_px,
                     "Largest row change between neighbouring columns [px], >= 1");
  detect->add_option("--png", a->png, "Overlay PNG: the image with the detected curve in red");
  detect->add_option("--backend", a->backend, "auto|cpu|vulkan|cpu-reference");
  detect->callback([run, a] { *run = [a]() { return RunDetect(*a); }; });

  // horizon render: added by cmd_horizon_render.cc
  AddHorizonRenderSubcommand(horizon, run);
  // horizon view: added by cmd_horizon_view.cc
  AddHorizonViewSubcommand(horizon, run);
}

}  // namespace terranav::cli
