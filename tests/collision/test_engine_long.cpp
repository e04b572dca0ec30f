// CollisionEngine over long runs and in degenerate situations: a cooling granular gas and a
// settling bed (2000 steps each) never lose a particle, never leave the box and never overlap
// beyond round-off; resting beds with e = 0.5 and e = 0 do not stall (TC model) and come to rest;
// touching pairs and e = 0 never loop; the event cap throws; the logs report what happened.
// The kicks (u += g dt/2 before and after each drift) are done here: no fluid.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>

#include "solver/particles/collision_engine.hpp"
#include "tests/collision/collision_fixtures.hpp"

using namespace sluice;
using sluice::test::SceneSpec;

namespace {

// Relative overlap allowed after a drift: contact positions carry round-off of a few ulps of the
// box size (box/d <= 100 here, so ~1e-14 relative to d); 1e-10 is far above that and far below
// any physical overlap an integration error would produce (>= 1e-6 for the speeds used).
constexpr double kOverlapTol = 1e-10;

double kinetic_energy(const ParticleStore& s, double rho) {
  double ke = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const double d = s.d[i], m = rho * std::numbers::pi / 6.0 * d * d * d;
    ke += 0.5 * m * norm2(s.velocity(i)) + 0.5 * (0.1 * m * d * d) * norm2(s.angular(i));  // I = m d^2 / 10
  }
  return ke;
}

// Independent O(N^2) check of overlaps and of the box (walls: centre inside, sphere within
// round-off of the wall; periodic: centre wrapped into [lo, hi)).
struct Audit {
  double overlap = 0.0, wall_excess = 0.0;
  bool wrapped = true;
};
Audit audit(const ParticleStore& s, const Domain& dom) {
  Audit a;
  for (std::size_t i = 0; i < s.size(); ++i) {
    const Vec3d x = s.position(i);
    for (int k = 0; k < 3; ++k) {
      if (dom.periodic(k)) {
        a.wrapped = a.wrapped && x[k] >= dom.lo[k] && x[k] < dom.hi[k];
      } else if (!(k == 2 && dom.planar)) {
        const double r = 0.5 * s.d[i];
        a.wall_excess = std::max({a.wall_excess, (dom.lo[k] + r - x[k]) / r, (x[k] + r - dom.hi[k]) / r});
      }
    }
    for (std::size_t j = i + 1; j < s.size(); ++j)
      a.overlap = std::max(a.overlap, 1.0 - norm(dom.separation(x, s.position(j))) / (0.5 * (s.d[i] + s.d[j])));
  }
  return a;
}

void check_all_present(const ParticleStore& s, std::size_t n) {
  REQUIRE(s.size() == n);
  std::vector<std::uint64_t> ids = s.id;
  std::sort(ids.begin(), ids.end());
  bool ok = true;
  for (std::size_t i = 0; i < n; ++i) ok = ok && ids[i] == i;
  CHECK(ok);
  bool finite = true;
  for (std::size_t i = 0; i < n; ++i)
    finite = finite && std::isfinite(norm2(s.position(i))) && std::isfinite(norm2(s.velocity(i)));
  CHECK(finite);
}

void kick(ParticleStore& s, const Vec3d& g, double h) {
  for (std::size_t i = 0; i < s.size(); ++i) s.set_velocity(i, s.velocity(i) + g * h);
}

struct BedResult {
  double ke_ratio;           // final KE / (N m g d)
  std::size_t max_events;    // largest number of events in one step
  std::size_t total_pp;
  double max_overlap;
  Audit last;
};

// A bed of 320 spheres falls under gravity in a closed box, e for particles and walls.
BedResult run_bed(double e, int steps, double tc) {
  SceneSpec sp;
  sp.cells = {4, 4, 5};
  sp.phi = 0.3;
  sp.axis = {AxisKind::walls, AxisKind::walls, AxisKind::walls};
  sp.v = 0.05;
  sp.seed = 31;
  test::Scene sc = test::fcc_scene(sp);
  sc.dom.hi.z *= 2.0;  // head room: the lattice fills the lower half and collapses into a bed
  sc.dom.wall = {e, 0.4};
  CollisionParams cp{{e, 0.4}};
  cp.tc = tc;
  CollisionEngine eng(sc.dom, cp);
  const Vec3d g{0, 0, -9.81};
  const double dt = 2e-4;
  BedResult r{};
  ParticleStore& s = sc.store;
  for (int step = 0; step < steps; ++step) {
    kick(s, g, 0.5 * dt);
    const DriftStats st = eng.drift(s, step * dt, dt);
    kick(s, g, 0.5 * dt);
    r.max_events = std::max(r.max_events, st.pp_collisions + st.wall_collisions);
    r.total_pp += st.pp_collisions;
    r.max_overlap = std::max(r.max_overlap, st.max_overlap);
    if (step % 500 == 0 || step == steps - 1) {
      const Audit a = audit(s, sc.dom);
      CHECK(a.overlap < kOverlapTol);
      CHECK(a.wall_excess < kOverlapTol);
      r.last = a;
    }
  }
  check_all_present(s, sc.store.size());
  const double m = cp.rho_p * std::numbers::pi / 6.0 * sp.d * sp.d * sp.d;
  r.ke_ratio = kinetic_energy(s, cp.rho_p) / (static_cast<double>(s.size()) * m * 9.81 * sp.d);
  MESSAGE("bed e=" << e << " tc=" << tc << ": KE/(N m g d)=" << r.ke_ratio << " max events/step=" << r.max_events
                   << " pp total=" << r.total_pp << " max overlap=" << r.max_overlap);
  return r;
}

}  // namespace

TEST_CASE("long run: cooling granular gas, periodic, e = 0.9, 2000 steps") {
  SceneSpec sp;
  sp.cells = {5, 5, 5};
  sp.phi = 0.2;
  sp.axis = {AxisKind::periodic, AxisKind::periodic, AxisKind::periodic};
  sp.seed = 41;
  test::Scene sc = test::fcc_scene(sp);
  CollisionParams cp{{0.9, 0.4}};
  CollisionEngine eng(sc.dom, cp);
  const double ke0 = kinetic_energy(sc.store, cp.rho_p);
  const double dt = 0.02 * sp.d / sp.v;
  std::size_t pp = 0;
  double worst = 0.0;
  for (int step = 0; step < 2000; ++step) {
    const DriftStats st = eng.drift(sc.store, step * dt, dt);
    pp += st.pp_collisions;
    worst = std::max(worst, st.max_overlap);
    if (step % 500 == 499) {
      const Audit a = audit(sc.store, sc.dom);
      CHECK(a.overlap < kOverlapTol);
      CHECK(a.wrapped);
      CHECK(a.overlap <= st.max_overlap);  // the engine's own measure is exact, not an estimate
    }
  }
  check_all_present(sc.store, 500);
  const double ke1 = kinetic_energy(sc.store, cp.rho_p);
  MESSAGE("gas: pp collisions " << pp << ", KE " << ke0 << " -> " << ke1 << ", max overlap " << worst);
  CHECK(pp > 5000);       // > 10 collisions per sphere (the gas cools, so collisions slow down)
  CHECK(worst < kOverlapTol);
  CHECK(ke1 < 0.5 * ke0);  // e = 0.9 with friction: the gas cools
}

TEST_CASE("long run: settling bed in a box, e = 0.5, 2000 steps, comes to rest") {
  const BedResult r = run_bed(0.5, 2000, 1e-5);
  CHECK(r.max_overlap < kOverlapTol);
  // Bounded work per step, far below the default cap (1000 per sphere): no collapse. In the bed the
  // TC-elastic collisions rattle across gaps of round-off size, so a few tens of events per sphere
  // per step are expected (the rate is one dissipative collision per tc per sphere).
  CHECK(r.max_events < 100 * 320);
  // At rest, the kicks leave velocities ~ g dt: KE/(N m g d) ~ g dt^2 / d = 4e-4. The bed starts
  // with ~ 5 (its height in d); 1e-2 means it has settled.
  CHECK(r.ke_ratio < 1e-2);
}

TEST_CASE("resting bed with e = 0 does not stall (TC model) and comes to rest") {
  const BedResult r = run_bed(0.0, 1500, 1e-5);
  CHECK(r.max_overlap < kOverlapTol);
  CHECK(r.max_events < 100 * 320);  // as above
  CHECK(r.ke_ratio < 1e-2);
}

TEST_CASE("touching pair with e = 0: one collision, then never again (dt_c = 0 does not loop)") {
  Domain dom;
  dom.axis = {AxisKind::periodic, AxisKind::periodic, AxisKind::periodic};
  ParticleStore s;
  // Exactly touching (|r| = sigma = 1e-3 is representable) and approaching.
  s.push_back(0, {0.25, 0.5, 0.5}, {1e-3, 0, 0}, 1e-3);
  s.push_back(1, {0.251, 0.5, 0.5}, {0, 0, 0}, 1e-3);
  CollisionEngine eng(dom, CollisionParams{{0.0, 0.0}});
  DriftStats st = eng.drift(s, 0.0, 1e-3);
  CHECK(st.pp_collisions == 1);
  CHECK(s.velocity(0).x == doctest::Approx(0.5e-3).epsilon(1e-12).scale(0));  // e = 0: common velocity
  CHECK(s.velocity(1).x == doctest::Approx(0.5e-3).epsilon(1e-12).scale(0));
  for (int k = 1; k < 100; ++k) {
    st = eng.drift(s, k * 1e-3, 1e-3);
    CHECK(st.pp_collisions == 0);
  }
  // Overlapping by round-off and approaching: collides at once, once.
  ParticleStore o;
  o.push_back(0, {0.25, 0.5, 0.5}, {1.0, 0.2, 0}, 1e-3);
  o.push_back(1, {0.25 + 1e-3 * (1 - 1e-15), 0.5, 0.5}, {-1.0, 0, 0}, 1e-3);
  st = eng.drift(o, 0.0, 1e-9);
  CHECK(st.pp_collisions == 1);
}

// Without TC this column collapses: floor and pair collisions with e = 0 halve the speed each
// time, and only underflow ends the sequence (~2000 events per step). With TC it stays at a few.
TEST_CASE("pair stacked on the floor under gravity, e = 0, TC: bounded events for 1000 steps") {
  Domain dom;
  dom.hi = {0.01, 0.01, 0.01};
  dom.axis = {AxisKind::periodic, AxisKind::periodic, AxisKind::walls};
  dom.wall = {0.0, 0.0};
  ParticleStore s;
  s.push_back(0, {0.005, 0.005, 0.5e-3}, {}, 1e-3);
  s.push_back(1, {0.005, 0.005, 1.5e-3}, {}, 1e-3);
  CollisionParams cp{{0.0, 0.0}};
  cp.tc = 1e-6;
  CollisionEngine eng(dom, cp);
  const Vec3d g{0, 0, -9.81};
  const double dt = 1e-4;
  std::size_t worst = 0;
  for (int k = 0; k < 1000; ++k) {
    kick(s, g, 0.5 * dt);
    const DriftStats st = eng.drift(s, k * dt, dt);
    kick(s, g, 0.5 * dt);
    worst = std::max(worst, st.pp_collisions + st.wall_collisions);
  }
  MESSAGE("stacked pair: max events per step " << worst);
  CHECK(worst <= 8);  // TC: one inelastic event per sphere, then a few elastic ones
  CHECK(s.position(0).z >= 0.5e-3 * (1 - kOverlapTol));
  CHECK(s.position(1).z - s.position(0).z >= 1e-3 * (1 - kOverlapTol));
  CHECK(std::abs(s.velocity(1).z) < 2 * 9.81 * dt);
}

TEST_CASE("event cap: a runaway throws a clear error and leaves the store untouched") {
  SceneSpec sp;
  sp.cells = {3, 3, 3};
  sp.phi = 0.4;
  test::Scene sc = test::fcc_scene(sp);
  CollisionParams cp;
  cp.max_events_per_step = 5;
  CollisionEngine eng(sc.dom, cp);
  const ParticleStore before = sc.store;
  CHECK_THROWS_AS(eng.drift(sc.store, 0.0, 0.5 * sp.d / sp.v), std::runtime_error);
  CHECK(test::bitwise_differences(before, sc.store) == 0);
}

TEST_CASE("friction without the omega field is refused") {
  Domain dom;
  ParticleStore s;  // no omega
  s.push_back(0, {0.5, 0.5, 0.5}, {}, 1e-3);
  CollisionEngine eng(dom, CollisionParams{{0.9, 0.4}});
  CHECK_THROWS_AS(eng.drift(s, 0.0, 1e-3), std::invalid_argument);
}

TEST_CASE("logs: wall impact record and per-particle pp counts") {
  Domain dom;
  dom.axis = {AxisKind::walls, AxisKind::periodic, AxisKind::periodic};
  dom.wall = {0.5, 0.0};
  ParticleStore s(FieldSet{true, false});
  // Sphere of radius 0.05 at x = 0.2 moving at (-1, 1, 0): touches the x = 0 wall after 0.15 s
  // at 45 degrees.
  s.push_back(7, {0.2, 0.5, 0.5}, {-1.0, 1.0, 0.0}, 0.1);
  CollisionEngine eng(dom, CollisionParams{{0.9, 0.0}});
  eng.enable_logs(true);
  const DriftStats st = eng.drift(s, 1.0, 0.3);
  REQUIRE(eng.wall_impacts().size() == 1);
  const WallImpact& w = eng.wall_impacts()[0];
  CHECK(st.wall_collisions == 1);
  CHECK(w.id == 7);
  CHECK(w.t == doctest::Approx(1.15).epsilon(1e-12));
  CHECK(w.x.x == doctest::Approx(0.05).epsilon(1e-12).scale(0));
  CHECK(w.vn == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(w.vt == doctest::Approx(1.0).epsilon(1e-12));
  CHECK(w.angle_deg == doctest::Approx(45.0).epsilon(1e-12));
  CHECK(w.wall == 0);
  CHECK(s.velocity(0).x == doctest::Approx(0.5).epsilon(1e-12).scale(0));  // e_w = 0.5, mu_w = 0

  SceneSpec sp;
  sp.cells = {4, 4, 4};
  sp.phi = 0.4;
  test::Scene sc = test::fcc_scene(sp);
  CollisionEngine e2(sc.dom, CollisionParams{});
  e2.enable_logs(true);
  const DriftStats s2 = e2.drift(sc.store, 0.0, 0.2 * sp.d / sp.v);
  std::size_t sum = 0;
  for (auto c : e2.pp_counts()) sum += c;
  CHECK(s2.pp_collisions > 0);
  CHECK(sum == 2 * s2.pp_collisions);
  CHECK(e2.wall_impacts().size() == s2.wall_collisions);
}
