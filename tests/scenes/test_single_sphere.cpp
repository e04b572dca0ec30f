// Single sphere settling (cases/single_sphere_settling): the grain reaches the terminal velocity
// at which the Di Felice drag balances the buoyant weight, m g (1 - rho_f/rho_p) = beta(v) v.
#include <doctest/doctest.h>

#include <cmath>
#include <numbers>

#include "solver/io/case_file.hpp"
#include "solver/scene.hpp"
#include "solver/stepper.hpp"

using namespace sluice;

TEST_CASE("single sphere settling: terminal velocity of the Di Felice force balance") {
  CaseParams p = read_case_file(std::string(SLUICE_SOURCE_DIR) + "/cases/single_sphere_settling/case.toml");
  Scene s = build_scene(p);
  REQUIRE(s.particles.size() == 1);
  CHECK(!s.has_collision_engine());
  const double d = s.particles.d[0], rho_p = p.particles.density, rho_f = p.fluid->density, mu = p.fluid->viscosity;
  const double m = rho_p * std::numbers::pi * d * d * d / 6.0;
  const double weight = m * 9.81 * (1.0 - rho_f / rho_p);
  // Bisection on the force balance with the kernel itself (monotone in v).
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 200; ++i) {
    const double v = 0.5 * (lo + hi);
    (drag::DiFelice{}.beta(v, 1.0, rho_f, mu, d) * v < weight ? lo : hi) = v;
  }
  const double v_t = 0.5 * (lo + hi);
  // Independent value (Dallavalle C_d0 = (0.63 + 4.8/sqrt(Re))^2 force balance, mu = 1e-3 Pa s, evaluated
  // outside the kernel): 0.05674 m/s, Re_p 22.7. The case README's "about 5.3 cm/s, Re_p about 21" is 7 % low.
  CHECK(v_t == doctest::Approx(0.05674).epsilon(1e-4).scale(0));  // 1e-4: the literal's 4-digit rounding (<= 9e-5)
  const RunSummary sum = run_scene(s, RunOptions{});
  CHECK(sum.steps == 300);
  // After 0.3 s (many response times) the approach to v_t is complete to far below 1e-6; the
  // exponential update frozen at each half step converges to the exact fixed point beta(v) v = W.
  CHECK(-s.particles.u[1][0] == doctest::Approx(v_t).epsilon(1e-6).scale(0));
  CHECK(s.particles.u[0][0] == 0.0);
  CHECK(s.particles.x[1][0] > 0.0);  // still falling, never reached the floor
}
