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

// The detector's numbers, each with its reason (README.md "Horizon detection" has the
// measurements behind them and lists the class model's internal constants that are not here),
// grouped by the stage that reads them (src/horizon/internal/detect_pipeline.h).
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

  // --- Model fit (multi-start hard EM, then MAP-EM). The sky is smooth on every planet: on every
  // real and simulated view measured its mean edge density was <= 0.011, the ground's 0.02-0.42.
  // Hard-EM rounds per starting curve; the split moves by less than a coarse row after 3, [1, 10].
  int split_rounds = 3;
  // A side with a mean edge density above this is not a sky (7x the largest measured), (0, 1];
  // also the edge density at which the "first edge" starting curve stops.
  double max_sky_edge_density = 0.08;
  // A sky at most this textured (about 3x the largest measured) wins over a merely plausible
  // one, [0, max_sky_edge_density].
  double smooth_sky_edge_density = 0.03;
  // The sides' single Gaussians must overlap less than exp(-0.5) (Bhattacharyya distance, >= 0):
  // one Gaussian per side over a black sky and a ground with shadows as black reaches ~0.85,
  // images without a horizon stay far below.
  double min_side_separation = 0.5;
  // ... and differ by 3 grey levels in mean intensity (1.5 sigma of an 8-bit sensor's noise of
  // 2 DN, so that noise-free images with one-level differences are not split) [DN], >= 0 ...
  double min_side_contrast_dn = 3.0;
  // ... or by this much in mean edge density (2.5 edge pixels of the 49 of a window), >= 0.
  double min_side_contrast_edge = 0.05;
  // Without a valid split: an image of mean edge density above this (half-way between the
  // measured skies and the least textured ground) is all ground, else all sky, [0, 1].
  double all_ground_edge_density = 0.04;

  // --- Black skies: the sky is black when its raw brightness at the horizon is at most this
  // [DN]: no atmosphere (the Moon), or a sky composited as black; 16 DN is 6 % of full scale,
  // above any dark current and below any sunlit terrain, [0, 255].
  double black_sky_max_dn = 16.0;
  // A black image whose curve-based split fails (the sun low, most terrain in shadow) is modelled
  // by the two classes of its Otsu threshold when the lit one is at least this much brighter
  // [DN] (the black-sky limit itself: lit terrain is brighter than any black sky), >= 0 ...
  double black_image_min_contrast_dn = 16.0;
  // ... and holds at least this share of the pixels (0.5 %: a lit speck is no terrain), [0, 1].
  double black_image_min_lit_share = 0.005;
  // Sky noise in standard deviations of the sky classes: a pixel starts the terrain for the
  // connectivity prior once it is this far above the sky (3 sigma: 0.13 % of sky pixels), and
  // it counts as ground for the black-sky fallback row once it is this far (4 sigma), >= 0.
  double sky_noise_sigmas_prior = 3.0;
  double sky_noise_sigmas_ground = 4.0;

  // --- Per column. An intensity refinement must gain this much [nats] (e: one more pixel's
  // worth of evidence at the clamp's scale), >= 0.
  double refine_min_gain = 1.0;
  // [px] confidence windows above and below the boundary, clear of the rows that see its own
  // edge; 8 rows give a mean over enough pixels for noise to average out, [1, 64].
  int confidence_window_px = 8;

  // --- Sub-pixel boundary: the half-coverage crossing. The sky level s and the ground level g
  // are the means of subpixel_level_rows rows on either side of the boundary, each starting
  // subpixel_gap_rows away from it and symmetric about it (the rows in between hold the mixed
  // pixels: one on each side for an edge blurred by up to a pixel); the boundary is where the
  // column's intensity crosses (s + g) / 2, linearly interpolated between the two pixel centres
  // around the crossing: for a pixel that blends the two levels by its ground coverage that is
  // where the coverage crosses one half, whatever the sky's brightness, so no sky type is
  // biased, and a symmetric blur moves both levels alike. The ground level is taken close to the
  // boundary (3 rows) because with an atmosphere
  // the terrain brightens towards the horizon (aerial perspective). [rows], [1, 16] and [0, 8].
  int subpixel_level_rows = 3;
  int subpixel_gap_rows = 1;
  // The crossing is looked for within this many rows of the integer boundary [px], [0, 16] (the
  // gap: a crossing farther away belongs to another edge).
  int subpixel_search_px = 3;
  // ... and placed at most this far from the integer boundary's edge [px], [0, 16]: the integer
  // boundary weighs every pixel of the column under the class model, the crossing only its
  // neighbours; one pixel (the mixed pixel on either side of the edge) lets it place a blended
  // pixel anywhere within itself.
  double subpixel_max_shift_px = 1.0;
  // Under a black sky the integer boundary may itself count the mixed pixel on the wrong side: a
  // ground coverage of a few per cent already takes a pixel out of the black sky's noise (2 DN
  // against a contrast of 50-100 DN), so the class model calls it ground and the edge is a row
  // early. One pixel more than subpixel_max_shift_px [px], [0, 16].
  double subpixel_max_shift_black_sky_px = 2.0;
  // ... and for the same reason, under a black sky, the levels are read again about the
  // crossing's own edge when the crossing lies in another pixel than the integer boundary's
  // (once): about the early edge the ground window holds the mixed pixel, which pulls the ground
  // level, the midpoint and so the crossing up; about the crossing's edge the windows are clear
  // of it, as the rule assumes. Not under other skies, whose integer boundary is not biased so
  // (the sky's own noise and texture are as large as a mixed pixel's first few per cent), where a
  // window moved by a row reads the ground farther from the edge instead.
  bool subpixel_reread_levels_black_sky = true;
  // Only where s and g differ by this many grey levels (3 sigma of 2 DN sensor noise: the
  // crossing must not be noise) [DN], >= 0.
  double subpixel_min_contrast_dn = 6.0;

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
