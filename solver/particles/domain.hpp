// Domain: the particles' box, axis by axis either periodic or bounded by two plane walls, plus
// the wall material. A 2D scene is this same 3D box with motion confined to the plane z = const
// (`planar`): velocities and forces along z are zero, so collisions stay in the plane.
// Units: m.
#pragma once

#include <array>

#include "kernels/collision/hard_sphere.hpp"
#include "kernels/core/vec3.hpp"

namespace sluice {

enum class AxisKind : unsigned char { walls, periodic };

struct Domain {
  Vec3d lo{0, 0, 0};
  Vec3d hi{1, 1, 1};
  std::array<AxisKind, 3> axis{AxisKind::walls, AxisKind::walls, AxisKind::walls};
  collision::Material wall{};   ///< particle-wall restitution and friction
  bool planar = false;          ///< 2D: motion confined to the plane z = const

  [[nodiscard]] double length(int k) const noexcept { return hi[k] - lo[k]; }
  [[nodiscard]] bool periodic(int k) const noexcept { return axis[k] == AxisKind::periodic; }

  /// Minimum-image separation a - b on periodic axes.
  [[nodiscard]] Vec3d separation(const Vec3d& a, const Vec3d& b) const noexcept {
    Vec3d r = a - b;
    for (int k = 0; k < 3; ++k)
      if (periodic(k)) {
        const double len = length(k);
        if (r[k] > 0.5 * len) r[k] -= len;
        else if (r[k] < -0.5 * len) r[k] += len;
      }
    return r;
  }

  /// Wraps a coordinate into [lo, hi) on a periodic axis.
  [[nodiscard]] double wrap(int k, double c) const noexcept {
    if (!periodic(k)) return c;
    const double len = length(k);
    while (c >= hi[k]) c -= len;
    while (c < lo[k]) c += len;
    return c;
  }
  /// Wraps a position into the box on every periodic axis (identity on the others).
  [[nodiscard]] Vec3d wrap(const Vec3d& x) const noexcept { return {wrap(0, x.x), wrap(1, x.y), wrap(2, x.z)}; }
};

}  // namespace sluice
