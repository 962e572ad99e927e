// The lander paper's DEM algorithm (SPEC.md 1.4), vertical-line ray casting, and the baseline it
// is measured against, point gridding as Ames Stereo Pipeline's point2dem does it. Both take the
// same per-pair input: the rectified geometry of a stereo pair placed in the site frame and its two
// disparity maps; both return a terrain::SiteDem on the same grid.
//
// Vertical-line ray casting, for each cell (x, y):
//  1. candidate pairs: those in which the point (x, y, reference_height_m) projects inside both
//     rectified images (SPEC 1.4: "the pair in which the cell would be visible at height 0");
//     with second_choice_pairs (on by default: src/site/raycast.cc), where none of them gives
//     the cell a height, every other pair in whose left view the line comes (at short range a
//     few decimetres of relief move a point by many pixels), such a height kept only where a
//     neighbouring cell's first-choice height agrees with it;
//  2. in each candidate pair, the vertical line (x, y, z), z from height_max_m down to
//     height_min_m, projects to the left line L1 (u_L(z), v(z)) and the right line L2
//     (u_L(z) - d_line(z), v(z)), d_line(z) = f B / Z(z) + cx_left - cx_right, where Z(z) is the
//     point's depth in the rectified left camera; the left disparity map sends L1 to its shadow
//     L1' in the right image, u_L(z) - D_L(u_L(z), v(z));
//  3. the line meets the surface where L1' crosses L2, i.e. where r(z) = d_line(z) - D_L(L1(z))
//     changes sign from + (the line point is in front of the surface the left camera sees) to -
//     (behind it), searched from the top in steps of about step_px along L1; the crossing is
//     refined to sub-sample precision by linear interpolation of r between the two samples;
//  4. UNSEEN in that pair when no crossing exists, a sample next to the crossing has no valid
//     disparity, the disparity taps around the crossing span more than max_jump_px (an occluding
//     edge, not a surface: the cell is hidden from the left camera), the crossing's right
//     projection leaves the right image, or the right map there disagrees with d_line by more
//     than max_lr_diff_px (hidden from the right camera);
//  5. height sigma of the pair: the vertical error of the triangulated crossing for a disparity
//     error of disparity_sigma_px on a locally level surface, disparity_sigma_px * Z * |z -
//     z_camera| / (f B) (the range error Z^2 sigma / (f B) times the sine of the view's depression
//     angle, so it grows with range squared times that sine: about linearly with range on ground
//     seen from the mast); pairs are combined by inverse-variance weighting in pair order (count
//     = pairs used, pair = the one with the smallest sigma).
// The stage contract (sampling, interpolation, the exact order of float operations that the fast
// CPU path and the Vulkan shader reproduce) is in src/site/internal/raycast_stages.h.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "terranav/core/backend.h"
#include "terranav/core/image.h"
#include "terranav/core/timing.h"
#include "terranav/core/transform.h"
#include "terranav/stereo/rectify.h"
#include "terranav/terrain/site_dem.h"

namespace terranav::gpu {
class Context;
}

namespace terranav::site {

// One rectified stereo pair in the site frame. The rectified right camera has the left one's
// orientation and sits baseline_m along its +x axis (stereo::RectifiedRig).
struct RayCastPair {
  int ring = 0, segment = 0;        // for messages and reports
  stereo::RectifiedRig rig;         // rectified geometry (size, f, cx_left, cx_right, cy, baseline)
  Rigid3d site_from_rect_left;      // pose of the rectified left camera
  Image<float> disparity_left_px;   // left map [px], x_right = x_left - d; non-finite: invalid
  Image<float> disparity_right_px;  // right map [px], x_left = x_right + d; non-finite: invalid;
                                    // empty: no right-visibility check
  // Throws InvalidArgument naming `name`.field and the value: sizes that differ from the rig's,
  // a non-rotation pose, a non-positive baseline or focal length.
  void Validate(const std::string& name = "pair") const;
};

struct RayCastOptions {
  // Defaults and their reasons are documented at their definitions (src/site/raycast.cc).
  double reference_height_m = 0;  // site z at which a cell must be in view of a pair
  double height_min_m = -4;       // search band along each vertical line, site z [m]
  double height_max_m = 4;
  double step_px = 0.5;             // sample spacing along L1 in the left image [px], (0, 4]
  double disparity_sigma_px = 0.3;  // one disparity's standard deviation [px] > 0
  double max_jump_px = 2;           // larger D_L steps across a crossing are occluding edges
  double max_lr_diff_px = 1;        // right-map consistency at the crossing [px]
  double border_px = 2;             // candidate test: this far inside both images [px] >= 0
  // Try the other pairs where no first-choice pair saw a cell; their heights are kept only where
  // a neighbouring first-choice cell agrees (src/site/internal/raycast_stages.h, step 10).
  bool second_choice_pairs = true;
  // Vulkan: device memory for the pairs' disparity maps; more pairs are streamed in batches.
  long long vulkan_budget_bytes = 512ll << 20;
  void Validate() const;
};

// kCpuReference: the plain loops that define the result; kCpu: threads and vectorised inner loops;
// kVulkan: one invocation per cell; kAuto: Vulkan when a device exists, else kCpu. Results agree
// within the tolerances in tests/testing/tolerances.h (derived there). Throws InvalidArgument for
// invalid options, pairs or grid, before any work.
terranav::terrain::SiteDem RayCastDem(const std::vector<RayCastPair>& pairs,
                                      const terranav::terrain::DemGrid& grid,
                                      const RayCastOptions& options = {},
                                      Backend backend = Backend::kAuto,
                                      std::shared_ptr<gpu::Context> context = nullptr,
                                      TimingReport* timing = nullptr);

// The baseline, with point2dem's defaults fixed in the code (not tuned): every valid left-map
// pixel of every pair triangulated into the site frame, each cell's height the Gaussian-weighted
// mean of the points within one posting of its centre, weight exp(-ln 4 (d / posting)^2); sigma
// the weighted standard deviation of those points' heights; count the number of pairs whose
// points fell in; pair the one whose points weigh most there (ties: the lower index); UNSEEN
// where no point fell. Points need d - (cx_left - cx_right) > 0 (the sky's d = 0 is at infinity).
// Same pairs, same grid, same thread pool; deterministic for any thread count.
struct GriddingOptions {
  double max_range_m = 0;  // points farther from their camera are dropped; 0: keep all
  void Validate() const;
};
terranav::terrain::SiteDem GridPointsDem(const std::vector<RayCastPair>& pairs,
                                         const terranav::terrain::DemGrid& grid,
                                         const GriddingOptions& options = {},
                                         TimingReport* timing = nullptr);

}  // namespace terranav::site
