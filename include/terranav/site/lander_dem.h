// The lander's site DEM from one acquisition (SPEC.md 1.3-1.4; issue "Lander site model"): every
// stereo pair's camera poses from its encoder readings through the pan-tilt head model
// (SiteFromHead in terranav/core/dataset.h, never stored poses), rectification, a disparity search
// range from the pair's ground footprint, left and right disparity maps, then vertical-line ray
// casting (RayCastDem) or the point-gridding baseline (GridPointsDem) on one top-view grid. It
// reads only what a lander has: the manifest's raw images and encoder readings and a head model.
#pragma once

#include <array>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "terranav/core/backend.h"
#include "terranav/core/dataset.h"
#include "terranav/core/timing.h"
#include "terranav/core/transform.h"
#include "terranav/site/mesh.h"
#include "terranav/site/raycast.h"
#include "terranav/stereo/rectify.h"
#include "terranav/stereo/stereo_matcher.h"
#include "terranav/terrain/site_dem.h"

namespace terranav::gpu {
class Context;
}

namespace terranav::site {

enum class DemMethod { kVerticalLine, kGridding };
std::string_view DemMethodName(DemMethod method);  // "vertical-line", "gridding"
// Parses DemMethodName's words; throws InvalidArgument naming `field` and the value.
DemMethod ParseDemMethod(std::string_view text, std::string_view field = "method");

struct LanderDemOptions {
  DemMethod method = DemMethod::kVerticalLine;
  // DEM posting [m] > 0. Default 0.02: one 1024 px pixel's ground footprint along range at about
  // 10 m (0.39 mrad x 10 m / sin(8.5 deg) = 2.6 cm), and fine enough for the Nanokhod's 3 cm
  // clearance and 4 cm step (README.md, "Rover JSON"), the planner's input.
  double posting_m = 0.02;
  // Grid extent xmin, ymin, xmax, ymax [m] in the site frame; unset: the square around the mast
  // covering the farthest ground range (at reference height) any pair sees, within max_range_m.
  std::optional<std::array<double, 4>> bounds_m;
  // Farthest ground range from the mast [m] > 0 that disparity ranges and the default extent
  // cover. Default 20: the paper's imaging range (SPEC.md 1), where one 1024 px pixel of disparity
  // is already 0.3 m of range.
  double max_range_m = 20;
  // The height band around the site origin [m] (site z, min < max) whose points every pair's
  // disparity range must contain. Default [-1, 0.5]: the generated sites' relief within 20 m of
  // the mast (craters down to about -1 m, rocks up to about 0.4 m; `simulate lander`'s terrain
  // heights, README.md "Simulated datasets") with room; every centimetre of band widens the near
  // rings' spans, and stereo time grows with the span.
  double band_min_m = -1.0;
  double band_max_m = 0.5;
  // Added to both ends of each pair's geometric disparity range before rounding to multiples of
  // 16 [px] >= 0. Default 4: the sub-pixel fit needs the neighbours of the extreme disparities,
  // and the encoder noise (0.02 deg) and axis errors move the footprint by far less than this.
  double disparity_margin_px = 4;
  // Most grid cells [1, 2^40]. Default 2^26 (67 million cells, 1 GiB for the four float32 bands):
  // the paper's 20 m rings as a 40 m square at 5 mm posting, a quarter of the default posting.
  long long max_cells = 1ll << 26;
  // The matcher's settings (StereoMatcherOptions' defaults); min_disparity and num_disparities are
  // replaced per pair by the geometric range.
  stereo::StereoMatcherOptions stereo;
  // Rectification of the head's rig, once for every pair, at the library's alpha 0 (views cropped
  // to pixels valid in both). Alpha 1 keeps every raw pixel and the segment and ring overlaps that
  // the crop cuts (the 256 px, 2-ring acquisition at 5 cm: 165 thousand cells seen instead of 105
  // thousand), but measured on dev_seed 101 of tests/site/dem_accuracy_test.cc (256 px, 2 rings,
  // 2 cm) it brings outliers of metres at 5-10 m in both methods even with the uncovered borders
  // masked (vertical line within 10 m: RMS 5.9 cm, occlusion correctness 89 %, both over the
  // issue's targets), so it stays an option (--rectify-alpha) until their cause is found.
  stereo::RectifyOptions rectify;
  RayCastOptions raycast;    // method kVerticalLine
  GriddingOptions gridding;  // method kGridding
  // Keep every pair's raw left image for the mesh texture (LanderDemResult::views).
  bool texture_views = false;
  // Throws InvalidArgument naming LanderDemOptions.field, the value and the rule.
  void Validate() const;
};

// What one pair's geometry gives, before any image is read.
struct LanderPairPlan {
  int ring = 0, segment = 0;
  double pan_encoder_rad = 0, tilt_encoder_rad = 0;
  Rigid3d site_from_left_camera, site_from_right_camera;  // SiteFromHead(encoders) * head_from_*
  Rigid3d site_from_rect_left;
  // Ground range from the mast [m] of the nearest and farthest points the rectified left view
  // sees inside the height band (farthest capped at max_range_m); NaN when it sees none.
  double nearest_range_m = 0, farthest_range_m = 0;
  // The same for the reference height alone (RayCastOptions::reference_height_m).
  double reference_farthest_range_m = 0;
  // Geometric disparity range [px] of the band's points (before margin and rounding).
  double disparity_min_px = 0, disparity_max_px = 0;
  // The matcher's range: [min_disparity_px, min_disparity_px + num_disparities).
  int min_disparity_px = 0, num_disparities = 0;
  // The range the band needs exceeded the matcher's largest span: it was cut to that span,
  // centred on the reference height's range, and a warning logged.
  bool span_clamped = false;
  int needed_num_disparities = 0;
};

struct LanderDemPlan {
  DatasetPanTiltHead head;
  stereo::RectifiedRig rectified;  // of head.rig (StereoRectifier's, built once)
  std::vector<LanderPairPlan> pairs;
  terrain::DemGrid grid;
  int max_num_disparities = 0;  // the matcher's largest span for these images [px]
};

// Everything that needs no image: poses from the encoders, the rectified geometry, each pair's
// disparity range and the grid (its cell count checked against max_cells). Cheap (no image is
// read); throws InvalidArgument naming the field and value for invalid options, a manifest that is
// not a lander acquisition or has no pair, a head whose rig cannot be rectified, an extent over
// max_cells; logs one warning per pair whose span was clamped.
LanderDemPlan PlanLanderDem(const DatasetManifest& manifest, const DatasetPanTiltHead& head,
                            const LanderDemOptions& options);

struct LanderDemResult {
  terrain::SiteDem dem;  // crs_wkt: the manifest's site frame
  // options.texture_views: views[i] = pair i's raw left image with head.rig.left and
  // site_from_left_camera (aligned with the DEM's pair band); else empty.
  std::vector<TextureView> views;
  std::vector<double> density;  // per pair: share of valid left disparities in [0, 1]
  // Wall time per stage [ms]: "read", "rectify", "stereo", then "raycast" or "gridding" (the
  // ray cast's own stages follow, prefixed "raycast/").
  TimingReport timing;
  Backend stereo_backend = Backend::kCpu;  // what the matcher ran on
  std::string stereo_device;
};

// One line per stage and per pair, for a progress display (the CLI prints them on stderr).
using LanderDemProgress = std::function<void(const std::string& line)>;

// Reads, rectifies and matches every pair of `plan` (made by PlanLanderDem from the same manifest
// and options), then ray casts or grids. Memory: the left and right float disparity maps of every
// pair (8 bytes a pixel: 8 MiB a pair at 1024 px, 456 MiB for the 57 pairs of three rings), plus
// with texture_views each raw left image (1 MiB a pair at 1024 px); one pair's raw and rectified
// images at a time. Deterministic: the same inputs and backend give the same DEM, whatever the
// thread count. Throws IoError for unreadable images and InvalidArgument for images whose size is
// not the head's rig's.
LanderDemResult ComputeLanderDem(const DatasetManifest& manifest, const LanderDemPlan& plan,
                                 const LanderDemOptions& options, Backend backend = Backend::kAuto,
                                 std::shared_ptr<gpu::Context> context = nullptr,
                                 const LanderDemProgress& progress = nullptr);

}  // namespace terranav::site
