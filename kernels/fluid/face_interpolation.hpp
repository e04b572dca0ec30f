// Face interpolation for the convective flux of a finite-volume cell: first-order upwind,
// linear (central) interpolation and QUICK, as pure pointwise laws.
//
// Every scheme returns the face value phi_f from the cells around the face, described along the
// face normal by signed distances from the face (s < 0 upstream of the face, s > 0 downstream):
//   s_uu < s_u < 0 < s_d, values phi_uu (far upwind), phi_u (upwind), phi_d (downwind).
//   upwind:  phi_f = phi_u                                                   (first order)
//   central: phi_f = linear interpolation of (s_u, phi_u), (s_d, phi_d) at 0  (second order)
//   QUICK:   phi_f = quadratic through (s_uu, phi_uu), (s_u, phi_u), (s_d, phi_d) at 0
//            (third-order face value; uniform grid: 6/8 phi_u + 3/8 phi_d - 1/8 phi_uu).
// The sweep keeps the matrix an M-matrix by treating upwind implicitly and adding
// F (phi_f - phi_u) as a deferred correction; `deferred` says whether a scheme needs it.
// The weights depend on the geometry only, so each scheme splits its face value in two:
// weights(s_uu, s_u, s_d, has_uu), computed once per face and flow direction, and
// face_value(weights, phi_uu, phi_u, phi_d), evaluated every sweep (phi_uu is not read
// without a far-upwind node but must be finite).
// Reference: B. P. Leonard, Comput. Methods Appl. Mech. Eng. 19 (1979) 59-98 (QUICK);
// P. K. Khosla & S. G. Rubin, Comput. Fluids 2 (1974) 207-209 (deferred correction).
// Units: phi any, s in m (only ratios matter).
#pragma once

#include <string_view>

namespace sluice::fluid {

/// Upwind-biased stencil of one face, along its normal, oriented with the flow.
template <class Real>
struct FaceStencil {
  Real phi_uu, phi_u, phi_d;
  Real s_uu, s_u, s_d;   ///< signed distances from the face (s_uu < s_u < 0 < s_d) [m]
  bool has_uu;           ///< false when the far-upwind cell does not exist (boundary, solid)
};

struct Upwind {
  static constexpr std::string_view name = "upwind";
  static constexpr bool deferred = false;
  struct Weights {};
  template <class Real>
  [[nodiscard]] static constexpr Weights weights(Real, Real, Real, bool) noexcept { return {}; }
  template <class Real>
  [[nodiscard]] static constexpr Real face_value(const Weights&, Real, Real phi_u, Real) noexcept { return phi_u; }
  template <class Real>
  [[nodiscard]] static constexpr Real face_value(const FaceStencil<Real>& f) noexcept { return f.phi_u; }
};

/// Weights of a face value that is linear in the three nodes: phi_f = l_uu phi_uu + l_u phi_u + l_d phi_d.
struct LinearWeights {
  double l_uu, l_u, l_d;
};

struct Central {
  static constexpr std::string_view name = "central";
  static constexpr bool deferred = true;
  using Weights = LinearWeights;
  [[nodiscard]] static constexpr Weights weights(double, double s_u, double s_d, bool) noexcept {
    // Weight of the upwind value: distance of the face to the downwind node over the spacing.
    const double w = s_d / (s_d - s_u);
    return {0.0, w, 1.0 - w};
  }
  [[nodiscard]] static constexpr double face_value(const Weights& w, double phi_uu, double phi_u, double phi_d) noexcept {
    return w.l_uu * phi_uu + w.l_u * phi_u + w.l_d * phi_d;
  }
  [[nodiscard]] static constexpr double face_value(const FaceStencil<double>& f) noexcept {
    return face_value(weights(f.s_uu, f.s_u, f.s_d, f.has_uu), f.phi_u, f.phi_u, f.phi_d);
  }
};

struct Quick {
  static constexpr std::string_view name = "quick";
  static constexpr bool deferred = true;
  using Weights = LinearWeights;
  [[nodiscard]] static constexpr Weights weights(double s_uu, double s_u, double s_d, bool has_uu) noexcept {
    // Without a far-upwind node the quadratic is undefined: fall back to the (second-order)
    // linear interpolation rather than to upwind, so boundaries do not degrade the order.
    if (!has_uu) return Central::weights(s_uu, s_u, s_d, has_uu);
    // Lagrange quadratic through the three nodes, evaluated at the face (s = 0).
    return {(s_u * s_d) / ((s_uu - s_u) * (s_uu - s_d)), (s_uu * s_d) / ((s_u - s_uu) * (s_u - s_d)),
            (s_uu * s_u) / ((s_d - s_uu) * (s_d - s_u))};
  }
  [[nodiscard]] static constexpr double face_value(const Weights& w, double phi_uu, double phi_u, double phi_d) noexcept {
    return w.l_uu * phi_uu + w.l_u * phi_u + w.l_d * phi_d;
  }
  [[nodiscard]] static constexpr double face_value(const FaceStencil<double>& f) noexcept {
    return face_value(weights(f.s_uu, f.s_u, f.s_d, f.has_uu), f.has_uu ? f.phi_uu : f.phi_u, f.phi_u, f.phi_d);
  }
};

}  // namespace sluice::fluid
