// The site mesh and the DEM's pictures (terranav/site/mesh.h) on analytic DEMs: vertices on the
// cells, quads of seen cells only, a watertight surface without T-junctions, the simplification's
// stated error bound measured at every cell centre, the orthophoto atlas against an analytic
// texture rendered into synthetic views, OBJ and PLY read back by small parsers, and the
// hillshade against gdaldem's code on the same GeoTIFF.
#include "terranav/site/mesh.h"

#include <gdal_priv.h>
#include <gdal_utils.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <numeric>
#include <random>
#include <sstream>
#include <string>

#include "site/internal/mesh_internal.h"
#include "terranav/core/error.h"
#include "terranav/core/image_io.h"
#include "terranav/core/thread_pool.h"
#include "terranav/terrain/dem_reader.h"
#include "testing/data.h"
#include "testing/expect.h"
#include "testing/tolerances.h"

namespace terranav::site {
namespace {

using terrain::DemGrid;
using terrain::SiteDem;
using Height = std::function<double(double x_m, double y_m)>;
using Hole = std::function<bool(int col, int row)>;

SiteDem MakeDem(int w, int h, double posting_m, const Height& f, const Hole& hole = nullptr) {
  DemGrid g;
  g.width = w;
  g.height = h;
  g.posting_m = posting_m;
  g.x0_m = -0.5 * (w - 1) * posting_m;
  g.y0_m = 0.5 * (h - 1) * posting_m;
  SiteDem d = SiteDem::Empty(g);
  for (int r = 0; r < h; ++r) {
    for (int c = 0; c < w; ++c) {
      if (hole && hole(c, r)) continue;
      d.height_m(c, r) = static_cast<float>(f(g.X(c), g.Y(r)));
      d.sigma_m(c, r) = 0.01f;
      d.count(c, r) = 1;
      d.pair(c, r) = 0;
    }
  }
  return d;
}

double Plane(double x, double y) { return 0.2 + 0.3 * x - 0.15 * y; }
double Bump(double x, double y) {
  return 0.1 * x + 0.05 * y + 0.3 * std::exp(-(x * x + y * y) / (2 * 0.2 * 0.2));
}
bool Holes(int c, int r) {
  // A block, a single cell and a border notch: quads around each must go.
  return (c >= 10 && c <= 14 && r >= 6 && r <= 9) || (c == 25 && r == 20) || (c == 0 && r == 3);
}

bool Seen(const SiteDem& d, int c, int r) { return std::isfinite(d.height_m(c, r)); }

// Quads (top-left cell) of four seen cells.
long long FullQuads(const SiteDem& d) {
  long long n = 0;
  for (int r = 0; r + 1 < d.grid.height; ++r) {
    for (int c = 0; c + 1 < d.grid.width; ++c)
      n += Seen(d, c, r) && Seen(d, c + 1, r) && Seen(d, c, r + 1) && Seen(d, c + 1, r + 1);
  }
  return n;
}

// Grid position of a vertex (its cell), from its site coordinates.
std::array<int, 2> CellOf(const DemGrid& g, const Eigen::Vector3f& v) {
  return {static_cast<int>(std::lround(g.Col(v.x()))), static_cast<int>(std::lround(g.Row(v.y())))};
}

void ExpectVerticesOnCells(const SiteDem& d, const TriangleMesh& m) {
  int bad = 0;
  for (const Eigen::Vector3f& v : m.vertices_m) {
    const auto [c, r] = CellOf(d.grid, v);
    ASSERT_TRUE(c >= 0 && r >= 0 && c < d.grid.width && r < d.grid.height);
    EXPECT_NEAR(v.x(), d.grid.X(c), 1e-6);
    EXPECT_NEAR(v.y(), d.grid.Y(r), 1e-6);
    bad += v.z() != d.height_m(c, r);  // exactly the cell's float height
  }
  EXPECT_EQ(bad, 0);
}

// Every cell inside a triangle's grid bounding box is seen (no triangle touches UNSEEN); every
// triangle counter-clockwise seen from above.
void ExpectTrianglesOverSeenCellsOnly(const SiteDem& d, const TriangleMesh& m) {
  int touching = 0, clockwise = 0;
  for (const Eigen::Vector3i& t : m.triangles) {
    std::array<std::array<int, 2>, 3> cells;
    for (int k = 0; k < 3; ++k) cells[k] = CellOf(d.grid, m.vertices_m[t[k]]);
    const Eigen::Vector3f a = m.vertices_m[t[0]], b = m.vertices_m[t[1]], c = m.vertices_m[t[2]];
    clockwise += ((b.x() - a.x()) * (c.y() - a.y()) - (c.x() - a.x()) * (b.y() - a.y())) <= 0;
    const int c0 = std::min({cells[0][0], cells[1][0], cells[2][0]});
    const int c1 = std::max({cells[0][0], cells[1][0], cells[2][0]});
    const int r0 = std::min({cells[0][1], cells[1][1], cells[2][1]});
    const int r1 = std::max({cells[0][1], cells[1][1], cells[2][1]});
    for (int r = r0; r <= r1; ++r) {
      for (int cc = c0; cc <= c1; ++cc) touching += !Seen(d, cc, r);
    }
  }
  EXPECT_EQ(touching, 0);
  EXPECT_EQ(clockwise, 0);
}

// Watertight where the DEM is: every directed edge used once at most (consistent orientation),
// every undirected edge by one or two triangles, no vertex inside another edge (no T-junction),
// and the edges used once (the boundary) as long in total as the border between full quads and
// the rest (cells outside the grid count as UNSEEN).
void ExpectWatertight(const SiteDem& d, const TriangleMesh& m) {
  std::map<std::pair<int, int>, int> directed;
  for (const Eigen::Vector3i& t : m.triangles) {
    for (int k = 0; k < 3; ++k) ++directed[{t[k], t[(k + 1) % 3]}];
  }
  int repeated = 0;
  double boundary_cells = 0;
  std::map<std::array<int, 2>, int> vertex_at;
  for (size_t i = 0; i < m.vertices_m.size(); ++i)
    vertex_at[CellOf(d.grid, m.vertices_m[i])] = static_cast<int>(i);
  int t_junctions = 0;
  for (const auto& [e, n] : directed) {
    repeated += n > 1;
    if (!directed.count({e.second, e.first})) {
      const auto a = CellOf(d.grid, m.vertices_m[e.first]);
      const auto b = CellOf(d.grid, m.vertices_m[e.second]);
      boundary_cells += std::hypot(b[0] - a[0], b[1] - a[1]);
    }
    // Lattice points strictly inside the edge.
    const auto a = CellOf(d.grid, m.vertices_m[e.first]);
    const auto b = CellOf(d.grid, m.vertices_m[e.second]);
    const int g = std::gcd(std::abs(b[0] - a[0]), std::abs(b[1] - a[1]));
    for (int k = 1; k < g; ++k) {
      const std::array<int, 2> p{a[0] + (b[0] - a[0]) / g * k, a[1] + (b[1] - a[1]) / g * k};
      t_junctions += vertex_at.count(p) ? 1 : 0;
    }
  }
  EXPECT_EQ(repeated, 0);
  EXPECT_EQ(t_junctions, 0);
  auto full = [&](int c, int r) {
    return c >= 0 && r >= 0 && c + 1 < d.grid.width && r + 1 < d.grid.height && Seen(d, c, r) &&
           Seen(d, c + 1, r) && Seen(d, c, r + 1) && Seen(d, c + 1, r + 1);
  };
  long long border = 0;
  for (int r = -1; r < d.grid.height; ++r) {
    for (int c = -1; c < d.grid.width; ++c) {
      border += full(c, r) != full(c + 1, r);
      border += full(c, r) != full(c, r + 1);
    }
  }
  EXPECT_NEAR(boundary_cells, static_cast<double>(border), 1e-9);
}

// Largest |mesh(x, y) - height| over every seen cell the unsimplified mesh covers (a corner of a
// full quad), by barycentric interpolation in the triangle containing the cell centre; also
// checks that every such cell is inside some triangle.
double MaxVerticalError(const SiteDem& d, const TriangleMesh& m, int* uncovered) {
  std::vector<uint8_t> covered(static_cast<size_t>(d.grid.width) * d.grid.height, 0);
  for (int r = 0; r + 1 < d.grid.height; ++r) {
    for (int c = 0; c + 1 < d.grid.width; ++c) {
      if (Seen(d, c, r) && Seen(d, c + 1, r) && Seen(d, c, r + 1) && Seen(d, c + 1, r + 1)) {
        for (int k = 0; k < 4; ++k) covered[(r + k / 2) * d.grid.width + c + k % 2] = 1;
      }
    }
  }
  // Triangles listed at every cell of their grid bounding box.
  std::vector<std::vector<int>> at(covered.size());
  for (size_t ti = 0; ti < m.triangles.size(); ++ti) {
    int c0 = d.grid.width, c1 = -1, r0 = d.grid.height, r1 = -1;
    for (int k = 0; k < 3; ++k) {
      const auto cell = CellOf(d.grid, m.vertices_m[m.triangles[ti][k]]);
      c0 = std::min(c0, cell[0]);
      c1 = std::max(c1, cell[0]);
      r0 = std::min(r0, cell[1]);
      r1 = std::max(r1, cell[1]);
    }
    for (int r = r0; r <= r1; ++r) {
      for (int c = c0; c <= c1; ++c) at[r * d.grid.width + c].push_back(static_cast<int>(ti));
    }
  }
  double worst = 0;
  *uncovered = 0;
  for (int r = 0; r < d.grid.height; ++r) {
    for (int c = 0; c < d.grid.width; ++c) {
      if (!covered[r * d.grid.width + c]) continue;
      const double x = d.grid.X(c), y = d.grid.Y(r);
      bool found = false;
      for (const int ti : at[r * d.grid.width + c]) {
        const Eigen::Vector3i& t = m.triangles[ti];
        const Eigen::Vector3d a = m.vertices_m[t[0]].cast<double>();
        const Eigen::Vector3d b = m.vertices_m[t[1]].cast<double>();
        const Eigen::Vector3d e = m.vertices_m[t[2]].cast<double>();
        const double det = (b.x() - a.x()) * (e.y() - a.y()) - (e.x() - a.x()) * (b.y() - a.y());
        const double l1 = ((x - a.x()) * (e.y() - a.y()) - (e.x() - a.x()) * (y - a.y())) / det;
        const double l2 = ((b.x() - a.x()) * (y - a.y()) - (x - a.x()) * (b.y() - a.y())) / det;
        const double l0 = 1 - l1 - l2;
        const double eps = 1e-6;
        if (l0 < -eps || l1 < -eps || l2 < -eps) continue;
        const double z = l0 * a.z() + l1 * b.z() + l2 * e.z();
        worst = std::max(worst, std::abs(z - d.height_m(c, r)));
        found = true;
      }
      *uncovered += !found;
    }
  }
  return worst;
}

TEST(MeshFromDemTest, PlaneWithoutSimplificationIsTwoTrianglesPerQuad) {
  const SiteDem d = MakeDem(9, 7, 0.1, Plane);
  const TriangleMesh m = MeshFromDem(d, {});
  EXPECT_EQ(m.vertices_m.size(), 9u * 7u);
  EXPECT_EQ(m.uv.size(), m.vertices_m.size());
  EXPECT_EQ(m.triangles.size(), 2u * 8u * 6u);
  EXPECT_TRUE(m.texture.empty());
  ExpectVerticesOnCells(d, m);
  ExpectTrianglesOverSeenCellsOnly(d, m);
  ExpectWatertight(d, m);
}

TEST(MeshFromDemTest, UnseenCellsAndTheirQuadsAreLeftOut) {
  const SiteDem d = MakeDem(31, 23, 0.05, Bump, Holes);
  const TriangleMesh m = MeshFromDem(d, {});
  EXPECT_EQ(static_cast<long long>(m.triangles.size()), 2 * FullQuads(d));
  EXPECT_LT(FullQuads(d), 30ll * 22);  // the holes did remove quads
  ExpectVerticesOnCells(d, m);
  ExpectTrianglesOverSeenCellsOnly(d, m);
  ExpectWatertight(d, m);
  int uncovered = 0;
  // Every vertex is its cell: only the float32 coordinates' rounding remains.
  EXPECT_LE(MaxVerticalError(d, m, &uncovered), testing::kMeshInterpolationSlackM);
  EXPECT_EQ(uncovered, 0);
}

TEST(MeshFromDemTest, SimplifiedPlaneKeepsTheBoundAndFewTriangles) {
  for (const auto& [w, h] : {std::pair{65, 65}, std::pair{50, 37}}) {
    SCOPED_TRACE(::testing::Message() << w << "x" << h);
    const SiteDem d = MakeDem(w, h, 0.05, Plane);
    MeshOptions o;
    o.simplify_max_error_m = 0.005;
    const TriangleMesh full = MeshFromDem(d, {});
    const TriangleMesh m = MeshFromDem(d, {}, o);
    const double factor = static_cast<double>(full.triangles.size()) / m.triangles.size();
    std::printf("plane %dx%d: %zu -> %zu triangles (%.0fx fewer)\n", w, h, full.triangles.size(),
                m.triangles.size(), factor);
    // 64 x 64 quads are one block (4 triangles, asserted below). 49 x 36 quads are blocks of
    // 32, 16 and 4 quads and a ragged last column of 36 single quads (49 = 32 + 16 + 1) that
    // keeps 72 triangles and adds a vertex per quad to the fans beside it (176 in all, 20x):
    // 10x is the margin for a plane there, 1000x where the grid is one block.
    EXPECT_GE(factor, w == 65 ? 1000 : 10);
    int uncovered = 0;
    EXPECT_LE(MaxVerticalError(d, m, &uncovered),
              o.simplify_max_error_m + testing::kMeshInterpolationSlackM);
    EXPECT_EQ(uncovered, 0);
    ExpectVerticesOnCells(d, m);
    ExpectTrianglesOverSeenCellsOnly(d, m);
    ExpectWatertight(d, m);
  }
  const TriangleMesh one = MeshFromDem(MakeDem(65, 65, 0.05, Plane), {}, [] {
    MeshOptions o;
    o.simplify_max_error_m = 0.005;
    return o;
  }());
  EXPECT_EQ(one.triangles.size(), 4u);  // the whole 64x64-quad grid: one fan of its 4 corners
}

TEST(MeshFromDemTest, SimplifiedBumpWithHolesStaysWithinTheBound) {
  const SiteDem d = MakeDem(65, 49, 0.03, Bump, Holes);
  for (const double e : {0.002, 0.005, 0.02}) {
    SCOPED_TRACE(e);
    MeshOptions o;
    o.simplify_max_error_m = e;
    const TriangleMesh m = MeshFromDem(d, {}, o);
    int uncovered = 0;
    const double err = MaxVerticalError(d, m, &uncovered);
    std::printf("bump e=%.3f m: %zu triangles (unsimplified %lld), max error %.5f m\n", e,
                m.triangles.size(), 2 * FullQuads(d), err);
    EXPECT_LE(err, e + testing::kMeshInterpolationSlackM);
    EXPECT_GT(err, 0);  // it did simplify something
    EXPECT_EQ(uncovered, 0);
    EXPECT_LT(static_cast<long long>(m.triangles.size()), 2 * FullQuads(d));
    ExpectVerticesOnCells(d, m);
    ExpectTrianglesOverSeenCellsOnly(d, m);
    ExpectWatertight(d, m);
  }
}

// --- texture ---

constexpr double kTextureWavelengthM = 0.8;
double AnalyticTexture(double x, double y) {
  return 128 + 90 * std::sin(2 * M_PI * x / kTextureWavelengthM) *
                   std::cos(2 * M_PI * y / kTextureWavelengthM);
}

// A camera at `eye` looking at `target` (site frame), OpenCV axes (x right, y down).
Rigid3d LookAt(const Eigen::Vector3d& eye, const Eigen::Vector3d& target) {
  const Eigen::Vector3d z = (target - eye).normalized();
  const Eigen::Vector3d x = z.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d y = z.cross(x);
  Eigen::Matrix3d r;
  r.col(0) = x;
  r.col(1) = y;
  r.col(2) = z;
  return Rigid3d(r, eye);
}

// Renders the plane z = Plane(x, y) textured with AnalyticTexture (or 255 minus it) into a view:
// each pixel's ray (Unproject, distortion removed) meets the plane analytically.
TextureView RenderView(const Eigen::Vector3d& eye, const Eigen::Vector3d& target, bool inverted) {
  TextureView v;
  v.camera.width = 320;
  v.camera.height = 240;
  v.camera.fx = v.camera.fy = 300;
  v.camera.cx = 159.5;
  v.camera.cy = 119.5;
  v.camera.distortion.k1 = -0.05;
  v.camera.distortion.p1 = 0.001;
  v.site_from_camera = LookAt(eye, target);
  v.image = Image<uint8_t>(320, 240, 1, 0);
  const Eigen::Matrix3d rot = v.site_from_camera.RotationMatrix();
  for (int py = 0; py < 240; ++py) {
    for (int px = 0; px < 320; ++px) {
      const Eigen::Vector3d dir = rot * v.camera.Unproject(Eigen::Vector2d(px, py));
      // eye + t dir on z = 0.2 + 0.3 x - 0.15 y.
      const double den = dir.z() - 0.3 * dir.x() + 0.15 * dir.y();
      const double t = (0.2 + 0.3 * eye.x() - 0.15 * eye.y() - eye.z()) / den;
      if (!(t > 0)) continue;
      const Eigen::Vector3d p = eye + t * dir;
      const double i = AnalyticTexture(p.x(), p.y());
      v.image(px, py) = static_cast<uint8_t>(std::lround(inverted ? 255 - i : i));
    }
  }
  return v;
}

struct AtlasCheck {
  int painted = 0, non_grey = 0, wrong = 0;
  double worst_dn = 0;
};

// Compares each atlas texel whose centre lies inside a mesh triangle (barycentric margin 1e-4,
// so that a texel on an edge shared by triangles of two views is not judged) with the
// analytic texture at the texel's planimetric position (mesh.h: uv = planimetric position), or
// its inverse where `inverted(triangle)`; every other texel must be black.
AtlasCheck CheckAtlas(const SiteDem& d, const TriangleMesh& m,
                      const std::function<bool(const Eigen::Vector3i&)>& inverted) {
  const int n = m.texture.width();
  const double scale = static_cast<double>(n) / std::max(d.grid.width, d.grid.height);
  Image<int> owner(n, n, 1, -1);
  for (size_t ti = 0; ti < m.triangles.size(); ++ti) {
    std::array<Eigen::Vector2d, 3> t;
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2f& uv = m.uv[m.triangles[ti][k]];
      t[k] = Eigen::Vector2d(uv.x() * n, (1 - uv.y()) * n);
    }
    const double det =
        (t[1] - t[0]).x() * (t[2] - t[0]).y() - (t[2] - t[0]).x() * (t[1] - t[0]).y();
    const int x0 = std::max(0, static_cast<int>(std::min({t[0].x(), t[1].x(), t[2].x()})) - 1);
    const int x1 = std::min(n - 1, static_cast<int>(std::max({t[0].x(), t[1].x(), t[2].x()})) + 1);
    const int y0 = std::max(0, static_cast<int>(std::min({t[0].y(), t[1].y(), t[2].y()})) - 1);
    const int y1 = std::min(n - 1, static_cast<int>(std::max({t[0].y(), t[1].y(), t[2].y()})) + 1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        const Eigen::Vector2d q(x + 0.5, y + 0.5);
        const Eigen::Vector2d e = q - t[0];
        const double l1 = (e.x() * (t[2] - t[0]).y() - (t[2] - t[0]).x() * e.y()) / det;
        const double l2 = ((t[1] - t[0]).x() * e.y() - e.x() * (t[1] - t[0]).y()) / det;
        if (l1 > 1e-4 && l2 > 1e-4 && 1 - l1 - l2 > 1e-4) owner(x, y) = static_cast<int>(ti);
      }
    }
  }
  AtlasCheck out;
  for (int y = 0; y < n; ++y) {
    for (int x = 0; x < n; ++x) {
      const int ti = owner(x, y);
      const int c = m.texture(x, y, 0);
      if (ti < 0) continue;  // near an edge or outside: the tests check black texels apart
      ++out.painted;
      const double col = (x + 0.5) / scale - 0.5, row = (y + 0.5) / scale - 0.5;
      double want = AnalyticTexture(d.grid.X(col), d.grid.Y(row));
      if (inverted(m.triangles[ti])) want = 255 - want;
      const double err = std::abs(c - want);
      out.worst_dn = std::max(out.worst_dn, err);
      out.wrong += err > testing::kMeshTextureDn;
      out.non_grey +=
          m.texture(x, y, 0) != m.texture(x, y, 1) || m.texture(x, y, 1) != m.texture(x, y, 2);
    }
  }
  return out;
}

bool InView(const TextureView& v, const TriangleMesh& m, const Eigen::Vector3i& t) {
  const Rigid3d cfs = v.site_from_camera.Inverse();
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d q = cfs * m.vertices_m[t[k]].cast<double>();
    if (!(q.z() > 0)) return false;
    const Eigen::Vector2d p = v.camera.Project(q);
    if (p.x() < -0.5 || p.y() < -0.5 || p.x() > v.camera.width - 0.5 ||
        p.y() > v.camera.height - 0.5)
      return false;
  }
  return true;
}

TEST(MeshTextureTest, AtlasReproducesTheAnalyticTexture) {
  // 2 m square of plane, seen from 2.5 m south and 2 m up.
  SiteDem d = MakeDem(41, 41, 0.05, Plane,
                      [](int c, int r) { return c >= 18 && c <= 21 && r >= 5 && r <= 8; });
  const std::vector<TextureView> views = {RenderView({0, -2.5, 2.0}, {0, 0, 0.2}, false)};
  MeshOptions o;
  o.texture_size_px = 256;
  const TriangleMesh m = MeshFromDem(d, views, o);
  ASSERT_EQ(m.texture.width(), 256);
  ASSERT_EQ(m.texture.channels(), 3);
  for (const Eigen::Vector3i& t : m.triangles) ASSERT_TRUE(InView(views[0], m, t));
  const AtlasCheck c = CheckAtlas(d, m, [](const Eigen::Vector3i&) { return false; });
  std::printf("atlas: %d texels, worst %.2f DN\n", c.painted, c.worst_dn);
  // The mesh spans 40 x 40 quads of 256 / 41 texels, less the 5 x 5 quads around the hole; a
  // band of 1e-4 of a triangle along each edge is not judged (~0.1 % of the texels).
  const double texels_per_cell = 256.0 / 41;
  const double mesh_texels = (40 * 40 - 5 * 5) * texels_per_cell * texels_per_cell;
  EXPECT_GT(c.painted, 0.99 * mesh_texels);
  EXPECT_LT(c.painted, 1.01 * mesh_texels);
  EXPECT_EQ(c.wrong, 0) << "worst " << c.worst_dn << " DN";
  EXPECT_EQ(c.non_grey, 0);  // grey views give grey texels
  // The hole's interior (cells 19..20, rows 6..7 have no triangle) stays black.
  const double scale = texels_per_cell;
  for (int r = 6; r <= 7; ++r) {
    for (int col = 19; col <= 20; ++col) {
      const int x = static_cast<int>((col + 0.5) * scale), y = static_cast<int>((r + 0.5) * scale);
      EXPECT_EQ(m.texture(x, y, 0), 0) << col << "," << r;
    }
  }
  // Beyond the grid (the atlas is square, the grid's extent ends at 41 cells): black.
  EXPECT_EQ(m.texture(255, 255, 1), 0);
  // Threads paint bands of rows: one thread gives the same bytes.
  SetNumThreads(1);
  const TriangleMesh serial = MeshFromDem(d, views, o);
  SetNumThreads(0);
  EXPECT_EQ(std::memcmp(serial.texture.data(), m.texture.data(), 256 * 256 * 3), 0);
  // A simplified mesh is textured from its own (planar, here exact) triangles.
  o.simplify_max_error_m = 0.005;
  const TriangleMesh s = MeshFromDem(d, views, o);
  const AtlasCheck cs = CheckAtlas(d, s, [](const Eigen::Vector3i&) { return false; });
  EXPECT_LT(s.triangles.size(), m.triangles.size() / 4);
  EXPECT_EQ(cs.wrong, 0) << "worst " << cs.worst_dn << " DN";
}

TEST(MeshTextureTest, EachTriangleComesFromItsPairOrTheLargestView) {
  SiteDem d = MakeDem(41, 41, 0.05, Plane);
  // View 0 sees the whole square from afar; view 1 (an inverted texture, to tell them apart)
  // sees its west part from close by, so that it has the larger projected area where it sees.
  const std::vector<TextureView> views = {RenderView({0, -2.5, 2.0}, {0, 0, 0.2}, false),
                                          RenderView({-0.6, -0.9, 0.9}, {-0.6, 0, 0.05}, true)};
  MeshOptions o;
  o.texture_size_px = 256;
  int in_view1 = 0;
  {
    // pair 0 everywhere: view 0, which contains every triangle, wherever view 1 is larger.
    const TriangleMesh m = MeshFromDem(d, views, o);
    for (const Eigen::Vector3i& t : m.triangles) in_view1 += InView(views[1], m, t);
    const AtlasCheck c = CheckAtlas(d, m, [](const Eigen::Vector3i&) { return false; });
    EXPECT_EQ(c.wrong, 0) << "worst " << c.worst_dn;
  }
  ASSERT_GT(in_view1, 100);  // the test's geometry: view 1 does contain many triangles
  ASSERT_LT(in_view1, static_cast<int>(2 * 40 * 40) - 100);  // and not all of them
  for (const float pair : {1.0f, -1.0f}) {
    // pair 1: view 1 where it contains the triangle, else view 0 (the only one left); pair -1
    // (no pair known): the largest projected area, view 1 wherever it contains the triangle.
    SCOPED_TRACE(pair);
    for (int r = 0; r < 41; ++r) {
      for (int c = 0; c < 41; ++c) d.pair(c, r) = pair;
    }
    const TriangleMesh m = MeshFromDem(d, views, o);
    const AtlasCheck c =
        CheckAtlas(d, m, [&](const Eigen::Vector3i& t) { return InView(views[1], m, t); });
    EXPECT_EQ(c.wrong, 0) << "worst " << c.worst_dn;
  }
  // Pairs without a view are a caller's error.
  d.pair(3, 3) = 2;
  EXPECT_THROW(MeshFromDem(d, views, o), InvalidArgument);
}

TEST(MeshFromDemTest, RefusesBadOptionsAndViews) {
  const SiteDem d = MakeDem(5, 5, 0.1, Plane);
  MeshOptions o;
  o.texture_size_px = 100;
  try {
    MeshFromDem(d, {}, o);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_CONTAINS(e.what(), "MeshOptions.texture_size_px=100");
  }
  o = {};
  o.simplify_max_error_m = -1;
  EXPECT_THROW(MeshFromDem(d, {}, o), InvalidArgument);
  TextureView v = RenderView({0, -2.5, 2.0}, {0, 0, 0.2}, false);
  v.image = Image<uint8_t>(10, 10);
  try {
    MeshFromDem(d, {v}, {});
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_CONTAINS(e.what(), "views[0].image: 10x10x1, the camera needs 320x240");
  }
}

// --- files ---

// One temporary folder for the whole test binary (TempDir makes a new one per call).
std::string Tmp(const std::string& name) {
  static const std::string dir = testing::TempDir();
  return dir + "/" + name;
}

TriangleMesh TexturedTestMesh() {
  const SiteDem d = MakeDem(21, 17, 0.1, Plane, [](int c, int r) { return c == 7 && r == 5; });
  MeshOptions o;
  o.texture_size_px = 256;
  return MeshFromDem(d, {RenderView({0, -2.5, 2.0}, {0, 0, 0.2}, false)}, o);
}

TEST(MeshFilesTest, ObjMtlPngReadBack) {
  const TriangleMesh m = TexturedTestMesh();
  const std::string obj = Tmp("site.obj");
  WriteObj(obj, m);
  const std::vector<std::string> companions = ObjCompanionPaths(obj);
  ASSERT_EQ(companions.size(), 2u);
  EXPECT_EQ(companions[0], Tmp("site.mtl"));
  EXPECT_EQ(companions[1], Tmp("site.png"));
  // A tiny OBJ parser: v, vt, f v/vt, mtllib, usemtl.
  std::ifstream in(obj);
  std::string line, mtllib, usemtl;
  std::vector<Eigen::Vector3f> v;
  std::vector<Eigen::Vector2f> vt;
  std::vector<Eigen::Vector3i> f;
  int mismatched_vt = 0;
  while (std::getline(in, line)) {
    std::istringstream s(line);
    std::string tag;
    s >> tag;
    if (tag == "v") {
      float x, y, z;
      s >> x >> y >> z;
      v.emplace_back(x, y, z);
    } else if (tag == "vt") {
      float a, b;
      s >> a >> b;
      vt.emplace_back(a, b);
    } else if (tag == "f") {
      Eigen::Vector3i t;
      for (int k = 0; k < 3; ++k) {
        std::string item;
        s >> item;
        const size_t slash = item.find('/');
        ASSERT_NE(slash, std::string::npos) << line;
        t[k] = std::stoi(item.substr(0, slash)) - 1;
        mismatched_vt += std::stoi(item.substr(slash + 1)) - 1 != t[k];
      }
      f.push_back(t);
    } else if (tag == "mtllib") {
      s >> mtllib;
    } else if (tag == "usemtl") {
      s >> usemtl;
    }
  }
  EXPECT_EQ(mtllib, "site.mtl");
  ASSERT_EQ(v.size(), m.vertices_m.size());
  ASSERT_EQ(vt.size(), m.uv.size());
  ASSERT_EQ(f.size(), m.triangles.size());
  EXPECT_EQ(mismatched_vt, 0);
  for (size_t i = 0; i < v.size(); ++i) {
    EXPECT_EQ(v[i], m.vertices_m[i]);  // %.9g round-trips a float exactly
    EXPECT_EQ(vt[i], m.uv[i]);
  }
  for (size_t i = 0; i < f.size(); ++i) EXPECT_EQ(f[i], m.triangles[i]);
  std::ifstream mtl(companions[0]);
  std::string mtl_text((std::istreambuf_iterator<char>(mtl)), std::istreambuf_iterator<char>());
  EXPECT_CONTAINS(mtl_text, "newmtl " + usemtl + "\n");
  EXPECT_CONTAINS(mtl_text, "map_Kd site.png\n");
  const Image<uint8_t> png = ReadImage8(companions[1]);
  ASSERT_EQ(png.width(), m.texture.width());
  ASSERT_EQ(png.channels(), 3);
  EXPECT_EQ(std::memcmp(png.data(), m.texture.data(), m.texture.width() * m.texture.height() * 3),
            0);
  // Staged: bytes to temporaries, references to the final names.
  const std::string final_obj = Tmp("final.obj");
  WriteObj(final_obj, m, Tmp(".t1.obj"), Tmp(".t2.mtl"), Tmp(".t3.png"));
  std::ifstream staged(Tmp(".t1.obj"));
  std::string staged_text((std::istreambuf_iterator<char>(staged)),
                          std::istreambuf_iterator<char>());
  EXPECT_CONTAINS(staged_text, "mtllib final.mtl\n");
  std::ifstream staged_mtl(Tmp(".t2.mtl"));
  std::string staged_mtl_text((std::istreambuf_iterator<char>(staged_mtl)),
                              std::istreambuf_iterator<char>());
  EXPECT_CONTAINS(staged_mtl_text, "map_Kd final.png\n");
  EXPECT_TRUE(std::filesystem::exists(Tmp(".t3.png")));
  EXPECT_FALSE(std::filesystem::exists(Tmp("final.mtl")));
  EXPECT_THROW(WriteObj(Tmp("no_dir/x.obj"), m), IoError);
  EXPECT_THROW(WriteObj(Tmp("x.png"), m), InvalidArgument);
}

TEST(MeshFilesTest, PlyReadBack) {
  const TriangleMesh m = TexturedTestMesh();
  const std::string path = Tmp("site.ply");
  WritePly(path, m);
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::vector<std::string> header;
  size_t nv = 0, nf = 0;
  while (std::getline(in, line) && line != "end_header") {
    header.push_back(line);
    if (line.rfind("element vertex ", 0) == 0) nv = std::stoul(line.substr(15));
    if (line.rfind("element face ", 0) == 0) nf = std::stoul(line.substr(13));
  }
  ASSERT_EQ(line, "end_header");
  EXPECT_EQ(header[0], "ply");
  EXPECT_EQ(header[1], "format binary_little_endian 1.0");
  ASSERT_EQ(nv, m.vertices_m.size());
  ASSERT_EQ(nf, m.triangles.size());
  const std::vector<std::string> props = {"property float x",
                                          "property float y",
                                          "property float z",
                                          "property uchar red",
                                          "property uchar green",
                                          "property uchar blue",
                                          "property list uchar int vertex_indices"};
  for (const std::string& p : props)
    EXPECT_NE(std::find(header.begin(), header.end(), p), header.end()) << p;
  const int n = m.texture.width();
  int colour_off = 0;
  for (size_t i = 0; i < nv; ++i) {
    float xyz[3];
    uint8_t rgb[3];
    in.read(reinterpret_cast<char*>(xyz), 12);
    in.read(reinterpret_cast<char*>(rgb), 3);
    EXPECT_EQ(Eigen::Vector3f(xyz[0], xyz[1], xyz[2]), m.vertices_m[i]);
    // Colour: the texture at the vertex's uv, bilinear (texel centres at half-integers).
    const double tx = static_cast<double>(m.uv[i].x()) * n - 0.5;
    const double ty = (1 - static_cast<double>(m.uv[i].y())) * n - 0.5;
    const int x0 = static_cast<int>(std::floor(tx)), y0 = static_cast<int>(std::floor(ty));
    const double fx = tx - x0, fy = ty - y0;
    for (int c = 0; c < 3; ++c) {
      const int ch = 2 - c;  // PLY red is BGR's channel 2
      const double want =
          (1 - fy) * ((1 - fx) * m.texture(x0, y0, ch) + fx * m.texture(x0 + 1, y0, ch)) +
          fy * ((1 - fx) * m.texture(x0, y0 + 1, ch) + fx * m.texture(x0 + 1, y0 + 1, ch));
      colour_off += std::abs(rgb[c] - want) > 0.5 + 1e-9;
    }
  }
  EXPECT_EQ(colour_off, 0);
  for (size_t i = 0; i < nf; ++i) {
    uint8_t count = 0;
    int idx[3];
    in.read(reinterpret_cast<char*>(&count), 1);
    in.read(reinterpret_cast<char*>(idx), 12);
    ASSERT_EQ(count, 3);
    EXPECT_EQ(Eigen::Vector3i(idx[0], idx[1], idx[2]), m.triangles[i]);
  }
  EXPECT_TRUE(in.good());
  EXPECT_EQ(in.peek(), std::char_traits<char>::eof());
}

// --- pictures ---

TEST(DemPicturesTest, HillshadeOfAPlaneFacingTheSunIsLambertsCosine) {
  // z = 0.25 (x - y): the surface normal (-0.25, 0.25, 1) leans north-west, toward the default
  // sun (azimuth 315, elevation 45).
  const SiteDem d = MakeDem(
      12, 9, 0.1, [](double x, double y) { return 0.25 * (x - y); },
      [](int c, int r) { return c == 4 && r == 4; });
  const DemPictureOptions o;
  const Image<uint8_t> img = HillshadeImage(d, o);
  ASSERT_EQ(img.width(), 12);
  ASSERT_EQ(img.channels(), 3);
  const double az = o.sun_azimuth_deg * M_PI / 180, el = o.sun_elevation_deg * M_PI / 180;
  const Eigen::Vector3d sun(std::sin(az) * std::cos(el), std::cos(az) * std::cos(el), std::sin(el));
  const Eigen::Vector3d normal = Eigen::Vector3d(-0.25, 0.25, 1).normalized();
  const double want = 1 + 254 * normal.dot(sun);
  ASSERT_GT(std::abs(want - std::floor(want) - 0.5), 0.01);  // far from a rounding boundary
  for (int r = 0; r < 9; ++r) {
    for (int c = 0; c < 12; ++c) {
      if (c == 4 && r == 4) {
        EXPECT_EQ(img(c, r, 0), kUnseenBgr[0]);
        EXPECT_EQ(img(c, r, 1), kUnseenBgr[1]);
        EXPECT_EQ(img(c, r, 2), kUnseenBgr[2]);
        continue;
      }
      // Cells next to the hole or the border see their centre's height for the missing
      // neighbours: a plane's gradient changes there, so only full windows are analytic.
      const bool full =
          c > 0 && r > 0 && c < 11 && r < 8 && (std::abs(c - 4) > 1 || std::abs(r - 4) > 1);
      if (full) {
        EXPECT_EQ(img(c, r, 0), static_cast<int>(std::floor(want + 0.5))) << c << "," << r;
      }
      EXPECT_EQ(img(c, r, 0), img(c, r, 1));
      EXPECT_EQ(img(c, r, 1), img(c, r, 2));
    }
  }
}

TEST(DemPicturesTest, HillshadeEqualsGdaldemOnTheSameGeoTiff) {
  // The plane facing the sun of the analytic test, and a bump with holes.
  terrain::InitGdal();
  const std::vector<SiteDem> dems = {
      MakeDem(40, 30, 0.05, [](double x, double y) { return 0.25 * (x - y); }),
      MakeDem(40, 30, 0.05, Bump, Holes)};
  struct Sun {
    double az, alt, z;
  };
  for (size_t di = 0; di < dems.size(); ++di) {
    const SiteDem& d = dems[di];
    const std::string tif = Tmp("hs_in.tif");
    terrain::WriteSiteDemGeoTiff(tif, d);
    for (const Sun s : {Sun{315, 45, 1}, Sun{135, 30, 2}, Sun{70, 60, 0.5}}) {
      SCOPED_TRACE(::testing::Message()
                   << "dem " << di << ": " << s.az << " " << s.alt << " " << s.z);
      // gdaldem's own code (GDALDEMProcessing, the library form of the gdaldem program), in
      // process: the same result as the command line without a process per case.
      const std::string az = std::to_string(s.az), alt = std::to_string(s.alt),
                        z = std::to_string(s.z);
      const char* args[] = {"-b", "1",       "-az", az.c_str(), "-alt", alt.c_str(),
                            "-z", z.c_str(), "-of", "MEM",      nullptr};
      GDALDEMProcessingOptions* opts =
          GDALDEMProcessingOptionsNew(const_cast<char**>(args), nullptr);
      ASSERT_NE(opts, nullptr);
      GDALDatasetH src = GDALOpen(tif.c_str(), GA_ReadOnly);
      ASSERT_NE(src, nullptr);
      int usage_error = 0;
      GDALDatasetH dst = GDALDEMProcessing("", src, "hillshade", nullptr, opts, &usage_error);
      GDALDEMProcessingOptionsFree(opts);
      ASSERT_NE(dst, nullptr) << terrain::LastGdalError();
      Image<uint8_t> ref(40, 30);
      const CPLErr read = GDALRasterIO(GDALGetRasterBand(dst, 1), GF_Read, 0, 0, 40, 30, ref.data(),
                                       40, 30, GDT_Byte, 0, 0);
      GDALClose(dst);
      GDALClose(src);
      ASSERT_EQ(read, CE_None);
      DemPictureOptions o;
      o.sun_azimuth_deg = s.az;
      o.sun_elevation_deg = s.alt;
      o.z_factor = s.z;
      const Image<uint8_t> img = HillshadeImage(d, o);
      int compared = 0, differ = 0, guarded = 0;
      for (int r = 1; r < 29; ++r) {
        for (int c = 1; c < 39; ++c) {
          bool full = true;
          std::array<double, 9> win;
          for (int j = -1; j <= 1; ++j) {
            for (int i = -1; i <= 1; ++i) {
              full = full && Seen(d, c + i, r + j);
              win[(j + 1) * 3 + i + 1] = d.height_m(c + i, r + j);
            }
          }
          if (!full) continue;  // gdaldem leaves these nodata (0) without -compute_edges
          const double v = internal::HillshadeValue(win, 0.05, s.az, s.alt, s.z);
          if (std::abs(v - std::floor(v) - 0.5) < testing::kHillshadeRoundingGuardDn) {
            ++guarded;
            continue;
          }
          ++compared;
          differ += img(c, r, 0) != ref(c, r);
          if (img(c, r, 0) != ref(c, r) && differ == 1)
            ADD_FAILURE() << "first difference at (" << c << ", " << r << "): " << int(img(c, r, 0))
                          << " vs gdaldem " << int(ref(c, r));
        }
      }
      EXPECT_GT(compared, 800);
      EXPECT_LE(guarded, compared / 100);
      EXPECT_EQ(differ, 0);
    }
  }
}

TEST(DemPicturesTest, ColourReliefHasTheRampTheLegendAndTheScaleBar) {
  // Rising to the east, a plane (one shade everywhere), with a hole.
  const SiteDem d = MakeDem(
      50, 30, 0.04, [](double x, double) { return 0.5 * x; },
      [](int c, int r) { return c == 20 && r == 10; });
  const DemPictureOptions o;
  const Image<uint8_t> img = ColourReliefImage(d, o);
  const internal::ReliefLayout l = internal::ComputeReliefLayout(d.grid);
  ASSERT_EQ(img.width(), l.width_px);
  ASSERT_EQ(img.height(), l.height_px);
  EXPECT_GE(std::max(l.map_width_px, l.map_height_px), 400);
  EXPECT_EQ(l.map_width_px, 50 * l.magnification);
  const Image<uint8_t> shade = HillshadeImage(d, o);
  const double lo = d.height_m(0, 0), hi = d.height_m(49, 0);
  const int k = l.magnification;
  int off = 0;
  for (int r = 0; r < 30; ++r) {
    for (int c = 0; c < 50; ++c) {
      // Cell centre pixel (away from the scale bar's box at the bottom left).
      const int px = c * k + k / 2, py = r * k + k / 2;
      if (py > l.scale_bar_y_px - 24 && px < l.scale_bar_x0_px + l.scale_bar_px + 8) continue;
      std::array<uint8_t, 3> want{kUnseenBgr[0], kUnseenBgr[1], kUnseenBgr[2]};
      if (Seen(d, c, r)) {
        const auto ramp = internal::ReliefRampBgr((d.height_m(c, r) - lo) / (hi - lo));
        const double f = 0.25 + 0.75 * shade(c, r, 0) / 255.0;
        for (int ch = 0; ch < 3; ++ch) want[ch] = static_cast<uint8_t>(std::lround(ramp[ch] * f));
      }
      for (int ch = 0; ch < 3; ++ch) off += img(px, py, ch) != want[ch];
    }
  }
  EXPECT_EQ(off, 0);
  // The ramp runs from blue (low) to white (high), distinct colours.
  EXPECT_NE(internal::ReliefRampBgr(0), internal::ReliefRampBgr(1));
  EXPECT_GT(internal::ReliefRampBgr(0)[0], internal::ReliefRampBgr(0)[2]);  // blue > red
  // The legend bar: the ramp's top at the top (highest), bottom at the bottom.
  const int bx = l.bar_x0_px + l.bar_width_px / 2;
  for (int ch = 0; ch < 3; ++ch) {
    EXPECT_EQ(img(bx, l.bar_y0_px + 1, ch),
              internal::ReliefRampBgr(1.0 - 1.0 / (l.bar_y1_px - l.bar_y0_px))[ch]);
    EXPECT_EQ(img(bx, l.bar_y1_px - 1, ch),
              internal::ReliefRampBgr(1.0 / (l.bar_y1_px - l.bar_y0_px))[ch]);
  }
  // Tick labels: dark text pixels right of the bar.
  int text = 0;
  for (int y = l.bar_y0_px; y <= l.bar_y1_px; ++y) {
    for (int x = l.bar_x0_px + l.bar_width_px + 9; x < l.width_px; ++x) text += img(x, y, 0) < 100;
  }
  EXPECT_GT(text, 100);
  // The scale bar: a round length near a quarter of the map, drawn that many metres long.
  const double quarter = 0.25 * 50 * 0.04;
  EXPECT_LE(l.scale_bar_m, quarter);
  EXPECT_GT(l.scale_bar_m, quarter / 2.5);
  const double mantissa = l.scale_bar_m / std::pow(10.0, std::floor(std::log10(l.scale_bar_m)));
  EXPECT_TRUE(std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 ||
              std::abs(mantissa - 5) < 1e-9)
      << l.scale_bar_m;
  EXPECT_EQ(l.scale_bar_px, std::lround(l.scale_bar_m / 0.04 * k));
  int bar = 0;
  for (int x = l.scale_bar_x0_px; x < l.width_px && img(x, l.scale_bar_y_px, 0) == 0; ++x) ++bar;
  EXPECT_EQ(bar, l.scale_bar_px);
  EXPECT_EQ(img(l.scale_bar_x0_px - 1, l.scale_bar_y_px, 0), 255);
  // A DEM with nothing seen: all UNSEEN, no exception.
  const Image<uint8_t> none = ColourReliefImage(SiteDem::Empty(d.grid), o);
  EXPECT_EQ(none(k / 2, k / 2, 1), kUnseenBgr[1]);
}

TEST(DemPicturesTest, RefusesBadOptions) {
  const SiteDem d = MakeDem(5, 5, 0.1, Plane);
  DemPictureOptions o;
  o.sun_elevation_deg = 0;
  try {
    HillshadeImage(d, o);
    FAIL() << "no exception";
  } catch (const InvalidArgument& e) {
    EXPECT_CONTAINS(e.what(), "DemPictureOptions.sun_elevation_deg=0");
  }
  o = {};
  o.z_factor = -1;
  EXPECT_THROW(ColourReliefImage(d, o), InvalidArgument);
}

}  // namespace
}  // namespace terranav::site
