// Bucketed Harris corners with sub-pixel refinement (features/corners.h).
#include "terranav/features/corners.h"

#include <algorithm>
#include <opencv2/imgproc.hpp>

#include "terranav/core/error.h"
#include "terranav/core/opencv.h"

namespace terranav::features {

void CornerOptions::Validate() const {
  TN_OPTIONS_SCOPE("CornerOptions");
  TN_CHECK_OPTION_GE(max_corners, 1);
  TN_CHECK_OPTION_IN(grid_cols, 1, 256);
  TN_CHECK_OPTION_IN(grid_rows, 1, 256);
  TN_CHECK_OPTION(quality_level > 0 && quality_level < 1, quality_level, "must be in (0, 1)");
  TN_CHECK_OPTION_GT(min_distance_px, 0);
  TN_CHECK_OPTION(block_size_px >= 3 && block_size_px % 2 == 1, block_size_px,
                  "must be odd and >= 3");
  TN_CHECK_OPTION(harris_k > 0 && harris_k < 0.25, harris_k, "must be in (0, 0.25)");
  TN_CHECK_OPTION_IN(subpix_half_window_px, 1, 32);
  TN_CHECK_OPTION_GE(border_px, 0);
}

std::vector<Eigen::Vector2d> DetectHarrisCorners(ImageView<const uint8_t> image,
                                                 const CornerOptions& o) {
  o.Validate();
  TN_CHECK(image.channels() == 1, InvalidArgument,
           "DetectHarrisCorners: image must have one channel, has " << image.channels());
  std::vector<Eigen::Vector2d> out;
  const int x0 = o.border_px, y0 = o.border_px;
  const int w = image.width() - 2 * o.border_px, h = image.height() - 2 * o.border_px;
  if (w < o.grid_cols || h < o.grid_rows) return out;
  const cv::Mat mat = ToCvMat(image);
  const int per_bucket = std::max(1, o.max_corners / (o.grid_cols * o.grid_rows));
  std::vector<cv::Point2f> all;
  for (int gy = 0; gy < o.grid_rows; ++gy) {
    for (int gx = 0; gx < o.grid_cols; ++gx) {
      const int bx0 = x0 + gx * w / o.grid_cols, bx1 = x0 + (gx + 1) * w / o.grid_cols;
      const int by0 = y0 + gy * h / o.grid_rows, by1 = y0 + (gy + 1) * h / o.grid_rows;
      // The response is computed on the bucket grown by the structure tensor's reach, so that
      // corners near a bucket's edge see the same neighbourhood as anywhere else; only corners
      // inside the bucket proper are kept (the mask).
      const int pad = o.block_size_px;
      const cv::Rect roi(std::max(0, bx0 - pad), std::max(0, by0 - pad), 0, 0);
      const int rx1 = std::min(image.width(), bx1 + pad), ry1 = std::min(image.height(), by1 + pad);
      const cv::Rect grown(roi.x, roi.y, rx1 - roi.x, ry1 - roi.y);
      cv::Mat mask = cv::Mat::zeros(grown.size(), CV_8U);
      mask(cv::Rect(bx0 - grown.x, by0 - grown.y, bx1 - bx0, by1 - by0)).setTo(255);
      std::vector<cv::Point2f> pts;
      cv::goodFeaturesToTrack(mat(grown), pts, per_bucket, o.quality_level, o.min_distance_px, mask,
                              o.block_size_px, /*useHarrisDetector=*/true, o.harris_k);
      for (const cv::Point2f& p : pts) all.emplace_back(p.x + grown.x, p.y + grown.y);
    }
  }
  if (all.empty()) return out;
  const cv::Size half(o.subpix_half_window_px, o.subpix_half_window_px);
  // 40 iterations or 0.001 px: far below the corners' own noise (~0.1 px).
  cv::cornerSubPix(mat, all, half, cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 40, 0.001));
  out.reserve(all.size());
  for (const cv::Point2f& p : all) {
    // cornerSubPix may walk a weak corner out of its window; such a corner is dropped rather
    // than kept at an arbitrary place near the border.
    if (p.x < o.border_px || p.y < o.border_px || p.x > image.width() - 1 - o.border_px ||
        p.y > image.height() - 1 - o.border_px)
      continue;
    out.emplace_back(p.x, p.y);
  }
  return out;
}

}  // namespace terranav::features
