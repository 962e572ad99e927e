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
  Image<uint8_t> image;      // grey or colour (1, 3 or 4 channels, BGR order as OpenCV's)
  PinholeCamera camera;      // with its distortion; the image's size
  Rigid3d site_from_camera;  // pose in the site frame
};

struct MeshOptions {
  // Flat-area simplification: merge cells while the merged surface stays within this vertical
  // distance of every original height [m]; 0 keeps one vertex per seen cell. Default 0: the mesh
  // is the DEM itself unless a caller asks for fewer triangles.
  double simplify_max_error_m = 0;  // [m] >= 0
  // Side of the square texture atlas [256, 16384]. Default 4096: a whole site (all rings to 20 m,
  // 2001 x 2001 cells at the 2 cm posting) at 2 texels per cell, in 48 MiB of BGR; finer
  // atlases cost memory in every viewer for detail the raw images rarely hold at 20 m.
  int texture_size_px = 4096;
  void Validate() const;
};

struct TriangleMesh {
  std::vector<Eigen::Vector3f> vertices_m;  // site frame
  std::vector<Eigen::Vector2f> uv;          // per vertex, in the atlas [0, 1]^2 (OBJ convention)
  std::vector<Eigen::Vector3i> triangles;   // vertex indices, counter-clockwise seen from above
  Image<uint8_t> texture;                   // the atlas, 3 channels BGR (empty: untextured)
};

// Vertices are the centres of seen cells, at their heights (x = grid.X(col), y = grid.Y(row)).
// Without simplification: two triangles per quad of four seen cells (UNSEEN cells and quads
// touching them left out).
// Simplification (simplify_max_error_m = e > 0): a quadtree over the quads, aligned to multiples
// of its block side; a block of side s >= 2 quads whose (s + 1)^2 cells are all seen becomes one
// leaf when a least-squares plane fits every height in it within e / 2; it is triangulated as a
// fan from its centre cell to every vertex on its border that is a corner of any leaf (its own
// corners, and the corners of smaller neighbours on its sides), so that no edge ends on another
// edge (no T-junctions, no cracks). Every fan vertex is an original height within e / 2 of the
// plane, so the surface between them is too, and the mesh is within e of every original seen
// height in the block: the stated bound, max over seen cells |mesh(x, y) - height| <= e.
// Texture: an orthophoto atlas. uv is the vertex's planimetric position: the grid's outer extent
// scaled by texture_size_px / max(width, height) texels per cell, north up, from the top-left
// corner of the atlas (the rest of a non-square grid's atlas stays black). Each texel inside a
// triangle is the triangle's 3D point below it, projected (PinholeCamera::Project, with
// distortion) into the triangle's view and sampled bilinearly. The view of a triangle: views are
// indexed like the DEM's pair band (views[i] is pair i's LEFT raw camera); the pair of its vertex
// cell with the smallest sigma when that is >= 0 and all three vertices project inside that view
// in front of its camera; otherwise the view with the largest projected area among those that
// contain all three vertices in front of the camera; a triangle no view contains stays black, as
// do texels of no triangle. views may be empty (no texture). Throws InvalidArgument for invalid
// options, an invalid dem, a view whose image does not match its camera, or a pair index that
// has no view (when views are given).
TriangleMesh MeshFromDem(const terranav::terrain::SiteDem& dem,
                         const std::vector<TextureView>& views, const MeshOptions& options = {});

// OBJ + MTL + PNG: `obj_path`'s stem names the .mtl and the texture .png beside it (the files
// MeshLab opens as a textured mesh): 'mtllib', 'usemtl', 'map_Kd', one 'vt' per vertex, faces
// 'f v/vt'. An untextured mesh gets a one-texel mid-grey PNG, so that the three files always
// exist. Written directly (callers stage the paths). Throws IoError naming the file, and
// InvalidArgument for an obj_path whose companion would be itself (a .mtl or .png name).
void WriteObj(const std::string& obj_path, const TriangleMesh& mesh);
// The names of the files WriteObj writes beside obj_path (its .mtl and .png), for staging.
std::vector<std::string> ObjCompanionPaths(const std::string& obj_path);
// WriteObj for staged outputs: the bytes go to the three write_* paths (an OutputTransaction's
// temporaries), the references inside the files (mtllib, map_Kd) name final_obj_path's
// companions (ObjCompanionPaths) by their file names, so the files agree once renamed.
void WriteObj(const std::string& final_obj_path, const TriangleMesh& mesh,
              const std::string& write_obj_path, const std::string& write_mtl_path,
              const std::string& write_png_path);
// Binary little-endian PLY: vertices (x y z float, red green blue uchar sampled bilinearly from
// the texture at each vertex's uv; mid grey when untextured), faces (uchar count, int indices).
// Written directly. Throws IoError naming the file.
void WritePly(const std::string& ply_path, const TriangleMesh& mesh);

// The flat colour of UNSEEN cells in the pictures (BGR): magenta, a colour that neither the grey
// hillshade nor the relief ramp uses.
inline constexpr uint8_t kUnseenBgr[3] = {255, 0, 255};

struct DemPictureOptions {
  // Light from the north-west (gdaldem's and every GIS's default): relief then reads as raised,
  // not sunken, to most viewers. Degrees, as gdaldem's -az and -alt (the pictures are files).
  double sun_azimuth_deg = 315;   // clockwise from north, finite
  double sun_elevation_deg = 45;  // above the horizon, (0, 90]; gdaldem's default
  double z_factor = 1;            // vertical exaggeration of the hillshade, > 0; 1: true relief
  void Validate() const;
};
// Hillshade, one pixel per cell: gdaldem hillshade's formula (Horn's gradient, Lambertian
// cosine: 1 + 254 cos(angle to the sun), 1 where facing away), grey in BGR. A neighbour that is
// UNSEEN or outside the grid takes the centre cell's height, so every seen cell gets a shade
// (gdaldem leaves such cells nodata, or extrapolates with -compute_edges); wherever the 3 x 3
// window is whole the value is gdaldem's. UNSEEN cells are kUnseenBgr.
Image<uint8_t> HillshadeImage(const terranav::terrain::SiteDem& dem,
                              const DemPictureOptions& options = {});
// Colour relief blended with the hillshade, a height legend and a scale bar in metres; BGR.
// The map is the DEM magnified by a whole factor (nearest cell) to at least 400 px on its longer
// side; a colour ramp over the seen heights' range (blue, green, yellow, brown, white) is
// multiplied by the hillshade (shade / 255, lifted so that shadows keep their hue); UNSEEN cells
// are kUnseenBgr; a legend panel on the right shows the ramp with height ticks in metres and an
// UNSEEN swatch; a scale bar of a round length (1, 2 or 5 x 10^n m) sits at the map's bottom left.
// Throws InvalidArgument for invalid options or dem (a DEM with no seen cell gets a map of
// UNSEEN and a legend without ticks).
Image<uint8_t> ColourReliefImage(const terranav::terrain::SiteDem& dem,
                                 const DemPictureOptions& options = {});

}  // namespace terranav::site
