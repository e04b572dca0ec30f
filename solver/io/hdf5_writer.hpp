// The HDF5 (1.10 C API) writing helpers shared by the output files (hdf5_snapshot.cpp,
// collision_statistics_writer.cpp, trajectory_recorder.cpp): an RAII handle, so that an error
// path closes what it opened; scalar and string attributes; datasets of rank 1 to 3 with an
// optional `units` attribute; and the file frame (create, write, flush, atomic replacement) whose
// errors name the file. Every failure throws OutputError ("FILE: HDF5: cannot WHAT").
#pragma once

#include <cstddef>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <system_error>
#include <utility>

#include <hdf5.h>

#include "solver/io/atomic_file.hpp"
#include "solver/io/hdf5_snapshot.hpp"

namespace sluice::h5 {

/// Throws OutputError("HDF5: cannot <what>") if `status` is an HDF5 failure (negative).
void check(herr_t status, const char* what);

/// Owns one HDF5 identifier and closes it with the matching H5?close.
class Handle {
 public:
  using Closer = herr_t (*)(hid_t);
  Handle(hid_t id, Closer close, const char* what) : id_(id), close_(close) {
    if (id_ < 0) throw OutputError(std::string("HDF5: cannot ") + what);
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, -1)), close_(o.close_) {}
  Handle& operator=(Handle&&) = delete;
  ~Handle() {
    if (id_ >= 0) close_(id_);
  }
  [[nodiscard]] hid_t get() const noexcept { return id_; }

 private:
  hid_t id_;
  Closer close_;
};

/// A scalar attribute `name` of `type` (in the file and in memory) holding `value`.
template <class T>
void scalar_attribute(hid_t where, const char* name, hid_t type, const T& value) {
  Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a scalar dataspace");
  Handle attr(H5Acreate2(where, name, type, space.get(), H5P_DEFAULT, H5P_DEFAULT), H5Aclose, "create an attribute");
  check(H5Awrite(attr.get(), type, &value), "write an attribute");
}

/// A fixed-length, null-terminated string attribute (at least one byte long).
void string_attribute(hid_t where, const char* name, const std::string& value);

/// An object creation property list of `property_class` (H5P_GROUP_CREATE, H5P_DATASET_CREATE,
/// H5P_FILE_CREATE for the root group) without modification-time stamps: a file's bytes then
/// depend on its content only, so that two runs that compute the same write the same files.
Handle untimed(hid_t property_class);

/// A new group `name` in `where`.
Handle group(hid_t where, const char* name);

/// A dataset of the given shape (rank 1 to 3) of `file_type`, written from `data` in `mem_type`
/// (nothing written when the shape holds no element), with a string attribute `units` unless null.
/// Returns the open dataset, for further attributes.
Handle dataset(hid_t where, const char* name, hid_t file_type, hid_t mem_type, std::initializer_list<hsize_t> shape,
               const void* data, const char* units = nullptr);

/// dataset() of shape (n) when cols == 1, else (n, cols): a column or a table of rows.
Handle rows_dataset(hid_t where, const char* name, hid_t file_type, hid_t mem_type, std::size_t n, std::size_t cols,
                    const void* data, const char* units = nullptr);

/// Creates `file` (replacing any file of that name) atomically: writes its content with
/// `write(file id)` into temporary_of(file), closes it and commits it (atomic_file.hpp), so that
/// `file` is at every instant either absent, its previous version or complete. HDF5's own error
/// printing is switched off (errors are reported by exceptions); any OutputError is rethrown with
/// the file name in front.
template <class Write>
void write_file(const std::filesystem::path& file, Write&& write) {
  const std::filesystem::path tmp = temporary_of(file);
  try {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    {
      const Handle fcpl = untimed(H5P_FILE_CREATE);
      Handle f(H5Fcreate(tmp.string().c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose, "create the file");
      std::forward<Write>(write)(f.get());
      check(H5Fflush(f.get(), H5F_SCOPE_LOCAL), "flush the file");
    }
    commit_file(tmp, file);
  } catch (const OutputError& e) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw OutputError(file.string() + ": " + e.what());
  }
}

}  // namespace sluice::h5
