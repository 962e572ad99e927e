// One horizon curve for detection, rendering, the CLI's CSVs and localization (README.md
// "Horizon curves"): per image column the row where sky meets ground, in pixel-centre
// coordinates (ARCHITECTURE.md, Conventions), with named sentinels, and per column the azimuth and
// elevation of the boundary point once a camera and its orientation are given.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/transform.h"

namespace terranav::horizon {

// Row coordinate: pixel-centre rows (ARCHITECTURE.md, Conventions), as floats: row v is the centre
// of the v-th pixel row, which covers [v - 0.5, v + 0.5); the top edge of the image is -0.5 and the
// bottom edge height - 0.5. A boundary row b says: pixel (u, v) is sky iff v < b, i.e. iff more
// than half of the pixel lies above the boundary. A column without a boundary holds a sentinel;
// both are infinities, so `v < b` still classifies every pixel (kNoSky: none is sky; kNoGround: all
// are), and +-0.5 conversions keep them.
struct HorizonCurve {
  static constexpr float kNoSky = -std::numeric_limits<float>::infinity();    // all ground
  static constexpr float kNoGround = std::numeric_limits<float>::infinity();  // all sky

  int width = 0, height = 0;  // the image's size [px]
  // Per column: the boundary row [px], in [-0.5, height - 0.5], or kNoSky / kNoGround.
  std::vector<float> row_px;
  // Empty, or per column the detector's confidence in [0, 1] (rendered curves have none).
  std::vector<float> confidence;
  // Empty, or per column (filled by SetCurveAngles) the direction of the boundary point
  // (u, row_px[u]): azimuth clockwise from north (+y) in (-pi, pi] and elevation above the local
  // horizontal [rad]; NaN in a column holding a sentinel.
  std::vector<double> azimuth_rad, elevation_rad;
  // Rendered curves: the absolute eye height used [m]; NaN for detected curves.
  double eye_z_m = std::numeric_limits<double>::quiet_NaN();

  bool HasSky(size_t u) const { return row_px[u] != kNoSky; }
  bool HasGround(size_t u) const { return row_px[u] != kNoGround; }
  bool HasBoundary(size_t u) const { return std::isfinite(row_px[u]); }
  bool HasAngles() const { return !azimuth_rad.empty(); }
  // The first ground pixel of column u: the smallest v with v >= row_px[u], in [0, height].
  int FirstGroundRow(size_t u) const;
};

// Pixel-edge rows (0 the top edge, pixel v covering [v, v + 1)) <-> pixel-centre rows; the
// sentinels map to themselves.
inline float CentreRowFromEdgeRow(float edge_row) { return edge_row - 0.5f; }
inline float EdgeRowFromCentreRow(float centre_row) { return centre_row + 0.5f; }

// The curve of a sky mask (nonzero = sky): per column the boundary above its first ground pixel
// v0 (row v0 - 0.5), kNoSky when v0 = 0 and kNoGround when the column is all sky.
HorizonCurve HorizonCurveFromFirstGroundRows(const std::vector<int>& first_ground_row, int height);

// Fills curve.azimuth_rad / elevation_rad for camera oriented by world_from_camera (camera
// x right, y down, z forward -> site x east, y north, z up; only the rotation is used). Throws
// InvalidArgument when the camera's size differs from the curve's.
void SetCurveAngles(HorizonCurve& curve, const PinholeCamera& camera,
                    const Rigid3d& world_from_camera);

// 255 = sky, 0 = ground, curve.width x curve.height.
Image<uint8_t> SkyMaskFromCurve(const HorizonCurve& curve);

// The horizon CSV of every command (README.md "Horizon CSVs"), written atomically:
//   [pose,]column,row_px,confidence,azimuth_deg,elevation_deg
// `pose` (the curve's index) only when there are several curves; row_px with 3 decimals, "-inf"
// for kNoSky and "inf" for kNoGround; "nan" where a curve has no confidence or no angles.
void WriteHorizonCurveCsv(const std::string& path, const std::vector<HorizonCurve>& curves);
void WriteHorizonCurveCsv(const std::string& path, const HorizonCurve& curve);
// Reads that CSV back (width from the columns, height = `height`); throws IoError naming the
// line on a malformed file. Angles and confidences are read where the file has them.
std::vector<HorizonCurve> ReadHorizonCurveCsv(const std::string& path, int height);

}  // namespace terranav::horizon
