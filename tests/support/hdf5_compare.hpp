// Bitwise comparison of HDF5 files (tests of thread-count independence and of crash-safe
// output): every dataset and attribute of a file, read back in its file type, as raw bytes keyed
// by object path, so that two files compare equal exactly when they hold the same bits.
#pragma once

#include <cstddef>
#include <filesystem>
#include <map>
#include <string>
#include <vector>

#include <hdf5.h>

namespace sluice::testing {

/// Path ("/group/dataset", "/group@attribute") -> "dims|bytes" of every dataset and attribute.
using H5Contents = std::map<std::string, std::string>;

namespace detail {

inline std::string dims_text(hid_t space) {
  const int rank = H5Sget_simple_extent_ndims(space);
  std::vector<hsize_t> d(static_cast<std::size_t>(rank > 0 ? rank : 0));
  if (rank > 0) H5Sget_simple_extent_dims(space, d.data(), nullptr);
  std::string s;
  for (const hsize_t v : d) s += std::to_string(v) + ",";
  return s + "|";
}

inline herr_t add_attribute(hid_t obj, const char* name, const H5A_info_t*, void* data) {
  auto& out = *static_cast<std::pair<H5Contents*, std::string>*>(data);
  const hid_t a = H5Aopen(obj, name, H5P_DEFAULT);
  if (a < 0) return -1;
  const hid_t t = H5Aget_type(a), sp = H5Aget_space(a);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp));
  std::string bytes(n * H5Tget_size(t), '\0');
  const herr_t st = n > 0 ? H5Aread(a, t, bytes.data()) : 0;
  (*out.first)[out.second + "@" + name] = dims_text(sp) + bytes;
  H5Sclose(sp);
  H5Tclose(t);
  H5Aclose(a);
  return st < 0 ? -1 : 0;
}

inline herr_t add_object(hid_t root, const char* name, const H5O_info_t* info, void* data) {
  auto* out = static_cast<H5Contents*>(data);
  const std::string path = std::string("/") + (std::string(name) == "." ? "" : name);
  const hid_t obj = H5Oopen(root, name, H5P_DEFAULT);
  if (obj < 0) return -1;
  std::pair<H5Contents*, std::string> ctx{out, path};
  hsize_t idx = 0;
  herr_t st = H5Aiterate2(obj, H5_INDEX_NAME, H5_ITER_INC, &idx, add_attribute, &ctx);
  if (st >= 0 && info->type == H5O_TYPE_DATASET) {
    const hid_t t = H5Dget_type(obj), sp = H5Dget_space(obj);
    const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp));
    std::string bytes(n * H5Tget_size(t), '\0');
    if (n > 0) st = H5Dread(obj, t, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes.data());
    (*out)[path] = dims_text(sp) + bytes;
    H5Sclose(sp);
    H5Tclose(t);
  } else if (info->type == H5O_TYPE_GROUP) {
    (*out)[path + "/"] = "group";
  }
  H5Oclose(obj);
  return st < 0 ? -1 : 0;
}

}  // namespace detail

/// Every dataset and attribute of `file`; `ok` false if the file does not open or an object
/// cannot be read.
inline H5Contents h5_contents(const std::filesystem::path& file, bool& ok) {
  H5Contents out;
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  ok = f >= 0;
  if (!ok) return out;
  ok = H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, detail::add_object, &out, H5O_INFO_BASIC) >= 0;
  H5Fclose(f);
  return out;
}

/// The first path at which two contents differ ("" when equal).
inline std::string first_difference(const H5Contents& a, const H5Contents& b) {
  for (const auto& [k, v] : a) {
    const auto it = b.find(k);
    if (it == b.end()) return k + " (only in the first)";
    if (it->second != v) return k;
  }
  for (const auto& [k, v] : b)
    if (!a.count(k)) return k + " (only in the second)";
  return {};
}

/// "" when files a and b hold the same datasets and attributes bit for bit, else what differs first.
inline std::string compare_h5(const std::filesystem::path& a, const std::filesystem::path& b) {
  bool ok_a = false, ok_b = false;
  const H5Contents ca = h5_contents(a, ok_a), cb = h5_contents(b, ok_b);
  if (!ok_a || !ok_b) return "cannot read " + (ok_a ? b : a).string();
  return first_difference(ca, cb);
}

}  // namespace sluice::testing
