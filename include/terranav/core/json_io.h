// Camera and stereo-rig JSON (schema in README.md, "File formats"). Readers name the file, the
// field and the value of anything missing, mistyped, non-finite or out of range.
#pragma once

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

}  // namespace terranav
