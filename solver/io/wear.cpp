// Wear map and wear.h5: see wear.hpp.
#include "solver/io/wear.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <utility>

#include <fmt/format.h>

#include "solver/io/atomic_file.hpp"
#include "solver/io/hdf5_writer.hpp"

namespace sluice {

std::string_view wall_side_name(int side) noexcept {
  constexpr std::string_view names[6] = {"x_lo", "x_hi", "y_lo", "y_hi", "z_lo", "z_hi"};
  return side >= 0 && side < 6 ? names[side] : std::string_view("extra_plane");
}

double impact_erosion(const WallErosionLaw& law, const records::WallImpact& r, double rho_p) noexcept {
  const double speed = std::hypot(r.v_n, r.v_t);
  const double diameter = std::cbrt(6.0 * r.mass / (std::numbers::pi * rho_p));
  return law(speed, r.angle, r.mass, diameter);
}

double WallWear::area(std::size_t b) const noexcept {
  const std::size_t iu = b % nu(), iv = b / nu();
  return (edges_u[iu + 1] - edges_u[iu]) * (edges_v[iv + 1] - edges_v[iv]);
}

Vec3d WallWear::centre(std::size_t b, const Domain& dom) const noexcept {
  const std::size_t iu = b % nu(), iv = b / nu();
  const int axis = side / 2;
  Vec3d c;
  c[axis] = side % 2 == 0 ? dom.lo[axis] : dom.hi[axis];
  c[axis_u] = 0.5 * (edges_u[iu] + edges_u[iu + 1]);
  c[axis_v] = 0.5 * (edges_v[iv] + edges_v[iv + 1]);
  return c;
}

namespace {

/// Index of the bin of `edges` holding x, clamped to the first and last bins.
std::size_t bin_index(const std::vector<double>& edges, double x) {
  const auto it = std::upper_bound(edges.begin(), edges.end(), x);
  const std::ptrdiff_t i = (it - edges.begin()) - 1;
  return static_cast<std::size_t>(std::clamp<std::ptrdiff_t>(i, 0, static_cast<std::ptrdiff_t>(edges.size()) - 2));
}

/// Bin edges along axis d: the fluid grid's faces, or equal bins of about `bin`.
std::vector<double> axis_edges(int d, const Domain& dom, const fluid::Grid* grid, double bin) {
  const double lo = dom.lo[d], hi = dom.hi[d];
  if (dom.planar && d == 2) return {lo, hi};   // the slab: one bin deep
  std::vector<double> e;
  if (grid) {
    e.resize(static_cast<std::size_t>(grid->n(d)) + 1);
    for (int i = 0; i <= grid->n(d); ++i) e[static_cast<std::size_t>(i)] = grid->face(d, i);
    return e;
  }
  const auto n = static_cast<std::size_t>(std::max(1.0, std::round((hi - lo) / bin)));
  e.resize(n + 1);
  for (std::size_t i = 0; i <= n; ++i)
    e[i] = i == n ? hi : lo + (hi - lo) * static_cast<double>(i) / static_cast<double>(n);
  return e;
}

}  // namespace

std::size_t WallWear::bin_of(const Vec3d& x) const noexcept {
  return bin_index(edges_u, x[axis_u]) + nu() * bin_index(edges_v, x[axis_v]);
}

WearMap WearMap::empty(const ErosionParams& e, const Domain& dom, const fluid::Grid* grid, double rho_p,
                       double duration, std::vector<double> interval_edges) {
  WearMap m;
  m.domain = dom;
  m.rho_p = rho_p;
  m.duration = duration;
  if (interval_edges.size() < 2) interval_edges = {0.0, duration};
  m.interval_edges = std::move(interval_edges);
  for (int s = 0; s < 6; ++s) {
    const int axis = s / 2;
    if (dom.periodic(axis) || (dom.planar && axis == 2) || e.excluded[static_cast<std::size_t>(s)]) continue;
    WallWear w;
    w.side = s;
    w.law = e.walls[static_cast<std::size_t>(s)];
    w.axis_u = axis == 0 ? 1 : 0;
    w.axis_v = axis == 2 ? 1 : 2;
    w.edges_u = axis_edges(w.axis_u, dom, grid, e.bin);
    w.edges_v = axis_edges(w.axis_v, dom, grid, e.bin);
    w.mass.assign(w.bins(), 0.0);
    w.impacts.assign(w.bins(), 0);
    w.interval_mass.assign(w.bins() * m.intervals(), 0.0);
    m.walls.push_back(std::move(w));
  }
  return m;
}

void WearMap::add(const std::vector<records::WallImpact>& list) {
  std::array<WallWear*, 6> by_side{};
  for (WallWear& w : walls) by_side[static_cast<std::size_t>(w.side)] = &w;
  const std::size_t n_int = intervals();
  for (const records::WallImpact& r : list) {
    WallWear* w = r.wall >= 0 && r.wall < 6 ? by_side[static_cast<std::size_t>(r.wall)] : nullptr;
    if (!w) {
      ++other_impacts;
      continue;
    }
    const double e = impact_erosion(w->law, r, rho_p);
    const std::size_t b = w->bin_of(r.x);
    // Interval k holds (t_k, t_{k+1}]: the first edge not below t ends it.
    const auto it = std::lower_bound(interval_edges.begin(), interval_edges.end(), r.t);
    const std::size_t k = std::min<std::size_t>(
        static_cast<std::size_t>(std::max<std::ptrdiff_t>(it - interval_edges.begin(), 1)) - 1, n_int - 1);
    w->mass[b] += e;
    ++w->impacts[b];
    w->interval_mass[b + w->bins() * k] += e;
    ++impacts;
  }
}

double WearMap::total_mass() const noexcept {
  double s = 0.0;
  for (const WallWear& w : walls)
    for (double m : w.mass) s += m;
  return s;
}

double WearMap::rate(const WallWear& w, std::size_t b) const noexcept {
  return duration > 0.0 ? w.mass[b] / (w.area(b) * duration) : 0.0;
}

double WearMap::thickness_rate(const WallWear& w, std::size_t b) const noexcept {
  return rate(w, b) / w.law.wall_density * 1e3 * seconds_per_year;
}

WearRunSummary WearMap::summary() const {
  WearRunSummary s;
  s.impacts = impacts;
  s.eroded_mass = total_mass();
  for (const WallWear& w : walls) {
    s.walls.push_back({std::string(wall_side_name(w.side)), erosion_model_name(w.law.model), w.law.material,
                       w.law.wall_density});
    for (std::size_t b = 0; b < w.bins(); ++b) {
      const double mmy = thickness_rate(w, b);
      if (!(mmy > 0.0) || (s.worst && !(mmy > s.worst->thickness_rate))) continue;
      const Vec3d c = w.centre(b, domain);
      s.worst = WearRunSummary::Worst{std::string(wall_side_name(w.side)), {c.x, c.y, c.z}, rate(w, b), mmy};
    }
  }
  return s;
}

namespace {

using h5::Handle;
using h5::scalar_attribute;
using h5::string_attribute;

void f64(hid_t g, const char* name, std::initializer_list<hsize_t> shape, const std::vector<double>& v,
         const char* units) {
  h5::dataset(g, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, shape, v.data(), units);
}

std::vector<double> centres(const std::vector<double>& edges) {
  std::vector<double> c(edges.size() - 1);
  for (std::size_t i = 0; i + 1 < edges.size(); ++i) c[i] = 0.5 * (edges[i] + edges[i + 1]);
  return c;
}

std::string fmt_axes(const WallWear& w) {
  return std::string("u = ") + "xyz"[w.axis_u] + ", v = " + "xyz"[w.axis_v];
}

void write_wall(hid_t file, const WearMap& m, const WallWear& w) {
  const std::string name(wall_side_name(w.side));
  Handle g = h5::group(file, name.c_str());
  scalar_attribute(g.get(), "side", H5T_NATIVE_INT32, static_cast<std::int32_t>(w.side));
  string_attribute(g.get(), "model", erosion_model_name(w.law.model));
  string_attribute(g.get(), "material", w.law.material.empty() ? std::string("-") : w.law.material);
  scalar_attribute(g.get(), "wall_density", H5T_NATIVE_DOUBLE, w.law.wall_density);
  const std::string axes = fmt_axes(w);
  string_attribute(g.get(), "axes", axes);
  const hsize_t nu = w.nu(), nv = w.nv(), nk = m.intervals();
  f64(g.get(), "edges_u", {nu + 1}, w.edges_u, "m");
  f64(g.get(), "edges_v", {nv + 1}, w.edges_v, "m");
  f64(g.get(), "centres_u", {nu}, centres(w.edges_u), "m");
  f64(g.get(), "centres_v", {nv}, centres(w.edges_v), "m");
  const std::size_t bins = w.bins();
  std::vector<double> area(bins), per_area(bins), rate(bins), mmy(bins);
  for (std::size_t b = 0; b < bins; ++b) {
    area[b] = w.area(b);
    per_area[b] = w.mass[b] / area[b];
    rate[b] = m.rate(w, b);
    mmy[b] = m.thickness_rate(w, b);
  }
  // Per interval k: mass / area, and over the interval's length (0 for an empty interval).
  std::vector<double> k_area(bins * nk), k_rate(bins * nk), k_mmy(bins * nk);
  for (std::size_t k = 0; k < nk; ++k) {
    const double len = m.interval_edges[k + 1] - m.interval_edges[k];
    for (std::size_t b = 0; b < bins; ++b) {
      const std::size_t i = b + bins * k;
      k_area[i] = w.interval_mass[i] / area[b];
      k_rate[i] = len > 0.0 ? k_area[i] / len : 0.0;
      k_mmy[i] = k_rate[i] / w.law.wall_density * 1e3 * seconds_per_year;
    }
  }
  f64(g.get(), "area", {nv, nu}, area, "m^2");
  f64(g.get(), "eroded_mass", {nv, nu}, w.mass, "kg");
  f64(g.get(), "mass_per_area", {nv, nu}, per_area, "kg/m^2");
  h5::dataset(g.get(), "impacts", H5T_STD_U64LE, H5T_NATIVE_UINT64, {nv, nu}, w.impacts.data(), "-");
  f64(g.get(), "rate", {nv, nu}, rate, "kg/m^2/s");
  f64(g.get(), "thickness_rate", {nv, nu}, mmy, "mm/year");
  f64(g.get(), "interval_eroded_mass", {nk, nv, nu}, w.interval_mass, "kg");
  f64(g.get(), "interval_mass_per_area", {nk, nv, nu}, k_area, "kg/m^2");
  f64(g.get(), "interval_rate", {nk, nv, nu}, k_rate, "kg/m^2/s");
  f64(g.get(), "interval_thickness_rate", {nk, nv, nu}, k_mmy, "mm/year");
}

}  // namespace

void write_wear(const std::filesystem::path& file, const WearMap& m) {
  h5::write_file(file, [&](hid_t f) {
    scalar_attribute(f, "format_version", H5T_NATIVE_INT32, static_cast<std::int32_t>(wear_format_version));
    string_attribute(f, "sluice_version", SLUICE_VERSION);
    scalar_attribute(f, "duration", H5T_NATIVE_DOUBLE, m.duration);
    scalar_attribute(f, "particle_density", H5T_NATIVE_DOUBLE, m.rho_p);
    scalar_attribute(f, "impacts", H5T_NATIVE_UINT64, static_cast<std::uint64_t>(m.impacts));
    scalar_attribute(f, "other_impacts", H5T_NATIVE_UINT64, static_cast<std::uint64_t>(m.other_impacts));
    f64(f, "interval_edges", {m.interval_edges.size()}, m.interval_edges, "s");
    for (const WallWear& w : m.walls) write_wall(f, m, w);
  });
}

namespace {

/// Equal bins: no edge off its uniform position by more than 1e-9 of the length.
bool uniform(const std::vector<double>& e) {
  const std::size_t n = e.size() - 1;
  const double lo = e.front(), len = e.back() - lo;
  for (std::size_t i = 0; i <= n; ++i)
    if (std::abs(e[i] - (lo + len * static_cast<double>(i) / static_cast<double>(n))) > 1e-9 * len) return false;
  return true;
}

/// One wall's grid. `k`: the interval (its slice of the interval_* datasets), or -1 for the run.
std::string wall_grid(const WearMap& m, const WallWear& w, const std::string& h5, std::ptrdiff_t k,
                      const char* indent) {
  const std::string name(wall_side_name(w.side));
  const int normal = w.side / 2;
  const double pos = w.side % 2 == 0 ? m.domain.lo[normal] : m.domain.hi[normal];
  const std::size_t nu = w.nu(), nv = w.nv();
  // XDMF lists structured axes slowest first, z y x. Along the normal the grid has two points at
  // the wall, one cell layer of no thickness (ParaView 5.11's XDMF 2 reader reads no cell data on
  // an axis of one point). The cells in z y x order are the bins in the (nv, nu) order of wear.h5,
  // since u < v.
  std::string points, cells, origin, spacing;
  for (int d = 2; d >= 0; --d) {
    const char* sep = d == 2 ? "" : " ";
    const std::size_t nc = d == normal ? 1 : d == w.axis_u ? nu : nv;
    const std::vector<double>& e = d == w.axis_u ? w.edges_u : w.edges_v;
    points += fmt::format("{}{}", sep, nc + 1);
    cells += fmt::format("{}{}", sep, nc);
    origin += fmt::format("{}{}", sep, d == normal ? pos : e.front());
    spacing += fmt::format("{}{}", sep, d == normal ? 0.0 : (e.back() - e.front()) / static_cast<double>(nc));
  }
  const bool co = uniform(w.edges_u) && uniform(w.edges_v);
  const std::string in(indent);
  std::string s = in + fmt::format("<Grid Name=\"{}\" GridType=\"Uniform\">\n", name);
  s += in + fmt::format("  <Topology TopologyType=\"{}\" Dimensions=\"{}\"/>\n", co ? "3DCoRectMesh" : "3DRectMesh", points);
  if (co) {
    s += in + "  <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n";
    s += in + fmt::format("    <DataItem Name=\"Origin\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" "
                          "Format=\"XML\">{}</DataItem>\n", origin);
    s += in + fmt::format("    <DataItem Name=\"Spacing\" Dimensions=\"3\" NumberType=\"Float\" Precision=\"8\" "
                          "Format=\"XML\">{}</DataItem>\n", spacing);
  } else {
    // VXVYVZ: x first; the normal axis is the wall's position, the others the bin edges.
    s += in + "  <Geometry GeometryType=\"VXVYVZ\">\n";
    for (int d = 0; d < 3; ++d) {
      if (d == normal)
        s += in + fmt::format("    <DataItem Dimensions=\"2\" NumberType=\"Float\" Precision=\"8\" "
                              "Format=\"XML\">{0} {0}</DataItem>\n", pos);
      else
        s += in + fmt::format("    <DataItem Dimensions=\"{}\" NumberType=\"Float\" Precision=\"8\" "
                              "Format=\"HDF\">{}:/{}/edges_{}</DataItem>\n",
                              (d == w.axis_u ? nu : nv) + 1, h5, name, d == w.axis_u ? 'u' : 'v');
    }
  }
  s += in + "  </Geometry>\n";
  const auto attr = [&](const char* label, const char* dataset) {
    std::string a = in + fmt::format("  <Attribute Name=\"{}\" AttributeType=\"Scalar\" Center=\"Cell\">\n", label);
    if (k < 0) {
      a += in + fmt::format("    <DataItem Dimensions=\"{}\" NumberType=\"Float\" Precision=\"8\" "
                            "Format=\"HDF\">{}:/{}/{}</DataItem>\n", cells, h5, name, dataset);
    } else {
      // Interval k's slice of the (K, nv, nu) dataset: start, stride, count.
      a += in + fmt::format("    <DataItem ItemType=\"HyperSlab\" Dimensions=\"{}\" Type=\"HyperSlab\">\n", cells);
      a += in + fmt::format("      <DataItem Dimensions=\"3 3\" NumberType=\"Int\" Format=\"XML\">{} 0 0 1 1 1 1 {} {}</DataItem>\n",
                            k, nv, nu);
      a += in + fmt::format("      <DataItem Dimensions=\"{} {} {}\" NumberType=\"Float\" Precision=\"8\" "
                            "Format=\"HDF\">{}:/{}/interval_{}</DataItem>\n", m.intervals(), nv, nu, h5, name, dataset);
      a += in + "    </DataItem>\n";
    }
    return a + in + "  </Attribute>\n";
  };
  s += attr("mass_per_area", "mass_per_area");
  s += attr("rate", "rate");
  s += attr("thickness_rate", "thickness_rate");
  return s + in + "</Grid>\n";
}

}  // namespace

std::string wear_xdmf_text(const WearMap& m, const std::string& h5) {
  std::string s =
      "<?xml version=\"1.0\" ?>\n"
      "<!DOCTYPE Xdmf SYSTEM \"Xdmf.dtd\" []>\n"
      "<Xdmf Version=\"2.0\">\n"
      "  <Domain>\n";
  s += "    <Grid Name=\"wear\" GridType=\"Collection\" CollectionType=\"Spatial\">\n";
  for (const WallWear& w : m.walls) s += wall_grid(m, w, h5, -1, "      ");
  s += "    </Grid>\n";
  s += "    <Grid Name=\"wear_intervals\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (std::size_t k = 0; k < m.intervals(); ++k) {
    s += fmt::format("      <Grid Name=\"wear_interval_{}\" GridType=\"Collection\" CollectionType=\"Spatial\">\n", k);
    s += fmt::format("        <Time Value=\"{}\"/>\n", m.interval_edges[k + 1]);   // the interval's end
    for (const WallWear& w : m.walls) s += wall_grid(m, w, h5, static_cast<std::ptrdiff_t>(k), "        ");
    s += "      </Grid>\n";
  }
  s += "    </Grid>\n  </Domain>\n</Xdmf>\n";
  return s;
}

void write_wear_xdmf(const std::filesystem::path& file, const WearMap& m, const std::string& h5_file) {
  write_file_atomically(file, wear_xdmf_text(m, h5_file));
}

}  // namespace sluice
