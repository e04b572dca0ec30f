// Van Leer's TVD limiter and the bounded second-order face value it gives, as pure pointwise laws.
//
//   psi(r) = (r + |r|) / (1 + |r|)        (0 for r <= 0, 2r / (1 + r) for r > 0)
//   phi_f  = phi_u + min(lambda psi(r), 1) (phi_d - phi_u)
// with the face stencil of face_interpolation.hpp (signed distances s_uu < s_u < 0 < s_d):
//   lambda = -s_u / (s_d - s_u)   linear-interpolation weight of phi_d at the face (1/2 uniform)
//   r = [(phi_u - phi_uu) / (s_u - s_uu)] / [(phi_d - phi_u) / (s_d - s_u)]
//       the ratio of the upwind to the downwind gradient.
// psi lies in Sweby's second-order TVD region (psi <= 2r, psi <= 2, psi(1) = 1) and is symmetric,
// psi(r)/r = psi(1/r), so rising and falling fronts are limited alike. A linear profile (r = 1)
// gives the linear interpolation, so the scheme is second order where phi is smooth; at an extremum
// (r <= 0) it is upwind. The clip lambda psi <= 1 keeps phi_f between phi_u and phi_d also where a
// stretched grid makes lambda > 1/2. Without a far-upwind node (boundary, solid) the face is upwind;
// a boundary face with a prescribed value may serve as that node (s_uu: the face's position).
// References: B. van Leer, J. Comput. Phys. 14 (1974) 361-370 (the limiter);
// P. K. Sweby, SIAM J. Numer. Anal. 21 (1984) 995-1011 (TVD region of flux limiters).
// Units: phi any, s in m (only ratios matter); psi and r dimensionless.
#pragma once

#include <algorithm>
#include <cmath>
#include <string_view>

#include "kernels/fluid/face_interpolation.hpp"

namespace sluice::fluid {

/// Van Leer's limiter psi(r) [-], in [0, 2).
[[nodiscard]] inline double van_leer_limiter(double r) noexcept {
  const double ar = std::abs(r);
  return (r + ar) / (1.0 + ar);
}

struct VanLeer {
  static constexpr std::string_view name = "van_leer";
  static constexpr bool deferred = true;
  /// The geometric parts of r and of the face value; upwind without a far-upwind node.
  struct Weights {
    double scale;    ///< (s_d - s_u) / (s_u - s_uu): scales the upwind difference to the downwind spacing
    double lambda;   ///< -s_u / (s_d - s_u)
    bool has_uu;
  };
  [[nodiscard]] static constexpr Weights weights(double s_uu, double s_u, double s_d, bool has_uu) noexcept {
    return {has_uu ? (s_d - s_u) / (s_u - s_uu) : 0.0, -s_u / (s_d - s_u), has_uu};
  }
  /// For r > 0, lambda psi(r) = 2 lambda up / (up + down): one division.
  [[nodiscard]] static double face_value(const Weights& w, double phi_uu, double phi_u, double phi_d) noexcept {
    if (!w.has_uu) return phi_u;
    const double down = phi_d - phi_u;
    const double up = (phi_u - phi_uu) * w.scale;   // r = up / down
    if (!(up * down > 0.0)) return phi_u;           // extremum or plateau (r <= 0); also down = 0
    return phi_u + std::min(2.0 * w.lambda * up / (up + down), 1.0) * down;
  }
  [[nodiscard]] static double face_value(const FaceStencil<double>& f) noexcept {
    return face_value(weights(f.s_uu, f.s_u, f.s_d, f.has_uu), f.phi_uu, f.phi_u, f.phi_d);
  }
};

}  // namespace sluice::fluid
