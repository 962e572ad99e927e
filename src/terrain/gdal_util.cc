#include "terrain/internal/gdal_util.h"

#include <filesystem>
#include <mutex>

#include "terranav/core/error.h"
#include "terranav/core/log.h"
#include "terranav/terrain/dem_reader.h"

namespace terranav::terrain {

namespace {
void RouteGdalMessage(CPLErr level, CPLErrorNum, const char* msg) {
  if (level >= CE_Failure) {
    TN_LOG(kDebug, "GDAL: " << msg);  // failures surface as exceptions that quote the message
  } else if (level == CE_Warning) {
    TN_LOG(kDebug, "GDAL warning: " << msg);
  }
}
}  // namespace

void InitGdal() {
  static std::once_flag once;
  std::call_once(once, [] {
    GDALAllRegister();
    CPLSetErrorHandler(RouteGdalMessage);
  });
}

std::string LastGdalError() {
  const char* m = CPLGetLastErrorMsg();
  return (m != nullptr && *m != '\0') ? std::string(m) : std::string("no message");
}

namespace internal {

std::unique_ptr<GDALDataset> OpenRaster(const std::string& path) {
  InitGdal();
  std::error_code ec;
  // GDAL's virtual file systems (/vsizip/, /vsicurl/, ...) are not on the local disk.
  TN_CHECK(path.rfind("/vsi", 0) == 0 || std::filesystem::exists(path, ec), IoError,
           path << ": no such file");
  CPLErrorReset();
  GDALDataset* ds = GDALDataset::Open(path.c_str(), GDAL_OF_RASTER | GDAL_OF_READONLY);
  TN_CHECK(ds != nullptr, IoError,
           path << ": not a raster GDAL can read (" << LastGdalError() << ")");
  std::unique_ptr<GDALDataset> out(ds);
  TN_CHECK(out->GetRasterCount() >= 1, IoError, path << ": has no raster band");
  return out;
}

}  // namespace internal
}  // namespace terranav::terrain
