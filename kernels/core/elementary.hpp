// Elementary functions exp, expm1 and log for double and for xsimd double batches, written once as
// a template so that a scalar call and every lane of a batch call give the same bits.
//
// Why our own: the particle kick (solver/particles/kick.hpp) evaluates two log, two exp and one
// expm1 per particle, and xsimd's generic versions (fdlibm/Cephes-style: a division in each, a
// data-dependent branch for denormal input in log, select ladders for every special value) cost
// ~50-70 instructions each and make a long dependency chain (perf/README.md, "Particle kick").
// The versions here use the same accuracy class (about one ulp) with fewer operations and shorter
// chains: no division in exp/expm1, one in log, polynomials evaluated in Estrin form, and no
// branches (special values by select), so a batch body is one basic block.
//
// Method (standard argument reduction; coefficients fitted for this file, see below):
//   exp:   x = k ln2 + r, k = nearest integer to x/ln2, |r| <= ln2/2 (Cody-Waite: ln2 = hi + lo,
//          hi with 32 significant bits so k hi is exact for |k| < 2^21);
//          e^r = 1 + q,  q = r + r^2/2 + r^3 P(r),  P of degree 9;  e^x = 2^k (1 + q).
//   expm1: the same reduction; e^x - 1 = 2^k q + (2^k - 1), exact to rounding for k = 0 (q itself)
//          and without cancellation for k != 0 (|e^x - 1| >= 0.29 there).
//   log:   x = 2^e m, m in [sqrt(1/2), sqrt(2)), f = m - 1 (exact), s = f / (2 + f),
//          ln m = 2 atanh(s) = 2s + s z R(z), z = s^2 <= 0.0295,  R of degree 6;
//          2s is formed as f - s f (from s (2 + f) = f), so ln m = f - s (f - z R(z));
//          ln x = e ln2_hi + (ln m + e ln2_lo).
// Coefficients: Chebyshev fits (mpmath chebyfit, 60 digits) of P(r) = (e^r - 1 - r - r^2/2)/r^3
// on |r| <= 1.0001 ln2/2 (fit error 8e-18) and R(z) = (2 atanh(sqrt z)/sqrt z - 2)/z on
// [0, 0.0295] (fit error 3.2e-16, scaled by z/2 <= 0.015 in ln m), rounded to double. Both fit
// errors are below 0.1 ulp of the result.
//
// Accuracy (tests/kernels/test_elementary.cpp, against long double libm over the whole double
// range, measured maximum printed by the test): exp, expm1 and log within 2 ulp; exp is exact
// for x = 0, expm1(x) = x for |x| < 2^-54, log(1) = 0. Subnormal results of exp (x < -708.4) are
// rounded once from the normal intermediate 2^(k - k/2) (1 + q) scaled by 2^(k/2), so they are
// within one ulp of the subnormal grid.
// Special values: exp(+-inf) = inf, 0; exp(x > 709.79) = inf; exp(x < -745.2) = 0;
// expm1(+inf) = inf, expm1(x < -40) = -1 (e^-40 < ulp(1)/2^8); log(0) = -inf, log(x < 0) = NaN,
// log(+inf) = inf; log of a subnormal is exact as for a normal number; NaN in, NaN out.
// Rounding mode: round to nearest (the x/ln2 rounding uses the 1.5 2^52 shift).
// No FMA: the project builds with -ffp-contract=off and the code uses plain + and *, so the
// result does not depend on the instruction set either (batch lanes = scalar on every target).
#pragma once

#include <bit>
#include <cstdint>
#include <limits>
#include <type_traits>
#include <xsimd/xsimd.hpp>

#include "kernels/core/simd.hpp"

namespace sluice::elementary {

namespace detail {

template <class Real> struct int_of { using type = std::int64_t; };
template <class A> struct int_of<xsimd::batch<double, A>> { using type = xsimd::batch<std::int64_t, A>; };
template <std::size_t U> struct int_of<simd::pack<U>> { using type = simd::int_pack<U>; };
/// The 64-bit integer type with the layout of Real (std::int64_t or an int64 batch).
template <class Real> using int_t = typename int_of<Real>::type;

template <class Real>
[[nodiscard]] SLUICE_INLINE int_t<Real> to_bits(Real x) noexcept {
  if constexpr (std::is_same_v<Real, double>) return std::bit_cast<std::int64_t>(x);
  else if constexpr (simd::is_pack_v<Real>) return simd::to_bits(x);
  else return xsimd::bitwise_cast<int_t<Real>>(x);
}
template <class Real>
[[nodiscard]] SLUICE_INLINE Real from_bits(int_t<Real> i) noexcept {
  if constexpr (std::is_same_v<Real, double>) return std::bit_cast<double>(i);
  else if constexpr (simd::is_pack_v<Real>) return simd::from_bits(i);
  else return xsimd::bitwise_cast<Real>(i);
}
/// c ? a : b, lane by lane for batches; a NaN in a or b passes through unchanged.
template <class Real, class Cond>
[[nodiscard]] SLUICE_INLINE Real select(const Cond& c, Real a, Real b) noexcept {
  if constexpr (std::is_same_v<Real, double>) return c ? a : b;
  else if constexpr (simd::is_pack_v<Real>) return simd::select(c, a, b);
  else return xsimd::select(c, a, b);
}

using simd::mad;

inline constexpr double ln2_hi = 0x1.62e42fee00000p-1;   // 32 significant bits
inline constexpr double ln2_lo = 0x1.a39ef35793c76p-33;  // ln 2 - ln2_hi, rounded
inline constexpr double inv_ln2 = 0x1.71547652b82fep+0;
inline constexpr double shifter = 0x1.8p52;              // x + 1.5 2^52 rounds x to an integer
inline constexpr std::int64_t shifter_bits = std::bit_cast<std::int64_t>(shifter);

/// Argument reduction of exp/expm1: x = k ln2 + r, |r| <= ln2/2 (for |x| < 2^51 ln2), and
/// e^r - 1 = r_hi + c, where r_hi = x - k ln2_hi is exact and c = -k ln2_lo + r^2/2 + r^3 P(r)
/// is the small rest (|c| <= 0.07): kept apart so that the callers round r_hi + c only where it
/// enters the result (rounding r first would add 0.5 ulp of r, which expm1's 2q + 1 at k = 1
/// doubles). Sets k (integer) and kf (the same as a double). Callers clamp |x| <= 746.
template <class Real>
[[nodiscard]] SLUICE_INLINE Real exp_reduce(Real x, int_t<Real>& k, Real& kf, Real& r_hi) noexcept {
  const Real t = mad(x, Real(inv_ln2), Real(shifter));
  kf = t - Real(shifter);
  k = to_bits(t) - int_t<Real>(shifter_bits);  // the integer sits in the low mantissa bits of t
  r_hi = mad(kf, Real(-ln2_hi), x);            // exact: kf ln2_hi is exact and close to x
  const Real r_lo = kf * Real(-ln2_lo);
  const Real r = r_hi + r_lo;
  // P(r), Estrin form (independent pairs, then powers of r) for a short dependency chain.
  const Real r2 = r * r, r4 = r2 * r2, r8 = r4 * r4;
  const Real p01 = mad(Real(0x1.5555555555555p-5), r, Real(0x1.5555555555556p-3));
  const Real p23 = mad(Real(0x1.6c16c16c167e1p-10), r, Real(0x1.11111111109b3p-7));
  const Real p45 = mad(Real(0x1.a01a01a47b054p-16), r, Real(0x1.a01a01a7c41d5p-13));
  const Real p67 = mad(Real(0x1.27e4e1f48534fp-22), r, Real(0x1.71de0dae63bb3p-19));
  const Real p89 = mad(Real(0x1.1f66df7fca49fp-29), r, Real(0x1.af38a9b0ec855p-26));
  const Real p = mad(r8, p89, mad(r4, mad(r2, p67, p45), mad(r2, p23, p01)));
  return mad(r2, mad(r, p, Real(0.5)), r_lo);
}

/// i << 52 (for the scalar type in unsigned arithmetic, so no shift of a negative value).
template <class I>
[[nodiscard]] SLUICE_INLINE I shl52(I i) noexcept {
  if constexpr (std::is_same_v<I, std::int64_t>) return static_cast<std::int64_t>(static_cast<std::uint64_t>(i) << 52);
  else return i << 52;
}

/// 2^k for -1022 <= k <= 1023, built in the exponent field.
template <class Real>
[[nodiscard]] SLUICE_INLINE Real pow2(int_t<Real> k) noexcept {
  return from_bits<Real>(shl52(k + int_t<Real>(1023)));
}

}  // namespace detail

/// e^x, within 2 ulp (see the file head for special values).
template <class Real>
[[nodiscard]] SLUICE_INLINE Real exp(Real x) noexcept {
  using detail::select;
  // Clamp to where the result is between 0 and inf after rounding; NaN passes (comparisons false).
  x = select(x < Real(-746.0), Real(-746.0), x);
  x = select(x > Real(710.0), Real(710.0), x);
  detail::int_t<Real> k;
  Real kf, r_hi;
  const Real c = detail::exp_reduce(x, k, kf, r_hi);
  // 2^k in two factors, each a normal number for k in [-1076, 1024]: the product rounds once,
  // which gives correctly scaled subnormals and inf on overflow without a special case.
  const detail::int_t<Real> k1 = k >> 1;
  return ((Real(1.0) + (r_hi + c)) * detail::pow2<Real>(k1)) * detail::pow2<Real>(k - k1);
}

/// e^x - 1, within 2 ulp, accurate for tiny |x| (see the file head for special values).
template <class Real>
[[nodiscard]] SLUICE_INLINE Real expm1(Real x) noexcept {
  using detail::select;
  x = select(x < Real(-40.0), Real(-40.0), x);
  x = select(x > Real(710.0), Real(710.0), x);
  detail::int_t<Real> k;
  Real kf, r_hi;
  const Real c = detail::exp_reduce(x, k, kf, r_hi);
  // e^x - 1 = 2^k (r_hi + c) + (2^k - 1) = 2 ((s - 1/2) + s r_hi + s c) with s = 2^(k-1), a
  // normal number for k in [-58, 1024] (so k = 1024 needs no special case); s r_hi, s c and the
  // doubling are exact, and the first sum does not cancel. k = 0: r_hi + c itself (exact for
  // |x| < 2^-1021, where s r_hi would be subnormal).
  const Real s = detail::pow2<Real>(k - detail::int_t<Real>(1));
  return detail::select(kf == Real(0.0), r_hi + c,
                        Real(2.0) * detail::mad(s, c, detail::mad(s, r_hi, s - Real(0.5))));
}

/// Natural logarithm, within 2 ulp (see the file head for special values).
template <class Real>
[[nodiscard]] SLUICE_INLINE Real log(Real x) noexcept {
  using detail::int_t;
  using detail::select;
  constexpr double inf = std::numeric_limits<double>::infinity();
  // Inputs outside (0, inf) are replaced by 1 here (their result is chosen at the end), so the
  // integer arithmetic below only sees positive finite numbers.
  const auto finite_positive = (x > Real(0.0)) && (x < Real(inf));
  // Subnormals: scale by 2^54 into the normal range (the exponent is corrected below).
  const auto tiny = x < Real(0x1p-1022);
  const Real xs = select(finite_positive, select(tiny, x * Real(0x1p54), x), Real(1.0));
  // x = 2^e m with m in [sqrt(1/2), sqrt(2)): e from the bits of x / sqrt(1/2).
  const int_t<Real> ix = detail::to_bits(xs);
  const int_t<Real> e = (ix - int_t<Real>(0x3fe6a09e667f3bcdLL)) >> 52;
  const Real m = detail::from_bits<Real>(ix - detail::shl52(e));
  // e as a double through the same shift as in exp (exact for |e| < 2^51), less 54 if scaled.
  const Real ef = detail::from_bits<Real>(e + int_t<Real>(detail::shifter_bits)) - Real(detail::shifter) -
                  select(tiny, Real(54.0), Real(0.0));
  const Real f = m - Real(1.0);
  const Real s = f / (Real(2.0) + f);
  const Real z = s * s, z2 = z * z, z4 = z2 * z2;
  using detail::mad;
  const Real r01 = mad(Real(0x1.99999999951f5p-2), z, Real(0x1.5555555555558p-1));
  const Real r23 = mad(Real(0x1.c71c62c42db89p-3), z, Real(0x1.2492492e0b70cp-2));
  const Real r45 = mad(Real(0x1.39fd25d62ab23p-3), z, Real(0x1.7462be245eae3p-3));
  const Real r = mad(z4, mad(z2, Real(0x1.2b6776a1bf0b9p-3), r45), mad(z2, r23, r01));
  const Real ln_m = mad(-s, mad(-z, r, f), f);  // f - s (f - z R)
  // ef ln2_hi is exact (|ef| <= 1075, 32-bit ln2_hi): the sum rounds once.
  const Real y = mad(ef, Real(detail::ln2_hi), mad(ef, Real(detail::ln2_lo), ln_m));
  // Outside (0, inf): log 0 = -inf, log of a negative = NaN, log inf = inf, log NaN = NaN.
  const Real special = select(x == Real(0.0), Real(-inf),
                              select(x < Real(0.0), Real(std::numeric_limits<double>::quiet_NaN()), x));
  return select(finite_positive, y, special);
}

}  // namespace sluice::elementary
