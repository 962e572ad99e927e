// terranav_dem_eval DATASET [LABEL=]DEM.tif ... [--json]: issue 12's accuracy table (dem_metrics.h)
// of one or more DEM GeoTIFFs of a simulated lander dataset against its truth, one table per DEM
// (per method), or one JSON object with --json. Not installed: an evaluation tool that reads the
// truth, which no pipeline command may (SPEC.md section 5).
#include <cstdio>
#include <exception>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dem_metrics.h"
#include "terranav/core/error.h"

namespace {

constexpr const char* kUsage =
    "usage: terranav_dem_eval DATASET [LABEL=]DEM.tif [[LABEL=]DEM.tif ...] [--json]\n"
    "  DATASET   a simulated lander dataset (truth.json, truth/terrain.tif, truth/visibility.tif)\n"
    "  DEM.tif   a DEM written by terranav dem (LABEL: the method's name; default the file name)\n"
    "  --json    one JSON object instead of the tables\n";

struct Input {
  std::string label, path;
};

}  // namespace

int main(int argc, char** argv) {
  using namespace terranav;
  std::string dataset;
  std::vector<Input> dems;
  bool json = false;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--json") {
      json = true;
    } else if (a == "-h" || a == "--help") {
      std::fputs(kUsage, stdout);
      return 0;
    } else if (!a.empty() && a[0] == '-') {
      std::fprintf(stderr, "terranav_dem_eval: unknown option %s\n%s", a.c_str(), kUsage);
      return 2;
    } else if (dataset.empty()) {
      dataset = a;
    } else {
      const size_t eq = a.find('=');
      Input in;
      in.path = eq == std::string::npos ? a : a.substr(eq + 1);
      in.label = eq == std::string::npos ? a.substr(a.find_last_of('/') + 1) : a.substr(0, eq);
      dems.push_back(in);
    }
  }
  if (dataset.empty() || dems.empty()) {
    std::fputs(kUsage, stderr);
    return 2;
  }
  try {
    const site::dem_eval::DemTruth truth = site::dem_eval::ReadDemTruth(dataset);
    nlohmann::json out = {{"dataset", dataset}, {"methods", nlohmann::json::array()}};
    for (const Input& in : dems) {
      const terrain::SiteDem dem = terrain::ReadSiteDemGeoTiff(in.path);
      const site::dem_eval::DemMetrics m = site::dem_eval::EvaluateDem(dem, truth);
      if (json) {
        nlohmann::json j = nlohmann::json::parse(site::dem_eval::DemMetricsJson(m));
        j["method"] = in.label;
        j["dem"] = in.path;
        j["posting_m"] = dem.grid.posting_m;
        out["methods"].push_back(j);
      } else {
        std::printf("%s (DEM %s, posting %.3f m, %dx%d cells)\n", in.label.c_str(), in.path.c_str(),
                    dem.grid.posting_m, dem.grid.width, dem.grid.height);
        std::fputs(site::dem_eval::FormatDemTable(in.label, m).c_str(), stdout);
        std::fputs("\n", stdout);
      }
    }
    if (json) std::printf("%s\n", out.dump(1).c_str());
  } catch (const InvalidArgument& e) {
    std::fprintf(stderr, "terranav_dem_eval: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "terranav_dem_eval: %s\n", e.what());
    return 3;
  }
  return 0;
}
