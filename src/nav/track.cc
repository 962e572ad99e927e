// Track CSV, its drawing, the KITTI folder reader and the evaluation measures
// (terranav/nav/track.h).
#include "terranav/nav/track.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/nav/visual_odometry.h"

namespace terranav::nav {

namespace {
constexpr double kDeg = 180.0 / M_PI;

std::string Field(double v, const char* fmt = "%.6f") {
  if (!std::isfinite(v)) return "";
  char b[64];
  std::snprintf(b, sizeof(b), fmt, v);
  return b;
}

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : line) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  out.push_back(cur);
  return out;
}
}  // namespace

Eigen::Vector3d HeadingPitchRollRad(const Eigen::Matrix3d& r) {
  const Eigen::Vector3d forward = r.col(0), left = r.col(1), up = r.col(2);
  double heading = std::atan2(forward.x(), forward.y());
  if (heading < 0) heading += 2 * M_PI;
  return {heading, std::asin(std::clamp(forward.z(), -1.0, 1.0)), std::atan2(left.z(), up.z())};
}

TrackRow TrackRowFromPose(int index, double time_s, const Rigid3d& site_from_rover,
                          const Eigen::Matrix<double, 6, 6>* cov, const std::string& status) {
  TrackRow row;
  row.index = index;
  row.time_s = time_s;
  const Eigen::Vector3d p = site_from_rover.translation();
  row.x_m = p.x();
  row.y_m = p.y();
  row.z_m = p.z();
  const Eigen::Vector3d hpr = HeadingPitchRollRad(site_from_rover.RotationMatrix());
  row.heading_deg = hpr.x() * kDeg;
  if (row.heading_deg >= 360) row.heading_deg = 0;
  row.pitch_deg = hpr.y() * kDeg;
  row.roll_deg = hpr.z() * kDeg;
  if (cov != nullptr) {
    row.sigma_x_m = std::sqrt(std::max(0.0, (*cov)(3, 3)));
    row.sigma_y_m = std::sqrt(std::max(0.0, (*cov)(4, 4)));
    row.sigma_heading_deg = std::sqrt(std::max(0.0, (*cov)(2, 2))) * kDeg;
  }
  row.status = status;
  return row;
}

std::string TrackCsvText(const std::vector<TrackRow>& rows) {
  std::string out = std::string(kTrackCsvHeader) + "\n";
  for (const TrackRow& r : rows) {
    out += std::to_string(r.index) + "," + Field(r.time_s) + "," + Field(r.x_m) + "," +
           Field(r.y_m) + "," + Field(r.z_m) + "," + Field(r.heading_deg) + "," +
           Field(r.pitch_deg) + "," + Field(r.roll_deg) + "," + Field(r.sigma_x_m) + "," +
           Field(r.sigma_y_m) + "," + Field(r.sigma_heading_deg) + "," + r.status + "\n";
  }
  return out;
}

std::vector<TrackRow> ReadTrackCsv(const std::string& path) {
  std::ifstream in(path);
  TN_CHECK(in.good(), IoError, path << ": cannot open the track CSV");
  std::string line;
  TN_CHECK(static_cast<bool>(std::getline(in, line)), IoError, path << ": empty file");
  const std::vector<std::string> header = SplitCsv(line);
  const std::vector<std::string> want = SplitCsv(kTrackCsvHeader);
  TN_CHECK(header.size() >= want.size() && std::equal(want.begin(), want.end(), header.begin()),
           IoError,
           path << ": line 1: header '" << line << "' must begin with '" << kTrackCsvHeader << "'");
  std::vector<TrackRow> rows;
  int line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    if (line.empty() || line == "\r") continue;
    const std::vector<std::string> f = SplitCsv(line);
    TN_CHECK(f.size() >= want.size(), IoError,
             path << ": line " << line_no << ": " << f.size() << " fields, need " << want.size());
    auto num = [&](size_t c, bool required) -> double {
      if (f[c].empty()) {
        TN_CHECK(!required, IoError,
                 path << ": line " << line_no << ": " << want[c] << " is empty");
        return NAN;
      }
      size_t used = 0;
      double v = 0;
      try {
        v = std::stod(f[c], &used);
      } catch (const std::exception&) {
        used = 0;
      }
      TN_CHECK(used == f[c].size() && std::isfinite(v), IoError,
               path << ": line " << line_no << ": " << want[c] << "=" << f[c]
                    << ": must be a finite number");
      return v;
    };
    TrackRow r;
    const double index = num(0, true);
    TN_CHECK(index >= 0 && index < 1e9 && index == std::floor(index), IoError,
             path << ": line " << line_no << ": index=" << f[0] << ": must be a whole number >= 0");
    r.index = static_cast<int>(index);
    r.time_s = num(1, true);
    r.x_m = num(2, true);
    r.y_m = num(3, true);
    r.z_m = num(4, false);
    r.heading_deg = num(5, true);
    r.pitch_deg = num(6, false);
    r.roll_deg = num(7, false);
    r.sigma_x_m = num(8, false);
    r.sigma_y_m = num(9, false);
    r.sigma_heading_deg = num(10, false);
    r.status = f[11];
    rows.push_back(r);
  }
  return rows;
}

void WriteTrackPng(const std::string& path, const std::vector<TrackPlot>& tracks,
                   const std::string& title) {
  constexpr int kSize = 800, kMargin = 60;
  double x0 = INFINITY, x1 = -INFINITY, y0 = INFINITY, y1 = -INFINITY;
  for (const TrackPlot& t : tracks) {
    for (const TrackRow& r : t.rows) {
      x0 = std::min(x0, r.x_m);
      x1 = std::max(x1, r.x_m);
      y0 = std::min(y0, r.y_m);
      y1 = std::max(y1, r.y_m);
    }
  }
  if (!std::isfinite(x0)) x0 = x1 = y0 = y1 = 0;
  const double span = std::max({x1 - x0, y1 - y0, 1.0}) * 1.1;
  const double cx = 0.5 * (x0 + x1), cy = 0.5 * (y0 + y1);
  const double scale = (kSize - 2 * kMargin) / span;
  auto px = [&](double x, double y) {
    return cv::Point(static_cast<int>(std::lround(kSize / 2 + (x - cx) * scale)),
                     static_cast<int>(std::lround(kSize / 2 - (y - cy) * scale)));
  };
  cv::Mat img(kSize, kSize, CV_8UC3, cv::Scalar(255, 255, 255));
  // Grid: a round step in metres.
  const double raw = span / 8;
  const double mag = std::pow(10.0, std::floor(std::log10(raw)));
  const double step = raw / mag < 2 ? mag : raw / mag < 5 ? 2 * mag : 5 * mag;
  for (double g = std::floor((cx - span / 2) / step) * step; g <= cx + span / 2; g += step) {
    cv::line(img, px(g, cy - span / 2), px(g, cy + span / 2), cv::Scalar(225, 225, 225), 1);
  }
  for (double g = std::floor((cy - span / 2) / step) * step; g <= cy + span / 2; g += step) {
    cv::line(img, px(cx - span / 2, g), px(cx + span / 2, g), cv::Scalar(225, 225, 225), 1);
  }
  int legend_y = 50;
  for (const TrackPlot& t : tracks) {
    const cv::Scalar colour(t.bgr[0], t.bgr[1], t.bgr[2]);
    for (size_t i = 1; i < t.rows.size(); ++i) {
      cv::line(img, px(t.rows[i - 1].x_m, t.rows[i - 1].y_m), px(t.rows[i].x_m, t.rows[i].y_m),
               colour, 2, cv::LINE_AA);
    }
    if (!t.rows.empty()) cv::circle(img, px(t.rows[0].x_m, t.rows[0].y_m), 5, colour, 2);
    cv::line(img, {20, legend_y}, {50, legend_y}, colour, 3);
    cv::putText(img, t.label, {58, legend_y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.5,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    legend_y += 22;
  }
  char grid[96];
  std::snprintf(grid, sizeof(grid), "grid %.3g m; x east, y north (site frame)", step);
  cv::putText(img, title, {20, 25}, cv::FONT_HERSHEY_SIMPLEX, 0.6, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, grid, {20, kSize - 15}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(80, 80, 80),
              1, cv::LINE_AA);
  std::vector<uchar> bytes;
  TN_CHECK(cv::imencode(".png", img, bytes), IoError, path << ": PNG encoding failed");
  WriteFileAtomic(path, std::string(bytes.begin(), bytes.end()));
}

namespace {
std::vector<double> ReadNumbersLine(const std::string& path, const std::string& line, int line_no) {
  std::vector<double> v;
  std::istringstream is(line);
  std::string tok;
  while (is >> tok) {
    if (tok.back() == ':') continue;  // "P0:" labels of the full KITTI calib files
    size_t used = 0;
    double x = 0;
    try {
      x = std::stod(tok, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    TN_CHECK(used == tok.size() && std::isfinite(x), IoError,
             path << ": line " << line_no << ": '" << tok << "' is not a finite number");
    v.push_back(x);
  }
  return v;
}

std::vector<std::string> ListPng(const std::string& dir) {
  std::error_code ec;
  TN_CHECK(std::filesystem::is_directory(dir, ec), IoError, dir << ": not a folder");
  std::vector<std::string> out;
  for (const auto& e : std::filesystem::directory_iterator(dir, ec)) {
    if (e.is_regular_file() && e.path().extension() == ".png") out.push_back(e.path().string());
  }
  std::sort(out.begin(), out.end());
  return out;
}
}  // namespace

KittiSequence ReadKittiSequence(const std::string& dir) {
  const std::string calib = dir + "/calib.txt";
  std::ifstream in(calib);
  TN_CHECK(in.good(), IoError, calib << ": cannot open (a KITTI folder holds calib.txt)");
  std::vector<std::vector<double>> rows;
  std::string line;
  int line_no = 0;
  while (rows.size() < 2 && std::getline(in, line)) {
    ++line_no;
    std::vector<double> v = ReadNumbersLine(calib, line, line_no);
    if (v.empty()) continue;
    TN_CHECK(
        v.size() == 12, IoError,
        calib << ": line " << line_no << ": " << v.size() << " numbers, a projection row has 12");
    rows.push_back(v);
  }
  TN_CHECK(rows.size() == 2, IoError,
           calib << ": " << rows.size() << " projection rows, need two (P0 left, P1 right)");
  const std::vector<double>& p0 = rows[0];
  const std::vector<double>& p1 = rows[1];
  TN_CHECK(p0[0] > 0 && p0[5] > 0 && p0[3] == 0 && p0[7] == 0 && p0[11] == 0, IoError,
           calib << ": line 1: P0 must be [fx 0 cx 0; 0 fy cy 0; 0 0 1 0] (fx=" << p0[0]
                 << ", P0[3]=" << p0[3] << ")");
  TN_CHECK(p1[0] == p0[0] && p1[2] == p0[2] && p1[5] == p0[5] && p1[6] == p0[6] && p1[3] < 0,
           IoError,
           calib << ": line 2: P1 must share P0's intrinsics with P1[3] = -fx * baseline < 0 (got "
                 << p1[3] << ")");
  KittiSequence seq;
  seq.left_images = ListPng(dir + "/image_l");
  seq.right_images = ListPng(dir + "/image_r");
  TN_CHECK(!seq.left_images.empty(), IoError, dir << "/image_l: no PNG images");
  TN_CHECK(seq.left_images.size() == seq.right_images.size(), IoError,
           dir << ": " << seq.left_images.size() << " left images but " << seq.right_images.size()
               << " right images");
  for (size_t i = 0; i < seq.left_images.size(); ++i) {
    const auto a = std::filesystem::path(seq.left_images[i]).filename();
    const auto b = std::filesystem::path(seq.right_images[i]).filename();
    TN_CHECK(a == b, IoError,
             dir << ": image_l/" << a.string() << " has no twin in image_r (found " << b.string()
                 << ")");
  }
  const cv::Mat first = cv::imread(seq.left_images[0], cv::IMREAD_GRAYSCALE);
  TN_CHECK(!first.empty(), IoError, seq.left_images[0] << ": cannot decode the image");
  PinholeCamera cam;
  cam.width = first.cols;
  cam.height = first.rows;
  cam.fx = p0[0];
  cam.fy = p0[5];
  cam.cx = p0[2];
  cam.cy = p0[6];
  seq.rig.left = seq.rig.right = cam;
  seq.rig.right_from_left =
      Rigid3d(Eigen::Quaterniond::Identity(), Eigen::Vector3d(p1[3] / p1[0], 0, 0));
  try {
    seq.rig.Validate("calib.txt");
  } catch (const InvalidArgument& e) {
    TN_THROW(IoError, calib << ": " << e.what());
  }
  return seq;
}

std::vector<Rigid3d> ReadKittiPoses(const std::string& path) {
  std::ifstream in(path);
  TN_CHECK(in.good(), IoError, path << ": cannot open");
  std::vector<Rigid3d> poses;
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const std::vector<double> v = ReadNumbersLine(path, line, line_no);
    if (v.empty()) continue;
    TN_CHECK(v.size() == 12, IoError,
             path << ": line " << line_no << ": " << v.size() << " numbers, a pose has 12");
    Eigen::Matrix3d r;
    r << v[0], v[1], v[2], v[4], v[5], v[6], v[8], v[9], v[10];
    // Orthonormalise (the file rounds to 7 digits).
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(r, Eigen::ComputeFullU | Eigen::ComputeFullV);
    r = svd.matrixU() * svd.matrixV().transpose();
    TN_CHECK(r.determinant() > 0, IoError, path << ": line " << line_no << ": not a rotation");
    poses.emplace_back(r, Eigen::Vector3d(v[3], v[7], v[11]));
  }
  return poses;
}

std::vector<FramePairError> FramePairErrors(const std::vector<Rigid3d>& estimate,
                                            const std::vector<Rigid3d>& truth) {
  TN_CHECK(estimate.size() <= truth.size(), InvalidArgument,
           "FramePairErrors: " << estimate.size() << " estimated poses but only " << truth.size()
                               << " true ones");
  std::vector<FramePairError> out;
  for (size_t k = 1; k < estimate.size(); ++k) {
    const Rigid3d e = estimate[k - 1].Inverse() * estimate[k];
    const Rigid3d t = truth[k - 1].Inverse() * truth[k];
    const Rigid3d err = t.Inverse() * e;
    FramePairError f;
    f.distance_m = t.translation().norm();
    if (!(f.distance_m > 0)) continue;
    f.translation_pct = 100 * err.translation().norm() / f.distance_m;
    f.rotation_deg_per_m =
        err.rotation().angularDistance(Eigen::Quaterniond::Identity()) * kDeg / f.distance_m;
    out.push_back(f);
  }
  return out;
}

double RigidAlignedRmsM(const std::vector<Eigen::Vector3d>& estimate,
                        const std::vector<Eigen::Vector3d>& truth) {
  TN_CHECK(estimate.size() == truth.size() && !estimate.empty(), InvalidArgument,
           "RigidAlignedRmsM: " << estimate.size() << " estimated and " << truth.size()
                                << " true positions");
  Rigid3d truth_from_estimate;
  if (!EstimateRigidKabsch(estimate, truth, &truth_from_estimate)) {
    // A straight (collinear) track: align its centroids only.
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    for (size_t i = 0; i < estimate.size(); ++i) d += truth[i] - estimate[i];
    truth_from_estimate = Rigid3d(Eigen::Quaterniond::Identity(), d / estimate.size());
  }
  double sum2 = 0;
  for (size_t i = 0; i < estimate.size(); ++i) {
    sum2 += (truth[i] - truth_from_estimate * estimate[i]).squaredNorm();
  }
  return std::sqrt(sum2 / estimate.size());
}

double PathLengthM(const std::vector<Eigen::Vector3d>& points) {
  double len = 0;
  for (size_t i = 1; i < points.size(); ++i) len += (points[i] - points[i - 1]).norm();
  return len;
}

}  // namespace terranav::nav
