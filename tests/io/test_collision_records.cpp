// Collision records (solver/particles/collision_record.hpp) from the CollisionEngine and from free
// flight, and their file collisions.h5 (solver/io/collision_statistics_writer.hpp): analytic
// single events, counts equal to the drift statistics in a dense gas with local restarts,
// bitwise-equal sequences on 1 and 2 threads, recording that leaves the physics untouched, and an
// HDF5 round trip read back with the C API.
#include <doctest/doctest.h>

#include <cmath>
#include <cstring>
#include <numbers>
#include <string>
#include <vector>

#include <hdf5.h>
#include <omp.h>

#include "solver/io/collision_statistics_writer.hpp"
#include "solver/io/hdf5_snapshot.hpp"
#include "solver/particles/collision_engine.hpp"
#include "solver/particles/collision_record.hpp"
#include "solver/particles/free_flight.hpp"
#include "tests/collision/collision_fixtures.hpp"
#include "tests/support/hdf5_read.hpp"
#include "tests/support/temp_dir.hpp"

using namespace sluice;
// Aliases: with `using namespace sluice`, the bare name WallImpact is the engine's older log record.
using WallRec = records::WallImpact;
using PairRec = records::PairImpact;
using sluice::test::SceneSpec;
using namespace sluice::testing;

namespace {

bool same(double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; }

// Field by field (the structs have padding, so no memcmp of whole records).
bool same(const WallRec& a, const WallRec& b) {
  return same(a.t, b.t) && same(a.x.x, b.x.x) && same(a.x.y, b.x.y) && same(a.x.z, b.x.z) && same(a.v_n, b.v_n) &&
         same(a.v_t, b.v_t) && same(a.angle, b.angle) && a.id == b.id && same(a.mass, b.mass) && a.wall == b.wall;
}
bool same(const PairRec& a, const PairRec& b) {
  return same(a.t, b.t) && a.id_a == b.id_a && a.id_b == b.id_b && same(a.v_n, b.v_n) && same(a.v_t, b.v_t) &&
         same(a.angle, b.angle);
}
template <class R>
std::size_t differences(const std::vector<R>& a, const std::vector<R>& b) {
  if (a.size() != b.size()) return static_cast<std::size_t>(-1);
  std::size_t bad = 0;
  for (std::size_t k = 0; k < a.size(); ++k) bad += !same(a[k], b[k]);
  return bad;
}

// A dense gas like those of tests/collision (500 polydisperse spheres, friction, TC model, walls
// in y): many pair and wall impacts and some local restarts in a few drifts.
struct GasSpec {
  double phi = 0.4;
  std::uint64_t seed = 21;
  int drifts = 5;
};

test::Scene dense_gas(const GasSpec& g) {
  SceneSpec sp;
  sp.cells = {5, 5, 5};
  sp.phi = g.phi;
  sp.poly = true;
  sp.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::periodic};
  sp.seed = g.seed;
  test::Scene sc = test::fcc_scene(sp);
  sc.dom.wall = {0.7, 0.4};
  return sc;
}
CollisionParams dense_params() {
  CollisionParams cp{{0.85, 0.4}};
  cp.tc = 1e-6;
  cp.parallel_min_particles = 0;  // really run the parallel code paths at this size
  return cp;
}

struct GasRun {
  ParticleStore store;
  DriftStats sum;
  std::vector<std::uint32_t> legacy_counts;  // the engine's older per-index log
};

GasRun run_gas(int threads, CollisionRecorder* rec, const GasSpec& g = {}) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  test::Scene sc = dense_gas(g);
  CollisionEngine eng(sc.dom, dense_params());
  eng.enable_logs(true);
  eng.set_recorder(rec);
  GasRun out;
  for (int step = 0; step < g.drifts; ++step) {
    const std::size_t before = rec ? rec->pair_impacts().size() : 0;
    const std::size_t wall_before = rec ? rec->wall_impacts().size() : 0;
    const DriftStats d = eng.drift(sc.store, step * 1e-4, 1e-4);
    if (rec) {  // drift by drift, not only in total
      CHECK(rec->pair_impacts().size() - before == d.pp_collisions);
      CHECK(rec->wall_impacts().size() - wall_before == d.wall_collisions);
    }
    out.sum.pp_collisions += d.pp_collisions;
    out.sum.wall_collisions += d.wall_collisions;
    out.sum.restarts += d.restarts;
  }
  omp_set_num_threads(saved);
  out.store = sc.store;
  out.legacy_counts = eng.pp_counts();
  return out;
}

}  // namespace

TEST_CASE("records: two spheres head-on give one pair impact with the approach speed and angle pi/2") {
  Domain dom;
  dom.axis = {AxisKind::periodic, AxisKind::periodic, AxisKind::periodic};
  ParticleStore s;
  // Gap 0.4 - 0.1 = 0.3 m closing at 2 m/s: contact 0.15 s after t = 2.
  s.push_back(10, {0.3, 0.5, 0.5}, {1.0, 0.0, 0.0}, 0.1);
  s.push_back(3, {0.7, 0.5, 0.5}, {-1.0, 0.0, 0.0}, 0.1);
  CollisionEngine eng(dom, CollisionParams{{0.9, 0.0}});
  CollisionRecorder rec(eng.params().rho_p);
  eng.set_recorder(&rec);
  const DriftStats st = eng.drift(s, 2.0, 0.3);
  CHECK(st.pp_collisions == 1);
  REQUIRE(rec.pair_impacts().size() == 1);
  CHECK(rec.wall_impacts().empty());
  const PairRec& p = rec.pair_impacts()[0];
  CHECK(p.id_a == 3);  // ordered ids, whatever the store order
  CHECK(p.id_b == 10);
  // Tolerance: the contact time carries round-off of a few ulp of t = 2.
  CHECK(p.t == doctest::Approx(2.15).epsilon(1e-12));
  // Head-on along x: the normal part is exactly the relative speed, the tangential part exactly 0.
  CHECK(p.v_n == 2.0);
  CHECK(p.v_t == 0.0);
  CHECK(p.angle == std::numbers::pi / 2);
  CHECK(rec.pair_count(3) == 1);
  CHECK(rec.pair_count(10) == 1);
  CHECK(rec.pair_count(0) == 0);
  CHECK(rec.pair_count(1000) == 0);  // beyond the counts vector
  // Post-collision velocities: e = 0.9 head-on, equal masses (the record did not disturb them).
  CHECK(s.velocity(0).x == doctest::Approx(-0.9).epsilon(1e-14).scale(0));
  CHECK(s.velocity(1).x == doctest::Approx(0.9).epsilon(1e-14).scale(0));
}

TEST_CASE("records: a sphere thrown at the floor gives a wall impact on side 2 (y-lo) at the contact time") {
  Domain dom;
  // x periodic: the floor is the engine's plane 0, but its recorded side is 2 (y-lo).
  dom.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::walls};
  dom.wall = {0.5, 0.0};
  ParticleStore s;
  // Centre at y = 0.5, radius 0.05, falling at 2 m/s: touches y = 0 after 0.45 / 2 = 0.225 s.
  s.push_back(7, {0.5, 0.5, 0.5}, {0.3, -2.0, 0.0}, 0.1);
  CollisionParams cp{{0.9, 0.0}};
  cp.rho_p = 2500.0;
  CollisionEngine eng(dom, cp);
  CollisionRecorder rec(2500.0);
  eng.set_recorder(&rec);
  const DriftStats st = eng.drift(s, 1.0, 0.3);
  CHECK(st.wall_collisions == 1);
  REQUIRE(rec.wall_impacts().size() == 1);
  CHECK(rec.pair_impacts().empty());
  const WallRec& w = rec.wall_impacts()[0];
  CHECK(w.id == 7);
  CHECK(w.wall == 2);
  // Tolerances: round-off of a few ulp of t ~ 1 and of the O(1) coordinates.
  CHECK(w.t == doctest::Approx(1.225).epsilon(1e-12));
  CHECK(w.x.x == doctest::Approx(0.5 + 0.3 * 0.225).epsilon(1e-12).scale(0));
  CHECK(w.x.y == doctest::Approx(0.05).epsilon(1e-12).scale(0));
  CHECK(w.x.z == 0.5);
  CHECK(w.v_n == 2.0);  // exact: the normal is an axis
  CHECK(w.v_t == doctest::Approx(0.3).epsilon(1e-15).scale(0));
  CHECK(w.angle == doctest::Approx(std::atan2(2.0, 0.3)).epsilon(1e-15));
  CHECK(w.mass == doctest::Approx(2500.0 * std::numbers::pi / 6.0 * 1e-3).epsilon(1e-15));
  CHECK(s.velocity(0).y == doctest::Approx(1.0).epsilon(1e-14));  // e_w = 0.5
}

TEST_CASE("records: a wall impact after crossing a periodic boundary is recorded in the box") {
  // The engine wraps positions only at the end of a drift; the record must not carry the unwrapped
  // x. Centre at x = 0.99, y = 0.06 (radius 0.05), velocity (0.5, -0.1): crosses x = 1 after 0.02 s
  // and touches the floor at t = 0.1 s, at x = 1.04, i.e. 0.04 in the box [0, 1). The drift (0.12 s,
  // displacement 0.06) stays below a quarter of the box, so nothing is wrapped before its end.
  Domain dom;
  dom.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::walls};
  dom.wall = {0.5, 0.0};
  ParticleStore s;
  s.push_back(3, {0.99, 0.06, 0.5}, {0.5, -0.1, 0.0}, 0.1);
  CollisionEngine eng(dom, CollisionParams{{0.9, 0.0}});
  CollisionRecorder rec(CollisionParams{}.rho_p);
  eng.set_recorder(&rec);
  CHECK(eng.drift(s, 0.0, 0.12).wall_collisions == 1);
  CHECK(eng.profile().wrap_syncs == 0);
  REQUIRE(rec.wall_impacts().size() == 1);
  const WallRec& w = rec.wall_impacts()[0];
  CHECK(w.t == doctest::Approx(0.1).epsilon(1e-12).scale(0));  // round-off of a few ulp of O(1) numbers
  CHECK(w.x.x == doctest::Approx(0.04).epsilon(1e-12).scale(0));
  CHECK(s.position(0).x == doctest::Approx(0.05).epsilon(1e-12).scale(0));  // the store is wrapped too
}

TEST_CASE("records: the engine refuses a recorder of another density") {
  Domain dom;
  CollisionEngine eng(dom, CollisionParams{});
  CollisionRecorder rec(1000.0);
  CHECK_THROWS_AS(eng.set_recorder(&rec), std::invalid_argument);
  CHECK_NOTHROW(eng.set_recorder(nullptr));
  CHECK_THROWS_AS(CollisionRecorder(0.0), std::invalid_argument);
}

TEST_CASE("records: dense gas: counts equal the drift statistics and restarts undo their records and 1 vs 2 threads are bitwise equal") {
  const double rho = dense_params().rho_p;
  CollisionRecorder r1(rho), r2(rho);
  const GasRun a = run_gas(1, &r1);
  const GasRun b = run_gas(2, &r2);
  MESSAGE("pp=" << a.sum.pp_collisions << " wall=" << a.sum.wall_collisions << " restarts=" << a.sum.restarts);
  CHECK(a.sum.pp_collisions > 1000);
  CHECK(a.sum.wall_collisions > 0);
  // Local restarts happened, so recorded-then-undone events would have shown up as extra records.
  CHECK(a.sum.restarts > 0);
  CHECK(r1.pair_impacts().size() == a.sum.pp_collisions);
  CHECK(r1.wall_impacts().size() == a.sum.wall_collisions);
  // Per-id counts against the engine's older, independent per-index log (fixture ids = indices,
  // the store is never reordered here).
  REQUIRE(a.legacy_counts.size() == a.store.size());
  std::size_t count_mismatch = 0;
  std::uint64_t total = 0;
  for (std::size_t i = 0; i < a.store.size(); ++i) {
    count_mismatch += r1.pair_count(a.store.id[i]) != a.legacy_counts[i];
    total += r1.pair_count(a.store.id[i]);
  }
  CHECK(count_mismatch == 0);
  CHECK(total == 2 * a.sum.pp_collisions);
  // Every record is pre-collision and approaching, in time order.
  std::size_t bad = 0;
  for (std::size_t k = 0; k < r1.pair_impacts().size(); ++k) {
    const PairRec& p = r1.pair_impacts()[k];
    bad += !(p.v_n > 0.0) || !(p.v_t >= 0.0) || !(p.id_a < p.id_b) || !(p.angle > 0.0 && p.angle <= std::numbers::pi / 2);
    if (k > 0) bad += p.t < r1.pair_impacts()[k - 1].t;
  }
  for (const WallRec& w : r1.wall_impacts()) bad += !(w.v_n > 0.0) || (w.wall != 2 && w.wall != 3);
  CHECK(bad == 0);
  // Thread-count independence of the physics and of the recorded sequences.
  CHECK(test::bitwise_differences(a.store, b.store) == 0);
  CHECK(differences(r1.pair_impacts(), r2.pair_impacts()) == 0);
  CHECK(differences(r1.wall_impacts(), r2.wall_impacts()) == 0);
  CHECK(r1.pair_counts() == r2.pair_counts());
}

TEST_CASE("records: a finished cluster that a restarted one swallows loses its records") {
  // A cluster that finished cleanly, then got merged into a neighbour whose bound broke, is redone
  // as part of the merged cluster: its first records must go. At phi = 0.55 this seed has such a
  // merge in its first two drifts (checked when this test was written: accepting every finished
  // attempt's records there gives one wall impact more than DriftStats::wall_collisions; the
  // 1-vs-2-threads scene above has none, so it alone would not catch that).
  CollisionRecorder rec(dense_params().rho_p);
  const GasRun g = run_gas(1, &rec, {.phi = 0.55, .seed = 4, .drifts = 2});  // checks drift by drift
  CHECK(g.sum.restarts > 0);
  CHECK(rec.pair_impacts().size() == g.sum.pp_collisions);
  CHECK(rec.wall_impacts().size() == g.sum.wall_collisions);
}

TEST_CASE("records: recording leaves the engine's results bitwise unchanged") {
  CollisionRecorder rec(dense_params().rho_p);
  const GasRun with = run_gas(1, &rec, {.drifts = 2});
  const GasRun without = run_gas(1, nullptr, {.drifts = 2});
  CHECK(with.sum.pp_collisions == without.sum.pp_collisions);
  CHECK(test::bitwise_differences(with.store, without.store) == 0);
}

TEST_CASE("records: free flight records its wall bounces") {
  Domain d;
  d.hi = {0.01, 0.01, 0.01};
  d.wall = {0.5, 0.0};
  ParticleStore s;
  const double r = 5e-4;
  // 0.5 mm gap to the x-hi wall at 100 m/s: contact 5e-6 s into the step that starts at t = 0.25.
  s.push_back(4, {0.009, 0.005, 0.005}, {100.0, 20.0, 0.0}, 2 * r);
  CollisionRecorder rec(2650.0);
  const FreeFlightStats st = free_flight(s, d, 1e-5, &rec, 0.25);
  CHECK(st.wall_collisions == 1);
  REQUIRE(rec.wall_impacts().size() == 1);
  const WallRec& w = rec.wall_impacts()[0];
  CHECK(w.id == 4);
  CHECK(w.wall == 1);  // x-hi
  // Tolerances: a few ulp of t = 0.25 and of the 1e-2 m coordinates.
  CHECK(w.t == doctest::Approx(0.25 + 5e-6).epsilon(1e-13).scale(0));
  CHECK(w.x.x == doctest::Approx(0.01 - r).epsilon(1e-12).scale(0));
  CHECK(w.x.y == doctest::Approx(0.005 + 20.0 * 5e-6).epsilon(1e-12).scale(0));
  CHECK(w.v_n == 100.0);
  CHECK(w.v_t == 20.0);
  CHECK(w.angle == std::atan2(100.0, 20.0));
  CHECK(w.mass == doctest::Approx(2650.0 * std::numbers::pi / 6.0 * 1e-9).epsilon(1e-15).scale(0));
  CHECK(rec.pair_impacts().empty());

  // Many fast particles, parallel sweep (n >= 4096): every bounce recorded, same sequence on 1
  // and 2 threads.
  ParticleStore many;
  for (std::uint64_t i = 0; i < 5000; ++i) {
    const double f = static_cast<double>(i) / 5000.0;
    many.push_back(i, {0.001 + 0.008 * f, 0.005, 0.001 + 0.008 * (1.0 - f)},
                   {300.0 * std::cos(7.0 * f), 200.0 * std::sin(11.0 * f), 150.0 * std::cos(5.0 * f)}, 2 * r);
  }
  std::vector<WallRec> seq[2];
  std::size_t hits[2] = {0, 0};
  const int saved = omp_get_max_threads();
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    ParticleStore m = many;
    CollisionRecorder rr(2650.0);
    for (int step = 0; step < 3; ++step) hits[threads - 1] += free_flight(m, d, 1e-4, &rr, 1e-4 * step).wall_collisions;
    seq[threads - 1] = rr.wall_impacts();
  }
  omp_set_num_threads(saved);
  CHECK(hits[0] > 5000);
  CHECK(seq[0].size() == hits[0]);
  CHECK(differences(seq[0], seq[1]) == 0);
}

TEST_CASE("records: collisions.h5 round trip with the documented layout") {
  CollisionRecorder rec(dense_params().rho_p);
  const GasRun g = run_gas(1, &rec, {.drifts = 2});
  REQUIRE(!rec.wall_impacts().empty());
  REQUIRE(!rec.pair_impacts().empty());
  testing::TempDir dir("collision_records");
  const auto file = dir.path() / "collisions.h5";
  write_collision_statistics(file, rec, g.store);

  const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  CHECK(attribute<std::int32_t>(f, "format_version", H5T_NATIVE_INT32) == 1);
  CHECK(string_attribute(f, "/", "sluice_version") == SLUICE_VERSION);

  const auto& w = rec.wall_impacts();
  const std::size_t nw = w.size();
  {
    const hid_t grp = H5Gopen2(f, "wall_impacts", H5P_DEFAULT);
    CHECK(attribute<std::uint64_t>(grp, "count", H5T_NATIVE_UINT64) == nw);
    H5Gclose(grp);
  }
  CHECK(dims_of(f, "/wall_impacts/position") == std::vector<hsize_t>{nw, 3});
  CHECK(dims_of(f, "/wall_impacts/time") == std::vector<hsize_t>{nw});
  const auto wt = read<double>(f, "/wall_impacts/time", H5T_NATIVE_DOUBLE, nw);
  const auto wx = read<double>(f, "/wall_impacts/position", H5T_NATIVE_DOUBLE, 3 * nw);
  const auto ws = read<std::int32_t>(f, "/wall_impacts/wall", H5T_NATIVE_INT32, nw);
  const auto wn = read<double>(f, "/wall_impacts/normal_speed", H5T_NATIVE_DOUBLE, nw);
  const auto wv = read<double>(f, "/wall_impacts/tangential_speed", H5T_NATIVE_DOUBLE, nw);
  const auto wa = read<double>(f, "/wall_impacts/angle", H5T_NATIVE_DOUBLE, nw);
  const auto wi = read<std::uint64_t>(f, "/wall_impacts/id", H5T_NATIVE_UINT64, nw);
  const auto wm = read<double>(f, "/wall_impacts/mass", H5T_NATIVE_DOUBLE, nw);
  std::size_t bad = 0;
  for (std::size_t k = 0; k < nw; ++k)
    bad += !same(WallRec{wt[k], {wx[3 * k], wx[3 * k + 1], wx[3 * k + 2]}, wn[k], wv[k], wa[k], wi[k], wm[k], ws[k]},
                 w[k]);
  CHECK(bad == 0);

  const auto& p = rec.pair_impacts();
  const std::size_t np = p.size();
  CHECK(dims_of(f, "/pair_impacts/id_a") == std::vector<hsize_t>{np});
  const auto pt = read<double>(f, "/pair_impacts/time", H5T_NATIVE_DOUBLE, np);
  const auto pa = read<std::uint64_t>(f, "/pair_impacts/id_a", H5T_NATIVE_UINT64, np);
  const auto pb = read<std::uint64_t>(f, "/pair_impacts/id_b", H5T_NATIVE_UINT64, np);
  const auto pn = read<double>(f, "/pair_impacts/normal_speed", H5T_NATIVE_DOUBLE, np);
  const auto pv = read<double>(f, "/pair_impacts/tangential_speed", H5T_NATIVE_DOUBLE, np);
  const auto pg = read<double>(f, "/pair_impacts/angle", H5T_NATIVE_DOUBLE, np);
  bad = 0;
  for (std::size_t k = 0; k < np; ++k) bad += !same(PairRec{pt[k], pa[k], pb[k], pn[k], pv[k], pg[k]}, p[k]);
  CHECK(bad == 0);

  const std::size_t n = g.store.size();
  CHECK(dims_of(f, "/pair_counts/count") == std::vector<hsize_t>{n});
  const auto ci = read<std::uint64_t>(f, "/pair_counts/id", H5T_NATIVE_UINT64, n);
  const auto cc = read<std::uint64_t>(f, "/pair_counts/count", H5T_NATIVE_UINT64, n);
  CHECK(ci == g.store.id);
  std::uint64_t total = 0;
  bad = 0;
  for (std::size_t i = 0; i < n; ++i) {
    bad += cc[i] != rec.pair_count(ci[i]);
    total += cc[i];
  }
  CHECK(bad == 0);
  CHECK(total == 2 * np);

  CHECK(string_attribute(f, "/wall_impacts/time", "units") == "s");
  CHECK(string_attribute(f, "/wall_impacts/position", "units") == "m");
  CHECK(string_attribute(f, "/wall_impacts/angle", "units") == "rad");
  CHECK(string_attribute(f, "/wall_impacts/mass", "units") == "kg");
  CHECK(string_attribute(f, "/pair_impacts/normal_speed", "units") == "m/s");
  CHECK(string_attribute(f, "/pair_counts/count", "units") == "-");
  H5Fclose(f);
}

TEST_CASE("records: an empty recorder gives empty datasets and a bad path throws OutputError naming the file") {
  CollisionRecorder rec(2650.0);
  ParticleStore s;
  s.push_back(5, {0.5, 0.5, 0.5}, {}, 1e-3);
  testing::TempDir dir("collision_records_empty");
  const auto file = dir.path() / "collisions.h5";
  write_collision_statistics(file, rec, s);
  const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  CHECK(dims_of(f, "/wall_impacts/position") == std::vector<hsize_t>{0, 3});
  CHECK(dims_of(f, "/pair_impacts/time") == std::vector<hsize_t>{0});
  CHECK(read<std::uint64_t>(f, "/pair_counts/id", H5T_NATIVE_UINT64, 1) == std::vector<std::uint64_t>{5});
  CHECK(read<std::uint64_t>(f, "/pair_counts/count", H5T_NATIVE_UINT64, 1) == std::vector<std::uint64_t>{0});
  H5Fclose(f);

  const auto bad = dir.path() / "no_such_folder" / "collisions.h5";
  try {
    write_collision_statistics(bad, rec, s);
    FAIL("no OutputError");
  } catch (const OutputError& e) {
    CHECK(std::string(e.what()).find(bad.string()) == 0);
  }
}
