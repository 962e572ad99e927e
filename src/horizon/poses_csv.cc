// The poses CSV reader (poses_csv.h).
#include "terranav/horizon/poses_csv.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "horizon/internal/text.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/log.h"

namespace terranav::horizon {
namespace {

constexpr double kDeg = M_PI / 180.0;

std::vector<std::string> SplitFields(const std::string& line) {
  std::vector<std::string> out;
  size_t start = 0;
  for (;;) {
    const size_t comma = line.find(',', start);
    out.push_back(Trim(line.substr(start, comma == std::string::npos ? comma : comma - start)));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}

// A field as a finite decimal number (strtod's syntax without hexadecimal, nan or inf).
bool ParseFinite(const std::string& field, double* out) {
  if (field.empty() || field.size() > 64) return false;
  for (char c : field) {
    if (!(std::isdigit(static_cast<unsigned char>(c)) || c == '+' || c == '-' || c == '.' ||
          c == 'e' || c == 'E'))
      return false;
  }
  char* end = nullptr;
  const double v = std::strtod(field.c_str(), &end);
  if (end != field.c_str() + field.size() || !std::isfinite(v)) return false;
  *out = v;
  return true;
}

}  // namespace

std::vector<CameraPose> PosesFromCsvText(const std::string& text, const std::string& source,
                                         double default_height_m) {
  std::istringstream in(text);
  std::string header;
  TN_CHECK(static_cast<bool>(std::getline(in, header)), IoError,
           source << ": empty file (need a header line)");
  const std::vector<std::string> cols = SplitFields(header);
  auto find = [&](const char* name) -> int {
    for (size_t i = 0; i < cols.size(); ++i)
      if (cols[i] == name) return static_cast<int>(i);
    return -1;
  };
  // The new name, else its old one (README.md "Naming rule") with one deprecation line.
  auto find_renamed = [&](const char* name, const char* old_name) -> int {
    const int i = find(name);
    if (i >= 0) return i;
    const int j = find(old_name);
    if (j >= 0) {
      TN_LOG(kWarning, source << ": column '" << old_name
                              << "' is deprecated and will be removed; name it '" << name << "'");
    }
    return j;
  };
  const int ie = find_renamed("east_m", "east"), in_ = find_renamed("north_m", "north");
  const int ih = find("height_m"), iz = find("z_m");
  const int ir = find("roll_deg"), ip = find("pitch_deg"),
            iy = find_renamed("azimuth_deg", "yaw_deg");
  std::string shown = header.substr(0, 120);
  TN_CHECK(ie >= 0 && in_ >= 0, IoError,
           source << ":1: header '" << Trim(shown)
                  << "' must name columns east_m,north_m (optional height_m or z_m, azimuth_deg, "
                     "pitch_deg, roll_deg)");
  TN_CHECK(ih < 0 || iz < 0, IoError, source << ":1: give height_m or z_m, not both");
  std::vector<CameraPose> poses;
  std::string line;
  size_t lineno = 1;
  while (std::getline(in, line)) {
    ++lineno;
    if (Trim(line).empty()) continue;
    const std::string where = source + ":" + std::to_string(lineno);
    TN_CHECK(poses.size() < kMaxPoses, IoError,
             where << ": more than " << kMaxPoses << " poses (the limit of one file)");
    const std::vector<std::string> fields = SplitFields(line);
    TN_CHECK(fields.size() == cols.size(), IoError,
             where << ": " << fields.size() << " fields for " << cols.size() << " columns");
    std::vector<double> v(fields.size());
    for (size_t k = 0; k < fields.size(); ++k) {
      TN_CHECK(ParseFinite(fields[k], &v[k]), IoError,
               where << ": column '" << cols[k] << "' = '" << fields[k].substr(0, 40)
                     << "': expected a finite number");
    }
    CameraPose p;
    p.position.x_m = v[ie];
    p.position.y_m = v[in_];
    p.position.height_m = ih >= 0 ? v[ih] : iz >= 0 ? v[iz] : default_height_m;
    p.position.height_above_ground = iz < 0;
    p.roll_rad = ir >= 0 ? v[ir] * kDeg : 0;
    p.pitch_rad = ip >= 0 ? v[ip] * kDeg : 0;
    p.heading_rad = iy >= 0 ? v[iy] * kDeg : 0;
    poses.push_back(p);
  }
  TN_CHECK(!poses.empty(), IoError, source << ": no poses (a header and no rows)");
  return poses;
}

std::vector<CameraPose> ReadPosesCsv(const std::string& path, double default_height_m) {
  return PosesFromCsvText(ReadFileToString(path), path, default_height_m);
}

}  // namespace terranav::horizon
