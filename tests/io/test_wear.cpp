// Wear map ([erosion], solver/io/wear.hpp, wear.h5): the [erosion] keys and their errors, closed
// forms for a hand-made list of impacts, which bin and interval an impact lands in, the fluid
// grid's wall cells as bins, and a short run whose wear.h5 equals the law applied to every impact
// that collisions.h5 logged (the same on 1 and 2 threads); wear.xmf's grids, placements and the
// wear.h5 datasets (and shapes) it names.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <fstream>
#include <sstream>
#include <limits>
#include <numbers>
#include <regex>
#include <string>
#include <vector>

#include <hdf5.h>
#include <omp.h>

#include "solver/io/case_file.hpp"
#include "solver/io/wear.hpp"
#include "solver/scene.hpp"
#include "solver/stepper.hpp"
#include "tests/support/case_diagnostics.hpp"
#include "tests/support/hdf5_read.hpp"
#include "tests/support/json_check.hpp"
#include "tests/support/temp_dir.hpp"

using namespace sluice;
using namespace sluice::testing;
using WallRec = records::WallImpact;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

std::string slurp_text(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Every HDF DataItem of an XDMF text: its Dimensions and "file:/path".
struct HdfItem {
  std::vector<hsize_t> dims;
  std::string file, path;
};
std::vector<HdfItem> hdf_items(const std::string& xml) {
  std::vector<HdfItem> items;
  const std::regex item(R"re(<DataItem Dimensions="([0-9 ]+)"[^>]*Format="HDF">([^:<]+):([^<]+)</DataItem>)re");
  for (auto it = std::sregex_iterator(xml.begin(), xml.end(), item); it != std::sregex_iterator(); ++it) {
    HdfItem h;
    std::istringstream dims((*it)[1].str());
    for (hsize_t d; dims >> d;) h.dims.push_back(d);
    h.file = (*it)[2].str();
    h.path = (*it)[3].str();
    items.push_back(std::move(h));
  }
  return items;
}

/// `dims` without its axes of length 1: an attribute's Dimensions are the grid's cells z y x (one
/// along the wall's normal), the dataset's shape (nv, nu) leaves that axis out.
std::vector<hsize_t> squeezed(std::vector<hsize_t> dims) {
  dims.erase(std::remove(dims.begin(), dims.end(), hsize_t{1}), dims.end());
  return dims;
}

/// Occurrences of `what` in `text`.
std::size_t count_of(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t p = text.find(what); p != std::string::npos; p = text.find(what, p + 1)) ++n;
  return n;
}

/// The text of the first <Grid Name="name" ...> ... </Grid> of a Uniform wall grid from `from`.
std::string wall_grid_text(const std::string& xml, const std::string& name, std::size_t from = 0) {
  const std::size_t a = xml.find("<Grid Name=\"" + name + "\" GridType=\"Uniform\">", from);
  REQUIRE(a != std::string::npos);
  const std::size_t b = xml.find("</Grid>", a);
  return xml.substr(a, b - a);
}

// A small 3D box with walls on every side; line numbers are not used by the checks below.
const std::string base = R"([run]
t_end = 0.02
dt = 0.001
output_interval = 0.005

[domain]
lo = [0, 0, 0]
hi = [0.01, 0.01, 0.01]

[domain.wall]
e = 0.8
mu = 0.3

[gravity]
acceleration = [0.0, -9.81, 0.0]

[particles]
density = 2650

[particles.collisions]
e = 0.9

[[particles.init]]
kind = "random"
count = 40
diameter = 0.0005
random_speed = 0.5
)";

std::string with_erosion(const std::string& erosion) { return base + "\n" + erosion; }

CaseDiagnostic only_error(const std::string& text) {
  const auto d = errors_of(text);
  REQUIRE(d.size() == 1);
  return d[0];
}

WallRec impact(double t, Vec3d x, int wall, double v_n, double v_t, double mass) {
  return WallRec{t, x, v_n, v_t, std::atan2(v_n, v_t), 0, mass, wall};
}

}  // namespace

TEST_CASE("wear: [erosion] presets, explicit parameters and per-wall overrides parse") {
  const CaseParams c = read_case_string(with_erosion(R"([erosion]
model = "dnv"
material = "carbon_steel"
wall_density = 7850
bin = 0.0025

[erosion.walls]
y_lo = { model = "oka", material = "stainless_steel" }
y_hi = { K = 3.0e-9 }
x_lo = { model = "finnie", K = 1.5e-7, n = 2.2 }
)"),
                                        "ok.toml");
  REQUIRE(c.erosion);
  const ErosionParams& e = *c.erosion;
  CHECK(e.bin == 0.0025);
  const WallErosionLaw& x_hi = e.walls[1];   // no override: the [erosion] law
  CHECK(x_hi.model == ErosionModel::dnv);
  CHECK(x_hi.material == "carbon_steel");
  CHECK(x_hi.dnv.K == erosion::dnv_carbon_steel.K);
  CHECK(x_hi.dnv.n == erosion::dnv_carbon_steel.n);
  CHECK(x_hi.wall_density == 7850.0);
  const WallErosionLaw& y_lo = e.walls[2];   // Oka's preset carries its density
  CHECK(y_lo.model == ErosionModel::oka);
  CHECK(y_lo.oka.hv == erosion::oka_stainless_steel.hv);
  CHECK(y_lo.wall_density == erosion::oka_stainless_steel.rho_wall);
  CHECK(y_lo.oka.rho_wall == erosion::oka_stainless_steel.rho_wall);
  const WallErosionLaw& y_hi = e.walls[3];   // model and density inherited, own K, default n
  CHECK(y_hi.model == ErosionModel::dnv);
  CHECK(y_hi.material.empty());
  CHECK(y_hi.dnv.K == 3.0e-9);
  CHECK(y_hi.dnv.n == 2.6);
  CHECK(y_hi.wall_density == 7850.0);
  const WallErosionLaw& x_lo = e.walls[0];
  CHECK(x_lo.model == ErosionModel::finnie);
  CHECK(x_lo.finnie.K == 1.5e-7);
  CHECK(x_lo.finnie.n == 2.2);
  CHECK(e.excluded == std::array<bool, 6>{});
  CHECK(!read_case_string(base, "ok.toml").erosion);   // absent: nothing
  const CaseParams ex = read_case_string(
      with_erosion("[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nwall_density = 7850\nbin = 0.002\n"
                   "exclude = [\"y_hi\", \"z_lo\"]\n"),
      "ok.toml");
  REQUIRE(ex.erosion);
  CHECK(ex.erosion->excluded == std::array<bool, 6>{false, false, false, true, true, false});
}

TEST_CASE("wear: [erosion] errors, with their exact messages") {
  SUBCASE("unknown model") {
    const auto d = only_error(with_erosion("[erosion]\nmodel = \"archard\"\nbin = 0.002\n"));
    CHECK(d.key == "erosion.model");
    CHECK(d.message == "unknown name \"archard\"; valid names: \"finnie\", \"oka\", \"dnv\"");
  }
  SUBCASE("a preset of another model") {
    const auto d =
        only_error(with_erosion("[erosion]\nmodel = \"dnv\"\nmaterial = \"aluminium\"\nwall_density = 2700\nbin = 0.002\n"));
    CHECK(d.key == "erosion.material");
    CHECK(d.message == "\"aluminium\" is not a preset of model \"dnv\"; valid names: \"carbon_steel\"");
  }
  SUBCASE("Finnie has no presets") {
    const auto d = only_error(with_erosion(
        "[erosion]\nmodel = \"finnie\"\nmaterial = \"carbon_steel\"\nK = 1e-7\nwall_density = 7850\nbin = 0.002\n"));
    CHECK(d.key == "erosion.material");
    CHECK(d.message ==
          "model \"finnie\" has no material presets (Finnie 1960 gives no per-material constant): set K (and n)");
  }
  SUBCASE("erosion without collision statistics") {
    std::string text = replace(base, "output_interval = 0.005\n", "output_interval = 0.005\ncollision_statistics = false\n");
    const auto d = only_error(text + "\n[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nwall_density = 7850\nbin = 0.002\n");
    CHECK(d.key == "erosion");
    CHECK(d.message ==
          "the wear map is computed from the log of particle-wall impacts, which run.collision_statistics = false "
          "switches off");
  }
  SUBCASE("no density for a law that carries none") {
    const auto d = only_error(with_erosion("[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nbin = 0.002\n"));
    CHECK(d.key == "erosion.wall_density");
    CHECK(d.message ==
          "missing required key (expected a number > 0 (kg/m^3): model = \"dnv\" with material \"carbon_steel\" carries "
          "no wall density)");
  }
  SUBCASE("explicit parameters missing") {
    const auto d = only_error(with_erosion("[erosion]\nmodel = \"oka\"\nwall_density = 7800\nbin = 0.002\n"));
    CHECK(d.key == "erosion.hv");
    CHECK(d.message == "missing required key (expected a number > 0 (model = \"oka\" without a material preset))");
  }
  SUBCASE("a key of another model") {
    const auto d = only_error(
        with_erosion("[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nhv = 1.2\nwall_density = 7850\nbin = 0.002\n"));
    CHECK(d.key == "erosion.hv");
    CHECK(d.message == "only used with model = \"oka\"");
  }
  SUBCASE("no bin without a solved fluid") {
    const auto d = only_error(with_erosion("[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nwall_density = 7850\n"));
    CHECK(d.key == "erosion.bin");
    CHECK(d.message == "missing required key (expected a number > 0)");
  }
  SUBCASE("an override of a side that is no wall") {
    std::string text = replace(base, "hi = [0.01, 0.01, 0.01]\n", "hi = [0.01, 0.01, 0.01]\nperiodic = [true, false, false]\n");
    const auto d = only_error(text +
                              "\n[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nwall_density = 7850\nbin = "
                              "0.002\n[erosion.walls]\nx_hi = { K = 1e-9 }\n");
    CHECK(d.key == "erosion.walls.x_hi");
    CHECK(d.message == "not a wall: the domain is periodic in x (domain.periodic)");
  }
  SUBCASE("exclude names a side that is no wall") {
    std::string text = replace(base, "hi = [0.01, 0.01, 0.01]\n", "hi = [0.01, 0.01, 0.01]\nperiodic = [true, false, false]\n");
    const auto d = only_error(text +
                              "\n[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nwall_density = 7850\nbin = "
                              "0.002\nexclude = [\"y_hi\", \"x_lo\"]\n");
    CHECK(d.key == "erosion.exclude");
    CHECK(d.message == "\"x_lo\" is not a wall: the domain is periodic in x (domain.periodic)");
  }
  SUBCASE("exclude names no side") {
    const auto d = only_error(with_erosion("[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nwall_density = "
                                           "7850\nbin = 0.002\nexclude = [\"top\"]\n"));
    CHECK(d.key == "erosion.exclude");
    CHECK(d.message ==
          "expected an array of side names (\"x_lo\", \"x_hi\", \"y_lo\", \"y_hi\", \"z_lo\", \"z_hi\"), got \"top\"");
  }
  SUBCASE("an excluded side with a law") {
    const auto d = only_error(with_erosion("[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nwall_density = "
                                           "7850\nbin = 0.002\nexclude = [\"y_hi\"]\n[erosion.walls]\ny_hi = { K = 1e-9 }\n"));
    CHECK(d.key == "erosion.walls.y_hi");
    CHECK(d.message == "this side is in [erosion] exclude: it has no wear map, and no law");
  }
  SUBCASE("an unknown key of an override") {
    const auto d = only_error(with_erosion("[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nwall_density = "
                                           "7850\nbin = 0.002\n[erosion.walls]\ny_lo = { K = 1e-9, materal = \"carbon_steel\" }\n"));
    CHECK(d.key == "erosion.walls.y_lo.materal");
    CHECK(d.message == "unknown key (did you mean 'material'?)");
  }
}

TEST_CASE("wear: a hand-made impact list gives the closed-form totals in the right bins and intervals") {
  // Finnie with n = 2: at tan(alpha) = 1/3 (v_n = 1, v_t = 3) f = sin 2a - 3 sin^2 a = 3/10 and
  // V^2 = 10, so E = 3 K m; at alpha = pi/4 (v_n = v_t = 2) f = cos^2(a)/3 = 1/6 and V^2 = 8, so
  // E = (4/3) K m.
  ErosionParams e;
  WallErosionLaw law;
  law.model = ErosionModel::finnie;
  law.finnie = erosion::Finnie{2.0e-7, 2.0};
  law.wall_density = 8000.0;
  e.walls.fill(law);
  e.bin = 0.005;   // a 0.01 m box: 2 x 2 bins per wall
  Domain dom;
  dom.lo = {0, 0, 0};
  dom.hi = {0.01, 0.01, 0.01};
  const double rho_p = 2650.0, m = 1e-7, K = law.finnie.K;
  WearMap map = WearMap::empty(e, dom, nullptr, rho_p, 1.0, {0.0, 0.5, 1.0});
  REQUIRE(map.walls.size() == 6);
  const std::vector<WallRec> list{
      impact(0.1, {0.002, 0.0003, 0.003}, 2, 1.0, 3.0, m),   // y_lo, bin (x 0, z 0), interval 0
      impact(0.5, {0.007, 0.0003, 0.003}, 2, 2.0, 2.0, m),   // y_lo, bin (x 1, z 0); t = t_1: interval 0
      impact(0.7, {0.007, 0.0003, 0.008}, 2, 1.0, 3.0, m),   // y_lo, bin (x 1, z 1), interval 1
      impact(0.9, {0.0097, 0.004, 0.006}, 1, 2.0, 2.0, 2 * m),  // x_hi, bin (y 0, z 1), interval 1
      impact(0.9, {0.005, 0.005, 0.005}, 7, 2.0, 2.0, m),    // an extra plane: not mapped
  };
  map.add(list);
  const double e1 = 3.0 * K * m, e2 = 4.0 / 3.0 * K * m;
  // Each value is a few correctly rounded operations and libm's sin, cos, pow, hypot and cbrt
  // (within a few ulp each): 1e-13 relative is some 500 ulp of slack, far below any wrong term.
  const double tol = 1e-13;
  const WallWear& y_lo = map.walls[2];
  REQUIRE(y_lo.side == 2);
  CHECK(y_lo.axis_u == 0);
  CHECK(y_lo.axis_v == 2);
  REQUIRE(y_lo.bins() == 4);
  CHECK(y_lo.mass[0] == doctest::Approx(e1).epsilon(tol));
  CHECK(y_lo.mass[1] == doctest::Approx(e2).epsilon(tol));
  CHECK(y_lo.mass[2] == 0.0);
  CHECK(y_lo.mass[3] == doctest::Approx(e1).epsilon(tol));
  CHECK(y_lo.impacts == std::vector<std::uint64_t>{1, 1, 0, 1});
  // Intervals: (0, 0.5] holds bins 0 and 1, (0.5, 1] bin 3.
  CHECK(y_lo.interval_mass[0] == y_lo.mass[0]);
  CHECK(y_lo.interval_mass[1] == y_lo.mass[1]);
  CHECK(y_lo.interval_mass[4 + 3] == y_lo.mass[3]);
  CHECK(y_lo.interval_mass[3] == 0.0);
  CHECK(y_lo.interval_mass[4 + 0] == 0.0);
  const WallWear& x_hi = map.walls[1];
  CHECK(x_hi.axis_u == 1);
  CHECK(x_hi.axis_v == 2);
  CHECK(x_hi.mass[0 + 2 * 1] == doctest::Approx(2 * e2).epsilon(tol));
  CHECK(map.impacts == 4);
  CHECK(map.other_impacts == 1);
  // The same list with y_lo excluded: its three impacts are counted, not mapped.
  e.excluded[2] = true;
  WearMap without = WearMap::empty(e, dom, nullptr, rho_p, 1.0, {0.0, 0.5, 1.0});
  without.add(list);
  CHECK(without.walls.size() == 5);
  CHECK(without.impacts == 1);
  CHECK(without.other_impacts == 4);
  CHECK(without.total_mass() == doctest::Approx(2 * e2).epsilon(tol));
  CHECK(map.total_mass() == doctest::Approx(2 * e1 + 3 * e2).epsilon(tol));
  // Rates over the bin area (0.005^2 m^2) and the duration (1 s); thickness with 8000 kg/m^3.
  const double r = e1 / (0.005 * 0.005 * 1.0);
  CHECK(map.rate(y_lo, 0) == doctest::Approx(r).epsilon(1e-12));
  CHECK(map.thickness_rate(y_lo, 0) == doctest::Approx(r / 8000.0 * 1e3 * 365.25 * 86400.0).epsilon(1e-12));
  // The worst bin: equal areas and densities, so the largest mass, e1 = 3 K m (x_hi's 2 e2 is
  // 8/3 K m); y_lo's bins 0 and 3 both hold e1, and the first in wall and bin order wins.
  const WearRunSummary s = map.summary();
  REQUIRE(s.worst);
  CHECK(s.worst->wall == "y_lo");
  CHECK(s.worst->centre[0] == doctest::Approx(0.0025));
  CHECK(s.worst->centre[1] == 0.0);
  CHECK(s.worst->centre[2] == doctest::Approx(0.0025));
  CHECK(s.walls.size() == 6);
  CHECK(s.walls[0].model == "finnie");
}

TEST_CASE("wear: with a solved fluid the bins are the fluid cells along the walls") {
  // A planar 4 x 3 stretched grid: walls y_lo/y_hi have the 4 x-cells, x_lo/x_hi the 3 y-cells,
  // all one slab deep; no z walls.
  Domain dom;
  dom.lo = {0, 0, 0};
  dom.hi = {0.4, 0.3, 0.01};
  dom.planar = true;
  const fluid::Grid grid(2, {std::vector<double>{0.0, 0.05, 0.15, 0.3, 0.4}, std::vector<double>{0.0, 0.1, 0.25, 0.3},
                             std::vector<double>{0.0, 0.01}});
  ErosionParams e;
  e.walls[0].wall_density = e.walls[1].wall_density = e.walls[2].wall_density = e.walls[3].wall_density = 7850.0;
  const WearMap map = WearMap::empty(e, dom, &grid, 2650.0, 1.0, {});
  REQUIRE(map.walls.size() == 4);
  CHECK(map.interval_edges == std::vector<double>{0.0, 1.0});
  const WallWear& y_lo = map.walls[2];
  CHECK(y_lo.edges_u == std::vector<double>{0.0, 0.05, 0.15, 0.3, 0.4});
  CHECK(y_lo.edges_v == std::vector<double>{0.0, 0.01});
  CHECK(y_lo.area(1) == doctest::Approx(0.1 * 0.01));
  const WallWear& x_lo = map.walls[0];
  CHECK(x_lo.edges_u == std::vector<double>{0.0, 0.1, 0.25, 0.3});
  CHECK(x_lo.bin_of({0.0003, 0.26, 0.005}) == 2);
  CHECK(x_lo.bin_of({0.0003, 0.3 + 1e-9, 0.005}) == 2);   // clamped to the wall

  // wear.xmf of stretched bins: 3DRectMesh, the normal axis one point at the wall, the tangential
  // axes the edges of wear.h5; every HDF item names a dataset of wear.h5 with its shape.
  TempDir dir("wear_xmf_rect");
  write_wear(dir.path() / "wear.h5", map);
  const std::string xml = wear_xdmf_text(map, "wear.h5");
  CHECK(xml.find("<Xdmf Version=\"2.0\">") != std::string::npos);
  CHECK(count_of(xml, "GridType=\"Uniform\"") == 4 * 2);   // 4 walls: the run, 1 interval
  CHECK(count_of(xml, "3DCoRectMesh") == 0);
  const std::string y_hi = wall_grid_text(xml, "y_hi");
  // z y x points: 2 (slab), 2 at the wall (a layer of no thickness), 5 (x edges); cells 1 1 4.
  CHECK(y_hi.find("<Topology TopologyType=\"3DRectMesh\" Dimensions=\"2 2 5\"/>") != std::string::npos);
  CHECK(y_hi.find("Format=\"XML\">0.3 0.3</DataItem>") != std::string::npos);   // y = hi
  CHECK(y_hi.find("<DataItem Dimensions=\"1 1 4\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">wear.h5:/y_hi/rate<") !=
        std::string::npos);
  CHECK(y_hi.find("<DataItem Dimensions=\"5\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">wear.h5:/y_hi/edges_u") !=
        std::string::npos);
  const std::string x_lo_xml = wall_grid_text(xml, "x_lo");
  CHECK(x_lo_xml.find("Dimensions=\"2 4 2\"/>") != std::string::npos);
  const std::vector<HdfItem> items = hdf_items(xml);
  CHECK(items.size() == 4 * 2 * (2 + 3));   // 4 walls x 2 grids (the run, 1 interval): 2 edge arrays, 3 attributes
  const hid_t f = H5Fopen((dir.path() / "wear.h5").string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  for (const HdfItem& h : items) {
    CHECK(h.file == "wear.h5");
    CHECK(squeezed(dims_of(f, h.path.c_str())) == squeezed(h.dims));
  }
  H5Fclose(f);
}

namespace {

struct WallLog {
  std::vector<double> t, x, v_n, v_t, angle, mass;
  std::vector<std::int32_t> wall;
};

WallLog read_wall_log(const std::filesystem::path& file) {
  const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  const std::size_t n = dims_of(f, "/wall_impacts/time")[0];
  WallLog w;
  w.t = read<double>(f, "/wall_impacts/time", H5T_NATIVE_DOUBLE, n);
  w.x = read<double>(f, "/wall_impacts/position", H5T_NATIVE_DOUBLE, 3 * n);
  w.v_n = read<double>(f, "/wall_impacts/normal_speed", H5T_NATIVE_DOUBLE, n);
  w.v_t = read<double>(f, "/wall_impacts/tangential_speed", H5T_NATIVE_DOUBLE, n);
  w.angle = read<double>(f, "/wall_impacts/angle", H5T_NATIVE_DOUBLE, n);
  w.mass = read<double>(f, "/wall_impacts/mass", H5T_NATIVE_DOUBLE, n);
  w.wall = read<std::int32_t>(f, "/wall_impacts/wall", H5T_NATIVE_INT32, n);
  H5Fclose(f);
  return w;
}

const std::string run_erosion = R"([erosion]
model = "dnv"
material = "carbon_steel"
wall_density = 7850
bin = 0.0025

[erosion.walls]
y_lo = { model = "oka", material = "stainless_steel" }
)";

RunSummary run_case(const std::string& text, const std::filesystem::path& dir) {
  const CaseParams c = read_case_string(text, "wear.toml");
  Scene sc = build_scene(c);
  RunOptions opt;
  opt.output_dir = dir;
  return run_scene(sc, opt);
}

}  // namespace

TEST_CASE("wear: a short run's wear.h5 is the law applied to every logged impact") {
  TempDir dir("wear_run");
  const CaseParams c = read_case_string(with_erosion(run_erosion), "wear.toml");
  const RunSummary sum = run_case(with_erosion(run_erosion), dir.path());
  const WallLog log = read_wall_log(dir.path() / "collisions.h5");
  const std::size_t n = log.t.size();
  REQUIRE(n > 20);   // gravity and 0.5 m/s in a 1 cm box: many wall impacts

  // The law of each logged impact, summed per wall and bin in the log's order, with the bins of
  // the file (0.01 / 0.0025: 4 x 4 per wall).
  const hid_t f = H5Fopen((dir.path() / "wear.h5").string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(f >= 0);
  CHECK(attribute<std::int32_t>(f, "format_version", H5T_NATIVE_INT32) == 1);
  CHECK(attribute<std::uint64_t>(f, "impacts", H5T_NATIVE_UINT64) == n);
  CHECK(attribute<double>(f, "duration", H5T_NATIVE_DOUBLE) == doctest::Approx(0.02));
  const std::vector<double> edges = read<double>(f, "/interval_edges", H5T_NATIVE_DOUBLE, 5);
  CHECK(dims_of(f, "/interval_edges") == std::vector<hsize_t>{5});
  for (std::size_t k = 0; k < 5; ++k) CHECK(edges[k] == doctest::Approx(0.005 * static_cast<double>(k)));
  double total_file = 0.0, total_log = 0.0;
  for (int side = 0; side < 6; ++side) {
    std::string g(1, '/');
    g.append(wall_side_name(side));
    CHECK(dims_of(f, (g + "/eroded_mass").c_str()) == std::vector<hsize_t>{4, 4});
    CHECK(dims_of(f, (g + "/interval_eroded_mass").c_str()) == std::vector<hsize_t>{4, 4, 4});
    const std::vector<double> eu = read<double>(f, (g + "/edges_u").c_str(), H5T_NATIVE_DOUBLE, 5);
    const std::vector<double> ev = read<double>(f, (g + "/edges_v").c_str(), H5T_NATIVE_DOUBLE, 5);
    const std::vector<double> mass = read<double>(f, (g + "/eroded_mass").c_str(), H5T_NATIVE_DOUBLE, 16);
    const std::vector<double> per_k = read<double>(f, (g + "/interval_eroded_mass").c_str(), H5T_NATIVE_DOUBLE, 64);
    const std::vector<double> rate = read<double>(f, (g + "/rate").c_str(), H5T_NATIVE_DOUBLE, 16);
    const std::vector<double> area = read<double>(f, (g + "/area").c_str(), H5T_NATIVE_DOUBLE, 16);
    CHECK(string_attribute(f, g.c_str(), "model") == (side == 2 ? "oka" : "dnv"));
    const WallErosionLaw& law = c.erosion->walls[static_cast<std::size_t>(side)];
    const int axis = side / 2, au = axis == 0 ? 1 : 0, av = axis == 2 ? 1 : 2;
    std::vector<double> expect(16, 0.0);
    std::size_t count = 0;
    for (std::size_t i = 0; i < n; ++i) {
      if (log.wall[i] != side) continue;
      ++count;
      const WallRec r{log.t[i], {log.x[3 * i], log.x[3 * i + 1], log.x[3 * i + 2]}, log.v_n[i], log.v_t[i],
                      log.angle[i], 0, log.mass[i], log.wall[i]};
      const double eroded = impact_erosion(law, r, 2650.0);
      const auto bin = [](const std::vector<double>& e, double x) {
        std::size_t b = 0;
        while (b + 2 < e.size() && x >= e[b + 1]) ++b;
        return b;
      };
      expect[bin(eu, r.x[au]) + 4 * bin(ev, r.x[av])] += eroded;
      total_log += eroded;
    }
    // Same terms, same order per bin: equal up to the compiler's freedom in evaluating the law
    // (none with the default IEEE flags); the tolerance allows one rounding per impact,
    // count * eps relative, which a misplaced or missing impact exceeds by many orders.
    for (std::size_t b = 0; b < 16; ++b) {
      CHECK(mass[b] == doctest::Approx(expect[b]).epsilon(static_cast<double>(count + 1) * eps));
      double over_k = 0.0;
      for (std::size_t k = 0; k < 4; ++k) over_k += per_k[b + 16 * k];
      // Four positive partial sums of the same terms: a few roundings of the bin's total.
      CHECK(over_k == doctest::Approx(mass[b]).epsilon(static_cast<double>(count + 4) * eps));
      CHECK(rate[b] == doctest::Approx(mass[b] / (area[b] * 0.02)).epsilon(1e-14));
      total_file += mass[b];
    }
  }
  // wear.xmf: equal bins, so 3DCoRectMesh walls at their positions; every HDF item is a dataset of
  // wear.h5 with the stated shape; the interval slices of the (4, 4, 4) datasets.
  const std::string xml = slurp_text(dir.path() / "wear.xmf");
  CHECK(count_of(xml, "<Grid Name=\"wear_interval_") == 4);
  CHECK(count_of(xml, "TopologyType=\"3DCoRectMesh\"") == 6 * 5);
  {
    // Each member at the end of its interval: the snapshot times 0.005 ... 0.02.
    const std::regex time(R"re(<Time Value="([^"]+)"/>)re");
    std::vector<double> times;
    for (auto it = std::sregex_iterator(xml.begin(), xml.end(), time); it != std::sregex_iterator(); ++it)
      times.push_back(std::stod((*it)[1].str()));
    REQUIRE(times.size() == 4);
    for (std::size_t k = 0; k < 4; ++k) CHECK(times[k] == doctest::Approx(edges[k + 1]).epsilon(1e-15));
  }
  const std::string x_hi = wall_grid_text(xml, "x_hi");
  // z y x: 5 z-edges, 5 y-edges, two points at x = 0.01 (spacing 0); origin z y x; cells 4 4 1.
  CHECK(x_hi.find("<Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"5 5 2\"/>") != std::string::npos);
  CHECK(x_hi.find(">0 0 0.01</DataItem>") != std::string::npos);
  CHECK(x_hi.find(">0.0025 0.0025 0</DataItem>") != std::string::npos);
  CHECK(x_hi.find("<DataItem Dimensions=\"4 4 1\" NumberType=\"Float\" Precision=\"8\" Format=\"HDF\">wear.h5:/x_hi/thickness_rate<") !=
        std::string::npos);
  CHECK(wall_grid_text(xml, "y_lo").find("Dimensions=\"5 2 5\"/>") != std::string::npos);
  CHECK(wall_grid_text(xml, "z_hi").find(">0.01 0 0</DataItem>") != std::string::npos);
  const std::size_t last = xml.find("<Grid Name=\"wear_interval_3\"");
  REQUIRE(last != std::string::npos);
  const std::string z_lo_last = wall_grid_text(xml, "z_lo", last);
  CHECK(z_lo_last.find("<DataItem ItemType=\"HyperSlab\" Dimensions=\"1 4 4\" Type=\"HyperSlab\">") != std::string::npos);
  CHECK(z_lo_last.find(">3 0 0 1 1 1 1 4 4</DataItem>") != std::string::npos);
  CHECK(z_lo_last.find("<DataItem Dimensions=\"4 4 4\" NumberType=\"Float\" Precision=\"8\" "
                       "Format=\"HDF\">wear.h5:/z_lo/interval_rate<") != std::string::npos);
  const std::vector<HdfItem> items = hdf_items(xml);
  CHECK(items.size() == 6 * 3 * 5);   // 6 walls x 3 attributes, the run and 4 intervals
  for (const HdfItem& h : items) {
    CHECK(h.file == "wear.h5");
    CHECK(squeezed(dims_of(f, h.path.c_str())) == squeezed(h.dims));
  }
  // The new per-area and per-interval datasets against eroded_mass and interval_eroded_mass.
  {
    const std::vector<double> mass = read<double>(f, "/y_lo/eroded_mass", H5T_NATIVE_DOUBLE, 16);
    const std::vector<double> area = read<double>(f, "/y_lo/area", H5T_NATIVE_DOUBLE, 16);
    const std::vector<double> per_area = read<double>(f, "/y_lo/mass_per_area", H5T_NATIVE_DOUBLE, 16);
    const std::vector<double> per_k = read<double>(f, "/y_lo/interval_eroded_mass", H5T_NATIVE_DOUBLE, 64);
    const std::vector<double> k_rate = read<double>(f, "/y_lo/interval_rate", H5T_NATIVE_DOUBLE, 64);
    const std::vector<double> k_mmy = read<double>(f, "/y_lo/interval_thickness_rate", H5T_NATIVE_DOUBLE, 64);
    const double rho_w = c.erosion->walls[2].wall_density;
    // One or two correctly rounded operations each: 1e-15 relative is a few ulp.
    for (std::size_t b = 0; b < 16; ++b) {
      CHECK(per_area[b] == doctest::Approx(mass[b] / area[b]).epsilon(1e-15));
      for (std::size_t k = 0; k < 4; ++k) {
        const double r = per_k[b + 16 * k] / area[b] / 0.005;
        CHECK(k_rate[b + 16 * k] == doctest::Approx(r).epsilon(1e-12));   // the interval length: 0.005 up to round-off
        CHECK(k_mmy[b + 16 * k] == doctest::Approx(r / rho_w * 1e3 * 365.25 * 86400.0).epsilon(1e-12));
      }
    }
  }
  H5Fclose(f);
  // Totals of n positive terms in two different orders (log order, and per bin then over bins):
  // each differs from the exact sum by at most (n - 1) eps relative.
  REQUIRE(total_log > 0.0);
  CHECK(total_file == doctest::Approx(total_log).epsilon(2.0 * static_cast<double>(n) * eps));
  REQUIRE(sum.wear);
  CHECK(sum.wear->impacts == n);
  CHECK(sum.wear->eroded_mass == doctest::Approx(total_log).epsilon(2.0 * static_cast<double>(n) * eps));
  REQUIRE(sum.wear->worst);
  CHECK(sum.wear->worst->thickness_rate > 0.0);
  const std::string json = slurp_text(dir.path() / "summary.json");
  CHECK(JsonCheck::valid(json));
  CHECK(json.find("\"erosion\": {\"walls\": [{\"wall\": \"x_lo\", \"model\": \"dnv\", \"material\": \"carbon_steel\"") !=
        std::string::npos);
  CHECK(json.find("\"worst_bin\": {\"wall\": ") != std::string::npos);
  CHECK(slurp_text(dir.path() / "summary.txt").find("  erosion    x_lo dnv (carbon_steel)") != std::string::npos);
}

TEST_CASE("wear: the map does not depend on the thread count") {
  TempDir dir1("wear_t1"), dir2("wear_t2");
  const int threads = omp_get_max_threads();
  omp_set_num_threads(1);
  const RunSummary a = run_case(with_erosion(run_erosion), dir1.path());
  omp_set_num_threads(2);
  const RunSummary b = run_case(with_erosion(run_erosion), dir2.path());
  omp_set_num_threads(threads);
  REQUIRE(a.wear);
  REQUIRE(b.wear);
  CHECK(a.wear->impacts == b.wear->impacts);
  CHECK(std::memcmp(&a.wear->eroded_mass, &b.wear->eroded_mass, sizeof(double)) == 0);
  CHECK(slurp_text(dir1.path() / "wear.h5") == slurp_text(dir2.path() / "wear.h5"));
}

TEST_CASE("wear: without [erosion] no wear.h5 is written") {
  TempDir dir("wear_none");
  const RunSummary s = run_case(base, dir.path());
  CHECK(!s.wear);
  CHECK(!std::filesystem::exists(dir.path() / "wear.h5"));
  CHECK(slurp_text(dir.path() / "summary.json").find("\"erosion\"") == std::string::npos);
}
