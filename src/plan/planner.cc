// Hierarchical A* (terranav/plan/planner.h): stage 1 corridor on the reduced grid, stage 2 rover
// poses inside it.
#include "terranav/plan/planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <queue>

#include "plan/internal/grid_astar.h"
#include "terranav/core/error.h"
#include "terranav/terrain/contact_plane.h"

namespace terranav::plan {

namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double Ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Smallest signed difference a - b of two angles, in (-pi, pi].
double AngleDiff(double a, double b) {
  double d = std::fmod(a - b, 2 * M_PI);
  if (d > M_PI) d -= 2 * M_PI;
  if (d <= -M_PI) d += 2 * M_PI;
  return d;
}
double WrapAngle(double a) {
  double w = std::fmod(a, 2 * M_PI);
  return w < 0 ? w + 2 * M_PI : w;
}
}  // namespace

const char* PlanTerminationName(PlanTermination t) {
  switch (t) {
    case PlanTermination::kSuccess:
      return "success";
    case PlanTermination::kStartImpassable:
      return "start_impassable";
    case PlanTermination::kGoalImpassable:
      return "goal_impassable";
    case PlanTermination::kTetherTooShort:
      return "tether_too_short";
    case PlanTermination::kNoCorridor:
      return "no_corridor";
    case PlanTermination::kNoPath:
      return "no_path";
    case PlanTermination::kExpansionLimit:
      return "expansion_limit";
  }
  return "unknown";
}

void PlannerOptions::Validate() const {
  TN_OPTIONS_SCOPE("PlannerOptions");
  TN_CHECK_OPTION_IN(coarse_cell_factor, 1.0, 4.0);
  TN_CHECK_OPTION(coarse_blocked_fraction > 0 && coarse_blocked_fraction <= 1,
                  coarse_blocked_fraction, "must be in (0, 1]");
  TN_CHECK_OPTION(corridor_margin_cells >= -1, corridor_margin_cells, "must be >= 0, or -1");
  TN_CHECK_OPTION(num_headings >= 4 && num_headings <= 64 && num_headings % 4 == 0, num_headings,
                  "must be a multiple of 4 in [4, 64]");
  TN_CHECK_OPTION_GE(step_m, 0);
  TN_CHECK_OPTION(max_rotation_bins >= 1 && max_rotation_bins <= num_headings / 2,
                  max_rotation_bins, "must be in [1, num_headings / 2]");
  TN_CHECK_OPTION_GE(reverse_factor, 1);
  TN_CHECK_OPTION_GE(safety_margin_m, 0);
  TN_CHECK_OPTION_GE(tipover_weight, 0);
  TN_CHECK_OPTION_GE(energy_weight, 0);
  TN_CHECK_OPTION(turn_m_per_rad >= 0 || turn_m_per_rad == -1, turn_m_per_rad,
                  "must be >= 0, or -1");
  TN_CHECK_OPTION_GE(tether_weight, 0);
  TN_CHECK_OPTION(tipover_limit_fraction > 0 && tipover_limit_fraction <= 1, tipover_limit_fraction,
                  "must be in (0, 1]");
  TN_CHECK_OPTION(tether_max_length_m > 0 || tether_max_length_m == -1, tether_max_length_m,
                  "must be > 0 [m], or -1 for the rover's");
  TN_CHECK(lander_xy_m.allFinite(), InvalidArgument, "PlannerOptions.lander_xy_m: must be finite");
  TN_CHECK_OPTION(max_expansions > 0, max_expansions, "must be > 0");
}

namespace {

// Stage 2 over one window of the map: states (cell, heading bin).
class PoseSearch {
 public:
  PoseSearch(const ElevationGrid& dem, const TravelCostMap& map, const RoverModel& rover,
             const PlannerOptions& o, const Image<uint8_t>& corridor, double tether_max_m)
      : dem_(dem), map_(map), rover_(rover), o_(o), corridor_(corridor), tether_max_(tether_max_m) {
    const double post = map.posting_m;
    step_cells_ = o.step_m > 0
                      ? std::max(1, static_cast<int>(std::lround(o.step_m / post)))
                      : std::max(2, static_cast<int>(std::lround(0.5 * rover.length_m / post)));
    nh_ = o.num_headings;
    for (int k = 0; k < nh_; ++k) {
      const double th = 2 * M_PI * k / nh_;
      const int vx = static_cast<int>(std::lround(step_cells_ * std::sin(th)));
      const int vy = static_cast<int>(std::lround(step_cells_ * std::cos(th)));  // north
      vec_.emplace_back(vx, vy);
      heading_.push_back(WrapAngle(std::atan2(vx, vy)));
    }
    turn_m_ = o.turn_m_per_rad >= 0 ? o.turn_m_per_rad : 0.5 * rover.track_m;
    // Evaluation points on the footprint grown by the safety margin, no farther apart than a
    // quarter of the smaller side and no closer than a map cell (finer adds nothing).
    const double len = rover.length_m + 2 * o.safety_margin_m;
    const double wid = rover.width_m + 2 * o.safety_margin_m;
    const double spacing = std::max(post, 0.25 * std::min(rover.length_m, rover.width_m));
    const int nx = std::max(2, static_cast<int>(std::ceil(len / spacing))) + 1;
    const int ny = std::max(2, static_cast<int>(std::ceil(wid / spacing))) + 1;
    for (int i = 0; i < nx; ++i) {
      for (int j = 0; j < ny; ++j) {
        points_.emplace_back(-0.5 * len + len * i / (nx - 1), -0.5 * wid + wid * j / (ny - 1));
      }
    }
    // Window: the corridor's bounding box, grown by one step so moves may leave and be rejected.
    int x0 = map.width(), y0 = map.height(), x1 = -1, y1 = -1;
    for (int y = 0; y < map.height(); ++y) {
      for (int x = 0; x < map.width(); ++x) {
        if (!corridor(x, y)) continue;
        x0 = std::min(x0, x), x1 = std::max(x1, x);
        y0 = std::min(y0, y), y1 = std::max(y1, y);
      }
    }
    wx0_ = x0, wy0_ = y0;
    ww_ = std::max(0, x1 - x0 + 1), wh_ = std::max(0, y1 - y0 + 1);
    n_ = static_cast<size_t>(ww_) * wh_ * nh_;
    cmin_ = kInf;
    for (int y = 0; y < map.height(); ++y) {
      for (int x = 0; x < map.width(); ++x) {
        if (!map.impassable(x, y)) cmin_ = std::min(cmin_, static_cast<double>(map.cost(x, y)));
      }
    }
    // Belly samples for the clearance test (as EvaluateDrive's, coarser): the footprint every
    // eighth of its smaller side, no finer than a map cell.
    const double belly = std::max(post, 0.125 * std::min(rover.length_m, rover.width_m));
    const int bx = std::max(2, static_cast<int>(std::ceil(rover.length_m / belly))) + 1;
    const int by = std::max(2, static_cast<int>(std::ceil(rover.width_m / belly))) + 1;
    for (int i = 0; i < bx; ++i) {
      for (int j = 0; j < by; ++j) {
        belly_.emplace_back(-0.5 * rover.length_m + rover.length_m * i / (bx - 1),
                            -0.5 * rover.width_m + rover.width_m * j / (by - 1));
      }
    }
    chassis_ = rover.Chassis();
    height_fn_ = [this](double x, double y) { return dem_.HeightAt(x, y); };
  }

  int step_cells() const { return step_cells_; }
  // Mean cost at the evaluation points of the rover at (x, y, heading); inf when a point is off
  // the map or on an obstacle. The footprint-scale limits (slope, roughness) are the centre's,
  // judged on the centre line (TravelCostMap::obstacle says why the points are not held to them).
  double FootprintCost(double x, double y, double heading) const {
    const double s = std::sin(heading), c = std::cos(heading);
    double sum = 0;
    for (const Eigen::Vector2d& p : points_) {
      // Rover frame x forward (heading), y left.
      const double px = x + p.x() * s - p.y() * c;
      const double py = y + p.x() * c + p.y() * s;
      const int cx = static_cast<int>(std::lround(map_.Col(px)));
      const int cy = static_cast<int>(std::lround(map_.Row(py)));
      if (cx < 0 || cy < 0 || cx >= map_.width() || cy >= map_.height()) return kInf;
      if (map_.obstacle(cx, cy)) return kInf;
      sum += map_.point_cost(cx, cy);
    }
    return sum / points_.size();
  }

  PlanResult Run(const RoverPose2d& start, const RoverPose2d& goal, double tether0_m) {
    PlanResult res;
    g_.assign(n_ + 2, kInf);
    len_.assign(n_ + 2, 0.0f);
    parent_.assign(n_ + 2, kNone);
    closed_.assign(n_ + 2, 0);
    fp_.assign(n_, std::numeric_limits<float>::quiet_NaN());
    tip_.assign(n_, std::numeric_limits<float>::quiet_NaN());
    start_ = start;
    goal_ = goal;
    const size_t s_id = n_, t_id = n_ + 1;
    g_[s_id] = 0;
    len_[s_id] = static_cast<float>(tether0_m);
    using Entry = std::pair<double, size_t>;
    std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> open;
    open.emplace(Heuristic(start.x_m, start.y_m), s_id);
    size_t expanded = 0;
    bool found = false, limit = false;
    while (!open.empty()) {
      const auto [f, u] = open.top();
      open.pop();
      if (closed_[u]) continue;
      closed_[u] = 1;
      if (u == t_id) {
        found = true;
        break;
      }
      if (++expanded > o_.max_expansions) {
        limit = true;
        break;
      }
      double ux, uy, uh;
      int ucx, ucy;
      if (u == s_id) {
        ux = start.x_m, uy = start.y_m, uh = start.heading_rad;
        ucx = static_cast<int>(std::lround(map_.Col(ux))),
        ucy = static_cast<int>(std::lround(map_.Row(uy)));
      } else {
        int bin;
        Decode(u, &ucx, &ucy, &bin);
        ux = map_.X(ucx), uy = map_.Y(ucy), uh = heading_[bin];
      }
      // Snap to the goal when it is within reach of one straight move.
      const double dgoal = std::hypot(goal.x_m - ux, goal.y_m - uy);
      if (dgoal <= 1.5 * step_cells_ * map_.posting_m) {
        for (int rev = 0; rev < 2; ++rev) {
          double cost = 0;
          PathCost pc;
          if (!SnapMove(ux, uy, uh, rev == 1, len_[u], &cost, &pc)) continue;
          if (g_[u] + cost < g_[t_id]) {
            g_[t_id] = g_[u] + cost;
            parent_[t_id] = u;
            goal_reverse_ = rev == 1;
            len_[t_id] = len_[u] + static_cast<float>(dgoal);
            open.emplace(g_[t_id], t_id);
          }
        }
      }
      for (int b = 0; b < nh_; ++b) {
        const double rot = AngleDiff(heading_[b], uh);
        const double bin_w = 2 * M_PI / nh_;
        const int max_bins = rover_.turn_in_place ? o_.max_rotation_bins : 1;
        if (std::abs(rot) > (max_bins + 0.5) * bin_w) continue;
        for (int rev = 0; rev < 2; ++rev) {
          const int sign = rev ? -1 : 1;
          const int vcx = ucx + sign * vec_[b].x(), vcy = ucy - sign * vec_[b].y();
          if (!InWindow(vcx, vcy)) continue;
          const size_t v = Encode(vcx, vcy, b);
          if (closed_[v]) continue;
          double cost = 0;
          double dist = 0;
          if (!LatticeMove(u == s_id, ux, uy, uh, ucx, ucy, b, rev == 1, v, &cost, &dist)) continue;
          const float len = len_[u] + static_cast<float>(dist);
          // The tether needed: paid out so far plus at least the straight line to the goal.
          if (len + std::hypot(goal.x_m - map_.X(vcx), goal.y_m - map_.Y(vcy)) > tether_max_) {
            continue;
          }
          if (g_[u] + cost < g_[v]) {
            g_[v] = g_[u] + cost;
            len_[v] = len;
            parent_[v] = u;
            open.emplace(g_[v] + Heuristic(map_.X(vcx), map_.Y(vcy)), v);
          }
        }
      }
    }
    res.stats.stage2_expanded = expanded;
    if (!found) {
      res.termination = limit ? PlanTermination::kExpansionLimit : PlanTermination::kNoPath;
      res.reason =
          limit ? "stage 2 gave up after " + std::to_string(o_.max_expansions) + " expansions"
                : "no sequence of rover poses reaches the goal inside the search area";
      return res;
    }
    Reconstruct(&res);
    return res;
  }

 private:
  static constexpr size_t kNone = std::numeric_limits<size_t>::max();

  bool InWindow(int cx, int cy) const {
    return cx >= wx0_ && cy >= wy0_ && cx < wx0_ + ww_ && cy < wy0_ + wh_;
  }
  size_t Encode(int cx, int cy, int bin) const {
    return (static_cast<size_t>(cy - wy0_) * ww_ + (cx - wx0_)) * nh_ + bin;
  }
  void Decode(size_t id, int* cx, int* cy, int* bin) const {
    *bin = static_cast<int>(id % nh_);
    const size_t cell = id / nh_;
    *cx = static_cast<int>(cell % ww_) + wx0_;
    *cy = static_cast<int>(cell / ww_) + wy0_;
  }
  double Heuristic(double x, double y) const {
    // Every metre costs at least the cheapest cell, the rolling resistance and the tether.
    const double per_m = cmin_ + o_.energy_weight * rover_.rolling_resistance + o_.tether_weight;
    return per_m * std::hypot(goal_.x_m - x, goal_.y_m - y);
  }

  // max(|roll| / roll limit, |pitch| / pitch limit) of the settled rover; inf when it cannot stand
  // or the terrain rises above the clearance under its belly (EvaluateDrive's collision).
  double TipRatio(double x, double y, double heading) const {
    const auto r = terrain::SettleOnContactPlane(
        height_fn_, x, y, Eigen::Vector2d(std::sin(heading), std::cos(heading)), chassis_);
    if (!r.success) return kInf;
    const Eigen::Matrix3d rot = r.site_from_rover.rotation().toRotationMatrix();
    for (const Eigen::Vector2d& b : belly_) {
      const Eigen::Vector3d p = r.site_from_rover * Eigen::Vector3d(b.x(), b.y(), 0);
      const double hz = dem_.HeightAt(p.x(), p.y());
      if (!std::isfinite(hz)) continue;
      // The DEM's height one sigma (its own sigma band, when it has one) higher: a belly that
      // clears the DEM by less than the DEM's error may touch the ground. (The cost map's range
      // error from the mast is a cost, a model of what the band does not give, not a margin.)
      double sigma = 0;
      if (!dem_.sigma_m.empty()) {
        const int cx =
            std::clamp(static_cast<int>(std::lround(dem_.Col(p.x()))), 0, dem_.width() - 1);
        const int cy =
            std::clamp(static_cast<int>(std::lround(dem_.Row(p.y()))), 0, dem_.height() - 1);
        sigma = dem_.sigma_m(cx, cy);
        if (!std::isfinite(sigma)) sigma = 0;
      }
      const double rise = hz + sigma - p.z();
      if (rise * rot(2, 2) > rover_.clearance_m) return kInf;
    }
    const double pitch = std::asin(std::clamp(rot(2, 0), -1.0, 1.0));
    const double roll = std::asin(std::clamp(rot(2, 1), -1.0, 1.0));
    return std::max(std::abs(roll) / rover_.RollLimitRad(),
                    std::abs(pitch) / rover_.PitchLimitRad());
  }
  bool PoseOk(double fp, double tip) const {
    return std::isfinite(fp) && tip <= o_.tipover_limit_fraction;
  }
  // Cached footprint cost and tip ratio of a lattice state.
  void StateEval(int cx, int cy, int bin, double* fp, double* tip) {
    const size_t id = Encode(cx, cy, bin);
    if (std::isnan(fp_[id])) {
      const double f = FootprintCost(map_.X(cx), map_.Y(cy), heading_[bin]);
      fp_[id] = static_cast<float>(f);
      tip_[id] = std::isfinite(f)
                     ? static_cast<float>(TipRatio(map_.X(cx), map_.Y(cy), heading_[bin]))
                     : std::numeric_limits<float>::infinity();
    }
    *fp = fp_[id];
    *tip = tip_[id];
  }
  // The centre line from (x0, y0) to (x1, y1), sampled every half cell, stays on passable cells
  // of the corridor.
  bool CentreLineOk(double x0, double y0, double x1, double y1) const {
    const double d = std::hypot(x1 - x0, y1 - y0);
    const int n = std::max(1, static_cast<int>(std::ceil(2 * d / map_.posting_m)));
    for (int i = 0; i <= n; ++i) {
      const double t = static_cast<double>(i) / n;
      const int cx = static_cast<int>(std::lround(map_.Col(x0 + t * (x1 - x0))));
      const int cy = static_cast<int>(std::lround(map_.Row(y0 + t * (y1 - y0))));
      if (cx < 0 || cy < 0 || cx >= map_.width() || cy >= map_.height()) return false;
      if (map_.impassable(cx, cy) || !corridor_(cx, cy)) return false;
    }
    return true;
  }
  // A rotation in place from h0 to h1 at (x, y): the intermediate headings, a bin apart, stand.
  bool RotationOk(double x, double y, double h0, double h1) const {
    const double rot = AngleDiff(h1, h0);
    const int n = static_cast<int>(std::ceil(std::abs(rot) / (2 * M_PI / nh_) - 1e-9));
    for (int i = 1; i < n; ++i) {
      const double h = h0 + rot * i / n;
      if (!PoseOk(FootprintCost(x, y, h), TipRatio(x, y, h))) return false;
    }
    return true;
  }
  // Cost of: rotate from h0 to the drive heading, translate (x0,y0) -> (x1,y1); end pose cost
  // end_fp, end tip end_tip. Adds to *pc.
  bool TranslationCost(double x0, double y0, double h_rover, double x1, double y1, bool reverse,
                       double end_fp, double end_tip, double rot, PathCost* pc,
                       double* dist) const {
    const double d = std::hypot(x1 - x0, y1 - y0);
    *dist = d;
    if (!CentreLineOk(x0, y0, x1, y1)) return false;
    double terrain_cost = 0;
    if (d > 0) {
      const double mid_fp = FootprintCost(0.5 * (x0 + x1), 0.5 * (y0 + y1), h_rover);
      if (!std::isfinite(mid_fp)) return false;
      terrain_cost = d * 0.5 * (mid_fp + end_fp);
    }
    const double z0 = dem_.HeightAt(x0, y0), z1 = dem_.HeightAt(x1, y1);
    const double climb = std::isfinite(z0) && std::isfinite(z1) ? std::max(0.0, z1 - z0) : 0.0;
    pc->terrain += terrain_cost;
    pc->reverse += reverse ? (o_.reverse_factor - 1) * terrain_cost : 0.0;
    pc->tipover += o_.tipover_weight * d * end_tip * end_tip;
    pc->energy +=
        o_.energy_weight * (rover_.rolling_resistance * d + climb + turn_m_ * std::abs(rot));
    pc->tether += o_.tether_weight * d;
    return true;
  }
  bool LatticeMove(bool from_start, double ux, double uy, double uh, int ucx, int ucy, int b,
                   bool reverse, size_t /*v*/, double* cost, double* dist) {
    const int sign = reverse ? -1 : 1;
    const int vcx = ucx + sign * vec_[b].x(), vcy = ucy - sign * vec_[b].y();
    double end_fp, end_tip;
    StateEval(vcx, vcy, b, &end_fp, &end_tip);
    if (!PoseOk(end_fp, end_tip)) return false;
    const double x1 = map_.X(vcx), y1 = map_.Y(vcy);
    double h_rover = heading_[b];
    if (from_start) {  // off the cell centre: drive along the actual displacement
      if (std::hypot(x1 - ux, y1 - uy) > 0) {
        h_rover = WrapAngle(std::atan2(x1 - ux, y1 - uy) + (reverse ? M_PI : 0));
      }
    }
    const double rot = AngleDiff(h_rover, uh);
    if (from_start) {
      if (!RotationOk(ux, uy, uh, h_rover)) return false;
    } else {  // the intermediate headings of a lattice rotation are bins: cached
      const int a = static_cast<int>(std::lround(WrapAngle(uh) / (2 * M_PI / nh_))) % nh_;
      const int steps = static_cast<int>(std::lround(rot / (2 * M_PI / nh_)));
      for (int i = 1; i < std::abs(steps); ++i) {
        const int bin = ((a + (steps > 0 ? i : -i)) % nh_ + nh_) % nh_;
        double fp, tip;
        StateEval(ucx, ucy, bin, &fp, &tip);
        if (!PoseOk(fp, tip)) return false;
      }
    }
    PathCost pc;
    if (!TranslationCost(ux, uy, h_rover, x1, y1, reverse, end_fp, end_tip, rot, &pc, dist)) {
      return false;
    }
    *cost = pc.Total();
    return true;
  }
  bool SnapMove(double ux, double uy, double uh, bool reverse, float len_so_far, double* cost,
                PathCost* pc) const {
    const double d = std::hypot(goal_.x_m - ux, goal_.y_m - uy);
    double h_rover = uh;
    if (d > 0)
      h_rover = WrapAngle(std::atan2(goal_.x_m - ux, goal_.y_m - uy) + (reverse ? M_PI : 0));
    else if (reverse)
      return false;
    const double bin_w = 2 * M_PI / nh_;
    if (!rover_.turn_in_place && (std::abs(AngleDiff(h_rover, uh)) > 1.5 * bin_w ||
                                  std::abs(AngleDiff(goal_.heading_rad, h_rover)) > 1.5 * bin_w)) {
      return false;
    }
    if (len_so_far + d > tether_max_) return false;
    const double end_fp = FootprintCost(goal_.x_m, goal_.y_m, h_rover);
    const double end_tip = std::isfinite(end_fp) ? TipRatio(goal_.x_m, goal_.y_m, h_rover) : kInf;
    if (!PoseOk(end_fp, end_tip)) return false;
    if (!RotationOk(ux, uy, uh, h_rover) ||
        !RotationOk(goal_.x_m, goal_.y_m, h_rover, goal_.heading_rad)) {
      return false;
    }
    const double goal_fp = FootprintCost(goal_.x_m, goal_.y_m, goal_.heading_rad);
    if (!PoseOk(goal_fp, TipRatio(goal_.x_m, goal_.y_m, goal_.heading_rad))) return false;
    double dist = 0;
    if (!TranslationCost(ux, uy, h_rover, goal_.x_m, goal_.y_m, reverse, end_fp, end_tip,
                         AngleDiff(h_rover, uh), pc, &dist)) {
      return false;
    }
    pc->energy += o_.energy_weight * turn_m_ * std::abs(AngleDiff(goal_.heading_rad, h_rover));
    *cost = pc->Total();
    return true;
  }

  // Walks the parents back and lays out the poses and the cost by term.
  void Reconstruct(PlanResult* res) {
    const size_t s_id = n_, t_id = n_ + 1;
    std::vector<size_t> chain;
    for (size_t v = parent_[t_id]; v != kNone; v = parent_[v]) {
      chain.push_back(v);
      if (v == s_id) break;
    }
    std::reverse(chain.begin(), chain.end());
    std::vector<RoverPose2d> poses{start_};
    std::vector<bool> rev_flags;
    PathCost total;
    auto push = [&](double x, double y, double h, bool rev) {
      const RoverPose2d& last = poses.back();
      if (last.x_m == x && last.y_m == y && std::abs(AngleDiff(h, last.heading_rad)) < 1e-12)
        return;
      poses.push_back({x, y, WrapAngle(h)});
      rev_flags.push_back(rev);
    };
    for (size_t i = 1; i < chain.size(); ++i) {
      const size_t u = chain[i - 1], v = chain[i];
      int vcx, vcy, b;
      Decode(v, &vcx, &vcy, &b);
      const double x1 = map_.X(vcx), y1 = map_.Y(vcy);
      const RoverPose2d from = poses.back();
      const double dx = x1 - from.x_m, dy = y1 - from.y_m;
      const double fwd = dx * std::sin(heading_[b]) + dy * std::cos(heading_[b]);
      const bool reverse = fwd < 0;
      double h_rover = heading_[b];
      if (u == s_id && std::hypot(dx, dy) > 0) {
        h_rover = WrapAngle(std::atan2(dx, dy) + (reverse ? M_PI : 0));
      }
      double end_fp, end_tip, dist;
      StateEval(vcx, vcy, b, &end_fp, &end_tip);
      TranslationCost(from.x_m, from.y_m, h_rover, x1, y1, reverse, end_fp, end_tip,
                      AngleDiff(h_rover, from.heading_rad), &total, &dist);
      push(from.x_m, from.y_m, h_rover, reverse);
      push(x1, y1, h_rover, reverse);
      push(x1, y1, heading_[b], false);
    }
    {  // the snap to the goal
      const RoverPose2d from = poses.back();
      double cost = 0;
      SnapMove(from.x_m, from.y_m, from.heading_rad, goal_reverse_, 0, &cost, &total);
      const double d = std::hypot(goal_.x_m - from.x_m, goal_.y_m - from.y_m);
      double h_rover = from.heading_rad;
      if (d > 0) {
        h_rover = WrapAngle(std::atan2(goal_.x_m - from.x_m, goal_.y_m - from.y_m) +
                            (goal_reverse_ ? M_PI : 0));
      }
      push(from.x_m, from.y_m, h_rover, goal_reverse_);
      push(goal_.x_m, goal_.y_m, h_rover, goal_reverse_);
      push(goal_.x_m, goal_.y_m, goal_.heading_rad, false);
    }
    res->poses = std::move(poses);
    res->reverse = std::move(rev_flags);
    res->cost = total;
    res->length_m = 0;
    for (size_t i = 1; i < res->poses.size(); ++i) {
      res->length_m += std::hypot(res->poses[i].x_m - res->poses[i - 1].x_m,
                                  res->poses[i].y_m - res->poses[i - 1].y_m);
    }
    res->success = true;
    res->termination = PlanTermination::kSuccess;
  }

  const ElevationGrid& dem_;
  const TravelCostMap& map_;
  const RoverModel& rover_;
  const PlannerOptions& o_;
  const Image<uint8_t>& corridor_;
  double tether_max_;
  int step_cells_ = 2, nh_ = 16;
  std::vector<Eigen::Vector2i> vec_;
  std::vector<double> heading_;
  std::vector<Eigen::Vector2d> points_, belly_;
  double turn_m_ = 0, cmin_ = 1;
  int wx0_ = 0, wy0_ = 0, ww_ = 0, wh_ = 0;
  size_t n_ = 0;
  terrain::ChassisGeometry chassis_;
  terrain::HeightFunction height_fn_;
  std::vector<double> g_;
  std::vector<float> len_, fp_, tip_;
  std::vector<size_t> parent_;
  std::vector<uint8_t> closed_;
  RoverPose2d start_, goal_;
  bool goal_reverse_ = false;
};

// Stage 1 grid: block means of the map, blocked where most of a block is impassable.
void CoarseGrid(const TravelCostMap& map, int k, double blocked_fraction, Image<float>* cost,
                Image<uint8_t>* blocked) {
  const int cw = (map.width() + k - 1) / k, ch = (map.height() + k - 1) / k;
  *cost = Image<float>(cw, ch, 1, 0.0f);
  *blocked = Image<uint8_t>(cw, ch, 1, 0);
  for (int cy = 0; cy < ch; ++cy) {
    for (int cx = 0; cx < cw; ++cx) {
      double sum = 0;
      int n = 0, n_blocked = 0;
      for (int y = cy * k; y < std::min(map.height(), (cy + 1) * k); ++y) {
        for (int x = cx * k; x < std::min(map.width(), (cx + 1) * k); ++x) {
          if (map.impassable(x, y)) {
            ++n_blocked;
          } else {
            sum += map.cost(x, y);
            ++n;
          }
        }
      }
      const bool b = n == 0 || n_blocked > blocked_fraction * (n + n_blocked);
      (*blocked)(cx, cy) = b ? 1 : 0;
      (*cost)(cx, cy) = n > 0 ? static_cast<float>(sum / n) : 1.0f;
    }
  }
}

}  // namespace

PlanResult PlanPath(const ElevationGrid& dem, const TravelCostMap& map, const RoverModel& rover,
                    const RoverPose2d& start, const RoverPose2d& goal,
                    const PlannerOptions& options) {
  options.Validate();
  rover.Validate();
  TN_CHECK(dem.width() == map.width() && dem.height() == map.height(), InvalidArgument,
           "PlanPath: DEM " << dem.width() << "x" << dem.height() << " and cost map " << map.width()
                            << "x" << map.height() << " differ");
  for (const auto* p : {&start, &goal}) {
    const char* name = p == &start ? "start" : "goal";
    TN_CHECK(std::isfinite(p->x_m) && std::isfinite(p->y_m), InvalidArgument,
             name << " (" << p->x_m << ", " << p->y_m << "): position must be finite");
    TN_CHECK(std::isfinite(p->heading_rad), InvalidArgument,
             name << " heading=" << p->heading_rad << ": must be finite (not NaN)");
    TN_CHECK(dem.Contains(p->x_m, p->y_m), InvalidArgument,
             name << " (" << p->x_m << ", " << p->y_m << ") m is outside the map [" << dem.X(0)
                  << ", " << dem.X(dem.width() - 1) << "] x [" << dem.Y(dem.height() - 1) << ", "
                  << dem.Y(0) << "]");
  }
  PlanResult res;
  const double tether_max =
      options.tether_max_length_m > 0
          ? options.tether_max_length_m
          : (rover.tether_max_length_m > 0 ? rover.tether_max_length_m : kInf);
  const auto cell_of = [&](const RoverPose2d& p) {
    return Eigen::Vector2i(static_cast<int>(std::lround(map.Col(p.x_m))),
                           static_cast<int>(std::lround(map.Row(p.y_m))));
  };
  const Eigen::Vector2i sc = cell_of(start), gc = cell_of(goal);
  if (map.impassable(sc.x(), sc.y())) {
    res.termination = PlanTermination::kStartImpassable;
    res.reason =
        "the start is on an impassable cell (over a slope, step or roughness limit, or unseen)";
    return res;
  }
  if (map.impassable(gc.x(), gc.y())) {
    res.termination = PlanTermination::kGoalImpassable;
    res.reason =
        "the goal is on an impassable cell (over a slope, step or roughness limit, or unseen)";
    return res;
  }
  const double tether0 =
      std::hypot(start.x_m - options.lander_xy_m.x(), start.y_m - options.lander_xy_m.y());
  const double straight = std::hypot(goal.x_m - start.x_m, goal.y_m - start.y_m);
  if (tether0 + straight > tether_max) {
    res.termination = PlanTermination::kTetherTooShort;
    res.reason = "the tether (" + std::to_string(tether_max) + " m) is shorter than the " +
                 std::to_string(tether0 + straight) +
                 " m it needs at least (lander to start, then straight to the goal)";
    return res;
  }
  PlanStats stats;
  Image<uint8_t> corridor(map.width(), map.height(), 1, 1);
  std::vector<Eigen::Vector2i> coarse_path;
  int k = 1;
  int margin = options.corridor_margin_cells >= 0
                   ? options.corridor_margin_cells
                   : (options.connectivity == Connectivity::k8 ? 1 : 2);
  Image<float> ccost;
  Image<uint8_t> cblocked;
  if (!options.single_stage) {
    const auto t0 = std::chrono::steady_clock::now();
    k = std::max(
        1, static_cast<int>(std::ceil(options.coarse_cell_factor *
                                          std::max(rover.length_m, rover.width_m) / map.posting_m -
                                      1e-9)));
    CoarseGrid(map, k, options.coarse_blocked_fraction, &ccost, &cblocked);
    const Eigen::Vector2i csc(sc.x() / k, sc.y() / k), cgc(gc.x() / k, gc.y() / k);
    // The start and goal cells are passable on the map, so their blocks are kept open.
    cblocked(csc.x(), csc.y()) = 0;
    cblocked(cgc.x(), cgc.y()) = 0;
    internal::GridAStar astar;
    internal::GridPathResult g = astar.Search(ccost, cblocked, csc, cgc, options.connectivity);
    if (!g.success) {
      // The blocked share is a guess at what the rover cannot cross; before saying there is no
      // corridor, block only the blocks without a passable cell. That grid is a relaxation of
      // stage 2 (the rover's centre moves between neighbouring passable cells, so it crosses
      // between neighbouring blocks that hold one), so its failure means there is no path.
      CoarseGrid(map, k, 1.0, &ccost, &cblocked);  // blocked: no passable cell at all
      cblocked(csc.x(), csc.y()) = 0;
      cblocked(cgc.x(), cgc.y()) = 0;
      const size_t first = g.expanded;
      g = astar.Search(ccost, cblocked, csc, cgc, options.connectivity);
      g.expanded += first;
    }
    stats.stage1_ms = Ms(t0);
    stats.stage1_expanded = g.expanded;
    stats.coarse_width = ccost.width();
    stats.coarse_height = ccost.height();
    stats.coarse_cell_cells = k;
    if (!g.success) {
      res.termination = PlanTermination::kNoCorridor;
      res.reason = "stage 1 found no corridor on the reduced grid (" +
                   std::to_string(ccost.width()) + "x" + std::to_string(ccost.height()) +
                   " cells of " + std::to_string(k * map.posting_m) + " m)";
      res.stats = stats;
      return res;
    }
    stats.stage1_cost = g.cost * k * map.posting_m;
    coarse_path = g.cells;
  }
  // Stage 2 inside the corridor; when it finds no path there, the margin doubles until it does
  // or the corridor holds every block (the single-stage search: a path there is found). A stage-1
  // path may cross a thin wall that leaves its blocks open, far from the only gap (the 1 km dom1
  // surface model's streets); one widening is not enough then.
  const int whole = std::max(ccost.width(), ccost.height());
  for (;;) {
    if (!options.single_stage) {
      Image<uint8_t> cmask(ccost.width(), ccost.height(), 1, 0);
      for (const Eigen::Vector2i& c : coarse_path) {
        for (int y = std::max(0, c.y() - margin); y <= std::min(ccost.height() - 1, c.y() + margin);
             ++y) {
          for (int x = std::max(0, c.x() - margin);
               x <= std::min(ccost.width() - 1, c.x() + margin); ++x) {
            cmask(x, y) = 1;
          }
        }
      }
      for (int y = 0; y < map.height(); ++y) {
        for (int x = 0; x < map.width(); ++x) corridor(x, y) = cmask(x / k, y / k);
      }
    }
    stats.corridor_cells = 0;
    for (int y = 0; y < map.height(); ++y) {
      for (int x = 0; x < map.width(); ++x) stats.corridor_cells += corridor(x, y);
    }
    stats.corridor_margin_used = margin;
    const auto t0 = std::chrono::steady_clock::now();
    PoseSearch search(dem, map, rover, options, corridor, tether_max);
    PlanResult r = search.Run(start, goal, tether0);
    stats.stage2_ms += Ms(t0);
    stats.stage2_expanded += r.stats.stage2_expanded;
    if (r.success || options.single_stage || r.termination == PlanTermination::kExpansionLimit ||
        margin >= whole) {
      res = std::move(r);
      break;
    }
    margin = std::min(whole, std::max(1, 2 * margin));
  }
  res.stats = stats;
  res.corridor = std::move(corridor);
  res.coarse_path = std::move(coarse_path);
  if (res.success) {
    res.tether_m = tether0 + res.length_m;
  }
  return res;
}

}  // namespace terranav::plan
