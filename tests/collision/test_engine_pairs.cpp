// CollisionEngine's two-member path (collision_engine.cpp, process_cluster): a cluster of exactly
// two particles in a domain without walls queues its one pair event directly, without the member
// search and predict_all. The scene makes every cluster such a pair: 256 isolated pairs on a
// coarse lattice (8 d apart), in each a sphere at rest struck by one at 1 m/s (along +x or -x) with a small offset
// (friction spins them up), the gaps spread so that the impacts fall all over the sub-intervals.
// With skin_margin 1 the struck sphere's bound (h v_f, v_f = rms speed = 0.71 m/s) breaks when
// it is struck in the first quarter of a sub-interval (it leaves at 0.95 m/s): those pairs are
// restored to t_k and redone through the same path (restore of touched members); the others
// pass the bound check; after the impact the two stay an edge for the next sub-interval with the
// "just collided with each other" rule (no event). Against the serial EventReference and across
// thread counts, bitwise (tolerance zero: same dynamics, same total event order, same sync
// times; see test_engine_vs_reference.cpp), and against the same scene with walls on x far from
// every sphere, where the engine takes the general path for every cluster: same bits again.
#include <doctest/doctest.h>

#include <cstddef>

#include "tests/collision/engine_runs.hpp"

using namespace sluice;

namespace {

constexpr double kD = 1e-3;    // diameter [m]
constexpr double kCell = 8.0 * kD;  // lattice pitch: a struck sphere travels < 2 d in the run
constexpr int kNx = 8, kNy = 8, kNz = 4;

test::Scene pair_scene(AxisKind x_axis) {
  test::Scene sc;
  sc.store = ParticleStore(FieldSet{true, false});
  sc.dom.axis = {x_axis, AxisKind::periodic, AxisKind::periodic};
  sc.dom.lo = {0.0, 0.0, 0.0};
  sc.dom.hi = {kNx * kCell, kNy * kCell, kNz * kCell};
  sc.dom.wall = {0.8, 0.3};
  std::uint64_t id = 0;
  int k = 0;
  for (int iz = 0; iz < kNz; ++iz)
    for (int iy = 0; iy < kNy; ++iy)
      for (int ix = 0; ix < kNx; ++ix, ++k) {
        const Vec3d c{(ix + 0.5) * kCell, (iy + 0.5) * kCell, (iz + 0.5) * kCell};
        // Gap 0.02 d ... 0.97 d (the run's 2 drifts of 0.5 d at 1 m/s: every pair meets in the
        // first drift), offsets up to 0.1 d across the line of flight.
        const double gap = kD * (0.02 + 0.95 * ((k * 37) % 256) / 256.0);
        const double off = kD * 0.1 * (((k * 11) % 9) - 4) / 4.0;
        // Strikers alternate between +x and -x: the mean velocity, the engine's frame along the
        // periodic axes, is then exactly zero, as with the walls on x (the bounds, and with them
        // which ones break, are the same in both scenes).
        const double dir = (k % 2 == 0) ? 1.0 : -1.0;
        sc.store.push_back(id++, c, Vec3d{}, kD, Vec3d{});
        sc.store.push_back(id++, c + Vec3d{-dir * (kD + gap), off, 0.5 * off}, Vec3d{dir, 0.0, 0.0}, kD, Vec3d{});
      }
  return sc;
}

CollisionParams pair_params() {
  CollisionParams cp{{0.9, 0.4}};
  cp.skin_margin = 1.0;           // no room for speed-ups: struck spheres break their bounds
  cp.parallel_min_particles = 0;  // the parallel code paths at this size (256 clusters >= 64)
  cp.skin_fraction_phi = 0.0;     // K from skin_fraction itself (not the dilute rule): the K = 4 below
  return cp;
}

}  // namespace

TEST_CASE("engine, two-member clusters without walls: isolated pairs, broken bounds, vs reference, 1 and 2 threads") {
  const test::Scene sc = pair_scene(AxisKind::periodic);
  const std::size_t pairs = sc.store.size() / 2;
  const double dt = 0.5 * kD / 1.0;  // K = 4 sub-intervals (skin_fraction rule)
  const int steps = 2;
  const test::Compared c = test::run_compared(sc, pair_params(), dt, steps);
  MESSAGE("pairs=" << pairs << " pp=" << c.one.st.pp_collisions << " restarts=" << c.one.st.restarts
                   << " rounds=" << c.one.st.rounds);
  CHECK(c.one.st.pp_collisions == pairs);  // each pair meets once and recedes
  CHECK(c.one.st.rounds >= 4 * static_cast<std::size_t>(steps));
  CHECK(c.one.st.restarts > 10);           // broken bounds in two-member clusters, redone
  CHECK(c.one.st.restarts < pairs);        // and bounds that held
  test::check_runs_agree(c);

  // The general path (walls on x, far from every sphere: every cluster takes it) gives the same bits.
  const test::Scene sw = pair_scene(AxisKind::walls);
  const test::EngineRun w = test::run_engine(sw, pair_params(), dt, steps, 1);
  CHECK(w.st.wall_collisions == 0);
  CHECK(w.st.pp_collisions == c.one.st.pp_collisions);
  CHECK(w.st.restarts == c.one.st.restarts);
  CHECK(test::bitwise_differences(w.store, c.one.store) == 0);
  const test::EngineRun w2 = test::run_engine(sw, pair_params(), dt, steps, 2);
  CHECK(test::bitwise_differences(w2.store, w.store) == 0);
}
