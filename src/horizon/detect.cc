// HorizonDetector: features -> class model re-estimated by MAP-EM against the curve (coarse
// rounds) -> full-resolution column prefix sums -> banded Viterbi -> intensity refinement,
// sub-pixel row, confidence and the image-level decision (detect.h).
#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>

#include "horizon/internal/detect_dense.h"
#include "horizon/internal/detect_pipeline.h"
#include "horizon/internal/detect_stages.h"
#include "terranav/core/log.h"
#include "terranav/gpu/context.h"
#include "terranav/horizon/viterbi.h"

namespace terranav::horizon {

void HorizonDetectorOptions::Validate() const {
  TN_OPTIONS_SCOPE("HorizonDetectorOptions");
  TN_CHECK_OPTION_GE(max_jump_px, 1);
  TN_CHECK_OPTION_IN(edge_threshold, 1, 2040);
  TN_CHECK_OPTION_IN(em_iterations, 0, 10);
  TN_CHECK_OPTION_IN(coarse_step_px, 0, 16);
  TN_CHECK_OPTION_GT(max_abs_llr, 0);
  TN_CHECK_OPTION_GE(switch_penalty, 0);
  TN_CHECK_OPTION_IN(refine_radius_px, 0, 32);
  TN_CHECK_OPTION_IN(min_mean_confidence, 0, 1);
  TN_CHECK_OPTION_IN(split_rounds, 1, 10);
  TN_CHECK_OPTION_IN(max_sky_edge_density, 1e-9, 1);
  TN_CHECK_OPTION_IN(smooth_sky_edge_density, 0, max_sky_edge_density);
  TN_CHECK_OPTION_GE(min_side_separation, 0);
  TN_CHECK_OPTION_GE(min_side_contrast_dn, 0);
  TN_CHECK_OPTION_GE(min_side_contrast_edge, 0);
  TN_CHECK_OPTION_IN(all_ground_edge_density, 0, 1);
  TN_CHECK_OPTION_IN(black_sky_max_dn, 0, 255);
  TN_CHECK_OPTION_GE(black_image_min_contrast_dn, 0);
  TN_CHECK_OPTION_IN(black_image_min_lit_share, 0, 1);
  TN_CHECK_OPTION_GE(sky_noise_sigmas_prior, 0);
  TN_CHECK_OPTION_GE(sky_noise_sigmas_ground, 0);
  TN_CHECK_OPTION_GE(refine_min_gain, 0);
  TN_CHECK_OPTION_IN(confidence_window_px, 1, 64);
  TN_CHECK_OPTION_IN(subpixel_level_rows, 1, 16);
  TN_CHECK_OPTION_IN(subpixel_gap_rows, 0, 8);
  TN_CHECK_OPTION_IN(subpixel_search_px, 0, 16);
  TN_CHECK_OPTION_GE(subpixel_min_contrast_dn, 0);
  TN_CHECK_OPTION_IN(subpixel_max_shift_px, 0, 16);
  TN_CHECK_OPTION_IN(subpixel_max_shift_black_sky_px, 0, 16);
}

const char* HorizonTerminationName(HorizonTermination t) {
  switch (t) {
    case HorizonTermination::kConverged:
      return "converged";
    case HorizonTermination::kNoHorizon:
      return "no-horizon";
    case HorizonTermination::kAllSky:
      return "all-sky";
    case HorizonTermination::kAllGround:
      return "all-ground";
    case HorizonTermination::kImageTooSmall:
      return "image-too-small";
  }
  return "unknown";
}

namespace {

// Rows within this distance of the boundary see the horizon's own edge in their 7x7 window
// (3 rows) or in the Sobel support (1 row): they are left out of the re-estimation and of the
// confidence windows. A property of the features (features.h), not a tuning.
constexpr int kEdgeReachPx = kEdgeWindow / 2 + 1;

// The features sampled on a grid of `step` pixels, and the coarse curve of a model.
struct Coarse {
  Image<uint8_t> g, e;
  int s, w, h, full_h;
  Coarse(ImageView<const uint8_t> grey, ImageView<const uint8_t> edges, int step)
      : s(step),
        w((grey.width() + step - 1) / step),
        h((grey.height() + step - 1) / step),
        full_h(grey.height()) {
    g = Image<uint8_t>(w, h);
    e = Image<uint8_t>(w, h);
    for (int yc = 0; yc < h; ++yc) {
      for (int xc = 0; xc < w; ++xc) {
        g(xc, yc) = grey(xc * s, yc * s);
        e(xc, yc) = edges(xc * s, yc * s);
      }
    }
  }
  int Bin(int xc, int yc, const SkyTrend& t) const {
    return DetrendedIntensity(g(xc, yc), xc * s, yc * s, t) * kEdgeLevels + e(xc, yc);
  }
  // Viterbi on the coarse grid: a jump of N coarse rows per coarse column is N full-resolution
  // rows per column.
  std::vector<int> Curve(const SkyGroundModel& m, const HorizonDetectorOptions& o) const {
    // The table only at the bins that occur (a few thousand of 12800).
    Image<int> bins(w, h);
    std::vector<uint8_t> seen(kLlrTableSize, 0);
    std::vector<int> used;
    for (int yc = 0; yc < h; ++yc) {
      for (int xc = 0; xc < w; ++xc) {
        const int b = Bin(xc, yc, m.sky_trend);
        bins(xc, yc) = b;
        if (!seen[b]) {
          seen[b] = 1;
          used.push_back(b);
        }
      }
    }
    std::vector<float> table(kLlrTableSize, 0.0f);
    FillLlrTable(m, o.max_abs_llr, &used, &table);
    Image<float> pc(w, h + 1);
    for (int xc = 0; xc < w; ++xc) pc(xc, 0) = 0.0f;
    for (int yc = 0; yc < h; ++yc) {
      for (int xc = 0; xc < w; ++xc) pc(xc, yc + 1) = pc(xc, yc) + table[bins(xc, yc)];
    }
    return ViterbiHorizon(pc.view(), o.max_jump_px, o.switch_penalty).rows;
  }
  bool IsSky(const std::vector<int>& rows, int xc, int yc, int margin_px) const {
    return yc * s < std::min(rows[xc] * s, full_h) - margin_px;
  }
  bool IsGround(const std::vector<int>& rows, int xc, int yc, int margin_px) const {
    return yc * s >= std::min(rows[xc] * s, full_h) + margin_px;
  }
  // Histograms of the samples at least margin_px above (sky) and below (ground) the curve.
  SideHistograms Partition(const std::vector<int>& rows, int margin_px, const SkyTrend& t) const {
    SideHistograms hist;
    for (int xc = 0; xc < w; ++xc) {
      for (int yc = 0; yc < h; ++yc) {
        if (IsSky(rows, xc, yc, margin_px)) {
          hist.sky[Bin(xc, yc, t)] += 1.0;
        } else if (IsGround(rows, xc, yc, margin_px)) {
          hist.ground[Bin(xc, yc, t)] += 1.0;
        }
      }
    }
    return hist;
  }
  // Weighted least-squares fit I = a + bx x + c1 y + c2 y^2 + c3 y^3 of the sky samples
  // [full-resolution pixels], as a SkyTrend (row_base per full-resolution row). The weights
  // exp(-d / L) (d: height above the curve, L = H / 6) favour the sky next to the horizon, where
  // the brightening is steepest and where the trend must tell sky from terrain.
  SkyTrend FitTrend(const std::vector<int>& rows, int margin_px) const {
    using Vec5 = Eigen::Matrix<double, 5, 1>;
    using Mat5 = Eigen::Matrix<double, 5, 5>;
    Mat5 ata = Mat5::Zero();
    Vec5 atb = Vec5::Zero();
    double n = 0;
    const double ys = 1.0 / std::max(full_h, 1);  // y in image heights keeps the system scaled
    const double inv_l = 6.0 / std::max(full_h, 1);
    // exp(-(boundary - y) / L) = exp(-boundary / L) * exp(y / L): per-row moments of the weights,
    // summed over each column's sky rows, then scaled by the column factor. The exp(y / L)
    // are taken relative to the bottom row to stay below 1.
    std::vector<double> fy(h);
    std::vector<std::array<double, 7>> pre(h + 1);  // prefix sums of fy * y^p, p = 0..6
    pre[0].fill(0.0);
    for (int yc = 0; yc < h; ++yc) {
      const double y = yc * s * ys;
      fy[yc] = std::exp((yc * s - full_h) * inv_l);
      double yp = 1.0;
      for (int p = 0; p < 7; ++p, yp *= y) pre[yc + 1][p] = pre[yc][p] + fy[yc] * yp;
    }
    for (int xc = 0; xc < w; ++xc) {
      const int boundary = std::min(rows[xc] * s, full_h);
      // Sky rows of this column: yc * s < boundary - margin_px.
      const int limit = boundary - margin_px;
      const int ny = limit <= 0 ? 0 : std::min(h, (limit + s - 1) / s);
      if (ny == 0) continue;
      const double ex = std::exp((full_h - boundary) * inv_l);
      const double x = xc * s * ys;
      const std::array<double, 7>& m = pre[ny];
      // Basis (1, x, y, y^2, y^3): entry (i, j) is x^(qi+qj) * m[pi+pj].
      const int q[5] = {0, 1, 0, 0, 0}, pw[5] = {0, 0, 1, 2, 3};
      for (int i = 0; i < 5; ++i) {
        for (int j = 0; j < 5; ++j) {
          const int qq = q[i] + q[j];
          ata(i, j) += ex * (qq == 0 ? 1.0 : (qq == 1 ? x : x * x)) * m[pw[i] + pw[j]];
        }
      }
      double gy[4] = {0, 0, 0, 0};
      for (int yc = 0; yc < ny; ++yc) {
        const double y = yc * s * ys;
        const double v = fy[yc] * g(xc, yc);
        gy[0] += v;
        gy[1] += v * y;
        gy[2] += v * y * y;
        gy[3] += v * y * y * y;
      }
      atb(0) += ex * gy[0];
      atb(1) += ex * x * gy[0];
      atb(2) += ex * gy[1];
      atb(3) += ex * gy[2];
      atb(4) += ex * gy[3];
      n += ex * m[0];
    }
    SkyTrend t;
    if (n <= 0) return t;
    // A little ridge keeps a narrow sky band (few rows or columns) well posed.
    for (int i = 1; i < 5; ++i) ata(i, i) += 1e-6 * n;
    const Vec5 p = ata.ldlt().solve(atb);
    if (!p.allFinite()) return t;
    t.bx_q16 = static_cast<int32_t>(std::lround(std::clamp(p(1) * ys, -1.0, 1.0) * 65536.0));
    t.row_base.resize(full_h);
    for (int y = 0; y < full_h; ++y) {
      const double yy = y * ys;
      const double v = p(0) + yy * (p(2) + yy * (p(3) + yy * p(4)));
      t.row_base[y] = static_cast<int32_t>(std::lround(std::clamp(v, -255.0, 510.0)));
    }
    return t;
  }
};

SkyGroundModel SingleModel(const FeatureGaussian& sky, const FeatureGaussian& ground, double n_sky,
                           double n_ground, const SkyTrend& trend) {
  SkyGroundModel m;
  SplitGaussian(sky, &m.clear_sky, &m.cloudy_sky);
  SplitGaussian(ground, &m.shadowed_ground, &m.lit_ground);
  m.sky_prior = std::clamp(n_sky / std::max(n_sky + n_ground, 1.0), 0.25, 0.75);
  m.sky_trend = trend;
  return m;
}

double Count(const std::vector<double>& h) {
  double n = 0;
  for (double v : h) n += v;
  return n;
}

// One starting curve of the split selection, refined: its rows, tier and score.
struct SplitCandidate {
  bool ok = false;
  std::vector<int> rows;
  int tier = -1;
  double ll = 0;
  SkyGroundModel model;
};

SplitCandidate RefineStart(const Coarse& c, const HorizonDetectorOptions& o, int margin,
                           std::vector<int> rows) {
  SplitCandidate out;
  for (int round = 0; round < o.split_rounds; ++round) {
    const SkyTrend trend;  // raw intensity: a trend could swallow a smooth plain (see below)
    const SideHistograms hist = c.Partition(rows, margin, trend);
    FeatureGaussian gs, gg;
    if (!FitSingleGaussian(hist.sky, &gs) || !FitSingleGaussian(hist.ground, &gg)) return out;
    rows = c.Curve(SingleModel(gs, gg, Count(hist.sky), Count(hist.ground), trend), o);
  }
  // The score uses the raw intensity: a flexible trend could turn a smooth plain below the
  // sky into "sky" and so flatter a wrong split.
  const SideHistograms raw = c.Partition(rows, 0, SkyTrend{});
  FeatureGaussian gs, gg;
  if (!FitSingleGaussian(raw.sky, &gs) || !FitSingleGaussian(raw.ground, &gg)) return out;
  // Scored with one Gaussian for the (homogeneous) sky and two for the (heterogeneous) ground,
  // so that a smooth plain below the horizon is not handed to the sky to tighten the ground.
  out.ll = HistogramLogLikelihood(raw.sky, gs) + TwoComponentLogLikelihood(raw.ground, gg);
  // The sky is smooth on every planet: a split whose upper side is as smooth as the skies
  // measured (tier 2) beats one that is merely plausible (tier 1), which beats a textured one;
  // the log-likelihood decides within a tier.
  const double sky_d = MeanEdgeDensity(raw.sky);
  out.tier = sky_d <= o.smooth_sky_edge_density ? 2 : (sky_d <= o.max_sky_edge_density ? 1 : 0);
  const SkyTrend trend = c.FitTrend(rows, 1);
  const SideHistograms detrended = c.Partition(rows, 0, trend);
  FitSingleGaussian(detrended.sky, &gs);
  FitSingleGaussian(detrended.ground, &gg);
  out.model = SingleModel(gs, gg, Count(raw.sky), Count(raw.ground), trend);
  out.rows = std::move(rows);
  out.ok = true;
  return out;
}

// Multi-start hard EM with one Gaussian per side: starts at horizontal lines at 20, 40, 60 and
// 80 % of the height, at the curve of the prior model and at the first textured sample of each
// column; each alternates (fit the two sides' Gaussians, Viterbi) split_rounds times, the starts
// in parallel; the split whose upper side is in the smoothest tier wins, then the one of highest
// data log-likelihood, the first in the list on a tie. One Gaussian per side keeps the split
// identifiable (two per side could model any partition).
std::vector<int> SelectSplit(const Coarse& c, const HorizonDetectorOptions& o, int margin,
                             ThreadPool* pool, SkyGroundModel* model) {
  std::vector<std::vector<int>> starts;
  for (int f = 1; f <= 4; ++f) starts.emplace_back(c.w, (c.h * f + 2) / 5);
  starts.push_back(c.Curve(SkyGroundModel::Prior(), o));
  // The sky is smooth: per column, the first sample from the top whose edge density reaches
  // max_sky_edge_density. It finds a thin band of sky above the terrain (a camera pitched down),
  // which none of the lines above starts near.
  std::vector<int> first_edge(c.w, c.h);
  for (int xc = 0; xc < c.w; ++xc) {
    for (int yc = 0; yc < c.h; ++yc) {
      if (c.e(xc, yc) >= o.max_sky_edge_density * kEdgeWindowArea) {
        first_edge[xc] = yc;
        break;
      }
    }
  }
  starts.push_back(std::move(first_edge));
  std::vector<SplitCandidate> cand(starts.size());
  auto run = [&](int64_t i, int) { cand[i] = RefineStart(c, o, margin, starts[i]); };
  if (pool != nullptr) {
    pool->ParallelFor(0, static_cast<int64_t>(starts.size()), run);
  } else {
    for (size_t i = 0; i < starts.size(); ++i) run(static_cast<int64_t>(i), 0);
  }
  double best_ll = -std::numeric_limits<double>::infinity();
  int best_tier = -1;
  std::vector<int> best_rows = starts.back();
  *model = SkyGroundModel::Prior();
  for (size_t i = 0; i < cand.size(); ++i) {
    const SplitCandidate& k = cand[i];
    if (!k.ok) continue;
    TN_LOG(kDebug, "horizon: start "
                       << i << " -> mean row "
                       << std::accumulate(k.rows.begin(), k.rows.end(), 0.0) / k.rows.size()
                       << ", tier " << k.tier << ", log-likelihood " << k.ll);
    if (k.tier > best_tier || (k.tier == best_tier && k.ll > best_ll)) {
      best_tier = k.tier;
      best_ll = k.ll;
      best_rows = k.rows;
      *model = k.model;
    }
  }
  return best_rows;
}

}  // namespace

ModelFit FitClassModel(ImageView<const uint8_t> grey, ImageView<const uint8_t> edges,
                       const HorizonDetectorOptions& options, ThreadPool* pool) {
  const int h = grey.height();
  const int step =
      options.coarse_step_px > 0 ? options.coarse_step_px : std::max(1, (h + 60) / 120);
  ModelFit fit;
  SkyGroundModel& model = fit.model;
  const Coarse coarse(grey, edges, step);
  const int margin = kEdgeReachPx + step;
  const std::vector<int> rows = SelectSplit(coarse, options, margin, pool, &model);
  // Two components per side (clear/cloudy sky, shadowed/lit ground), refitted by MAP-EM on the
  // pixels above and below the curve, the curve following the model.
  std::vector<int> curve = rows;
  const SkyGroundModel init = model;
  SideHistograms hist;
  for (int round = 0; round < std::max(options.em_iterations, 1); ++round) {
    const SkyTrend trend = coarse.FitTrend(curve, 1);
    const SideHistograms next = coarse.Partition(curve, margin, trend);
    // A round that empties a side (the model collapsed to all sky or all ground) is dropped:
    // the previous model and its histograms stand.
    if (round > 0 && (Count(next.sky) == 0 || Count(next.ground) == 0)) break;
    hist = next;
    model = ReestimateModel(init, model, hist, 4);
    model.sky_trend = trend;
    if (round + 1 < options.em_iterations) curve = coarse.Curve(model, options);
  }
  {
    std::vector<int> sorted = curve;
    std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
    fit.median_curve_row = sorted[sorted.size() / 2] * step;
  }
  const double sky_d = MeanEdgeDensity(hist.sky);
  // The sides must differ, in the detrended intensity or in the raw one (the trend, fitted
  // to a thin band of sky at the top, can extrapolate onto the ground's level below it).
  auto sides_differ = [&](const SideHistograms& sides) {
    FeatureGaussian a, b;
    return FitSingleGaussian(sides.sky, &a) && FitSingleGaussian(sides.ground, &b) &&
           BhattacharyyaDistance(a, b) >= options.min_side_separation &&
           (std::abs(a.mean[0] - b.mean[0]) * 255.0 >= options.min_side_contrast_dn ||
            std::abs(a.mean[1] - b.mean[1]) >= options.min_side_contrast_edge);
  };
  fit.split_valid =
      sky_d <= options.max_sky_edge_density &&
      (sides_differ(hist) || sides_differ(coarse.Partition(curve, margin, SkyTrend{})));
  TN_LOG(kDebug, "horizon: sky edge density " << sky_d << ", split "
                                              << (fit.split_valid ? "valid" : "invalid"));
  const SideHistograms all = coarse.Partition(std::vector<int>(coarse.w, 0), 0, SkyTrend{});
  {
    // Otsu threshold of the detrended intensity of the whole image (coarse samples).
    const SideHistograms det = coarse.Partition(std::vector<int>(coarse.w, 0), 0, model.sky_trend);
    std::array<double, 256> hi{};
    for (int b = 0; b < kLlrTableSize; ++b) hi[b / kEdgeLevels] += det.ground[b];
    fit.otsu_threshold_dn = OtsuThreshold(hi) + 0.5;
  }
  fit.image_edge_density = MeanEdgeDensity(all.ground);
  if (!fit.split_valid) {
    // Fallback: a black image with some lit terrain (the sun low, most of the ground in shadow
    // as dark as the sky): the curve-based split finds no sides, but intensity alone separates
    // the sky from whatever is lit. The two classes of the raw intensity's Otsu threshold
    // (coarse samples) make the model when the dark one is black and the lit one is clearly
    // brighter and not a speck; the geometry (ApplyColumnSkyConnectivity) then keeps shadows out
    // of the sky.
    std::array<double, 256> hi{};
    for (int b = 0; b < kLlrTableSize; ++b) hi[b / kEdgeLevels] += all.ground[b];
    const int thr = OtsuThreshold(hi);
    SideHistograms sides;
    for (int b = 0; b < kLlrTableSize; ++b)
      (b / kEdgeLevels <= thr ? sides.sky : sides.ground)[b] = all.ground[b];
    FeatureGaussian dark, lit;
    if (FitSingleGaussian(sides.sky, &dark) && FitSingleGaussian(sides.ground, &lit) &&
        dark.mean[0] * 255.0 <= options.black_sky_max_dn &&
        (lit.mean[0] - dark.mean[0]) * 255.0 >= options.black_image_min_contrast_dn &&
        Count(sides.ground) >=
            options.black_image_min_lit_share * (Count(sides.sky) + Count(sides.ground))) {
      model = SingleModel(dark, lit, Count(sides.sky), Count(sides.ground), SkyTrend{});
      fit.otsu_threshold_dn = thr + 0.5;  // without a trend the detrended intensity is the raw one
      fit.median_curve_row = h - 1;
      fit.split_valid = true;
      fit.black_image = true;
      TN_LOG(kDebug, "horizon: black image, Otsu threshold " << thr << ", dark "
                                                             << dark.mean[0] * 255.0 << ", lit "
                                                             << lit.mean[0] * 255.0);
    }
  }
  return fit;
}

SkyLevels DescribeSky(const ModelFit& fit, int width, int height,
                      const HorizonDetectorOptions& options) {
  const SkyGroundModel& model = fit.model;
  SkyLevels s;
  // Which side of the intensity axis the sky is on: the sides' mean detrended intensities.
  const double sky_i = model.clear_sky.weight * model.clear_sky.mean[0] +
                       model.cloudy_sky.weight * model.cloudy_sky.mean[0];
  const double ground_i = model.lit_ground.weight * model.lit_ground.mean[0] +
                          model.shadowed_ground.weight * model.shadowed_ground.mean[0];
  s.sky_brighter = sky_i > ground_i;
  // The raw brightness: the trend at the model curve's median row, or the sky's mean intensity
  // without a trend.
  const int median_row = std::clamp(fit.median_curve_row, 0, height - 1);
  s.raw_level_dn =
      model.sky_trend.row_base.empty()
          ? sky_i * 255.0
          : model.sky_trend.row_base[median_row] +
                static_cast<double>((int64_t{model.sky_trend.bx_q16} * (width / 2)) >> 16);
  s.black_sky = !s.sky_brighter && s.raw_level_dn <= options.black_sky_max_dn;
  // The sky classes' mixture variance of the (detrended) intensity: the sky's noise.
  const double sky_var =
      model.clear_sky.weight *
          (model.clear_sky.cov[0] + model.clear_sky.mean[0] * model.clear_sky.mean[0]) +
      model.cloudy_sky.weight *
          (model.cloudy_sky.cov[0] + model.cloudy_sky.mean[0] * model.cloudy_sky.mean[0]) -
      sky_i * sky_i;
  s.mean_dn = 255.0 * sky_i;
  s.sd_dn = 255.0 * std::sqrt(std::max(sky_var, 0.0));
  return s;
}

namespace {

// The geometric prior of the sky: it is connected to the top edge of the image. A pixel counts as
// sky evidence (llr > 0) only where a path of sky-like pixels (llr > 0) leads to it from the top
// row, moving down, left or right; elsewhere (a shadow below lit ground, as dark as a black sky)
// its evidence is removed (set to 0). Works on the prefix sums in place (llr = prefix(x, y + 1) -
// prefix(x, y)), so that columns without such pixels keep the dense stage's sums bit for bit.
}  // namespace

void ApplySkyConnectivity(ImageView<float> prefix) {
  const int w = prefix.width(), h = prefix.height() - 1;
  std::vector<uint8_t> reach(w, 1), like(w);
  std::vector<float> removed(w, 0.0f), prev_raw(w);
  for (int x = 0; x < w; ++x) prev_raw[x] = prefix(x, 0);
  for (int y = 0; y < h; ++y) {
    float* row = prefix.row(y + 1);
    // Runs of sky-like pixels in this row: a run is reached when any of its pixels is reached
    // from the row above.
    int run = -1;
    uint8_t any = 0;
    for (int x = 0; x < w; ++x) {
      like[x] = row[x] > prev_raw[x] ? 1 : 0;
      if (like[x]) {
        if (run < 0) run = x;
        any |= reach[x];
      } else {
        if (run >= 0) std::fill(reach.begin() + run, reach.begin() + x, any);
        reach[x] = 0;
        run = -1;
        any = 0;
      }
    }
    if (run >= 0) std::fill(reach.begin() + run, reach.end(), any);
    for (int x = 0; x < w; ++x) {
      const float raw = row[x];
      if (like[x] && !reach[x]) removed[x] += raw - prev_raw[x];
      prev_raw[x] = raw;
      if (removed[x] != 0.0f) row[x] = raw - removed[x];
    }
  }
}

// Under a black sky, intensity separates the sky from lit ground, and shadowed ground is as dark
// as the sky: only the geometry tells them apart. The sky is above the terrain in each column,
// so a pixel counts as sky evidence only above the column's first ground-like pixel (llr <= 0)
// whose detrended intensity reaches ground_from_dn (beyond the sky's noise, so that noise in the
// sky of a dim image does not start the terrain); below it, sky-like pixels are shadow and their
// evidence is removed (in place, as above).
void ApplyColumnSkyConnectivity(ImageView<float> prefix, ImageView<const uint8_t> grey,
                                const SkyTrend& trend, double ground_from_dn) {
  const int w = prefix.width(), h = prefix.height() - 1;
  std::vector<uint8_t> blocked(w, 0);
  std::vector<float> removed(w, 0.0f), prev_raw(w);
  for (int x = 0; x < w; ++x) prev_raw[x] = prefix(x, 0);
  for (int y = 0; y < h; ++y) {
    float* row = prefix.row(y + 1);
    for (int x = 0; x < w; ++x) {
      const float raw = row[x];
      const bool like = raw > prev_raw[x];
      if (!like && DetrendedIntensity(grey(x, y), x, y, trend) >= ground_from_dn) blocked[x] = 1;
      if (like && blocked[x]) removed[x] += raw - prev_raw[x];
      prev_raw[x] = raw;
      if (removed[x] != 0.0f) row[x] = raw - removed[x];
    }
  }
}

int RefineRowByIntensity(const std::vector<float>& llr, int k, int r, int reach, double min_gain) {
  const int h = static_cast<int>(llr.size());
  if (k <= 0 || k >= h || r <= 0) return k;
  // Maximise sum_{a <= i < k'} L_I(i) - sum_{k' <= i < b} L_I(i) over |k' - k| <= r.
  const int a = std::max(0, k - r - reach), b = std::min(h, k + r + reach);
  double total = 0;
  for (int i = a; i < b; ++i) total += llr[i];
  double above = 0;  // sum over [a, k')
  double best = -1e300, at_k = 0;
  int best_k = k;
  for (int kk = a; kk <= b; ++kk) {
    if (kk > a) above += llr[kk - 1];
    if (kk < std::max(1, k - r) || kk > std::min(h - 1, k + r)) continue;
    const double score = above - (total - above);
    if (kk == k) at_k = score;
    if (score > best) {
      best = score;
      best_k = kk;
    }
  }
  return best >= at_k + min_gain ? best_k : k;
}

std::optional<int> FirstRowAtOrAbove(const std::vector<double>& column, int from, int to,
                                     double ground_from_dn) {
  from = std::max(from, 0);
  to = std::min(to, static_cast<int>(column.size()));
  for (int i = from; i < to; ++i) {
    if (column[i] >= ground_from_dn) return i;
  }
  return std::nullopt;
}

namespace {
// The mean of column rows [from, to) (clipped to the column; nothing when empty): unbiased under
// sensor noise, which a median of a few rows of a skewed texture is not.
std::optional<double> MeanOfRows(const std::vector<double>& column, int from, int to) {
  from = std::max(from, 0);
  to = std::min(to, static_cast<int>(column.size()));
  if (from >= to) return std::nullopt;
  double sum = 0;
  for (int i = from; i < to; ++i) sum += column[i];
  return sum / (to - from);
}
}  // namespace

namespace {
// The crossing of one half nearest the edge k - 1/2 with the levels read about that edge.
std::optional<double> CrossingAbout(const std::vector<double>& column, int k,
                                    const HorizonDetectorOptions& o) {
  const int h = static_cast<int>(column.size());
  if (k <= 0 || k >= h) return std::nullopt;
  // The levels either side of the boundary, which lies between the centres k - 1 and k: the sky
  // rows end subpixel_gap_rows above row k - 1, the ground rows start subpixel_gap_rows below row
  // k, so that the two windows are symmetric about the edge at k - 1/2.
  const int gap = o.subpixel_gap_rows, n = o.subpixel_level_rows;
  const std::optional<double> s = MeanOfRows(column, k - gap - n, k - gap);
  const std::optional<double> g = MeanOfRows(column, k + gap, k + gap + n);
  if (!s || !g || std::abs(*g - *s) < o.subpixel_min_contrast_dn) return std::nullopt;
  // Ground coverage of each pixel, f = (v - s) / (g - s), crossing one half from below between
  // two consecutive centres; the crossing nearest the integer edge k - 1/2 wins (the first on a
  // tie).
  const double inv = 1.0 / (*g - *s);
  auto f = [&](int i) { return (column[i] - *s) * inv; };
  const int lo = std::max(1, k - o.subpixel_search_px);
  const int hi = std::min(h - 1, k + o.subpixel_search_px);
  std::optional<double> best;
  for (int i = lo; i <= hi; ++i) {
    const double f0 = f(i - 1), f1 = f(i);
    if (!(f0 < 0.5 && f1 >= 0.5)) continue;
    const double row = (i - 1) + (0.5 - f0) / (f1 - f0);
    if (!best || std::abs(row - (k - 0.5)) < std::abs(*best - (k - 0.5))) best = row;
  }
  return best;
}
}  // namespace

std::optional<double> HalfCoverageBoundary(const std::vector<double>& column, int k,
                                           const HorizonDetectorOptions& o, bool black_sky) {
  const int h = static_cast<int>(column.size());
  if (k <= 0 || k >= h) return std::nullopt;
  std::optional<double> best = CrossingAbout(column, k, o);
  // A crossing in another pixel than the one below k's edge means that k was a row off and a
  // level window held the mixed pixel (its level pulled towards the other side, the midpoint and
  // so the crossing with it): the levels are read again about the crossing's own edge, once.
  if (best && black_sky && o.subpixel_reread_levels_black_sky) {
    const int k2 = static_cast<int>(std::floor(*best)) + 1;  // the first row below the crossing
    if (k2 != k && k2 > 0 && k2 < h) {
      const std::optional<double> again = CrossingAbout(column, k2, o);
      if (again) best = again;
    }
  }
  // The integer boundary is the model's (the likelihood of every pixel of the column); the
  // crossing places it near that edge, not farther (subpixel_max_shift_px): a textured ground
  // pixel next to the edge can sit on the sky's side of the midpoint.
  const double max_shift = black_sky ? o.subpixel_max_shift_black_sky_px : o.subpixel_max_shift_px;
  if (best) best = std::clamp(*best, k - 0.5 - max_shift, k - 0.5 + max_shift);
  return best;
}

namespace {

// The column nearest to x (excluded) whose Viterbi row has sky (0 < row), as a distance in
// columns; a large number when none.
int NearestSkyColumn(const std::vector<int>& rows, int x, int h) {
  const int w = static_cast<int>(rows.size());
  for (int d = 1; d < w; ++d) {
    if ((x - d >= 0 && rows[x - d] > 0 && rows[x - d] < h) ||
        (x + d < w && rows[x + d] > 0 && rows[x + d] < h)) {
      return d;
    }
  }
  return std::numeric_limits<int>::max();
}

class Detector final : public HorizonDetector {
 public:
  Detector(const HorizonDetectorOptions& options, Backend backend,
           std::unique_ptr<DenseStages> dense)
      : options_(options), backend_(backend), dense_(std::move(dense)) {}

  Backend backend() const override { return backend_; }

 private:
  HorizonDetectionResult DoDetect(ImageView<const uint8_t> grey) override;
  // Stage 5-6 of one column: the integer boundary k (Viterbi row in, refined row out) and the
  // boundary in pixel-edge rows (rows [0, edge) are sky).
  void PlaceColumn(ImageView<const uint8_t> grey, int x, const std::vector<int>& viterbi_rows,
                   const SkyLevels& sky, const SkyTrend& trend, const std::vector<float>& itable,
                   double black_ground_dn, int* k, float* edge_row);
  float ColumnConfidence(ImageView<const uint8_t> grey, int x, int k, const SkyTrend& trend,
                         const std::vector<float>& table) const;

  HorizonDetectorOptions options_;
  Backend backend_;
  std::unique_ptr<DenseStages> dense_;
  ThreadPool pool_;
  Image<uint8_t> edges_;
  Image<float> prefix_;
  std::vector<double> column_;
  std::vector<float> column_llr_;
};

float Sigmoid(float v) { return 1.0f / (1.0f + std::exp(-v)); }

void Detector::PlaceColumn(ImageView<const uint8_t> grey, int x,
                           const std::vector<int>& viterbi_rows, const SkyLevels& sky,
                           const SkyTrend& trend, const std::vector<float>& itable,
                           double black_ground_dn, int* k_io, float* edge_row) {
  const int h = grey.height();
  const int r = options_.refine_radius_px;
  column_.resize(h);
  column_llr_.resize(h);
  for (int i = 0; i < h; ++i) {
    const int v = DetrendedIntensity(grey(x, i), x, i, trend);
    column_[i] = v;
    column_llr_[i] = itable[v];
  }
  int k = RefineRowByIntensity(column_llr_, *k_io, r, kEdgeReachPx, options_.refine_min_gain);
  const bool near_sky = k == 0 && NearestSkyColumn(viterbi_rows, x, h) <= r;
  if (sky.black_sky && ((k > 0 && k < h) || near_sky)) {
    // Fallback under a black sky: intensity alone separates the sky from lit terrain, and the
    // 7x7 edge window spreads a thin object's (a pole's) edges over the sky columns beside it
    // and fills narrow notches, which drags the Viterbi row by more than the window's reach or
    // leaves a column without sky. So the first row of [k - r, k + r] (from the top for a no-sky
    // column within r columns of a sky column) that reaches the ground threshold is the first
    // ground row where it lies farther than the edge window's reach from the Viterbi row (dark
    // shadows below lit ground are not reached: the scan stops at the first ground pixel).
    const int a = k > 0 ? k - r : 0;
    const int b = (k > 0 ? k + r : r + kEdgeReachPx) + 1;
    const std::optional<int> i = FirstRowAtOrAbove(column_, a, b, black_ground_dn);
    if (i && (near_sky || std::abs(*i - k) > kEdgeReachPx)) k = *i;
  }
  float row = static_cast<float>(k);
  if (k > 0 && k < h) {
    const std::optional<double> b = HalfCoverageBoundary(column_, k, options_, sky.black_sky);
    if (b) row = static_cast<float>(std::clamp(*b + 0.5, 0.0, 1.0 * h));  // edge rows
  }
  *k_io = k;
  *edge_row = row;
}

// Mean sky posterior of a window above the boundary minus that of a window below it, both clear
// of the rows that see the boundary's own edge.
float Detector::ColumnConfidence(ImageView<const uint8_t> grey, int x, int k, const SkyTrend& trend,
                                 const std::vector<float>& table) const {
  const int h = grey.height();
  auto mean_sky = [&](int from, int to, float empty) {
    from = std::max(from, 0);
    to = std::min(to, h);
    if (from >= to) return empty;
    float s = 0;
    for (int i = from; i < to; ++i)
      s += Sigmoid(table[DetrendedIntensity(grey(x, i), x, i, trend) * kEdgeLevels + edges_(x, i)]);
    return s / static_cast<float>(to - from);
  };
  const int win = options_.confidence_window_px;
  const float above = mean_sky(k - kEdgeReachPx - win, k - kEdgeReachPx, 1.0f);
  const float below = mean_sky(k + kEdgeReachPx, k + kEdgeReachPx + win, 0.0f);
  return std::clamp(above - below, 0.0f, 1.0f);
}

HorizonDetectionResult Detector::DoDetect(ImageView<const uint8_t> grey) {
  const int w = grey.width(), h = grey.height();
  HorizonDetectionResult result;
  result.width = w;
  result.height = h;
  result.model = SkyGroundModel::Prior();
  if (edges_.width() != w || edges_.height() != h) edges_ = Image<uint8_t>(w, h);
  if (prefix_.width() != w || prefix_.height() != h + 1) prefix_ = Image<float>(w, h + 1);
  dense_->ComputeEdgeCount(grey, options_.edge_threshold, edges_.view(), timing_);

  // 1. The class model, on a decimated grid (samples of the full-resolution features).
  ModelFit fit;
  {
    ScopedStageTimer t(timing_, "em");
    fit = FitClassModel(grey, edges_.view(), options_, &pool_);
  }
  const SkyGroundModel& model = fit.model;
  result.model = model;
  if (!fit.split_valid) {
    // No part of the image is both smooth like a sky and above a textured ground.
    const bool ground = fit.image_edge_density >= options_.all_ground_edge_density;
    result.termination = ground ? HorizonTermination::kAllGround : HorizonTermination::kAllSky;
    result.curve.width = w;
    result.curve.height = h;
    result.curve.row_px.assign(w, ground ? HorizonCurve::kNoSky : HorizonCurve::kNoGround);
    result.curve.confidence.assign(w, 0.0f);
    result.rows_int.assign(w, ground ? 0 : h);
    return result;
  }
  // 2. The sky's kind and levels.
  const SkyLevels sky = DescribeSky(fit, w, h, options_);

  // 3-4. Full resolution: prefix sums, the sky prior and the banded Viterbi.
  const std::vector<float> table = BuildLlrTable(model, options_.max_abs_llr);
  const SkyTrend& trend = model.sky_trend;
  dense_->ComputePrefix(grey, edges_.view(), table, trend, prefix_.view(), timing_);
  ViterbiResult path;
  {
    ScopedStageTimer t(timing_, "viterbi");
    if (sky.black_sky) {
      ApplyColumnSkyConnectivity(prefix_.view(), grey, trend,
                                 sky.mean_dn + options_.sky_noise_sigmas_prior * sky.sd_dn);
    } else {
      ApplySkyConnectivity(prefix_.view());
    }
    path = ViterbiHorizon(prefix_.view(), options_.max_jump_px, options_.switch_penalty);
  }

  // 5-7. Per column: the integer and the sub-pixel boundary, confidence.
  ScopedStageTimer t(timing_, "refine");
  const std::vector<float> itable = BuildIntensityLlrTable(model, options_.max_abs_llr);
  result.curve.width = w;
  result.curve.height = h;
  result.curve.row_px.assign(w, 0.0f);
  result.curve.confidence.assign(w, 0.0f);
  result.rows_int.assign(w, 0);
  // Under a black sky, a pixel is ground from the image's Otsu threshold of the detrended
  // intensity on (the two intensity populations' between-class optimum), and beyond the sky's
  // own noise, so that noise in the sky of a dim image does not count as ground.
  const double black_ground_dn =
      std::max(fit.otsu_threshold_dn, sky.mean_dn + options_.sky_noise_sigmas_ground * sky.sd_dn);
  double conf_sum = 0;
  int n_sky = 0, n_ground = 0;
  for (int x = 0; x < w; ++x) {
    int k = path.rows[x];
    float row = 0;
    PlaceColumn(grey, x, path.rows, sky, trend, itable, black_ground_dn, &k, &row);
    // The first ground row: the first pixel that is at least half ground.
    result.rows_int[x] = std::clamp(static_cast<int>(std::lround(row)), 0, h);
    const float c = ColumnConfidence(grey, x, k, trend, table);
    result.curve.confidence[x] = c;
    conf_sum += c;
    // The edge row (rows [0, row) are sky) in pixel-centre rows; a column without sky (k = 0) or
    // without ground (k = h) holds its sentinel. A column with a transition keeps its sub-pixel
    // row even where that reaches the image's edge (-0.5 or h - 0.5).
    result.curve.row_px[x] = k == 0   ? HorizonCurve::kNoSky
                             : k == h ? HorizonCurve::kNoGround
                                      : CentreRowFromEdgeRow(row);
    n_sky += k > 0 ? 1 : 0;
    n_ground += k < h ? 1 : 0;
  }
  result.mean_confidence = conf_sum / w;
  if (n_sky == 0) {
    result.termination = HorizonTermination::kAllGround;
  } else if (n_ground == 0) {
    result.termination = HorizonTermination::kAllSky;
  } else if (result.mean_confidence < options_.min_mean_confidence) {
    result.termination = HorizonTermination::kNoHorizon;
  } else {
    result.termination = HorizonTermination::kConverged;
    result.success = true;
  }
  return result;
}

}  // namespace

HorizonDetectionResult HorizonDetector::Detect(ImageView<const uint8_t> grey) {
  timing_.Clear();
  TN_CHECK(grey.channels() == 1, InvalidArgument,
           "HorizonDetector::Detect: image has " << grey.channels()
                                                 << " channels; convert with ToGrey8 first");
  TN_CHECK(!grey.empty(), InvalidArgument,
           "HorizonDetector::Detect: empty image (" << grey.width() << "x" << grey.height() << ")");
  if (grey.height() < 2) {
    HorizonDetectionResult result;
    result.width = grey.width();
    result.height = grey.height();
    result.model = SkyGroundModel::Prior();
    result.termination = HorizonTermination::kImageTooSmall;
    return result;
  }
  return DoDetect(grey);
}

std::unique_ptr<HorizonDetector> HorizonDetector::Create(const HorizonDetectorOptions& options,
                                                         Backend backend,
                                                         std::shared_ptr<gpu::Context> context,
                                                         const VulkanTuning& tuning) {
  options.Validate();
  const Backend resolved = gpu::ResolveBackend(backend, &context);
  std::unique_ptr<DenseStages> dense;
  if (resolved == Backend::kVulkan) {
    dense = CreateVulkanDenseStages(context, tuning);
  } else {
    dense = CreateCpuDenseStages(resolved == Backend::kCpuReference);
  }
  return std::make_unique<Detector>(options, resolved, std::move(dense));
}

}  // namespace terranav::horizon
