// Velocity integrators for drag + body force (kernels/integrate/): the exponential update is exact
// for constant beta, phi1 is accurate near 0, explicit Euler is unstable beyond dt = 2 tau while the
// exponential update stays bounded for dt/tau up to 1e6 (solver/particles/kick.hpp).
//
// Model problem (one component, constant beta): du/dt = a + (u_f - u)/tau, tau = m/beta, with
//   u(t) = u_inf + (u0 - u_inf) exp(-t/tau),   u_inf = u_f + a tau.
#include <doctest/doctest.h>

#include <array>
#include <cmath>
#include <limits>

#include "kernels/core/simd.hpp"
#include "kernels/integrate/explicit_euler.hpp"
#include "kernels/integrate/exponential.hpp"

using namespace sluice;
using integrate::Exponential;
using integrate::ExplicitEuler;
using integrate::phi1;

namespace {
constexpr double eps = std::numeric_limits<double>::epsilon();

// Analytic solution evaluated in long double.
long double exact(long double u0, long double uf, long double a, long double tau, long double t) {
  const long double u_inf = uf + a * tau;
  return u_inf + (u0 - u_inf) * std::exp(-t / tau);
}
}  // namespace

TEST_CASE("exponential update: exact for constant beta, one step and many") {
  // A sand grain falling through an upward flow: tau = 23 ms, a = -9.81 m/s^2, u_f = 0.05 m/s.
  const double tau = 0.0234, a = -9.81, uf = 0.05;
  for (double u0 : {0.0, 1.0, -3.0})
    for (double h : {1e-9, 1e-4, 0.01, 0.5, 1.0, 2.0, 7.0, 40.0, 1e3, 1e6}) {
      const double dt = h * tau;
      CAPTURE(u0);
      CAPTURE(h);
      const double u1 = integrate::exponential_update(u0, uf, a, 1.0 / tau, dt);
      // Scale of the terms: |u0|, |u_inf| = |u_f + a tau| <= 0.28; a handful of roundings each,
      // so 8 eps of the scale.
      const double scale = std::abs(u0) + std::abs(uf) + std::abs(a) * tau;
      CHECK(std::abs(u1 - static_cast<double>(exact(u0, uf, a, tau, dt))) <= 8 * eps * scale);
      // N steps compose to the analytic value at N dt (the exact flow is a semigroup); each step
      // adds at most the one-step error, so 8 N eps.
      constexpr int steps = 50;
      double u = u0;
      for (int k = 0; k < steps; ++k) u = Exponential{}(u, uf, a, 1.0 / tau, dt);
      CHECK(std::abs(u - static_cast<double>(exact(u0, uf, a, tau, steps * dt))) <= 8 * steps * eps * scale);
    }
  // beta = 0: a plain kick u + a dt, exactly (phi1(0) = 1).
  CHECK(integrate::exponential_update(2.0, 7.0, -9.81, 0.0, 0.25) == 2.0 - 9.81 * 0.25);
}

TEST_CASE("phi1: accurate near 0 against its series, and its large-h form") {
  // phi1(h) = (1 - e^-h)/h = sum_k (-h)^k/(k+1)!. For h <= 1e-2 ten terms are exact to 1e-22, so
  // the long double series is the reference. phi1 uses expm1 (error <= 1 ulp) and one division:
  // the result must be within 2 ulp, i.e. 2 eps relative (phi1 is in (0.99, 1]).
  for (double h : {0.0, 1e-300, 1e-200, 1e-30, 1e-17, 1e-16, 3e-16, 1e-12, 1e-9, 1e-6, 1e-4, 3e-3, 1e-2}) {
    long double term = 1.0L, sum = 0.0L;
    for (int k = 0; k < 12; ++k) {
      sum += term;
      term *= -static_cast<long double>(h) / (k + 2);
    }
    CAPTURE(h);
    CHECK(std::abs(phi1(h) - static_cast<double>(sum)) <= 2 * eps);
  }
  CHECK(phi1(0.0) == 1.0);
  // Moderate and large h against the closed form in long double (-expm1(-h)/h, no cancellation);
  // for h > 40, e^-h < 5e-18 and phi1 = 1/h to round-off.
  for (double h : {0.1, 1.0, 5.0, 40.0, 1e3, 1e6, 1e300}) {
    const long double ref = -std::expm1(-static_cast<long double>(h)) / h;
    CAPTURE(h);
    CHECK(std::abs(phi1(h) - static_cast<double>(ref)) <= 2 * eps * static_cast<double>(ref));
  }
  // The batch instantiation (xsimd expm1) agrees with the scalar one to 4 ulp, each being within
  // ~2 ulp of the exact value; lanes hold h = 0 as well.
  std::array<double, simd::width> hs{}, out{};
  for (std::size_t j = 0; j < simd::width; ++j) hs[j] = j == 0 ? 0.0 : std::pow(10.0, -15.0 + 3.0 * j);
  phi1(simd::batch::load_unaligned(hs.data())).store_unaligned(out.data());
  for (std::size_t j = 0; j < simd::width; ++j) {
    CAPTURE(hs[j]);
    CHECK(std::abs(out[j] - phi1(hs[j])) <= 4 * eps * phi1(hs[j]));
  }
}

TEST_CASE("stiffness: explicit Euler diverges for dt > 2 tau, the exponential update never does") {
  const double tau = 1.5e-5;   // a 10 micrometre particle in water
  const double a = -9.81, uf = 0.0, u0 = 0.1;
  const double u_inf = uf + a * tau;
  // Explicit Euler multiplies the deviation from u_inf by (1 - h) each step.
  auto euler_dev = [&](double h, int steps) {
    double u = u0;
    for (int k = 0; k < steps; ++k) u = ExplicitEuler{}(u, uf, a, 1.0 / tau, h * tau);
    return std::abs(u - u_inf);
  };
  const double dev0 = std::abs(u0 - u_inf);
  CHECK(euler_dev(1.9, 200) < dev0 * 1e-8);     // |1 - 1.9|^200 = 7e-10
  CHECK(euler_dev(2.1, 200) > dev0 * 1e8);      // |1 - 2.1|^200 = 1.9e8
  CHECK(euler_dev(2.1, 200) / euler_dev(2.1, 199) == doctest::Approx(1.1).epsilon(1e-6));

  // Exponential: the deviation is multiplied by exp(-h) in (0, 1): monotone, no overshoot (the
  // sign of u - u_inf never changes), bounded, finite, for every dt/tau up to 1e6.
  for (double h : {1e-3, 0.5, 1.9, 2.1, 10.0, 1e2, 1e4, 1e6}) {
    CAPTURE(h);
    double u = u0;
    double prev = dev0;
    for (int k = 0; k < 200; ++k) {
      u = Exponential{}(u, uf, a, 1.0 / tau, h * tau);
      REQUIRE(std::isfinite(u));
      const double dev = u - u_inf;
      // Round-off allowance: 4 eps of the scale |u0| + |u_inf|, once the deviation has decayed.
      CHECK(dev >= -4 * eps * (std::abs(u0) + std::abs(u_inf)));       // u0 > u_inf: stays above
      CHECK(std::abs(dev) <= prev + 4 * eps * (std::abs(u0) + std::abs(u_inf)));
      prev = std::abs(dev);
    }
    if (h >= 10.0) CHECK(std::abs(u - u_inf) <= 8 * eps * (std::abs(u0) + std::abs(u_inf)));
  }
}
