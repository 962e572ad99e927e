// Heightfield renderer: chunked LOD with skirts, reversed-Z float depth (infinite far plane),
// a second R32F target for camera-frame depth, and an orthographic shadow map.
#include "terranav/render/heightfield_renderer.h"

#define GL_GLEXT_PROTOTYPES 1
#include <GL/glcorearb.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>

#include "render/gl_shaders.h"
#include "terranav/core/error.h"
#include "terranav/core/log.h"

namespace terranav::render {

void RenderOptions::Validate() const {
  TN_OPTIONS_SCOPE("RenderOptions");
  TN_CHECK(sun_direction_world.allFinite() && sun_direction_world.norm() > 0, InvalidArgument,
           "RenderOptions.sun_direction_world=(" << sun_direction_world.transpose()
                                                 << "): must be finite and non-zero");
  TN_CHECK_OPTION_GE(sun_irradiance, 0);
  TN_CHECK_OPTION_GE(ambient, 0);
  TN_CHECK_OPTION_GE(sky_radiance, 0);
  TN_CHECK_OPTION_GE(sky_horizon_gain, 0);
  TN_CHECK_OPTION(haze_visibility_m >= 0, haze_visibility_m, "must be >= 0 (0: no haze)");
  TN_CHECK_OPTION_IN(shadow_map_size, 256, 8192);
  TN_CHECK_OPTION_GT(shadow_radius_m, 0);
  TN_CHECK_OPTION(body_radius_m >= 0, body_radius_m, "must be >= 0 (0: flat)");
  TN_CHECK(curvature_centre_xy_m.allFinite(), InvalidArgument,
           "RenderOptions.curvature_centre_xy_m: must be finite");
  TN_CHECK_OPTION_GT(lod_error_px, 0);
  TN_CHECK_OPTION_GT(near_m, 0);
}

void SensorOptions::Validate() const {
  TN_OPTIONS_SCOPE("SensorOptions");
  TN_CHECK_OPTION_GT(gain_dn, 0);
  TN_CHECK_OPTION(vignetting >= 0 && vignetting < 1, vignetting, "must be in [0, 1)");
  TN_CHECK_OPTION(gradient_x > -1 && gradient_x < 1, gradient_x, "must be in (-1, 1)");
  TN_CHECK_OPTION_GE(noise_sigma_dn, 0);
}

namespace {

uint64_t SplitMix64(uint64_t& state) {
  uint64_t z = (state += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}
double Uniform01(uint64_t& state) {
  return (static_cast<double>(SplitMix64(state) >> 11) + 0.5) * 0x1.0p-53;
}

}  // namespace

Image<uint8_t> ApplySensorModel(ImageView<const float> radiance, const SensorOptions& o,
                                uint64_t seed) {
  o.Validate();
  const int w = radiance.width(), h = radiance.height();
  Image<uint8_t> out(w, h);
  uint64_t state = seed * 0x2545F4914F6CDD1Dull + 1;
  const double cx = 0.5 * (w - 1), cy = 0.5 * (h - 1);
  const double r2_corner = std::max(cx * cx + cy * cy, 1e-12);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const double r2 = (x - cx) * (x - cx) + (y - cy) * (y - cy);
      const double falloff = (1.0 - o.vignetting * r2 / r2_corner) *
                             (1.0 + o.gradient_x * ((w > 1 ? x / double(w - 1) : 0.5) - 0.5));
      double dn = o.gain_dn * radiance(x, y) * falloff;
      if (o.noise_sigma_dn > 0) {
        const double u1 = Uniform01(state), u2 = Uniform01(state);
        dn += o.noise_sigma_dn * std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
      }
      out(x, y) = static_cast<uint8_t>(std::clamp(std::lround(dn), 0L, 255L));
    }
  }
  return out;
}

MeshObject MakeBox(const Eigen::Vector3f& a, const Eigen::Vector3f& b, double albedo) {
  MeshObject m;
  for (int i = 0; i < 8; ++i) {
    m.vertices_m.emplace_back((i & 1) ? b.x() : a.x(), (i & 2) ? b.y() : a.y(),
                              (i & 4) ? b.z() : a.z());
  }
  const uint32_t faces[6][4] = {{0, 1, 3, 2}, {4, 5, 7, 6}, {0, 1, 5, 4},
                                {2, 3, 7, 6}, {0, 2, 6, 4}, {1, 3, 7, 5}};
  for (const auto& f : faces) {
    m.triangles.insert(m.triangles.end(), {f[0], f[1], f[2], f[0], f[2], f[3]});
  }
  m.albedo = albedo;
  return m;
}

namespace {

void CheckGl(const char* where) {
  const GLenum err = glGetError();
  TN_CHECK(err == GL_NO_ERROR, Error, "OpenGL error 0x" << std::hex << err << " in " << where);
}

// prefix (may be null) and source are concatenated, as two source strings.
GLuint CompileShader(GLenum type, const char* prefix, const char* source, const char* name) {
  GLuint s = glCreateShader(type);
  const char* sources[2] = {prefix, source};
  if (prefix != nullptr) {
    glShaderSource(s, 2, sources, nullptr);
  } else {
    glShaderSource(s, 1, &source, nullptr);
  }
  glCompileShader(s);
  GLint ok = 0;
  glGetShaderiv(s, GL_COMPILE_STATUS, &ok);
  if (!ok) {
    char log[4096] = {0};
    glGetShaderInfoLog(s, sizeof(log), nullptr, log);
    glDeleteShader(s);
    TN_THROW(Error, "OpenGL: compiling " << name << " failed: " << log);
  }
  return s;
}

GLuint LinkProgram(const char* vs, const char* fs, const char* name) {
  GLuint v = CompileShader(GL_VERTEX_SHADER, nullptr, vs, name);
  GLuint f = CompileShader(GL_FRAGMENT_SHADER, internal::kFragmentCommon, fs, name);
  GLuint p = glCreateProgram();
  glAttachShader(p, v);
  glAttachShader(p, f);
  glLinkProgram(p);
  glDeleteShader(v);
  glDeleteShader(f);
  GLint ok = 0;
  glGetProgramiv(p, GL_LINK_STATUS, &ok);
  if (!ok) {
    char log[4096] = {0};
    glGetProgramInfoLog(p, sizeof(log), nullptr, log);
    glDeleteProgram(p);
    TN_THROW(Error, "OpenGL: linking " << name << " failed: " << log);
  }
  return p;
}

// A program with cached uniform locations.
class Program {
 public:
  Program() = default;
  Program(const char* vs, const char* fs, const char* name) : id_(LinkProgram(vs, fs, name)) {}
  GLuint id() const { return id_; }
  GLint Loc(const char* name) {
    auto it = locs_.find(name);
    if (it != locs_.end()) return it->second;
    const GLint l = glGetUniformLocation(id_, name);
    locs_.emplace(name, l);
    return l;
  }
  void Release() {
    if (id_) glDeleteProgram(id_);
    id_ = 0;
  }

 private:
  GLuint id_ = 0;
  std::map<std::string, GLint> locs_;
};

void SetMat4(GLint loc, const Eigen::Matrix4d& m) {
  const Eigen::Matrix4f f = m.cast<float>();
  glUniformMatrix4fv(loc, 1, GL_FALSE, f.data());  // Eigen is column-major, as GL expects
}

struct LevelMesh {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei index_count = 0;
  long long triangles = 0;
};

struct Chunk {
  int col0 = 0, row0 = 0;
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0;  // world extent
  double zmin = 0, zmax = 0;
  std::vector<double> error_m;  // per level (step 1, 2, 4, ...): max vertical error
};

struct LayerGpu {
  GLuint height_tex = 0, albedo_tex = 0;
  int w = 0, h = 0;
  double ox = 0, oy = 0, posting = 1, albedo = 0.5;
  int albedo_w = 0, albedo_h = 0;
  int chunk_cells = 64;
  std::vector<Chunk> chunks;
  double xmin = 0, xmax = 0, ymin = 0, ymax = 0, zmin = 0, zmax = 0;
};

struct MeshGpu {
  GLuint vao = 0, vbo = 0, ibo = 0;
  GLsizei index_count = 0;
  Rigid3d world_from_object;
  double albedo = 0.7;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
};

// Triangle-mesh interpolation of a level with step s (quads split along the (0,0)-(1,1) diagonal,
// as the index buffer does), evaluated at post (c, r) of the full grid.
double LevelHeight(ImageView<const float> hgt, int col0, int row0, int s, int c, int r) {
  const int w = hgt.width(), h = hgt.height();
  const int i = (c - col0) / s, j = (r - row0) / s;
  const int cl = std::min(col0 + i * s, w - 1), cr = std::min(col0 + (i + 1) * s, w - 1);
  const int rt = std::min(row0 + j * s, h - 1), rb = std::min(row0 + (j + 1) * s, h - 1);
  const double fu = cr > cl ? double(c - cl) / (cr - cl) : 0.0;
  const double fv = rb > rt ? double(r - rt) / (rb - rt) : 0.0;
  const double h00 = hgt(cl, rt), h10 = hgt(cr, rt), h01 = hgt(cl, rb), h11 = hgt(cr, rb);
  if (fu >= fv) return h00 + fu * (h10 - h00) + fv * (h11 - h10);
  return h00 + fv * (h01 - h00) + fu * (h11 - h01);
}

class GlHeightfieldRenderer final : public HeightfieldRenderer {
 public:
  explicit GlHeightfieldRenderer(std::shared_ptr<EglContext> context)
      : context_(std::move(context)) {
    TN_CHECK(context_ != nullptr, InvalidArgument, "HeightfieldRenderer::Create: context is null");
    context_->MakeCurrent();
    terrain_ = Program(internal::kTerrainVertex, internal::kTerrainFragment, "terrain shader");
    mesh_ = Program(internal::kMeshVertex, internal::kMeshFragment, "mesh shader");
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    // Fixed texture units: height 0, albedo 1, shadow map 2 (two sampler types on one unit is an
    // error).
    glUseProgram(terrain_.id());
    glUniform1i(terrain_.Loc("u_height"), 0);
    glUniform1i(terrain_.Loc("u_albedo"), 1);
    glUniform1i(terrain_.Loc("u_shadow"), 2);
    glUseProgram(mesh_.id());
    glUniform1i(mesh_.Loc("u_shadow"), 2);
    glUseProgram(0);
    CheckGl("renderer setup");
  }

  ~GlHeightfieldRenderer() override {
    try {
      context_->MakeCurrent();
      ReleaseLayers();
      ReleaseObjects();
      for (auto& [n, m] : level_meshes_) {
        glDeleteVertexArrays(1, &m.vao);
        glDeleteBuffers(1, &m.vbo);
        glDeleteBuffers(1, &m.ibo);
      }
      ReleaseFbo();
      if (shadow_fbo_) glDeleteFramebuffers(1, &shadow_fbo_);
      if (shadow_tex_) glDeleteTextures(1, &shadow_tex_);
      terrain_.Release();
      mesh_.Release();
    } catch (...) {
      // Destructors never throw; a lost context frees its objects anyway.
    }
  }

  void SetLayers(const std::vector<HeightfieldLayer>& layers) override {
    for (size_t k = 0; k < layers.size(); ++k) {
      const HeightfieldLayer& l = layers[k];
      const std::string name = "HeightfieldLayer[" + std::to_string(k) + "]";
      TN_CHECK(l.height_m.width() >= 2 && l.height_m.height() >= 2, InvalidArgument,
               name << ".height_m: " << l.height_m.width() << "x" << l.height_m.height()
                    << " must be at least 2x2 posts");
      TN_CHECK(l.height_m.width() <= context_->max_texture_size() &&
                   l.height_m.height() <= context_->max_texture_size(),
               InvalidArgument,
               name << ".height_m: " << l.height_m.width() << "x" << l.height_m.height()
                    << " exceeds GL_MAX_TEXTURE_SIZE " << context_->max_texture_size()
                    << "; split it into layers or subsample");
      TN_CHECK(std::isfinite(l.posting_m) && l.posting_m > 0, InvalidArgument,
               name << ".posting_m=" << l.posting_m << ": must be > 0");
      TN_CHECK(std::isfinite(l.origin_x_m) && std::isfinite(l.origin_y_m), InvalidArgument,
               name << ".origin: must be finite");
      TN_CHECK(
          l.chunk_cells >= 2 && l.chunk_cells <= 256 && (l.chunk_cells & (l.chunk_cells - 1)) == 0,
          InvalidArgument,
          name << ".chunk_cells=" << l.chunk_cells << ": must be a power of two in [2, 256]");
      TN_CHECK(l.albedo >= 0 && l.albedo <= 1, InvalidArgument,
               name << ".albedo=" << l.albedo << ": must be in [0, 1]");
      for (int y = 0; y < l.height_m.height(); ++y) {
        for (int x = 0; x < l.height_m.width(); ++x) {
          TN_CHECK(std::isfinite(l.height_m(x, y)), InvalidArgument,
                   name << ".height_m(" << x << "," << y << ")=" << l.height_m(x, y)
                        << ": must be finite");
        }
      }
    }
    context_->MakeCurrent();
    ReleaseLayers();
    ++scene_version_;
    for (const HeightfieldLayer& l : layers) layers_.push_back(Upload(l));
    CheckGl("SetLayers");
  }

  void SetObjects(const std::vector<MeshObject>& objects) override {
    context_->MakeCurrent();
    ReleaseObjects();
    ++scene_version_;
    for (size_t k = 0; k < objects.size(); ++k) {
      const MeshObject& o = objects[k];
      TN_CHECK(o.triangles.size() % 3 == 0, InvalidArgument,
               "MeshObject[" << k << "].triangles: size " << o.triangles.size()
                             << " is not a multiple of 3");
      for (uint32_t i : o.triangles) {
        TN_CHECK(i < o.vertices_m.size(), InvalidArgument,
                 "MeshObject[" << k << "].triangles: index " << i << " >= " << o.vertices_m.size()
                               << " vertices");
      }
      MeshGpu g;
      glGenVertexArrays(1, &g.vao);
      glBindVertexArray(g.vao);
      glGenBuffers(1, &g.vbo);
      glBindBuffer(GL_ARRAY_BUFFER, g.vbo);
      glBufferData(GL_ARRAY_BUFFER, o.vertices_m.size() * sizeof(Eigen::Vector3f),
                   o.vertices_m.data(), GL_STATIC_DRAW);
      glEnableVertexAttribArray(0);
      glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, sizeof(Eigen::Vector3f), nullptr);
      glGenBuffers(1, &g.ibo);
      glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, g.ibo);
      glBufferData(GL_ELEMENT_ARRAY_BUFFER, o.triangles.size() * sizeof(uint32_t),
                   o.triangles.data(), GL_STATIC_DRAW);
      glBindVertexArray(0);
      g.index_count = static_cast<GLsizei>(o.triangles.size());
      g.world_from_object = o.world_from_object;
      g.albedo = o.albedo;
      objects_.push_back(g);
    }
    CheckGl("SetObjects");
  }

  RenderedView Render(const PinholeCamera& camera, const Rigid3d& world_from_camera,
                      const RenderOptions& options) override {
    camera.Validate("HeightfieldRenderer::Render camera");
    options.Validate();
    timing_.Clear();
    if (camera.distortion.IsZero()) return RenderPinhole(camera, world_from_camera, options);
    // Undistorted canvas covering every ray of the distorted camera.
    double umin = 1e300, umax = -1e300, vmin = 1e300, vmax = -1e300;
    auto extend = [&](double x, double y) {
      const Eigen::Vector3d ray = camera.Unproject({x, y});
      const double u = camera.fx * ray.x() / ray.z() + camera.cx;
      const double v = camera.fy * ray.y() / ray.z() + camera.cy;
      umin = std::min(umin, u);
      umax = std::max(umax, u);
      vmin = std::min(vmin, v);
      vmax = std::max(vmax, v);
    };
    const int steps = 64;
    for (int i = 0; i <= steps; ++i) {
      const double fx = (camera.width - 1) * double(i) / steps,
                   fy = (camera.height - 1) * double(i) / steps;
      extend(fx, 0);
      extend(fx, camera.height - 1);
      extend(0, fy);
      extend(camera.width - 1, fy);
    }
    PinholeCamera canvas = camera;
    canvas.distortion = Distortion{};
    const double u0 = std::floor(umin) - 2, v0 = std::floor(vmin) - 2;
    canvas.width = static_cast<int>(std::ceil(umax - u0)) + 3;
    canvas.height = static_cast<int>(std::ceil(vmax - v0)) + 3;
    TN_CHECK(
        canvas.width <= 3 * camera.width && canvas.height <= 3 * camera.height, InvalidArgument,
        "HeightfieldRenderer::Render: the distortion of the camera needs an undistorted canvas of "
            << canvas.width << "x" << canvas.height << ", more than 3x the image");
    canvas.cx = camera.cx - u0;
    canvas.cy = camera.cy - v0;
    RenderedView full = RenderPinhole(canvas, world_from_camera, options);
    ScopedStageTimer t(timing_, "undistort");
    RenderedView out;
    out.triangles = full.triangles;
    out.radiance = Image<float>(camera.width, camera.height);
    out.depth_m = Image<float>(camera.width, camera.height);
    out.sky_mask = Image<uint8_t>(camera.width, camera.height);
    for (int y = 0; y < camera.height; ++y) {
      for (int x = 0; x < camera.width; ++x) {
        const Eigen::Vector3d ray = camera.Unproject({double(x), double(y)});
        const double u = canvas.fx * ray.x() / ray.z() + canvas.cx;
        const double v = canvas.fy * ray.y() / ray.z() + canvas.cy;
        const int iu = std::clamp(static_cast<int>(std::floor(u)), 0, canvas.width - 2);
        const int iv = std::clamp(static_cast<int>(std::floor(v)), 0, canvas.height - 2);
        const double a = std::clamp(u - iu, 0.0, 1.0), b = std::clamp(v - iv, 0.0, 1.0);
        const auto& r = full.radiance;
        out.radiance(x, y) =
            static_cast<float>((1 - b) * ((1 - a) * r(iu, iv) + a * r(iu + 1, iv)) +
                               b * ((1 - a) * r(iu, iv + 1) + a * r(iu + 1, iv + 1)));
        const int nu = std::clamp(static_cast<int>(std::lround(u)), 0, canvas.width - 1);
        const int nv = std::clamp(static_cast<int>(std::lround(v)), 0, canvas.height - 1);
        out.depth_m(x, y) = full.depth_m(nu, nv);
        out.sky_mask(x, y) = full.sky_mask(nu, nv);
      }
    }
    return out;
  }

  const TimingReport& last_timing() const override { return timing_; }

 private:
  LayerGpu Upload(const HeightfieldLayer& l) {
    LayerGpu g;
    g.w = l.height_m.width();
    g.h = l.height_m.height();
    g.ox = l.origin_x_m;
    g.oy = l.origin_y_m;
    g.posting = l.posting_m;
    g.albedo = l.albedo;
    g.chunk_cells = l.chunk_cells;
    g.xmin = g.ox;
    g.xmax = g.ox + (g.w - 1) * g.posting;
    g.ymax = g.oy;
    g.ymin = g.oy - (g.h - 1) * g.posting;
    glGenTextures(1, &g.height_tex);
    glBindTexture(GL_TEXTURE_2D, g.height_tex);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_R32F, g.w, g.h);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glPixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(l.height_m.stride()));
    glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, g.w, g.h, GL_RED, GL_FLOAT, l.height_m.data());
    glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    if (!l.albedo_texture.empty()) {
      TN_CHECK(l.albedo_texture.channels() == 1, InvalidArgument,
               "HeightfieldLayer.albedo_texture: must be grey (1 channel), has "
                   << l.albedo_texture.channels());
      g.albedo_w = l.albedo_texture.width();
      g.albedo_h = l.albedo_texture.height();
      const int levels =
          1 + static_cast<int>(std::floor(std::log2(std::max(g.albedo_w, g.albedo_h))));
      glGenTextures(1, &g.albedo_tex);
      glBindTexture(GL_TEXTURE_2D, g.albedo_tex);
      glTexStorage2D(GL_TEXTURE_2D, levels, GL_R8, g.albedo_w, g.albedo_h);
      glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
      glPixelStorei(GL_UNPACK_ROW_LENGTH, static_cast<GLint>(l.albedo_texture.stride()));
      glTexSubImage2D(GL_TEXTURE_2D, 0, 0, 0, g.albedo_w, g.albedo_h, GL_RED, GL_UNSIGNED_BYTE,
                      l.albedo_texture.data());
      glPixelStorei(GL_UNPACK_ROW_LENGTH, 0);
      glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
      glGenerateMipmap(GL_TEXTURE_2D);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
      glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    }
    // Chunks and their per-level errors.
    const int c = g.chunk_cells;
    int nlevels = 0;
    for (int s = 1; s <= c; s *= 2) ++nlevels;
    g.zmin = 1e300;
    g.zmax = -1e300;
    for (int row0 = 0; row0 < g.h - 1; row0 += c) {
      for (int col0 = 0; col0 < g.w - 1; col0 += c) {
        Chunk ch;
        ch.col0 = col0;
        ch.row0 = row0;
        const int col1 = std::min(col0 + c, g.w - 1), row1 = std::min(row0 + c, g.h - 1);
        ch.xmin = g.ox + col0 * g.posting;
        ch.xmax = g.ox + col1 * g.posting;
        ch.ymax = g.oy - row0 * g.posting;
        ch.ymin = g.oy - row1 * g.posting;
        double zmin = 1e300, zmax = -1e300;
        for (int r = row0; r <= row1; ++r) {
          for (int q = col0; q <= col1; ++q) {
            zmin = std::min<double>(zmin, l.height_m(q, r));
            zmax = std::max<double>(zmax, l.height_m(q, r));
          }
        }
        ch.zmin = zmin;
        ch.zmax = zmax;
        g.zmin = std::min(g.zmin, zmin);
        g.zmax = std::max(g.zmax, zmax);
        double prev = 0;
        for (int s = 1; s <= c; s *= 2) {
          double err = 0;
          if (s > 1) {
            for (int r = row0; r <= row1; ++r) {
              for (int q = col0; q <= col1; ++q) {
                err = std::max(
                    err, std::abs(LevelHeight(l.height_m, col0, row0, s, q, r) - l.height_m(q, r)));
              }
            }
          }
          prev = std::max(prev, err);  // monotone in the step
          ch.error_m.push_back(prev);
        }
        g.chunks.push_back(std::move(ch));
      }
    }
    for (int s = 1; s <= c; s *= 2) EnsureLevelMesh(c / s);
    return g;
  }

  void EnsureLevelMesh(int n) {
    if (level_meshes_.count(n)) return;
    struct Vertex {
      int32_t i, j;
      float skirt;
    };
    std::vector<Vertex> v;
    std::vector<uint32_t> idx;
    for (int j = 0; j <= n; ++j) {
      for (int i = 0; i <= n; ++i) v.push_back({i, j, 0.f});
    }
    auto id = [n](int i, int j) { return static_cast<uint32_t>(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j) {
      for (int i = 0; i < n; ++i) {
        idx.insert(idx.end(), {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j), id(i + 1, j + 1),
                               id(i, j + 1)});
      }
    }
    // Skirts: a vertical strip below each of the four edges.
    auto skirt_edge = [&](auto point) {
      for (int k = 0; k < n; ++k) {
        const auto [i0, j0] = point(k);
        const auto [i1, j1] = point(k + 1);
        const uint32_t base = static_cast<uint32_t>(v.size());
        v.push_back({i0, j0, 1.f});
        v.push_back({i1, j1, 1.f});
        idx.insert(idx.end(), {id(i0, j0), id(i1, j1), base + 1, id(i0, j0), base + 1, base});
      }
    };
    skirt_edge([](int k) { return std::pair<int, int>{k, 0}; });
    skirt_edge([n](int k) { return std::pair<int, int>{k, n}; });
    skirt_edge([](int k) { return std::pair<int, int>{0, k}; });
    skirt_edge([n](int k) { return std::pair<int, int>{n, k}; });
    LevelMesh m;
    glGenVertexArrays(1, &m.vao);
    glBindVertexArray(m.vao);
    glGenBuffers(1, &m.vbo);
    glBindBuffer(GL_ARRAY_BUFFER, m.vbo);
    glBufferData(GL_ARRAY_BUFFER, v.size() * sizeof(Vertex), v.data(), GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribIPointer(0, 2, GL_INT, sizeof(Vertex), nullptr);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 1, GL_FLOAT, GL_FALSE, sizeof(Vertex), reinterpret_cast<void*>(8));
    glGenBuffers(1, &m.ibo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, m.ibo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, idx.size() * sizeof(uint32_t), idx.data(),
                 GL_STATIC_DRAW);
    glBindVertexArray(0);
    m.index_count = static_cast<GLsizei>(idx.size());
    m.triangles = static_cast<long long>(idx.size() / 3);
    level_meshes_[n] = m;
  }

  void ReleaseLayers() {
    for (LayerGpu& g : layers_) {
      glDeleteTextures(1, &g.height_tex);
      if (g.albedo_tex) glDeleteTextures(1, &g.albedo_tex);
    }
    layers_.clear();
  }
  void ReleaseObjects() {
    for (MeshGpu& g : objects_) {
      glDeleteVertexArrays(1, &g.vao);
      glDeleteBuffers(1, &g.vbo);
      glDeleteBuffers(1, &g.ibo);
    }
    objects_.clear();
  }
  void ReleaseFbo() {
    if (fbo_) glDeleteFramebuffers(1, &fbo_);
    if (color_tex_[0]) glDeleteTextures(2, color_tex_);
    if (depth_rb_) glDeleteRenderbuffers(1, &depth_rb_);
    fbo_ = 0;
    color_tex_[0] = color_tex_[1] = 0;
    depth_rb_ = 0;
    fbo_w_ = fbo_h_ = 0;
  }

  void EnsureFbo(int w, int h) {
    if (fbo_ && w == fbo_w_ && h == fbo_h_) return;
    // Checked before any GL object exists: a size the context cannot hold is a bad argument with
    // the limit in the message, not an incomplete framebuffer.
    TN_CHECK(
        w >= 1 && h >= 1 && w <= context_->max_texture_size() && h <= context_->max_texture_size(),
        InvalidArgument,
        "render: image " << w << "x" << h << " px exceeds this OpenGL context's limit of "
                         << context_->max_texture_size() << " px a side (GL_MAX_TEXTURE_SIZE)");
    ReleaseFbo();
    glGenFramebuffers(1, &fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glGenTextures(2, color_tex_);
    for (int k = 0; k < 2; ++k) {
      glBindTexture(GL_TEXTURE_2D, color_tex_[k]);
      glTexStorage2D(GL_TEXTURE_2D, 1, GL_R32F, w, h);
      glFramebufferTexture2D(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0 + k, GL_TEXTURE_2D, color_tex_[k],
                             0);
    }
    glGenRenderbuffers(1, &depth_rb_);
    glBindRenderbuffer(GL_RENDERBUFFER, depth_rb_);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_rb_);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    // Incomplete although within the limits: the driver could not allocate it (out of memory).
    TN_CHECK(status == GL_FRAMEBUFFER_COMPLETE, DeviceUnavailableError,
             "OpenGL: framebuffer " << w << "x" << h << " incomplete (out of memory?), status 0x"
                                    << std::hex << status);
    fbo_w_ = w;
    fbo_h_ = h;
  }

  void EnsureShadowMap(int size) {
    if (shadow_fbo_ && size == shadow_size_) return;
    if (shadow_fbo_) glDeleteFramebuffers(1, &shadow_fbo_);
    if (shadow_tex_) glDeleteTextures(1, &shadow_tex_);
    glGenTextures(1, &shadow_tex_);
    glBindTexture(GL_TEXTURE_2D, shadow_tex_);
    glTexStorage2D(GL_TEXTURE_2D, 1, GL_DEPTH_COMPONENT32F, size, size);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_MODE, GL_COMPARE_REF_TO_TEXTURE);
    glTexParameteri(GL_TEXTURE_2D, GL_TEXTURE_COMPARE_FUNC, GL_LEQUAL);
    glGenFramebuffers(1, &shadow_fbo_);
    glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo_);
    glFramebufferTexture2D(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_TEXTURE_2D, shadow_tex_, 0);
    glDrawBuffer(GL_NONE);
    glReadBuffer(GL_NONE);
    const GLenum status = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    TN_CHECK(status == GL_FRAMEBUFFER_COMPLETE, DeviceUnavailableError,
             "OpenGL: shadow framebuffer " << size << "x" << size
                                           << " incomplete (out of memory?), status 0x" << std::hex
                                           << status);
    shadow_size_ = size;
    shadow_valid_ = false;
  }

  // Sets the terrain uniforms shared by both passes for layer k.
  void SetLayerUniforms(size_t k, const Eigen::Vector3d& cam, const RenderOptions& o) {
    const LayerGpu& g = layers_[k];
    Program& p = terrain_;
    glActiveTexture(GL_TEXTURE0);
    glBindTexture(GL_TEXTURE_2D, g.height_tex);
    glUniform2i(p.Loc("u_size"), g.w, g.h);
    glUniform1f(p.Loc("u_posting"), static_cast<float>(g.posting));
    glUniform1f(p.Loc("u_inv_2r"),
                o.body_radius_m > 0 ? static_cast<float>(0.5 / o.body_radius_m) : 0.f);
    glUniform2f(p.Loc("u_curv_rel"), static_cast<float>(o.curvature_centre_xy_m.x() - cam.x()),
                static_cast<float>(o.curvature_centre_xy_m.y() - cam.y()));
    glActiveTexture(GL_TEXTURE1);
    glBindTexture(GL_TEXTURE_2D, g.albedo_tex);
    glUniform1i(p.Loc("u_has_albedo"), g.albedo_tex != 0 ? 1 : 0);
    glUniform1f(p.Loc("u_albedo_const"), static_cast<float>(g.albedo));
    if (g.albedo_tex) {
      // Post (0,0) -> centre of texel 0, post (w-1, h-1) -> centre of the last texel.
      const double sx = (g.albedo_w - 1.0) / (g.w - 1.0) / g.albedo_w;
      const double sy = (g.albedo_h - 1.0) / (g.h - 1.0) / g.albedo_h;
      glUniform2f(p.Loc("u_albedo_scale"), static_cast<float>(sx), static_cast<float>(sy));
      glUniform2f(p.Loc("u_albedo_offset"), static_cast<float>(0.5 / g.albedo_w),
                  static_cast<float>(0.5 / g.albedo_h));
    }
    const bool hole = k + 1 < layers_.size();
    glUniform1i(p.Loc("u_has_hole"), hole ? 1 : 0);
    if (hole) {
      const LayerGpu& f = layers_[k + 1];
      glUniform4f(p.Loc("u_hole_rel"), static_cast<float>(f.xmin + f.posting - cam.x()),
                  static_cast<float>(f.ymin + f.posting - cam.y()),
                  static_cast<float>(f.xmax - f.posting - cam.x()),
                  static_cast<float>(f.ymax - f.posting - cam.y()));
    }
  }

  double CurvatureDrop(const Chunk& ch, const RenderOptions& o) const {
    if (o.body_radius_m <= 0) return 0;
    const double dx = std::max(std::abs(ch.xmin - o.curvature_centre_xy_m.x()),
                               std::abs(ch.xmax - o.curvature_centre_xy_m.x()));
    const double dy = std::max(std::abs(ch.ymin - o.curvature_centre_xy_m.y()),
                               std::abs(ch.ymax - o.curvature_centre_xy_m.y()));
    return (dx * dx + dy * dy) / (2 * o.body_radius_m);
  }

  // Draws chunk `ch` of layer g at level index `lev`; returns the triangle count.
  long long DrawChunk(const LayerGpu& g, const Chunk& ch, int lev, const Eigen::Vector3d& cam) {
    const int s = 1 << lev;
    const LevelMesh& m = level_meshes_.at(g.chunk_cells / s);
    glUniform2i(terrain_.Loc("u_chunk0"), ch.col0, ch.row0);
    glUniform3f(
        terrain_.Loc("u_chunk_rel"), static_cast<float>(g.ox + ch.col0 * g.posting - cam.x()),
        static_cast<float>(g.oy - ch.row0 * g.posting - cam.y()), static_cast<float>(-cam.z()));
    glUniform1i(terrain_.Loc("u_step"), s);
    // Skirts reach below the largest crack a neighbour of any level can leave.
    glUniform1f(terrain_.Loc("u_skirt_m"), static_cast<float>(ch.error_m.back() + 2 * g.posting));
    glBindVertexArray(m.vao);
    glDrawElements(GL_TRIANGLES, m.index_count, GL_UNSIGNED_INT, nullptr);
    return m.triangles;
  }

  RenderedView RenderPinhole(const PinholeCamera& cam, const Rigid3d& world_from_camera,
                             const RenderOptions& o) {
    TN_CHECK(!layers_.empty() || !objects_.empty(), InvalidArgument,
             "HeightfieldRenderer::Render: no layers or objects set");
    context_->MakeCurrent();
    const int w = cam.width, h = cam.height;
    const Eigen::Vector3d c = world_from_camera.translation();
    const Eigen::Matrix3d r_wc = world_from_camera.RotationMatrix();
    const Eigen::Matrix3d r_cw = r_wc.transpose();
    Eigen::Matrix4d proj = Eigen::Matrix4d::Zero();
    proj(0, 0) = 2 * cam.fx / w;
    proj(0, 2) = 2 * (cam.cx + 0.5) / w - 1;
    proj(1, 1) = -2 * cam.fy / h;
    proj(1, 2) = 1 - 2 * (cam.cy + 0.5) / h;
    proj(2, 3) = o.near_m;  // reversed Z, infinite far: depth = near / z
    proj(3, 2) = 1;
    Eigen::Matrix4d view = Eigen::Matrix4d::Identity();
    view.topLeftCorner<3, 3>() = r_cw;
    const Eigen::Matrix4d clip_from_rel = proj * view;
    const Eigen::Vector3d cam_z = r_wc.col(2);
    const Eigen::Vector3d sun = o.sun_direction_world.normalized();
    const double fmax = std::max(cam.fx, cam.fy);

    // Frustum in the camera frame (with a margin of one pixel).
    const double xl = (-0.5 - 1 - cam.cx) / cam.fx, xr = (w - 0.5 + 1 - cam.cx) / cam.fx;
    const double yt = (-0.5 - 1 - cam.cy) / cam.fy, yb = (h - 0.5 + 1 - cam.cy) / cam.fy;
    auto visible = [&](const Chunk& ch, double zlo) {
      int out_l = 0, out_r = 0, out_t = 0, out_b = 0, behind = 0;
      for (int k = 0; k < 8; ++k) {
        const Eigen::Vector3d p(k & 1 ? ch.xmax : ch.xmin, k & 2 ? ch.ymax : ch.ymin,
                                k & 4 ? ch.zmax : zlo);
        const Eigen::Vector3d q = r_cw * (p - c);
        behind += q.z() < o.near_m;
        out_l += q.x() < xl * q.z();
        out_r += q.x() > xr * q.z();
        out_t += q.y() < yt * q.z();
        out_b += q.y() > yb * q.z();
      }
      return behind < 8 && out_l < 8 && out_r < 8 && out_t < 8 && out_b < 8;
    };

    // Shadow map around the camera.
    const bool shadows = o.shadows && o.compute_radiance && sun.z() > 1e-6;
    Eigen::Matrix4d light_from_rel = Eigen::Matrix4d::Identity();
    double shadow_texel_m = 0;
    if (shadows) {
      ScopedStageTimer t(timing_, "shadow map");
      const double r = o.shadow_radius_m;
      // The map is anchored at a snapped centre near the camera and reused while the camera stays
      // near it (the lander's whole acquisition, a rover for several frames).
      const double snap = 0.25 * r;
      const Eigen::Vector3d anchor(std::round(c.x() / snap) * snap, std::round(c.y() / snap) * snap,
                                   std::round(c.z() / 10.0) * 10.0);
      const bool reuse =
          shadow_valid_ && shadow_version_ == scene_version_ && shadow_anchor_ == anchor &&
          shadow_radius_ == r && shadow_sun_ == sun && shadow_size_ == o.shadow_map_size &&
          shadow_body_radius_ == o.body_radius_m && shadow_curv_ == o.curvature_centre_xy_m;
      if (!reuse) {
        RenderShadowMap(anchor, sun, o);
        shadow_valid_ = true;
        shadow_version_ = scene_version_;
        shadow_anchor_ = anchor;
        shadow_radius_ = r;
        shadow_sun_ = sun;
        shadow_body_radius_ = o.body_radius_m;
        shadow_curv_ = o.curvature_centre_xy_m;
      }
      Eigen::Matrix4d shift = Eigen::Matrix4d::Identity();
      shift.topRightCorner<3, 1>() = c - anchor;  // camera-relative -> anchor-relative
      light_from_rel = light_from_anchor_ * shift;
      shadow_texel_m = shadow_texel_m_;
    }

    RenderedView out;
    {
      ScopedStageTimer t(timing_, "draw");
      EnsureFbo(w, h);
      glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
      const GLenum bufs[2] = {GL_COLOR_ATTACHMENT0, GL_COLOR_ATTACHMENT1};
      glDrawBuffers(2, bufs);
      glViewport(0, 0, w, h);
      const float zero[4] = {0, 0, 0, 0};
      glClearBufferfv(GL_COLOR, 0, zero);
      glClearBufferfv(GL_COLOR, 1, zero);
      glEnable(GL_DEPTH_TEST);
      glDepthFunc(GL_GREATER);
      glClearDepth(0.0);
      glClear(GL_DEPTH_BUFFER_BIT);
      glDisable(GL_CULL_FACE);

      auto set_light = [&](Program& p) {
        glUniform1i(p.Loc("u_radiance"), o.compute_radiance ? 1 : 0);
        glUniform3f(p.Loc("u_sun"), static_cast<float>(sun.x()), static_cast<float>(sun.y()),
                    static_cast<float>(sun.z()));
        glUniform1f(p.Loc("u_irradiance"), static_cast<float>(o.sun_irradiance));
        glUniform1f(p.Loc("u_ambient"), static_cast<float>(o.ambient));
        glUniform1f(p.Loc("u_haze_inv_visibility"),
                    o.haze_visibility_m > 0 ? static_cast<float>(1.0 / o.haze_visibility_m) : 0.0f);
        glUniform1f(p.Loc("u_haze_radiance"),
                    static_cast<float>(o.sky_radiance * (1 + o.sky_horizon_gain)));
        glUniform1i(p.Loc("u_shadows"), shadows ? 1 : 0);
        SetMat4(p.Loc("u_light_from_rel"), light_from_rel);
        glUniform1f(p.Loc("u_shadow_offset_m"), static_cast<float>(1.5 * shadow_texel_m));
        glActiveTexture(GL_TEXTURE2);
        glBindTexture(GL_TEXTURE_2D, shadows ? shadow_tex_ : 0);
        SetMat4(p.Loc("u_clip_from_rel"), clip_from_rel);
        glUniform3f(p.Loc("u_cam_z_axis"), static_cast<float>(cam_z.x()),
                    static_cast<float>(cam_z.y()), static_cast<float>(cam_z.z()));
      };
      glUseProgram(terrain_.id());
      set_light(terrain_);
      for (size_t k = 0; k < layers_.size(); ++k) {
        SetLayerUniforms(k, c, o);
        const LayerGpu& g = layers_[k];
        for (const Chunk& ch : g.chunks) {
          const double zlo = ch.zmin - CurvatureDrop(ch, o) - ch.error_m.back() - 2 * g.posting;
          if (!visible(ch, zlo)) continue;
          // Distance from the camera to the chunk's box.
          const double dx = std::max({ch.xmin - c.x(), 0.0, c.x() - ch.xmax});
          const double dy = std::max({ch.ymin - c.y(), 0.0, c.y() - ch.ymax});
          const double dz = std::max({zlo - c.z(), 0.0, c.z() - ch.zmax});
          const double dist = std::max(std::sqrt(dx * dx + dy * dy + dz * dz), o.near_m);
          int lev = 0;
          while (lev + 1 < static_cast<int>(ch.error_m.size()) &&
                 ch.error_m[lev + 1] * fmax / dist <= o.lod_error_px)
            ++lev;
          out.triangles += DrawChunk(g, ch, lev, c);
        }
      }
      glUseProgram(mesh_.id());
      set_light(mesh_);
      DrawObjects(c);
      CheckGl("draw");
    }
    {
      ScopedStageTimer t(timing_, "read back");
      std::vector<float> buf(static_cast<size_t>(w) * h);
      glPixelStorei(GL_PACK_ALIGNMENT, 4);
      out.radiance = Image<float>(w, h);
      out.depth_m = Image<float>(w, h);
      out.sky_mask = Image<uint8_t>(w, h);
      glReadBuffer(GL_COLOR_ATTACHMENT1);
      glReadPixels(0, 0, w, h, GL_RED, GL_FLOAT, buf.data());
      const float inf = std::numeric_limits<float>::infinity();
      for (int y = 0; y < h; ++y) {
        const float* src =
            buf.data() + static_cast<size_t>(h - 1 - y) * w;  // GL rows run bottom-up
        for (int x = 0; x < w; ++x) {
          const bool sky = !(src[x] > 0);
          out.depth_m(x, y) = sky ? inf : src[x];
          out.sky_mask(x, y) = sky ? 255 : 0;
        }
      }
      glReadBuffer(GL_COLOR_ATTACHMENT0);
      glReadPixels(0, 0, w, h, GL_RED, GL_FLOAT, buf.data());
      for (int y = 0; y < h; ++y) {
        const float* src = buf.data() + static_cast<size_t>(h - 1 - y) * w;
        for (int x = 0; x < w; ++x) {
          if (out.sky_mask(x, y)) {
            // Sky: brighter towards the horizon.
            const Eigen::Vector3d ray =
                r_wc *
                Eigen::Vector3d((x - cam.cx) / cam.fx, (y - cam.cy) / cam.fy, 1).normalized();
            const double sin_el = std::clamp(ray.z(), 0.0, 1.0);
            out.radiance(x, y) =
                static_cast<float>(o.sky_radiance * (1 + o.sky_horizon_gain * (1 - sin_el)));
          } else {
            out.radiance(x, y) = src[x];
          }
        }
      }
      CheckGl("read back");
    }
    return out;
  }

  // Orthographic depth map along -sun of the square of half-size shadow_radius_m around anchor.
  void RenderShadowMap(const Eigen::Vector3d& anchor, const Eigen::Vector3d& sun,
                       const RenderOptions& o) {
    EnsureShadowMap(o.shadow_map_size);
    const double r = o.shadow_radius_m;
    const Eigen::Vector3d& c = anchor;
    double zlo = 1e300, zhi = -1e300;
    for (const LayerGpu& g : layers_) {
      zlo = std::min(zlo, g.zmin - 1);
      zhi = std::max(zhi, g.zmax + 1);
    }
    for (const MeshGpu& m : objects_) {
      zlo = std::min(zlo, m.world_from_object.translation().z() - 5);
      zhi = std::max(zhi, m.world_from_object.translation().z() + 5);
    }
    if (o.body_radius_m > 0) zlo -= 2 * r * r / o.body_radius_m;
    const Eigen::Vector3d lz = -sun;
    const Eigen::Vector3d lx =
        (std::abs(lz.z()) < 0.99 ? Eigen::Vector3d::UnitZ() : Eigen::Vector3d::UnitX())
            .cross(lz)
            .normalized();
    const Eigen::Vector3d ly = lz.cross(lx);
    Eigen::Matrix3d r_lw;
    r_lw.row(0) = lx;
    r_lw.row(1) = ly;
    r_lw.row(2) = lz;
    Eigen::Vector3d lo(1e300, 1e300, 1e300), hi(-1e300, -1e300, -1e300);
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d p(k & 1 ? r : -r, k & 2 ? r : -r, (k & 4 ? zhi : zlo) - c.z());
      const Eigen::Vector3d q = r_lw * p;
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    Eigen::Matrix4d ortho = Eigen::Matrix4d::Identity();
    ortho(0, 0) = 2 / (hi.x() - lo.x());
    ortho(0, 3) = -(hi.x() + lo.x()) / (hi.x() - lo.x());
    ortho(1, 1) = 2 / (hi.y() - lo.y());
    ortho(1, 3) = -(hi.y() + lo.y()) / (hi.y() - lo.y());
    ortho(2, 2) = 1 / (hi.z() - lo.z());
    ortho(2, 3) = -lo.z() / (hi.z() - lo.z());
    Eigen::Matrix4d rot = Eigen::Matrix4d::Identity();
    rot.topLeftCorner<3, 3>() = r_lw;
    light_from_anchor_ = ortho * rot;
    shadow_texel_m_ = std::max(hi.x() - lo.x(), hi.y() - lo.y()) / o.shadow_map_size;

    glBindFramebuffer(GL_FRAMEBUFFER, shadow_fbo_);
    glViewport(0, 0, o.shadow_map_size, o.shadow_map_size);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glClearDepth(1.0);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_POLYGON_OFFSET_FILL);
    glPolygonOffset(1.5f, 2.0f);
    glActiveTexture(GL_TEXTURE2);
    glBindTexture(GL_TEXTURE_2D, 0);  // never sample the map being rendered
    glUseProgram(terrain_.id());
    SetMat4(terrain_.Loc("u_clip_from_rel"), light_from_anchor_);
    glUniform3f(terrain_.Loc("u_cam_z_axis"), 0, 0, 0);
    glUniform1i(terrain_.Loc("u_radiance"), 0);
    for (size_t k = 0; k < layers_.size(); ++k) {
      SetLayerUniforms(k, c, o);
      const LayerGpu& g = layers_[k];
      for (const Chunk& ch : g.chunks) {
        if (ch.xmax < c.x() - r || ch.xmin > c.x() + r || ch.ymax < c.y() - r ||
            ch.ymin > c.y() + r)
          continue;
        int lev = 0;
        while (lev + 1 < static_cast<int>(ch.error_m.size()) &&
               ch.error_m[lev + 1] <= 0.5 * shadow_texel_m_)
          ++lev;
        DrawChunk(g, ch, lev, c);
      }
    }
    glUseProgram(mesh_.id());
    SetMat4(mesh_.Loc("u_clip_from_rel"), light_from_anchor_);
    glUniform3f(mesh_.Loc("u_cam_z_axis"), 0, 0, 0);
    glUniform1i(mesh_.Loc("u_radiance"), 0);
    DrawObjects(c);
    glDisable(GL_POLYGON_OFFSET_FILL);
    CheckGl("shadow map");
  }

  void DrawObjects(const Eigen::Vector3d& cam) {
    for (const MeshGpu& m : objects_) {
      Eigen::Matrix4d rel = m.world_from_object.ToMatrix4();
      rel.topRightCorner<3, 1>() -= cam;
      SetMat4(mesh_.Loc("u_rel_from_object"), rel);
      glUniform1f(mesh_.Loc("u_albedo_const"), static_cast<float>(m.albedo));
      glBindVertexArray(m.vao);
      glDrawElements(GL_TRIANGLES, m.index_count, GL_UNSIGNED_INT, nullptr);
    }
  }

  std::shared_ptr<EglContext> context_;
  Program terrain_, mesh_;
  std::vector<LayerGpu> layers_;
  std::vector<MeshGpu> objects_;
  std::map<int, LevelMesh> level_meshes_;
  GLuint fbo_ = 0, color_tex_[2] = {0, 0}, depth_rb_ = 0;
  int fbo_w_ = 0, fbo_h_ = 0;
  GLuint shadow_fbo_ = 0, shadow_tex_ = 0;
  int shadow_size_ = 0;
  // Shadow map cache (valid for scene_version_ and the anchor, radius and sun it was made for).
  long long scene_version_ = 0, shadow_version_ = -1;
  bool shadow_valid_ = false;
  Eigen::Vector3d shadow_anchor_ = Eigen::Vector3d::Zero(), shadow_sun_ = Eigen::Vector3d::Zero();
  Eigen::Vector2d shadow_curv_ = Eigen::Vector2d::Zero();
  double shadow_radius_ = 0, shadow_body_radius_ = 0, shadow_texel_m_ = 0;
  Eigen::Matrix4d light_from_anchor_ = Eigen::Matrix4d::Identity();
  TimingReport timing_;
};

}  // namespace

std::unique_ptr<HeightfieldRenderer> HeightfieldRenderer::Create(
    std::shared_ptr<EglContext> context) {
  return std::make_unique<GlHeightfieldRenderer>(std::move(context));
}

}  // namespace terranav::render
