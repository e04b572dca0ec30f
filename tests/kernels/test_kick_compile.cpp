// The kick sweep: scalar and SIMD paths agree, and NoDrag is a plain kick.
#include <doctest/doctest.h>

#include <random>

#include "kernels/drag/di_felice.hpp"
#include "kernels/integrate/exponential.hpp"
#include "solver/particles/kick.hpp"

using namespace sluice;

TEST_CASE("kick: SIMD body and scalar tail give the same update as a scalar loop") {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  ParticleStore s;
  const std::size_t n = 37;  // not a multiple of any batch width: exercises the tail
  for (std::size_t i = 0; i < n; ++i)
    s.push_back(i, {0, 0, 0}, {uni(rng), uni(rng), uni(rng)}, 4e-4 * (1.0 + 0.5 * uni(rng)));
  ParticleStore ref = s;
  FluidProps fluid;
  fluid.u_f = {0.3, 0.0, -0.1};
  KickParams kp;
  const double h = 1e-3;
  kick(s, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, h);
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3d v = ref.velocity(i);
    const Vec3d sl = fluid.u_f - v;
    const double beta = drag::DiFelice{}.beta(norm(sl), 1.0, fluid.rho_f, fluid.mu_f, ref.d[i]);
    const double m = kp.rho_p * std::numbers::pi * std::pow(ref.d[i], 3) / 6.0;
    for (int k = 0; k < 3; ++k) {
      const double expect = integrate::exponential_update(v[k], fluid.u_f[k], kp.accel[k], beta / m, h);
      // SIMD transcendental functions (xsimd pow/exp/log10) differ from libm by a few ulp.
      CHECK(s.u[k][i] == doctest::Approx(expect).epsilon(1e-13).scale(0));
    }
  }
}

TEST_CASE("kick: NoDrag adds a h exactly") {
  ParticleStore s;
  s.push_back(1, {0, 0, 0}, {1.0, 2.0, 3.0}, 1e-3);
  KickParams kp;
  kp.accel = {0.0, -9.81, 0.0};
  kick(s, drag::NoDrag{}, integrate::Exponential{}, FluidProps{}, kp, 0.5);
  CHECK(s.u[0][0] == 1.0);
  CHECK(s.u[1][0] == 2.0 - 9.81 * 0.5);
  CHECK(s.u[2][0] == 3.0);
}
