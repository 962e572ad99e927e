#include "terranav/core/json_io.h"

#include <cmath>
#include <nlohmann/json.hpp>

#include "terranav/core/error.h"
#include "terranav/core/image_io.h"

namespace terranav {
namespace {

using nlohmann::json;

// Context for error messages: the file and the dotted path of the object being read.
struct Where {
  const std::string& source;
  std::string path;
  std::string Field(const std::string& f) const { return path.empty() ? f : path + "." + f; }
};

const json& Require(const json& j, const Where& w, const std::string& field) {
  TN_CHECK(
      j.is_object(), IoError,
      w.source << ": field '" << (w.path.empty() ? "(root)" : w.path) << "' must be an object");
  auto it = j.find(field);
  TN_CHECK(it != j.end(), IoError, w.source << ": missing field '" << w.Field(field) << "'");
  return *it;
}

double ReadNumber(const json& j, const Where& w, const std::string& field) {
  const json& v = Require(j, w, field);
  TN_CHECK(
      v.is_number(), IoError,
      w.source << ": field '" << w.Field(field) << "' = " << v.dump() << ": expected a number");
  const double d = v.get<double>();
  TN_CHECK(std::isfinite(d), IoError,
           w.source << ": field '" << w.Field(field) << "' = " << d << ": must be finite");
  return d;
}

int ReadPositiveInt(const json& j, const Where& w, const std::string& field) {
  const json& v = Require(j, w, field);
  TN_CHECK(v.is_number_integer() && v.get<long long>() > 0 && v.get<long long>() < (1 << 30),
           IoError,
           w.source << ": field '" << w.Field(field) << "' = " << v.dump()
                    << ": expected a positive integer");
  return v.get<int>();
}

double ReadOptionalNumber(const json& j, const Where& w, const std::string& field, double dflt) {
  if (!j.contains(field)) return dflt;
  return ReadNumber(j, w, field);
}

std::vector<double> ReadArray(const json& j, const Where& w, const std::string& field, size_t n) {
  const json& v = Require(j, w, field);
  TN_CHECK(v.is_array() && v.size() == n, IoError,
           w.source << ": field '" << w.Field(field) << "' = " << v.dump()
                    << ": expected an array of " << n << " numbers");
  std::vector<double> out;
  for (size_t i = 0; i < n; ++i) {
    TN_CHECK(v[i].is_number() && std::isfinite(v[i].get<double>()), IoError,
             w.source << ": field '" << w.Field(field) << "[" << i << "]' = " << v[i].dump()
                      << ": expected a finite number");
    out.push_back(v[i].get<double>());
  }
  return out;
}

PinholeCamera CameraFromJson(const json& j, const Where& w) {
  PinholeCamera c;
  c.width = ReadPositiveInt(j, w, "width");
  c.height = ReadPositiveInt(j, w, "height");
  c.fx = ReadNumber(j, w, "fx");
  c.fy = ReadNumber(j, w, "fy");
  c.cx = ReadNumber(j, w, "cx");
  c.cy = ReadNumber(j, w, "cy");
  TN_CHECK(c.fx > 0, IoError,
           w.source << ": field '" << w.Field("fx") << "' = " << c.fx << ": must be > 0");
  TN_CHECK(c.fy > 0, IoError,
           w.source << ": field '" << w.Field("fy") << "' = " << c.fy << ": must be > 0");
  if (j.contains("distortion")) {
    const json& d = j["distortion"];
    Where wd{w.source, w.Field("distortion")};
    TN_CHECK(d.is_object(), IoError,
             w.source << ": field '" << wd.path << "' = " << d.dump() << ": expected an object");
    c.distortion.k1 = ReadOptionalNumber(d, wd, "k1", 0);
    c.distortion.k2 = ReadOptionalNumber(d, wd, "k2", 0);
    c.distortion.p1 = ReadOptionalNumber(d, wd, "p1", 0);
    c.distortion.p2 = ReadOptionalNumber(d, wd, "p2", 0);
    c.distortion.k3 = ReadOptionalNumber(d, wd, "k3", 0);
  }
  return c;
}

json CameraToJson(const PinholeCamera& c) {
  return json{{"width", c.width},
              {"height", c.height},
              {"fx", c.fx},
              {"fy", c.fy},
              {"cx", c.cx},
              {"cy", c.cy},
              {"distortion",
               {{"k1", c.distortion.k1},
                {"k2", c.distortion.k2},
                {"p1", c.distortion.p1},
                {"p2", c.distortion.p2},
                {"k3", c.distortion.k3}}}};
}

// Where the parser is: one frame per open object (its current key) or array (the index of the
// element being read), kept by nlohmann's parser callback, for the messages of ParseJsonText.
class JsonPosition {
 public:
  bool Event(json::parse_event_t event, const json& parsed) {
    using E = json::parse_event_t;
    switch (event) {
      case E::object_start:
        frames_.push_back(Frame{false, 0, ""});
        break;
      case E::array_start:
        frames_.push_back(Frame{true, 0, ""});
        break;
      case E::key:
        if (!frames_.empty()) frames_.back().key = parsed.get<std::string>();
        break;
      case E::object_end:
      case E::array_end:
        if (!frames_.empty()) frames_.pop_back();
        Advance();
        break;
      case E::value:
        Advance();
        break;
    }
    return true;
  }
  std::string Name() const {
    std::string out;
    for (const Frame& f : frames_) {
      if (f.is_array) {
        out.append("[").append(std::to_string(f.index)).append("]");
      } else if (!f.key.empty()) {
        if (!out.empty()) out.append(".");
        out.append(f.key);
      }
    }
    return out.empty() ? "(root)" : out;
  }

 private:
  struct Frame {
    bool is_array;
    size_t index;
    std::string key;
  };
  void Advance() {
    if (!frames_.empty() && frames_.back().is_array) ++frames_.back().index;
  }
  std::vector<Frame> frames_;
};

// nlohmann's message without its "[json.exception.<kind>.<id>] " prefix.
std::string WithoutPrefix(const char* what) {
  std::string s(what);
  const size_t close = s.find("] ");
  return s.rfind("[json.exception.", 0) == 0 && close != std::string::npos ? s.substr(close + 2)
                                                                           : s;
}

}  // namespace

json ParseJsonText(const std::string& text, const std::string& source) {
  JsonPosition position;
  try {
    return json::parse(text, [&](int, json::parse_event_t event, json& parsed) {
      return position.Event(event, parsed);
    });
  } catch (const json::parse_error& e) {
    TN_THROW(IoError, source << ": malformed JSON at byte " << e.byte << " (field '"
                             << position.Name() << "'): " << WithoutPrefix(e.what()));
  } catch (const json::exception& e) {  // out_of_range 406: a number beyond double's range
    TN_THROW(IoError, source << ": field '" << position.Name() << "': " << WithoutPrefix(e.what()));
  }
}

namespace {

json Parse(const std::string& text, const std::string& source) {
  return ParseJsonText(text, source);
}

}  // namespace

// The decoded values' ranges are the types' own (PinholeCamera/StereoRig::Validate); in a file
// they are an IoError naming the file.
namespace {
template <typename T>
T Validated(T value, const std::string& source, const char* name) {
  try {
    value.Validate(name);
  } catch (const InvalidArgument& e) {
    TN_THROW(IoError, source << ": " << e.what());
  }
  return value;
}
}  // namespace

PinholeCamera CameraFromJsonText(const std::string& text, const std::string& source) {
  const json j = Parse(text, source);
  return Validated(CameraFromJson(j, Where{source, ""}), source, "camera");
}

StereoRig RigFromJsonText(const std::string& text, const std::string& source) {
  const json j = Parse(text, source);
  StereoRig rig;
  rig.left = CameraFromJson(Require(j, Where{source, ""}, "left"), Where{source, "left"});
  rig.right = CameraFromJson(Require(j, Where{source, ""}, "right"), Where{source, "right"});
  const json& t = Require(j, Where{source, ""}, "right_from_left");
  Where wt{source, "right_from_left"};
  const std::vector<double> q = ReadArray(t, wt, "rotation_wxyz", 4);
  const std::vector<double> tr = ReadArray(t, wt, "translation_m", 3);
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  TN_CHECK(std::abs(norm - 1.0) < 1e-6, IoError,
           source << ": field 'right_from_left.rotation_wxyz' has norm " << norm
                  << ": must be a unit quaternion (|q| = 1 within 1e-6)");
  rig.right_from_left =
      Rigid3d(Eigen::Quaterniond(q[0], q[1], q[2], q[3]), Eigen::Vector3d(tr[0], tr[1], tr[2]));
  TN_CHECK(rig.BaselineM() > 0, IoError,
           source << ": field 'right_from_left.translation_m' = [0,0,0]: baseline must be > 0");
  return Validated(rig, source, "rig");
}

std::string CameraToJsonText(const PinholeCamera& camera) {
  return CameraToJson(camera).dump(2) + "\n";
}

std::string RigToJsonText(const StereoRig& rig) {
  const Eigen::Quaterniond& q = rig.right_from_left.rotation();
  const Eigen::Vector3d& t = rig.right_from_left.translation();
  json j{{"left", CameraToJson(rig.left)},
         {"right", CameraToJson(rig.right)},
         {"right_from_left",
          {{"rotation_wxyz", {q.w(), q.x(), q.y(), q.z()}},
           {"translation_m", {t.x(), t.y(), t.z()}}}}};
  return j.dump(2) + "\n";
}

PinholeCamera ReadCameraJson(const std::string& path) {
  return CameraFromJsonText(ReadFileToString(path), path);
}
StereoRig ReadRigJson(const std::string& path) {
  return RigFromJsonText(ReadFileToString(path), path);
}
void WriteCameraJson(const std::string& path, const PinholeCamera& camera) {
  camera.Validate(path);
  WriteFileAtomic(path, CameraToJsonText(camera));
}
void WriteRigJson(const std::string& path, const StereoRig& rig) {
  rig.Validate(path);
  WriteFileAtomic(path, RigToJsonText(rig));
}

}  // namespace terranav
