// The lander DEM's accuracy as issue 12 ("Accuracy") defines it, against a simulated dataset's
// truth (README "Simulated dataset": truth/terrain.tif, truth/visibility.tif, truth.json): height
// error by range band, completeness, occlusion correctness and sigma calibration.
//
// How a DEM cell is matched to the truth (posts at the truth's posting, 4 cm by default):
//  - truth height: the true surface at the cell centre, the triangulated grid the renderer draws
//    (sim/terrain.h: each truth cell split along its north-west to south-east diagonal); cells
//    whose centre is outside the truth grid or next to a NaN post are left out of every figure;
//  - truly visible / hidden: the truth post nearest to the cell centre (rounding), 1 in
//    visibility.tif = seen by both cameras of at least one pair;
//  - distance to the other class: a Euclidean distance transform on the truth grid
//    (cv::distanceTransform, DIST_L2, DIST_MASK_PRECISE), in metres between post centres, read
//    at the same nearest post. "Away from boundaries": visible posts at least visible_margin_m
//    from any hidden post, hidden posts at least hidden_margin_m from any visible post;
//  - the acquisition's field: where a camera looked. A truth post is in it when (1) it lies in
//    the disc around the mast out to the farthest truly visible post (field_radius_m, the
//    farthest imaged range), (2) inside the square |x|, |y| <= reach about the site origin, reach
//    the largest |x| or |y| of a visible post (the simulator computes visibility only within such
//    a square, src/sim/lander.cc), and (3) its surface point projects inside the left or the
//    right image of at least one pair (true poses; `imaged`). Hidden cells count only in the field:
//    where no camera looked, UNSEEN says nothing about occlusion handling, and every cell the
//    acquisition imaged but neither pair saw with both cameras (behind relief, or in one image
//    only) does count;
//  - range: horizontal distance of the cell centre from the mast; band [r0, r1).
// Per band: height errors e = DEM - truth over every cell given a height (what the DEM claims,
// visible or not): RMS, 95th percentile of |e| (nearest rank: the ceil(0.95 n)-th smallest) and
// max |e|; completeness = share of truly visible cells with a height; occlusion correctness =
// share of truly hidden cells in the field left UNSEEN (both restricted to cells away from
// boundaries, and unrestricted); sigma calibration = share of cells with a height and a finite
// sigma whose |e| <= sigma (a Gaussian puts 68.3 % there; the target is 63-73 %).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "terranav/core/image.h"
#include "terranav/terrain/site_dem.h"

namespace terranav::site::dem_eval {

// The truth a DEM is measured against.
struct DemTruth {
  Image<float> height_m;              // truth posts; post (c, r) at (x0_m + c p, y0_m - r p)
  Image<uint8_t> visible;             // same posts: 1 = seen by both cameras of at least one pair
  double x0_m = 0, y0_m = 0;          // post (0, 0) [m]
  double posting_m = 0.04;            // [m]
  double mast_x_m = 0, mast_y_m = 0;  // horizontal position of the pan axis [m]
  Image<uint8_t> imaged;  // same posts: 1 = inside an image of some pair; empty: every post
  // Same posts: 1 = the surface point and its right match lie inside both RECTIFIED images of some
  // pair, 2 px in (the ray caster's candidate border), with the true rectified poses: what a
  // rectified pair can see at all; empty: not known (the overlap columns are then NaN).
  Image<uint8_t> rectified_overlap;
  // The true surface at (x, y): the triangulated grid; NaN outside the posts or next to NaN.
  double HeightAt(double x_m, double y_m) const;
};

// truth/terrain.tif, truth/visibility.tif, the true pan axis (truth.json head.pan_axis), the
// imaged posts (truth.json head.rig and pairs[i].poses) and the rectified overlap (truth.json
// rectified and pairs[i].poses.site_from_rect_left) of a lander dataset. Throws IoError naming
// the file and field when they are missing or disagree.
DemTruth ReadDemTruth(const std::string& dataset_dir);

struct DemMetricsOptions {
  // Range bands [r0, r1) from the mast [m]; the three and the two summaries its targets
  // and tables use (within 10 m, everything to 20 m).
  std::vector<std::pair<double, double>> bands = {{0, 5}, {5, 10}, {10, 20}, {0, 10}, {0, 20}};
  double visible_margin_m = 0.08;  // issue 12: visible cells at least 8 cm from any hidden one
  double hidden_margin_m = 0.12;   // issue 12: hidden cells at least 12 cm from any visible one
};

struct BandMetrics {
  double r0_m = 0, r1_m = 0;
  long long height_cells = 0;              // cells with a height (and a truth)
  double rms_m = 0, p95_m = 0, max_m = 0;  // NaN when height_cells == 0
  double rms_visible_m = 0;  // RMS on the visible cells away from boundaries (diagnostic)
  long long visible = 0, visible_filled = 0;                  // away from boundaries
  long long visible_all = 0, visible_all_filled = 0;          // every truly visible cell
  long long visible_overlap = 0, visible_overlap_filled = 0;  // away from boundaries, and in
                                                              // the rectified overlap
  long long hidden = 0, hidden_unseen = 0;                    // away from boundaries, in the field
  long long hidden_all = 0, hidden_all_unseen = 0;  // every truly hidden cell in the field
  long long sigma_cells = 0, within_sigma = 0;
  // Shares in [0, 1]; NaN when the denominator is 0.
  double completeness() const;
  double completeness_all() const;
  double completeness_overlap() const;  // diagnostic: completeness on rectified-overlap cells
  double occlusion() const;
  double occlusion_all() const;
  double sigma_calibration() const;
};

struct DemMetrics {
  double field_radius_m = 0;       // farthest truly visible post from the mast
  long long field_posts = 0;       // truth posts in the field
  std::vector<BandMetrics> bands;  // in the order of DemMetricsOptions::bands
  // The band with these edges; throws InvalidArgument when it was not measured.
  const BandMetrics& Band(double r0_m, double r1_m) const;
};

// Throws InvalidArgument for empty or mismatched truth images, a non-positive posting or margin,
// or a band with r1 <= r0.
DemMetrics EvaluateDem(const terrain::SiteDem& dem, const DemTruth& truth,
                       const DemMetricsOptions& options = {});

// The table, one row per band, for one method; and the same as JSON.
std::string FormatDemTable(const std::string& method, const DemMetrics& m);
std::string DemMetricsJson(const DemMetrics& m);  // one JSON object (nlohmann, dumped)

}  // namespace terranav::site::dem_eval
