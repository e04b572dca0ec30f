// CollisionEngine's Verlet list kept across many drifts while some particles have moved more
// than half the skin ("hot" particles, whose edges come from a cell search instead of the list;
// see collision_engine.hpp): a few very fast spheres in a dense gas, 24 short drifts, against the
// serial EventReference and across thread counts. The comparison is bitwise (tolerance zero: same
// dynamics, same total event order; see test_engine_vs_reference.cpp). The test
// also asserts that the case it is about happened: hot particles, edges that only the hot search
// found (pairs missing from the list), and fewer list builds than drifts.
#include <doctest/doctest.h>

#include <vector>

#include "tests/collision/engine_runs.hpp"

using namespace sluice;
using sluice::test::SceneSpec;

namespace {

void check_hot_scene(test::Scene sc, double fast) {
  // Eight spheres `fast` times faster than the rest (per component): they pass half the Verlet
  // skin (0.4 d) within a drift or two and then fly out of their list neighbourhoods, while the
  // bulk moves ~0.03 d per drift.
  for (std::size_t i = 0; i < sc.store.size(); i += sc.store.size() / 8)
    sc.store.set_velocity(i, sc.store.velocity(i) * fast);
  CollisionParams cp{{0.9, 0.4}};
  cp.parallel_min_particles = 0;  // the parallel code paths at this size
  const double dt = 2e-5;
  const int steps = 24;
  const test::Compared c = test::run_compared(sc, cp, dt, steps);
  const test::EngineRun& one = c.one;
  MESSAGE("N=" << sc.store.size() << " pp=" << one.st.pp_collisions << " wall=" << one.st.wall_collisions
                << " list builds=" << one.st.list_builds << " hot (sum over sub-intervals)=" << one.prof.hot
                << " hot edges=" << one.prof.hot_edges << " restarts=" << one.st.restarts);
  CHECK(one.st.pp_collisions > 500);  // a colliding scene, not a vacuous comparison
  CHECK(one.prof.hot > 0);
  CHECK(one.prof.hot_edges > 0);  // edges the list does not hold were needed (and found)
  CHECK(one.st.list_builds < static_cast<std::size_t>(steps) / 2);
  test::check_runs_agree(c);
}

}  // namespace

TEST_CASE("engine, Verlet list kept with hot particles: periodic gas vs reference, 1 and 2 threads") {
  SceneSpec sp;
  sp.cells = {6, 6, 6};  // 864 spheres
  sp.phi = 0.15;
  sp.axis = {AxisKind::periodic, AxisKind::periodic, AxisKind::periodic};
  sp.seed = 11;
  check_hot_scene(test::fcc_scene(sp), 20.0);
}

TEST_CASE("engine, Verlet list kept with hot particles: polydisperse, walls on y, vs reference, 1 and 2 threads") {
  SceneSpec sp;
  sp.cells = {6, 6, 6};
  sp.phi = 0.2;
  sp.poly = true;
  sp.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::periodic};
  sp.seed = 12;
  test::Scene sc = test::fcc_scene(sp);
  sc.dom.wall = {0.8, 0.3};
  check_hot_scene(sc, 20.0);
}
