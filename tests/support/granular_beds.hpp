// Test support for beds of spheres: a random rain of grains to pour a bed from, and the solid
// fraction of a horizontal slab of a bed.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>

#include "kernels/core/vec3.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice::test {

/// A uniform double in [0, 1) from 53 random bits (the same on every standard library).
inline double unit_draw(std::mt19937_64& rng) { return static_cast<double>(rng() >> 11) * 0x1.0p-53; }

/// n spheres of diameter d on a cubic lattice of pitch 1.6 d (nx by nz per layer, layers upwards
/// from y0), each moved by up to +-0.25 d along every axis at random: a disordered rain that never
/// overlaps (neighbours stay >= 1.1 d apart), released at rest. Lattice cell (ix, iz) of a layer is
/// centred at ((ix + 0.5) 1.6 d, (iz + 0.5) 1.6 d) from the origin.
inline void add_rain(ParticleStore& s, int n, double d, int nx, int nz, double y0, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  const double pitch = 1.6 * d;
  for (int k = 0; k < n; ++k) {
    const int ix = k % nx, iz = (k / nx) % nz, iy = k / (nx * nz);
    Vec3d x{(ix + 0.5) * pitch, y0 + iy * pitch, (iz + 0.5) * pitch};
    for (int a = 0; a < 3; ++a) x[a] += 0.5 * d * (unit_draw(rng) - 0.5);
    s.push_back(static_cast<std::uint64_t>(k), x, Vec3d{}, d, Vec3d{});
  }
}

/// Volume of the part of a sphere (centre height c, radius r) between the heights a < b.
inline double sphere_slab_volume(double c, double r, double a, double b) {
  // Volume of the sphere below height h: a cap of height t = clamp(h - (c - r), 0, 2r).
  auto below = [&](double h) {
    const double t = std::clamp(h - (c - r), 0.0, 2.0 * r);
    return std::numbers::pi * t * t * (3.0 * r - t) / 3.0;
  };
  return below(b) - below(a);
}

/// Solid fraction of the slab a < y < b of a bed whose horizontal cross-section has the given area
/// (a box periodic, or walled, in x and z).
inline double slab_solid_fraction(const ParticleStore& s, double a, double b, double area) {
  double v = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) v += sphere_slab_volume(s.position(i).y, 0.5 * s.d[i], a, b);
  return v / (area * (b - a));
}

}  // namespace sluice::test
