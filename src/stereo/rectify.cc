// Rectification through OpenCV (Bouguet's algorithm in cv::stereoRectify), rectified-rig JSON.
#include "terranav/stereo/rectify.h"

#include <Eigen/Geometry>
#include <array>
#include <cmath>
#include <nlohmann/json.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgproc.hpp>

#include "terranav/core/error.h"
#include "terranav/core/opencv.h"

namespace terranav::stereo {

void RectifiedRig::UpdateQ() {
  // OpenCV's Q for a horizontal rig, Tx = -baseline (the right camera sits at +x).
  const double tx = -baseline_m;
  Q = Eigen::Matrix4d::Zero();
  Q(0, 0) = 1;
  Q(0, 3) = -cx_left_px;
  Q(1, 1) = 1;
  Q(1, 3) = -cy_px;
  Q(2, 3) = f_px;
  Q(3, 2) = -1.0 / tx;
  Q(3, 3) = (cx_left_px - cx_right_px) / tx;
}

std::string RectifiedRig::ToJson() const {
  nlohmann::json j;
  j["width"] = width;
  j["height"] = height;
  j["f_px"] = f_px;
  j["cx_left_px"] = cx_left_px;
  j["cx_right_px"] = cx_right_px;
  j["cy_px"] = cy_px;
  j["baseline_m"] = baseline_m;
  nlohmann::json q = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    q.push_back(nlohmann::json::array({Q(r, 0), Q(r, 1), Q(r, 2), Q(r, 3)}));
  }
  j["Q"] = q;
  nlohmann::json r = nlohmann::json::array();
  for (int i = 0; i < 3; ++i) {
    r.push_back(nlohmann::json::array(
        {rectified_from_left(i, 0), rectified_from_left(i, 1), rectified_from_left(i, 2)}));
  }
  j["rectified_from_left"] = r;
  return j.dump(2) + "\n";
}

RectifiedRig RectifiedRig::FromJsonText(const std::string& text, const std::string& source) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const std::exception& e) {
    TN_THROW(IoError, source << ": not valid JSON (" << e.what() << ")");
  }
  auto num = [&](const char* key) {
    TN_CHECK(j.contains(key) && j[key].is_number(), IoError,
             source << ": field " << key << " missing or not a number");
    const double v = j[key].get<double>();
    TN_CHECK(std::isfinite(v), IoError,
             source << ": field " << key << "=" << v << " is not finite");
    return v;
  };
  RectifiedRig r;
  r.width = static_cast<int>(num("width"));
  r.height = static_cast<int>(num("height"));
  r.f_px = num("f_px");
  r.cx_left_px = num("cx_left_px");
  r.cx_right_px = num("cx_right_px");
  r.cy_px = num("cy_px");
  r.baseline_m = num("baseline_m");
  TN_CHECK(r.width > 0 && r.height > 0 && r.f_px > 0 && r.baseline_m > 0, IoError,
           source << ": width, height, f_px and baseline_m must be positive");
  if (j.contains("rectified_from_left")) {
    const auto& m = j["rectified_from_left"];
    TN_CHECK(m.is_array() && m.size() == 3, IoError, source << ": rectified_from_left must be 3x3");
    for (int i = 0; i < 3; ++i) {
      TN_CHECK(m[i].is_array() && m[i].size() == 3, IoError,
               source << ": rectified_from_left must be 3x3");
      for (int k = 0; k < 3; ++k) {
        TN_CHECK(m[i][k].is_number(), IoError,
                 source << ": rectified_from_left[" << i << "][" << k << "] not a number");
        r.rectified_from_left(i, k) = m[i][k].get<double>();
      }
    }
  }
  r.UpdateQ();
  return r;
}

bool IsRectified(const StereoRig& rig, const RectifyOptions& o) {
  const Eigen::Vector3d t = rig.right_from_left.translation();
  const double angle = Eigen::AngleAxisd(rig.right_from_left.rotation()).angle();
  const double tol = o.rectified_offset_tol;
  return rig.left.distortion.IsZero() && rig.right.distortion.IsZero() &&
         angle <= o.rectified_rotation_tol_rad && t.x() < 0 &&
         std::abs(t.y()) <= tol * std::abs(t.x()) && std::abs(t.z()) <= tol * std::abs(t.x()) &&
         std::abs(rig.left.fx - rig.right.fx) <= tol &&
         std::abs(rig.left.fy - rig.right.fy) <= tol &&
         std::abs(rig.left.fx - rig.left.fy) <= tol &&
         std::abs(rig.left.cy - rig.right.cy) <= tol && rig.left.width == rig.right.width &&
         rig.left.height == rig.right.height;
}

namespace {

// Bouguet's rectification of a rig through cv::stereoRectify, shared by ComputeRectifiedRig and
// StereoRectifier (which also needs the matrices for its maps).
struct Bouguet {
  RectifiedRig rectified;
  bool passthrough = false;
  cv::Mat k1, d1, k2, d2, r1, r2, p1, p2;  // owning (cloned): a Bouguet is returned by value
};

Bouguet ComputeBouguet(const StereoRig& rig, const RectifyOptions& options) {
  rig.Validate("rig");
  TN_CHECK(rig.left.width == rig.right.width && rig.left.height == rig.right.height,
           InvalidArgument,
           "rig: left camera " << rig.left.width << "x" << rig.left.height << " and right camera "
                               << rig.right.width << "x" << rig.right.height << " differ in size");
  TN_CHECK(options.alpha >= 0 && options.alpha <= 1, InvalidArgument,
           "RectifyOptions.alpha=" << options.alpha << ": must be in [0, 1]");
  Bouguet b;
  RectifiedRig& rectified = b.rectified;
  rectified.width = rig.left.width;
  rectified.height = rig.left.height;
  rectified.baseline_m = rig.BaselineM();
  if (IsRectified(rig, options)) {
    b.passthrough = true;
    rectified.f_px = rig.left.fx;
    rectified.cx_left_px = rig.left.cx;
    rectified.cx_right_px = rig.right.cx;
    rectified.cy_px = rig.left.cy;
    rectified.UpdateQ();
    return b;
  }
  b.k1 = cv::Mat(3, 3, CV_64F);
  b.k2 = cv::Mat(3, 3, CV_64F);
  cv::Mat r(3, 3, CV_64F), t(3, 1, CV_64F);
  const Eigen::Matrix3d kl = rig.left.K(), kr = rig.right.K(),
                        rot = rig.right_from_left.RotationMatrix();
  for (int i = 0; i < 3; ++i) {
    t.at<double>(i) = rig.right_from_left.translation()(i);
    for (int j = 0; j < 3; ++j) {
      b.k1.at<double>(i, j) = kl(i, j);
      b.k2.at<double>(i, j) = kr(i, j);
      r.at<double>(i, j) = rot(i, j);
    }
  }
  std::array<double, 5> dl = rig.left.distortion.AsOpenCv(), dr = rig.right.distortion.AsOpenCv();
  b.d1 = cv::Mat(1, 5, CV_64F, dl.data()).clone();
  b.d2 = cv::Mat(1, 5, CV_64F, dr.data()).clone();
  const cv::Size size(rig.left.width, rig.left.height);
  cv::Mat q;
  cv::stereoRectify(b.k1, b.d1, b.k2, b.d2, size, r, t, b.r1, b.r2, b.p1, b.p2, q,
                    cv::CALIB_ZERO_DISPARITY, options.alpha, size);
  {
    const Eigen::Vector3d& tl = rig.right_from_left.translation();
    TN_CHECK(std::abs(b.p2.at<double>(1, 3)) < 1e-9 * std::abs(b.p2.at<double>(0, 3)) + 1e-12,
             InvalidArgument,
             "rig: right_from_left.translation_m = ["
                 << tl.x() << ", " << tl.y() << ", " << tl.z() << "]: the baseline is mainly "
                 << (std::abs(tl.z()) >= std::abs(tl.y()) ? "along the optical axis (forward)"
                                                          : "vertical")
                 << "; only side-by-side (horizontal) rigs are supported");
  }
  rectified.f_px = b.p1.at<double>(0, 0);
  rectified.cx_left_px = b.p1.at<double>(0, 2);
  rectified.cx_right_px = b.p2.at<double>(0, 2);
  rectified.cy_px = b.p1.at<double>(1, 2);
  TN_CHECK(b.p2.at<double>(0, 3) < 0, InvalidArgument,
           "rig: the right camera is not to the right of the left one (right_from_left.t.x must be "
           "< 0)");
  rectified.UpdateQ();
  for (int i = 0; i < 3; ++i)
    for (int k = 0; k < 3; ++k) rectified.rectified_from_left(i, k) = b.r1.at<double>(i, k);
  return b;
}

}  // namespace

RectifiedRig ComputeRectifiedRig(const StereoRig& rig, const RectifyOptions& options) {
  return ComputeBouguet(rig, options).rectified;
}

StereoRectifier::StereoRectifier(const StereoRig& rig, const RectifyOptions& options) : rig_(rig) {
  Bouguet b = ComputeBouguet(rig, options);
  rectified_ = b.rectified;
  passthrough_ = b.passthrough;
  if (passthrough_) return;
  const cv::Size size(rig.left.width, rig.left.height);
  map_left_x_ = Image<float>(size.width, size.height);
  map_left_y_ = Image<float>(size.width, size.height);
  map_right_x_ = Image<float>(size.width, size.height);
  map_right_y_ = Image<float>(size.width, size.height);
  cv::Mat mlx = ToCvMat(map_left_x_.view()), mly = ToCvMat(map_left_y_.view());
  cv::Mat mrx = ToCvMat(map_right_x_.view()), mry = ToCvMat(map_right_y_.view());
  cv::initUndistortRectifyMap(b.k1, b.d1, b.r1, b.p1, size, CV_32FC1, mlx, mly);
  cv::initUndistortRectifyMap(b.k2, b.d2, b.r2, b.p2, size, CV_32FC1, mrx, mry);
  TN_CHECK(static_cast<void*>(mlx.data) == map_left_x_.data() &&
               static_cast<void*>(mry.data) == map_right_y_.data(),
           Error, "StereoRectifier: OpenCV reallocated the maps");
}

void StereoRectifier::Rectify(ImageView<const uint8_t> left, ImageView<const uint8_t> right,
                              Image<uint8_t>& left_out, Image<uint8_t>& right_out) const {
  for (const auto* v : {&left, &right}) {
    TN_CHECK(v->width() == rig_.left.width && v->height() == rig_.left.height, InvalidArgument,
             (v == &left ? "left" : "right") << " image is " << v->width() << "x" << v->height()
                                             << " but the rig is calibrated for " << rig_.left.width
                                             << "x" << rig_.left.height);
  }
  TN_CHECK(left.channels() == right.channels(), InvalidArgument,
           "left and right images have " << left.channels() << " and " << right.channels()
                                         << " channels");
  if (passthrough_) {
    left_out = Image<uint8_t>::FromView(left);
    right_out = Image<uint8_t>::FromView(right);
    return;
  }
  left_out = Image<uint8_t>(left.width(), left.height(), left.channels());
  right_out = Image<uint8_t>(right.width(), right.height(), right.channels());
  cv::Mat lo = ToCvMat(left_out.view()), ro = ToCvMat(right_out.view());
  cv::remap(ToCvMat(left), lo, ToCvMat(map_left_x_.view()), ToCvMat(map_left_y_.view()),
            cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
  cv::remap(ToCvMat(right), ro, ToCvMat(map_right_x_.view()), ToCvMat(map_right_y_.view()),
            cv::INTER_LINEAR, cv::BORDER_CONSTANT, cv::Scalar::all(0));
}

}  // namespace terranav::stereo
