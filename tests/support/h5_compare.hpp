// Bitwise comparison of two HDF5 files in the output tests: the same objects (groups and
// datasets, by path), and for every dataset and every attribute of every object the same type
// size, shape and raw bytes. Returns the first difference as text (empty: identical data).
// Object header timestamps and the file layout are not compared (HDF5 records creation times).
#pragma once

#include <cstring>
#include <string>
#include <vector>

#include <hdf5.h>

namespace sluice::testing {

namespace h5cmp_detail {

inline herr_t collect(hid_t, const char* name, const H5O_info_t*, void* data) {
  static_cast<std::vector<std::string>*>(data)->emplace_back(name);
  return 0;
}

/// Raw bytes of a dataset or attribute, with its type size and shape as a prefix.
inline std::string raw(hid_t obj, bool attribute) {
  const hid_t type = attribute ? H5Aget_type(obj) : H5Dget_type(obj);
  const hid_t space = attribute ? H5Aget_space(obj) : H5Dget_space(obj);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank > 0 ? rank : 0));
  if (rank > 0) H5Sget_simple_extent_dims(space, dims.data(), nullptr);
  const std::size_t size = H5Tget_size(type);
  // Appended piece by piece (GCC 12's -Wrestrict misreads "literal" + std::string, bug 105329).
  std::string out = "size ";
  out.append(std::to_string(size)).append(" shape");
  for (hsize_t d : dims) out.append(" ").append(std::to_string(d));
  out += ":";
  std::string bytes(size * static_cast<std::size_t>(n), '\0');
  if (n > 0) {
    if (attribute) H5Aread(obj, type, bytes.data());
    else H5Dread(obj, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
  }
  H5Sclose(space);
  H5Tclose(type);
  return out + bytes;
}

inline std::vector<std::pair<std::string, std::string>> attributes(hid_t file, const std::string& path) {
  std::vector<std::pair<std::string, std::string>> v;
  H5O_info_t info;
  if (H5Oget_info_by_name2(file, path.c_str(), &info, H5O_INFO_NUM_ATTRS, H5P_DEFAULT) < 0) return v;
  for (hsize_t k = 0; k < info.num_attrs; ++k) {
    const hid_t a = H5Aopen_by_idx(file, path.c_str(), H5_INDEX_NAME, H5_ITER_INC, k, H5P_DEFAULT, H5P_DEFAULT);
    if (a < 0) continue;
    char name[256] = {0};
    H5Aget_name(a, sizeof(name) - 1, name);
    v.emplace_back(name, raw(a, true));
    H5Aclose(a);
  }
  return v;
}

}  // namespace h5cmp_detail

inline std::string compare_h5(const std::string& a, const std::string& b) {
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t fa = H5Fopen(a.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  const hid_t fb = H5Fopen(b.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  std::string diff;
  if (fa < 0 || fb < 0) diff = "cannot open " + (fa < 0 ? a : b);
  std::vector<std::string> oa, ob;
  if (diff.empty()) {
    H5Ovisit2(fa, H5_INDEX_NAME, H5_ITER_INC, h5cmp_detail::collect, &oa, H5O_INFO_BASIC);
    H5Ovisit2(fb, H5_INDEX_NAME, H5_ITER_INC, h5cmp_detail::collect, &ob, H5O_INFO_BASIC);
    if (oa != ob) diff = "different objects";
  }
  for (std::size_t k = 0; diff.empty() && k < oa.size(); ++k) {
    const std::string& path = oa[k];
    if (h5cmp_detail::attributes(fa, path) != h5cmp_detail::attributes(fb, path)) diff = "attributes of " + path;
    H5O_info_t info;
    H5Oget_info_by_name2(fa, path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT);
    if (diff.empty() && info.type == H5O_TYPE_DATASET) {
      const hid_t da = H5Dopen2(fa, path.c_str(), H5P_DEFAULT);
      const hid_t db = H5Dopen2(fb, path.c_str(), H5P_DEFAULT);
      if (h5cmp_detail::raw(da, false) != h5cmp_detail::raw(db, false)) diff = "dataset " + path;
      H5Dclose(da);
      H5Dclose(db);
    }
  }
  if (fa >= 0) H5Fclose(fa);
  if (fb >= 0) H5Fclose(fb);
  return diff;
}

}  // namespace sluice::testing
