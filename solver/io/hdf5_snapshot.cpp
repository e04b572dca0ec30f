// HDF5 snapshot writer: see hdf5_snapshot.hpp. Every HDF5 handle is owned by a small RAII
// wrapper so that an error path closes what it opened.
#include "solver/io/hdf5_snapshot.hpp"

#include <array>
#include <cstring>
#include <numeric>
#include <string>
#include <utility>

#include <hdf5.h>

#include "solver/fluid/fluid_solver.hpp"

namespace sluice {

namespace {

/// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer close, const char* what) : id_(id), close_(close) {
    if (id_ < 0) throw OutputError(std::string("HDF5: cannot ") + what);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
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
void attribute(hid_t where, const char* name, hid_t type, const T& value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a scalar dataspace");
  Handle attr(H5Acreate2(where, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "create an attribute");
  check(H5Awrite(attr.get(), type, &value), "write an attribute");
}

void string_attribute(hid_t where, const char* name, const std::string& value) {
  Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "copy the string type");
  check(H5Tset_size(type.get(), std::max<std::size_t>(1, value.size())), "size a string type");
  check(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), "pad a string type");
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a scalar dataspace");
  Handle attr(H5Acreate2(where, name, type.get(), space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
              "create an attribute");
  check(H5Awrite(attr.get(), type.get(), value.c_str()), "write an attribute");
}

/// Dataset of shape (n) or (n, cols) of `file_type`, written from `data` in `mem_type`.
void dataset(hid_t group, const char* name, hid_t file_type, hid_t mem_type, std::size_t n, std::size_t cols,
             const void* data) {
  const std::array<hsize_t, 2> dims{static_cast<hsize_t>(n), static_cast<hsize_t>(cols)};
  Handle space(H5Screate_simple(cols > 1 ? 2 : 1, dims.data(), nullptr), H5Sclose, "create a dataspace");
  Handle set(H5Dcreate2(group, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
             "create a dataset");
  if (n > 0) check(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write a dataset");
}

/// Interleaves a SoA vector field into N x 3 row-major order.
const double* interleave(const std::array<std::vector<double>, 3>& f, std::size_t n, std::vector<double>& buf) {
  buf.resize(3 * n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) buf[3 * i + static_cast<std::size_t>(k)] = f[static_cast<std::size_t>(k)][i];
  return buf.data();
}

void write_particles(hid_t file, const ParticleStore& s, std::vector<double>& scratch) {
  const std::size_t n = s.size();
  Handle g(H5Gcreate2(file, "particles", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose,
           "create the particles group");
  const std::uint64_t count = n;
  attribute(g.get(), "count", H5T_NATIVE_UINT64, count);
  dataset(g.get(), "id", H5T_STD_U64LE, H5T_NATIVE_UINT64, n, 1, s.id.data());
  dataset(g.get(), "position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 3, interleave(s.x, n, scratch));
  dataset(g.get(), "velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 3, interleave(s.u, n, scratch));
  if (s.fields().omega)
    dataset(g.get(), "angular_velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 3, interleave(s.omega, n, scratch));
  dataset(g.get(), "diameter", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 1, s.d.data());
  // The connectivity 0..N-1 is the same in every file, but XDMF's Polyvertex topology needs it as
  // a dataset; 8 bytes per particle is small next to the 80 of the state.
  std::vector<std::int64_t> conn(n);
  std::iota(conn.begin(), conn.end(), std::int64_t{0});
  dataset(g.get(), "connectivity", H5T_STD_I64LE, H5T_NATIVE_INT64, n, 1, conn.data());
}

void write_fluid(hid_t file, const fluid::FluidSolver& fs, std::vector<double>& scratch) {
  const fluid::Grid& grid = fs.grid();
  const fluid::FluidFields& f = fs.fields();
  const auto n = static_cast<std::size_t>(grid.cells());
  Handle g(H5Gcreate2(file, "fluid", H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Gclose, "create the fluid group");
  const std::int32_t dim = grid.dim();
  attribute(g.get(), "dim", H5T_NATIVE_INT32, dim);
  {
    const std::array<std::uint64_t, 3> cells{static_cast<std::uint64_t>(grid.n(0)), static_cast<std::uint64_t>(grid.n(1)),
                                             static_cast<std::uint64_t>(grid.n(2))};
    const hsize_t three = 3;
    Handle space(H5Screate_simple(1, &three, nullptr), H5Sclose, "create a dataspace");
    Handle attr(H5Acreate2(g.get(), "cells", H5T_STD_U64LE, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose,
                "create an attribute");
    check(H5Awrite(attr.get(), H5T_NATIVE_UINT64, cells.data()), "write an attribute");
  }
  const bool turbulent = std::holds_alternative<fluid::KEpsilon>(fs.turbulence());
  string_attribute(g.get(), "turbulence", turbulent ? "k_epsilon" : "laminar");
  static constexpr const char* face_names[3] = {"x_faces", "y_faces", "z_faces"};
  for (int d = 0; d < 3; ++d) {
    std::vector<double> xf(static_cast<std::size_t>(grid.n(d)) + 1);
    for (int i = 0; i <= grid.n(d); ++i) xf[static_cast<std::size_t>(i)] = grid.face(d, i);
    dataset(g.get(), face_names[d], H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, xf.size(), 1, xf.data());
  }
  // Velocity as (cells, 3) rows (u, v, w); a 2D solver keeps only u and v, w is written as 0.
  scratch.assign(3 * n, 0.0);
  for (int d = 0; d < grid.dim(); ++d)
    for (std::size_t c = 0; c < n; ++c) scratch[3 * c + static_cast<std::size_t>(d)] = f.u[static_cast<std::size_t>(d)][c];
  dataset(g.get(), "velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 3, scratch.data());
  dataset(g.get(), "pressure", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 1, f.p.data());
  dataset(g.get(), "alpha_f", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 1, f.alpha.data());
  std::vector<std::uint8_t> mask(n);
  for (std::size_t c = 0; c < n; ++c) mask[c] = fs.topology().solid(static_cast<int>(c)) ? 0 : 1;
  dataset(g.get(), "mask", H5T_STD_U8LE, H5T_NATIVE_UINT8, n, 1, mask.data());
  if (const auto* ke = std::get_if<fluid::KEpsilon>(&fs.turbulence())) {
    dataset(g.get(), "k", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 1, ke->k().data());
    dataset(g.get(), "epsilon", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 1, ke->epsilon().data());
    dataset(g.get(), "mu_t", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, n, 1, ke->eddy_viscosity().data());
  }
}

}  // namespace

void write_snapshot(const std::filesystem::path& file, const SnapshotContent& content, double time, std::uint64_t step,
                    std::vector<double>& scratch) {
  // HDF5 prints its own error stack by default; we report through exceptions instead.
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  Handle f(H5Fcreate(file.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose,
           ("create " + file.string()).c_str());
  const std::int32_t version = output_format_version;
  attribute(f.get(), "format_version", H5T_NATIVE_INT32, version);
  string_attribute(f.get(), "sluice_version", SLUICE_VERSION);
  attribute(f.get(), "time", H5T_NATIVE_DOUBLE, time);
  attribute(f.get(), "step", H5T_NATIVE_UINT64, step);
  if (content.particles) write_particles(f.get(), *content.particles, scratch);
  if (content.fluid) write_fluid(f.get(), *content.fluid, scratch);
  check(H5Fflush(f.get(), H5F_SCOPE_LOCAL), "flush the file");
}

void write_particle_snapshot(const std::filesystem::path& file, const ParticleStore& s, double time,
                             std::uint64_t step, std::vector<double>& scratch) {
  write_snapshot(file, SnapshotContent{&s, nullptr}, time, step, scratch);
}

}  // namespace sluice
