// Fields of the fluid phase, structure of arrays, cell-centred (collocated) except the face
// mass fluxes. Only dim velocity components are allocated (dimension is an index).
//
// Variable arrangement: collocated with Rhie-Chow momentum interpolation (see
// pressure_correction.hpp), chosen over a staggered grid because every quantity the particles
// exchange with the fluid (alpha_f, the drag source, u_f interpolated to particles) and the
// turbulence fields live at the cell centre, one index space serves every velocity component
// and direction (no per-direction staggered copies of geometry, masks and boundary handling),
// and the cell mask is a single flag per cell. The face mass fluxes are stored and corrected
// separately, so continuity holds on them to the pressure-solver tolerance.
// Units: u [m/s], p [Pa], flux [kg/s] (positive along +d), alpha [-], source [N/m^3],
// source_implicit [kg/(m^3 s)].
#pragma once

#include <array>
#include <vector>

#include "solver/fluid/grid.hpp"

namespace sluice::fluid {

using CellArray = std::vector<double>;

struct FluidFields {
  std::array<CellArray, 3> u, u_old, u_old2;   ///< velocity at t^{n+1} (iterate), t^n, t^{n-1}
  CellArray p;                                 ///< pressure (level fixed by one cell)
  CellArray flux, flux_old;                    ///< face mass fluxes [kg/s], global face ids
  CellArray alpha, alpha_old, alpha_old2;      ///< fluid volume fraction at the three levels
  /// The volume fraction before the coupling's floor clamp, at the same three levels; empty when
  /// nothing is clamped (no particles). Only continuity's storage term d(alpha_f)/dt uses it: the
  /// clamped alpha_f does not conserve the particles' volume (a clamped cell stops changing while
  /// its neighbours do), so in a closed domain its time change would not sum to zero and the
  /// pressure correction would have no solution; the unclamped one does. Everything else (face
  /// fluxes, momentum) uses the clamped alpha_f.
  CellArray alpha_raw, alpha_raw_old, alpha_raw_old2;
  /// Momentum source per unit volume from outside (the particles: minus the drag force
  /// density), added to the right of eq. (2): S = source - source_implicit * u.
  std::array<CellArray, 3> source;
  CellArray source_implicit;

  explicit FluidFields(const Grid& g) {
    const auto n = static_cast<std::size_t>(g.cells());
    for (int d = 0; d < g.dim(); ++d) {
      u[d].assign(n, 0.0);
      u_old[d].assign(n, 0.0);
      u_old2[d].assign(n, 0.0);
      source[d].assign(n, 0.0);
    }
    p.assign(n, 0.0);
    flux.assign(static_cast<std::size_t>(g.total_faces()), 0.0);
    flux_old = flux;
    alpha.assign(n, 1.0);
    alpha_old = alpha;
    alpha_old2 = alpha;
    source_implicit.assign(n, 0.0);
  }
};

/// d(phi)/dt ~ (c0 phi^{n+1} + c1 phi^n + c2 phi^{n-1}) / dt.
struct TimeCoefficients {
  double c0 = 1.0, c1 = -1.0, c2 = 0.0;
  double dt = 1.0;
  [[nodiscard]] static TimeCoefficients euler(double dt) noexcept { return {1.0, -1.0, 0.0, dt}; }
  [[nodiscard]] static TimeCoefficients bdf2(double dt) noexcept { return {1.5, -2.0, 0.5, dt}; }
};

/// (c0 alpha^{n+1} + c1 alpha^n + c2 alpha^{n-1}) of cell c for continuity's storage term: of the
/// unclamped volume fraction when the fields have it (see FluidFields::alpha_raw).
[[nodiscard]] inline double storage_alpha(const FluidFields& f, const TimeCoefficients& tc, int c) noexcept {
  const auto k = static_cast<std::size_t>(c);
  if (!f.alpha_raw.empty()) return tc.c0 * f.alpha_raw[k] + tc.c1 * f.alpha_raw_old[k] + tc.c2 * f.alpha_raw_old2[k];
  return tc.c0 * f.alpha[k] + tc.c1 * f.alpha_old[k] + tc.c2 * f.alpha_old2[k];
}

}  // namespace sluice::fluid
