// Haff's law for the homogeneous cooling state of a granular gas, through the scene built from a
// case file (build_scene) and the kick-drift-kick loop of solver/stepper.cpp with the collision
// engine.
//
//   T(t) = T0 / (1 + t/t0)^2,   t0 = 6 / ((1 - e^2) omega0),
//   omega0 = 4 sqrt(pi) n d^2 g0 sqrt(T0/m)   (Enskog collision frequency per particle),
//   g0 = (1 - phi/2) / (1 - phi)^3            (Carnahan-Starling contact value),
// with T/m = <|u - <u>|^2>/3 the granular temperature per unit mass. t0 is computed, not fitted.
// The derivation takes a Maxwellian velocity distribution: each collision then loses (1 - e^2) T
// on average and there are N omega / 2 collisions per unit time, so (3/2) N dT/dt = -(N omega/2)
// (1 - e^2) T. The homogeneous cooling state's non-Gaussian correction (Sonine a2 = -0.015 at
// e = 0.9, van Noije & Ernst 1998) changes the rate by 3 a2/16 = -0.3 %: negligible here.
// References: P. K. Haff, J. Fluid Mech. 134 (1983) 401-430; N. V. Brilliantov & T. Poeschel,
// Kinetic Theory of Granular Gases (OUP 2004), ch. 7.
// Set-up: 1000 frictionless spheres, d = 1 mm, e = 0.9, phi = 0.15, periodic cube (L = 15 d:
// below the size where clustering sets in over 2 t0 at this e), Maxwellian start with zero total
// momentum. The same gas at e = 1 must not cool (the control that makes the check able to fail:
// an engine that lost energy elsewhere would fail it).
// Units: SI.
#include <doctest/doctest.h>

#include <omp.h>

#include <cmath>
#include <numbers>
#include <random>
#include <sstream>
#include <string>

#include "kernels/drag/drag_law.hpp"
#include "kernels/integrate/exponential.hpp"
#include "solver/io/case_file.hpp"
#include "solver/particles/kick.hpp"
#include "solver/scene.hpp"

using namespace sluice;

namespace {

constexpr double d = 1e-3, phi = 0.15, sigma = 0.1;   // m, -, m/s per component
constexpr std::size_t n_part = 1000;

double temperature(const ParticleStore& s) {
  Vec3d mean{};
  for (std::size_t i = 0; i < s.size(); ++i) mean = mean + s.velocity(i);
  mean = mean * (1.0 / static_cast<double>(s.size()));
  double e = 0;
  for (std::size_t i = 0; i < s.size(); ++i) e += norm2(s.velocity(i) - mean);
  return e / (3.0 * static_cast<double>(s.size()));
}

Scene make_gas(double e, double dt) {
  const double side = std::cbrt(static_cast<double>(n_part) * std::numbers::pi * d * d * d / (6.0 * phi));
  std::ostringstream s;
  s.precision(17);
  s << "format = 1\nname = \"haff\"\n[run]\nt_end = 1.0\ndt = " << dt << "\nseed = 3\n[domain]\nlo = [0.0, 0.0, 0.0]\n"
    << "hi = [" << side << ", " << side << ", " << side << "]\nperiodic = [true, true, true]\n[particles]\n"
    << "density = 2650\n[particles.collisions]\ne = " << e << "\nmu = 0.0\n[[particles.init]]\nkind = \"random\"\n"
    << "count = " << n_part << "\ndiameter = " << d << "\nrandom_speed = 0.1\n";
  Scene sc = build_scene(read_case_string(s.str(), "haff.toml"));
  // Maxwellian, zero total momentum, T/m = sigma^2 exactly.
  std::mt19937_64 rng(5);
  std::normal_distribution<double> gauss(0.0, sigma);
  ParticleStore& p = sc.particles;
  Vec3d mean{};
  for (std::size_t i = 0; i < p.size(); ++i) {
    p.set_velocity(i, {gauss(rng), gauss(rng), gauss(rng)});
    mean = mean + p.velocity(i);
  }
  mean = mean * (1.0 / static_cast<double>(p.size()));
  for (std::size_t i = 0; i < p.size(); ++i) p.set_velocity(i, p.velocity(i) - mean);
  const double f = sigma / std::sqrt(temperature(p));
  for (std::size_t i = 0; i < p.size(); ++i) p.set_velocity(i, p.velocity(i) * f);
  return sc;
}

/// The stepper's kick-drift-kick (no forces here, so the kicks do nothing but keep the loop honest).
void advance(Scene& sc, double& t, double dt, int steps) {
  for (int k = 0; k < steps; ++k) {
    kick(sc.particles, drag::NoDrag{}, integrate::Exponential{}, sc.fluid, sc.kick, 0.5 * dt);
    sc.collisions->drift(sc.particles, t, dt);
    kick(sc.particles, drag::NoDrag{}, integrate::Exponential{}, sc.fluid, sc.kick, 0.5 * dt);
    t += dt;
  }
}

double haff_t0(double e) {
  const double n = 6.0 * phi / (std::numbers::pi * d * d * d);
  const double g0 = (1.0 - 0.5 * phi) / std::pow(1.0 - phi, 3);
  const double omega0 = 4.0 * std::sqrt(std::numbers::pi) * n * d * d * g0 * sigma;
  return 6.0 / ((1.0 - e * e) * omega0);
}

}  // namespace

TEST_CASE("physics: a granular gas (e = 0.9, phi = 0.15) cools by Haff's law with the Enskog t0") {
  omp_set_num_threads(1);
  const double e = 0.9, t0 = haff_t0(e);   // 0.103 s: 32 collisions per particle per t0
  const double dt = t0 / 16;
  Scene sc = make_gas(e, dt);
  const double T0 = temperature(sc.particles);
  double t = 0;
  for (int k = 1; k <= 8; ++k) {   // samples every t0/4 up to 2 t0 (T falls to T0/9)
    advance(sc, t, dt, 4);
    const double haff = T0 / std::pow(1.0 + t / t0, 2);
    const double rel = temperature(sc.particles) / haff - 1.0;
    MESSAGE("t/t0 = " << t / t0 << ": T/T_haff - 1 = " << rel);
    // Measured (bench_accuracy collisions, N = 250 ... 4000, up to 3 t0): |T/T_haff - 1| <= 5 %,
    // the simulation cooling 2-4 % slower than the Enskog t0 predicts (statistics of 1000
    // particles and the Enskog closure). 10 % is twice that; a wrong restitution (e = 0.8 instead
    // of 0.9: t0 halves) would be off by more than 40 % at 2 t0.
    CHECK(std::abs(rel) < 0.10);
  }
}

TEST_CASE("physics: the same gas with e = 1 keeps its temperature (Haff's control)") {
  omp_set_num_threads(1);
  const double dt = haff_t0(0.9) / 16;
  Scene sc = make_gas(1.0, dt);
  const double T0 = temperature(sc.particles);
  double t = 0;
  advance(sc, t, dt, 16);
  // Elastic frictionless collisions conserve kinetic energy to round-off per collision (~1e-16
  // relative, about 1e4 collisions here); 1e-10 is far above that and far below any cooling.
  CHECK(std::abs(temperature(sc.particles) / T0 - 1.0) < 1e-10);
}
