// Test support: a random polydisperse cloud of spheres (uniform positions, uniform radii, overlaps
// allowed) in a box whose axes are periodic or walled by the bits of `combo` (bit k: axis k
// periodic), for cell-list and neighbour-list checks against brute force. Planar clouds lie in
// the plane z = plane_z. Deterministic for a given seed (std::mt19937_64).
#pragma once

#include <cstddef>
#include <cstdint>
#include <random>
#include <vector>

#include "kernels/core/vec3.hpp"
#include "solver/particles/domain.hpp"

namespace sluice::test {

struct RandomCloud {
  Domain dom;
  std::vector<Vec3d> x;
  std::vector<double> r;
};

struct CloudBox {
  Vec3d lo, hi;
  double plane_z;           ///< z of a planar cloud [m]
  double r_min, r_span;     ///< radii uniform in [r_min, r_min + r_span) [m]
};

inline RandomCloud random_cloud(std::size_t n, int combo, bool planar, std::uint64_t seed, const CloudBox& box) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  RandomCloud c;
  c.dom.lo = box.lo;
  c.dom.hi = box.hi;
  for (int k = 0; k < 3; ++k) c.dom.axis[k] = (combo >> k) & 1 ? AxisKind::periodic : AxisKind::walls;
  c.dom.planar = planar;
  for (std::size_t i = 0; i < n; ++i) {
    Vec3d p;
    for (int k = 0; k < 3; ++k) p[k] = c.dom.lo[k] + c.dom.length(k) * uni(rng);
    if (planar) p.z = box.plane_z;
    c.x.push_back(p);
    c.r.push_back(box.r_min + box.r_span * uni(rng));
  }
  return c;
}

}  // namespace sluice::test
