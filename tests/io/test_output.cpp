// HDF5 snapshot round trip (written by us, read back with the HDF5 C API: same values, the
// documented shapes and types) and the XDMF index structure.
#include <doctest/doctest.h>

#include <fstream>
#include <sstream>

#include <hdf5.h>

#include "solver/io/hdf5_snapshot.hpp"
#include "solver/io/output_writer.hpp"
#include "solver/io/xdmf_index.hpp"
#include "tests/support/hdf5_read.hpp"
#include "tests/support/temp_dir.hpp"

using namespace sluice;
using namespace sluice::testing;

namespace {

ParticleStore sample_store(bool omega, std::size_t n) {
  ParticleStore s(FieldSet{omega, false});
  for (std::size_t i = 0; i < n; ++i) {
    const double a = static_cast<double>(i);
    s.push_back(1000 + 7 * i, {0.1 * a, 0.2 * a + 1e-3, -0.3 * a}, {a, -a, 0.5 * a}, 1e-3 + 1e-6 * a,
                {0.01 * a, 0.02 * a, 0.03 * a});
  }
  return s;
}

struct Dataset {
  std::vector<hsize_t> dims;
  H5T_class_t cls = H5T_NO_CLASS;
  std::size_t size = 0;  // bytes per element
  H5T_sign_t sign = H5T_SGN_ERROR;
};

Dataset info(hid_t file, const char* path) {
  Dataset d;
  const hid_t set = H5Dopen2(file, path, H5P_DEFAULT);
  REQUIRE(set >= 0);
  const hid_t space = H5Dget_space(set);
  const int rank = H5Sget_simple_extent_ndims(space);
  d.dims.resize(static_cast<std::size_t>(rank));
  H5Sget_simple_extent_dims(space, d.dims.data(), nullptr);
  const hid_t type = H5Dget_type(set);
  d.cls = H5Tget_class(type);
  d.size = H5Tget_size(type);
  if (d.cls == H5T_INTEGER) d.sign = H5Tget_sign(type);
  H5Tclose(type);
  H5Sclose(space);
  H5Dclose(set);
  return d;
}

}  // namespace

TEST_CASE("hdf5 snapshot: round trip of every dataset, with the documented shapes and types") {
  testing::TempDir dir("h5");
  const std::size_t n = 17;
  const ParticleStore s = sample_store(true, n);
  std::vector<double> scratch;
  const auto file = dir.path() / "snap.h5";
  write_particle_snapshot(file, s, 0.125, 42, scratch);

  const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  CHECK(attribute<double>(f, "time", H5T_NATIVE_DOUBLE) == 0.125);
  CHECK(attribute<std::uint64_t>(f, "step", H5T_NATIVE_UINT64) == 42);
  CHECK(attribute<std::int32_t>(f, "format_version", H5T_NATIVE_INT32) == output_format_version);
  {
    const hid_t a = H5Aopen(f, "sluice_version", H5P_DEFAULT);
    REQUIRE(a >= 0);
    const hid_t t = H5Aget_type(a);
    std::string v(H5Tget_size(t), '\0');
    H5Aread(a, t, v.data());
    CHECK(std::string(v.c_str()) == SLUICE_VERSION);
    H5Tclose(t);
    H5Aclose(a);
  }

  const Dataset id = info(f, "/particles/id");
  CHECK(id.dims == std::vector<hsize_t>{n});
  CHECK(id.cls == H5T_INTEGER);
  CHECK(id.size == 8);
  CHECK(id.sign == H5T_SGN_NONE);
  for (const char* name : {"/particles/position", "/particles/velocity", "/particles/angular_velocity"}) {
    const Dataset d = info(f, name);
    CHECK(d.dims == std::vector<hsize_t>{n, 3});
    CHECK(d.cls == H5T_FLOAT);
    CHECK(d.size == 8);
  }
  CHECK(info(f, "/particles/diameter").dims == std::vector<hsize_t>{n});
  const Dataset conn = info(f, "/particles/connectivity");
  CHECK(conn.dims == std::vector<hsize_t>{n});
  CHECK(conn.sign == H5T_SGN_2);

  // Values: written doubles come back bitwise (no conversion on the way).
  const auto ids = read<std::uint64_t>(f, "/particles/id", H5T_NATIVE_UINT64, n);
  const auto pos = read<double>(f, "/particles/position", H5T_NATIVE_DOUBLE, 3 * n);
  const auto vel = read<double>(f, "/particles/velocity", H5T_NATIVE_DOUBLE, 3 * n);
  const auto ang = read<double>(f, "/particles/angular_velocity", H5T_NATIVE_DOUBLE, 3 * n);
  const auto dia = read<double>(f, "/particles/diameter", H5T_NATIVE_DOUBLE, n);
  const auto con = read<std::int64_t>(f, "/particles/connectivity", H5T_NATIVE_INT64, n);
  for (std::size_t i = 0; i < n; ++i) {
    CHECK(ids[i] == s.id[i]);
    CHECK(dia[i] == s.d[i]);
    CHECK(con[i] == static_cast<std::int64_t>(i));
    for (std::size_t k = 0; k < 3; ++k) {
      CHECK(pos[3 * i + k] == s.x[k][i]);  // row i is particle i: (x, y, z)
      CHECK(vel[3 * i + k] == s.u[k][i]);
      CHECK(ang[3 * i + k] == s.omega[k][i]);
    }
  }
  H5Fclose(f);
}

TEST_CASE("hdf5 snapshot: no angular_velocity dataset when the scene has no rotation") {
  testing::TempDir dir("h5_norot");
  std::vector<double> scratch;
  const auto file = dir.path() / "snap.h5";
  write_particle_snapshot(file, sample_store(false, 3), 0.0, 0, scratch);
  const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  CHECK(H5Lexists(f, "/particles/velocity", H5P_DEFAULT) > 0);
  CHECK(H5Lexists(f, "/particles/angular_velocity", H5P_DEFAULT) == 0);
  H5Fclose(f);
}

TEST_CASE("xdmf: a temporal collection of Polyvertex grids with explicit connectivity") {
  XdmfIndex idx;
  idx.add({0.0, "particles_000000.h5", 5, true});
  idx.add({0.5, "particles_000001.h5", 5, false});
  const std::string x = idx.text();
  CHECK(x.find("<Xdmf Version=\"2.0\">") != std::string::npos);
  CHECK(x.find("GridType=\"Collection\" CollectionType=\"Temporal\"") != std::string::npos);
  CHECK(x.find("<Time Value=\"0.5\"/>") != std::string::npos);
  CHECK(x.find("TopologyType=\"Polyvertex\" NumberOfElements=\"5\" NodesPerElement=\"1\"") != std::string::npos);
  CHECK(x.find("particles_000001.h5:/particles/connectivity</DataItem>") != std::string::npos);
  CHECK(x.find("<Geometry GeometryType=\"XYZ\">") != std::string::npos);
  CHECK(x.find("Dimensions=\"5 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">particles_000000.h5:/particles/position")
        != std::string::npos);
  CHECK(x.find("Name=\"velocity\" AttributeType=\"Vector\" Center=\"Node\"") != std::string::npos);
  CHECK(x.find("Name=\"diameter\" AttributeType=\"Scalar\" Center=\"Node\"") != std::string::npos);
  // angular_velocity only in the member whose file has it.
  const auto first = x.find("particles_000000.h5:/particles/angular_velocity");
  CHECK(first != std::string::npos);
  CHECK(x.find("particles_000001.h5:/particles/angular_velocity") == std::string::npos);
  // Balanced: every opened Grid closed.
  std::size_t open = 0, close = 0;
  for (std::size_t p = x.find("<Grid "); p != std::string::npos; p = x.find("<Grid ", p + 1)) ++open;
  for (std::size_t p = x.find("</Grid>"); p != std::string::npos; p = x.find("</Grid>", p + 1)) ++close;
  CHECK(open == 3);
  CHECK(close == 3);
}

TEST_CASE("output writer: numbered snapshots and an index that names them") {
  testing::TempDir dir("writer");
  OutputWriter w(dir.path() / "nested" / "out");
  const ParticleStore s = sample_store(false, 4);
  w.snapshot(s, 0.0, 0);
  w.snapshot(s, 0.1, 10);
  CHECK(w.snapshots() == 2);
  CHECK(std::filesystem::exists(w.dir() / "snapshot_000000.h5"));
  CHECK(std::filesystem::exists(w.dir() / "snapshot_000001.h5"));
  std::ifstream in(w.dir() / "particles.xmf");
  std::stringstream text;
  text << in.rdbuf();
  CHECK(text.str() == w.index().text());
  CHECK(text.str().find("snapshot_000001.h5:/particles/position") != std::string::npos);
}
