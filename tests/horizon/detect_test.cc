// Unit tests of horizon detection: the edge-count feature against an OpenCV oracle, Viterbi
// against a brute-force O(W H^2) dynamic programme, the detector on analytic scenes, bad input,
// conversions, angles and file output.
#include "terranav/horizon/detect.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <sstream>

#include "horizon/internal/detect_pipeline.h"
#include "horizon/internal/detect_stages.h"
#include "terranav/core/image_io.h"
#include "terranav/core/opencv.h"
#include "terranav/core/thread_pool.h"
#include "terranav/horizon/detect_baselines.h"
#include "terranav/horizon/features.h"
#include "terranav/horizon/viterbi.h"
#include "testing/data.h"
#include "testing/images.h"
#include "testing/tolerances.h"

namespace terranav::horizon {
namespace {

// Oracle: OpenCV's Sobel (replicated border) and an unnormalised 7x7 box filter.
Image<uint8_t> EdgeCountOracle(ImageView<const uint8_t> grey, int threshold) {
  const cv::Mat g = ToCvMat(grey).clone();
  cv::Mat gx, gy;
  cv::Sobel(g, gx, CV_16S, 1, 0, 3, 1, 0, cv::BORDER_REPLICATE);
  cv::Sobel(g, gy, CV_16S, 0, 1, 3, 1, 0, cv::BORDER_REPLICATE);
  cv::Mat edge(g.size(), CV_32F);
  for (int y = 0; y < g.rows; ++y) {
    for (int x = 0; x < g.cols; ++x) {
      edge.at<float>(y, x) =
          std::abs(gx.at<int16_t>(y, x)) + std::abs(gy.at<int16_t>(y, x)) >= threshold;
    }
  }
  cv::Mat count;
  cv::boxFilter(edge, count, CV_32F, cv::Size(7, 7), cv::Point(-1, -1), false,
                cv::BORDER_REPLICATE);
  Image<uint8_t> out(grey.width(), grey.height());
  for (int y = 0; y < g.rows; ++y) {
    for (int x = 0; x < g.cols; ++x)
      out(x, y) = static_cast<uint8_t>(std::lround(count.at<float>(y, x)));
  }
  return out;
}

TEST(HorizonFeatures, EdgeCountMatchesOpenCvOracle) {
  struct Case {
    int w, h;
    std::ptrdiff_t stride;
  };
  // OpenCV's replicate border needs images of at least 4 pixels a side for the 7x7 box to
  // replicate the same way as the clamp; smaller ones are checked by the brute-force test below.
  for (const Case& c : {Case{4, 4, -1}, Case{9, 7, 12}, Case{64, 33, -1}, Case{631, 479, 640}}) {
    for (int thr : {1, 48, 200}) {
      const Image<uint8_t> img = testing::TexturedImage(c.w, c.h, 7 + c.w);
      Image<uint8_t> padded(c.w, c.h, 1, 0, c.stride);
      for (int y = 0; y < c.h; ++y) {
        for (int x = 0; x < c.w; ++x) padded(x, y) = img(x, y);
      }
      Image<uint8_t> actual(c.w, c.h);
      ComputeEdgeCountReference(padded.view(), thr, actual.view());
      const Image<uint8_t> expected = EdgeCountOracle(padded.view(), thr);
      EXPECT_TRUE(testing::ImagesEqual<uint8_t>(expected.view(), actual.view()))
          << c.w << "x" << c.h << " threshold " << thr;
    }
  }
}

TEST(HorizonFeatures, EdgeCountMatchesBruteForceOnTinyImages) {
  for (auto [w, h] : {std::pair{1, 1}, std::pair{1, 9}, std::pair{7, 1}, std::pair{2, 3}}) {
    const Image<uint8_t> img = testing::RandomImage<uint8_t>(w, h, 3 + w * h);
    auto at = [&](int x, int y) {
      return static_cast<int>(img(std::clamp(x, 0, w - 1), std::clamp(y, 0, h - 1)));
    };
    Image<uint8_t> actual(w, h);
    ComputeEdgeCountReference(img.view(), 30, actual.view());
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        int count = 0;
        for (int dy = -3; dy <= 3; ++dy) {
          for (int dx = -3; dx <= 3; ++dx) {
            const int px = std::clamp(x + dx, 0, w - 1), py = std::clamp(y + dy, 0, h - 1);
            const int gx = at(px + 1, py - 1) + 2 * at(px + 1, py) + at(px + 1, py + 1) -
                           at(px - 1, py - 1) - 2 * at(px - 1, py) - at(px - 1, py + 1);
            const int gy = at(px - 1, py + 1) + 2 * at(px, py + 1) + at(px + 1, py + 1) -
                           at(px - 1, py - 1) - 2 * at(px, py - 1) - at(px + 1, py - 1);
            count += std::abs(gx) + std::abs(gy) >= 30;
          }
        }
        EXPECT_EQ(actual(x, y), count) << w << "x" << h << " at " << x << "," << y;
      }
    }
  }
}

// The fast CPU path (branch-free interior loops) against the reference, to the bit: sizes around
// the 7-wide interior limit, padded strides, thresholds at both ends, random and textured input.
TEST(HorizonFeatures, FastEdgeCountMatchesReference) {
  struct Case {
    int w, h;
    std::ptrdiff_t stride;
  };
  for (const Case& c : {Case{1, 1, -1}, Case{7, 3, -1}, Case{8, 1, 16}, Case{9, 9, -1},
                        Case{15, 4, 20}, Case{37, 23, 40}, Case{1388, 61, 1400}}) {
    for (int thr : {1, 30, 48, 200, 2040}) {
      for (int kind = 0; kind < 2; ++kind) {
        const Image<uint8_t> img = kind == 0 ? testing::RandomImage<uint8_t>(c.w, c.h, 11 + c.w)
                                             : testing::TexturedImage(c.w, c.h, 5 + c.h);
        Image<uint8_t> padded(c.w, c.h, 1, 0, c.stride);
        for (int y = 0; y < c.h; ++y) {
          for (int x = 0; x < c.w; ++x) padded(x, y) = img(x, y);
        }
        Image<uint8_t> expected(c.w, c.h), actual(c.w, c.h, 1, 0, c.stride);
        ComputeEdgeCountReference(padded.view(), thr, expected.view());
        fast::EdgeCount(padded.view(), thr, actual.view());
        EXPECT_TRUE(testing::ImagesEqual<uint8_t>(expected.view(), actual.view()))
            << c.w << "x" << c.h << " threshold " << thr << " kind " << kind;
      }
    }
  }
  Image<uint8_t> a(9, 9), b(9, 8);
  EXPECT_THROW(fast::EdgeCount(a.view(), 48, b.view()), InvalidArgument);
  EXPECT_THROW(fast::EdgeCount(a.view(), 0, a.view()), InvalidArgument);
}

TEST(HorizonFeatures, RejectsBadArguments) {
  Image<uint8_t> a(5, 5), b(5, 4);
  EXPECT_THROW(ComputeEdgeCountReference(a.view(), 48, b.view()), InvalidArgument);
  EXPECT_THROW(ComputeEdgeCountReference(a.view(), 0, a.view()), InvalidArgument);
  Image<uint8_t> empty;
  EXPECT_THROW(ComputeEdgeCountReference(empty.view(), 48, empty.view()), InvalidArgument);
}

// Brute-force Viterbi with the same transition rules (viterbi.h), O(W H^2).
double BruteForceBest(ImageView<const float> prefix, int n, double pen) {
  const int w = prefix.width(), s = prefix.height(), top = s - 1;
  std::vector<double> prev(s), cur(s);
  for (int k = 0; k < s; ++k) prev[k] = prefix(0, k);
  for (int j = 1; j < w; ++j) {
    for (int k = 0; k < s; ++k) {
      double best = -std::numeric_limits<double>::infinity();
      for (int l = 0; l < s; ++l) {
        double t;
        if (std::abs(k - l) <= n) {
          t = 0;
        } else if (k == 0 || k == top || l == 0 || l == top) {
          t = -pen;
        } else {
          continue;
        }
        best = std::max(best, prev[l] + t);
      }
      cur[k] = best + prefix(j, k);
    }
    prev.swap(cur);
  }
  return *std::max_element(prev.begin(), prev.end());
}

double PathScore(ImageView<const float> prefix, const std::vector<int>& rows, int n, double pen) {
  const int top = prefix.height() - 1;
  double s = prefix(0, rows[0]);
  for (int j = 1; j < prefix.width(); ++j) {
    const int k = rows[j], l = rows[j - 1];
    if (std::abs(k - l) > n) {
      if (!(k == 0 || k == top || l == 0 || l == top))
        return -std::numeric_limits<double>::infinity();
      s -= pen;
    }
    s += prefix(j, k);
  }
  return s;
}

TEST(HorizonViterbi, MatchesBruteForce) {
  std::mt19937 rng(5);
  for (int trial = 0; trial < 40; ++trial) {
    const int w = 1 + trial % 9, s = 2 + (trial * 7) % 23;
    const int n = 1 + trial % 4;
    const double pen = (trial % 3) * 2.5;
    Image<float> prefix(w, s);
    std::normal_distribution<float> d(0, 3);
    for (int k = 0; k < s; ++k) {
      for (int j = 0; j < w; ++j) prefix(j, k) = d(rng);
    }
    const ViterbiResult r = ViterbiHorizon(prefix.view(), n, pen);
    const double best = BruteForceBest(prefix.view(), n, pen);
    ASSERT_EQ(static_cast<int>(r.rows.size()), w);
    EXPECT_NEAR(r.score, best, testing::kViterbiScoreAbs) << "trial " << trial;
    EXPECT_NEAR(PathScore(prefix.view(), r.rows, n, pen), best, testing::kViterbiScoreAbs)
        << "trial " << trial << ": the returned path does not achieve the score";
  }
}

TEST(HorizonViterbi, FollowsAStepWithinTheBandAndRejectsBadArguments) {
  // Column scores peaked at row 10 for the left half, row 13 for the right: N = 3 follows.
  const int w = 20, s = 31;
  Image<float> prefix(w, s);
  for (int j = 0; j < w; ++j) {
    const int peak = j < 10 ? 10 : 13;
    for (int k = 0; k < s; ++k) prefix(j, k) = -std::abs(k - peak);
  }
  const ViterbiResult r = ViterbiHorizon(prefix.view(), 3, 5.0);
  for (int j = 0; j < w; ++j) EXPECT_EQ(r.rows[j], j < 10 ? 10 : 13) << j;
  EXPECT_THROW(ViterbiHorizon(prefix.view(), 0, 1.0), InvalidArgument);
  EXPECT_THROW(ViterbiHorizon(prefix.view(), 2, -1.0), InvalidArgument);
  Image<float> empty;
  EXPECT_THROW(ViterbiHorizon(empty.view(), 2, 1.0), InvalidArgument);
}

TEST(HorizonStages, PrefixIsTheRunningSumOfTheLookup) {
  const Image<uint8_t> grey = testing::RandomImage<uint8_t>(13, 11, 9);
  Image<uint8_t> edges(13, 11);
  ref::EdgeCount(grey.view(), 48, edges.view());
  std::vector<float> table(kLlrTableSize);
  for (int i = 0; i < kLlrTableSize; ++i) table[i] = std::sin(0.37f * i);
  SkyTrend trend;
  trend.bx_q16 = -20000;
  for (int y = 0; y < 11; ++y) trend.row_base.push_back(100 + 3 * y);
  Image<float> llr(13, 11), prefix(13, 12);
  ref::PixelLlr(grey.view(), edges.view(), table, trend, llr.view());
  ref::ColumnPrefix(llr.view(), prefix.view());
  for (int x = 0; x < 13; ++x) {
    double s = 0;
    EXPECT_EQ(prefix(x, 0), 0.0f);
    for (int y = 0; y < 11; ++y) {
      const int trend_y =
          trend.row_base[y] + static_cast<int>(std::floor(trend.bx_q16 * x / 65536.0));
      const int v = std::clamp(grey(x, y) - trend_y + 128, 0, 255);
      EXPECT_EQ(llr(x, y), table[v * kEdgeLevels + edges(x, y)]);
      s += llr(x, y);
      EXPECT_NEAR(prefix(x, y + 1), s, 1e-4);
    }
  }
}

// A scene with a known boundary: a smooth bright sky with a vertical gradient over a textured
// darker ground below the curve row(x) = 40 + 12 sin(x / 17).
Image<uint8_t> SineScene(int w, int h, std::vector<int>* truth) {
  Image<uint8_t> img(w, h);
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0, 2.0);
  std::uniform_int_distribution<int> texture(40, 120);
  truth->assign(w, 0);
  for (int x = 0; x < w; ++x) {
    const int row = static_cast<int>(std::lround(40 + 12 * std::sin(x / 17.0)));
    (*truth)[x] = row;
    for (int y = 0; y < h; ++y) {
      const double v = y < row ? 170 + 0.3 * y + noise(rng) : texture(rng);
      img(x, y) = static_cast<uint8_t>(std::clamp(v, 0.0, 255.0));
    }
  }
  return img;
}

TEST(HorizonDetector, FindsAnAnalyticBoundary) {
  std::vector<int> truth;
  const Image<uint8_t> img = SineScene(200, 120, &truth);
  auto det = HorizonDetector::Create({}, Backend::kCpu);
  const HorizonDetectionResult r = det->Detect(img.view());
  ASSERT_TRUE(r.success) << HorizonTerminationName(r.termination);
  ASSERT_EQ(r.curve.row_px.size(), 200u);
  int exact = 0;
  for (int x = 0; x < 200; ++x) {
    EXPECT_LE(std::abs(r.rows_int[x] - truth[x]), 1) << "column " << x;
    exact += r.rows_int[x] == truth[x];
    EXPECT_GT(r.curve.confidence[x], 0.5f) << x;
    EXPECT_TRUE(r.curve.HasBoundary(x));
  }
  EXPECT_GT(exact, 190);
  EXPECT_GT(r.mean_confidence, 0.8);
  EXPECT_GT(det->last_timing().TotalMs(), 0.0);
}

TEST(HorizonDetector, ReportsAColumnWithoutSky) {
  // Ground fills columns 80..99 up to the top (a mast in front of the camera).
  std::vector<int> truth;
  Image<uint8_t> img = SineScene(200, 120, &truth);
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> texture(40, 120);
  for (int y = 0; y < 120; ++y) {
    for (int x = 80; x < 100; ++x) img(x, y) = static_cast<uint8_t>(texture(rng));
  }
  auto det = HorizonDetector::Create({}, Backend::kCpu);
  const HorizonDetectionResult r = det->Detect(img.view());
  ASSERT_TRUE(r.success) << HorizonTerminationName(r.termination);
  for (int x = 82; x < 98; ++x) {
    EXPECT_EQ(r.rows_int[x], 0) << x;
    EXPECT_FALSE(r.curve.HasSky(x)) << x;
    EXPECT_EQ(r.curve.row_px[x], HorizonCurve::kNoSky) << x;
  }
  for (int x = 0; x < 76; ++x) EXPECT_LE(std::abs(r.rows_int[x] - truth[x]), 1) << x;
  for (int x = 104; x < 200; ++x) EXPECT_LE(std::abs(r.rows_int[x] - truth[x]), 1) << x;
}

TEST(HorizonDetector, BadAndDegenerateInput) {
  auto det = HorizonDetector::Create({}, Backend::kCpu);
  Image<uint8_t> empty;
  EXPECT_THROW(det->Detect(empty.view()), InvalidArgument);
  Image<uint8_t> colour(8, 8, 3);
  EXPECT_THROW(det->Detect(colour.view()), InvalidArgument);
  // One row: nothing to separate.
  const HorizonDetectionResult one_row =
      det->Detect(testing::RandomImage<uint8_t>(50, 1, 1).view());
  EXPECT_FALSE(one_row.success);
  EXPECT_EQ(one_row.termination, HorizonTermination::kImageTooSmall);
  // One column of the analytic scene: still a horizon.
  std::vector<int> truth;
  const Image<uint8_t> scene = SineScene(200, 120, &truth);
  const HorizonDetectionResult one_col = det->Detect(scene.view().sub(30, 0, 1, 120));
  ASSERT_EQ(one_col.curve.row_px.size(), 1u);
  EXPECT_TRUE(one_col.success) << HorizonTerminationName(one_col.termination);
  EXPECT_LE(std::abs(one_col.rows_int[0] - truth[30]), 1);
  // A uniform grey image and a smooth gradient: all sky, no horizon.
  for (const bool gradient : {false, true}) {
    Image<uint8_t> sky(160, 120);
    for (int y = 0; y < 120; ++y) {
      for (int x = 0; x < 160; ++x) sky(x, y) = static_cast<uint8_t>(gradient ? 90 + y : 140);
    }
    const HorizonDetectionResult r = det->Detect(sky.view());
    EXPECT_FALSE(r.success) << (gradient ? "gradient" : "uniform");
    EXPECT_TRUE(r.termination == HorizonTermination::kAllSky ||
                r.termination == HorizonTermination::kNoHorizon)
        << HorizonTerminationName(r.termination);
  }
  // Texture everywhere: all ground.
  const HorizonDetectionResult ground =
      det->Detect(testing::RandomImage<uint8_t>(160, 120, 4, 30, 140).view());
  EXPECT_FALSE(ground.success);
  EXPECT_EQ(ground.termination, HorizonTermination::kAllGround);
  EXPECT_EQ(ground.rows_int, std::vector<int>(160, 0));
}

TEST(HorizonDetector, OptionsAreValidated) {
  HorizonDetectorOptions o;
  o.max_jump_px = 0;
  EXPECT_THROW(HorizonDetector::Create(o, Backend::kCpu), InvalidArgument);
  o = {};
  o.edge_threshold = 0;
  EXPECT_THROW(HorizonDetector::Create(o, Backend::kCpu), InvalidArgument);
  o = {};
  o.max_abs_llr = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(HorizonDetector::Create(o, Backend::kCpu), InvalidArgument);
  o = {};
  o.min_mean_confidence = 1.5;
  try {
    o.Validate();
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("min_mean_confidence=1.5"), std::string::npos) << e.what();
  }
}

TEST(HorizonDetector, ConvertsColourAndSixteenBit) {
  const Image<uint8_t> bgr = testing::RandomImage<uint8_t>(17, 5, 2, 0, 255, -1, 3);
  cv::Mat expected;
  cv::cvtColor(ToCvMat(bgr.view()), expected, cv::COLOR_BGR2GRAY);
  const Image<uint8_t> grey = ToGrey8(bgr.view());
  EXPECT_TRUE(testing::ImagesEqual<uint8_t>(FromCvMat<const uint8_t>(expected), grey.view()));
  Image<uint16_t> sixteen(4, 1);
  const uint16_t values[4] = {0, 257, 65535, 1000};
  for (int x = 0; x < 4; ++x) sixteen(x, 0) = values[x];
  const Image<uint8_t> g16 = ToGrey8(sixteen.view());
  EXPECT_EQ(g16(0, 0), 0);
  EXPECT_EQ(g16(1, 0), 1);
  EXPECT_EQ(g16(2, 0), 255);
  EXPECT_EQ(g16(3, 0), 4);  // 1000 / 257 = 3.9
  Image<uint8_t> two(3, 3, 2);
  EXPECT_THROW(ToGrey8(two.view()), InvalidArgument);
}

TEST(HorizonDetector, AnglesOfALevelCamera) {
  // A level camera facing east: a boundary on the principal row (pixel-centre rows, so
  // row_px = cy) is at elevation 0, the centre column at azimuth 90 degrees.
  PinholeCamera cam = PinholeCamera::FromFov(101, 81, 60.0 * M_PI / 180.0);
  HorizonCurve r;
  r.width = 101;
  r.height = 81;
  r.row_px.assign(101, static_cast<float>(cam.cy));
  HorizonCurve a = r;
  SetCurveAngles(a, cam, WorldFromCamera(M_PI / 2, 0, 0));
  EXPECT_NEAR(a.azimuth_rad[50], M_PI / 2, 1e-9);
  EXPECT_NEAR(a.elevation_rad[50], 0.0, 1e-9);
  EXPECT_NEAR(a.azimuth_rad[100] - M_PI / 2, std::atan((100 - cam.cx) / cam.fx), 1e-9);
  EXPECT_NEAR(a.azimuth_rad[0] - M_PI / 2, std::atan((0 - cam.cx) / cam.fx), 1e-9);
  // Pitched up by 10 degrees: the principal row looks 10 degrees up.
  HorizonCurve up = r;
  SetCurveAngles(up, cam, WorldFromCamera(0, 10.0 * M_PI / 180.0, 0));
  EXPECT_NEAR(up.elevation_rad[50], 10.0 * M_PI / 180.0, 1e-9);
  EXPECT_NEAR(up.azimuth_rad[50], 0.0, 1e-9);
  PinholeCamera wrong = cam;
  wrong.width = 100;
  EXPECT_THROW(SetCurveAngles(r, wrong, Rigid3d()), InvalidArgument);
  // Columns holding a sentinel have no direction.
  r.row_px[3] = HorizonCurve::kNoSky;
  r.row_px[4] = HorizonCurve::kNoGround;
  SetCurveAngles(r, cam, Rigid3d());
  EXPECT_TRUE(std::isnan(r.azimuth_rad[3]) && std::isnan(r.elevation_rad[4]));
  EXPECT_FALSE(std::isnan(r.elevation_rad[5]));
}

TEST(HorizonDetector, WritesCsvAndOverlay) {
  std::vector<int> truth;
  const Image<uint8_t> img = SineScene(64, 80, &truth);
  auto det = HorizonDetector::Create({}, Backend::kCpu);
  const HorizonDetectionResult r = det->Detect(img.view());
  const std::string dir = testing::TempDir();
  WriteHorizonCurveCsv(dir + "/curve.csv", r.curve);
  std::ifstream in(dir + "/curve.csv");
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "column,row_px,confidence,azimuth_deg,elevation_deg");
  int n = 0;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    int col;
    double row, conf;
    char c1, c2;
    ASSERT_TRUE(ss >> col >> c1 >> row >> c2 >> conf) << line;
    EXPECT_EQ(col, n);
    EXPECT_NEAR(row, r.curve.row_px[n], 0.0006);
    EXPECT_NE(line.find(",nan,nan"), std::string::npos) << line;  // no camera: no angles
    ++n;
  }
  EXPECT_EQ(n, 64);
  const std::vector<HorizonCurve> back = ReadHorizonCurveCsv(dir + "/curve.csv", 80);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_EQ(back[0].width, 64);
  EXPECT_FALSE(back[0].HasAngles());
  ASSERT_EQ(back[0].confidence.size(), 64u);
  for (int x = 0; x < 64; ++x) EXPECT_NEAR(back[0].row_px[x], r.curve.row_px[x], 0.0006) << x;
  WriteHorizonOverlayPng(dir + "/overlay.png", img.view(), r);
  const cv::Mat png = cv::imread(dir + "/overlay.png", cv::IMREAD_COLOR);
  ASSERT_EQ(png.cols, 64);
  ASSERT_EQ(png.rows, 80);
  const cv::Vec3b on = png.at<cv::Vec3b>(r.rows_int[10], 10);
  EXPECT_EQ(on[0], 0);
  EXPECT_GT(on[2], 128);
  EXPECT_THROW(WriteHorizonCurveCsv("/nonexistent-dir/x.csv", r.curve), IoError);
}

// ---------------------------------------------------------------- the detector's CPU stages
// (detect_pipeline.h), each on its own.

// A column whose pixel v blends sky level s and ground level g by a ground coverage that ramps
// linearly from 0 to 1 over two rows around boundary b (pixel-centre rows): c(v) = 0.5 + (v - b)
// / 2, clamped; the bilinear matte of a cut panorama view is such a ramp.
std::vector<double> RampColumn(int h, double b, double s, double g) {
  std::vector<double> col(h);
  for (int v = 0; v < h; ++v) col[v] = s + std::clamp(0.5 + 0.5 * (v - b), 0.0, 1.0) * (g - s);
  return col;
}

TEST(HorizonStages, HalfCoverageBoundaryIsExactForEverySkyLevel) {
  const HorizonDetectorOptions o;
  // Black, grey, bright and brighter-than-ground skies over darker and brighter ground.
  for (const auto& [s, g] : std::vector<std::pair<double, double>>{
           {2, 90}, {60, 150}, {140, 95}, {220, 120}, {10, 30}}) {
    for (double b = 40.0; b < 42.0; b += 0.05) {
      const std::vector<double> col = RampColumn(100, b, s, g);
      const int k = static_cast<int>(std::ceil(b));  // first ground row (coverage >= 1/2)
      const std::optional<double> r = HalfCoverageBoundary(col, k, o);
      ASSERT_TRUE(r.has_value()) << s << " " << g << " " << b;
      EXPECT_NEAR(*r, b, 1e-9) << "sky " << s << " ground " << g;
      // An integer row a row off: the mixed pixel enters a level window and the shift is
      // bounded (subpixel_max_shift_px), but the boundary stays within half a pixel.
      for (int kk : {k - 1, k + 1}) {
        const std::optional<double> r2 = HalfCoverageBoundary(col, kk, o);
        ASSERT_TRUE(r2.has_value()) << s << " " << g << " " << b << " " << kk;
        EXPECT_LE(std::abs(*r2 - b), 0.5) << "sky " << s << " ground " << g << " k " << kk;
      }
    }
  }
}

TEST(HorizonStages, HalfCoverageBoundaryUnderABlackSkyRecoversFromARowOff) {
  // Under a black sky the integer boundary can be a row early (a mixed pixel of a few per cent
  // ground is out of the sky's noise) or late: the levels are read again about the crossing's
  // own edge, and the crossing may lie up to subpixel_max_shift_black_sky_px from k's edge, so
  // the boundary is exact again. Without those rules (another sky) the mixed pixel in a level
  // window biases it.
  const HorizonDetectorOptions o;
  double worst_black = 0, worst_other = 0;
  for (const auto& [s, g] : std::vector<std::pair<double, double>>{{2, 90}, {1, 40}}) {
    for (double b = 40.0; b < 42.0; b += 0.05) {
      const std::vector<double> col = RampColumn(100, b, s, g);
      const int k = static_cast<int>(std::ceil(b));
      for (int kk : {k - 1, k + 1}) {
        const std::optional<double> black = HalfCoverageBoundary(col, kk, o, true);
        const std::optional<double> other = HalfCoverageBoundary(col, kk, o, false);
        ASSERT_TRUE(black.has_value() && other.has_value()) << b << " " << kk;
        worst_black = std::max(worst_black, std::abs(*black - b));
        worst_other = std::max(worst_other, std::abs(*other - b));
      }
    }
  }
  EXPECT_LT(worst_black, 1e-9);
  EXPECT_GT(worst_other, 0.1);  // the bias the black-sky rules remove
  // Each rule is needed: without the re-read the mixed pixel stays in a window.
  HorizonDetectorOptions no_reread;
  no_reread.subpixel_reread_levels_black_sky = false;
  const std::vector<double> col = RampColumn(100, 40.8, 2, 90);
  const std::optional<double> r = HalfCoverageBoundary(col, 40, no_reread, true);
  ASSERT_TRUE(r.has_value());
  EXPECT_GT(std::abs(*r - 40.8), 0.05);
}

TEST(HorizonStages, HalfCoverageBoundaryOfASharpEdgeIsUnbiased) {
  // Area coverage of a sharp edge (pixel v covers [v - 1/2, v + 1/2)): the interpolated crossing
  // is off by at most ~0.09 px, by as much above as below over a uniform sub-pixel position.
  const HorizonDetectorOptions o;
  for (const auto& [s, g] : std::vector<std::pair<double, double>>{{0, 80}, {200, 90}}) {
    double sum = 0, worst = 0;
    int n = 0;
    for (double b = 30.0; b < 31.0; b += 0.01, ++n) {
      std::vector<double> col(80);
      for (int v = 0; v < 80; ++v) col[v] = s + std::clamp(v + 0.5 - b, 0.0, 1.0) * (g - s);
      const std::optional<double> r =
          HalfCoverageBoundary(col, static_cast<int>(std::lround(b + 0.5 - 1e-12)), o);
      ASSERT_TRUE(r.has_value()) << b;
      sum += *r - b;
      worst = std::max(worst, std::abs(*r - b));
    }
    EXPECT_NEAR(sum / n, 0.0, 0.005) << s << " " << g;
    EXPECT_LT(worst, 0.1) << s << " " << g;
  }
}

TEST(HorizonStages, HalfCoverageBoundaryNeedsContrastAndACrossing) {
  HorizonDetectorOptions o;
  EXPECT_FALSE(HalfCoverageBoundary(RampColumn(60, 30.3, 100, 104), 31, o));  // 4 DN < 6 DN
  o.subpixel_min_contrast_dn = 3;
  EXPECT_TRUE(HalfCoverageBoundary(RampColumn(60, 30.3, 100, 104), 31, o));
  // A boundary farther than the search radius from k: no crossing in reach.
  o = {};
  EXPECT_FALSE(HalfCoverageBoundary(RampColumn(60, 20.0, 0, 90), 35, o));
  // No sky or no ground row: nothing.
  EXPECT_FALSE(HalfCoverageBoundary(RampColumn(60, 0.2, 0, 90), 0, o));
  EXPECT_FALSE(HalfCoverageBoundary(RampColumn(60, 59.4, 0, 90), 60, o));
}

TEST(HorizonStages, IntensityRefinementMovesToTheBestSplit) {
  std::vector<float> llr(80);
  for (int i = 0; i < 80; ++i) llr[i] = i < 37 ? 1.0f : -1.0f;  // first ground row 37
  EXPECT_EQ(RefineRowByIntensity(llr, 30, 16, 4, 1.0), 37);
  EXPECT_EQ(RefineRowByIntensity(llr, 45, 16, 4, 1.0), 37);
  EXPECT_EQ(RefineRowByIntensity(llr, 30, 4, 4, 1.0), 34);   // the radius bounds the move
  EXPECT_EQ(RefineRowByIntensity(llr, 36, 16, 4, 3.0), 36);  // gains 2 nats < 3: stays
  EXPECT_EQ(RefineRowByIntensity(llr, 0, 16, 4, 1.0), 0);    // no-sky column: unchanged
  EXPECT_EQ(FirstRowAtOrAbove({0, 1, 5, 30, 2, 40}, 0, 6, 20.0), 3);
  EXPECT_EQ(FirstRowAtOrAbove({0, 1, 5, 30, 2, 40}, 4, 6, 35.0), 5);
  EXPECT_FALSE(FirstRowAtOrAbove({0, 1, 5, 30, 2, 40}, -3, 3, 20.0));
}

// The prefix sums of an llr image (W x H) as the dense stage makes them.
Image<float> PrefixOf(const std::vector<std::vector<float>>& llr_rows) {
  const int h = static_cast<int>(llr_rows.size()), w = static_cast<int>(llr_rows[0].size());
  Image<float> p(w, h + 1);
  for (int x = 0; x < w; ++x) p(x, 0) = 0.0f;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) p(x, y + 1) = p(x, y) + llr_rows[y][x];
  }
  return p;
}

TEST(HorizonStages, SkyConnectivityRemovesUnreachedSkyEvidence) {
  // Column 0: sky, ground, then a sky-like shadow pocket closed off by ground in columns 0-1;
  // column 2 keeps an open path from the top (down), so its evidence stays.
  Image<float> p = PrefixOf({{+1, -1, +1},    //
                             {-1, -1, +1},    //
                             {+2, -1, +1},    // (0, 2): enclosed below ground: removed
                             {-1, -1, -1}});  //
  const Image<float> before = Image<float>::FromView(p.view());
  ApplySkyConnectivity(p.view());
  EXPECT_EQ(p(0, 1), 1.0f);             // the top row's sky is reached
  EXPECT_EQ(p(0, 3) - p(0, 2), 0.0f);   // the pocket's +2 is gone
  EXPECT_EQ(p(0, 4) - p(0, 3), -1.0f);  // ground evidence is never touched
  for (int y = 0; y <= 4; ++y) EXPECT_EQ(p(2, y), before(2, y)) << y;  // bit for bit
  // A pocket joined sideways to a reached run stays.
  Image<float> q = PrefixOf({{-1, +1}, {+1, +1}});
  ApplySkyConnectivity(q.view());
  EXPECT_EQ(q(0, 2) - q(0, 1), 1.0f);
}

TEST(HorizonStages, ColumnSkyConnectivityStopsAtTheFirstBrightGroundPixel) {
  // One column: black sky (grey 2, llr +1), lit ground (grey 90, llr -1), shadow as black as
  // the sky (grey 3, llr +1): the shadow's evidence is removed; a dark ground-like pixel (grey
  // 5) does not start the terrain.
  const std::vector<uint8_t> greys = {2, 5, 2, 90, 3, 3};
  const std::vector<float> llrs = {+1, -1, +1, -1, +1, +1};
  std::vector<std::vector<float>> rows;
  Image<uint8_t> grey(1, 6);
  for (int y = 0; y < 6; ++y) {
    rows.push_back({llrs[y]});
    grey(0, y) = greys[y];
  }
  Image<float> p = PrefixOf(rows);
  ApplyColumnSkyConnectivity(p.view(), grey.view(), SkyTrend{}, 20.0);
  const float expect[7] = {0, 1, 0, 1, 0, 0, 0};
  for (int y = 0; y <= 6; ++y) EXPECT_EQ(p(0, y), expect[y]) << y;
}

TEST(HorizonStages, ModelFitDoesNotDependOnTheThreadCount) {
  std::vector<int> truth;
  const Image<uint8_t> img = SineScene(160, 96, &truth);
  Image<uint8_t> edges(160, 96);
  ComputeEdgeCountReference(img.view(), kDefaultEdgeThreshold, edges.view());
  const HorizonDetectorOptions o;
  const ModelFit serial = FitClassModel(img.view(), edges.view(), o, nullptr);
  ASSERT_TRUE(serial.split_valid);
  for (int threads : {1, 2, 5}) {
    ThreadPool pool(threads);
    const ModelFit f = FitClassModel(img.view(), edges.view(), o, &pool);
    EXPECT_EQ(f.split_valid, serial.split_valid);
    EXPECT_EQ(f.median_curve_row, serial.median_curve_row) << threads;
    EXPECT_EQ(f.model.clear_sky.mean[0], serial.model.clear_sky.mean[0]) << threads;
    EXPECT_EQ(f.model.lit_ground.cov[0], serial.model.lit_ground.cov[0]) << threads;
    EXPECT_EQ(f.model.sky_trend.row_base, serial.model.sky_trend.row_base) << threads;
  }
  // The detector end to end, built under different thread counts: the same curve to the bit.
  SetNumThreads(1);
  const HorizonDetectionResult one = HorizonDetector::Create(o, Backend::kCpu)->Detect(img.view());
  SetNumThreads(3);
  const HorizonDetectionResult three =
      HorizonDetector::Create(o, Backend::kCpu)->Detect(img.view());
  SetNumThreads(0);
  EXPECT_EQ(one.curve.row_px, three.curve.row_px);
  EXPECT_EQ(one.curve.confidence, three.curve.confidence);
}

TEST(HorizonStages, DescribeSkyTellsBlackFromBrightSkies) {
  ModelFit fit;
  fit.model = SkyGroundModel::Prior();
  fit.model.clear_sky.mean[0] = fit.model.cloudy_sky.mean[0] = 5.0 / 255;
  fit.model.lit_ground.mean[0] = fit.model.shadowed_ground.mean[0] = 80.0 / 255;
  const HorizonDetectorOptions o;
  SkyLevels s = DescribeSky(fit, 100, 50, o);
  EXPECT_TRUE(s.black_sky);
  EXPECT_FALSE(s.sky_brighter);
  EXPECT_NEAR(s.mean_dn, 5.0, 1e-9);
  fit.model.clear_sky.mean[0] = fit.model.cloudy_sky.mean[0] = 30.0 / 255;  // dim, not black
  EXPECT_FALSE(DescribeSky(fit, 100, 50, o).black_sky);
  fit.model.clear_sky.mean[0] = fit.model.cloudy_sky.mean[0] = 200.0 / 255;
  s = DescribeSky(fit, 100, 50, o);
  EXPECT_TRUE(s.sky_brighter);
  EXPECT_FALSE(s.black_sky);
}

TEST(HorizonDetector, StageOptionsAreValidated) {
  auto rejects = [](void (*set)(HorizonDetectorOptions&), const char* field) {
    HorizonDetectorOptions o;
    set(o);
    try {
      o.Validate();
      ADD_FAILURE() << field << ": no exception";
    } catch (const InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(field), std::string::npos) << e.what();
    }
  };
  rejects([](HorizonDetectorOptions& o) { o.split_rounds = 0; }, "split_rounds");
  rejects([](HorizonDetectorOptions& o) { o.smooth_sky_edge_density = 0.5; },
          "smooth_sky_edge_density");
  rejects([](HorizonDetectorOptions& o) { o.black_sky_max_dn = 300; }, "black_sky_max_dn");
  rejects([](HorizonDetectorOptions& o) { o.sky_noise_sigmas_ground = -1; },
          "sky_noise_sigmas_ground");
  rejects([](HorizonDetectorOptions& o) { o.subpixel_level_rows = 0; }, "subpixel_level_rows");
  rejects([](HorizonDetectorOptions& o) { o.subpixel_min_contrast_dn = -2; },
          "subpixel_min_contrast_dn");
  rejects([](HorizonDetectorOptions& o) { o.confidence_window_px = 0; }, "confidence_window_px");
}

TEST(HorizonBaselines, FindAClearStep) {
  Image<uint8_t> img(30, 20);
  for (int y = 0; y < 20; ++y) {
    for (int x = 0; x < 30; ++x) img(x, y) = y < 5 + x / 6 ? 200 : 50;
  }
  const std::vector<int> g = GradientBaselineHorizon(img.view());
  const std::vector<int> o = OtsuBaselineHorizon(img.view());
  for (int x = 0; x < 30; ++x) {
    EXPECT_EQ(g[x], 5 + x / 6);
    EXPECT_EQ(o[x], 5 + x / 6);
  }
}

}  // namespace
}  // namespace terranav::horizon
