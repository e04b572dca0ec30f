// collisions.h5 writer: see collision_statistics_writer.hpp. The HDF5 helpers (RAII handles,
// attributes, datasets with units, the file frame) are those of hdf5_writer.hpp.
#include "solver/io/collision_statistics_writer.hpp"

#include <array>
#include <cstdint>
#include <string>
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

Handle group(hid_t file, const char* name, std::size_t count) {
  Handle g = h5::group(file, name);
  const std::uint64_t c = count;
  scalar_attribute(g.get(), "count", H5T_NATIVE_UINT64, c);
  return g;
}

// Column by column: the records are an array of structs; one column is in memory at a time.
template <class Rec, class Get>
std::vector<double> column(const std::vector<Rec>& recs, Get get) {
  std::vector<double> c(recs.size());
  for (std::size_t k = 0; k < recs.size(); ++k) c[k] = get(recs[k]);
  return c;
}

void write_walls(hid_t file, const std::vector<records::WallImpact>& w) {
  const std::size_t n = w.size();
  Handle g = group(file, "wall_impacts", n);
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

void write_pairs(hid_t file, const std::vector<records::PairImpact>& p) {
  const std::size_t n = p.size();
  Handle g = group(file, "pair_impacts", n);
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
  Handle g = group(file, "pair_counts", n);
  std::vector<std::uint64_t> count(n);
  for (std::size_t i = 0; i < n; ++i) count[i] = rec.pair_count(s.id[i]);
  u64(g.get(), "id", s.id);
  u64(g.get(), "count", count);
}

}  // namespace

void write_collision_statistics(const std::filesystem::path& file, const CollisionRecorder& recorder,
                                const ParticleStore& final_store) {
  h5::write_file(file, [&](hid_t f) {
    const std::int32_t version = collision_statistics_format_version;
    scalar_attribute(f, "format_version", H5T_NATIVE_INT32, version);
    string_attribute(f, "sluice_version", SLUICE_VERSION);
    write_walls(f, recorder.wall_impacts());
    write_pairs(f, recorder.pair_impacts());
    write_counts(f, recorder, final_store);
  });
}

}  // namespace sluice
