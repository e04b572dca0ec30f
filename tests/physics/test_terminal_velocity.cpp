// Terminal settling velocity of the seed paper's sand grain in water, through the kick sweep
// (solver/particles/kick.hpp) with Di Felice drag and the exponential integrator, for time steps
// from 1e-3 to 1e6 particle response times; and the Stokes-drag transient against its analytic
// solution.
//
// Grain: d = 0.4 mm, rho_p = 2650 kg/m^3; water: rho_f = 1000 kg/m^3, mu_f = 1.005e-3 Pa s; alpha_f = 1.
// tau_p = rho_p d^2/(18 mu_f) = 23.4 ms.
// Reference terminal velocity: the force balance m g_eff = F_drag(v_t) solved by bisection in long
// double on the textbook drag formula (Li, Wang & Kang 2008 eq. 5 at alpha_f = 1, the Dallavalle drag):
//   F_drag(v) = (C_d0/8) pi d^2 rho_f v^2,   C_d0 = (0.63 + 4.8/sqrt(Re_p))^2,   Re_p = rho_f d v/mu_f,
// with g_eff = g (gravity only, as the paper, which has no buoyancy) or g (1 - rho_f/rho_p) (the
// buoyant variant: net force (rho_p - rho_f) V g). This does not use the kernel.
//
// What the method guarantees, and the bounds checked (beta is frozen over each step):
//   - Fixed point: u = u + (u_f - u) h phi + a dt phi has u = u_f + a m/beta(u) as fixed point for
//     every dt, i.e. the exact force balance: the settled velocity is independent of dt.
//   - Bound: each update is a convex combination of u_n and u_inf(beta_n) = u_f + a m/beta_n
//     (weights 1 - h phi and h phi in [0, 1]), and beta >= beta(0) (Di Felice is increasing in the
//     slip at alpha_f = 1), so |u_n| <= max(|u_0|, |a| m/beta(0)) for every dt: no blow-up, no NaN.
//   - Small steps (dt <= 0.1 tau_p, i.e. <= 0.3 m/beta(v_t)): from rest the approach is monotone,
//     no overshoot beyond round-off.
//   - Large steps: the update approaches u_inf(beta_n) in one step, so it is the fixed-point
//     iteration v <- a m/beta(v), which overshoots (first step to the Stokes-regime velocity
//     |a| m/beta(0) = 3.0 v_t here) and then oscillates about v_t with the amplitude ratio
//     s = d ln beta/d ln v at v_t (0.42) per step: the oscillation dies geometrically.
// Numbers (printed by the test): gravity only v_t = 0.07933 m/s, Re_p = 31.6, s = 0.42;
// buoyant v_t = 0.05661 m/s, Re_p = 22.5, s = 0.38.
#include <doctest/doctest.h>

#include <cmath>
#include <omp.h>
#include <limits>
#include <numbers>
#include <vector>

#include "kernels/drag/di_felice.hpp"
#include "kernels/drag/stokes.hpp"
#include "kernels/integrate/exponential.hpp"
#include "solver/particles/kick.hpp"
#include "solver/particles/particle_store.hpp"

using namespace sluice;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();
constexpr double d_p = 4e-4, rho_p = 2650.0, rho_f = 1000.0, mu_f = 1.005e-3, g = 9.81;
constexpr double tau_p = rho_p * d_p * d_p / (18.0 * mu_f);
constexpr long double pi_l = std::numbers::pi_v<long double>;

long double textbook_drag_force(long double v) {
  const long double re = rho_f * d_p * v / mu_f;
  const long double cd0 = std::pow(0.63L + 4.8L / std::sqrt(re), 2.0L);
  return cd0 / 8.0L * pi_l * d_p * d_p * rho_f * v * v;
}

/// v_t with m g_eff = F_drag(v_t), by bisection (F is increasing in v) to long double round-off.
long double terminal_velocity(long double g_eff) {
  const long double m = rho_p * pi_l * d_p * d_p * d_p / 6.0L;
  long double lo = 0.0L, hi = 10.0L;  // F(10 m/s) is 5e3 times the weight: bracketed
  for (int it = 0; it < 200; ++it) {
    const long double mid = 0.5L * (lo + hi);
    (textbook_drag_force(mid) < m * g_eff ? lo : hi) = mid;
  }
  return 0.5L * (lo + hi);
}

/// s = d ln beta / d ln v = d ln F/d ln v - 1 at v, from the textbook formula (central difference
/// in long double; the truncation error, ~1e-12, is irrelevant for its use as a rate).
double log_slope_beta(long double v) {
  const long double h = 1e-6L;
  return static_cast<double>(
      (std::log(textbook_drag_force(v * (1 + h))) - std::log(textbook_drag_force(v * (1 - h)))) / (2 * h) - 1.0L);
}

// Eleven particles (one full AVX-512 batch and a scalar tail; two AVX2 batches and a tail) with
// different initial velocities: at rest, rising, falling faster than v_t, drifting sideways.
ParticleStore make_store(bool fluid_arrays) {
  ParticleStore s(FieldSet{.omega = false, .fluid_at_p = fluid_arrays});
  const double vy[] = {0.0, 0.2, -1.0, -0.03, 0.0, 0.5, -0.06, 0.0, -2.0, 0.01, 0.0};
  for (std::size_t i = 0; i < 11; ++i)
    s.push_back(i, {0, 0, 0}, {i % 3 == 1 ? 0.1 : 0.0, vy[i], i % 4 == 3 ? -0.05 : 0.0}, d_p);
  return s;  // fluid_at_p arrays, if any, hold u_f = 0 and alpha_f = 1 (push_back's defaults)
}

struct SettleResult {
  DoubleArray final_vy;
  double max_speed_over_cap = 0.0;  // max_n |u_n| / max(|u_0|, cap)
  double rest_min_vy = 0.0;         // lowest (most negative) velocity of the particle from rest
  bool rest_monotone = true;        // its velocity never increased
  std::vector<double> rest_dev;     // its deviation from -v_t after each step
  bool finite = true;
};

SettleResult settle(double accel, double dt_over_tau, double v_t, bool fluid_arrays) {
  ParticleStore s = make_store(fluid_arrays);
  FluidProps fluid;
  fluid.rho_f = rho_f;
  fluid.mu_f = mu_f;
  KickParams kp;
  kp.accel = {0.0, -accel, 0.0};
  kp.rho_p = rho_p;
  const double dt = dt_over_tau * tau_p;
  const double m = rho_p * std::numbers::pi * d_p * d_p * d_p / 6.0;
  const double cap = accel * m / drag::DiFelice{}.beta(0.0, 1.0, rho_f, mu_f, d_p);
  std::vector<double> bound(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) bound[i] = std::max(norm(s.velocity(i)), cap);
  // 20 tau_p of simulated time: the slowest decay, of the sideways motion, has the rate
  // beta(v_t)/m = g_eff/v_t, 2.5 e-folds per tau_p for the buoyant grain, so 20 tau_p leave
  // e^-50 of it; and at least 400 steps (the large-step oscillation shrinks by s = 0.42 per step).
  const long steps = std::max(400L, static_cast<long>(std::ceil(20.0 / dt_over_tau)));
  SettleResult r;
  double prev_rest = 0.0;
  for (long k = 0; k < steps; ++k) {
    kick(s, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, dt);
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Vec3d u = s.velocity(i);
      if (!(std::isfinite(u.x) && std::isfinite(u.y) && std::isfinite(u.z))) r.finite = false;
      r.max_speed_over_cap = std::max(r.max_speed_over_cap, norm(u) / bound[i]);
    }
    const double vr = s.u[1][0];  // particle 0 starts at rest
    if (vr > prev_rest) r.rest_monotone = false;
    prev_rest = vr;
    r.rest_min_vy = std::min(r.rest_min_vy, vr);
    if (k < 60) r.rest_dev.push_back(vr + v_t);
  }
  r.final_vy = s.u[1];
  for (std::size_t i = 0; i < s.size(); ++i) {
    CHECK(std::abs(s.u[0][i]) <= 1e-12 * v_t);   // sideways motion has died out
    CHECK(std::abs(s.u[2][i]) <= 1e-12 * v_t);
  }
  return r;
}

/// Runs the enclosing scope on one OpenMP thread. A kick of eleven particles is one block, and on
/// a shared two-core machine the fork/join of a two-thread team for it costs up to a millisecond
/// (threads descheduled by other load), which made this test 50 times slower. The result does not
/// depend on the thread count (each particle is independent).
struct SingleThread {
  int saved = omp_get_max_threads();
  SingleThread() { omp_set_num_threads(1); }
  ~SingleThread() { omp_set_num_threads(saved); }
  SingleThread(const SingleThread&) = delete;
  SingleThread& operator=(const SingleThread&) = delete;
};

void check_settling(double accel, double v_t) {
  const SingleThread one;
  const double s_rate = log_slope_beta(v_t);
  MESSAGE("v_t = " << v_t << " m/s, Re_p = " << rho_f * d_p * v_t / mu_f
                   << ", d ln beta/d ln v at v_t = " << s_rate << ", tau_p = " << tau_p << " s");
  for (double ratio : {1e-3, 1e-2, 0.1, 1.0, 10.0, 1e2, 1e4, 1e6}) {
    CAPTURE(ratio);
    const SettleResult r = settle(accel, ratio, v_t, false);
    REQUIRE(r.finite);
    for (double vy : r.final_vy) {
      // Acceptance of the issue: within 0.1 % of the independent value.
      CHECK(std::abs(vy + v_t) <= 1e-3 * v_t);
      // What the method delivers: the fixed point is the exact force balance, so only the
      // kernel's round-off (beta within 1e-13 of the textbook, tests/kernels) divided by
      // d ln F/d ln v = 1.6 remains; 1e-12 also covers the last, geometrically small, iterate.
      CHECK(std::abs(vy + v_t) <= 1e-12 * v_t);
    }
    // Convex-combination bound, for every step and every particle (1e-14: round-off of the update).
    CHECK(r.max_speed_over_cap <= 1.0 + 1e-14);
    if (ratio <= 0.1) {
      // Small steps: monotone from rest, no overshoot beyond round-off (1e-14 of v_t).
      CHECK(r.rest_monotone);
      CHECK(r.rest_min_vy >= -v_t * (1.0 + 1e-14));
    }
    if (ratio >= 1e4) {
      // Very large steps: fixed-point iteration. After the first few steps the deviation changes
      // sign every step and its ratio tends to -s; from step 5 on we require the ratio within 0.05
      // of -s (the non-linear correction is O(deviation), below 1 % of v_t after five steps) until
      // the deviation reaches round-off.
      int checked = 0;
      for (std::size_t k = 5; k + 1 < r.rest_dev.size(); ++k) {
        if (std::abs(r.rest_dev[k]) < 1e-9 * v_t) break;
        CHECK(std::abs(r.rest_dev[k + 1] / r.rest_dev[k] + s_rate) <= 0.05);  // absolute: within 0.05 of -s
        ++checked;
      }
      CHECK(checked >= 10);
      // The first step lands on the Stokes-regime value |a| m/beta(0): the stated worst overshoot.
      const double m = rho_p * std::numbers::pi * d_p * d_p * d_p / 6.0;
      const double cap = accel * m / drag::DiFelice{}.beta(0.0, 1.0, rho_f, mu_f, d_p);
      CHECK(r.rest_dev[0] == doctest::Approx(v_t - cap).epsilon(1e-6).scale(0));
    }
  }
  // The store's fluid-at-particle arrays (u_f = 0, alpha_f = 1) give bitwise the same result as
  // the uniform quiescent fluid.
  CHECK(settle(accel, 0.3, v_t, true).final_vy == settle(accel, 0.3, v_t, false).final_vy);
}

}  // namespace

TEST_CASE("terminal velocity: 0.4 mm sand in water, Di Felice, gravity only (as the paper)") {
  const double v_t = static_cast<double>(terminal_velocity(g));
  // Sanity of the reference itself: it balances the weight to long double round-off.
  const long double m = rho_p * pi_l * d_p * d_p * d_p / 6.0L;
  CHECK(std::abs(textbook_drag_force(v_t) / (m * g) - 1.0L) <= 1e-15L);
  check_settling(g, v_t);
}

TEST_CASE("terminal velocity: 0.4 mm sand in water, Di Felice, with buoyancy (rho_p - rho_f) g") {
  const double g_eff = g * (1.0 - rho_f / rho_p);
  const double v_t = static_cast<double>(terminal_velocity(g_eff));
  CHECK(v_t < static_cast<double>(terminal_velocity(g)));
  check_settling(g_eff, v_t);
}

TEST_CASE("terminal velocity: Stokes-drag transient equals the analytic solution for any dt") {
  // beta = 3 pi mu_f d gives m/beta = rho_p d^2/(18 mu_f) = tau_p exactly, so
  //   u_y(t) = u_inf + (u_y(0) - u_inf) exp(-t/tau_p),  u_inf = -g tau_p,
  // and the exponential update is exact for constant beta: the error is round-off only, at most
  // 8 eps of the velocity scale per step (tests/kernels), accumulated over the steps.
  FluidProps fluid;
  fluid.rho_f = rho_f;
  fluid.mu_f = mu_f;
  KickParams kp;
  kp.accel = {0.0, -g, 0.0};
  kp.rho_p = rho_p;
  const long double u_inf = -static_cast<long double>(g) * tau_p;
  const SingleThread one;
  for (double ratio : {1e-3, 0.1, 1.0, 10.0, 1e3, 1e6}) {
    CAPTURE(ratio);
    ParticleStore s = make_store(false);
    DoubleArray u0 = s.u[1];
    const double dt = ratio * tau_p;
    const long steps = std::max(20L, static_cast<long>(std::ceil(5.0 / ratio)));
    double worst = 0.0;
    for (long k = 1; k <= steps; ++k) {
      kick(s, drag::Stokes{}, integrate::Exponential{}, fluid, kp, dt);
      const long double decay = std::exp(-static_cast<long double>(k) * ratio);
      for (std::size_t i = 0; i < s.size(); ++i) {
        const double exact = static_cast<double>(u_inf + (u0[i] - u_inf) * decay);
        const double scale = std::abs(u0[i]) + std::abs(static_cast<double>(u_inf));
        worst = std::max(worst, std::abs(s.u[1][i] - exact) / (scale * static_cast<double>(k)));
      }
    }
    CHECK(worst <= 8 * eps);
  }
}
