// collisions.h5 writer: see collision_statistics_writer.hpp. The HDF5 helpers (RAII handles,
// attributes, datasets with units, the file frame) are those of hdf5_writer.hpp.
#include "solver/io/collision_statistics_writer.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <optional>
#include <vector>

#include "solver/io/hdf5_writer.hpp"

namespace sluice {

namespace {

using h5::Handle;
using h5::scalar_attribute;
using h5::string_attribute;

using h5::rows_dataset;

void f64(hid_t g, const char* name, const std::vector<double>& v, const char* units) {
  rows_dataset(g, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.size(), 1, v.data(), units);
}
void u64(hid_t g, const char* name, const std::vector<std::uint64_t>& v) {
  rows_dataset(g, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, v.size(), 1, v.data(), "-");
}

Handle group(hid_t file, const char* name, std::size_t count, std::optional<std::uint64_t> first) {
  Handle g = h5::group(file, name);
  const std::uint64_t c = count;
  scalar_attribute(g.get(), "count", H5T_NATIVE_UINT64, c);
  if (first) scalar_attribute(g.get(), segment_first_attribute, H5T_NATIVE_UINT64, *first);
  return g;
}

// Column by column: the records are an array of structs; one column is in memory at a time.
template <class Rec, class Get>
std::vector<double> column(const std::vector<Rec>& recs, Get get) {
  std::vector<double> c(recs.size());
  for (std::size_t k = 0; k < recs.size(); ++k) c[k] = get(recs[k]);
  return c;
}

void write_walls(hid_t file, const std::vector<records::WallImpact>& w, std::optional<std::uint64_t> first) {
  const std::size_t n = w.size();
  Handle g = group(file, "wall_impacts", n, first);
  using R = records::WallImpact;
  f64(g.get(), "time", column(w, [](const R& r) { return r.t; }), "s");
  {
    std::vector<double> xyz(3 * n);
    for (std::size_t k = 0; k < n; ++k)
      for (int a = 0; a < 3; ++a) xyz[3 * k + static_cast<std::size_t>(a)] = w[k].x[a];
    rows_dataset(g.get(), "position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 3, xyz.data(), "m");
  }
  {
    std::vector<std::int32_t> side(n);
    for (std::size_t k = 0; k < n; ++k) side[k] = w[k].wall;
    const Handle set = rows_dataset(g.get(), "wall", H5T_STD_I32LE, H5T_NATIVE_INT32, n, 1, side.data(), "-");
    string_attribute(set.get(), "sides", "0 x-lo, 1 x-hi, 2 y-lo, 3 y-hi, 4 z-lo, 5 z-hi, 6 + j extra plane j");
  }
  f64(g.get(), "normal_speed", column(w, [](const R& r) { return r.v_n; }), "m/s");
  f64(g.get(), "tangential_speed", column(w, [](const R& r) { return r.v_t; }), "m/s");
  f64(g.get(), "angle", column(w, [](const R& r) { return r.angle; }), "rad");
  {
    std::vector<std::uint64_t> id(n);
    for (std::size_t k = 0; k < n; ++k) id[k] = w[k].id;
    u64(g.get(), "id", id);
  }
  f64(g.get(), "mass", column(w, [](const R& r) { return r.mass; }), "kg");
}

void write_pairs(hid_t file, const std::vector<records::PairImpact>& p, std::optional<std::uint64_t> first) {
  const std::size_t n = p.size();
  Handle g = group(file, "pair_impacts", n, first);
  using R = records::PairImpact;
  f64(g.get(), "time", column(p, [](const R& r) { return r.t; }), "s");
  {
    std::vector<std::uint64_t> id(n);
    for (std::size_t k = 0; k < n; ++k) id[k] = p[k].id_a;
    u64(g.get(), "id_a", id);
    for (std::size_t k = 0; k < n; ++k) id[k] = p[k].id_b;
    u64(g.get(), "id_b", id);
  }
  f64(g.get(), "normal_speed", column(p, [](const R& r) { return r.v_n; }), "m/s");
  f64(g.get(), "tangential_speed", column(p, [](const R& r) { return r.v_t; }), "m/s");
  f64(g.get(), "angle", column(p, [](const R& r) { return r.angle; }), "rad");
}

void write_counts(hid_t file, const CollisionRecorder& rec, const ParticleStore& s) {
  const std::size_t n = s.size();
  Handle g = group(file, "pair_counts", n, std::nullopt);
  std::vector<std::uint64_t> count(n);
  for (std::size_t i = 0; i < n; ++i) count[i] = rec.pair_count(s.id[i]);
  u64(g.get(), "id", s.id);
  u64(g.get(), "count", count);
}

void write_root(hid_t f, int version) {
  scalar_attribute(f, "format_version", H5T_NATIVE_INT32, static_cast<std::int32_t>(version));
  string_attribute(f, "sluice_version", SLUICE_VERSION);
}

template <class T>
std::vector<T> read_column(hid_t g, const char* name, hid_t mem_type, std::size_t values) {
  std::vector<T> v(values);
  const Handle set(H5Dopen2(g, name, H5P_DEFAULT), H5Dclose, (std::string("open the dataset ") + name).c_str());
  const Handle space(H5Dget_space(set.get()), H5Sclose, "read a dataspace");
  if (static_cast<std::size_t>(H5Sget_simple_extent_npoints(space.get())) != values)
    throw OutputError(std::string("HDF5: the dataset ") + name + " does not have the group's count");
  if (values > 0) h5::check(H5Dread(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "read a dataset");
  return v;
}

}  // namespace

void write_collision_statistics(const std::filesystem::path& file, const CollisionRecorder& recorder,
                                const ParticleStore& final_store) {
  h5::write_file(file, [&](hid_t f) {
    write_root(f, collision_statistics_format_version);
    write_walls(f, recorder.wall_impacts(), std::nullopt);
    write_pairs(f, recorder.pair_impacts(), std::nullopt);
    write_counts(f, recorder, final_store);
  });
}

std::vector<RecordTable> collision_tables() {
  return {RecordTable{"wall_impacts", "count",
                      {"time", "position", "wall", "normal_speed", "tangential_speed", "angle", "id", "mass"}},
          RecordTable{"pair_impacts", "count", {"time", "id_a", "id_b", "normal_speed", "tangential_speed", "angle"}}};
}

RecordStore collision_store(const std::filesystem::path& dir) {
  return RecordStore(dir / "collisions.h5", collision_tables(), [](hid_t f) { write_root(f, record_segment_format_version); });
}

void write_collision_segment(const std::filesystem::path& file, const CollisionRecorder& recorder) {
  h5::write_file(file, [&](hid_t f) {
    write_root(f, record_segment_format_version);
    write_walls(f, recorder.wall_impacts(), recorder.wall_first());
    write_pairs(f, recorder.pair_impacts(), recorder.pair_first());
  });
}

void merge_collision_statistics(const RecordStore& store, const CollisionRecorder& recorder,
                                const ParticleStore& final_store) {
  store.merge([&](hid_t f) {
    write_root(f, collision_statistics_format_version);
    write_counts(f, recorder, final_store);
  });
}

std::vector<records::WallImpact> read_wall_impacts(const std::filesystem::path& file) {
  try {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const Handle f(H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT), H5Fclose, "open the file");
    const Handle g(H5Gopen2(f.get(), "wall_impacts", H5P_DEFAULT), H5Gclose, "open the group wall_impacts");
    std::uint64_t n = 0;
    {
      const Handle a(H5Aopen(g.get(), "count", H5P_DEFAULT), H5Aclose, "open the attribute count");
      h5::check(H5Aread(a.get(), H5T_NATIVE_UINT64, &n), "read the attribute count");
    }
    const std::size_t w = static_cast<std::size_t>(n);
    const auto t = read_column<double>(g.get(), "time", H5T_NATIVE_DOUBLE, w);
    const auto x = read_column<double>(g.get(), "position", H5T_NATIVE_DOUBLE, 3 * w);
    const auto side = read_column<std::int32_t>(g.get(), "wall", H5T_NATIVE_INT32, w);
    const auto vn = read_column<double>(g.get(), "normal_speed", H5T_NATIVE_DOUBLE, w);
    const auto vt = read_column<double>(g.get(), "tangential_speed", H5T_NATIVE_DOUBLE, w);
    const auto angle = read_column<double>(g.get(), "angle", H5T_NATIVE_DOUBLE, w);
    const auto id = read_column<std::uint64_t>(g.get(), "id", H5T_NATIVE_UINT64, w);
    const auto mass = read_column<double>(g.get(), "mass", H5T_NATIVE_DOUBLE, w);
    std::vector<records::WallImpact> out(w);
    for (std::size_t k = 0; k < w; ++k)
      out[k] = records::WallImpact{t[k], {x[3 * k], x[3 * k + 1], x[3 * k + 2]}, vn[k], vt[k], angle[k], id[k], mass[k], side[k]};
    return out;
  } catch (const OutputError& e) {
    throw OutputError(file.string() + ": " + e.what());
  }
}

}  // namespace sluice
