// TrajectoryRecorder and the trajectories.h5 writer: see trajectory_recorder.hpp. Every HDF5 handle
// is owned by a small RAII wrapper so that an error path closes what it opened (hdf5_snapshot.cpp
// keeps its helpers private, hence these local ones).
#include "solver/io/trajectory_recorder.hpp"

#include <algorithm>
#include <initializer_list>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <hdf5.h>

#include "solver/io/hdf5_snapshot.hpp"

namespace sluice {

namespace {

constexpr std::size_t kAbsent = std::numeric_limits<std::size_t>::max();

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

/// Dataset of the given shape (rank 1 to 3) from `data`, with its `units`.
void dataset(hid_t where, const char* name, hid_t file_type, hid_t mem_type, std::initializer_list<hsize_t> shape,
             const void* data, const char* units) {
  const std::vector<hsize_t> dims(shape);
  hsize_t total = 1;
  for (const hsize_t d : dims) total *= d;
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose, "create a dataspace");
  Handle set(H5Dcreate2(where, name, file_type, space.get(), H5P_DEFAULT, H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
             (std::string("create the dataset ") + name).c_str());
  if (total > 0) check(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write a dataset");
  string_attribute(set.get(), "units", units);
}

}  // namespace

TrajectoryRecorder::TrajectoryRecorder(std::vector<std::uint64_t> ids)
    : ids_(std::move(ids)), index_(ids_.size(), kAbsent) {
  slot_.reserve(ids_.size());
  for (std::size_t k = 0; k < ids_.size(); ++k)
    if (!slot_.emplace(ids_[k], k).second)
      throw std::invalid_argument("TrajectoryRecorder: particle id " + std::to_string(ids_[k]) + " is listed twice");
}

void TrajectoryRecorder::reserve(std::size_t samples) {
  time_.reserve(samples);
  pos_.reserve(3 * samples * ids_.size());
  vel_.reserve(3 * samples * ids_.size());
}

void TrajectoryRecorder::relocate(const ParticleStore& s) {
  std::fill(index_.begin(), index_.end(), kAbsent);
  for (std::size_t i = 0; i < s.size(); ++i)
    if (const auto it = slot_.find(s.id[i]); it != slot_.end()) index_[it->second] = i;
}

void TrajectoryRecorder::sample(double t, const ParticleStore& s) {
  // The cached indices hold while the store keeps its order; an absent id forces the check too,
  // since it may have been inserted meanwhile.
  bool valid = true;
  for (std::size_t k = 0; k < ids_.size() && valid; ++k)
    valid = index_[k] < s.size() && s.id[index_[k]] == ids_[k];
  if (!valid) relocate(s);
  time_.push_back(t);
  constexpr double nan = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < ids_.size(); ++k) {
    const std::size_t i = index_[k];
    const Vec3d x = i == kAbsent ? Vec3d{nan, nan, nan} : s.position(i);
    const Vec3d u = i == kAbsent ? Vec3d{nan, nan, nan} : s.velocity(i);
    for (int a = 0; a < 3; ++a) {
      pos_.push_back(x[a]);
      vel_.push_back(u[a]);
    }
  }
}

void TrajectoryRecorder::write(const std::filesystem::path& file) const {
  try {
    // HDF5 prints its own error stack by default; we report through exceptions instead.
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    Handle f(H5Fcreate(file.string().c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT), H5Fclose, "create the file");
    const std::int32_t version = trajectory_format_version;
    scalar_attribute(f.get(), "format_version", H5T_NATIVE_INT32, version);
    string_attribute(f.get(), "sluice_version", SLUICE_VERSION);
    const std::uint64_t m = time_.size(), k = ids_.size();
    scalar_attribute(f.get(), "samples", H5T_NATIVE_UINT64, m);
    scalar_attribute(f.get(), "particles", H5T_NATIVE_UINT64, k);
    dataset(f.get(), "time", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {m}, time_.data(), "s");
    dataset(f.get(), "id", H5T_STD_U64LE, H5T_NATIVE_UINT64, {k}, ids_.data(), "-");
    dataset(f.get(), "position", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {m, k, 3}, pos_.data(), "m");
    dataset(f.get(), "velocity", H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, {m, k, 3}, vel_.data(), "m/s");
    check(H5Fflush(f.get(), H5F_SCOPE_LOCAL), "flush the file");
  } catch (const OutputError& e) {
    throw OutputError(file.string() + ": " + e.what());
  }
}

}  // namespace sluice
