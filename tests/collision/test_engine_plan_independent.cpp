// CollisionEngine's result does not depend on its work plan: the sub-intervals (sync_times())
// only decide how the drift is cut into independent clusters; no particle is advanced or wrapped
// at an intermediate sync time (its state x_i, u_i at its own t_i changes only at its events), so
// the same exact trajectory is computed with the same floating-point operations whatever K, the
// bounds (skin_margin), the cluster splits (cluster_fraction) or the Verlet skin. The same scene
// is run with plans that differ in all of these, and the final states must agree bit for bit,
// with the same collision counts (tolerance zero: any event missed, added or reordered, or any
// extra rounding, would show). The test also checks that the plans really differed (the numbers
// of sub-intervals), that the base plan equals the serial EventReference, and that the base plan
// on 2 threads (parallel code paths) equals the 1-thread run.
#include <doctest/doctest.h>

#include <cstddef>
#include <numeric>
#include <set>
#include <vector>

#include "tests/collision/engine_runs.hpp"

using namespace sluice;
using sluice::test::SceneSpec;

namespace {

std::size_t total_syncs(const test::EngineRun& r) { return std::accumulate(r.syncs.begin(), r.syncs.end(), std::size_t{0}); }

}  // namespace

TEST_CASE("engine: bitwise identical results for different sub-interval plans (K, margins, splits, skin)") {
  SceneSpec sp;
  sp.cells = {6, 6, 6};  // 864 spheres
  sp.phi = 0.45;
  sp.poly = true;
  sp.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::periodic};
  sp.seed = 31;
  test::Scene sc = test::fcc_scene(sp);
  sc.dom.wall = {0.8, 0.3};
  CollisionParams base{{0.9, 0.4}};
  base.tc = 1e-6;
  base.parallel_min_particles = 0;  // the 2-thread run takes the parallel code paths at this size
  const double dt = 0.1 * sp.d / sp.v;
  const int steps = 4;

  std::vector<CollisionParams> plans;
  auto plan = [&](auto&& set) {
    CollisionParams p = base;
    set(p);
    plans.push_back(p);
  };
  plan([](CollisionParams&) {});                                   // the defaults
  plan([](CollisionParams& p) { p.skin_margin = 1.1; });           // tight bounds: many local restarts
  plan([](CollisionParams& p) { p.skin_margin = 2.0; });           // loose bounds: larger K
  plan([](CollisionParams& p) { p.skin_fraction = 0.1; });         // twice the K
  plan([](CollisionParams& p) { p.skin_fraction = 0.4; });         // half the K
  plan([](CollisionParams& p) { p.skin_fraction = 10.0; p.max_bound_fraction = 10.0; p.max_substeps = 1; p.cluster_floor = 100000; });  // K = 1, no splits
  plan([](CollisionParams& p) { p.max_substeps = 3; });            // K capped
  plan([](CollisionParams& p) { p.cluster_fraction = 0.0; p.cluster_floor = 4; });  // splits at once
  plan([](CollisionParams& p) { p.neighbor_skin = 0.3; p.hot_floor = 0; });        // small skin, many rebuilds
  plan([](CollisionParams& p) { p.neighbor_skin = 0.3; p.hot_floor = 0; p.neighbor_skin_adapt = 1.0; });  // fixed small skin
  plan([](CollisionParams& p) { p.neighbor_skin = 0.3; p.hot_floor = 0; p.neighbor_skin_adapt = 8.0; });  // skin grows far

  std::vector<test::EngineRun> runs;
  for (const CollisionParams& p : plans) runs.push_back(test::run_engine(sc, p, dt, steps, 1));
  const test::EngineRun& ref_run = runs.front();
  std::set<std::size_t> syncs;
  for (std::size_t k = 0; k < runs.size(); ++k) {
    const test::EngineRun& r = runs[k];
    MESSAGE("plan " << k << ": sync times " << total_syncs(r) << " restarts=" << r.st.restarts << " list builds="
                    << r.st.list_builds << " pp=" << r.st.pp_collisions << " wall=" << r.st.wall_collisions);
    syncs.insert(total_syncs(r));
    CHECK(r.prof.wrap_syncs == 0);  // no wrap-reach fallback (it would synchronise, and may change bits)
    CHECK(r.st.pp_collisions == ref_run.st.pp_collisions);
    CHECK(r.st.wall_collisions == ref_run.st.wall_collisions);
    CHECK(test::bitwise_differences(r.store, ref_run.store) == 0);
  }
  // The plans really differed: K = 1 (one sub-interval per drift), the default, and more.
  CHECK(total_syncs(runs[5]) == 2 * static_cast<std::size_t>(steps));
  CHECK(syncs.size() >= 5);
  CHECK(runs[7].st.rounds > runs[0].st.rounds);  // the forced splits added sub-intervals
  CHECK(runs[1].st.restarts > runs[2].st.restarts);  // tight bounds: more local restarts
  CHECK(runs[9].st.list_builds > runs[0].st.list_builds);
  CHECK(runs[10].st.list_builds < runs[9].st.list_builds);  // the adaptive skin saved builds
  CHECK(ref_run.st.pp_collisions > 2000);  // a dense, colliding scene (not a vacuous comparison)
  CHECK(ref_run.st.wall_collisions > 0);

  // The base plan against the serial reference and on 2 threads.
  DriftStats rs{};
  const ParticleStore ref = test::run_reference(sc, base, dt, steps, rs);
  CHECK(rs.pp_collisions == ref_run.st.pp_collisions);
  CHECK(rs.wall_collisions == ref_run.st.wall_collisions);
  CHECK(test::bitwise_differences(ref, ref_run.store) == 0);
  const test::EngineRun two = test::run_engine(sc, base, dt, steps, 2);
  CHECK(two.st.pp_collisions == ref_run.st.pp_collisions);
  CHECK(two.syncs == ref_run.syncs);
  CHECK(test::bitwise_differences(two.store, ref_run.store) == 0);
}

TEST_CASE("engine: the dilute sub-interval rule (skin_fraction_phi) changes K, not the bits") {
  SceneSpec sp;
  sp.cells = {6, 6, 6};  // 864 spheres
  sp.phi = 0.05;         // below skin_fraction_phi = 0.3: longer sub-intervals by default
  sp.poly = true;
  sp.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::periodic};
  sp.seed = 37;
  test::Scene sc = test::fcc_scene(sp);
  CollisionParams on{{0.9, 0.4}};
  on.tc = 1e-6;
  on.max_bound_fraction = 10.0;   // K from the skin_fraction rule alone
  CollisionParams off = on;
  off.skin_fraction_phi = 0.0;
  const double dt = 0.5 * sp.d / sp.v;
  const int steps = 4;
  const test::EngineRun a = test::run_engine(sc, on, dt, steps, 1);
  const test::EngineRun b = test::run_engine(sc, off, dt, steps, 1);
  MESSAGE("sync times: rule on " << total_syncs(a) << ", off " << total_syncs(b) << "; pp=" << a.st.pp_collisions);
  CHECK(total_syncs(a) < total_syncs(b));   // fewer, longer sub-intervals
  CHECK(a.st.pp_collisions > 0);            // a colliding scene (not a vacuous comparison)
  CHECK(a.st.pp_collisions == b.st.pp_collisions);
  CHECK(a.st.wall_collisions == b.st.wall_collisions);
  CHECK(test::bitwise_differences(a.store, b.store) == 0);
}

TEST_CASE("engine: wrap-reach fallback (a long drift across a small periodic box) keeps the trajectory exact") {
  // Positions are wrapped only at the drift's end, and the minimum image (one shift of L) is exact
  // only while no particle has moved more than L / 4 since the last wrap; past that the engine
  // synchronises everybody at a sync time and wraps (EngineProfile::wrap_syncs). Here one drift
  // moves the spheres ~5 d in a box of ~11 d (L / 4 ~ 2.8 d). The serial reference, which never
  // synchronises within a drift, is run over 20 short drifts of dt / 20 instead (~0.25 d each):
  // the same exact dynamics with a different rounding, so the comparison is not bitwise. Tolerance
  // 1e-9 m = 1e-6 d on positions: the two start from the same bits and differ first by the
  // rounding of the extra synchronisations (~1e-19 m at |x| ~ 1e-2 m), amplified by at most ~10
  // per collision (mean free path ~ d at phi 0.1) over ~5 collisions per sphere, i.e. < 1e-13 m;
  // a missed or spurious collision would move a sphere by a fraction of d >> 1e-9 m. Counts equal.
  SceneSpec sp;
  sp.cells = {4, 4, 4};  // 256 spheres
  sp.phi = 0.1;
  sp.axis = {AxisKind::periodic, AxisKind::periodic, AxisKind::periodic};
  sp.seed = 41;
  test::Scene sc = test::fcc_scene(sp);
  CollisionParams cp{{0.9, 0.4}};
  cp.parallel_min_particles = 0;  // the 2-thread run below takes the parallel code paths (fused prepare)
  const double dt = 5.0 * sp.d / sp.v;
  const test::EngineRun run = test::run_engine(sc, cp, dt, 1, 1);
  const test::EngineRun two = test::run_engine(sc, cp, dt, 1, 2);  // the fallback is thread-count independent too
  CHECK(two.prof.wrap_syncs == run.prof.wrap_syncs);
  CHECK(two.st.pp_collisions == run.st.pp_collisions);
  CHECK(test::bitwise_differences(two.store, run.store) == 0);
  EventReference ref(sc.dom, cp);
  ParticleStore rs = sc.store;
  std::size_t pp = 0;
  const int m = 20;
  for (int k = 0; k < m; ++k) pp += ref.drift(rs, k * (dt / m), dt / m).pp_collisions;
  const double dx = test::max_position_difference(run.store, rs, sc.dom);
  MESSAGE("wrap syncs=" << run.prof.wrap_syncs << " sync times=" << run.syncs.front() << " pp=" << run.st.pp_collisions
                        << "/" << pp << " max|dx|=" << dx << " L=" << sc.dom.length(0));
  CHECK(run.prof.wrap_syncs > 0);  // the case under test happened
  CHECK(run.st.pp_collisions > 500);
  CHECK(run.st.pp_collisions == pp);
  CHECK(dx < 1e-9);
}
