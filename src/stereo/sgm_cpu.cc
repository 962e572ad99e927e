// CPU reference of semi-global matching (Hirschmueller 2008; stage 3 of stages.h): cost
// aggregation along 1, 4 or 8 straight paths with integer penalties P1 and P2 (optionally
// reduced at intensity edges), summed into S.
#include <algorithm>
#include <limits>

#include "stereo/internal/stages_cpu.h"

namespace terranav::stereo::ref {

void AggregateSgm(const CostVolume& cost, ImageView<const uint8_t> grey, const SgmParams& params,
                  CostSum& sum) {
  TN_CHECK(params.paths == 1 || params.paths == 4 || params.paths == 8, InvalidArgument,
           "ref::AggregateSgm: paths=" << params.paths << ": must be 1, 4 or 8");
  TN_CHECK(grey.width() == cost.width && grey.height() == cost.height, InvalidArgument,
           "ref::AggregateSgm: grey " << grey.width() << "x" << grey.height()
                                      << " differs from the cost volume " << cost.width << "x"
                                      << cost.height);
  const int w = cost.width, h = cost.height, nd = cost.depth;
  sum.Resize(w, h, nd);
  Volume<uint16_t> path(w, h, nd);
  for (int r = 0; r < params.paths; ++r) {
    const int dx = kPathDirections[r].dx, dy = kPathDirections[r].dy;
    // Visit p after q = p - r: rows in the direction of dy, columns in the direction of dx.
    for (int yi = 0; yi < h; ++yi) {
      const int y = dy >= 0 ? yi : h - 1 - yi;
      for (int xi = 0; xi < w; ++xi) {
        const int x = dx >= 0 ? xi : w - 1 - xi;
        const uint8_t* c = cost.at(x, y);
        uint16_t* l = path.at(x, y);
        const int qx = x - dx, qy = y - dy;
        if (qx < 0 || qx >= w || qy < 0 || qy >= h) {
          for (int d = 0; d < nd; ++d) l[d] = c[d];
          continue;
        }
        const uint16_t* lq = path.at(qx, qy);
        int m = std::numeric_limits<int>::max();
        for (int d = 0; d < nd; ++d) m = std::min(m, static_cast<int>(lq[d]));
        const int p2 = EffectiveP2(params, grey(x, y), grey(qx, qy));
        for (int d = 0; d < nd; ++d) {
          int best = lq[d];
          if (d > 0) best = std::min(best, lq[d - 1] + params.p1);
          if (d + 1 < nd) best = std::min(best, lq[d + 1] + params.p1);
          best = std::min(best, m + p2);
          l[d] = static_cast<uint16_t>(c[d] + best - m);
        }
      }
    }
    for (size_t i = 0; i < sum.data.size(); ++i) {
      sum.data[i] = static_cast<uint16_t>(sum.data[i] + path.data[i]);
    }
  }
}

}  // namespace terranav::stereo::ref
