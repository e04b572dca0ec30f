// Checkpoint files: see checkpoint.hpp.
#include "solver/io/checkpoint.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>
#include <vector>

#include <hdf5.h>

#include "solver/io/hdf5_writer.hpp"

namespace sluice {

namespace {

/// fsync of a file or folder; throws OutputError naming it.
void sync_path(const std::filesystem::path& p, bool directory) {
  const int fd = ::open(p.c_str(), directory ? (O_RDONLY | O_DIRECTORY) : O_RDONLY);
  if (fd < 0) throw OutputError(p.string() + ": cannot open to sync: " + std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) throw OutputError(p.string() + ": cannot sync: " + std::strerror(err));
}

/// A dataset at `path` (intermediate groups created as needed).
h5::Handle create_dataset(hid_t file, const std::string& path, hid_t type, hid_t space) {
  h5::Handle lcpl(H5Pcreate(H5P_LINK_CREATE), H5Pclose, "create a link property list");
  h5::check(H5Pset_create_intermediate_group(lcpl.get(), 1), "set intermediate groups");
  return h5::Handle(H5Dcreate2(file, path.c_str(), type, space, lcpl.get(), H5P_DEFAULT, H5P_DEFAULT), H5Dclose,
                    ("create the dataset " + path).c_str());
}

template <class T>
void write_array(hid_t file, const std::string& path, hid_t file_type, hid_t mem_type, const std::vector<T>& v) {
  const hsize_t n = v.size();
  h5::Handle space(H5Screate_simple(1, &n, nullptr), H5Sclose, "create a dataspace");
  h5::Handle set = create_dataset(file, path, file_type, space.get());
  if (n > 0) h5::check(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()), "write a dataset");
}

void write_text(hid_t file, const std::string& path, const std::string& v) {
  h5::Handle type(H5Tcopy(H5T_C_S1), H5Tclose, "copy the string type");
  h5::check(H5Tset_size(type.get(), v.empty() ? 1 : v.size()), "size a string type");
  h5::check(H5Tset_strpad(type.get(), H5T_STR_NULLTERM), "pad a string type");
  h5::Handle space(H5Screate(H5S_SCALAR), H5Sclose, "create a scalar dataspace");
  h5::Handle set = create_dataset(file, path, type.get(), space.get());
  h5::check(H5Dwrite(set.get(), type.get(), H5S_ALL, H5S_ALL, H5P_DEFAULT, v.c_str()), "write a dataset");
}

struct Reader {
  StateArchive* a;
  std::string error;
};

herr_t read_object(hid_t file, const char* name, const H5O_info_t* info, void* data) {
  auto& r = *static_cast<Reader*>(data);
  if (info->type != H5O_TYPE_DATASET) return 0;
  const hid_t set = H5Dopen2(file, name, H5P_DEFAULT);
  if (set < 0) {
    r.error = std::string("cannot open the dataset ") + name;
    return -1;
  }
  const hid_t type = H5Dget_type(set);
  const hid_t space = H5Dget_space(set);
  const hssize_t n = H5Sget_simple_extent_npoints(space);
  herr_t rc = 0;
  const H5T_class_t cls = H5Tget_class(type);
  if (cls == H5T_FLOAT) {
    std::vector<double>& v = r.a->f64[name];
    v.resize(static_cast<std::size_t>(n));
    if (n > 0) rc = H5Dread(set, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  } else if (cls == H5T_INTEGER) {
    std::vector<std::uint64_t>& v = r.a->u64[name];
    v.resize(static_cast<std::size_t>(n));
    if (n > 0) rc = H5Dread(set, H5T_NATIVE_UINT64, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  } else if (cls == H5T_STRING && H5Tis_variable_str(type) == 0) {
    std::string v(H5Tget_size(type), '\0');
    rc = H5Dread(set, type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
    r.a->text[name] = v.substr(0, v.find('\0'));
  } else {
    r.error = std::string("the dataset ") + name + " has a type a checkpoint does not use";
    rc = -1;
  }
  if (rc < 0 && r.error.empty()) r.error = std::string("cannot read the dataset ") + name;
  H5Sclose(space);
  H5Tclose(type);
  H5Dclose(set);
  return rc < 0 ? -1 : 0;
}

}  // namespace

void write_checkpoint(const std::filesystem::path& file, const StateArchive& a) {
  // Appended piece by piece (GCC 12's -Wrestrict misreads "literal" + std::string, bug 105329).
  std::string tmp_name = ".";
  tmp_name.append(file.filename().string()).append(".tmp");
  const std::filesystem::path tmp = file.parent_path() / tmp_name;
  h5::write_file(tmp, [&](hid_t f) {
    h5::scalar_attribute(f, "format_version", H5T_NATIVE_INT32, static_cast<std::int32_t>(checkpoint_format_version));
    h5::string_attribute(f, "sluice_version", SLUICE_VERSION);
    for (const auto& [name, v] : a.f64) write_array(f, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, v);
    for (const auto& [name, v] : a.u64) write_array(f, name, H5T_STD_U64LE, H5T_NATIVE_UINT64, v);
    for (const auto& [name, v] : a.text) write_text(f, name, v);
  });
  sync_path(tmp, false);
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) throw OutputError(file.string() + ": cannot rename the new checkpoint into place: " + ec.message());
  sync_path(file.parent_path().empty() ? std::filesystem::path(".") : file.parent_path(), true);
}

StateArchive read_checkpoint(const std::filesystem::path& file) {
  const std::string where = file.string() + ": error: ";
  H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
  if (H5Fis_hdf5(file.c_str()) <= 0) throw CheckpointError(where + "not an HDF5 file (not a sluice checkpoint)");
  const hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw CheckpointError(where + "cannot open the HDF5 file");
  std::int32_t version = -1;
  bool versioned = false;
  if (H5Aexists(f, "format_version") > 0) {
    const hid_t at = H5Aopen(f, "format_version", H5P_DEFAULT);
    versioned = at >= 0 && H5Aread(at, H5T_NATIVE_INT32, &version) >= 0;
    if (at >= 0) H5Aclose(at);
  }
  StateArchive a;
  Reader r{&a, {}};
  const bool is_checkpoint = versioned && H5Lexists(f, "meta", H5P_DEFAULT) > 0;
  const herr_t rc = is_checkpoint && version == checkpoint_format_version
                        ? H5Ovisit2(f, H5_INDEX_NAME, H5_ITER_INC, read_object, &r, H5O_INFO_BASIC)
                        : 0;
  H5Fclose(f);
  if (!is_checkpoint) throw CheckpointError(where + "not a sluice checkpoint (no format_version and /meta)");
  if (version != checkpoint_format_version)
    throw CheckpointError(where + "checkpoint format version " + std::to_string(version) + ", this sluice reads version " +
                          std::to_string(checkpoint_format_version));
  if (rc < 0) throw CheckpointError(where + (r.error.empty() ? std::string("cannot read the file") : r.error));
  return a;
}

}  // namespace sluice
