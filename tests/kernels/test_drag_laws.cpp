// Drag laws (kernels/drag/): one contract test over every law, literal values from an independent
// high-precision evaluation, and scalar-versus-SIMD agreement.
//
// Contract (every law L, beta = L::beta(slip, alpha_f, rho_f, mu_f, d) [kg/s]):
//   - positive and finite for slip in [0, 1e3] m/s and alpha_f in [0.3, 1] (0.3 is the floor a
//     dense bed can reach; the kernel must not blow up there);
//   - Stokes limit: beta(Re_p -> 0) -> c_L 3 pi mu_f d f_L(alpha_f), with, derived from each formula:
//       Di Felice:        C_d0 |du| -> 4.8^2 mu_f/(alpha rho_f d) and chi -> 3.7, so
//                         beta -> (pi/8) 23.04 mu_f d alpha^(1 - 3.7) = 0.96 (3 pi mu_f d) alpha^-2.7
//                         (0.96 = 4.8^2/24: the Dallavalle correlation is 4 % below Stokes at Re -> 0);
//       Schiller-Naumann: beta -> 3 pi mu_f d (alpha ignored), c = 1, f = 1;
//       Stokes:           beta = 3 pi mu_f d exactly;
//   - continuous in slip (a local Lipschitz bound in log-log form), except Schiller-Naumann's
//     documented jump at Re_p = 1000;
//   - alpha_f -> 1: the law tends to its isolated-sphere value (Dallavalle drag for Di Felice);
//   - the xsimd batch instantiation equals the scalar one lane by lane within a few ulp.
// Units: SI throughout.
#include <doctest/doctest.h>

#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "kernels/core/simd.hpp"
#include "kernels/drag/di_felice.hpp"
#include "kernels/drag/drag_law.hpp"
#include "kernels/drag/schiller_naumann.hpp"
#include "kernels/drag/stokes.hpp"

using namespace sluice;
using ld = long double;

namespace {

constexpr ld pi_l = std::numbers::pi_v<long double>;

// Independent reference formulas, evaluated in long double directly from the textbook expressions
// (Li, Wang & Kang 2008, eq. 5 as printed: F = (C_d0/8) pi d^2 rho_f alpha^2 |du| du alpha^-chi, so
// beta = F/du), not from the kernel's regularised form. Only valid for slip > 0 (C_d0 is infinite
// at Re_p = 0 in this form; the product C_d0 |du| is what stays finite).
ld textbook_di_felice(ld slip, ld alpha, ld rho, ld mu, ld d) {
  const ld re = alpha * rho * d * slip / mu;
  const ld cd0 = std::pow(0.63L + 4.8L / std::sqrt(re), 2.0L);
  const ld chi = 3.7L - 0.65L * std::exp(-std::pow(1.5L - std::log10(re), 2.0L) / 2.0L);
  return cd0 / 8.0L * pi_l * d * d * rho * alpha * alpha * slip * std::pow(alpha, -chi);
}
ld textbook_schiller_naumann(ld slip, ld /*alpha*/, ld rho, ld mu, ld d) {
  const ld re = rho * d * slip / mu;
  // C_d = 24/Re (1 + 0.15 Re^0.687) below 1000, 0.44 above; beta = C_d (pi/8) rho d^2 |du|.
  const ld cd = re <= 1000.0L ? 24.0L / re * (1.0L + 0.15L * std::pow(re, 0.687L)) : 0.44L;
  return cd * pi_l / 8.0L * rho * d * d * slip;
}
ld textbook_stokes(ld, ld, ld, ld mu, ld d) { return 3.0L * pi_l * mu * d; }

// Per-law facts the contract needs, each derived in the file head or next to the number.
template <class L> struct Facts;
template <> struct Facts<drag::DiFelice> {
  static ld reference(ld s, ld a, ld r, ld m, ld d) { return textbook_di_felice(s, a, r, m, d); }
  static ld isolated(ld s, ld r, ld m, ld d) {   // Dallavalle: (pi/8) C_d0 rho d^2 |du|
    const ld re = r * d * s / m;
    return pi_l / 8.0L * std::pow(0.63L + 4.8L / std::sqrt(re), 2.0L) * r * d * d * s;
  }
  static double stokes_limit(double alpha, double mu, double d) {
    return 0.96 * 3.0 * std::numbers::pi * mu * d * std::pow(alpha, -2.7);
  }
  // Leading correction to the Stokes limit: C_d0 |du| = 23.04 nu (1 + (0.63/4.8) sqrt(Re))^2, so
  // beta/limit - 1 = 2 (0.63/4.8) sqrt(Re) + O(Re) = 0.2625 sqrt(Re) + ... ; chi's departure from
  // 3.7 is exp(-(1.5 - log10 Re)^2/2) < 1e-6 for Re < 1e-3, far smaller.
  static double stokes_deviation_bound(double re) { return 0.27 * std::sqrt(re) + 1e-14; }
  // d ln(beta)/d ln(slip) lies in [-0.21, 1.21] for alpha >= 0.3: the C_d0 |du| factor contributes
  // [0, 1]; alpha^(2-chi) contributes -ln(alpha) dchi/dln(Re), |dchi/dln Re| <= 0.65 e^-1/2 / ln 10
  // = 0.171, times |ln 0.3| = 1.20 gives 0.206.
  static constexpr double log_slope_max = 1.21;
  static constexpr bool has_switch = false;
};
template <> struct Facts<drag::SchillerNaumann> {
  static ld reference(ld s, ld a, ld r, ld m, ld d) { return textbook_schiller_naumann(s, a, r, m, d); }
  static ld isolated(ld s, ld r, ld m, ld d) { return textbook_schiller_naumann(s, 1.0L, r, m, d); }
  static double stokes_limit(double, double mu, double d) { return 3.0 * std::numbers::pi * mu * d; }
  static double stokes_deviation_bound(double re) { return 0.16 * std::pow(re, 0.687) + 1e-14; }
  // d ln(1 + 0.15 Re^0.687)/d ln Re < 0.687 below the switch; exactly 1 above (Newton regime).
  static constexpr double log_slope_max = 1.0;
  static constexpr bool has_switch = true;
};
template <> struct Facts<drag::Stokes> {
  static ld reference(ld s, ld a, ld r, ld m, ld d) { return textbook_stokes(s, a, r, m, d); }
  static ld isolated(ld s, ld r, ld m, ld d) { return textbook_stokes(s, 1.0L, r, m, d); }
  static double stokes_limit(double, double mu, double d) { return 3.0 * std::numbers::pi * mu * d; }
  static double stokes_deviation_bound(double) { return 1e-15; }
  static constexpr double log_slope_max = 0.0;
  static constexpr bool has_switch = false;
};

// Water and the seed's 0.4 mm sand (cases/sudden_expansion).
constexpr double rho_w = 1000.0, mu_w = 1.005e-3, d_sand = 4e-4;

double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }
double rel_ld(double a, ld b) { return static_cast<double>(std::abs(static_cast<ld>(a) - b) / std::abs(b)); }

/// Distance in units in the last place between two finite doubles of the same sign.
std::uint64_t ulp_distance(double a, double b) {
  const auto ia = std::bit_cast<std::int64_t>(a), ib = std::bit_cast<std::int64_t>(b);
  return ia > ib ? static_cast<std::uint64_t>(ia - ib) : static_cast<std::uint64_t>(ib - ia);
}

}  // namespace

TEST_CASE_TEMPLATE("drag contract: positive and finite, including zero slip and alpha_f at 0.3", L,
                   drag::DiFelice, drag::SchillerNaumann, drag::Stokes) {
  static_assert(drag::DragLaw<L>);
  const L law{};
  for (double alpha : {0.3, 0.3 + 1e-12, 0.45, 0.7, 0.999999, 1.0})
    for (double slip : {0.0, 1e-300, 1e-30, 1e-12, 1e-6, 1e-3, 0.05, 1.0, 30.0, 1e3}) {
      const double b = law.beta(slip, alpha, rho_w, mu_w, d_sand);
      CAPTURE(alpha);
      CAPTURE(slip);
      CHECK(std::isfinite(b));
      CHECK(b > 0.0);
    }
}

TEST_CASE_TEMPLATE("drag contract: Stokes limit as Re_p -> 0, with the law's alpha_f factor", L,
                   drag::DiFelice, drag::SchillerNaumann, drag::Stokes) {
  const L law{};
  for (double alpha : {0.3, 0.6, 1.0}) {
    const double limit = Facts<L>::stokes_limit(alpha, mu_w, d_sand);
    CAPTURE(alpha);
    // At zero slip the law must return the limit itself: only a dozen roundings separate the two
    // expressions (pow, sqrt squared, products), so 1e-14 (~45 ulp) is generous.
    CHECK(rel(law.beta(0.0, alpha, rho_w, mu_w, d_sand), limit) <= 1e-14);
    double prev_dev = std::numeric_limits<double>::infinity();
    for (double re : {1e-3, 1e-5, 1e-7, 1e-9, 1e-11, 1e-13}) {
      // Slip giving this Re_p = rho_f d slip/mu_f; Di Felice's Re_p carries an extra alpha_f <= 1,
      // so its Re_p is at most this one and the bound (increasing in Re_p) still holds.
      const double slip = re * mu_w / (rho_w * d_sand);
      const double dev = rel(law.beta(slip, alpha, rho_w, mu_w, d_sand), limit);
      CAPTURE(re);
      CHECK(dev <= Facts<L>::stokes_deviation_bound(re));
      CHECK(dev <= prev_dev);  // approaches the limit monotonically
      prev_dev = dev;
    }
  }
}

TEST_CASE_TEMPLATE("drag contract: continuous in slip", L, drag::DiFelice, drag::SchillerNaumann, drag::Stokes) {
  const L law{};
  // Log-spaced slips with ratio q = 1 + 1e-3 over 1e-8..1e2 m/s (Re_p from 3e-9 to 4e4). A continuous
  // law with |d ln beta / d ln slip| <= S changes by at most S ln q between neighbours; we allow
  // (S + 0.01) ln q + 1e-14 (the 1e-14 covers the kernel's round-off, the 0.01 the second-order term).
  const double q = 1.0 + 1e-3;
  const double lnq = std::log(q);
  for (double alpha : {0.3, 0.55, 1.0}) {
    int jumps = 0;
    double worst = 0.0;
    double s = 1e-8;
    double b_prev = law.beta(s, alpha, rho_w, mu_w, d_sand);
    while (s < 1e2) {
      const double s_next = s * q;
      const double b = law.beta(s_next, alpha, rho_w, mu_w, d_sand);
      const double step = std::abs(std::log(b / b_prev));
      const double re_lo = rho_w * d_sand * s / mu_w, re_hi = rho_w * d_sand * s_next / mu_w;
      if (Facts<L>::has_switch && re_lo <= 1000.0 && re_hi > 1000.0) {
        // The one documented discontinuity: C_d jumps from 24/1000 (1 + 0.15 1000^0.687) = 0.43829
        // to 0.44, i.e. by +0.391 % (value from a 30-digit evaluation).
        ++jumps;
        CHECK(std::log(b / b_prev) == doctest::Approx(std::log(0.44 / 0.43828814002)).epsilon(0.3).scale(0));
      } else {
        worst = std::max(worst, step);
      }
      s = s_next;
      b_prev = b;
    }
    CAPTURE(alpha);
    CHECK(worst <= (Facts<L>::log_slope_max + 0.01) * lnq + 1e-14);
    CHECK(jumps == (Facts<L>::has_switch ? 1 : 0));
  }
}

TEST_CASE_TEMPLATE("drag contract: alpha_f -> 1 gives the isolated-sphere law", L, drag::DiFelice,
                   drag::SchillerNaumann, drag::Stokes) {
  const L law{};
  for (double slip : {1e-5, 1e-3, 0.02, 0.1, 0.5, 2.0}) {
    CAPTURE(slip);
    const double at_one = law.beta(slip, 1.0, rho_w, mu_w, d_sand);
    // Against an independent long double evaluation: the kernel's double arithmetic (a dozen
    // roundings, pow/exp/log10 each within an ulp, condition numbers below 5) stays below 1e-13.
    CHECK(rel_ld(at_one, Facts<L>::isolated(slip, rho_w, mu_w, d_sand)) <= 1e-13);
    // Approach to 1: |d ln beta / d ln alpha| <= 2.7 + 0.2 (alpha^(2-chi) with chi <= 3.7, and the
    // sqrt(mu/(alpha rho d)) term contributes at most 1 in the opposite direction), so a step
    // delta below 1 moves beta by at most 3 delta, plus round-off.
    for (double delta : {1e-3, 1e-6, 1e-9}) {
      CAPTURE(delta);
      CHECK(rel(law.beta(slip, 1.0 - delta, rho_w, mu_w, d_sand), at_one) <= 3.0 * delta + 1e-14);
    }
  }
}

TEST_CASE_TEMPLATE("drag contract: agrees with the textbook formula at random points", L, drag::DiFelice,
                   drag::SchillerNaumann, drag::Stokes) {
  const L law{};
  // A deterministic sweep over Re_p in [1e-3, 1e4) and alpha_f in [0.3, 1]; the tolerance 1e-13 is
  // the round-off budget argued in the alpha_f -> 1 test.
  for (int i = 0; i < 200; ++i) {
    const double re = std::pow(10.0, -3.0 + 7.0 * (i + 0.5) / 200.0);
    const double alpha = 0.3 + 0.7 * std::fmod(0.618033988749895 * i, 1.0);
    const double d = 1e-4 + 1e-3 * std::fmod(0.414213562373095 * i, 1.0);
    const double slip = re * mu_w / (alpha * rho_w * d);
    CAPTURE(re);
    CAPTURE(alpha);
    CHECK(rel_ld(law.beta(slip, alpha, rho_w, mu_w, d), Facts<L>::reference(slip, alpha, rho_w, mu_w, d)) <= 1e-13);
  }
}

TEST_CASE("drag literals: Di Felice, Schiller-Naumann and Stokes at tabulated points") {
  // Values computed once with mpmath at 40 significant digits from the textbook formulas (Li, Wang
  // & Kang 2008, eq. 5 as printed, Schiller-Naumann's C_d, Stokes' law), taking the inputs as the exact binary
  // doubles written here. rho_f = 1000 kg/m^3, mu_f = 1e-3 Pa s, d = 1e-3 m, so
  // Re_p = 1000 alpha_f slip (Di Felice) and 1000 slip (Schiller-Naumann). Tolerance 1e-13: the
  // round-off budget of the double kernel (see the alpha_f -> 1 test).
  struct Row { double slip, alpha, beta; };
  const Row di_felice[] = {
      {1e-4, 1.0, 9.8144279417854125692e-6},      // Re_p 0.1
      {2e-3, 0.5, 6.5000387863316459199e-5},      // Re_p 1
      {0.04, 0.8, 4.3404565567046544263e-5},      // Re_p 32, where chi dips to 3.05
      {3.0, 0.35, 3.429172719801211321e-3},       // Re_p 1050, dense
      {1e-5, 0.4, 1.0915180481951333064e-4},      // Re_p 0.004, dense, near-Stokes
      {0.25, 0.95, 9.2813191950060548627e-5},     // Re_p 237.5
  };
  for (const Row& r : di_felice) {
    CAPTURE(r.slip);
    CHECK(rel(drag::DiFelice{}.beta(r.slip, r.alpha, 1000.0, 1e-3, 1e-3), r.beta) <= 1e-13);
  }
  const Row schiller[] = {
      {1e-4, 1.0, 9.7154226464511455957e-6},   // Re_p 0.1
      {0.04, 1.0, 2.7247646366314372893e-5},   // Re_p 40
      {0.9, 1.0, 1.6075546036019979489e-4},    // Re_p 900
      {3.0, 1.0, 5.1836278784231590593e-4},    // Re_p 3000, Newton regime
  };
  for (const Row& r : schiller) {
    CAPTURE(r.slip);
    CHECK(rel(drag::SchillerNaumann{}.beta(r.slip, r.alpha, 1000.0, 1e-3, 1e-3), r.beta) <= 1e-13);
    // alpha is ignored by an isolated-sphere law.
    CHECK(drag::SchillerNaumann{}.beta(r.slip, 0.4, 1000.0, 1e-3, 1e-3) ==
          drag::SchillerNaumann{}.beta(r.slip, 1.0, 1000.0, 1e-3, 1e-3));
  }
  CHECK(rel(drag::Stokes{}.beta(0.3, 0.5, 1000.0, 1e-3, 1e-3), 9.4247779607693801078e-6) <= 1e-15);
  CHECK(drag::NoDrag{}.beta(1.0, 0.5, 1000.0, 1e-3, 1e-3) == 0.0);
}

TEST_CASE_TEMPLATE("drag contract: xsimd batch equals scalar lane by lane", L, drag::DiFelice,
                   drag::SchillerNaumann, drag::Stokes) {
  using B = simd::batch;
  constexpr std::size_t w = simd::width;
  const L law{};
  // xsimd's exp/log are not libm's; each of the two is within ~1 ulp of the true value, so they
  // may differ by 2 ulp. Budget for Di Felice (the worst law; beta = ... exp((1-chi) ln alpha)),
  // relative to beta, at alpha >= 0.3 (|ln alpha| <= 1.2) and |log10 Re_p| <= 7.5 (beyond that
  // exp(-lg^2/2) < 1e-12 and chi is 3.7 in both):
  //   ln alpha: 2 ulp of 1.2 = 4.4e-16, times |1 - chi| <= 2.7                     -> 1.2e-15;
  //   ln Re_p: 2 ulp of 17 = 7.1e-15, /ln 10 = 3.1e-15 in lg; chi moves by at most
  //     0.65 max|lg e^(-lg^2/2)| = 0.39 times that, then times |ln alpha| <= 1.2     -> 1.45e-15;
  //   exp(-lg^2/2): 2 ulp relative, times 0.65 |ln 0.3| = 0.8                         -> 0.35e-15;
  //   the final exp: 2 ulp                                                           -> 0.44e-15;
  //   sqrt and arithmetic are correctly rounded in both.
  // Total 3.4e-15 relative, i.e. at most 31 ulp (one ulp is >= 1.1e-16 relative): bound 32.
  // The observed maximum (printed) is 10 ulp on AVX-512.
  constexpr std::uint64_t max_ulp = 32;
  std::uint64_t worst = 0;
  std::array<double, w> s{}, a{}, dd{}, out{};
  for (int k = 0; k < 4000; ++k) {
    for (std::size_t j = 0; j < w; ++j) {
      const int i = k * static_cast<int>(w) + static_cast<int>(j);
      // Slips from exactly 0 to 10 m/s (log-spaced) and alpha_f over [0.3, 1].
      s[j] = i % 97 == 0 ? 0.0 : std::pow(10.0, -9.0 + 10.0 * std::fmod(0.7548776662 * i, 1.0));
      a[j] = 0.3 + 0.7 * std::fmod(0.5698402910 * i, 1.0);
      dd[j] = 1e-5 + 2e-3 * std::fmod(0.2360679775 * i, 1.0);
    }
    const B bs = B::load_unaligned(s.data()), ba = B::load_unaligned(a.data()), bd = B::load_unaligned(dd.data());
    law.beta(bs, ba, B(rho_w), B(mu_w), bd).store_unaligned(out.data());
    for (std::size_t j = 0; j < w; ++j) {
      const double scalar = law.beta(s[j], a[j], rho_w, mu_w, dd[j]);
      REQUIRE(std::isfinite(out[j]));
      worst = std::max(worst, ulp_distance(out[j], scalar));
    }
  }
  MESSAGE("max ulp distance scalar vs batch (" << std::string(simd::arch_name()) << ", " << w << " lanes): " << worst);
  CHECK(worst <= max_ulp);
}
