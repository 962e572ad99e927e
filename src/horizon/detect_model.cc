// Class model of the horizon detector: the planet-independent prior, MAP-EM re-estimation on one
// image's feature histograms, and the log-likelihood-ratio lookup tables.
#include <algorithm>
#include <array>
#include <cmath>

#include "horizon/internal/detect_stages.h"

namespace terranav::horizon {

namespace {

FeatureGaussian MakeGaussian(double weight, double mean_i, double mean_d, double sd_i,
                             double sd_d) {
  FeatureGaussian g;
  g.weight = weight;
  g.mean[0] = mean_i;
  g.mean[1] = mean_d;
  g.cov[0] = sd_i * sd_i;
  g.cov[1] = 0.0;
  g.cov[2] = sd_d * sd_d;
  return g;
}

// Smallest variances: a quarter of an intensity level and of an edge-count step, so that a
// perfectly flat sky (one histogram bin) still has a proper density.
constexpr double kMinVarI = (0.5 / 255.0) * (0.5 / 255.0);
constexpr double kMinVarD = (0.5 / 49.0) * (0.5 / 49.0);
// Pseudo-count of the prior in the M-step [pixels]: negligible against a real side (thousands of
// pixels even at the coarse level) but it holds a component in place when its side is empty.
constexpr double kPriorPseudoCount = 50.0;

// A Gaussian prepared for many evaluations: inverse covariance and log normaliser (+ log weight).
struct GaussEval {
  double mi, md, ia, ib, ic, lnorm;
  explicit GaussEval(const FeatureGaussian& g, bool with_weight = false) {
    const double a = g.cov[0], b = g.cov[1], c = g.cov[2];
    const double det = std::max(a * c - b * b, 1e-18);
    mi = g.mean[0];
    md = g.mean[1];
    ia = c / det;
    ib = -b / det;
    ic = a / det;
    lnorm = -0.5 * std::log(det) - std::log(2.0 * M_PI) + (with_weight ? std::log(g.weight) : 0.0);
  }
  double operator()(double xi, double xd) const {
    const double di = xi - mi, dd = xd - md;
    return lnorm - 0.5 * (ia * di * di + 2.0 * ib * di * dd + ic * dd * dd);
  }
};

double LogSumExp(double a, double b) {
  const double m = std::max(a, b);
  return m + std::log(std::exp(a - m) + std::exp(b - m));
}

double BinI(int bin) { return (bin / kEdgeLevels) / 255.0; }
double BinD(int bin) { return (bin % kEdgeLevels) / static_cast<double>(kEdgeWindowArea); }

// Two-component MAP-EM on one side's histogram.
// confine: keep each component's intensity within its prior's reach (mean within 2 prior
// standard deviations, variance at most twice the prior's), so that a sky component cannot
// stretch to a smooth plain below the horizon.
void FitSide(const std::vector<double>& hist, const FeatureGaussian& prior_a,
             const FeatureGaussian& prior_b, FeatureGaussian* a, FeatureGaussian* b, int iterations,
             bool confine = false) {
  std::vector<int> bins;
  double total = 0;
  for (int i = 0; i < kLlrTableSize; ++i) {
    if (hist[i] > 0) {
      bins.push_back(i);
      total += hist[i];
    }
  }
  if (total <= 0) return;  // nothing seen on this side: keep the current components
  std::array<FeatureGaussian*, 2> comp = {a, b};
  std::array<const FeatureGaussian*, 2> prior = {&prior_a, &prior_b};
  std::vector<double> resp(bins.size());
  for (int it = 0; it < iterations; ++it) {
    // E-step: responsibility of component a for each bin.
    const GaussEval ea(*comp[0], true), eb(*comp[1], true);
    for (size_t n = 0; n < bins.size(); ++n) {
      const double xi = BinI(bins[n]), xd = BinD(bins[n]);
      const double la = ea(xi, xd);
      const double lb = eb(xi, xd);
      resp[n] = 1.0 / (1.0 + std::exp(std::clamp(lb - la, -700.0, 700.0)));
    }
    // M-step with the prior as kPriorPseudoCount pseudo-observations (normal-inverse-Wishart
    // style shrinkage of mean and covariance).
    std::array<double, 2> nsum{};
    for (int c = 0; c < 2; ++c) {
      double s0 = 0, si = 0, sd = 0;
      for (size_t n = 0; n < bins.size(); ++n) {
        const double wgt = hist[bins[n]] * (c == 0 ? resp[n] : 1.0 - resp[n]);
        s0 += wgt;
        si += wgt * BinI(bins[n]);
        sd += wgt * BinD(bins[n]);
      }
      const double tau = kPriorPseudoCount;
      const double mi = (tau * prior[c]->mean[0] + si) / (tau + s0);
      const double md = (tau * prior[c]->mean[1] + sd) / (tau + s0);
      double cii = 0, cid = 0, cdd = 0;
      for (size_t n = 0; n < bins.size(); ++n) {
        const double wgt = hist[bins[n]] * (c == 0 ? resp[n] : 1.0 - resp[n]);
        const double di = BinI(bins[n]) - mi, dd = BinD(bins[n]) - md;
        cii += wgt * di * di;
        cid += wgt * di * dd;
        cdd += wgt * dd * dd;
      }
      const double pi = prior[c]->mean[0] - mi, pd = prior[c]->mean[1] - md;
      cii += tau * (prior[c]->cov[0] + pi * pi);
      cid += tau * (prior[c]->cov[1] + pi * pd);
      cdd += tau * (prior[c]->cov[2] + pd * pd);
      FeatureGaussian& g = *comp[c];
      g.mean[0] = mi;
      g.mean[1] = md;
      g.cov[0] = std::max(cii / (tau + s0), kMinVarI);
      g.cov[2] = std::max(cdd / (tau + s0), kMinVarD);
      // Keep the covariance positive definite (|rho| <= 0.95).
      const double lim = 0.95 * std::sqrt(g.cov[0] * g.cov[2]);
      g.cov[1] = std::clamp(cid / (tau + s0), -lim, lim);
      if (confine) {
        const double psd = std::sqrt(prior[c]->cov[0]);
        g.mean[0] =
            std::clamp(g.mean[0], prior[c]->mean[0] - 2.0 * psd, prior[c]->mean[0] + 2.0 * psd);
        g.cov[0] = std::min(g.cov[0], 2.0 * prior[c]->cov[0]);
        const double lim2 = 0.95 * std::sqrt(g.cov[0] * g.cov[2]);
        g.cov[1] = std::clamp(g.cov[1], -lim2, lim2);
      }
      nsum[c] = s0;
    }
    const double denom = nsum[0] + nsum[1] + 2.0;
    comp[0]->weight = std::clamp((nsum[0] + 1.0) / denom, 0.01, 0.99);
    comp[1]->weight = 1.0 - comp[0]->weight;
  }
}

}  // namespace

// The prior: the qualitative picture of the paper's Fig. 4(b) (sky: low edge density, clouds:
// bright; lit ground: textured; shadowed ground: dark, little texture), with broad intensity
// spreads so that black (Moon), butterscotch (Mars) and blue/grey (Earth) skies all start inside
// the sky components. README "Horizon detection" gives the data the numbers were checked on.
SkyGroundModel SkyGroundModel::Prior() {
  SkyGroundModel m;
  m.clear_sky = MakeGaussian(0.6, 0.50, 0.01, 0.35, 0.04);
  m.cloudy_sky = MakeGaussian(0.4, 0.75, 0.10, 0.20, 0.10);
  m.lit_ground = MakeGaussian(0.6, 0.40, 0.45, 0.25, 0.25);
  m.shadowed_ground = MakeGaussian(0.4, 0.12, 0.20, 0.12, 0.18);
  m.sky_prior = 0.5;
  return m;
}

SkyGroundModel ReestimateModel(const SkyGroundModel& prior, const SkyGroundModel& current,
                               const SideHistograms& hist, int iterations) {
  SkyGroundModel m = current;
  FitSide(hist.sky, prior.clear_sky, prior.cloudy_sky, &m.clear_sky, &m.cloudy_sky, iterations,
          /*confine=*/true);
  FitSide(hist.ground, prior.lit_ground, prior.shadowed_ground, &m.lit_ground, &m.shadowed_ground,
          iterations);
  double ns = 0, ng = 0;
  for (int i = 0; i < kLlrTableSize; ++i) {
    ns += hist.sky[i];
    ng += hist.ground[i];
  }
  // A pixel prior far from 1/2 would push every boundary towards the larger side; the clamp
  // keeps it a tie-breaker for ambiguous pixels.
  if (ns + ng > 0) m.sky_prior = std::clamp(ns / (ns + ng), 0.25, 0.75);
  return m;
}

bool FitSingleGaussian(const std::vector<double>& hist, FeatureGaussian* g) {
  double n = 0, si = 0, sd = 0;
  for (int b = 0; b < kLlrTableSize; ++b) {
    if (hist[b] <= 0) continue;
    n += hist[b];
    si += hist[b] * BinI(b);
    sd += hist[b] * BinD(b);
  }
  if (n <= 0) return false;
  const double mi = si / n, md = sd / n;
  double cii = 0, cid = 0, cdd = 0;
  for (int b = 0; b < kLlrTableSize; ++b) {
    if (hist[b] <= 0) continue;
    const double di = BinI(b) - mi, dd = BinD(b) - md;
    cii += hist[b] * di * di;
    cid += hist[b] * di * dd;
    cdd += hist[b] * dd * dd;
  }
  g->weight = 1.0;
  g->mean[0] = mi;
  g->mean[1] = md;
  g->cov[0] = std::max(cii / n, kMinVarI);
  g->cov[2] = std::max(cdd / n, kMinVarD);
  const double lim = 0.95 * std::sqrt(g->cov[0] * g->cov[2]);
  g->cov[1] = std::clamp(cid / n, -lim, lim);
  return true;
}

double HistogramLogLikelihood(const std::vector<double>& hist, const FeatureGaussian& g) {
  const GaussEval e(g);
  double s = 0;
  for (int b = 0; b < kLlrTableSize; ++b) {
    if (hist[b] > 0) s += hist[b] * e(BinI(b), BinD(b));
  }
  return s;
}

double TwoComponentLogLikelihood(const std::vector<double>& hist, const FeatureGaussian& single) {
  FeatureGaussian a, b;
  SplitGaussian(single, &a, &b);
  const FeatureGaussian pa = a, pb = b;
  FitSide(hist, pa, pb, &a, &b, 4);
  const GaussEval ea(a, true), eb(b, true);
  double s = 0;
  for (int bin = 0; bin < kLlrTableSize; ++bin) {
    if (hist[bin] > 0)
      s += hist[bin] * LogSumExp(ea(BinI(bin), BinD(bin)), eb(BinI(bin), BinD(bin)));
  }
  return s;
}

double BhattacharyyaDistance(const FeatureGaussian& a, const FeatureGaussian& b) {
  const double s0 = 0.5 * (a.cov[0] + b.cov[0]), s1 = 0.5 * (a.cov[1] + b.cov[1]),
               s2 = 0.5 * (a.cov[2] + b.cov[2]);
  const double det = s0 * s2 - s1 * s1;
  const double da = a.cov[0] * a.cov[2] - a.cov[1] * a.cov[1];
  const double db = b.cov[0] * b.cov[2] - b.cov[1] * b.cov[1];
  const double di = a.mean[0] - b.mean[0], dd = a.mean[1] - b.mean[1];
  const double m = (s2 * di * di - 2.0 * s1 * di * dd + s0 * dd * dd) / det;
  return 0.125 * m + 0.5 * std::log(det / std::sqrt(da * db));
}

double MeanEdgeDensity(const std::vector<double>& hist) {
  double n = 0, sd = 0;
  for (int b = 0; b < kLlrTableSize; ++b) {
    n += hist[b];
    sd += hist[b] * BinD(b);
  }
  return n > 0 ? sd / n : 0.0;
}

void SplitGaussian(const FeatureGaussian& g, FeatureGaussian* darker, FeatureGaussian* brighter) {
  const double sd = std::sqrt(g.cov[0]);
  *darker = g;
  *brighter = g;
  darker->weight = brighter->weight = 0.5;
  darker->mean[0] = g.mean[0] - 0.5 * sd;
  brighter->mean[0] = g.mean[0] + 0.5 * sd;
  darker->cov[0] = brighter->cov[0] = std::max(0.5 * g.cov[0], kMinVarI);
  const double lim = 0.95 * std::sqrt(darker->cov[0] * g.cov[2]);
  darker->cov[1] = brighter->cov[1] = std::clamp(g.cov[1], -lim, lim);
}

namespace {
double SideLogI(const FeatureGaussian& a, const FeatureGaussian& b, double xi) {
  auto lg = [](const FeatureGaussian& g, double x) {
    const double v = g.cov[0];
    const double d = x - g.mean[0];
    return -0.5 * d * d / v - 0.5 * std::log(2.0 * M_PI * v);
  };
  return LogSumExp(std::log(a.weight) + lg(a, xi), std::log(b.weight) + lg(b, xi));
}
}  // namespace

void FillLlrTable(const SkyGroundModel& m, double max_abs_llr, const std::vector<int>* bins,
                  std::vector<float>* table) {
  table->resize(kLlrTableSize);
  const double prior = std::log(m.sky_prior / (1.0 - m.sky_prior));
  const GaussEval s1(m.clear_sky, true), s2(m.cloudy_sky, true);
  const GaussEval g1(m.lit_ground, true), g2(m.shadowed_ground, true);
  auto one = [&](int bin) {
    const double xi = BinI(bin), xd = BinD(bin);
    const double llr =
        LogSumExp(s1(xi, xd), s2(xi, xd)) - LogSumExp(g1(xi, xd), g2(xi, xd)) + prior;
    (*table)[bin] = static_cast<float>(std::clamp(llr, -max_abs_llr, max_abs_llr));
  };
  if (bins == nullptr) {
    for (int bin = 0; bin < kLlrTableSize; ++bin) one(bin);
  } else {
    for (int bin : *bins) one(bin);
  }
}

std::vector<float> BuildLlrTable(const SkyGroundModel& m, double max_abs_llr) {
  std::vector<float> table;
  FillLlrTable(m, max_abs_llr, nullptr, &table);
  return table;
}

std::vector<float> BuildIntensityLlrTable(const SkyGroundModel& m, double max_abs_llr) {
  std::vector<float> table(256);
  const double prior = std::log(m.sky_prior / (1.0 - m.sky_prior));
  for (int i = 0; i < 256; ++i) {
    const double xi = i / 255.0;
    const double llr = SideLogI(m.clear_sky, m.cloudy_sky, xi) -
                       SideLogI(m.lit_ground, m.shadowed_ground, xi) + prior;
    table[i] = static_cast<float>(std::clamp(llr, -max_abs_llr, max_abs_llr));
  }
  return table;
}

}  // namespace terranav::horizon
