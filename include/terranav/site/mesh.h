// The site DEM as a textured triangle mesh (SPEC.md 1.4: "the DEM then becomes a textured triangle
// mesh, texture from the original images"), and the DEM's pictures: hillshade, colour relief with
// a legend and a scale bar, and an UNSEEN overlay.
#pragma once

#include <string>
#include <vector>

#include "terranav/core/camera.h"
#include "terranav/core/image.h"
#include "terranav/core/transform.h"
#include "terranav/terrain/site_dem.h"

namespace terranav::site {

// One original (raw, unrectified) image the mesh may take its texture from.
struct TextureView {
  Image<uint8_t> image;       // grey or colour (1, 3 or 4 channels, BGR order as OpenCV's)
  PinholeCamera camera;       // with its distortion
  Rigid3d site_from_camera;   // pose in the site frame
};

struct MeshOptions {
  // Flat-area simplification: merge cells while the merged surface stays within this vertical
  // distance of every original height [m]; 0 keeps one vertex per seen cell.
  double simplify_max_error_m = 0;
  int texture_size_px = 4096;  // side of the square texture atlas, [256, 16384]
  void Validate() const;
};

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices_m;  // site frame
  std::vector<Eigen::Vector2f> uv;          // per vertex, in the atlas [0, 1]^2 (OBJ convention)
  std::vector<Eigen::Vector3i> triangles;   // vertex indices, counter-clockwise seen from above
  Image<uint8_t> texture;                   // the atlas, 3 channels BGR (empty: untextured)
};

// Two triangles per quad of four seen cells (UNSEEN cells and quads touching them left out), after
// the optional simplification; each triangle textured from the view that sees it best (all three
// vertices inside the image, in front of the camera, the largest projected area); views may be
// empty (no texture). Throws InvalidArgument for invalid options.
TriangleMesh MeshFromDem(const terranav::terrain::SiteDem& dem,
                         const std::vector<TextureView>& views, const MeshOptions& options = {});

// OBJ + MTL + PNG: `obj_path`'s stem names the .mtl and the texture .png beside it (the files
// MeshLab opens as a textured mesh). Written directly (callers stage the paths).
void WriteObj(const std::string& obj_path, const TriangleMesh& mesh);
// The names of the files WriteObj writes beside obj_path (its .mtl and .png), for staging.
std::vector<std::string> ObjCompanionPaths(const std::string& obj_path);
// Binary little-endian PLY: vertices (x y z float, red green blue uchar sampled from the texture),
// faces (uchar count, int indices).
void WritePly(const std::string& ply_path, const TriangleMesh& mesh);

struct DemPictureOptions {
  double sun_azimuth_deg = 315;    // clockwise from north (the cartographic convention)
  double sun_elevation_deg = 45;
  double z_factor = 1;             // vertical exaggeration of the hillshade
  void Validate() const;
};
// Hillshade (grey, gdaldem's formula), UNSEEN cells overlaid in a flat colour; BGR.
Image<uint8_t> HillshadeImage(const terranav::terrain::SiteDem& dem,
                              const DemPictureOptions& options = {});
// Colour relief blended with the hillshade, a height legend and a scale bar in metres; BGR.
Image<uint8_t> ColourReliefImage(const terranav::terrain::SiteDem& dem,
                                 const DemPictureOptions& options = {});

}  // namespace terranav::site
