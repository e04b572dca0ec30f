// Free flight (collisions off): straight lines, exact wall bounces, periodic wrap, and no particle
// ever leaves the box, even when it crosses the domain many times in one step.
#include <doctest/doctest.h>

#include <cmath>
#include <random>

#include "solver/particles/free_flight.hpp"

using namespace sluice;

namespace {
Domain box(double e, double mu = 0.0) {
  Domain d;
  d.lo = {0.0, 0.0, 0.0};
  d.hi = {0.01, 0.01, 0.01};
  d.wall = {e, mu};
  return d;
}

void check_inside(const ParticleStore& s, const Domain& d) {
  for (std::size_t i = 0; i < s.size(); ++i)
    for (int k = 0; k < 3; ++k) {
      const double r = 0.5 * s.d[i];
      const double x = s.x[static_cast<std::size_t>(k)][i];
      if (d.periodic(k)) {
        CHECK(x >= d.lo[k]);
        CHECK(x < d.hi[k]);
      } else {
        CHECK(x - r >= d.lo[k]);
        CHECK(x + r <= d.hi[k]);
      }
    }
}
}  // namespace

TEST_CASE("free flight: a particle at 100 m/s head-on into a wall bounces back at e times the speed") {
  const Domain d = box(0.5);
  ParticleStore s;
  const double r = 5e-4;
  // 1 mm from the right wall (gap 0.5 mm), flying right at 100 m/s; step 1e-5 s = 1 mm of flight.
  s.push_back(0, {0.009, 0.005, 0.005}, {100.0, 0.0, 0.0}, 2 * r);
  const FreeFlightStats st = free_flight(s, d, 1e-5);
  CHECK(st.wall_collisions == 1);
  CHECK(s.u[0][0] == doctest::Approx(-50.0).epsilon(1e-14));
  // Contact after 5e-6 s at x = hi - r; then 5e-6 s back at 50 m/s: 0.25 mm.
  // Tolerance: a few ulp of the 1e-2 m coordinates.
  CHECK(s.x[0][0] == doctest::Approx(0.01 - r - 50.0 * 5e-6).epsilon(1e-12).scale(0));
  CHECK(s.u[1][0] == 0.0);
  check_inside(s, d);
}

TEST_CASE("free flight: fast particles crossing the box many times per step never leave it") {
  const Domain d = box(1.0);
  ParticleStore s;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> uni(0.0, 1.0);
  const double dm = 1e-3;
  for (int i = 0; i < 500; ++i) {
    const Vec3d x{0.0005 + 0.009 * uni(rng), 0.0005 + 0.009 * uni(rng), 0.0005 + 0.009 * uni(rng)};
    // Up to 300 m/s: 3 mm per 1e-5 s step... and 3 m per 1e-2 s step, i.e. ~330 crossings.
    const Vec3d v{300.0 * (2 * uni(rng) - 1), 300.0 * (2 * uni(rng) - 1), 300.0 * (2 * uni(rng) - 1)};
    s.push_back(static_cast<std::uint64_t>(i), x, v, dm);
  }
  std::vector<double> speed0(s.size());
  for (std::size_t i = 0; i < s.size(); ++i) speed0[i] = norm(s.velocity(i));
  std::size_t hits = 0;
  for (int step = 0; step < 20; ++step) {
    hits += free_flight(s, d, 1e-2).wall_collisions;
    check_inside(s, d);
  }
  CHECK(hits > 100000);  // the particles really did cross the box many times per step
  // Elastic smooth walls flip velocity components only: speeds are kept to round-off.
  for (std::size_t i = 0; i < s.size(); ++i) CHECK(norm(s.velocity(i)) == doctest::Approx(speed0[i]).epsilon(1e-13));
}

TEST_CASE("free flight: periodic axes wrap, even over many box lengths") {
  Domain d = box(1.0);
  d.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::periodic};
  ParticleStore s;
  s.push_back(0, {0.002, 0.005, 0.009}, {1.234, 0.0, -0.75}, 1e-3);
  free_flight(s, d, 1.0);  // 123.4 box lengths in x, 75 in z
  // Tolerance: the wrap subtracts ~100 box lengths, losing ~2 digits of the 1e-16 relative ulp.
  CHECK(s.x[0][0] == doctest::Approx(std::fmod(0.002 + 1.234, 0.01)).epsilon(1e-9).scale(0));
  CHECK(s.x[2][0] == doctest::Approx(0.009 - 0.75 + 75 * 0.01).epsilon(1e-9).scale(0));
  check_inside(s, d);
}

TEST_CASE("free flight: wall friction spins a sliding sphere (rotation stored only with friction)") {
  const Domain d = box(0.8, 0.4);
  ParticleStore s(FieldSet{true, false});
  const double r = 5e-4;
  s.push_back(0, {0.005, r + 1e-4, 0.005}, {1.0, -1.0, 0.0}, 2 * r);
  CHECK(free_flight(s, d, 1e-3).wall_collisions == 1);
  CHECK(s.u[1][0] == doctest::Approx(0.8).scale(0));
  // Tangential slip is reduced and the sphere spins about -z (rolling to +x on the floor).
  CHECK(s.u[0][0] < 1.0);
  CHECK(s.omega[2][0] < 0.0);
  check_inside(s, d);
}

TEST_CASE("free flight: a planar scene stays in its plane") {
  Domain d = box(0.9, 0.3);
  d.planar = true;
  ParticleStore s(FieldSet{true, false});
  s.push_back(0, {0.005, 0.005, 0.005}, {3.0, -7.0, 0.0}, 1e-3);
  for (int i = 0; i < 10; ++i) free_flight(s, d, 1e-2);
  CHECK(s.x[2][0] == 0.005);
  CHECK(s.u[2][0] == 0.0);
  CHECK(s.omega[0][0] == 0.0);
  CHECK(s.omega[1][0] == 0.0);
}
