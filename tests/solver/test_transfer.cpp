// Particle <-> cell transfer (solver/coupling/transfer.hpp, kernels/coupling/tent_kernel.hpp):
// the tent kernel against literals; per-particle weights summing to 1 on uniform, stretched,
// periodic, walled and partly solid grids in 2D and 3D; the deposit conserving the sum of the
// deposited values (the exact momentum exchange); linear fields interpolated exactly; weights
// continuous as a particle crosses a face, a wall fold or a periodic seam; no weight on solid
// cells; deposition and interpolation bitwise identical on 1 and 2 threads.
#include <doctest/doctest.h>

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <random>
#include <vector>

#include "kernels/coupling/tent_kernel.hpp"
#include "solver/coupling/transfer.hpp"
#include "tests/fluid/scenes.hpp"

namespace {

using sluice::ParticleStore;
using sluice::Vec3d;
using sluice::coupling::Transfer;
using namespace sluice::fluid;

constexpr double eps = std::numeric_limits<double>::epsilon();

struct Mesh {
  Grid grid;
  Topology topo;
  explicit Mesh(const FluidParams& p) : grid(Grid::from_params(p)), topo(grid, p) {}
};

/// The seed geometry's grid (200 x 30 cells on 200 mm x 30 mm, 2D, depth 0.4 mm) with a solid
/// block of 20 x 5 cells in the lower left corner, like a step.
FluidParams seed_like(bool with_block = true) {
  FluidParams p = testing::box(2, {200, 30, 1}, {0.2, 0.03, 1.0});
  p.depth = 4e-4;
  if (with_block) p.solids.push_back(SolidBox{{0.0, 0.0, 0.0}, {0.02, 0.005, 1.0}});
  return p;
}

ParticleStore store_of(const std::vector<Vec3d>& xs) {
  ParticleStore s;
  for (std::size_t i = 0; i < xs.size(); ++i) s.push_back(i, xs[i], {0, 0, 0}, 4e-4);
  return s;
}

/// n positions uniform in [lo, hi] (fixed seed: reproducible).
std::vector<Vec3d> random_positions(std::size_t n, Vec3d lo, Vec3d hi, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<Vec3d> xs(n);
  for (auto& x : xs)
    for (int d = 0; d < 3; ++d) x[d] = lo[d] + (hi[d] - lo[d]) * u(rng);
  return xs;
}

/// Dense weights of particle i (cell -> weight), merging nothing: each cell appears once.
std::map<int, double> dense(const Transfer& t, std::size_t i) {
  std::map<int, double> m;
  const auto c = t.cells(i);
  const auto w = t.weights(i);
  for (std::size_t k = 0; k < c.size(); ++k) m[c[k]] += w[k];
  return m;
}

double max_change(const std::map<int, double>& a, const std::map<int, double>& b) {
  double m = 0.0;
  for (const auto& [c, w] : a) m = std::max(m, std::abs(w - (b.count(c) ? b.at(c) : 0.0)));
  for (const auto& [c, w] : b) m = std::max(m, std::abs(w - (a.count(c) ? a.at(c) : 0.0)));
  return m;
}

/// Every particle's weights are in [0, 1], each cell appears once, and they sum to 1. Bound: the
/// m weights are each divided by their raw sum (relative error eps/2 each) and summed here again
/// (m - 1 more roundings): |sum - 1| <= 2 m eps.
void check_partition_of_unity(const Transfer& t, const Mesh& mesh) {
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto w = t.weights(i);
    const auto c = t.cells(i);
    REQUIRE(!w.empty());
    double sum = 0.0;
    for (std::size_t k = 0; k < w.size(); ++k) {
      REQUIRE(c[k] >= 0);
      REQUIRE(c[k] < mesh.grid.cells());
      REQUIRE(w[k] >= 0.0);
      REQUIRE(w[k] <= 1.0);
      sum += w[k];
    }
    REQUIRE(dense(t, i).size() == c.size());
    CHECK(std::abs(sum - 1.0) <= 2.0 * static_cast<double>(w.size()) * eps);
  }
}

}  // namespace

TEST_CASE("transfer: tent kernel against literals") {
  using namespace sluice::coupling;
  // h = 2, x = 1: K(1) = 1/2, K(2) = 1/4, K(3) = 0; F(1) = 1/2; F(2) = 1 - (1/2)^2/2 = 7/8.
  CHECK(tent(1.0, 2.0, 1.0) == 0.5);
  CHECK(tent(1.0, 2.0, 2.0) == 0.25);
  CHECK(tent(1.0, 2.0, 0.0) == 0.25);
  CHECK(tent(1.0, 2.0, 3.0) == 0.0);
  CHECK(tent_cumulative(1.0, 2.0, -1.0) == 0.0);
  CHECK(tent_cumulative(1.0, 2.0, 0.0) == 0.125);
  CHECK(tent_cumulative(1.0, 2.0, 1.0) == 0.5);
  CHECK(tent_cumulative(1.0, 2.0, 2.0) == 0.875);
  CHECK(tent_cumulative(1.0, 2.0, 3.0) == 1.0);
  CHECK(tent_cumulative(1.0, 2.0, 1e9) == 1.0);
  // The whole support in one cell: exactly 1; a cell beyond the support: exactly 0.
  CHECK(cell_weight(1.0, 2.0, -5.0, 5.0) == 1.0);
  CHECK(cell_weight(1.0, 2.0, 3.0, 4.0) == 0.0);
  CHECK(cell_weight(1.0, 2.0, 0.0, 2.0) == 0.75);
  // F is C1: its slope at and around the kinks of K equals K (central differences, step 1e-6:
  // truncation <= step |K'| = 1e-6 / h^2 = 2.5e-7, round-off eps / step ~ 1e-10).
  for (double s : {-1.0, 1.0, 3.0, 0.3}) {
    const double step = 1e-6;
    const double slope = (tent_cumulative(1.0, 2.0, s + step) - tent_cumulative(1.0, 2.0, s - step)) / (2 * step);
    CHECK(std::abs(slope - tent(1.0, 2.0, s)) <= 1e-6);
  }
}

TEST_CASE("transfer: the kernel folds back at a wall (literal weights)") {
  // Uniform cells of width D = h = 0.1. A particle at the centre of wall cell i = 0 (x = D/2):
  // its tent covers [-D/2, 3D/2]; masses 1/8 beyond the wall, 3/4 in cell 0, 1/8 in cell 1. The
  // part beyond the wall is the mirror image's mass 1/8 in cell 0, so x-weights (7/8, 1/8). Along
  // y the particle sits at an interior cell centre: (1/8, 3/4, 1/8). Renormalising the truncated
  // kernel instead would give 6/7 in cell 0, not 7/8: this literal tells the two apart.
  Mesh m(testing::box(2, {10, 10, 1}, {1.0, 1.0, 1.0}));
  Transfer t(m.grid, m.topo, 0.1);
  t.update(store_of({{0.05, 0.45, 0.5}}));
  const auto d = dense(t, 0);
  REQUIRE(d.size() == 6);   // 2 x 3 cells
  const double wx[2] = {0.875, 0.125}, wy[3] = {0.125, 0.75, 0.125};
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 3; ++j) {
      // Products of eighths are exact; the cumulative values carry one rounding each (eps).
      CHECK(std::abs(d.at(m.grid.index(i, 3 + j, 0)) - wx[i] * wy[j]) <= 4 * eps);
    }
}

TEST_CASE("transfer: weights sum to 1") {
  SUBCASE("uniform 2D, h = one and a half cells") {
    Mesh m(seed_like(false));
    Transfer t(m.grid, m.topo, 1.5e-3);
    const ParticleStore s = store_of(random_positions(3100, {0, 0, 0}, {0.2, 0.03, 4e-4}, 1));
    t.update(s);
    CHECK(t.size() == 3100);
    check_partition_of_unity(t, m);
    // A particle in the open: ceil(2h / dx) + 1 = 4 cells per in-plane axis at most.
    CHECK(t.entries() <= 3100u * 16u);
  }
  SUBCASE("stretched 2D and 3D grids") {
    for (int dim : {2, 3}) {
      FluidParams p = testing::box(dim, {24, 20, 12}, {1.0, 0.5, 0.4});
      p.axes[0].growth = 1.15;
      p.axes[1].growth = 1.2;
      p.axes[1].two_sided = true;
      p.axes[2].growth = 0.9;
      Mesh m(p);
      Transfer t(m.grid, m.topo, 0.05);
      t.update(store_of(random_positions(2000, {0, 0, 0}, {1.0, 0.5, dim == 3 ? 0.4 : 1.0}, 2 + dim)));
      check_partition_of_unity(t, m);
    }
  }
  SUBCASE("near walls and in corners (the kernel folds back)") {
    Mesh m(testing::box(3, {10, 8, 6}, {1.0, 0.8, 0.6}));
    Transfer t(m.grid, m.topo, 0.17);
    std::vector<Vec3d> xs = {{0, 0, 0}, {1.0, 0.8, 0.6}, {0.01, 0.4, 0.3}, {0.99, 0.79, 0.02},
                             {0.5, 1e-12, 0.6 - 1e-12}, {1.05, -0.01, 0.3}};   // the last is outside: clamped
    t.update(store_of(xs));
    check_partition_of_unity(t, m);
    // Clamping: the outside particle weighs like the one on the corner edge of the box.
    ParticleStore on_edge = store_of({{1.0, 0.0, 0.3}});
    Transfer t2(m.grid, m.topo, 0.17);
    t2.update(on_edge);
    CHECK(dense(t, 5) == dense(t2, 0));
  }
  SUBCASE("periodic wrap, particle images outside the box") {
    FluidParams p = testing::box(2, {16, 10, 1}, {1.6, 1.0, 1.0});
    testing::set_periodic(p, 0);
    Mesh m(p);
    Transfer t(m.grid, m.topo, 0.25);
    std::vector<Vec3d> xs = {{0.0, 0.5, 0},   {1.6, 0.5, 0},  {0.05, 0.5, 0},
                             {1.58, 0.02, 0}, {-0.3, 0.5, 0}, {1.3, 0.5, 0}};
    t.update(store_of(xs));
    check_partition_of_unity(t, m);
    // Wrapping: x = 0 and x = L are the same point; x = -0.3 is x = 1.3. Wrapping -0.3 rounds
    // the position by ~eps L; weights move by at most 2/h per unit length: 64 eps is 5x that.
    CHECK(max_change(dense(t, 0), dense(t, 1)) <= 64 * eps);
    CHECK(max_change(dense(t, 4), dense(t, 5)) <= 64 * eps);
    // A particle on the seam has weight on both sides of it.
    const auto d0 = dense(t, 0);
    CHECK(d0.count(m.grid.index(0, 5, 0)) == 1);
    CHECK(d0.count(m.grid.index(15, 5, 0)) == 1);
    CHECK(d0.at(m.grid.index(0, 5, 0)) == doctest::Approx(d0.at(m.grid.index(15, 5, 0))).epsilon(1e-12).scale(0));
  }
  SUBCASE("kernel wider than the axis (images repeat)") {
    FluidParams p = testing::box(2, {3, 4, 1}, {0.3, 0.4, 1.0});
    testing::set_periodic(p, 1);
    Mesh m(p);
    Transfer t(m.grid, m.topo, 0.7);   // 2h = 1.4: more than four times each axis
    t.update(store_of(random_positions(50, {0, 0, 0}, {0.3, 0.4, 1.0}, 7)));
    check_partition_of_unity(t, m);
    CHECK(t.entries() == 50u * 12u);   // every cell once per particle
  }
  SUBCASE("next to solid cells (seed-like step)") {
    Mesh m(seed_like());
    Transfer t(m.grid, m.topo, 1e-3);
    // Particles hugging the block's top and right faces and its corner.
    const ParticleStore s = store_of(random_positions(2000, {0.0, 0.0, 0.0}, {0.025, 0.01, 4e-4}, 11));
    ParticleStore fluid_only;
    for (std::size_t i = 0; i < s.size(); ++i) {
      const Vec3d x = s.position(i);
      if (!(x.x < 0.02 && x.y < 0.005)) fluid_only.push_back(i, x, {0, 0, 0}, 4e-4);
    }
    t.update(fluid_only);
    CHECK(t.stranded() == 0);
    check_partition_of_unity(t, m);
  }
}

TEST_CASE("transfer: no weight on solid cells, and a particle inside a solid block is stranded") {
  Mesh m(seed_like());
  Transfer t(m.grid, m.topo, 1e-3);
  // Particles within 1.5 h of the block (above it and beside it), as in the seed scene behind the step.
  std::vector<Vec3d> xs;
  for (int k = 0; k < 40; ++k) {
    xs.push_back({0.0005 * k, 0.005 + 1e-4 + 1e-5 * k, 0});
    xs.push_back({0.02 + 1e-5 * k, 0.000125 * k, 0});
  }
  t.update(store_of(xs));
  CHECK(t.stranded() == 0);
  bool touched_solid = false;   // the kernel would reach into the block without the mask
  for (std::size_t i = 0; i < t.size(); ++i) {
    const auto c = t.cells(i);
    const auto w = t.weights(i);
    for (std::size_t k = 0; k < c.size(); ++k) {
      if (m.topo.solid(c[k])) {
        touched_solid = true;
        CHECK(w[k] == 0.0);
      }
    }
  }
  CHECK(touched_solid);
  check_partition_of_unity(t, m);
  // Deposit of ones: solid cells stay exactly 0 and the total is the particle count.
  CellArray cell(m.grid.cells(), 0.0);
  const std::vector<double> ones(xs.size(), 1.0);
  t.deposit(ones.data(), cell);
  double total = 0.0;
  for (int c = 0; c < m.grid.cells(); ++c) {
    if (m.topo.solid(c)) CHECK(cell[c] == 0.0);
    total += cell[c];
  }
  // N = 80 particles of m <= 9 weights (h = one cell: 3 cells per axis), each set summing to 1
  // within 2 m eps, plus one rounding per addition into the cells and here: 4 N m eps.
  CHECK(std::abs(total - 80.0) <= 4.0 * 80 * 9 * eps);

  // Deep inside the block (more than h from any fluid cell): all weight on the nearest fluid cell.
  Transfer t2(m.grid, m.topo, 1e-3);
  t2.update(store_of({{0.0102, 0.00255, 0}}));
  CHECK(t2.stranded() == 1);
  const auto d = dense(t2, 0);
  double one = 0.0;
  int where = -1;
  for (const auto& [c, w] : d)
    if (w > 0.0) { one += w; where = c; }
  CHECK(one == 1.0);
  REQUIRE(where >= 0);
  CHECK(!m.topo.solid(where));
  CHECK(where == m.grid.index(10, 5, 0));   // the fluid cell just above the block, 3 cells up
}

TEST_CASE("transfer: deposit total equals the sum of the values (exact momentum exchange)") {
  for (int dim : {2, 3}) {
    CAPTURE(dim);
    FluidParams p = dim == 2 ? seed_like() : testing::box(3, {20, 12, 10}, {0.2, 0.12, 0.1});
    if (dim == 3) {
      testing::set_periodic(p, 2);
      p.solids.push_back(SolidBox{{0.0, 0.0, 0.0}, {0.05, 0.03, 0.1}});
      p.axes[0].growth = 1.05;
    }
    Mesh m(p);
    Transfer t(m.grid, m.topo, dim == 2 ? 1e-3 : 0.012);
    std::vector<Vec3d> xs;
    const Vec3d hi = dim == 2 ? Vec3d{0.2, 0.03, 4e-4} : Vec3d{0.2, 0.12, 0.1};
    for (const Vec3d& x : random_positions(3100, {0, 0, 0}, hi, 21))
      if (!(x.x < (dim == 2 ? 0.02 : 0.05) && x.y < (dim == 2 ? 0.005 : 0.03))) xs.push_back(x);
    const ParticleStore s = store_of(xs);
    t.update(s);
    std::mt19937_64 rng(5);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    std::vector<double> v(xs.size());
    for (double& x : v) x = 3.0 * u(rng);   // a drag force component [N]: any sign
    CellArray cell(m.grid.cells(), 0.0);
    t.deposit(v.data(), cell);
    double sum_v = 0.0, sum_c = 0.0, max_v = 0.0;
    std::size_t max_m = 0;
    for (std::size_t i = 0; i < v.size(); ++i) {
      sum_v += v[i];
      max_v = std::max(max_v, std::abs(v[i]));
      max_m = std::max(max_m, t.weights(i).size());
    }
    for (double x : cell) sum_c += x;
    // Bound: sum_c dep_c = sum_i v_i (sum_c w_ic) with |sum_c w_ic - 1| <= 2 m eps, plus one
    // rounding per product and per addition in the cell sums and in the two totals here:
    // |sum_c - sum_v| <= 4 N m eps max|v| (N particles, m entries per particle at most).
    const double bound = 4.0 * static_cast<double>(v.size() * max_m) * eps * max_v;
    CHECK(std::abs(sum_c - sum_v) <= bound);
    // And well inside it in practice (the bound is a worst case, errors of random sign cancel).
    MESSAGE("dim " << dim << ": |sum cells - sum values| = " << std::abs(sum_c - sum_v) << " (bound " << bound << ")");

    // Deposition is the transpose of interpolation: sum_c f_c dep(v)_c = sum_i v_i interp(f)_i,
    // so the power the fluid gets from the drag equals what the particles lose. Both sides are
    // the same double sum in different orders: bound 4 N m eps max|v| max|f|.
    CellArray f(m.grid.cells());
    for (int c = 0; c < m.grid.cells(); ++c) f[c] = std::sin(37.0 * m.grid.centre(c).x) + m.grid.centre(c).y;
    std::vector<double> fi;
    t.interpolate(f, fi);
    REQUIRE(fi.size() == v.size());
    double lhs = 0.0, rhs = 0.0, max_f = 0.0;
    for (int c = 0; c < m.grid.cells(); ++c) { lhs += f[c] * cell[c]; max_f = std::max(max_f, std::abs(f[c])); }
    for (std::size_t i = 0; i < v.size(); ++i) rhs += v[i] * fi[i];
    CHECK(std::abs(lhs - rhs) <= 4.0 * static_cast<double>(v.size() * max_m) * eps * max_v * max_f);
  }
}

// Why a linear field comes out exactly (uniform cell width D, h = k D, away from walls): the cell
// weights are w_c = int_{cell c} K(s - x) ds, so sum_c w_c x_c = int K(s - x) (s + e(s)) ds with
// e(s) = x_c(s) - s the sawtooth from a point to its cell centre (period D, mean 0). The tent is
// symmetric about x, so int K(s - x) s ds = x; and the tent is the convolution of two boxes of
// width h = k D, each of which averages e over whole periods to 0, so int K(s - x) e(s) ds = 0.
// Hence sum_c w_c f(x_c) = f(x) for f linear. With h not a multiple of D the sawtooth term is
// not zero: the last subcase shows the error is then real (a condition, not a tolerance).
TEST_CASE("transfer: a linear field is interpolated exactly away from walls (uniform grid)") {
  for (int dim : {2, 3}) {
    CAPTURE(dim);
    FluidParams p = testing::box(dim, {20, 16, 12}, {2.0, 1.6, 1.2});   // D = 0.1 on every axis
    Mesh m(p);
    CellArray f(m.grid.cells());
    auto lin = [](const Vec3d& x, int dim_) { return 0.3 + 2.0 * x.x - 1.5 * x.y + (dim_ == 3 ? 0.7 * x.z : 0.0); };
    for (int c = 0; c < m.grid.cells(); ++c) f[c] = lin(m.grid.centre(c), dim);
    for (double k : {1.0, 2.0, 1.5}) {
      CAPTURE(k);
      const double h = k * 0.1;
      Transfer t(m.grid, m.topo, h);
      // Farther than h from every wall.
      const double hz = dim == 3 ? 1.2 : 1.0;
      const Vec3d lo{h + 1e-9, h + 1e-9, dim == 3 ? h + 1e-9 : 0.0};
      const Vec3d hi{2.0 - h - 1e-9, 1.6 - h - 1e-9, dim == 3 ? hz - h - 1e-9 : 0.0};
      const std::vector<Vec3d> xs = random_positions(500, lo, hi, 31);
      t.update(store_of(xs));
      std::vector<double> out;
      t.interpolate(f, out);
      double err = 0.0;
      for (std::size_t i = 0; i < xs.size(); ++i) err = std::max(err, std::abs(out[i] - lin(xs[i], dim)));
      if (k != 1.5) {
        // |f| <= 5 here; m <= 125 products and sums, each rounding by eps |f|: 1e-12 is 8x that.
        CHECK(err <= 1e-12);
      } else {
        CHECK(err > 1e-6);   // the sawtooth term survives: up to ~ D (D/h)^2 / pi^3 times the gradient
      }
    }
  }
}

TEST_CASE("transfer: weights change continuously as a particle crosses a face, a fold and a seam") {
  // Per step dx the 1D cell weight changes by |K(a) - K(b)| dx <= dx / h, twice that where a
  // mirror image adds its own (a wall fold); other axes multiply by a weight <= 1. So every
  // weight changes by at most 2 dx / h (+ round-off, 1e-14) per step: no jump anywhere.
  FluidParams p = testing::box(2, {20, 10, 1}, {1.0, 0.5, 1.0});
  p.axes[0].growth = 1.1;   // stretched: the faces are not on a lattice
  testing::set_periodic(p, 0);
  Mesh m(p);
  const double h = 0.06, step = 1e-5;
  Transfer t(m.grid, m.topo, h);
  struct Path { Vec3d start; int axis; const char* what; };
  const double face = m.grid.face(0, 7);
  const Path paths[] = {{{face - 0.1, 0.23, 0}, 0, "interior faces along x"},
                        {{0.4, 0.1, 0}, 1, "towards and onto the wall y = 0 (fold)"},
                        {{0.9, 0.3, 0}, 0, "across the periodic seam x = L"}};
  for (const Path& path : paths) {
    CAPTURE(path.what);
    const int steps = 20000;   // 0.2 m: several faces
    const double dir = path.axis == 1 ? -1.0 : 1.0;
    std::vector<Vec3d> xs(steps + 1);
    for (int k = 0; k <= steps; ++k) {
      xs[k] = path.start;
      xs[k][path.axis] += dir * step * k;
      if (path.axis == 1) xs[k][1] = std::max(xs[k][1], 0.0);   // stays on the wall at the end
    }
    t.update(store_of(xs));
    double worst = 0.0;
    for (int k = 0; k < steps; ++k) worst = std::max(worst, max_change(dense(t, k), dense(t, k + 1)));
    CHECK(worst <= 2.0 * step / h + 1e-14);
    CHECK(worst > 0.0);
  }
}

TEST_CASE("transfer: weights stay continuous next to a solid block (Lipschitz, not a jump)") {
  // Renormalising by the fluid part of the kernel makes the bound depend on that part; instead
  // of a constant, check Lipschitz behaviour: the largest change per step shrinks tenfold when
  // the step does (a jump would not shrink at all).
  Mesh m(seed_like());
  const double h = 1e-3;
  Transfer t(m.grid, m.topo, h);
  auto worst_for = [&](double step, int steps) {
    // Along y over the block's right face x = 0.02, then along x over its top y = 0.005.
    std::vector<Vec3d> xs;
    for (int k = 0; k <= steps; ++k) xs.push_back({0.0203, 0.0035 + step * k, 0});
    for (int k = 0; k <= steps; ++k) xs.push_back({0.0185 + step * k, 0.0053, 0});
    t.update(store_of(xs));
    double worst = 0.0;
    for (int k = 0; k < steps; ++k) {
      worst = std::max(worst, max_change(dense(t, k), dense(t, k + 1)));
      worst = std::max(worst, max_change(dense(t, steps + 1 + k), dense(t, steps + 2 + k)));
    }
    return worst;
  };
  const double coarse = worst_for(1e-5, 300), fine = worst_for(1e-6, 3000);
  CHECK(coarse < 0.1);
  CHECK(fine < coarse / 5.0);   // Lipschitz: ratio 10 up to where the maximum falls on the path
}

TEST_CASE("transfer: deposition and interpolation are bitwise identical on 1 and 2 threads") {
  FluidParams p = testing::box(3, {24, 16, 12}, {0.24, 0.16, 0.12});
  testing::set_periodic(p, 0);
  p.axes[1].growth = 1.07;
  p.solids.push_back(SolidBox{{0.1, 0.0, 0.0}, {0.14, 0.04, 0.12}});
  Mesh m(p);
  std::vector<Vec3d> xs;
  for (const Vec3d& x : random_positions(8000, {0, 0, 0}, {0.24, 0.16, 0.12}, 41))   // above the parallel threshold
    if (!(x.x > 0.1 && x.x < 0.14 && x.y < 0.04)) xs.push_back(x);
  const ParticleStore s = store_of(xs);
  std::vector<double> v(xs.size());
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = std::cos(0.37 * static_cast<double>(i));
  CellArray f(m.grid.cells());
  for (int c = 0; c < m.grid.cells(); ++c) f[c] = std::sin(0.11 * c);

  const int saved = omp_get_max_threads();
  struct Result { CellArray dep; std::vector<double> interp; std::size_t entries; };
  auto run = [&](int threads) {
    omp_set_num_threads(threads);
    Transfer t(m.grid, m.topo, 0.013);
    t.update(s);
    Result r{CellArray(m.grid.cells(), 1.0), {}, t.entries()};
    t.deposit(v.data(), r.dep);
    t.interpolate(f, r.interp);
    return r;
  };
  const Result one = run(1), two = run(2);
  omp_set_num_threads(saved);
  CHECK(one.entries == two.entries);
  REQUIRE(one.dep.size() == two.dep.size());
  REQUIRE(one.interp.size() == two.interp.size());
  CHECK(std::memcmp(one.dep.data(), two.dep.data(), one.dep.size() * sizeof(double)) == 0);
  CHECK(std::memcmp(one.interp.data(), two.interp.data(), one.interp.size() * sizeof(double)) == 0);
}

TEST_CASE("transfer: buffers are reused (no growth when the particles move)") {
  Mesh m(seed_like());
  Transfer t(m.grid, m.topo, 1e-3);
  std::vector<Vec3d> xs = random_positions(3100, {0.021, 0.0051, 0}, {0.2, 0.03, 4e-4}, 51);
  t.update(store_of(xs));
  const std::size_t bytes = t.bytes();
  CHECK(bytes > 0);
  // A particle's entry count depends on its y (unchanged) and on its x only near the outlet wall,
  // where it drops: moving towards the outlet never needs more entries, so no buffer grows.
  for (auto& x : xs) x.x = std::min(x.x + 3e-4, 0.2);
  t.update(store_of(xs));
  CHECK(t.bytes() == bytes);
}
