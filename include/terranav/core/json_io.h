// Camera and stereo-rig JSON (schema in README.md, "File formats"). Readers name the file, the
// field and the value of anything missing, mistyped, non-finite or out of range.
#pragma once

#include <nlohmann/json_fwd.hpp>
#include <string>

#include "terranav/core/camera.h"

namespace terranav {

PinholeCamera ReadCameraJson(const std::string& path);
void WriteCameraJson(const std::string& path, const PinholeCamera& camera);
StereoRig ReadRigJson(const std::string& path);
void WriteRigJson(const std::string& path, const StereoRig& rig);

// The same, from and to text; `source` names the input in error messages.
PinholeCamera CameraFromJsonText(const std::string& text, const std::string& source);
StereoRig RigFromJsonText(const std::string& text, const std::string& source);
std::string CameraToJsonText(const PinholeCamera& camera);
std::string RigToJsonText(const StereoRig& rig);

// The one JSON parser of every reader (camera, rig, dataset manifest, tile pyramid index):
// nlohmann-json, with its failures made IoErrors that name `source` and the field being read
// when the text broke off, e.g. `rig.json: field 'left.fx': number overflow parsing '1e400'`
// (a number beyond double's range) or `index.json: malformed JSON at byte 17 (field 'levels[0]')`.
nlohmann::json ParseJsonText(const std::string& text, const std::string& source);

}  // namespace terranav
