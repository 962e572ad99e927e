// The site DEM as a textured triangle mesh (terranav/site/mesh.h): quads of seen cells, the
// restricted-error quadtree simplification with crack-free fans, the orthophoto atlas, OBJ and
// PLY writers.
#include "terranav/site/mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

#include "site/internal/mesh_internal.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/thread_pool.h"

namespace terranav::site {

namespace {

using terrain::SiteDem;

// Summed-area table of UNSEEN cells: a block's cells are all seen when its sum is 0.
class UnseenCounter {
 public:
  explicit UnseenCounter(const Image<float>& h) : w_(h.width() + 1), sum_((h.height() + 1) * w_) {
    for (int y = 0; y < h.height(); ++y) {
      for (int x = 0; x < h.width(); ++x) {
        At(x + 1, y + 1) =
            (std::isfinite(h(x, y)) ? 0 : 1) + At(x, y + 1) + At(x + 1, y) - At(x, y);
      }
    }
  }
  // UNSEEN cells in columns [c0, c1], rows [r0, r1].
  long long Count(int c0, int r0, int c1, int r1) const {
    return At(c1 + 1, r1 + 1) - At(c0, r1 + 1) - At(c1 + 1, r0) + At(c0, r0);
  }

 private:
  long long& At(int x, int y) { return sum_[static_cast<size_t>(y) * w_ + x]; }
  long long At(int x, int y) const { return sum_[static_cast<size_t>(y) * w_ + x]; }
  int w_;
  std::vector<long long> sum_;
};

// Largest |height - plane| over the block's (s + 1)^2 cells, for the least-squares plane
// z = a + b dc + c dr in block-local cell units (double: the sums of up to 10^6 terms).
double PlaneFitMaxResidual(const Image<float>& h, int c0, int r0, int s) {
  double n = 0, sx = 0, sy = 0, sz = 0, sxx = 0, sxy = 0, syy = 0, sxz = 0, syz = 0;
  for (int j = 0; j <= s; ++j) {
    for (int i = 0; i <= s; ++i) {
      const double z = h(c0 + i, r0 + j);
      n += 1;
      sx += i;
      sy += j;
      sz += z;
      sxx += static_cast<double>(i) * i;
      sxy += static_cast<double>(i) * j;
      syy += static_cast<double>(j) * j;
      sxz += i * z;
      syz += j * z;
    }
  }
  Eigen::Matrix3d m;
  m << n, sx, sy, sx, sxx, sxy, sy, sxy, syy;
  const Eigen::Vector3d p = m.ldlt().solve(Eigen::Vector3d(sz, sxz, syz));
  double worst = 0;
  for (int j = 0; j <= s; ++j) {
    for (int i = 0; i <= s; ++i) {
      worst = std::max(worst, std::abs(h(c0 + i, r0 + j) - (p(0) + p(1) * i + p(2) * j)));
    }
  }
  return worst;
}

struct Block {
  int c, r, s;  // top-left vertex (cell) and side in quads
};

// The quadtree's leaves (blocks of side s >= 1 whose cells are all seen), in a deterministic
// order. With max_error_m = 0 every leaf is one quad.
std::vector<Block> QuadtreeLeaves(const SiteDem& dem, double max_error_m) {
  const int w = dem.grid.width, h = dem.grid.height;
  std::vector<Block> leaves;
  if (w < 2 || h < 2) return leaves;
  const UnseenCounter unseen(dem.height_m);
  int top = 1;
  if (max_error_m > 0) {
    while (top * 2 <= std::max(w - 1, h - 1)) top *= 2;
  }
  std::vector<Block> stack;
  for (int r = 0; r < h - 1; r += top) {
    for (int c = 0; c < w - 1; c += top) stack.push_back({c, r, top});
    // Depth first, in reading order within each top-level row of blocks.
    std::reverse(stack.begin(), stack.end());
    while (!stack.empty()) {
      const Block b = stack.back();
      stack.pop_back();
      if (b.c >= w - 1 || b.r >= h - 1) continue;  // wholly outside the quads
      const bool inside = b.c + b.s <= w - 1 && b.r + b.s <= h - 1;
      const bool seen = inside && unseen.Count(b.c, b.r, b.c + b.s, b.r + b.s) == 0;
      if (b.s == 1) {
        if (seen) leaves.push_back(b);
        continue;
      }
      if (seen && 2 * PlaneFitMaxResidual(dem.height_m, b.c, b.r, b.s) <= max_error_m) {
        leaves.push_back(b);
        continue;
      }
      const int k = b.s / 2;
      stack.push_back({b.c + k, b.r + k, k});
      stack.push_back({b.c, b.r + k, k});
      stack.push_back({b.c + k, b.r, k});
      stack.push_back({b.c, b.r, k});
    }
  }
  return leaves;
}

// Signed area of the triangle in the (x east, y north) plane, from grid (col, row) positions.
double SignedAreaXY(const std::array<int, 2>& a, const std::array<int, 2>& b,
                    const std::array<int, 2>& c) {
  // x = col, y = -row: the map's orientation.
  const double ax = a[0], ay = -a[1], bx = b[0], by = -b[1], cx = c[0], cy = -c[1];
  return 0.5 * ((bx - ax) * (cy - ay) - (cx - ax) * (by - ay));
}

}  // namespace

namespace internal {

MeshTopology TriangulateDem(const SiteDem& dem, double max_error_m) {
  const int w = dem.grid.width, h = dem.grid.height;
  const std::vector<Block> leaves = QuadtreeLeaves(dem, max_error_m);
  // Vertices: every corner of a leaf, plus the centres of fans.
  std::vector<uint8_t> corner(static_cast<size_t>(w) * h, 0);
  auto id = [w](int c, int r) { return static_cast<size_t>(r) * w + c; };
  for (const Block& b : leaves) {
    corner[id(b.c, b.r)] = corner[id(b.c + b.s, b.r)] = 1;
    corner[id(b.c, b.r + b.s)] = corner[id(b.c + b.s, b.r + b.s)] = 1;
  }
  MeshTopology t;
  std::vector<int> index(static_cast<size_t>(w) * h, -1);
  auto vertex = [&](int c, int r) {
    int& v = index[id(c, r)];
    if (v < 0) {
      v = static_cast<int>(t.cells.size());
      t.cells.push_back({c, r});
    }
    return v;
  };
  auto emit = [&](std::array<int, 2> a, std::array<int, 2> b, std::array<int, 2> c) {
    if (SignedAreaXY(a, b, c) < 0) std::swap(b, c);  // counter-clockwise seen from above
    t.triangles.push_back({vertex(a[0], a[1]), vertex(b[0], b[1]), vertex(c[0], c[1])});
  };
  std::vector<std::array<int, 2>> ring;
  for (const Block& b : leaves) {
    if (b.s == 1) {
      // The diagonal from top-left to bottom-right, one choice for every quad.
      emit({b.c, b.r}, {b.c + 1, b.r + 1}, {b.c + 1, b.r});
      emit({b.c, b.r}, {b.c, b.r + 1}, {b.c + 1, b.r + 1});
      continue;
    }
    // The border, walked once around, keeping the vertices some leaf has as a corner.
    ring.clear();
    for (int i = 0; i < b.s; ++i) ring.push_back({b.c + i, b.r});
    for (int i = 0; i < b.s; ++i) ring.push_back({b.c + b.s, b.r + i});
    for (int i = 0; i < b.s; ++i) ring.push_back({b.c + b.s - i, b.r + b.s});
    for (int i = 0; i < b.s; ++i) ring.push_back({b.c, b.r + b.s - i});
    std::erase_if(ring, [&](const std::array<int, 2>& p) { return !corner[id(p[0], p[1])]; });
    const std::array<int, 2> centre{b.c + b.s / 2, b.r + b.s / 2};
    for (size_t i = 0; i < ring.size(); ++i) emit(centre, ring[i], ring[(i + 1) % ring.size()]);
  }
  return t;
}

std::array<double, 2> AtlasTexelsPerCell(const terrain::DemGrid& grid, int texture_size_px) {
  const double scale = static_cast<double>(texture_size_px) / std::max(grid.width, grid.height);
  return {scale, scale};
}

std::array<double, 3> SampleBilinear(ImageView<const uint8_t> img, double x, double y) {
  const int w = img.width(), h = img.height();
  x = std::clamp(x, 0.0, static_cast<double>(w - 1));
  y = std::clamp(y, 0.0, static_cast<double>(h - 1));
  const int x0 = std::min(static_cast<int>(x), std::max(w - 2, 0));
  const int y0 = std::min(static_cast<int>(y), std::max(h - 2, 0));
  const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
  const double fx = x - x0, fy = y - y0;
  std::array<double, 3> out{};
  const int nc = img.channels();
  for (int c = 0; c < 3; ++c) {
    const int k = nc >= 3 ? c : 0;
    const double v = (1 - fy) * ((1 - fx) * img(x0, y0, k) + fx * img(x1, y0, k)) +
                     fy * ((1 - fx) * img(x0, y1, k) + fx * img(x1, y1, k));
    out[c] = v;
  }
  return out;
}

}  // namespace internal

void MeshOptions::Validate() const {
  TN_OPTIONS_SCOPE("MeshOptions");
  TN_CHECK_OPTION_GE(simplify_max_error_m, 0);
  TN_CHECK_OPTION_IN(texture_size_px, 256, 16384);
}

namespace {

struct ProjectedView {
  Rigid3d camera_from_site;
  const TextureView* view = nullptr;
};

// The pixels of the three vertices in a view, when all are in front of the camera and inside
// the image (pixel centres span [-0.5, size - 0.5]).
bool ProjectTriangle(const ProjectedView& pv, const std::array<Eigen::Vector3d, 3>& p,
                     std::array<Eigen::Vector2d, 3>* px) {
  const PinholeCamera& cam = pv.view->camera;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d q = pv.camera_from_site * p[k];
    if (!(q.z() > 0)) return false;
    (*px)[k] = cam.Project(q);
    if (!((*px)[k].allFinite() && (*px)[k].x() >= -0.5 && (*px)[k].y() >= -0.5 &&
          (*px)[k].x() <= cam.width - 0.5 && (*px)[k].y() <= cam.height - 0.5))
      return false;
  }
  return true;
}

double Area2(const std::array<Eigen::Vector2d, 3>& q) {
  return std::abs((q[1] - q[0]).x() * (q[2] - q[0]).y() - (q[2] - q[0]).x() * (q[1] - q[0]).y());
}

void ValidateViews(const std::vector<TextureView>& views) {
  for (size_t i = 0; i < views.size(); ++i) {
    const TextureView& v = views[i];
    const std::string name = "MeshFromDem views[" + std::to_string(i) + "]";
    v.camera.Validate(name + ".camera");
    TN_CHECK(v.image.width() == v.camera.width && v.image.height() == v.camera.height &&
                 (v.image.channels() == 1 || v.image.channels() == 3 || v.image.channels() == 4),
             InvalidArgument,
             name << ".image: " << v.image.width() << "x" << v.image.height() << "x"
                  << v.image.channels() << ", the camera needs " << v.camera.width << "x"
                  << v.camera.height << " with 1, 3 or 4 channels");
    const Eigen::Matrix3d rot = v.site_from_camera.RotationMatrix();
    TN_CHECK((rot.transpose() * rot - Eigen::Matrix3d::Identity()).norm() < 1e-6 &&
                 std::abs(rot.determinant() - 1) < 1e-6 &&
                 v.site_from_camera.translation().allFinite(),
             InvalidArgument, name << ".site_from_camera: not a finite rigid transform");
  }
}

// The view a triangle takes its texture from (mesh.h): the pair of its best-seen vertex cell when
// that view contains it, else the view of the largest projected area; -1: none contains it.
int ChooseView(const SiteDem& dem, const internal::MeshTopology& topo,
               const std::vector<ProjectedView>& pvs, const Eigen::Vector3i& tri,
               const std::array<Eigen::Vector3d, 3>& p) {
  // The vertex cell whose pair saw it best (the smallest sigma; NaN sigma counts last).
  int best_pair = -1;
  float best_sigma = std::numeric_limits<float>::infinity();
  for (int k = 0; k < 3; ++k) {
    const auto& cell = topo.cells[tri[k]];
    const float s = dem.sigma_m(cell[0], cell[1]);
    const float key = std::isnan(s) ? std::numeric_limits<float>::infinity() : s;
    const float pair = dem.pair(cell[0], cell[1]);
    if (pair >= 0 && (best_pair < 0 || key < best_sigma)) {
      best_pair = static_cast<int>(pair);
      best_sigma = key;
    }
  }
  std::array<Eigen::Vector2d, 3> px;
  if (best_pair >= 0 && ProjectTriangle(pvs[best_pair], p, &px)) return best_pair;
  int chosen = -1;
  double best_area = -1;
  for (size_t i = 0; i < pvs.size(); ++i) {
    if (ProjectTriangle(pvs[i], p, &px) && Area2(px) > best_area) {
      best_area = Area2(px);
      chosen = static_cast<int>(i);
    }
  }
  return chosen;
}

// A triangle ready to paint: its site vertices, its atlas vertices (texel centre i at i + 0.5),
// its texel bounding box and its view.
struct AtlasTriangle {
  std::array<Eigen::Vector3d, 3> site;
  std::array<Eigen::Vector2d, 3> texel;
  int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
  int view = -1;
};

// Paints the triangle's texels in rows [row0, row1] whose centres lie inside it (with a small
// margin, so that a texel centre on a shared edge is painted by one of its triangles).
void PaintTriangle(const AtlasTriangle& t, const ProjectedView& pv, int row0, int row1,
                   Image<uint8_t>& atlas) {
  const Eigen::Vector2d e1 = t.texel[1] - t.texel[0], e2 = t.texel[2] - t.texel[0];
  const double det = e1.x() * e2.y() - e2.x() * e1.y();
  if (det == 0) return;
  const double margin = 1e-3;  // of the barycentric coordinates
  const PinholeCamera& cam = pv.view->camera;
  for (int y = std::max(t.y0, row0); y <= std::min(t.y1, row1); ++y) {
    for (int x = t.x0; x <= t.x1; ++x) {
      const Eigen::Vector2d d = Eigen::Vector2d(x + 0.5, y + 0.5) - t.texel[0];
      const double b1 = (d.x() * e2.y() - e2.x() * d.y()) / det;
      const double b2 = (e1.x() * d.y() - d.x() * e1.y()) / det;
      const double b0 = 1 - b1 - b2;
      if (b0 < -margin || b1 < -margin || b2 < -margin) continue;
      const Eigen::Vector3d q =
          pv.camera_from_site * (b0 * t.site[0] + b1 * t.site[1] + b2 * t.site[2]);
      if (!(q.z() > 0)) continue;
      const Eigen::Vector2d uv = cam.Project(q);
      const std::array<double, 3> c = internal::SampleBilinear(pv.view->image, uv.x(), uv.y());
      for (int k = 0; k < 3; ++k)
        atlas(x, y, k) = static_cast<uint8_t>(std::clamp(std::lround(c[k]), 0l, 255l));
    }
  }
}

// The orthophoto atlas (mesh.h). Threads paint bands of rows, each band its triangles in mesh
// order, so the result is the serial loop's whatever the thread count.
Image<uint8_t> BuildAtlas(const SiteDem& dem, const std::vector<TextureView>& views,
                          const TriangleMesh& mesh, const internal::MeshTopology& topo,
                          int size_px) {
  std::vector<ProjectedView> pvs(views.size());
  for (size_t i = 0; i < views.size(); ++i)
    pvs[i] = {views[i].site_from_camera.Inverse(), &views[i]};
  const double scale = internal::AtlasTexelsPerCell(dem.grid, size_px)[0];
  std::vector<AtlasTriangle> tris(mesh.triangles.size());
  ParallelFor(0, static_cast<int64_t>(tris.size()), [&](int64_t i, int) {
    const Eigen::Vector3i& tri = mesh.triangles[i];
    AtlasTriangle& t = tris[i];
    for (int k = 0; k < 3; ++k) {
      t.site[k] = mesh.vertices_m[tri[k]].cast<double>();
      const auto& cell = topo.cells[tri[k]];
      t.texel[k] = Eigen::Vector2d((cell[0] + 0.5) * scale, (cell[1] + 0.5) * scale);
    }
    t.view = ChooseView(dem, topo, pvs, tri, t.site);
    const auto [xmin, xmax] = std::minmax({t.texel[0].x(), t.texel[1].x(), t.texel[2].x()});
    const auto [ymin, ymax] = std::minmax({t.texel[0].y(), t.texel[1].y(), t.texel[2].y()});
    t.x0 = std::max(0, static_cast<int>(std::floor(xmin - 0.5)));
    t.x1 = std::min(size_px - 1, static_cast<int>(std::ceil(xmax)));
    t.y0 = std::max(0, static_cast<int>(std::floor(ymin - 0.5)));
    t.y1 = std::min(size_px - 1, static_cast<int>(std::ceil(ymax)));
  });
  constexpr int kBandRows = 64;  // a few hundred tasks for a 16k atlas, tens for a small one
  const int bands = (size_px + kBandRows - 1) / kBandRows;
  std::vector<std::vector<int>> in_band(bands);
  for (size_t i = 0; i < tris.size(); ++i) {
    if (tris[i].view < 0) continue;
    for (int b = tris[i].y0 / kBandRows; b <= tris[i].y1 / kBandRows; ++b)
      in_band[b].push_back(static_cast<int>(i));
  }
  Image<uint8_t> atlas(size_px, size_px, 3, 0);
  ParallelFor(0, bands, [&](int64_t b, int) {
    const int row0 = static_cast<int>(b) * kBandRows, row1 = row0 + kBandRows - 1;
    for (const int i : in_band[b]) PaintTriangle(tris[i], pvs[tris[i].view], row0, row1, atlas);
  });
  return atlas;
}

}  // namespace

TriangleMesh MeshFromDem(const SiteDem& dem, const std::vector<TextureView>& views,
                         const MeshOptions& options) {
  options.Validate();
  dem.Validate("MeshFromDem dem");
  ValidateViews(views);
  if (!views.empty()) {
    for (int y = 0; y < dem.grid.height; ++y) {
      for (int x = 0; x < dem.grid.width; ++x) {
        const float p = dem.pair(x, y);
        TN_CHECK(
            !std::isfinite(dem.height_m(x, y)) || !(p >= 0) || p < static_cast<float>(views.size()),
            InvalidArgument,
            "MeshFromDem dem.pair at cell (" << x << ", " << y << ")=" << p << ": only "
                                             << views.size()
                                             << " views (views are indexed like the pair "
                                                "band)");
      }
    }
  }
  const internal::MeshTopology topo = internal::TriangulateDem(dem, options.simplify_max_error_m);
  TriangleMesh mesh;
  const double scale = internal::AtlasTexelsPerCell(dem.grid, options.texture_size_px)[0];
  const double size = options.texture_size_px;
  mesh.vertices_m.reserve(topo.cells.size());
  mesh.uv.reserve(topo.cells.size());
  for (const auto& cell : topo.cells) {
    mesh.vertices_m.emplace_back(static_cast<float>(dem.grid.X(cell[0])),
                                 static_cast<float>(dem.grid.Y(cell[1])),
                                 dem.height_m(cell[0], cell[1]));
    // OBJ's v runs up from the bottom of the image; the atlas's north is its top row.
    mesh.uv.emplace_back(static_cast<float>((cell[0] + 0.5) * scale / size),
                         static_cast<float>(1 - (cell[1] + 0.5) * scale / size));
  }
  mesh.triangles = topo.triangles;
  if (!views.empty()) mesh.texture = BuildAtlas(dem, views, mesh, topo, options.texture_size_px);
  return mesh;
}

// --- files ---

namespace {

void CheckMesh(const TriangleMesh& mesh, const char* who) {
  TN_CHECK(mesh.uv.size() == mesh.vertices_m.size(), InvalidArgument,
           who << ": mesh has " << mesh.vertices_m.size() << " vertices but " << mesh.uv.size()
               << " uv");
  TN_CHECK(mesh.texture.empty() || mesh.texture.channels() == 3, InvalidArgument,
           who << ": mesh.texture has " << mesh.texture.channels() << " channels, not 3 (BGR)");
  const int n = static_cast<int>(mesh.vertices_m.size());
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    TN_CHECK(t.minCoeff() >= 0 && t.maxCoeff() < n, InvalidArgument,
             who << ": mesh.triangles[" << i << "] indexes a vertex outside [0, " << n << ")");
  }
}

void WriteBytes(const std::string& path, const std::string& bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  TN_CHECK(f.good(), IoError, path << ": cannot open for writing");
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  f.close();
  TN_CHECK(!f.fail(), IoError, path << ": writing failed (disk full?)");
}

std::string FileName(const std::string& path) {
  return std::filesystem::path(path).filename().string();
}

Image<uint8_t> TextureOrGrey(const TriangleMesh& mesh) {
  return mesh.texture.empty() ? Image<uint8_t>(1, 1, 3, 128) : mesh.texture;
}

}  // namespace

std::vector<std::string> ObjCompanionPaths(const std::string& obj_path) {
  std::filesystem::path p(obj_path);
  std::filesystem::path mtl = p, png = p;
  mtl.replace_extension(".mtl");
  png.replace_extension(".png");
  return {mtl.string(), png.string()};
}

void WriteObj(const std::string& final_obj_path, const TriangleMesh& mesh,
              const std::string& write_obj_path, const std::string& write_mtl_path,
              const std::string& write_png_path) {
  CheckMesh(mesh, "WriteObj");
  const std::vector<std::string> companions = ObjCompanionPaths(final_obj_path);
  TN_CHECK(
      companions[0] != final_obj_path && companions[1] != final_obj_path, InvalidArgument,
      "WriteObj: " << final_obj_path << ": its .mtl or .png companion would be the OBJ itself");
  const std::string mtl_name = FileName(companions[0]), png_name = FileName(companions[1]);
  std::string obj =
      "# terranav site mesh: site frame (x east, y north, z up), metres\nmtllib " + mtl_name + "\n";
  obj.reserve(obj.size() + mesh.vertices_m.size() * 64 + mesh.triangles.size() * 40);
  char line[128];
  for (const Eigen::Vector3f& v : mesh.vertices_m) {
    std::snprintf(line, sizeof(line), "v %.9g %.9g %.9g\n", v.x(), v.y(), v.z());
    obj += line;
  }
  for (const Eigen::Vector2f& t : mesh.uv) {
    std::snprintf(line, sizeof(line), "vt %.9g %.9g\n", t.x(), t.y());
    obj += line;
  }
  obj += "usemtl terranav_site\n";
  for (const Eigen::Vector3i& f : mesh.triangles) {
    std::snprintf(line, sizeof(line), "f %d/%d %d/%d %d/%d\n", f[0] + 1, f[0] + 1, f[1] + 1,
                  f[1] + 1, f[2] + 1, f[2] + 1);
    obj += line;
  }
  const std::string mtl =
      "# terranav site mesh material\nnewmtl terranav_site\nKa 1 1 1\nKd 1 1 1\nKs 0 0 0\n"
      "illum 1\nmap_Kd " +
      png_name + "\n";
  WriteBytes(write_obj_path, obj);
  WriteBytes(write_mtl_path, mtl);
  WriteImage(write_png_path, TextureOrGrey(mesh));
}

void WriteObj(const std::string& obj_path, const TriangleMesh& mesh) {
  const std::vector<std::string> companions = ObjCompanionPaths(obj_path);
  WriteObj(obj_path, mesh, obj_path, companions[0], companions[1]);
}

void WritePly(const std::string& ply_path, const TriangleMesh& mesh) {
  CheckMesh(mesh, "WritePly");
  std::string bytes =
      "ply\nformat binary_little_endian 1.0\ncomment terranav site mesh, site frame (x east, y "
      "north, z up), metres\nelement vertex " +
      std::to_string(mesh.vertices_m.size()) +
      "\nproperty float x\nproperty float y\nproperty float z\nproperty uchar red\n"
      "property uchar green\nproperty uchar blue\nelement face " +
      std::to_string(mesh.triangles.size()) +
      "\nproperty list uchar int vertex_indices\nend_header\n";
  const size_t header = bytes.size();
  bytes.resize(header + mesh.vertices_m.size() * 15 + mesh.triangles.size() * 13);
  char* out = bytes.data() + header;
  const Image<uint8_t> tex = TextureOrGrey(mesh);
  for (size_t i = 0; i < mesh.vertices_m.size(); ++i) {  // x86 and ARM hosts are little endian
    std::memcpy(out, mesh.vertices_m[i].data(), 12);
    const std::array<double, 3> bgr =
        internal::SampleBilinear(tex, static_cast<double>(mesh.uv[i].x()) * tex.width() - 0.5,
                                 (1 - static_cast<double>(mesh.uv[i].y())) * tex.height() - 0.5);
    for (int c = 0; c < 3; ++c)
      out[12 + c] = static_cast<char>(std::clamp(std::lround(bgr[2 - c]), 0l, 255l));
    out += 15;
  }
  for (const Eigen::Vector3i& f : mesh.triangles) {
    *out = 3;
    std::memcpy(out + 1, f.data(), 12);
    out += 13;
  }
  WriteBytes(ply_path, bytes);
}

}  // namespace terranav::site
