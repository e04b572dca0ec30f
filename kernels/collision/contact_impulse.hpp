// One projected Gauss-Seidel step of an enduring contact: contact dynamics after Moreau and Jean
// (M. Jean, "The non-smooth contact dynamics method", Comput. Methods Appl. Mech. Engrg. 177 (1999)
// 235-257; E. Catto's "sequential impulses" are the same iteration), for spheres with rotation.
//
// Sphere 1 and sphere 2 (or a static wall: inverse mass and inertia 0, radius 0, at rest) touch or
// nearly touch; n is the unit vector from the centre of 1 towards 2 (towards the wall). The contact
// carries an accumulated impulse P = l_n n + l_t (l_t in the tangent plane) acting on 2, -P on 1:
//   u1 -= P / m1,  w1 -= (R1 / I1) n x P,   u2 += P / m2,  w2 -= (R2 / I2) n x P.
// Unilateral condition with a speculative target s* <= 0 (the contact may close at most a part of
// its gap in the step; s* = 0 for a touching one):
//   s = n.(u2 - u1) >= s*,  l_n >= 0,  l_n (s - s*) = 0     (no restitution: e = 0)
// Coulomb friction on the slip g_t of 2 relative to 1 at the contact point,
//   g = u2 - u1 - (R1 w1 + R2 w2) x n,  g_t = g - (n.g) n:  |l_t| <= mu l_n, l_t opposes g_t when sliding.
// One update: the normal impulse is corrected by the effective mass 1 / (1/m1 + 1/m2) and clamped
// to l_n >= 0, then the tangential one by 1 / K_t, K_t = 1/m1 + 1/m2 + R1^2/I1 + R2^2/I2, and
// projected onto the disc |l_t| <= mu l_n. Repeated over all contacts of a network, the iteration
// converges to the solution of the contact problem (Jean 1999, section 4).
// Units: SI (m, s, kg, m/s, rad/s, N s).
#pragma once

#include <algorithm>
#include <cmath>

#include "kernels/core/vec3.hpp"

namespace sluice::collision {

/// The impulse a contact has accumulated [N s].
struct ContactImpulse {
  double n = 0.0;   ///< normal, >= 0 (pushes the bodies apart)
  Vec3d t{};        ///< tangential, in the contact plane
};

/// Inverse mass [1/kg], inverse moment of inertia [1/(kg m^2)] and radius [m] of one side (all 0
/// for a wall).
struct ContactSide {
  double inv_m = 0.0, inv_i = 0.0, r = 0.0;
};

/// One update of the contact (see the file head); returns the largest velocity change it made at
/// the contact [m/s] (the iteration's convergence measure). mu = 0: frictionless (w untouched).
/// omega in (0, 2): over-relaxation of both corrections before their projections (projected SOR;
/// 1: plain Gauss-Seidel).
inline double contact_update(const Vec3d& n, Vec3d& u1, Vec3d& w1, Vec3d& u2, Vec3d& w2, const ContactSide& a,
                             const ContactSide& b, double mu, double target, ContactImpulse& acc,
                             double omega = 1.0) noexcept {
  const double kn = a.inv_m + b.inv_m;
  const double s = dot(n, u2 - u1);
  const double ln = std::max(0.0, acc.n + omega * (target - s) / kn);
  const double dn = ln - acc.n;
  acc.n = ln;
  u1 -= (dn * a.inv_m) * n;
  u2 += (dn * b.inv_m) * n;
  double change = std::abs(dn) * kn;
  if (mu > 0.0) {
    const Vec3d g = u2 - u1 - cross(a.r * w1 + b.r * w2, n);
    const Vec3d gt = g - dot(n, g) * n;
    const double kt = kn + a.r * a.r * a.inv_i + b.r * b.r * b.inv_i;
    Vec3d lt = acc.t - gt * (omega / kt);
    const double lim = mu * ln, mag = norm(lt);
    if (mag > lim) lt = lt * (lim / mag);   // sliding: on the friction cone
    const Vec3d dt = lt - acc.t;
    acc.t = lt;
    const Vec3d nxd = cross(n, dt);
    u1 -= a.inv_m * dt;
    u2 += b.inv_m * dt;
    w1 -= (a.r * a.inv_i) * nxd;
    w2 -= (b.r * b.inv_i) * nxd;
    change = std::max(change, norm(dt) * kt);
  }
  return change;
}

}  // namespace sluice::collision
