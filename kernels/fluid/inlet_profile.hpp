// Velocity-inlet profiles and inlet turbulence, as pure pointwise laws.
//
//   uniform:    u = U
//   parabolic:  u = U 4 s (1 - s),  s = (y - y_lo) / (y_hi - y_lo) in [0, 1]   (U = peak velocity;
//               the mean of the plane-channel profile is 2U/3), u = 0 outside [y_lo, y_hi]
//   power law:  u = U (1 - r/R)^n,  r = |y - y_axis| the distance from the axis, R the radius,
//               n = 1/7 for the turbulent pipe (seed scene, SEED_CASE.md), u = 0 for r >= R
//   table:      u linear between the points (y_k, u_k) of a table with increasing y_k (a measured
//               or computed profile), u = 0 outside [y_0, y_last] (those faces are walls)
//   k   = 3/2 (I |u|)^2                (turbulence intensity I)
//   eps = C_mu^(3/4) k^(3/2) / l       (turbulence length scale l)
// `y` is the coordinate along the profile's tangential axis of the inlet face centre.
// Reference for the inlet k/eps estimates: H. K. Versteeg & W. Malalasekera, An Introduction to
// Computational Fluid Dynamics, 2nd ed., Pearson 2007, section 3.11.
// Units: SI (m, m/s, m^2/s^2, m^2/s^3).
#pragma once

#include <algorithm>
#include <cmath>
#include <cstddef>

namespace sluice::fluid {

[[nodiscard]] inline double uniform_profile(double u_ref) noexcept { return u_ref; }

[[nodiscard]] inline double parabolic_profile(double y, double y_lo, double y_hi, double u_peak) noexcept {
  const double s = (y - y_lo) / (y_hi - y_lo);
  if (s <= 0.0 || s >= 1.0) return 0.0;
  return 4.0 * u_peak * s * (1.0 - s);
}

[[nodiscard]] inline double power_law_profile(double y, double y_axis, double radius, double u_axis,
                                              double exponent) noexcept {
  const double wall_distance = 1.0 - std::abs(y - y_axis) / radius;
  if (wall_distance <= 0.0) return 0.0;
  return u_axis * std::pow(wall_distance, exponent);
}

/// Tabulated profile: linear interpolation in (y[k], u[k]), k < n, y strictly increasing; 0 outside.
[[nodiscard]] inline double table_profile(double y, const double* ys, const double* us, std::size_t n) noexcept {
  if (n == 0 || y < ys[0] || y > ys[n - 1]) return 0.0;
  const std::size_t k = static_cast<std::size_t>(std::upper_bound(ys, ys + n, y) - ys);
  if (k >= n) return us[n - 1];
  const double w = (y - ys[k - 1]) / (ys[k] - ys[k - 1]);
  return us[k - 1] + w * (us[k] - us[k - 1]);
}

[[nodiscard]] inline double inlet_k(double speed, double intensity) noexcept {
  const double u_prime = intensity * speed;
  return 1.5 * u_prime * u_prime;
}

[[nodiscard]] inline double inlet_epsilon(double k, double length_scale, double c_mu) noexcept {
  return std::pow(c_mu, 0.75) * std::pow(std::max(k, 0.0), 1.5) / length_scale;
}

}  // namespace sluice::fluid
