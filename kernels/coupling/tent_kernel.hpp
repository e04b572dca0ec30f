// The 1D tent (hat) smoothing kernel of the particle <-> cell transfer, and its cell masses.
//
// A particle at x spreads a unit mass along one axis with the tent of half-width h:
//   K(s) = (1 - |s - x| / h) / h   for |s - x| < h,   0 elsewhere        (integral 1, support 2h)
// Its cumulative integral F(s) = int_{-inf}^{s} K, with t = (s - x) / h, is piecewise quadratic:
//   F = 0                  t <= -1
//   F = (1 + t)^2 / 2      -1 < t <= 0
//   F = 1 - (1 - t)^2 / 2  0 < t < 1
//   F = 1                  t >= 1
// and the mass of the kernel in a cell [a, b] is  w = F(b) - F(a).
//
// Why a tent: it is the lowest-order kernel whose cell masses are C1 in the particle position.
// K is continuous (C0), so F is C1 and w(x) = F_x(b) - F_x(a) has a continuous derivative
// dw/dx = K(a) - K(b) (K centred at x), bounded by 1/h: the weights, hence alpha_f, the drag source and the
// interpolated fluid velocity, change smoothly as a particle crosses a cell face (a box kernel, the
// "particle in cell" choice, gives weights that are only C0 with kinks; nearest-cell assignment
// jumps). The tent is the convolution of two boxes of width h; with h an integer multiple of a
// uniform cell width it reproduces linear fields exactly (tests/solver/test_transfer.cpp says why),
// and with h equal to the cell width its cell masses are the triangular-shaped-cloud (TSC, quadratic
// B-spline) assignment weights of particle-mesh codes. The multi-dimensional weight is the product
// of the per-axis cell masses (a tensor-product kernel), so this one header serves every axis.
// Reference: R. W. Hockney & J. W. Eastwood, Computer Simulation Using Particles (1988), sec. 5-3
// (charge assignment: NGP, CIC, TSC).
// Units: x, h, s, a, b in m; K in 1/m; F and w dimensionless.
#pragma once

#include <cmath>

namespace sluice::coupling {

/// Tent kernel K(s) of half-width h (> 0) centred at x [1/m].
[[nodiscard]] inline double tent(double x, double h, double s) noexcept {
  const double t = std::abs(s - x) / h;
  return t < 1.0 ? (1.0 - t) / h : 0.0;
}

/// Cumulative integral F(s) of the tent centred at x: 0 below x - h, 1 above x + h [-].
/// Exactly 0 and 1 outside the support, so a cell that holds the whole support gets w = 1 exactly.
[[nodiscard]] inline double tent_cumulative(double x, double h, double s) noexcept {
  // Both quadratics evaluated, the piece chosen by selects (no branches to mispredict: a
  // particle's faces fall on different pieces); the same operations per piece as branching.
  const double t = (s - x) / h;
  const double a = 1.0 + t, b = 1.0 - t;
  const double rise = 0.5 * a * a;
  const double fall = 1.0 - 0.5 * b * b;
  double f = t <= 0.0 ? rise : fall;
  f = t <= -1.0 ? 0.0 : f;
  f = t >= 1.0 ? 1.0 : f;
  return f;
}

/// Mass of the tent centred at x with half-width h inside [a, b] (a <= b) [-].
[[nodiscard]] inline double cell_weight(double x, double h, double a, double b) noexcept {
  return tent_cumulative(x, h, b) - tent_cumulative(x, h, a);
}

}  // namespace sluice::coupling
