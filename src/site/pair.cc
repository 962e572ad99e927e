// RayCastPair: the checks every consumer of a pair (ray casting, gridding) makes before work.
#include <cmath>

#include "terranav/core/error.h"
#include "terranav/site/raycast.h"

namespace terranav::site {

void RayCastPair::Validate(const std::string& name) const {
  const stereo::RectifiedRig& r = rig;
  TN_CHECK(r.width > 0 && r.height > 0, InvalidArgument,
           name << ".rig: size " << r.width << "x" << r.height << " must be positive");
  TN_CHECK(std::isfinite(r.f_px) && r.f_px > 0, InvalidArgument,
           name << ".rig.f_px=" << r.f_px << ": must be finite and > 0");
  TN_CHECK(std::isfinite(r.baseline_m) && r.baseline_m > 0, InvalidArgument,
           name << ".rig.baseline_m=" << r.baseline_m << ": must be finite and > 0");
  TN_CHECK(std::isfinite(r.cx_left_px) && std::isfinite(r.cx_right_px) && std::isfinite(r.cy_px),
           InvalidArgument, name << ".rig: principal point must be finite");
  const Eigen::Matrix3d rot = site_from_rect_left.RotationMatrix();
  TN_CHECK((rot.transpose() * rot - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
               std::abs(rot.determinant() - 1) < 1e-6 &&
               site_from_rect_left.translation().allFinite(),
           InvalidArgument, name << ".site_from_rect_left: not a finite rigid transform");
  TN_CHECK(disparity_left_px.width() == r.width && disparity_left_px.height() == r.height &&
               disparity_left_px.channels() == 1,
           InvalidArgument,
           name << ".disparity_left_px: " << disparity_left_px.width() << "x"
                << disparity_left_px.height() << "x" << disparity_left_px.channels()
                << ", the rig needs " << r.width << "x" << r.height << "x1");
  TN_CHECK(disparity_right_px.empty() ||
               (disparity_right_px.width() == r.width && disparity_right_px.height() == r.height &&
                disparity_right_px.channels() == 1),
           InvalidArgument,
           name << ".disparity_right_px: " << disparity_right_px.width() << "x"
                << disparity_right_px.height() << "x" << disparity_right_px.channels()
                << ", the rig needs " << r.width << "x" << r.height << "x1 (or empty)");
}

}  // namespace terranav::site
