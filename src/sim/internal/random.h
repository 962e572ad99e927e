// Deterministic random numbers and gradient noise (Perlin 2002 "improved noise": quintic fade,
// hashed gradients) that give the same bytes on every platform and thread count.
#pragma once

#include <cmath>
#include <cstdint>
#include <string>

namespace terranav::sim::internal {

inline uint64_t Mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

// SplitMix64 stream.
class Rng {
 public:
  explicit Rng(uint64_t seed) : state_(Mix64(seed + 0x9E3779B97F4A7C15ull)) {}
  uint64_t Next() { return Mix64(state_ += 0x9E3779B97F4A7C15ull); }
  double Uniform() { return (static_cast<double>(Next() >> 11) + 0.5) * 0x1.0p-53; }  // (0, 1)
  double Normal() {                                                                   // Box-Muller
    const double u1 = Uniform(), u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  uint64_t state_;
};

inline uint64_t Hash3(int64_t x, int64_t y, uint64_t seed) {
  return Mix64(static_cast<uint64_t>(x) * 0x9E3779B97F4A7C15ull ^
               Mix64(static_cast<uint64_t>(y) + seed * 0xD1B54A32D192ED03ull));
}
inline double HashUniform(int64_t x, int64_t y, uint64_t seed) {
  return (static_cast<double>(Hash3(x, y, seed) >> 11) + 0.5) * 0x1.0p-53;
}

// Gradient noise in about [-1, 1], zero at integer lattice points.
inline double GradientNoise(double x, double y, uint64_t seed) {
  const double fx = std::floor(x), fy = std::floor(y);
  const int64_t ix = static_cast<int64_t>(fx), iy = static_cast<int64_t>(fy);
  const double tx = x - fx, ty = y - fy;
  // 16 unit gradients chosen by hash bits (no trigonometry per lookup).
  static constexpr double kG[16][2] = {
      {1, 0},  {0.92388, 0.38268},   {0.70711, 0.70711},   {0.38268, 0.92388},
      {0, 1},  {-0.38268, 0.92388},  {-0.70711, 0.70711},  {-0.92388, 0.38268},
      {-1, 0}, {-0.92388, -0.38268}, {-0.70711, -0.70711}, {-0.38268, -0.92388},
      {0, -1}, {0.38268, -0.92388},  {0.70711, -0.70711},  {0.92388, -0.38268}};
  auto grad = [&](int64_t gx, int64_t gy, double dx, double dy) {
    const auto& g = kG[Hash3(gx, gy, seed) >> 60];
    return g[0] * dx + g[1] * dy;
  };
  auto fade = [](double t) { return t * t * t * (t * (t * 6 - 15) + 10); };
  const double n00 = grad(ix, iy, tx, ty), n10 = grad(ix + 1, iy, tx - 1, ty);
  const double n01 = grad(ix, iy + 1, tx, ty - 1), n11 = grad(ix + 1, iy + 1, tx - 1, ty - 1);
  const double u = fade(tx), v = fade(ty);
  return 1.41421356 * ((1 - v) * ((1 - u) * n00 + u * n10) + v * ((1 - u) * n01 + u * n11));
}

// WKT of the site frame of a synthetic terrain: azimuthal equidistant at (0, 0) on a sphere.
std::string SiteCrsWkt(double body_radius_m);

}  // namespace terranav::sim::internal
