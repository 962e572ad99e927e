// The poses CSV of `terranav horizon render --poses` (README.md, "Poses CSV"): a header naming
// the columns, then one camera pose per line.
#pragma once

#include <string>
#include <vector>

#include "terranav/horizon/render.h"

namespace terranav::horizon {

// Required columns east_m, north_m (map or local metres); optional height_m (above ground,
// default `default_height_m`) or z_m (absolute), azimuth_deg (of the optical axis, clockwise
// from north), pitch_deg, roll_deg (default 0). The names before the naming rule (east, north,
// yaw_deg) are read with one deprecation line each. Blank lines are skipped. Anything wrong with
// the file's content (header, a field that is not a finite number, a row with the wrong number
// of fields, no rows, more than kMaxPoses rows) is an IoError naming the file, the line, the
// column and the value.
std::vector<CameraPose> PosesFromCsvText(const std::string& text, const std::string& source,
                                         double default_height_m);
std::vector<CameraPose> ReadPosesCsv(const std::string& path, double default_height_m);

// Rows one poses file may hold: each pose renders a full horizon (a camera curve or a profile
// of 3600 azimuths), so a million is hours of work on any device; a file that long is a mistake.
inline constexpr size_t kMaxPoses = 1000000;

}  // namespace terranav::horizon
