// TrajectoryRecorder (solver/io/trajectory_recorder.hpp): samples follow ids through a reordered
// store, absent ids are NaN, and trajectories.h5 reads back (HDF5 C API) with the documented
// layout.
#include <doctest/doctest.h>

#include <cmath>
#include <string>
#include <vector>

#include <hdf5.h>

#include "solver/io/hdf5_snapshot.hpp"
#include "solver/io/trajectory_recorder.hpp"
#include "tests/support/hdf5_read.hpp"
#include "tests/support/temp_dir.hpp"

using namespace sluice;
using namespace sluice::testing;

namespace {

// Particle id i sits at (i, 10 t, 0) with velocity (0, 10, -i) at time t.
ParticleStore store_at(double t, const std::vector<std::uint64_t>& ids) {
  ParticleStore s;
  for (const std::uint64_t i : ids) {
    const double x = static_cast<double>(i);
    s.push_back(i, {x, 10.0 * t, 0.0}, {0.0, 10.0, -x}, 1e-3);
  }
  return s;
}

}  // namespace

TEST_CASE("records: trajectories follow ids through a reordered store and absent ids are NaN") {
  TrajectoryRecorder tr({3, 0, 42});
  tr.sample(0.0, store_at(0.0, {0, 1, 2, 3, 4}));
  tr.sample(0.5, store_at(0.5, {4, 3, 2, 1, 0}));  // reordered (as sort_by_cell would)
  tr.sample(1.0, store_at(1.0, {4, 3, 2, 1, 0, 42}));  // id 42 appears
  REQUIRE(tr.samples() == 3);
  CHECK(tr.times() == std::vector<double>{0.0, 0.5, 1.0});
  for (std::size_t m = 0; m < 3; ++m) {
    const double t = tr.times()[m];
    // Exact: the values are copied, not computed.
    CHECK(tr.position(m, 0).x == 3.0);
    CHECK(tr.position(m, 0).y == 10.0 * t);
    CHECK(tr.velocity(m, 0).z == -3.0);
    CHECK(tr.position(m, 1).x == 0.0);
    CHECK(tr.velocity(m, 1).y == 10.0);
  }
  CHECK(std::isnan(tr.position(0, 2).x));
  CHECK(std::isnan(tr.velocity(1, 2).z));
  CHECK(tr.position(2, 2).x == 42.0);
  CHECK(tr.velocity(2, 2).z == -42.0);
  CHECK_THROWS_AS(TrajectoryRecorder({1, 2, 1}), std::invalid_argument);
}

TEST_CASE("records: trajectories.h5 round trip with the documented layout") {
  const std::vector<std::uint64_t> ids{7, 2, 5};
  TrajectoryRecorder tr(ids);
  const std::size_t m = 4, k = ids.size();
  for (std::size_t j = 0; j < m; ++j) tr.sample(0.1 * static_cast<double>(j), store_at(0.1 * j, {0, 1, 2, 5, 7}));
  testing::TempDir dir("trajectories");
  const auto file = dir.path() / "trajectories.h5";
  tr.write(file);

  const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  CHECK(attribute<std::int32_t>(f, "format_version", H5T_NATIVE_INT32) == sluice::trajectory_format_version);
  CHECK(attribute<std::uint64_t>(f, "samples", H5T_NATIVE_UINT64) == m);
  CHECK(attribute<std::uint64_t>(f, "particles", H5T_NATIVE_UINT64) == k);
  CHECK(dims_of(f, "/time") == std::vector<hsize_t>{m});
  CHECK(dims_of(f, "/id") == std::vector<hsize_t>{k});
  CHECK(dims_of(f, "/position") == std::vector<hsize_t>{m, k, 3});
  CHECK(dims_of(f, "/velocity") == std::vector<hsize_t>{m, k, 3});
  CHECK(read<double>(f, "/time", H5T_NATIVE_DOUBLE, m) == tr.times());
  CHECK(read<std::uint64_t>(f, "/id", H5T_NATIVE_UINT64, k) == ids);
  const auto pos = read<double>(f, "/position", H5T_NATIVE_DOUBLE, 3 * m * k);
  const auto vel = read<double>(f, "/velocity", H5T_NATIVE_DOUBLE, 3 * m * k);
  std::size_t bad = 0;
  for (std::size_t j = 0; j < m; ++j)
    for (std::size_t q = 0; q < k; ++q)
      for (int a = 0; a < 3; ++a) {
        const std::size_t o = 3 * (j * k + q) + static_cast<std::size_t>(a);
        bad += pos[o] != tr.position(j, q)[a];
        bad += vel[o] != tr.velocity(j, q)[a];
      }
  CHECK(bad == 0);
  CHECK(pos[3 * (2 * k + 1)] == 2.0);  // row (sample 2, particle id 2): x = id
  CHECK(string_attribute(f, "/time", "units") == "s");
  CHECK(string_attribute(f, "/position", "units") == "m");
  CHECK(string_attribute(f, "/velocity", "units") == "m/s");
  CHECK(string_attribute(f, "/id", "units") == "-");
  H5Fclose(f);

  const auto bad_file = dir.path() / "missing" / "trajectories.h5";
  try {
    tr.write(bad_file);
    FAIL("no OutputError");
  } catch (const OutputError& e) {
    CHECK(std::string(e.what()).find(bad_file.string()) == 0);
  }
}

TEST_CASE("records: trajectories.h5 names each tracked id's source and group (set_groups)") {
  // Sources: ids [0, 3) and [3, 10); source 1 listed, ids 4 and 8 drawn at random from source 2.
  TrajectoryRecorder tr({0, 1, 2, 4, 8});
  ParticleOrigins o;
  o.source_ids = {{0, 3}, {3, 10}};
  o.trajectory_sources = {1};
  o.random_source = 2;
  o.random_count = 2;
  tr.set_groups(o);
  tr.sample(0.0, store_at(0.0, {0, 1, 2, 4, 8}));
  testing::TempDir dir("trajectory_groups");
  const auto file = dir.path() / "trajectories.h5";
  tr.write(file);
  const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  CHECK(read<std::uint32_t>(f, "/source", H5T_NATIVE_UINT32, 5) == std::vector<std::uint32_t>{1, 1, 1, 2, 2});
  CHECK(read<std::uint8_t>(f, "/listed", H5T_NATIVE_UINT8, 5) == std::vector<std::uint8_t>{1, 1, 1, 0, 0});
  H5Fclose(f);
}
