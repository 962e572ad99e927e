// Visual odometry per frame at the rover camera's 1388x1038 and at half size (694x519), ORB and
// SIFT, with its stages as counters (ms), next to the dense stereo matcher (fast CPU path) on the
// same pair. Cases: width, height, features (0 ORB, 1 SIFT), depth (0 disparity map, 1 left-right
// keypoint matching). Frames: KITTI sequence 06 frames 0-1 of ../shared/data resampled to each size
// (the intrinsics scaled with them), so that the texture is a real scene's.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "terranav/core/opencv.h"
#include "terranav/nav/track.h"
#include "terranav/nav/visual_odometry.h"
#include "terranav/stereo/stereo_matcher.h"

namespace terranav::nav {
namespace {

std::string DataDir() {
  const char* d = std::getenv("TERRANAV_DATA_DIR");
  return d ? d : std::string(TERRANAV_SOURCE_DIR) + "/../shared/data";
}

struct Frames {
  StereoRig rig;
  Image<uint8_t> left[2], right[2];
  Image<float> disparity_px[2];  // the dense matcher's maps, made before any timing
};

Frames Load(int width, int height) {
  const KittiSequence seq = ReadKittiSequence(DataDir() + "/kitti-odometry-seq06-vs1");
  Frames f;
  const double sx = static_cast<double>(width) / seq.rig.left.width;
  const double sy = static_cast<double>(height) / seq.rig.left.height;
  PinholeCamera c = seq.rig.left;
  c.width = width;
  c.height = height;
  c.fx *= sx;
  c.cx = (c.cx + 0.5) * sx - 0.5;
  c.fy *= sy;
  c.cy = (c.cy + 0.5) * sy - 0.5;
  f.rig.left = f.rig.right = c;
  f.rig.right_from_left = seq.rig.right_from_left;
  for (int i = 0; i < 2; ++i) {
    for (int side = 0; side < 2; ++side) {
      const cv::Mat src =
          cv::imread(side ? seq.right_images[i] : seq.left_images[i], cv::IMREAD_GRAYSCALE);
      cv::Mat dst;
      cv::resize(src, dst, cv::Size(width, height), 0, 0, cv::INTER_LINEAR);
      (side ? f.right : f.left)[i] = Image<uint8_t>::FromView(FromCvMat<const uint8_t>(dst));
    }
  }
  stereo::StereoMatcherOptions so;
  so.num_disparities = 128;
  auto m = stereo::StereoMatcher::Create(so, Backend::kCpu);
  for (int i = 0; i < 2; ++i) {
    Image<int16_t> q4(width, height);
    m->Compute(f.left[i], f.right[i], q4);
    f.disparity_px[i] = stereo::DisparityQ4ToFloat(q4);
  }
  return f;
}

void BM_VisualOdometry(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const FeatureType features = state.range(2) ? FeatureType::kSift : FeatureType::kOrb;
  const DepthSource depth = state.range(3) ? DepthSource::kStereoMatch : DepthSource::kDisparityMap;
  const Frames f = Load(width, height);
  VisualOdometryOptions o;
  o.features = features;
  o.depth = depth;
  VisualOdometry vo(f.rig, o);
  TimingReport stages;
  int frames = 0, tracked = 0;
  int k = 0;
  for (auto _ : state) {
    StereoFrameInput in;
    in.left = f.left[k % 2];
    in.right = f.right[k % 2];
    in.disparity_px = f.disparity_px[k % 2];
    in.time_s = 0.1 * k;
    const VisualOdometryResult r = vo.Process(in);
    ++k;
    if (r.status == FrameStatus::kFirst) continue;  // the first frame has no motion stages
    tracked += r.status == FrameStatus::kTracked;
    ++frames;
    for (const StageTiming& s : r.diagnostics.timing.stages()) stages.Add(s.stage, s.ms);
  }
  for (const StageTiming& s : stages.stages()) {
    state.counters[s.stage + "_ms"] = s.ms / std::max(1, frames);
  }
  state.counters["tracked_share"] = frames ? static_cast<double>(tracked) / frames : 0;
  state.SetLabel(FeatureTypeName(features) + ", depth " + DepthSourceName(depth) +
                 (depth == DepthSource::kDisparityMap ? " (matcher time not included)" : ""));
}

void BM_StereoMatcher(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0)), height = static_cast<int>(state.range(1));
  const Frames f = Load(width, height);
  stereo::StereoMatcherOptions o;
  o.num_disparities = 128;
  auto m = stereo::StereoMatcher::Create(o, Backend::kCpu);
  Image<int16_t> disp(width, height);
  m->Compute(f.left[0], f.right[0], disp);  // warm-up
  for (auto _ : state) m->Compute(f.left[0], f.right[0], disp);
  state.SetLabel("stereo matcher, fast cpu, 128 disparities");
}

BENCHMARK(BM_VisualOdometry)
    ->Args({1388, 1038, 0, 0})
    ->Args({694, 519, 0, 0})
    ->Args({1388, 1038, 0, 1})
    ->Args({694, 519, 0, 1})
    ->Args({1388, 1038, 1, 0})
    ->Args({694, 519, 1, 0})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);
BENCHMARK(BM_StereoMatcher)
    ->Args({1388, 1038})
    ->Args({694, 519})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

}  // namespace
}  // namespace terranav::nav

BENCHMARK_MAIN();
