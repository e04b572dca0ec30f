// Di Felice (1994) drag on a sphere in a suspension (Li, Wang & Kang 2008, eq. 5).
//
//   F_drag = beta (u_f - u_p)
//   beta   = (pi/8) C_d0 rho_f d^2 alpha_f^(2 - chi) |u_f - u_p|
//   C_d0   = (0.63 + 4.8 / sqrt(Re_p))^2 ,   Re_p = alpha_f rho_f d |u_f - u_p| / mu_f
//   chi    = 3.7 - 0.65 exp( -(1.5 - log10 Re_p)^2 / 2 )
//
// Reference: R. Di Felice, "The voidage function for fluid-particle interaction systems",
//            Int. J. Multiphase Flow 20 (1994) 153-159. C_d0 is the Dallavalle correlation.
// Validity: 0.01 < Re_p < 1e4 as fitted by Di Felice; 0.4 < alpha_f <= 1.  Units: SI.
// Convention: drag only (buoyancy / pressure-gradient force is a separate force).
//
// Regular at zero slip: C_d0 |du| = (0.63 sqrt|du| + 4.8 sqrt(mu_f / (alpha_f rho_f d)))^2, so beta
// is finite at |du| = 0, where it tends to the Stokes-like value (pi/8) 23.04 mu_f d alpha^(1-chi)
// with chi -> 3.7 (the exp term vanishes as log10 Re_p -> -inf; exactly so at Re_p = 0, where log
// gives -inf and exp(-inf) = 0).
//
// Evaluated form (algebraically identical, cheaper): with nu = mu_f/(alpha_f rho_f d) and
// sqrt|du| = sqrt(Re_p nu), C_d0 |du| = nu (0.63 sqrt(Re_p) + 4.8)^2, hence
//   beta = (pi/8) mu_f d (0.63 sqrt(Re_p) + 4.8)^2 alpha_f^(1 - chi),
//   alpha_f^(1 - chi) = exp((1 - chi) ln alpha_f),   log10 Re_p = ln Re_p / ln 10.
// One sqrt instead of two, no division (rho_f/mu_f is loop-invariant), and no pow (whose SIMD
// version adds sign and integer-exponent handling we never need: alpha_f > 0). exp and log are
// kernels/core/elementary.hpp's (within 1 ulp, table-driven, no division, the same bits for a
// scalar and a batch lane); the logs are log_nonneg (no special-value selects: Re_p >= 0 and
// alpha_f > 0; Re_p = 0 gives ln 2^-1022 = -708.4 instead of -inf, and then, as before, chi = 3.7
// exactly: exp(-lg^2/2) underflows to 0). Rounding sequence: lg = 1.5 - ln(Re_p)/ln 10 is one fma,
// and (1 - chi) ln alpha_f = (0.65 e - 2.7) ln alpha_f, e = exp(-lg^2/2), one fma of e, so that a
// single operation separates the two exps of the chain ln Re_p -> e -> beta. The values agree with
// the textbook form to ~1e-15 (tests/kernels), far inside the correlation's own few-percent fit.
#pragma once

#include <cmath>
#include <numbers>
#include <string_view>
#include <xsimd/xsimd.hpp>

#include "kernels/core/elementary.hpp"

namespace sluice::drag {

struct DiFelice {
  static constexpr std::string_view name = "di_felice";
  /// beta takes simd::pack too (solver/particles/kick.hpp interleaves packs of batches).
  static constexpr bool simd_pack = true;

  template <class Real>
  [[nodiscard]] Real beta(Real slip, Real alpha_f, Real rho_f, Real mu_f, Real d) const noexcept {
    using std::sqrt; using xsimd::sqrt;
    // rho_f / mu_f is the same for every particle of a sweep: a loop-invariant the compiler hoists.
    const Real re_p = (alpha_f * d * slip) * (rho_f / mu_f);
    const Real root = Real(0.63) * sqrt(re_p) + Real(4.8);                   // sqrt(C_d0 Re_p)
    // At re_p = 0 the log is -inf, lg^2 = inf and the exp term 0 (chi = 3.7): no floor needed.
    const Real lg = simd::mad(elementary::log_nonneg(re_p), Real(-1.0 / std::numbers::ln10), Real(1.5));
    const Real e = elementary::exp(lg * (Real(-0.5) * lg));  // the exponential term of chi
    // (1 - chi) ln alpha_f = (0.65 e - 2.7) ln alpha_f: both products of ln alpha_f are formed
    // beside the chain ln Re_p -> e, so only one operation follows e.
    const Real ln_a = elementary::log_nonneg(alpha_f);
    return Real(std::numbers::pi / 8.0) * mu_f * d * (root * root) *
           elementary::exp(simd::mad(e, Real(0.65) * ln_a, Real(-2.7) * ln_a));
  }
};

}  // namespace sluice::drag
