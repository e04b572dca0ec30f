// Standard k-epsilon closure and standard log-law wall functions, as pure pointwise laws.
//
//   mu_t = rho C_mu k^2 / eps
//   P_k  = mu_t 2 S:S   (S the strain-rate tensor; written here as mu_t * s2, s2 = 2 S:S)
//   wall functions (first cell centre at wall distance y, tangential speed U_P):
//     u*   = C_mu^(1/4) k^(1/2),  y* = rho u* y / mu
//     log region (y* > y*_lam):  tau_w = rho u* kappa U_P / ln(E y*)
//     viscous sublayer:          tau_w = mu U_P / y
//     eps_P = C_mu^(3/4) k^(3/2) / (kappa y),  P_k,P = tau_w u* / (kappa y)
//   y*_lam = 11.53 is where the linear and the log profile meet (y* = ln(E y*) / kappa).
// Constants (Launder & Spalding 1974): C_mu = 0.09, C_1 = 1.44, C_2 = 1.92, sigma_k = 1.0, sigma_eps = 1.3,
// kappa = 0.41, E = 9.8. k and eps are floored by `k_min`, `eps_min` before any square root or
// division, so every law here is finite for any input.
// References: B. E. Launder & D. B. Spalding, Comput. Methods Appl. Mech. Eng. 3 (1974) 269-289;
// H. K. Versteeg & W. Malalasekera, An Introduction to CFD, 2nd ed. (2007), sections 3.7 and 9.
// Units: SI (kg/m^3, Pa s, m^2/s^2, m^2/s^3, m, m/s, Pa).
#pragma once

#include <algorithm>
#include <cmath>

namespace sluice::fluid {

struct KEpsilonConstants {
  double c_mu = 0.09;
  double c1 = 1.44;
  double c2 = 1.92;
  double sigma_k = 1.0;
  double sigma_eps = 1.3;
  double kappa = 0.41;
  double e = 9.8;
  double k_min = 1e-12;     ///< floor for k [m^2/s^2]
  double eps_min = 1e-14;   ///< floor for epsilon [m^2/s^3]

  /// y* where the viscous-sublayer and log-law profiles intersect (fixed point of
  /// y = ln(E y)/kappa, about 11.53 for kappa = 0.41, E = 9.8).
  [[nodiscard]] double y_lam() const noexcept {
    double y = 11.0;
    for (int i = 0; i < 50; ++i) y = std::log(e * y) / kappa;
    return y;
  }
};

/// Turbulent viscosity [Pa s].
[[nodiscard]] inline double eddy_viscosity(const KEpsilonConstants& c, double rho, double k, double eps) noexcept {
  const double kk = std::max(k, c.k_min);
  return rho * c.c_mu * kk * kk / std::max(eps, c.eps_min);
}

/// Friction velocity estimated from k: u* = C_mu^(1/4) sqrt(k) [m/s].
[[nodiscard]] inline double wall_u_star(const KEpsilonConstants& c, double k) noexcept {
  return std::pow(c.c_mu, 0.25) * std::sqrt(std::max(k, c.k_min));
}

/// Effective wall viscosity mu_w = tau_w y / U_P [Pa s] for a first cell at wall distance y:
/// the diffusion coefficient that turns the two-point wall gradient into the wall-function stress.
[[nodiscard]] inline double wall_viscosity(const KEpsilonConstants& c, double rho, double mu, double k,
                                           double y, double y_lam) noexcept {
  const double us = wall_u_star(c, k);
  const double ys = rho * us * y / mu;
  if (ys <= y_lam) return mu;
  return rho * us * c.kappa * y / std::log(c.e * ys);
}

/// Dissipation imposed in a wall cell [m^2/s^3].
[[nodiscard]] inline double wall_epsilon(const KEpsilonConstants& c, double k, double y) noexcept {
  const double kk = std::max(k, c.k_min);
  return std::pow(c.c_mu, 0.75) * kk * std::sqrt(kk) / (c.kappa * y);
}

/// Production of k in a wall cell from the wall stress [W/m^3 = kg/(m s^3)].
[[nodiscard]] inline double wall_production(const KEpsilonConstants& c, double tau_w, double k, double y) noexcept {
  return std::abs(tau_w) * wall_u_star(c, k) / (c.kappa * y);
}

}  // namespace sluice::fluid
