// Reading HDF5 files back in the output tests (tests/io), with the HDF5 C API directly (not the
// writer's helpers, so that a writer bug cannot hide itself): a dataset's shape and values, and
// scalar and string attributes. Each opened object must exist (REQUIRE) and is closed again.
#pragma once

#include <doctest/doctest.h>

#include <cstddef>
#include <string>
#include <vector>

#include <hdf5.h>

namespace sluice::testing {

/// The dimensions of the dataset at `path`.
inline std::vector<hsize_t> dims_of(hid_t file, const char* path) {
  const hid_t set = H5Dopen2(file, path, H5P_DEFAULT);
  REQUIRE(set >= 0);
  const hid_t space = H5Dget_space(set);
  std::vector<hsize_t> d(static_cast<std::size_t>(H5Sget_simple_extent_ndims(space)));
  H5Sget_simple_extent_dims(space, d.data(), nullptr);
  H5Sclose(space);
  H5Dclose(set);
  return d;
}

/// The `n` values of the dataset at `path`, read as `mem_type` (nothing read when n = 0).
template <class T>
std::vector<T> read(hid_t file, const char* path, hid_t mem_type, std::size_t n) {
  std::vector<T> v(n);
  const hid_t set = H5Dopen2(file, path, H5P_DEFAULT);
  REQUIRE(set >= 0);
  if (n > 0) REQUIRE(H5Dread(set, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) >= 0);
  H5Dclose(set);
  return v;
}

/// The scalar attribute `name` of the object `where`, read as `mem_type`.
template <class T>
T attribute(hid_t where, const char* name, hid_t mem_type) {
  T v{};
  const hid_t a = H5Aopen(where, name, H5P_DEFAULT);
  REQUIRE(a >= 0);
  REQUIRE(H5Aread(a, mem_type, &v) >= 0);
  H5Aclose(a);
  return v;
}

/// The string attribute `name` of the object at `object` (e.g. "/" or "/time"), up to its first NUL.
inline std::string string_attribute(hid_t file, const char* object, const char* name) {
  const hid_t a = H5Aopen_by_name(file, object, name, H5P_DEFAULT, H5P_DEFAULT);
  REQUIRE(a >= 0);
  const hid_t t = H5Aget_type(a);
  std::string v(H5Tget_size(t), '\0');
  REQUIRE(H5Aread(a, t, v.data()) >= 0);
  H5Tclose(t);
  H5Aclose(a);
  return v.substr(0, v.find('\0'));
}

}  // namespace sluice::testing
