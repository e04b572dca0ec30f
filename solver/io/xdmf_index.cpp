// XDMF index writer: see xdmf_index.hpp. The text follows the XDMF 2 model (Xdmf.dtd), which is
// what ParaView's default "Xdmf Reader" implements.
#include "solver/io/xdmf_index.hpp"

#include <cmath>

#include <fmt/format.h>

#include "solver/fluid/fluid_solver.hpp"
#include "solver/io/atomic_file.hpp"
#include "solver/io/hdf5_snapshot.hpp"

namespace sluice {

namespace {

std::string data_item(const std::string& file, const char* path, std::size_t n, int cols, const char* type,
                      int precision) {
  const std::string dims = cols > 1 ? fmt::format("{} {}", n, cols) : fmt::format("{}", n);
  return fmt::format(
      "          <DataItem Dimensions=\"{}\" NumberType=\"{}\" Precision=\"{}\" Format=\"HDF\">{}:{}</DataItem>\n",
      dims, type, precision, file, path);
}

std::string attribute(const std::string& file, const char* name, const char* kind, std::size_t n, int cols,
                      const char* type, int precision) {
  return fmt::format("        <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"Node\">\n", name, kind) +
         data_item(file, fmt::format("/particles/{}", name).c_str(), n, cols, type, precision) +
         "        </Attribute>\n";
}

const char* xdmf_header =
    "<?xml version=\"1.0\" ?>\n"
    "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
    "<Xdmf Version=\"2.0\">\n"
    "  <Domain>\n";

}  // namespace

std::string XdmfIndex::text() const {
  std::string s = xdmf_header;
  s += "    <Grid Name=\"particles\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < entries_.size(); ++k) {
    const Entry& e = entries_[k];
    s += fmt::format("      <Grid Name=\"particles_{}\" GridType=\"Uniform\">\n", k);
    s += fmt::format("        <Time Value=\"{}\"/>\n", e.time);  // shortest round-trip form
    s += fmt::format("        <Topology TopologyType=\"Polyvertex\" NumberOfElements=\"{}\" NodesPerElement=\"1\">\n",
                     e.count);
    s += data_item(e.h5_file, "/particles/connectivity", e.count, 1, "Int", 8);
    s += "        </Topology>\n";
    s += "        <Geometry GeometryType=\"XYZ\">\n";
    s += data_item(e.h5_file, "/particles/position", e.count, 3, "Float", 8);
    s += "        </Geometry>\n";
    s += attribute(e.h5_file, "velocity", "Vector", e.count, 3, "Float", 8);
    if (e.has_omega) s += attribute(e.h5_file, "angular_velocity", "Vector", e.count, 3, "Float", 8);
    s += attribute(e.h5_file, "diameter", "Scalar", e.count, 1, "Float", 8);
    // ids are stored as uint64; XDMF 2 readers know signed 64-bit integers only, which hold every
    // id below 2^63 unchanged.
    s += attribute(e.h5_file, "id", "Scalar", e.count, 1, "Int", 8);
    s += "      </Grid>\n";
  }
  s += "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return s;
}

void XdmfIndex::write(const std::filesystem::path& file) const { write_file_atomically(file, text()); }

FluidXdmfIndex::Layout FluidXdmfIndex::layout_of(const fluid::FluidSolver& solver) {
  const fluid::Grid& g = solver.grid();
  Layout l;
  l.dim = g.dim();
  l.turbulent = std::holds_alternative<fluid::KEpsilon>(solver.turbulence());
  for (int d = 0; d < 3; ++d) {
    const int n = g.n(d);
    l.n[static_cast<std::size_t>(d)] = n;
    const double lo = g.face(d, 0), hi = g.face(d, n), h = (hi - lo) / n;
    l.origin[static_cast<std::size_t>(d)] = lo;
    l.spacing[static_cast<std::size_t>(d)] = h;
    for (int i = 0; i <= n; ++i)
      if (std::abs(g.face(d, i) - (lo + i * h)) > 1e-9 * (hi - lo)) l.uniform = false;
  }
  return l;
}

std::string FluidXdmfIndex::text() const {
  const Layout& l = layout_;
  // A 2D grid is written as the 3D slab it is, one cell layer of the depth in z: ParaView 5.11's
  // XDMF readers put a 2DCoRectMesh / 2DRectMesh in the x = 0 plane (its two axes become VTK's y
  // and z), which would show our x-y plane as y-z. XDMF orders dimensions slowest first: z y x.
  const std::vector<int> axes{2, 1, 0};
  std::string points, cells, origin, spacing;
  for (int d : axes) {
    const auto k = static_cast<std::size_t>(d);
    const auto sep = [](const std::string& s) { return s.empty() ? "" : " "; };
    points += fmt::format("{}{}", sep(points), l.n[k] + 1);
    cells += fmt::format("{}{}", sep(cells), l.n[k]);
    origin += fmt::format("{}{}", sep(origin), l.origin[k]);
    spacing += fmt::format("{}{}", sep(spacing), l.spacing[k]);
  }
  const char* mesh = l.uniform ? "3DCoRectMesh" : "3DRectMesh";
  const auto cell_attribute = [&](const std::string& file, const char* name, bool vector, const char* type,
                                  int precision) {
    return fmt::format("        <Attribute Name=\"{}\" AttributeType=\"{}\" Center=\"Cell\">\n", name,
                       vector ? "Vector" : "Scalar") +
           fmt::format("          <DataItem Dimensions=\"{}{}\" NumberType=\"{}\" Precision=\"{}\" "
                       "Format=\"HDF\">{}:/fluid/{}</DataItem>\n",
                       cells, vector ? " 3" : "", type, precision, file, name) +
           "        </Attribute>\n";
  };
  std::string s = xdmf_header;
  s += "    <Grid Name=\"fluid\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t m = 0; m < entries_.size(); ++m) {
    const Entry& e = entries_[m];
    s += fmt::format("      <Grid Name=\"fluid_{}\" GridType=\"Uniform\">\n", m);
    s += fmt::format("        <Time Value=\"{}\"/>\n", e.time);
    s += fmt::format("        <Topology TopologyType=\"{}\" Dimensions=\"{}\"/>\n", mesh, points);
    if (l.uniform) {
      s += "        <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n";
      s += fmt::format("          <DataItem Name=\"Origin\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" "
                       "Format=\"XML\">{}</DataItem>\n",
                       origin);
      s += fmt::format("          <DataItem Name=\"Spacing\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" "
                       "Format=\"XML\">{}</DataItem>\n",
                       spacing);
    } else {
      // VXVYVZ lists the axes x first, each the face coordinates of its axis.
      s += "        <Geometry GeometryType=\"VXVYVZ\">\n";
      for (int d = 0; d < 3; ++d)
        s += fmt::format("          <DataItem Dimensions=\"{}\" NumberType=\"Float\" Precision=\"8\" "
                         "Format=\"HDF\">{}:/fluid/{}_faces</DataItem>\n",
                         l.n[static_cast<std::size_t>(d)] + 1, e.h5_file, "xyz"[d]);
    }
    s += "        </Geometry>\n";
    s += cell_attribute(e.h5_file, "velocity", true, "Float", 8);
    s += cell_attribute(e.h5_file, "pressure", false, "Float", 8);
    s += cell_attribute(e.h5_file, "alpha_f", false, "Float", 8);
    s += cell_attribute(e.h5_file, "mask", false, "UChar", 1);
    if (l.turbulent)
      for (const char* name : {"k", "epsilon", "mu_t"}) s += cell_attribute(e.h5_file, name, false, "Float", 8);
    if (e.average) {
      s += cell_attribute(e.h5_file, "velocity_mean", true, "Float", 8);
      for (const char* name : {"pressure_mean", "alpha_f_mean"}) s += cell_attribute(e.h5_file, name, false, "Float", 8);
      if (l.turbulent)
        for (const char* name : {"k_mean", "mu_t_mean"}) s += cell_attribute(e.h5_file, name, false, "Float", 8);
    }
    s += "      </Grid>\n";
  }
  s += "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return s;
}

void FluidXdmfIndex::write(const std::filesystem::path& file) const { write_file_atomically(file, text()); }

}  // namespace sluice
