// CollisionEngine's local restarts with the new-edge search of the violators (collision_engine.hpp:
// every violator's new edges from the list's cell grid around x_p(t_k), pre-selected by the
// grid's packed build positions, and against the hot particles): a dense gas with a few very fast
// spheres and a displacement-bound margin of 1 (no room for speed-ups), so that many
// clusters break their bounds, some of them at hot particles, while the Verlet list is kept
// across drifts. Against the serial EventReference and across thread counts, bitwise (tolerance
// zero: same dynamics, same total event order; see test_engine_vs_reference.cpp).
// The test also asserts that the case it is about happened: many local restarts, hot violators,
// and fewer list builds than drifts. (Checked when written: with the grid scan of the new-edge
// search switched off, this test fails and every other engine test still passes.)
#include <doctest/doctest.h>

#include <vector>

#include "tests/collision/engine_runs.hpp"

using namespace sluice;
using sluice::test::SceneSpec;

TEST_CASE("engine, local restarts with hot violators: polydisperse gas, walls on y, margin 1, vs reference, 1 and 2 threads") {
  SceneSpec sp;
  sp.cells = {6, 6, 6};  // 864 spheres
  sp.phi = 0.45;
  sp.poly = true;
  sp.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::periodic};
  sp.seed = 21;
  test::Scene sc = test::fcc_scene(sp);
  sc.dom.wall = {0.8, 0.3};
  // Eight spheres 20 times faster than the rest: they pass half the Verlet skin within a drift or
  // two (hot), and they break the bounds of the slow spheres they strike.
  for (std::size_t i = 0; i < sc.store.size(); i += sc.store.size() / 8)
    sc.store.set_velocity(i, sc.store.velocity(i) * 20.0);
  CollisionParams cp{{0.9, 0.4}};
  cp.skin_margin = 1.0;
  cp.parallel_min_particles = 0;  // the parallel code paths at this size
  const double dt = 2e-5;
  const int steps = 16;
  const test::Compared c = test::run_compared(sc, cp, dt, steps);
  const test::EngineRun& one = c.one;
  MESSAGE("N=" << sc.store.size() << " pp=" << one.st.pp_collisions << " wall=" << one.st.wall_collisions
                << " restarts=" << one.st.restarts << " hot violators=" << one.prof.hot_violators
                << " global restarts=" << one.prof.global_restarts << " list builds=" << one.st.list_builds);
  CHECK(one.st.pp_collisions > 500);  // a colliding scene, not a vacuous comparison
  CHECK(one.st.restarts > 100);       // the case under test: many local restarts ...
  CHECK(one.prof.hot_violators > 0);  // ... some of them at hot particles
  CHECK(one.st.list_builds < static_cast<std::size_t>(steps));
  test::check_runs_agree(c);
  CHECK(c.two.prof.hot_violators == one.prof.hot_violators);
}
