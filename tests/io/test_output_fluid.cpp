// Fluid fields in the snapshot files: HDF5 round trip (values bitwise, documented shapes, types
// and attributes) and the structure of fluid.xmf (mesh type, z-y-x dimension order, Cell
// attributes). ParaView 5.11 reading these files was checked by hand (see xdmf_index.hpp).
#include <doctest/doctest.h>

#include <fstream>
#include <sstream>

#include <hdf5.h>

#include "solver/fluid/fluid_solver.hpp"
#include "solver/io/hdf5_snapshot.hpp"
#include "solver/io/output_writer.hpp"
#include "solver/io/xdmf_index.hpp"
#include "tests/support/hdf5_read.hpp"
#include "tests/support/temp_dir.hpp"

using namespace sluice;
using namespace sluice::testing;

namespace {

/// A small solver: 2D 3 x 4 stretched in y with one solid cell, or 3D 3 x 4 x 2 uniform with k-epsilon.
fluid::FluidParams small(bool three_d) {
  fluid::FluidParams p;
  p.dim = three_d ? 3 : 2;
  p.axes[0] = {3, 0.0, 0.375};
  p.axes[1] = {4, -1.0, 1.0, three_d ? 1.0 : 1.5};
  p.axes[2] = {2, 0.0, 0.2};
  p.depth = 0.05;
  if (three_d) {
    p.turbulence = fluid::TurbulenceModel::k_epsilon;
  } else {
    p.solids.push_back({{0.0, -1.0, 0.0}, {0.1, -0.7, 1.0}});   // the cell (0, 0): centre (0.0625, -0.877)
  }
  return p;
}

/// Distinct values in every field, so that a transposition or a wrong row would show.
void fill(fluid::FluidSolver& s) {
  fluid::FluidFields& f = s.fields();
  for (int d = 0; d < s.grid().dim(); ++d)
    for (std::size_t c = 0; c < f.u[static_cast<std::size_t>(d)].size(); ++c)
      f.u[static_cast<std::size_t>(d)][c] = 1.0 + static_cast<double>(c) + 0.25 * d;
  for (std::size_t c = 0; c < f.p.size(); ++c) f.p[c] = -3.0 * static_cast<double>(c) + 0.125;
}

std::size_t count(const std::string& s, const std::string& what) {
  std::size_t n = 0;
  for (auto p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}

}  // namespace

TEST_CASE("hdf5 snapshot, fluid: round trip of every fluid dataset, 2D and 3D") {
  for (const bool three_d : {false, true}) {
    CAPTURE(three_d);
    fluid::FluidSolver s(small(three_d));
    fill(s);
    const fluid::Grid& g = s.grid();
    const auto n = static_cast<std::size_t>(g.cells());
    testing::TempDir dir("h5_fluid");
    std::vector<double> scratch;
    const auto file = dir.path() / "snap.h5";
    write_snapshot(file, SnapshotContent{nullptr, &s}, 0.5, 7, scratch);

    const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    REQUIRE(f >= 0);
    CHECK(H5Lexists(f, "/particles", H5P_DEFAULT) == 0);   // a fluid-only scene has no particle group
    {
      const hid_t grp = H5Gopen2(f, "/fluid", H5P_DEFAULT);
      REQUIRE(grp >= 0);
      std::int32_t dim = 0;
      const hid_t a = H5Aopen(grp, "dim", H5P_DEFAULT);
      H5Aread(a, H5T_NATIVE_INT32, &dim);
      H5Aclose(a);
      CHECK(dim == g.dim());
      std::array<std::uint64_t, 3> cells{};
      const hid_t b = H5Aopen(grp, "cells", H5P_DEFAULT);
      H5Aread(b, H5T_NATIVE_UINT64, cells.data());
      H5Aclose(b);
      CHECK(cells == std::array<std::uint64_t, 3>{3, 4, three_d ? 2u : 1u});
      H5Gclose(grp);
    }
    // Face coordinates per axis, bitwise the grid's; 2D: z is [0, depth].
    for (int d = 0; d < 3; ++d) {
      const std::string name = std::string("/fluid/") + "xyz"[d] + "_faces";
      const auto nf = static_cast<std::size_t>(g.n(d)) + 1;
      CHECK(dims_of(f, name.c_str()) == std::vector<hsize_t>{nf});
      const auto xf = read<double>(f, name.c_str(), H5T_NATIVE_DOUBLE, nf);
      for (std::size_t i = 0; i < nf; ++i) CHECK(xf[i] == g.face(d, static_cast<int>(i)));
    }
    if (!three_d) CHECK(g.face(2, 1) == 0.05);
    CHECK(dims_of(f, "/fluid/velocity") == std::vector<hsize_t>{n, 3});
    CHECK(dims_of(f, "/fluid/pressure") == std::vector<hsize_t>{n});
    CHECK(dims_of(f, "/fluid/mask") == std::vector<hsize_t>{n});
    CHECK(dims_of(f, "/fluid/alpha_f") == std::vector<hsize_t>{n});
    const auto alpha = read<double>(f, "/fluid/alpha_f", H5T_NATIVE_DOUBLE, n);
    const auto vel = read<double>(f, "/fluid/velocity", H5T_NATIVE_DOUBLE, 3 * n);
    const auto p = read<double>(f, "/fluid/pressure", H5T_NATIVE_DOUBLE, n);
    const auto mask = read<std::uint8_t>(f, "/fluid/mask", H5T_NATIVE_UINT8, n);
    std::size_t solid = 0;
    for (std::size_t c = 0; c < n; ++c) {
      for (std::size_t k = 0; k < 3; ++k) {
        // Row c is cell c = i + nx (j + ny k); a 2D solver has no w: written as 0.
        const double want = static_cast<int>(k) < g.dim() ? s.fields().u[k][c] : 0.0;
        CHECK(vel[3 * c + k] == want);
      }
      CHECK(p[c] == s.fields().p[c]);
      CHECK(alpha[c] == s.fields().alpha[c]);
      CHECK(mask[c] == (s.topology().solid(static_cast<int>(c)) ? 0 : 1));
      solid += mask[c] == 0 ? 1 : 0;
    }
    CHECK(solid == (three_d ? 0u : 1u));
    CHECK(mask[0] == (three_d ? 1 : 0));   // the blocked cell (0, 0) of the 2D case
    const bool turb = H5Lexists(f, "/fluid/k", H5P_DEFAULT) > 0;
    CHECK(turb == three_d);
    CHECK((H5Lexists(f, "/fluid/epsilon", H5P_DEFAULT) > 0) == three_d);
    CHECK((H5Lexists(f, "/fluid/mu_t", H5P_DEFAULT) > 0) == three_d);
    if (three_d) {
      const auto& ke = std::get<fluid::KEpsilon>(s.turbulence());
      const auto k = read<double>(f, "/fluid/k", H5T_NATIVE_DOUBLE, n);
      const auto eps = read<double>(f, "/fluid/epsilon", H5T_NATIVE_DOUBLE, n);
      const auto mut = read<double>(f, "/fluid/mu_t", H5T_NATIVE_DOUBLE, n);
      for (std::size_t c = 0; c < n; ++c) {
        CHECK(k[c] == ke.k()[c]);
        CHECK(eps[c] == ke.epsilon()[c]);
        CHECK(mut[c] == ke.eddy_viscosity()[c]);
      }
    }
    H5Fclose(f);
  }
}

TEST_CASE("xdmf, fluid: CoRectMesh for uniform grids, RectMesh for stretched, z-y-x order, Cell attributes") {
  SUBCASE("3D uniform with k-epsilon") {
    fluid::FluidSolver s(small(true));
    FluidXdmfIndex idx(FluidXdmfIndex::layout_of(s));
    CHECK(idx.layout().uniform);
    idx.add({0.0, "snapshot_000000.h5"});
    idx.add({0.25, "snapshot_000001.h5"});
    const std::string x = idx.text();
    CHECK(count(x, "<Grid ") == 3);
    CHECK(count(x, "</Grid>") == 3);
    CHECK(x.find("<Grid Name=\"fluid\" GridType=\"Collection\" CollectionType=\"Temporal\">") != std::string::npos);
    CHECK(x.find("<Time Value=\"0.25\"/>") != std::string::npos);
    // Points: nz+1 ny+1 nx+1 = 3 5 4; origin and spacing z y x.
    CHECK(x.find("<Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"3 5 4\"/>") != std::string::npos);
    CHECK(x.find("<Geometry GeometryType=\"ORIGIN_DXDYDZ\">") != std::string::npos);
    CHECK(x.find(">0 -1 0</DataItem>") != std::string::npos);
    CHECK(x.find(">0.1 0.5 0.125</DataItem>") != std::string::npos);
    CHECK(x.find("Name=\"velocity\" AttributeType=\"Vector\" Center=\"Cell\"") != std::string::npos);
    CHECK(x.find("Dimensions=\"2 4 3 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">snapshot_000001.h5:/fluid/velocity")
          != std::string::npos);
    CHECK(x.find("Dimensions=\"2 4 3\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">snapshot_000000.h5:/fluid/pressure")
          != std::string::npos);
    CHECK(x.find("NumberType=\"UChar\" Precision=\"1\" Format=\"HDF\">snapshot_000000.h5:/fluid/mask") != std::string::npos);
    CHECK(count(x, "Name=\"alpha_f\" AttributeType=\"Scalar\" Center=\"Cell\"") == 2);
    for (const char* name : {"k", "epsilon", "mu_t"})
      CHECK(count(x, std::string("Name=\"") + name + "\" AttributeType=\"Scalar\" Center=\"Cell\"") == 2);
  }
  SUBCASE("2D stretched, laminar: the slab as one cell layer, face coordinates from the file") {
    fluid::FluidSolver s(small(false));
    FluidXdmfIndex idx(FluidXdmfIndex::layout_of(s));
    CHECK(!idx.layout().uniform);
    idx.add({0.0, "snapshot_000000.h5"});
    const std::string x = idx.text();
    CHECK(x.find("<Topology TopologyType=\"3DRectMesh\" Dimensions=\"2 5 4\"/>") != std::string::npos);
    CHECK(x.find("<Geometry GeometryType=\"VXVYVZ\">") != std::string::npos);
    // VXVYVZ: x first, then y, then z.
    const auto px = x.find("Dimensions=\"4\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">snapshot_000000.h5:/fluid/x_faces");
    const auto py = x.find("Dimensions=\"5\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">snapshot_000000.h5:/fluid/y_faces");
    const auto pz = x.find("Dimensions=\"2\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">snapshot_000000.h5:/fluid/z_faces");
    REQUIRE(px != std::string::npos);
    REQUIRE(py != std::string::npos);
    REQUIRE(pz != std::string::npos);
    CHECK(px < py);
    CHECK(py < pz);
    CHECK(x.find("Dimensions=\"1 4 3 3\"") != std::string::npos);
    CHECK(x.find("/fluid/k<") == std::string::npos);   // laminar: no turbulence fields
  }
}

TEST_CASE("output writer, fluid: snapshots hold /fluid, fluid.xmf names them, no particles.xmf") {
  fluid::FluidSolver s(small(false));
  fill(s);
  testing::TempDir dir("writer_fluid");
  OutputWriter w(dir.path() / "out", &s);
  w.snapshot(SnapshotContent{nullptr, &s}, 0.0, 0);
  w.snapshot(SnapshotContent{nullptr, &s}, 0.1, 1);
  CHECK(w.snapshots() == 2);
  CHECK(std::filesystem::exists(w.dir() / "snapshot_000001.h5"));
  CHECK(!std::filesystem::exists(w.dir() / "particles.xmf"));
  REQUIRE(w.fluid_index().has_value());
  std::ifstream in(w.dir() / "fluid.xmf");
  std::stringstream text;
  text << in.rdbuf();
  CHECK(text.str() == w.fluid_index()->text());
  CHECK(text.str().find("snapshot_000001.h5:/fluid/velocity") != std::string::npos);
  // Fluid content without the solver given to the constructor is a programming error, reported.
  OutputWriter w2(dir.path() / "out2");
  CHECK_THROWS_AS(w2.snapshot(SnapshotContent{nullptr, &s}, 0.0, 0), OutputError);
}
