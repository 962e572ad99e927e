// The DEM accuracy metrics (dem_metrics.h) on synthetic truths whose answers follow by hand: error
// statistics of a known error pattern, completeness and occlusion on a straight visibility edge,
// the acquisition's field on an annulus, sigma calibration, the triangulated truth surface.
#include "dem_metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "terranav/core/error.h"

namespace terranav::site::dem_eval {
namespace {

constexpr float kNaNf = std::numeric_limits<float>::quiet_NaN();

// 101 x 101 truth posts, 4 cm apart, covering [-2, 2] m in x and y; mast at the origin.
DemTruth PlaneTruth(double a, double b, double c) {
  DemTruth t;
  t.x0_m = -2;
  t.y0_m = 2;
  t.posting_m = 0.04;
  t.height_m = Image<float>(101, 101);
  t.visible = Image<uint8_t>(101, 101, 1, 1);
  for (int r = 0; r < 101; ++r) {
    for (int col = 0; col < 101; ++col) {
      t.height_m(col, r) =
          static_cast<float>(a * (t.x0_m + col * t.posting_m) + b * (t.y0_m - r * t.posting_m) + c);
    }
  }
  return t;
}

terrain::SiteDem UnseenDem(const terrain::DemGrid& g) {
  terrain::SiteDem d;
  d.grid = g;
  d.height_m = Image<float>(g.width, g.height, 1, kNaNf);
  d.sigma_m = Image<float>(g.width, g.height, 1, kNaNf);
  d.count = Image<float>(g.width, g.height, 1, 0.f);
  d.pair = Image<float>(g.width, g.height, 1, -1.f);
  return d;
}

// The DEM grid on the truth's posts.
terrain::DemGrid TruthAlignedGrid() {
  terrain::DemGrid g;
  g.x0_m = -2;
  g.y0_m = 2;
  g.posting_m = 0.04;
  g.width = g.height = 101;
  return g;
}

TEST(DemMetrics, TruthSurfaceIsTheRenderersTriangulation) {
  DemTruth t = PlaneTruth(0, 0, 0);
  // One truth cell with only its south-east post raised: the north-west to south-east diagonal
  // carries the ramp, so the cell centre sits at half the height (bilinear would give a quarter).
  t.height_m(51, 51) = 1;
  const double xc = t.x0_m + 50.5 * t.posting_m, yc = t.y0_m - 50.5 * t.posting_m;
  EXPECT_NEAR(t.HeightAt(xc, yc), 0.5, 1e-12);
  // Below the diagonal (fu > fv) and above it (fu < fv): linear on each triangle.
  EXPECT_NEAR(t.HeightAt(t.x0_m + 50.75 * t.posting_m, t.y0_m - 50.25 * t.posting_m), 0.25, 1e-12);
  EXPECT_NEAR(t.HeightAt(t.x0_m + 50.25 * t.posting_m, t.y0_m - 50.75 * t.posting_m), 0.25, 1e-12);
  EXPECT_TRUE(std::isnan(t.HeightAt(2.01, 0)));
  EXPECT_TRUE(std::isnan(t.HeightAt(0, -2.01)));
}

TEST(DemMetrics, ErrorStatisticsOfAKnownPattern) {
  // A tilted plane (exact under any triangulation) and a DEM at 10 cm posting whose cell centres
  // fall between the truth posts. Errors cycle through 1..20 mm with alternating signs.
  const DemTruth t = PlaneTruth(0.1, -0.2, 0.3);
  terrain::DemGrid g;
  g.x0_m = -0.95;
  g.y0_m = 0.95;
  g.posting_m = 0.1;
  g.width = g.height = 20;  // 400 cells, all within 1.35 m of the mast
  terrain::SiteDem d = UnseenDem(g);
  for (int r = 0; r < g.height; ++r) {
    for (int c = 0; c < g.width; ++c) {
      const int k = (r * g.width + c) % 20 + 1;
      const double e = (k % 2 ? 1 : -1) * 0.001 * k;
      d.height_m(c, r) = static_cast<float>(0.1 * g.X(c) - 0.2 * g.Y(r) + 0.3 + e);
      d.sigma_m(c, r) = 0.0105f;  // 10 of the 20 error sizes (1..10 mm) lie within
    }
  }
  DemMetricsOptions o;
  o.bands = {{0, 10}};
  const BandMetrics m = EvaluateDem(d, t, o).bands.at(0);
  EXPECT_EQ(m.height_cells, 400);
  // RMS of 1..20 mm: sqrt(sum k^2 / 20) = sqrt(21 * 41 / 6) mm.
  EXPECT_NEAR(m.rms_m, 0.001 * std::sqrt(21.0 * 41.0 / 6.0), 1e-6);
  // 95th percentile by nearest rank: the 380th of 400 sorted sizes is 19 mm; the maximum 20 mm.
  EXPECT_NEAR(m.p95_m, 0.019, 1e-6);
  EXPECT_NEAR(m.max_m, 0.020, 1e-6);
  EXPECT_EQ(m.sigma_cells, 400);
  EXPECT_NEAR(m.sigma_calibration(), 0.5, 1e-12);
  // Every cell is truly visible and far from any hidden one (there is none): all filled.
  EXPECT_EQ(m.visible, 400);
  EXPECT_NEAR(m.completeness(), 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(m.occlusion()));  // no hidden cell at all
}

TEST(DemMetrics, RangeBandsAreHalfOpenAndCentredOnTheMast) {
  DemTruth t = PlaneTruth(0, 0, 0);
  t.mast_x_m = -1;  // the mast off the origin
  terrain::DemGrid g;
  g.x0_m = -0.9;  // one row of 10 cells at y = 0, 0.1 .. 1.9 m east of the mast
  g.y0_m = 0;
  g.posting_m = 0.2;
  g.width = 10;
  g.height = 1;
  terrain::SiteDem d = UnseenDem(g);
  for (int c = 0; c < g.width; ++c) d.height_m(c, 0) = c < 5 ? 0.01f : 0.03f;
  DemMetricsOptions o;
  o.bands = {{0, 1}, {1, 2}, {0, 2}};
  const DemMetrics m = EvaluateDem(d, t, o);
  EXPECT_EQ(m.Band(0, 1).height_cells, 5);
  EXPECT_EQ(m.Band(1, 2).height_cells, 5);
  EXPECT_NEAR(m.Band(0, 1).rms_m, 0.01, 1e-6);
  EXPECT_NEAR(m.Band(1, 2).rms_m, 0.03, 1e-6);
  EXPECT_NEAR(m.Band(0, 2).rms_m, std::sqrt((0.01 * 0.01 + 0.03 * 0.03) / 2), 1e-6);
  EXPECT_TRUE(std::isnan(m.Band(0, 1).sigma_calibration()));  // no sigma given
  EXPECT_THROW(m.Band(0, 3), InvalidArgument);
}

TEST(DemMetrics, CompletenessAndOcclusionAwayFromAStraightEdge) {
  // Truth posts with x < 0 (columns 0..49) visible, x >= 0 (columns 50..100) hidden. A visible
  // post of column c is (50 - c) posts from the nearest hidden one: at least 8 cm (2 posts) for
  // c <= 48, 49 columns. A hidden post of column c is (c - 49) posts from the nearest visible one:
  // at least 12 cm (3 posts) for c >= 52, 49 columns. The field reaches the corners (-2, +-2),
  // farther than any post: every hidden cell is in it.
  DemTruth t = PlaneTruth(0, 0, 0.2);
  for (int r = 0; r < 101; ++r) {
    for (int c = 50; c < 101; ++c) t.visible(c, r) = 0;
  }
  terrain::SiteDem d = UnseenDem(TruthAlignedGrid());
  for (int r = 0; r < 101; ++r) {
    for (int c = 0; c < 101; ++c) {
      if (c < 30 || (c >= 80 && c < 90)) d.height_m(c, r) = 0.2f;  // filled; 80..89 wrongly so
    }
  }
  DemMetricsOptions o;
  o.bands = {{0, 10}};
  const DemMetrics m = EvaluateDem(d, t, o);
  EXPECT_NEAR(m.field_radius_m, std::hypot(2.0, 2.0), 1e-9);
  const BandMetrics& b = m.bands.at(0);
  EXPECT_EQ(b.visible, 49 * 101);
  EXPECT_EQ(b.visible_filled, 30 * 101);
  EXPECT_EQ(b.visible_all, 50 * 101);
  EXPECT_EQ(b.visible_all_filled, 30 * 101);
  EXPECT_EQ(b.hidden, 49 * 101);
  EXPECT_EQ(b.hidden_unseen, 39 * 101);
  EXPECT_EQ(b.hidden_all, 51 * 101);
  EXPECT_EQ(b.hidden_all_unseen, 41 * 101);
  EXPECT_NEAR(b.completeness(), 30.0 / 49.0, 1e-12);
  EXPECT_NEAR(b.occlusion(), 39.0 / 49.0, 1e-12);
  EXPECT_NEAR(b.occlusion_all(), 41.0 / 51.0, 1e-12);
  EXPECT_TRUE(std::isnan(b.completeness_overlap()));  // no overlap mask given
  EXPECT_EQ(b.height_cells, 40 * 101);
  EXPECT_NEAR(b.rms_m, 0.0, 1e-7);

  // A rectified overlap of the columns 20..39: of its core visible cells (20..39, all <= 48),
  // those below 30 are filled.
  t.rectified_overlap = Image<uint8_t>(101, 101, 1, 0);
  for (int r = 0; r < 101; ++r) {
    for (int c = 20; c < 40; ++c) t.rectified_overlap(c, r) = 1;
  }
  const BandMetrics ov = EvaluateDem(d, t, o).bands.at(0);
  EXPECT_EQ(ov.visible_overlap, 20 * 101);
  EXPECT_EQ(ov.visible_overlap_filled, 10 * 101);
  EXPECT_NEAR(ov.completeness_overlap(), 0.5, 1e-12);
}

TEST(DemMetrics, HiddenCellsCountOnlyInsideTheField) {
  // Visible: the annulus 0.5 m <= r <= 1 m around the mast. The field is the disc to the
  // farthest visible post, r = 1 m exactly (post (75, 50) at (1, 0)): the hidden posts inside
  // r < 0.5 m count, those beyond 1 m do not.
  DemTruth t = PlaneTruth(0, 0, 0);
  long long inner = 0;
  for (int r = 0; r < 101; ++r) {
    for (int c = 0; c < 101; ++c) {
      const double rad = std::hypot(c - 50, r - 50) * 0.04;
      t.visible(c, r) = rad >= 0.5 && rad <= 1.0 ? 1 : 0;
      inner += rad < 0.5;
    }
  }
  const terrain::SiteDem d = UnseenDem(TruthAlignedGrid());
  DemMetricsOptions o;
  o.bands = {{0, 10}};
  const DemMetrics m = EvaluateDem(d, t, o);
  EXPECT_NEAR(m.field_radius_m, 1.0, 1e-9);
  EXPECT_EQ(m.bands.at(0).hidden_all, inner);
  EXPECT_EQ(m.bands.at(0).hidden_all_unseen, inner);
  EXPECT_NEAR(m.bands.at(0).occlusion_all(), 1.0, 1e-12);
  EXPECT_NEAR(m.bands.at(0).completeness_all(), 0.0, 1e-12);
  EXPECT_EQ(m.bands.at(0).height_cells, 0);
  EXPECT_TRUE(std::isnan(m.bands.at(0).rms_m));

  // Posts no image covered are out of the field: here the inner disc's western half (x < 0).
  t.imaged = Image<uint8_t>(101, 101, 1, 1);
  long long inner_east = 0;
  for (int r = 0; r < 101; ++r) {
    for (int c = 0; c < 101; ++c) {
      if (c < 50) t.imaged(c, r) = 0;
      inner_east += c >= 50 && std::hypot(c - 50, r - 50) * 0.04 < 0.5;
    }
  }
  EXPECT_EQ(EvaluateDem(d, t, o).bands.at(0).hidden_all, inner_east);
}

TEST(DemMetrics, TheFieldStaysInsideTheSimulatorsVisibilitySquare) {
  // Visible: the square |x|, |y| <= 1 m about the origin less its centre post. Its corners make the
  // field's radius sqrt(2) m, yet the hidden posts between the square and that circle lie outside
  // the square visibility was computed in: only the centre post counts as hidden.
  DemTruth t = PlaneTruth(0, 0, 0);
  for (int r = 0; r < 101; ++r) {
    for (int c = 0; c < 101; ++c)
      t.visible(c, r) = std::abs(c - 50) <= 25 && std::abs(r - 50) <= 25;
  }
  t.visible(50, 50) = 0;
  DemMetricsOptions o;
  o.bands = {{0, 10}};
  const DemMetrics m = EvaluateDem(UnseenDem(TruthAlignedGrid()), t, o);
  EXPECT_NEAR(m.field_radius_m, std::sqrt(2.0), 1e-9);
  EXPECT_EQ(m.field_posts, 51 * 51);
  EXPECT_EQ(m.bands.at(0).hidden_all, 1);
}

TEST(DemMetrics, CellsOutsideTheTruthAreLeftOut) {
  const DemTruth t = PlaneTruth(0, 0, 0);
  terrain::DemGrid g;
  g.x0_m = 1.9;  // columns at 1.9, 1.98 (inside the last truth cell) and 2.06 (outside)
  g.y0_m = 0;
  g.posting_m = 0.08;
  g.width = 3;
  g.height = 1;
  terrain::SiteDem d = UnseenDem(g);
  for (int c = 0; c < 3; ++c) d.height_m(c, 0) = 0.5f;
  DemMetricsOptions o;
  o.bands = {{0, 10}};
  EXPECT_EQ(EvaluateDem(d, t, o).bands.at(0).height_cells, 2);
}

TEST(DemMetrics, RejectsBadInput) {
  const DemTruth t = PlaneTruth(0, 0, 0);
  const terrain::SiteDem d = UnseenDem(TruthAlignedGrid());
  DemMetricsOptions o;
  o.bands = {{5, 5}};
  EXPECT_THROW(EvaluateDem(d, t, o), InvalidArgument);
  o = {};
  o.hidden_margin_m = -1;
  EXPECT_THROW(EvaluateDem(d, t, o), InvalidArgument);
  DemTruth small = t;
  small.visible = Image<uint8_t>(3, 3);
  EXPECT_THROW(EvaluateDem(d, small, {}), InvalidArgument);
  terrain::SiteDem wrong = d;
  wrong.height_m = Image<float>(4, 4);
  EXPECT_THROW(EvaluateDem(wrong, t, {}), InvalidArgument);
}

TEST(DemMetrics, TableAndJsonCarryTheFigures) {
  const DemTruth t = PlaneTruth(0, 0, 0);
  terrain::SiteDem d = UnseenDem(TruthAlignedGrid());
  for (int r = 0; r < 101; ++r) {
    for (int c = 0; c < 101; ++c) d.height_m(c, r) = 0.05f;
  }
  const DemMetrics m = EvaluateDem(d, t, {});
  const std::string table = FormatDemTable("vertical-line", m);
  EXPECT_NE(table.find("method vertical-line"), std::string::npos) << table;
  EXPECT_NE(table.find("0-5"), std::string::npos) << table;
  EXPECT_NE(table.find("5.00"), std::string::npos) << table;  // 5 cm RMS
  const std::string json = DemMetricsJson(m);
  EXPECT_NE(json.find("\"rms_m\":0.05"), std::string::npos) << json;
}

}  // namespace
}  // namespace terranav::site::dem_eval
