// Analytic bed expansion of a homogeneous liquid-fluidised suspension (test helpers, issue 4).
//
// Equilibrium of a particle (volume V, density rho_p) at rest on average in a fluid (rho_f, mu_f)
// of fluid fraction eps, with superficial velocity U = eps w (w the interstitial slip u_f - u_p),
// for the two conventions of what the drag carries:
//   mixture  (the pressure-gradient force -V grad p of the suspension's own pressure, whose mean
//            gradient is the mixture's weight rho_mix g, rho_mix = eps rho_f + (1 - eps) rho_p):
//              F_drag(w, eps) = (rho_p - rho_mix) V g = eps (rho_p - rho_f) V g;
//   fluid    (buoyancy of the clear fluid only, F = (rho_p - rho_f) V g, as for a lone sphere):
//              F_drag(w, eps) = (rho_p - rho_f) V g.
// With Di Felice's F_drag = F_0(U) eps^-chi (F_0 the drag on a lone sphere at U) the two differ by
// one power of eps: in the viscous limit (F_0 ~ U) the mixture convention gives U/U_t = eps^(chi+1)
// = eps^4.7, the Richardson-Zaki n = 4.65-4.8, the fluid convention eps^chi = eps^3.7. Di Felice
// (1994) obtained chi from exactly this comparison (beta = n - 1 viscous, 2n - 1 inertial), so his
// chi belongs to the mixture convention; solver/coupling/coupler.hpp's pressure-gradient force is
// that convention.
//
// Richardson & Zaki (1954), Trans. Inst. Chem. Eng. 32, 35-53: U / U_t = eps^n, with the exponent
// of Rowe (1987), Chem. Eng. Sci. 42, 2795: n = (4.7 + 0.41 Re_t^0.75) / (1 + 0.175 Re_t^0.75),
// Re_t = rho_f d U_t / mu_f, and U_t the lone sphere's terminal velocity (here from the same drag
// kernel at eps = 1, i.e. the Dallavalle drag curve Di Felice uses for F_0).
// Units: SI. Everything is solved by bisection with the drag kernel itself (kernels/drag).
#pragma once

#include <cmath>
#include <numbers>

#include "kernels/drag/di_felice.hpp"

namespace sluice::fluidisation {

enum class Buoyancy { mixture, fluid };

struct Material {
  double d = 4.0e-4;        ///< particle diameter [m]
  double rho_p = 2650.0;    ///< [kg/m^3]
  double rho_f = 1000.0;    ///< [kg/m^3]
  double mu_f = 1.005e-3;   ///< [Pa s]
  double g = 9.81;          ///< |g| [m/s^2]

  [[nodiscard]] double volume() const noexcept { return std::numbers::pi / 6.0 * d * d * d; }
};

/// Interstitial slip w at which the Di Felice drag equals `force` at fluid fraction eps [m/s].
/// beta(w) w grows monotonically with w (the Re dependence of chi changes the eps factor by less
/// than the Re^1..2 growth of F_0), so bisection on [0, 10 m/s] finds the unique root; 200 halvings
/// reach the double resolution.
inline double slip_for_force(const Material& m, double eps, double force) {
  double lo = 0.0, hi = 10.0;
  for (int i = 0; i < 200; ++i) {
    const double w = 0.5 * (lo + hi);
    (drag::DiFelice{}.beta(w, eps, m.rho_f, m.mu_f, m.d) * w < force ? lo : hi) = w;
  }
  return 0.5 * (lo + hi);
}

/// Drag force an equilibrium particle carries [N].
inline double equilibrium_drag(const Material& m, double eps, Buoyancy b) {
  const double buoyant_weight = (m.rho_p - m.rho_f) * m.volume() * m.g;
  return b == Buoyancy::mixture ? eps * buoyant_weight : buoyant_weight;
}

/// Superficial velocity U = eps w of the Di Felice equilibrium [m/s].
inline double di_felice_superficial(const Material& m, double eps, Buoyancy b) {
  return eps * slip_for_force(m, eps, equilibrium_drag(m, eps, b));
}

/// Terminal velocity of a lone sphere (eps = 1, both conventions agree) [m/s].
inline double terminal_velocity(const Material& m) { return di_felice_superficial(m, 1.0, Buoyancy::fluid); }

/// Rowe's (1987) Richardson-Zaki exponent.
inline double rowe_exponent(double re_t) {
  const double r = std::pow(re_t, 0.75);
  return (4.7 + 0.41 * r) / (1.0 + 0.175 * r);
}

/// Richardson-Zaki superficial velocity U_t eps^n [m/s].
inline double richardson_zaki(const Material& m, double eps) {
  const double ut = terminal_velocity(m);
  return ut * std::pow(eps, rowe_exponent(m.rho_f * m.d * ut / m.mu_f));
}

}  // namespace sluice::fluidisation
