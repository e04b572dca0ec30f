// HDF5 writing helpers: see hdf5_writer.hpp.
#include "solver/io/hdf5_writer.hpp"

#include <vector>

namespace sluice::h5 {

void check(herr_t status, const char* what) {
  if (status < 0) throw OutputError(std::string("HDF5: cannot ") + what);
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

Handle untimed(hid_t property_class) {
  Handle p(H5Pcreate(property_class), H5Pclose, "create a property list");
  check(H5Pset_obj_track_times(p.get(), 0), "switch off the object time stamps");
  return p;
}

Handle group(hid_t where, const char* name) {
  const Handle gcpl = untimed(H5P_GROUP_CREATE);
  return Handle(H5Gcreate2(where, name, H5P_DEFAULT, gcpl.get(), H5P_DEFAULT), H5Gclose,
                (std::string("create the group ") + name).c_str());
}

Handle dataset(hid_t where, const char* name, hid_t file_type, hid_t mem_type, std::initializer_list<hsize_t> shape,
               const void* data, const char* units) {
  const std::vector<hsize_t> dims(shape);
  hsize_t total = 1;
  for (const hsize_t d : dims) total *= d;
  Handle space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), nullptr), H5Sclose, "create a dataspace");
  const Handle dcpl = untimed(H5P_DATASET_CREATE);
  Handle set(H5Dcreate2(where, name, file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT), H5Dclose,
             (std::string("create the dataset ") + name).c_str());
  if (total > 0) check(H5Dwrite(set.get(), mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, data), "write a dataset");
  if (units) string_attribute(set.get(), "units", units);
  return set;
}

Handle rows_dataset(hid_t where, const char* name, hid_t file_type, hid_t mem_type, std::size_t n, std::size_t cols,
                    const void* data, const char* units) {
  const auto rows = static_cast<hsize_t>(n);
  if (cols == 1) return dataset(where, name, file_type, mem_type, {rows}, data, units);
  return dataset(where, name, file_type, mem_type, {rows, static_cast<hsize_t>(cols)}, data, units);
}

}  // namespace sluice::h5
