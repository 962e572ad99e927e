// terranav dem MANIFEST -o dem.tif [--head head.json] [--resolution-m 0.02]
//   [--bounds-m xmin,ymin,xmax,ymax] [--mesh mesh.obj] [--ply mesh.ply] [--hillshade dem.png]
//   [--relief relief.png] [--backend auto|cpu|vulkan|cpu-reference]
//   [--method vertical-line|gridding] [--max-cells N] [--json]
// The lander's site DEM from one acquisition (site/lander_dem.h; README.md "Lander site DEM"):
// observations only (raw images, encoder readings, a head model), never the dataset's truth.
#include <chrono>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli_common.h"
#include "commands.h"
#include "terranav/core/dataset.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/output_transaction.h"
#include "terranav/site/lander_dem.h"
#include "terranav/site/mesh.h"
#include "terranav/terrain/site_dem.h"

namespace terranav::cli {
namespace {

struct DemArgs {
  std::string manifest, out, head, bounds, mesh, ply, hillshade, relief;
  double resolution_m = site::LanderDemOptions{}.posting_m;
  double max_range_m = site::LanderDemOptions{}.max_range_m;
  double band_min_m = site::LanderDemOptions{}.band_min_m;
  double band_max_m = site::LanderDemOptions{}.band_max_m;
  double rectify_alpha = site::LanderDemOptions{}.rectify.alpha;
  int texture_size_px = site::MeshOptions{}.texture_size_px;
  std::string backend = "auto";
  std::string method = "vertical-line";
  // Most DEM cells (LanderDemOptions::max_cells and its reason): 2^26.
  double max_cells = static_cast<double>(site::LanderDemOptions{}.max_cells);
  bool json = false;
};

// "xmin,ymin,xmax,ymax" in metres: four finite numbers, xmin < xmax, ymin < ymax.
std::array<double, 4> ParseBounds(const std::string& text) {
  std::array<double, 4> b{};
  std::stringstream is(text);
  std::string item;
  int n = 0;
  while (std::getline(is, item, ',')) {
    TN_CHECK(n < 4, InvalidArgument,
             "--bounds-m=" << text << ": must be four numbers xmin,ymin,xmax,ymax [m]");
    size_t used = 0;
    double v = std::numeric_limits<double>::quiet_NaN();
    try {
      v = std::stod(item, &used);
    } catch (const std::logic_error&) {
      used = 0;
    }
    TN_CHECK(used == item.size() && used > 0 && std::isfinite(v), InvalidArgument,
             "--bounds-m=" << text << ": '" << item << "' is not a finite number [m]");
    b[n++] = v;
  }
  TN_CHECK(n == 4, InvalidArgument,
           "--bounds-m=" << text << ": must be four numbers xmin,ymin,xmax,ymax [m]");
  TN_CHECK(b[0] < b[2] && b[1] < b[3], InvalidArgument,
           "--bounds-m=" << text << ": empty (need xmin < xmax and ymin < ymax)");
  return b;
}

nlohmann::json Report(const DemArgs& a, const site::LanderDemPlan& plan,
                      const site::LanderDemResult& r, const site::LanderDemOptions& o,
                      size_t vertices, size_t triangles, double wall_ms) {
  nlohmann::json j;
  j["manifest"] = a.manifest;
  j["output"] = a.out;
  j["head"] = a.head.empty() ? "nominal (manifest)" : a.head;
  j["method"] = std::string(site::DemMethodName(o.method));
  j["stereo_backend"] = std::string(BackendName(r.stereo_backend));
  j["stereo_device"] = r.stereo_device;
  const terrain::DemGrid& g = plan.grid;
  j["grid"] = {{"x0_m", g.x0_m},   {"y0_m", g.y0_m},     {"posting_m", g.posting_m},
               {"width", g.width}, {"height", g.height}, {"cells", g.cells()}};
  j["seen_cells"] = r.dem.seen_cells();
  j["rectified"] = {{"width_px", plan.rectified.width},
                    {"height_px", plan.rectified.height},
                    {"f_px", plan.rectified.f_px},
                    {"baseline_m", plan.rectified.baseline_m}};
  j["height_band_m"] = {o.band_min_m, o.band_max_m};
  j["max_range_m"] = o.max_range_m;
  j["max_num_disparities"] = plan.max_num_disparities;
  nlohmann::json pairs = nlohmann::json::array();
  int clamped = 0;
  for (size_t i = 0; i < plan.pairs.size(); ++i) {
    const site::LanderPairPlan& p = plan.pairs[i];
    clamped += p.span_clamped;
    auto finite_or_null = [](double v) {
      return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
    };
    pairs.push_back({{"ring", p.ring},
                     {"segment", p.segment},
                     {"min_disparity_px", p.min_disparity_px},
                     {"num_disparities", p.num_disparities},
                     {"span_clamped", p.span_clamped},
                     {"nearest_range_m", finite_or_null(p.nearest_range_m)},
                     {"farthest_range_m", finite_or_null(p.farthest_range_m)},
                     {"density", r.density[i]}});
  }
  j["clamped_pairs"] = clamped;
  j["pairs"] = pairs;
  if (!a.mesh.empty() || !a.ply.empty())
    j["mesh"] = {{"vertices", vertices}, {"triangles", triangles}};
  nlohmann::json stages = nlohmann::json::object();
  for (const auto& s : r.timing.stages()) stages[s.stage] = s.ms;
  j["timing_ms"] = stages;
  j["wall_ms"] = wall_ms;
  return j;
}

int RunDem(const DemArgs& a) {
  const auto t0 = std::chrono::steady_clock::now();
  // 1. Every option before any work (README.md "Errors, exit codes and limits").
  site::LanderDemOptions o;
  o.method = site::ParseDemMethod(a.method, "--method");
  const Backend backend = ParseBackend(a.backend, "--backend");
  o.posting_m = a.resolution_m;
  o.max_range_m = a.max_range_m;
  o.band_min_m = a.band_min_m;
  o.band_max_m = a.band_max_m;
  o.rectify.alpha = a.rectify_alpha;
  TN_CHECK(a.max_cells >= 1 && a.max_cells <= static_cast<double>(1ll << 40), InvalidArgument,
           "--max-cells=" << a.max_cells << ": must be in [1, 2^40]");
  o.max_cells = static_cast<long long>(a.max_cells);
  TN_CHECK(a.band_min_m < a.band_max_m, InvalidArgument,
           "--band-min-m=" << a.band_min_m << ": must be below --band-max-m=" << a.band_max_m);
  if (!a.bounds.empty()) {
    o.bounds_m = ParseBounds(a.bounds);
    const std::array<double, 4>& b = *o.bounds_m;
    try {  // the extent's cell count, before anything is read
      terrain::DemGrid::FromBounds(b[0], b[1], b[2], b[3], o.posting_m, o.max_cells);
    } catch (const InvalidArgument& e) {
      TN_THROW(InvalidArgument, "--bounds-m " << a.bounds << " at --resolution-m " << a.resolution_m
                                              << ": " << e.what()
                                              << " (raise it with --max-cells)");
    }
  }
  o.texture_views = !a.mesh.empty() || !a.ply.empty();
  o.Validate();
  site::MeshOptions mesh_options;
  mesh_options.texture_size_px = a.texture_size_px;
  mesh_options.Validate();

  // 2. Inputs, then every output, declared before the heavy work.
  OutputTransaction txn;
  std::string manifest_file = a.manifest;
  if (std::filesystem::path(a.manifest).extension() != ".json")
    manifest_file = (std::filesystem::path(a.manifest) / "manifest.json").string();
  txn.AddInput(manifest_file, "MANIFEST");
  if (!a.head.empty()) txn.AddInput(a.head, "--head");
  const DatasetManifest manifest = ReadDatasetManifest(a.manifest);  // images must exist
  TN_CHECK(manifest.scenario == "lander", InvalidArgument,
           manifest_file << ": field 'scenario' = \"" << manifest.scenario
                         << "\": terranav dem needs a lander acquisition (\"lander\")");
  TN_CHECK(!manifest.pairs.empty(), InvalidArgument,
           manifest_file << ": field 'pairs' holds no stereo pair");
  for (const DatasetLanderPair& p : manifest.pairs) {
    txn.AddInput(p.left_image, "left image");
    txn.AddInput(p.right_image, "right image");
  }
  const std::string out_tmp = txn.AddFile(a.out, "-o", {".tif", ".tiff"});
  std::string mesh_tmp, ply_tmp, hillshade_tmp, relief_tmp;
  std::vector<std::string> mesh_companion_tmps;
  if (!a.mesh.empty()) {
    mesh_tmp = txn.AddFile(a.mesh, "--mesh", {".obj"});
    // The OBJ names its .mtl and the .mtl its texture by their final names: the staged WriteObj
    // writes the three temporaries with references to the final names.
    for (const std::string& companion : site::ObjCompanionPaths(a.mesh))
      mesh_companion_tmps.push_back(txn.AddFile(companion, "--mesh (its companion)"));
    TN_CHECK(mesh_companion_tmps.size() == 2, InvalidArgument,
             "--mesh " << a.mesh << ": expected an .mtl and a .png beside the OBJ");
  }
  if (!a.ply.empty()) ply_tmp = txn.AddFile(a.ply, "--ply", {".ply"});
  if (!a.hillshade.empty()) hillshade_tmp = txn.AddFile(a.hillshade, "--hillshade", {".png"});
  if (!a.relief.empty()) relief_tmp = txn.AddFile(a.relief, "--relief", {".png"});

  // 3. The head and the plan (poses, ranges, grid): still no image read.
  const DatasetPanTiltHead head = a.head.empty() ? manifest.head : ReadHeadModelJson(a.head);
  const site::LanderDemPlan plan = site::PlanLanderDem(manifest, head, o);
  std::cerr << "dem: " << manifest.pairs.size() << " pairs, head "
            << (a.head.empty() ? "nominal (manifest)" : a.head) << ", grid " << plan.grid.width
            << "x" << plan.grid.height << " at " << plan.grid.posting_m << " m, method "
            << site::DemMethodName(o.method) << "\n";

  // 4. The work.
  site::LanderDemResult r =
      site::ComputeLanderDem(manifest, plan, o, backend, nullptr,
                             [](const std::string& line) { std::cerr << line << "\n"; });
  site::TriangleMesh mesh;
  if (o.texture_views) {
    ScopedStageTimer t(r.timing, "mesh");
    mesh = site::MeshFromDem(r.dem, r.views, mesh_options);
  }
  if (o.texture_views) {
    std::cerr << "dem: mesh " << mesh.vertices_m.size() << " vertices, " << mesh.triangles.size()
              << " triangles (" << r.timing.Get("mesh") << " ms)\n";
  }
  {
    ScopedStageTimer t(r.timing, "write");
    terrain::WriteSiteDemGeoTiff(out_tmp, r.dem);
    if (!mesh_tmp.empty())
      site::WriteObj(a.mesh, mesh, mesh_tmp, mesh_companion_tmps[0], mesh_companion_tmps[1]);
    if (!ply_tmp.empty()) site::WritePly(ply_tmp, mesh);
    if (!hillshade_tmp.empty()) WriteImage(hillshade_tmp, site::HillshadeImage(r.dem));
    if (!relief_tmp.empty()) WriteImage(relief_tmp, site::ColourReliefImage(r.dem));
  }
  txn.Commit();
  const double wall_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  if (a.json) {
    PrintLine(
        Report(a, plan, r, o, mesh.vertices_m.size(), mesh.triangles.size(), wall_ms).dump(2));
  } else {
    char line[320];
    std::snprintf(line, sizeof(line),
                  "%s: %dx%d cells at %.3f m, %lld seen (%.1f%%), %zu pairs, %s, stereo on %s; "
                  "%.0f ms (%s)",
                  a.out.c_str(), plan.grid.width, plan.grid.height, plan.grid.posting_m,
                  r.dem.seen_cells(), 100.0 * r.dem.seen_cells() / plan.grid.cells(),
                  plan.pairs.size(), std::string(site::DemMethodName(o.method)).c_str(),
                  r.stereo_device.c_str(), wall_ms, r.timing.ToString().c_str());
    PrintLine(line);
    for (const std::string& path : {a.mesh, a.ply, a.hillshade, a.relief})
      if (!path.empty()) PrintLine("wrote " + path);
  }
  return kExitOk;
}

}  // namespace

void AddDemCommand(CLI::App& app, Runner* run) {
  auto a = std::make_shared<DemArgs>();
  auto* c = app.add_subcommand(
      "dem", "Lander site DEM from a lander acquisition (vertical-line ray casting or gridding)");
  c->add_option("manifest", a->manifest, "Lander dataset folder or its manifest.json")->required();
  c->add_option("-o,--output", a->out,
                "DEM GeoTIFF: bands height, sigma, count, pair (float32, NaN = UNSEEN)")
      ->required();
  c->add_option("--head", a->head,
                "Head-model JSON (the manifest's head schema; default: the manifest's nominal "
                "head)");
  c->add_option("--resolution-m", a->resolution_m, "DEM posting [m]")
      ->check(Positive())
      ->capture_default_str();
  c->add_option("--bounds-m", a->bounds,
                "Extent xmin,ymin,xmax,ymax [m] in the site frame (default: the square around "
                "the mast out to the farthest ground range the rings see)");
  c->add_option("--max-range-m", a->max_range_m,
                "Farthest ground range the disparity ranges and the default extent cover [m]")
      ->check(Positive())
      ->capture_default_str();
  c->add_option("--band-min-m", a->band_min_m,
                "Lowest site height every pair's disparity range covers [m]")
      ->check(Finite())
      ->capture_default_str();
  c->add_option("--band-max-m", a->band_max_m,
                "Highest site height every pair's disparity range covers [m]")
      ->check(Finite())
      ->capture_default_str();
  c->add_option("--rectify-alpha", a->rectify_alpha,
                "Rectification's alpha: 0 keeps only pixels valid in both views, 1 every pixel")
      ->check(InRange(0, 1))
      ->capture_default_str();
  c->add_option("--mesh", a->mesh, "Textured mesh OBJ (+ its .mtl and .png beside it)");
  c->add_option("--texture-size-px", a->texture_size_px,
                "Side of the mesh's square texture atlas [px], in [256, 16384]")
      ->check(InRange(256, 16384))
      ->capture_default_str();
  c->add_option("--ply", a->ply, "Mesh as binary PLY with vertex colours");
  c->add_option("--hillshade", a->hillshade, "Hillshade PNG (UNSEEN overlaid)");
  c->add_option("--relief", a->relief, "Colour relief PNG with legend and scale bar");
  c->add_option("--backend", a->backend, "auto|cpu|vulkan|cpu-reference (stereo and ray cast)")
      ->capture_default_str();
  c->add_option("--method", a->method, "vertical-line (the paper's) or gridding (the baseline)")
      ->capture_default_str();
  c->add_option("--max-cells", a->max_cells, "Most DEM cells (a limit on the work and memory)")
      ->check(Positive())
      ->capture_default_str();
  c->add_flag("--json", a->json, "Print the settings, per-pair ranges and timings as JSON");
  c->callback([run, a] { *run = [a] { return RunDem(*a); }; });
}

}  // namespace terranav::cli
