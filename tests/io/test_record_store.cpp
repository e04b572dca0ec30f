// Record segments (solver/io/record_store.hpp): records written in segments and merged give the
// file written whole, bit for bit; a continued run's store is cut to the checkpoint's rows, or
// copied from another folder; a store with a gap is refused.
#include <doctest/doctest.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include <hdf5.h>

#include "solver/io/collision_statistics_writer.hpp"
#include "solver/io/hdf5_snapshot.hpp"
#include "solver/io/trajectory_recorder.hpp"
#include "tests/support/hdf5_compare.hpp"
#include "tests/support/hdf5_read.hpp"
#include "tests/support/temp_dir.hpp"

using namespace sluice;
using namespace sluice::testing;
namespace fs = std::filesystem;

namespace {

/// Drift d: d + 2 wall impacts and 2 d + 1 pair impacts with values made from (d, k).
void add_drift(CollisionRecorder& rec, int d) {
  rec.begin_drift(1);
  for (int k = 0; k < d + 2; ++k) {
    const double t = d + 0.01 * k;
    rec.wall_stage(0).push_back(records::WallImpact{t, {0.1 * k, 0.2 * d, 0.3}, 1.0 + k, 0.5 * d, 0.25 * k,
                                                    static_cast<std::uint64_t>(k % 4), 1e-6 * (d + 1), k % 6});
  }
  for (int k = 0; k < 2 * d + 1; ++k)
    rec.pair_stage(0).push_back(records::PairImpact{d + 0.001 * k, static_cast<std::uint64_t>(k % 3),
                                                    static_cast<std::uint64_t>(3 + k % 2), 2.0 + k, 0.1 * d, 0.7});
  rec.finish_drift();
}

ParticleStore five() {
  ParticleStore s;
  for (std::uint64_t i = 0; i < 5; ++i) s.push_back(4 - i, {0.1, 0.2, 0.3}, {}, 1e-3);
  return s;
}

/// `drifts` drifts into a recorder, a segment of `store` after each drift listed in `flush_after`.
CollisionRecorder recorded(int drifts, const std::vector<int>& flush_after, const RecordStore* store) {
  CollisionRecorder rec(2650.0);
  for (int d = 0; d < drifts; ++d) {
    add_drift(rec, d);
    if (store && std::find(flush_after.begin(), flush_after.end(), d) != flush_after.end()) {
      fs::create_directories(store->segment_dir());
      write_collision_segment(store->next_segment(), rec);
      rec.drop_records();
    }
  }
  return rec;
}

std::uint64_t group_count(const fs::path& file, const char* group) {
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const hid_t g = H5Gopen2(f, group, H5P_DEFAULT);
  const auto n = attribute<std::uint64_t>(g, "count", H5T_NATIVE_UINT64);
  H5Gclose(g);
  H5Fclose(f);
  return n;
}

bool same_walls(const std::vector<records::WallImpact>& a, const std::vector<records::WallImpact>& b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k)
    if (a[k].t != b[k].t || a[k].x.x != b[k].x.x || a[k].x.y != b[k].x.y || a[k].x.z != b[k].x.z || a[k].v_n != b[k].v_n ||
        a[k].v_t != b[k].v_t || a[k].angle != b[k].angle || a[k].id != b[k].id || a[k].mass != b[k].mass ||
        a[k].wall != b[k].wall)
      return false;
  return true;
}

}  // namespace

TEST_CASE("record segments: collisions written in segments and merged equal collisions.h5 written whole") {
  TempDir dir("record_store");
  const fs::path seg = dir.path() / "seg", whole = dir.path() / "whole";
  fs::create_directories(seg);
  fs::create_directories(whole);
  const ParticleStore s = five();
  const RecordStore store = collision_store(seg);
  CollisionRecorder parts = recorded(6, {1, 3, 5}, &store);
  const CollisionRecorder all = recorded(6, {}, nullptr);
  CHECK(parts.wall_total() == all.wall_impacts().size());
  CHECK(parts.pair_total() == all.pair_impacts().size());
  CHECK(parts.wall_impacts().empty());   // forgotten once written
  CHECK(parts.pair_counts() == all.pair_counts());
  CHECK(fs::exists(seg / "collisions.d" / "000002.h5"));
  merge_collision_statistics(store, parts, s);
  write_collision_statistics(whole / "collisions.h5", all, s);
  CHECK(compare_h5(whole / "collisions.h5", seg / "collisions.h5") == "");
  CHECK(!fs::exists(seg / "collisions.d"));
  CHECK(same_walls(read_wall_impacts(seg / "collisions.h5"), all.wall_impacts()));

  // A merge killed after its file was in place and before every segment was removed: the file's
  // rows up to the first segment left, then the segments, each row read once.
  {
    const RecordStore again = collision_store(dir.path() / "again");
    fs::create_directories(again.segment_dir());
    CollisionRecorder rec = recorded(6, {1, 3, 5}, &again);
    const fs::path keep = dir.path() / "kept.h5";
    fs::copy_file(again.segment_dir() / "000002.h5", keep);
    merge_collision_statistics(again, rec, s);
    fs::create_directories(again.segment_dir());
    fs::copy_file(keep, again.segment_dir() / "000002.h5");
    merge_collision_statistics(again, rec, s);
    CHECK(compare_h5(whole / "collisions.h5", again.file()) == "");
  }

  // Segments after a merged file (a continued run): the file's rows, then theirs.
  add_drift(parts, 6);
  fs::create_directories(store.segment_dir());
  write_collision_segment(store.next_segment(), parts);
  parts.drop_records();
  CollisionRecorder more = recorded(7, {}, nullptr);
  merge_collision_statistics(store, parts, s);
  write_collision_statistics(whole / "collisions.h5", more, s);
  CHECK(compare_h5(whole / "collisions.h5", seg / "collisions.h5") == "");
}

TEST_CASE("record segments: resume cuts the store to the checkpoint's rows, or copies them from another folder") {
  TempDir dir("record_resume");
  const fs::path a = dir.path() / "a", b = dir.path() / "b", c = dir.path() / "c";
  for (const fs::path& p : {a, b, c}) fs::create_directories(p);
  const ParticleStore s = five();
  const RecordStore sa = collision_store(a);
  // Drifts 0..3 give walls 2, 3, 4, 5 and pairs 1, 3, 5, 7: segments after drifts 0, 1, 3 hold
  // walls [0, 2), [2, 5), [5, 14) and pairs [0, 1), [1, 4), [4, 16).
  CollisionRecorder rec = recorded(4, {0, 1, 3}, &sa);
  const CollisionRecorder all = recorded(4, {}, nullptr);
  // 7 walls and 6 pairs: the third segment is cut, nothing dropped before it.
  sa.resume({7, 6}, {});
  CHECK(fs::exists(a / "collisions.d" / "000002.h5"));
  sa.merge([](hid_t) {});
  CHECK(group_count(a / "collisions.h5", "wall_impacts") == 7);
  CHECK(group_count(a / "collisions.h5", "pair_impacts") == 6);
  const std::vector<records::WallImpact> first7(all.wall_impacts().begin(), all.wall_impacts().begin() + 7);
  CHECK(same_walls(read_wall_impacts(a / "collisions.h5"), first7));

  // b lacks the rows: they are copied from a (its merged file) as one segment.
  const RecordStore sb = collision_store(b);
  sb.resume({5, 4}, {c, a});
  CHECK(fs::exists(b / "collisions.d" / "000000.h5"));
  sb.merge([](hid_t) {});
  const std::vector<records::WallImpact> first5(all.wall_impacts().begin(), all.wall_impacts().begin() + 5);
  CHECK(same_walls(read_wall_impacts(b / "collisions.h5"), first5));
  CHECK(group_count(b / "collisions.h5", "pair_impacts") == 4);

  // Newer segments are removed: a store with segments up to 14 walls resumed at a boundary.
  const RecordStore sc = collision_store(c);
  (void)recorded(4, {0, 1, 3}, &sc);
  sc.resume({5, 4}, {});
  CHECK(fs::exists(c / "collisions.d" / "000001.h5"));
  CHECK(!fs::exists(c / "collisions.d" / "000002.h5"));

  // Nowhere enough rows: refused, naming the folders.
  try {
    sc.resume({100, 100}, {a});
    FAIL("no OutputError");
  } catch (const OutputError& e) {
    CHECK(std::string(e.what()).find("the records before the checkpoint are missing") != std::string::npos);
  }
  // A gap between segments: not merged.
  fs::remove(c / "collisions.d" / "000000.h5");
  CHECK_THROWS_AS(sc.merge([](hid_t) {}), OutputError);
  (void)rec;
}

TEST_CASE("record segments: trajectories written in segments and merged equal trajectories.h5 written whole") {
  TempDir dir("record_traj");
  const std::vector<std::uint64_t> ids{2, 0};
  TrajectoryRecorder parts(ids), all(ids);
  const RecordStore store = trajectory_store(dir.path(), parts);
  fs::create_directories(store.segment_dir());
  for (int m = 0; m < 5; ++m) {
    ParticleStore s;
    for (std::uint64_t i = 0; i < 3; ++i) s.push_back(i, {0.1 * m, 0.2 * static_cast<double>(i), 0.0}, {1.0, 0.0, -0.5 * m}, 1e-3);
    parts.sample(0.1 * m, s);
    all.sample(0.1 * m, s);
    if (m == 1 || m == 4) {
      parts.write_segment(store.next_segment());
      parts.drop_samples();
    }
  }
  CHECK(parts.total_samples() == 5);
  CHECK(parts.samples() == 0);
  merge_trajectories(store, parts);
  all.write(dir.path() / "whole.h5");
  CHECK(compare_h5(dir.path() / "whole.h5", dir.path() / "trajectories.h5") == "");
}
