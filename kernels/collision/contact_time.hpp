// Time to contact of two spheres in straight-line flight (Li, Wang & Kang 2008, eq. 7) and of a sphere and a
// plane wall.
//
// Pair: r = x_i - x_j, v = u_i - u_j, b = r.v, sigma = R_i + R_j, c = |r|^2 - sigma^2.
//   collision iff b < 0 and D = b^2 - |v|^2 c >= 0;   dt_c = (-b - sqrt(D)) / |v|^2.
// The textbook form cancels catastrophically when |v|^2 c << b^2 (tiny speeds, nearly touching
// pairs). We use the algebraically equal, cancellation-free root
//   dt_c = c / (-b + sqrt(D)),
// whose denominator is a sum of non-negative terms and which needs no division by |v|^2.
// Touching or overlapping (c <= 0) and approaching (b < 0) pairs collide now (dt_c = 0); receding
// pairs (b >= 0) never do, so a pair just processed (now receding) cannot be found again at dt = 0.
// Sliding contacts: a touching pair whose normal approach speed -b / sigma is at most
// kGrazing |v| (a grazing angle below 1e-9 rad) does not collide. Such approach speeds are what
// round-off leaves behind, not motion: a sphere wedged between a wall and two neighbours in a
// settling bed passed normal speeds of ~1e-16 m/s (|v| ~ 1e-2 m/s: ratio ~1e-14) around a loop of
// four contacts at one instant, and with e = 1 (TC model) nothing decayed, until the engine's event
// cap (tests/stability/test_resting_contacts.cpp); the engine's "just collided with each other"
// exclusion only breaks loops of two. Skipping is harmless: in straight flight the pair's gap is
// |r + v t| - sigma, which with a normal approach vn <= kGrazing |v| and the tangential sliding
// |v_t| ~ |v| goes down by at most vn^2 sigma / (2 |v_t|^2) <= kGrazing^2 sigma / 2 = 5e-19 sigma
// before the curvature opens it again; a real grazing collision at such an angle (a fraction of
// ~1e-18 of impacts) would change the velocities by ~1e-9 of |v|. Walls keep the plain rule: a
// bounce off an axis-aligned plane negates the normal component exactly, so every loop of the box
// has a pair contact in it (two tilted planes of a wedge could still loop a sphere between them).
// Units: SI.  Returns no_contact (+inf) when there is no future contact.
#pragma once

#include <cmath>
#include <limits>

#include "kernels/core/vec3.hpp"

namespace sluice::collision {

inline constexpr double no_contact = std::numeric_limits<double>::infinity();
/// Largest normal-to-relative speed ratio of a touching pair that counts as sliding (header).
inline constexpr double kGrazing = 1e-9;

[[nodiscard]] inline double pair_contact_time(const Vec3d& r, const Vec3d& v, double sigma) noexcept {
  const double b = dot(r, v);
  if (!(b < 0.0)) return no_contact;
  const double c = norm2(r) - sigma * sigma;
  if (c <= 0.0) return b * b > kGrazing * kGrazing * norm2(v) * (sigma * sigma) ? 0.0 : no_contact;
  const double disc = b * b - norm2(v) * c;
  if (disc < 0.0) return no_contact;
  return c / (std::sqrt(disc) - b);
}

/// Plane wall: gap = signed distance of the centre from the wall plane along the wall's inward
/// normal minus the radius; vn = u . inward normal. Contact iff the sphere moves towards the wall.
[[nodiscard]] inline double wall_contact_time(double gap, double vn) noexcept {
  if (!(vn < 0.0)) return no_contact;
  if (gap <= 0.0) return 0.0;
  return gap / -vn;
}

}  // namespace sluice::collision
