// Horizon detection in rover images (Nefian et al. 2019, section 4.1): per-pixel intensity and
// edge-density features, a hidden sky/ground label with four class-conditional feature
// distributions (clear sky, cloudy sky, lit ground, shadowed ground; 2-D Gaussians over
// (intensity / 255, edge density)), one sky-to-ground transition per column, transitions between
// neighbouring columns limited to |k - l| <= N, and the maximum-likelihood curve by Viterbi
// (Viterbi 1967). The class model starts from fixed, planet-independent priors and is
// re-estimated on every image by MAP-EM on the pixels above and below the current curve.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "terranav/core/backend.h"
#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/timing.h"
#include "terranav/core/transform.h"
#include "terranav/horizon/horizon_curve.h"

namespace terranav::gpu {
class Context;
}

namespace terranav::horizon {

// One class-conditional distribution: a 2-D Gaussian over x = (v / 255, edge density), v the
// intensity relative to the sky's brightness plane (SkyTrend).
struct FeatureGaussian {
  double weight = 0.5;  // mixture weight inside its side (sky or ground), (0, 1]
  double mean[2] = {0.5, 0.1};
  double cov[3] = {0.01, 0.0, 0.01};  // xx, xy, yy
};

// The sky's brightness trend, so that a sky that brightens towards the horizon (every sky with
// an atmosphere) is one tight class: the intensity feature is v = clamp(I - t(x, y) + 128, 0,
// 255) with t(x, y) = row_base[y] + ((bx_q16 * x) >> 16) (16.16 fixed point, arithmetic shift:
// the same integers on the CPU and in the shader). row_base comes from a least-squares fit
// a + b y + c y^2 (+ the x slope) to the sky pixels; empty means t = 128, i.e. v = I.
struct SkyTrend {
  int32_t bx_q16 = 0;             // |slope| <= 1 grey level per pixel
  std::vector<int32_t> row_base;  // empty, or one entry per image row
};

// The four classes of the paper. Sky = {clear, cloudy}; ground = {lit, shadowed}.
struct SkyGroundModel {
  FeatureGaussian clear_sky, cloudy_sky, lit_ground, shadowed_ground;
  double sky_prior = 0.5;  // P(q = sky) of a pixel, (0, 1)
  SkyTrend sky_trend;      // the intensity feature is relative to this plane

  // The planet-independent starting point (README "Horizon detection" explains the numbers).
  static SkyGroundModel Prior();
};

struct HorizonDetectorOptions {
  int max_jump_px = 8;      // [px] N: |row(j) - row(j-1)| <= N between neighbouring columns, >= 1
  int edge_threshold = 48;  // Sobel |gx|+|gy| of an edge pixel, [1, 2040]
  int em_iterations = 3;    // two-component MAP-EM rounds (model -> curve -> model), [0, 10]
  // [px] decimation of the model-estimation rounds, [1, 16]; 0: about 120 coarse rows.
  int coarse_step_px = 0;
  double max_abs_llr = 8.0;  // per-pixel log-likelihood ratio clamp [nats], > 0
  // Entering or leaving a no-sky / no-ground column from an arbitrary row costs this [nats]
  // (inside the band it is free), so that the rover's own body or a sky-only column does not
  // drag the curve. >= 0.
  double switch_penalty = 12.0;
  // [px] intensity-only refinement around the Viterbi row (the 7x7 edge window blurs the edge
  // density across a steep boundary by up to ~10 rows), [0, 32]
  int refine_radius_px = 16;
  // Image-level decision: no horizon when the mean column confidence is below this, [0, 1].
  double min_mean_confidence = 0.5;
  void Validate() const;  // throws InvalidArgument naming field, value and rule
};

enum class HorizonTermination {
  kConverged,      // a horizon was found
  kNoHorizon,      // sky and ground could not be told apart (mean confidence too low)
  kAllSky,         // no column contains ground
  kAllGround,      // no column contains sky
  kImageTooSmall,  // fewer than 2 rows: there is no transition to find
};
const char* HorizonTerminationName(HorizonTermination t);

struct HorizonDetectionResult {
  bool success = false;
  HorizonTermination termination = HorizonTermination::kNoHorizon;
  // Per column, the sky/ground boundary in pixel-centre rows (horizon_curve.h), sub-pixel where
  // the contrast allows, a blended pixel counting by its share; HorizonCurve::kNoSky where the
  // column has no sky, kNoGround where it has no ground; curve.confidence per column in [0, 1];
  // angles once SetCurveAngles is called with the camera.
  HorizonCurve curve;
  // Per column, the first ground row (0-based): the first pixel at least half ground, the edge
  // row curve.row_px + 0.5 rounded half away from zero, in [0, height] (the baselines' and the
  // scoring's integer convention, detect_baselines.h).
  std::vector<int> rows_int;
  double mean_confidence = 0;
  SkyGroundModel model;  // the model re-estimated on this image
  int width = 0, height = 0;
};

class HorizonDetector {
 public:
  // Throws InvalidArgument for bad options; kVulkan without a device throws
  // DeviceUnavailableError. Kernels are built here.
  static std::unique_ptr<HorizonDetector> Create(const HorizonDetectorOptions& options = {},
                                                 Backend backend = Backend::kAuto,
                                                 std::shared_ptr<gpu::Context> context = nullptr,
                                                 const VulkanTuning& tuning = {});
  virtual ~HorizonDetector() = default;
  // grey: 8-bit single channel. A colour or empty image throws InvalidArgument; one row returns
  // kImageTooSmall. Checks the input, clears the timing, then runs the backend (DoDetect).
  HorizonDetectionResult Detect(ImageView<const uint8_t> grey);
  const TimingReport& last_timing() const { return timing_; }
  virtual Backend backend() const = 0;

 protected:
  HorizonDetector() = default;
  TimingReport timing_;

 private:
  // grey is valid and at least 1x2 here.
  virtual HorizonDetectionResult DoDetect(ImageView<const uint8_t> grey) = 0;
};

// Any 8/16-bit grey, BGR or BGRA image -> 8-bit grey (16-bit: value / 257 rounded; colour:
// OpenCV's BGR2GRAY weights, alpha ignored).
Image<uint8_t> ToGrey8(ImageView<const uint8_t> image);
Image<uint8_t> ToGrey8(ImageView<const uint16_t> image);

// The grey image in colour with the curve drawn in red (columns without a horizon not drawn),
// written atomically as PNG.
Image<uint8_t> DrawHorizonOverlay(ImageView<const uint8_t> grey, const HorizonDetectionResult& r);
void WriteHorizonOverlayPng(const std::string& path, ImageView<const uint8_t> grey,
                            const HorizonDetectionResult& result);

}  // namespace terranav::horizon
