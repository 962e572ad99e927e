// Analytic test scenes for the DEM methods: a tilted plane with box and hemisphere "rocks",
// rendered exactly into rectified disparity maps by intersecting each pixel's ray with the
// surfaces (d = f B / Z + cx_left - cx_right, the convention of terranav/stereo/rectify.h), with
// the true height field and the true visibility of each surface point from each camera.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "terranav/core/transform.h"
#include "terranav/site/raycast.h"

namespace terranav::testing {

struct AnalyticRock {
  enum class Kind { kHemisphere, kBox };
  Kind kind = Kind::kHemisphere;
  double x_m = 0, y_m = 0;
  double radius_m = 0.2;  // hemisphere radius, or the box's half width
  double height_m = 0.2;  // box: top above the plane at its centre (hemisphere: radius_m)
};

struct AnalyticScene {
  double slope_x = 0, slope_y = 0, z0_m = 0;  // plane z = slope_x x + slope_y y + z0_m
  std::vector<AnalyticRock> rocks;

  double PlaneZ(double x_m, double y_m) const { return slope_x * x_m + slope_y * y_m + z0_m; }
  // The height field's top surface at (x, y).
  double Height(double x_m, double y_m) const;
  // Distance along the unit ray to its first hit (> 1e-9 m), +inf when it hits nothing; face:
  // the surface hit (-1 sky, 0 the plane, 1 + 8 i a hemisphere, 1 + 8 i + 1 + k face k of box i,
  // k in -x, +x, -y, +y, bottom, top).
  double Intersect(const Eigen::Vector3d& origin_m, const Eigen::Vector3d& dir,
                   int* face = nullptr) const;
  // The face of the top surface at (x, y), in Intersect's numbering.
  int FaceAt(double x_m, double y_m) const;
  // True when the straight segment from the camera centre to the surface point at (x, y) meets no
  // surface before it (within 1e-6 m).
  bool Visible(const Eigen::Vector3d& camera_m, double x_m, double y_m) const;
};

// A rectified rig of width x height px with focal length f_px, centred principal point (cx_left
// == cx_right) and the baseline.
// The grid whose cell (0, 0) is centred at (x0_m, y0_m), of posting_m and w x h cells.
terrain::DemGrid MakeGrid(double x0_m, double y0_m, double posting_m, int w, int h);

stereo::RectifiedRig MakeRectifiedRig(int width, int height, double f_px, double baseline_m);

// The pair's exact left and right disparity maps (sky: 0, the d = f B / Z of infinite depth;
// with_right false leaves the right map empty).
site::RayCastPair RenderAnalyticPair(const AnalyticScene& scene, const stereo::RectifiedRig& rig,
                                     const Rigid3d& site_from_rect_left, bool with_right = true);

// Per pixel of the left (right: false) rectified view, the face its ray hits (Intersect).
Image<int> RenderFaces(const AnalyticScene& scene, const site::RayCastPair& pair, bool left);

// The site positions of the pair's two camera centres.
Eigen::Vector3d LeftCentre(const site::RayCastPair& pair);
Eigen::Vector3d RightCentre(const site::RayCastPair& pair);

}  // namespace terranav::testing
