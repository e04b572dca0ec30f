// collisions.h5 writer: see collision_statistics_writer.hpp. Every HDF5 handle is owned by a small
// RAII wrapper so that an error path closes what it opened (hdf5_snapshot.cpp keeps its helpers
// private, hence these local ones).
#include "solver/io/collision_statistics_writer.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include <hdf5.h>

#include "solver/io/hdf5_snapshot.hpp"

namespace sluice {

namespace {

class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer close, const char* what) : id_(id), close_(close) {
    if (id_ < 0) throw OutputError(std::string("HDF5: cannot ") + what);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  [[nodiscard]] hid_t get() const noexcept { return id_; }

 private:
  hid_t id_;
  Closer close_;
};

void check(herr_t status, const char* what) {
  if (status < 0) throw OutputError(std::string("HDF5: cannot ") + what);
}

template <class T>
void scalar_attribute(hid_t where, const char* name, hid_t type, const T& value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a scalar dataspace");
  Handle attr(H5Acreate2(where, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "create an attribute");
  check(H5Awrite(attr.get(), type, &value), "write an attribute");
}

void string_attribute(hid_t where, const char* name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "copy the string type");
  check(H5Tset_size(type.get(), value.empty() ? 1 : value.size()), "size a string type");
  check(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), "pad a string type");
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a scalar dataspace");
  Handle attr(H5Acreate2(where, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
              "create an attribute");
  check(H5Awrite(attr.get(), type.get(), value.c_str()), "write an attribute");
}

/// Dataset of shape (n) or (n, cols) of `file_type` from `data` in `mem_type`, with its `units`.
void dataset(hid_t group, const char* name, hid_t file_type, hid_t mem_type, std::size_t n, std::size_t cols,
             const void* data, const char* units) {
  const std::array<hsize_t, 2> dims{static_cast<hsize_t>(n), static_cast<hsize_t>(cols)};
  Handle space(H5Screate_simple(cols > 1 ? 2 : 1, dims.data(), nullptr), H5Sclose, "create a dataspace");
  Handle set(H5Dcreate2(group, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
             (std::string("create the dataset ") + name).c_str());
  if (n > 0) check(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write a dataset");
  string_attribute(set.get(), "units", units);
}

void f64(hid_t g, const char* name, const std::vector<double>& v, const char* units) {
  dataset(g, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v.size(), 1, v.data(), units);
}
void u64(hid_t g, const char* name, const std::vector<std::uint64_t>& v) {
  dataset(g, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, v.size(), 1, v.data(), "-");
}

Handle group(hid_t file, const char* name, std::size_t count) {
  Handle g(H5Gcreate2(file, name, H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
           (std::string("create the group ") + name).c_str());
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
    dataset(g.get(), "position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 3, xyz.data(), "m");
  }
  {
    std::vector<std::int32_t> side(n);
    for (std::size_t k = 0; k < n; ++k) side[k] = w[k].wall;
    dataset(g.get(), "wall", H5T_STD_I32LE, H5T_NATIVE_INT32, n, 1, side.data(), "-");
    Handle set(H5Dopen2(g.get(), "wall", H5P_DEFAULT), H5Dclose, "open the dataset wall");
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
  try {
    // HDF5 prints its own error stack by default; we report through exceptions instead.
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    Handle f(H5Fcreate(file.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "create the file");
    const std::int32_t version = collision_statistics_format_version;
    scalar_attribute(f.get(), "format_version", H5T_NATIVE_INT32, version);
    string_attribute(f.get(), "sluice_version", SLUICE_VERSION);
    write_walls(f.get(), recorder.wall_impacts());
    write_pairs(f.get(), recorder.pair_impacts());
    write_counts(f.get(), recorder, final_store);
    check(H5Fflush(f.get(), H5F_SCOPE_LOCAL), "flush the file");
  } catch (const OutputError& e) {
    throw OutputError(file.string() + ": " + e.what());
  }
}

}  // namespace sluice
