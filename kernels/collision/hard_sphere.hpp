// Hard-sphere collision operator with friction and rotation (Li, Wang & Kang 2008, eq. 6;
// after Crowe, Sommerfeld & Tsuji, Multiphase Flows with Droplets and Particles, CRC 1998, ch. 5).
//
// Pre-collision state of two touching spheres 1 and 2; n is the unit vector from the centre of 1
// towards the centre of 2.
//   G0   = u1 - u2 + (R1 w1 + R2 w2) x n          relative velocity at the contact point
//   Gct0 = G0 - (n.G0) n,  t = Gct0/|Gct0|        tangential part and its direction
// Sliding when |Gct0| > (7/2) mu (1 + e)(n.G0):
//   J/M-scaled impulse  P = (n + mu t)(n.G0)(1 + e)
//   w1 -= 5/(2 R1) (n.G0)(n x t) mu (1 + e) m2/M ,  w2 -= 5/(2 R2) (...) m1/M
// Sticking otherwise:
//   P = (1 + e)(n.G0) n + (2/7)|Gct0| t
//   w1 -= 5/(7 R1) |Gct0| (n x t) m2/M ,           w2 -= 5/(7 R2) (...) m1/M
// and u1 -= P m2/M, u2 += P m1/M.  (Both rotation updates carry the same sign: each sphere's
// torque is R n x J about its own centre.)
// A wall is the limit m2 -> inf, R2 -> inf with omega2 = 0: m2/M -> 1, m1/M -> 0, R2 w2 -> 0.
// Units: SI.  Only approaching pairs (n.G0 > 0) are changed; others are returned unchanged.
#pragma once

#include "kernels/core/vec3.hpp"

namespace sluice::collision {

enum class Regime : unsigned char { none, sliding, sticking };

/// Material of a contact: restitution e in [0, 1], friction coefficient mu >= 0.
struct Material {
  double e = 1.0;
  double mu = 0.0;
};

/// Velocity changes produced by one collision (post = pre + delta).
struct Delta {
  Vec3d du1, dw1, du2, dw2;
  Regime regime = Regime::none;
};

/// General operator. f1 = m2/M and f2 = m1/M are the mass fractions (f1 = 1, f2 = 0 for a wall);
/// r2w2 is R2 omega2 (zero for a wall). inv_r1, inv_r2 are 1/R (0 for a wall).
[[nodiscard]] inline Delta collide_general(const Vec3d& n, const Vec3d& u1, const Vec3d& r1w1,
                                           const Vec3d& u2, const Vec3d& r2w2, double f1, double f2,
                                           double inv_r1, double inv_r2, Material mat) noexcept {
  Delta out;
  const Vec3d g0 = u1 - u2 + cross(r1w1 + r2w2, n);
  const double gn = dot(n, g0);
  if (!(gn > 0.0)) return out;                      // receding or grazing: no impulse
  const Vec3d gct = g0 - gn * n;
  const double gct_mag = norm(gct);
  // Any unit tangent works when the slip is zero: the tangential impulse is then zero anyway.
  const Vec3d t = gct_mag > 0.0 ? gct * (1.0 / gct_mag) : Vec3d{};
  const Vec3d nxt = cross(n, t);
  const double one_e = 1.0 + mat.e;
  Vec3d p;        // impulse per unit reduced mass ratio
  Vec3d w_dir;    // R * (change of omega) before the mass fraction
  if (gct_mag > 3.5 * mat.mu * one_e * gn) {
    out.regime = Regime::sliding;
    p = (n + mat.mu * t) * (gn * one_e);
    w_dir = nxt * (2.5 * gn * mat.mu * one_e);
  } else {
    out.regime = Regime::sticking;
    p = n * (one_e * gn) + t * ((2.0 / 7.0) * gct_mag);
    w_dir = nxt * ((5.0 / 7.0) * gct_mag);
  }
  out.du1 = -(f1 * p);
  out.du2 = f2 * p;
  out.dw1 = -(f1 * inv_r1) * w_dir;
  out.dw2 = -(f2 * inv_r2) * w_dir;
  return out;
}

/// Particle-particle collision. n points from 1 to 2.
[[nodiscard]] inline Delta collide_pair(const Vec3d& n, const Vec3d& u1, const Vec3d& w1, double r1,
                                        double m1, const Vec3d& u2, const Vec3d& w2, double r2,
                                        double m2, Material mat) noexcept {
  const double inv_m = 1.0 / (m1 + m2);
  return collide_general(n, u1, r1 * w1, u2, r2 * w2, m2 * inv_m, m1 * inv_m, 1.0 / r1, 1.0 / r2, mat);
}

/// Particle-wall collision: n points from the particle towards the wall (outward wall normal
/// reversed), u_wall is the wall's velocity. Only the particle's Delta fields (du1, dw1) are set.
[[nodiscard]] inline Delta collide_wall(const Vec3d& n, const Vec3d& u1, const Vec3d& w1, double r1,
                                        const Vec3d& u_wall, Material mat) noexcept {
  return collide_general(n, u1, r1 * w1, u_wall, Vec3d{}, 1.0, 0.0, 1.0 / r1, 0.0, mat);
}

}  // namespace sluice::collision
