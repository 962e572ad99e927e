// terranav tiles build DEM [DEM ...] -o DIR [--origin E,N] [--tile-size-posts 256] [--resolution-m
// R] terranav tiles info DIR Builds / describes a tiled multi-resolution elevation model
// (terrain/tile_pyramid.h).
#include <cmath>
#include <cstdio>
#include <sstream>

#include "cli_common.h"
#include "commands.h"
#include "terranav/core/error.h"
#include "terranav/core/output_transaction.h"
#include "terranav/terrain/tile_pyramid.h"

namespace terranav::cli {
namespace {

std::vector<double> ParsePair(const std::string& text, const char* field) {
  std::vector<double> v;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(item, &used));
      TN_CHECK(used == item.size(), InvalidArgument,
               field << "=" << text << ": expected E,N (two numbers)");
    } catch (const std::logic_error&) {
      TN_THROW(InvalidArgument, field << "=" << text << ": expected E,N (two numbers)");
    }
  }
  TN_CHECK(v.size() == 2 && std::isfinite(v[0]) && std::isfinite(v[1]), InvalidArgument,
           field << "=" << text << ": expected E,N (two finite numbers)");
  return v;
}

void PrintIndex(const terrain::PyramidIndex& ix, const std::string& dir) {
  char line[256];
  PrintLine("pyramid " + dir + ": tile size " + std::to_string(ix.tile_size) + ", " +
            std::to_string(ix.num_levels()) + " levels");
  std::snprintf(line, sizeof(line),
                "origin (map) %.3f, %.3f; post (0,0) at local %.3f, %.3f m; heights %.2f .. %.2f m",
                ix.origin_e, ix.origin_n, ix.x0_m, ix.y0_m, ix.min_height_m, ix.max_height_m);
  PrintLine(line);
  for (int l = 0; l < ix.num_levels(); ++l) {
    const terrain::LevelInfo& li = ix.levels[l];
    int present = 0;
    for (uint8_t p : li.present) present += p;
    std::snprintf(line, sizeof(line),
                  "level %d: %.3f m, %dx%d posts, %d of %dx%d tiles, height error <= %.3f m", l,
                  li.spacing_m, li.width, li.height, present, li.tiles_x, li.tiles_y,
                  li.max_height_error_m);
    PrintLine(line);
  }
}

}  // namespace

void AddTilesCommand(CLI::App& app, Runner* run) {
  auto* tiles = app.add_subcommand("tiles", "Tiled multi-resolution elevation models");
  tiles->require_subcommand(1);

  auto* build = tiles->add_subcommand(
      "build", "Reproject and tile DEMs (finer wins) into a pyramid directory");
  auto dems = std::make_shared<std::vector<std::string>>();
  auto out = std::make_shared<std::string>();
  auto origin = std::make_shared<std::string>();
  auto opts = std::make_shared<terrain::TilePyramidBuildOptions>();
  build
      ->add_option("dems", *dems,
                   "Elevation models GDAL can read (GeoTIFF, PDS .LBL, USGS .dem, ...)")
      ->required();
  build->add_option("-o,--output", *out, "Output directory")->required();
  build->add_option("--origin", *origin,
                    "Map point of the local frame's origin, E,N in the first DEM's CRS "
                    "(default: the first DEM's centre)");
  build->add_option("--tile-size-posts", opts->tile_size, "Tile size in posts (power of two)")
      ->capture_default_str();
  AddDeprecatedAlias(build, "--tile-size", "--tile-size-posts", opts->tile_size);
  build
      ->add_option("--resolution-m", opts->resolution_m,
                   "Level-0 post spacing [m] (0: finest source)")
      ->check(NonNegative())
      ->capture_default_str();
  build->add_option("--max-levels", opts->max_levels, "Maximum number of levels")
      ->capture_default_str();
  build
      ->add_option("--max-posts", opts->max_posts,
                   "Most level-0 posts, a limit on the work (5 bytes of memory a post)")
      ->check(Positive())
      ->capture_default_str();
  build->callback([run, dems, out, origin, opts] {
    *run = [dems, out, origin, opts]() -> int {
      terrain::TilePyramidBuildOptions o = *opts;
      o.dem_paths = *dems;
      if (!origin->empty()) {
        const std::vector<double> p = ParsePair(*origin, "--origin");
        o.has_origin = true;
        o.origin_e = p[0];
        o.origin_n = p[1];
      }
      o.Validate();
      // The pyramid is built whole in a sibling folder and swapped in at the end: a failure
      // leaves the previous version (or nothing) and never a pyramid whose index lies.
      OutputTransaction txn;
      for (const std::string& dem : o.dem_paths) txn.AddInput(dem, "DEM");
      const std::string tmp = txn.AddFolder(*out, "-o", "index.json");
      const terrain::PyramidIndex ix = terrain::BuildTilePyramid(o, tmp);
      txn.Commit();
      PrintIndex(ix, *out);
      return kExitOk;
    };
  });

  auto* info = tiles->add_subcommand("info", "Describe a pyramid directory");
  auto dir = std::make_shared<std::string>();
  info->add_option("dir", *dir, "Pyramid directory")->required();
  info->callback([run, dir] {
    *run = [dir]() -> int {
      PrintIndex(terrain::TilePyramid::Open(*dir)->index(), *dir);
      return kExitOk;
    };
  });
}

}  // namespace terranav::cli
