// High speed: particles that cross several diameters, cells and even the whole box in one step.
//
// The drift is exact free flight (no forces act inside it), so a step of any length must give the
// exact hard-sphere trajectory: a sphere aimed at a wall bounces off it (never tunnels), with
// |v| = e_w |v_0| after each bounce; two spheres aimed at each other collide even if each would pass
// the other's whole diameter in the step; a gas at speeds of five diameters per step conserves
// energy (e = 1) and momentum and never overlaps; and a coupled scene whose particles cross five
// fluid cells per step stays finite and conserves the exchanged momentum.
// The reference trajectories below are the 1D bounce sequence, computed in closed form per flight
// segment (not by the solver's code).
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "tests/stability/stability_support.hpp"

using namespace sluice;
using namespace sluice::stability;

namespace {

// One sphere (d = 1 mm) at the centre of a 10 mm box, no gravity, no fluid, aimed head-on at the
// x_hi wall at 100 m/s (or with `velocity`), with the given steps, wall and collisions.
std::string wall_case(double t_end, double dt, const std::string& ew, const std::string& muw, const std::string& coll,
                      const std::string& velocity = "[100.0, 0.0, 0.0]") {
  return sphere_case({.t_end = num(t_end),
                      .dt = num(dt),
                      .wall_e = ew,
                      .wall_mu = muw,
                      .collisions = coll,
                      .position = "[0.005, 0.005, 0.005]",
                      .velocity = velocity});
}

/// Exact 1D flight with bounces between the centre limits a and b (restitution e per bounce)
/// over time t; returns {x, u, bounces}.
struct Flight {
  double x, u;
  int bounces;
};
Flight bounce_1d(double x, double u, double a, double b, double e, double t) {
  int n = 0;
  while (t > 0.0) {
    const double t_hit = u > 0.0 ? (b - x) / u : (a - x) / u;
    if (t_hit >= t) return {x + u * t, u, n};
    x = u > 0.0 ? b : a;
    t -= t_hit;
    u = -e * u;
    ++n;
  }
  return {x, u, n};
}

}  // namespace

TEST_CASE("stability: a sphere at 100 m/s aimed head-on at a wall bounces off it, never tunnels") {
  // dt = 1e-4 s: 10 mm of flight per step, one bounce. dt = 1e-3 s: 100 mm per step, ten box
  // lengths: several bounces in one step. Free flight (collisions off) and the collision engine.
  for (const double dt : {1e-4, 1e-3})
    for (const double ew : {1.0, 0.9, 0.0})
      for (const std::string coll : {"", "[particles.collisions]\ne = 0.9"})
        for (const std::string muw : {"0.0", "0.4"}) {
          CAPTURE(dt);
          CAPTURE(ew);
          CAPTURE(coll);
          CAPTURE(muw);
          Scene s = scene_of(wall_case(dt, dt, num(ew), muw, coll));
          const RunSummary sum = run_scene(s, RunOptions{});
          REQUIRE(all_finite(s.particles));
          REQUIRE(all_inside(s.particles, s.domain));
          const Flight ref = bounce_1d(0.005, 100.0, 0.0005, 0.0095, ew, dt);
          const double x = s.particles.x[0][0], u = s.particles.u[0][0];
          MESSAGE("dt " << dt << " e_w " << ew << std::string(coll.empty() ? " free flight" : " engine") << " mu_w " << muw
                        << ": x " << x << " (exact " << ref.x << "), u " << u << " (exact " << ref.u << "), bounces "
                        << sum.wall_collisions << " (exact " << ref.bounces << ")");
          CHECK(sum.wall_collisions == static_cast<std::size_t>(ref.bounces));
          // The velocity after k bounces is exactly (-e_w)^k 100 m/s: each bounce multiplies the
          // normal velocity by -e_w, one rounding each: 1e-13 relative leaves margin.
          CHECK(u == doctest::Approx(ref.u).epsilon(1e-13));
          // Position: a sum of k + 1 flight segments of 1e-2 m, each rounded: 1e-12 m is a few
          // hundred ulps of the box size. (With e_w = 0 the sphere stops on the wall.)
          CHECK(std::abs(x - ref.x) < 1e-12);
          // Head-on: nothing tangential, no spin, y and z untouched.
          CHECK(s.particles.u[1][0] == 0.0);
          CHECK(s.particles.u[2][0] == 0.0);
          CHECK(s.particles.x[1][0] == 0.005);
        }
}

TEST_CASE("stability: an oblique sphere at 100 m/s with wall friction stays in the box for 100 steps") {
  // Aimed at a corner (the three walls in turn), e_w = 0.9, mu_w = 0.4, steps of 10 box lengths.
  Scene s = scene_of(wall_case(0.1, 1e-3, "0.9", "0.4", "", "[100.0, 37.0, -61.0]"));
  const double e0 = kinetic_energy(s.particles, 2650.0);
  const RunSummary sum = run_scene(s, RunOptions{});
  REQUIRE(all_finite(s.particles));
  CHECK(all_inside(s.particles, s.domain));
  const double e1 = kinetic_energy(s.particles, 2650.0);
  MESSAGE("wall bounces " << sum.wall_collisions << ", kinetic energy " << e0 << " -> " << e1 << " J");
  CHECK(sum.wall_collisions > 0);
  // Dissipative walls: the energy (translation + rotation) never grows.
  CHECK(e1 < e0);
}

TEST_CASE("stability: two spheres at 100 m/s head-on collide although each would pass the other in one step") {
  // d = 1 mm, centres 6 mm apart, closing at 200 m/s; dt = 1e-4 s: each would fly 10 mm. They meet
  // after 25 us at x = 14.5 and 15.5 mm and separate at e * 100 m/s each for the remaining 75 us.
  const std::string text = R"(
format = 1
[run]
t_end = 1.0e-4
dt = 1.0e-4
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.03, 0.01, 0.01]
[particles]
density = 2650.0
[particles.collisions]
e = {E}
[[particles.init]]
kind = "list"
positions = [[0.012, 0.005, 0.005], [0.018, 0.005, 0.005]]
velocities = [[100.0, 0.0, 0.0], [-100.0, 0.0, 0.0]]
diameters = 1.0e-3
)";
  for (const double e : {1.0, 0.5, 0.0}) {
    CAPTURE(e);
    Scene s = scene_of(fill(text, {{"E", num(e)}}));
    const RunSummary sum = run_scene(s, RunOptions{});
    REQUIRE(all_finite(s.particles));
    CHECK(sum.pp_collisions == 1);
    CHECK(sum.wall_collisions == 0);
    // Velocities: -e 100 and +e 100 m/s (the operator's 1 + e factor on 200 m/s, rounded once).
    CHECK(s.particles.u[0][0] == doctest::Approx(-100.0 * e).epsilon(1e-14));
    CHECK(s.particles.u[0][1] == doctest::Approx(100.0 * e).epsilon(1e-14));
    // Positions after the 75 us of separation; a few ulps of 3e-2 m.
    CHECK(std::abs(s.particles.x[0][0] - (0.0145 - 100.0 * e * 7.5e-5)) < 1e-15);
    CHECK(std::abs(s.particles.x[0][1] - (0.0155 + 100.0 * e * 7.5e-5)) < 1e-15);
    CHECK(max_overlap(s.particles, s.domain) < 1e-12);
  }
}

namespace {

// A periodic gas of 500 spheres (d = 1 mm, phi = 0.2), e = 1, mu = 0, no gravity.
std::string gas(double t_end, double dt) {
  return gas_case({.t_end = num(t_end), .dt = num(dt), .edge = "0.01378", .count = "500", .speed = "10.0", .seed = "7"});
}

}  // namespace

TEST_CASE("stability: a gas at five diameters per step conserves energy and momentum and never overlaps") {
  // Speed 10 m/s; dt = 5e-4 s: each sphere flies 5 mm = 5 diameters per step, past several cells of
  // the engine's cell list and Verlet list, and meets its neighbours several times per step.
  Scene s = scene_of(gas(2e-3, 5e-4));
  const double e0 = kinetic_energy(s.particles, 2650.0);
  const Vec3d p0 = momentum(s.particles, 2650.0);
  const double p_scale = mass_of(1e-3, 2650.0) * 10.0 * 500.0;
  const RunSummary sum = run_scene(s, RunOptions{});
  REQUIRE(all_finite(s.particles));
  CHECK(all_inside(s.particles, s.domain));
  const double e1 = kinetic_energy(s.particles, 2650.0);
  const Vec3d p1 = momentum(s.particles, 2650.0);
  const double ov = max_overlap(s.particles, s.domain);
  const double drift = std::abs(e1 - e0) / e0;
  MESSAGE("pp collisions " << sum.pp_collisions << " (" << 2.0 * sum.pp_collisions / 500.0 << " per sphere), energy drift "
                           << drift << ", momentum drift " << norm(p1 - p0) / p_scale << ", overlap " << ov);
  CHECK(sum.pp_collisions > 1000);
  // Elastic frictionless collisions conserve the energy to round-off each: a few ulps per
  // collision, accumulated as a random walk at worst linearly: 1e-16 times the number of events.
  CHECK(drift < 1e-16 * static_cast<double>(sum.pp_collisions) + 1e-15);
  // Momentum: each collision's exchange cancels to round-off of the momenta involved.
  CHECK(norm(p1 - p0) / p_scale < 1e-16 * static_cast<double>(sum.pp_collisions) + 1e-15);
  // The engine's round-off floor is 1e-9 d_min (collision_engine.hpp).
  CHECK(ov < 1e-9);
  CHECK(sum.max_overlap < 1e-9);
}

TEST_CASE("stability: the event sequence does not depend on the step length (free flight is exact)") {
  // The same gas over 0.2 ms, in one step and in 20 steps: with no forces the drift is exact, so
  // both runs produce the same collisions, and the same positions up to round-off. Over 0.2 ms a
  // sphere meets about one neighbour, too few collisions for chaos to amplify round-off (the
  // separation grows by ~ d / gap ~ 10 per collision).
  Scene a = scene_of(gas(2e-4, 2e-4));
  Scene b = scene_of(gas(2e-4, 1e-5));
  const RunSummary sa = run_scene(a, RunOptions{});
  const RunSummary sb = run_scene(b, RunOptions{});
  double dx = 0.0;
  for (std::size_t i = 0; i < a.particles.size(); ++i) {
    Vec3d r = a.particles.position(i) - b.particles.position(i);
    for (int k = 0; k < 3; ++k) r[k] -= 0.01378 * std::round(r[k] / 0.01378);
    dx = std::max(dx, norm(r));
  }
  MESSAGE("collisions " << sa.pp_collisions << " (1 step) vs " << sb.pp_collisions << " (20 steps), max position difference "
                        << dx << " m");
  CHECK(sa.pp_collisions == sb.pp_collisions);
  // Round-off of positions ~1e-17 m amplified by ~10 per collision over a few collisions: 1e-12 m
  // (1e-9 of a diameter) bounds it.
  CHECK(dx < 1e-12);
}

TEST_CASE("stability: coupled particles crossing five fluid cells per step stay finite and conserve the exchange") {
  // 0.4 mm sand at 50 m/s in still water, 1 mm cells, dt = 1e-4 s: 5 mm = 5 cells per step; the
  // grains bounce between the walls of a closed 10 x 10 mm box (e_w = 0.9) and slow down by drag
  // (tau_p = 23 ms at Re_p 0 but ~0.1 ms at Re_p = 2e4).
  const std::string text = R"(
format = 1
[run]
t_end = 5.0e-3
dt = 1.0e-4
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.01, 4.0e-4]
planar = true
[domain.wall]
e = 0.9
[fluid]
density = 1000.0
viscosity = 1.0e-3
[fluid.grid.x]
n = 10
[fluid.grid.y]
n = 10
[fluid.solver]
max_outer = 30
[particles]
density = 2650.0
drag = "di_felice"
[coupling]
mode = "two_way"
[[particles.init]]
kind = "random"
count = 20
diameter = 4.0e-4
random_speed = 50.0
)";
  Scene s = scene_of(text);
  const double e0 = kinetic_energy(s.particles, 2650.0);
  const RunSummary sum = run_scene(s, RunOptions{});
  REQUIRE(all_finite(s.particles));
  CHECK(all_inside(s.particles, s.domain));
  const auto& f = s.fluid_solver->fields();
  double umax = 0.0;
  bool finite = true;
  for (int d = 0; d < 2; ++d)
    for (double v : f.u[d]) {
      finite = finite && std::isfinite(v);
      umax = std::max(umax, std::abs(v));
    }
  const double e1 = kinetic_energy(s.particles, 2650.0);
  MESSAGE("wall bounces " << sum.wall_collisions << ", particle energy " << e0 << " -> " << e1 << " J, max fluid speed "
                          << umax << " m/s, exchange mismatch " << sum.coupling->max_exchange_mismatch
                          << ", unconverged fluid steps " << sum.fluid->unconverged_steps);
  CHECK(finite);
  CHECK(sum.wall_collisions > 20);
  // Drag and inelastic walls only take energy away.
  CHECK(e1 < e0);
  // The fluid is stirred by the grains but cannot outrun them (bounded by their initial speed).
  CHECK(umax < 50.0);
  CHECK(sum.coupling->max_exchange_mismatch < 1e-12);
}
