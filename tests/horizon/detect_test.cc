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

#include "horizon/internal/detect_stages.h"
#include "terranav/core/image_io.h"
#include "terranav/core/opencv.h"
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
