// Rover model and its JSON file (terranav/plan/rover.h; README.md, "Rover JSON").
#include "terranav/plan/rover.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/json_io.h"

namespace terranav::plan {

double RoverModel::RollLimitRad() const { return std::atan2(0.5 * track_m, cg_height_m); }
double RoverModel::PitchLimitRad() const { return std::atan2(0.5 * wheelbase_m, cg_height_m); }

terrain::ChassisGeometry RoverModel::Chassis() const {
  terrain::ChassisGeometry c;
  c.wheelbase_m = wheelbase_m;
  c.track_m = track_m;
  // The plane itself may be as steep as the larger tip-over limit; the planner and the drive
  // judge roll and pitch separately.
  c.max_tilt_rad = std::min(std::max(RollLimitRad(), PitchLimitRad()), M_PI / 2 - 1e-6);
  return c;
}

void RoverModel::Validate() const {
  TN_OPTIONS_SCOPE("RoverModel");
  TN_CHECK_OPTION_GT(length_m, 0);
  TN_CHECK_OPTION_GT(width_m, 0);
  TN_CHECK_OPTION(wheelbase_m > 0 && wheelbase_m <= length_m, wheelbase_m,
                  "must be in (0, length_m=" << length_m << "]");
  TN_CHECK_OPTION(track_m > 0 && track_m <= width_m, track_m,
                  "must be in (0, width_m=" << width_m << "]");
  TN_CHECK_OPTION_GT(clearance_m, 0);
  TN_CHECK_OPTION_GT(max_step_m, 0);
  TN_CHECK_OPTION(max_slope_rad > 0 && max_slope_rad < M_PI / 2, max_slope_rad,
                  "must be in (0, pi/2)");
  TN_CHECK_OPTION_GT(cg_height_m, 0);
  TN_CHECK_OPTION_GT(mass_kg, 0);
  TN_CHECK_OPTION_GE(rolling_resistance, 0);
  TN_CHECK_OPTION_GE(tether_max_length_m, 0);
  TN_CHECK(tether_attachment_m.allFinite(), InvalidArgument,
           "RoverModel.tether_attachment_m: must be finite");
}

namespace {

using nlohmann::json;

double Number(const json& j, const std::string& path, const char* key) {
  TN_CHECK(j.contains(key), IoError, path << ": field '" << key << "' is missing");
  TN_CHECK(j[key].is_number(), IoError,
           path << ": field '" << key << "'=" << j[key].dump() << " must be a number");
  return j[key].get<double>();
}

}  // namespace

RoverModel ReadRoverJson(const std::string& path) {
  const json j = ParseJsonText(ReadFileToString(path), path);
  TN_CHECK(j.is_object() && j.value("format", "") == "terranav-rover", IoError,
           path << ": field 'format' must be \"terranav-rover\"");
  TN_CHECK(j.value("version", 0) == 1, IoError,
           path << ": field 'version'=" << j.value("version", json()).dump() << " must be 1");
  RoverModel r;
  r.name = j.value("name", std::string("rover"));
  r.length_m = Number(j, path, "length_m");
  r.width_m = Number(j, path, "width_m");
  r.wheelbase_m = Number(j, path, "wheelbase_m");
  r.track_m = Number(j, path, "track_m");
  r.clearance_m = Number(j, path, "clearance_m");
  r.max_step_m = Number(j, path, "max_step_m");
  r.max_slope_rad = Number(j, path, "max_slope_deg") * M_PI / 180;
  r.cg_height_m = Number(j, path, "cg_height_m");
  r.mass_kg = Number(j, path, "mass_kg");
  r.rolling_resistance = Number(j, path, "rolling_resistance");
  TN_CHECK(j.contains("turn_in_place") && j["turn_in_place"].is_boolean(), IoError,
           path << ": field 'turn_in_place' must be true or false");
  r.turn_in_place = j["turn_in_place"].get<bool>();
  if (j.contains("tether") && !j["tether"].is_null()) {
    const json& t = j["tether"];
    TN_CHECK(t.is_object(), IoError, path << ": field 'tether' must be an object or null");
    r.tether_max_length_m = Number(t, path + " tether", "max_length_m");
    TN_CHECK(t.contains("attachment_m") && t["attachment_m"].is_array() &&
                 t["attachment_m"].size() == 2 && t["attachment_m"][0].is_number() &&
                 t["attachment_m"][1].is_number(),
             IoError, path << ": field 'tether.attachment_m' must be [x, y] in metres");
    r.tether_attachment_m = {t["attachment_m"][0].get<double>(),
                             t["attachment_m"][1].get<double>()};
  }
  try {
    r.Validate();
  } catch (const InvalidArgument& e) {
    TN_THROW(IoError, path << ": " << e.what());
  }
  return r;
}

}  // namespace terranav::plan
