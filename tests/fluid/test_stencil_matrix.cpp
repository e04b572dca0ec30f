// Stencil matrices in diagonal form (solver/fluid/stencil_matrix.hpp) on real grid topologies:
// walls, a periodic axis (wrap coefficients off the diagonals), a periodic axis of two cells
// (both neighbours one cell) and of one cell (the neighbour is the cell itself), in 2D and 3D.
// The native BiCGSTAB multiplying with the diagonal form must give the solution of the
// compressed-row form (refilled from the same coefficients) solved by a sparse LU, and report
// the initial residual that residual.hpp computes from the compressed-row form.
#include <doctest/doctest.h>

#include <Eigen/SparseLU>
#include <cmath>

#include "solver/fluid/linear_solver.hpp"
#include "solver/fluid/residual.hpp"
#include "solver/fluid/stencil_matrix.hpp"

using namespace sluice::fluid;

namespace {

FluidParams box(int dim, std::array<int, 3> n, std::array<bool, 3> periodic) {
  FluidParams p;
  p.dim = dim;
  for (int d = 0; d < 3; ++d) {
    p.axes[d].n = n[d];
    p.axes[d].hi = 0.1 * (d + 1);
    if (periodic[d]) p.boundary[2 * d].kind = p.boundary[2 * d + 1].kind = BoundaryKind::periodic;
  }
  p.depth = 0.01;
  return p;
}

/// Convection-diffusion-like coefficients: neighbour coefficients that differ per cell and slot,
/// a diagonal that dominates them.
void fill(const Topology& t, StencilMatrix& m) {
  const int n = m.rows(), ns = t.slots();
  for (int c = 0; c < n; ++c) {
    m.clear_row(c);
    double diag = 0.3 + 0.01 * (c % 5);
    for (int s = 0; s < ns; ++s) {
      if (t.neighbour(c, s) < 0) {
        diag += 1.0;   // a wall
        continue;
      }
      const double a = 1.0 + 0.25 * s + 0.02 * (c % 7);
      m.add_neighbour(c, s, -a);
      diag += a + 0.1;
    }
    m.add_diagonal(c, diag);
  }
}

void check(int dim, std::array<int, 3> n, std::array<bool, 3> periodic, bool wraps_expected) {
  const FluidParams p = box(dim, n, periodic);
  const Grid g = Grid::from_params(p);
  const Topology t(g, p);
  StencilMatrix m(g, t);
  fill(t, m);
  CHECK(m.wraps().empty() == !wraps_expected);
  const int rows = m.rows();
  Eigen::VectorXd b(rows), x0(rows);
  for (int i = 0; i < rows; ++i) {
    b[i] = std::sin(0.37 * i) + 0.2;
    x0[i] = 0.1 * std::cos(0.11 * i);
  }
  const SparseMatrix& a = m.matrix();
  Eigen::SparseLU<SparseMatrix> lu;
  lu.compute(a);
  REQUIRE(lu.info() == Eigen::Success);
  const Eigen::VectorXd exact = lu.solve(b);
  const auto [res_ref, norm_ref] = residual_and_norm(a, b, x0);

  LinearSolver solver(LinearSolverParams{Method::bicgstab, Preconditioner::jacobi, 1e-13, 500}, g.shape());
  solver.compute(m);
  Eigen::VectorXd x = x0;
  InitialResidual r0;
  const LinearSolveReport rep = solver.solve(b.data(), x.data(), &r0);
  CHECK(rep.converged);
  // Tolerance 1e-13 on the residual; the matrix is well conditioned (diagonally dominant), so
  // the error is of the same order: 1e-10 leaves room for the conditioning.
  CHECK((x - exact).norm() / exact.norm() < 1e-10);
  // The two residual sums differ only in the order of the additions within a row.
  CHECK(r0.residual == doctest::Approx(res_ref).epsilon(1e-12));
  CHECK(r0.norm == doctest::Approx(norm_ref).epsilon(1e-12));
}

}  // namespace

TEST_CASE("stencil matrix: 2D, walls") { check(2, {23, 9, 1}, {false, false, false}, false); }

TEST_CASE("stencil matrix: 2D, periodic along x (wrap coefficients)") {
  check(2, {23, 9, 1}, {true, false, false}, true);
}

TEST_CASE("stencil matrix: 3D, periodic along y (two cells) and z (one cell: the cell itself)") {
  check(3, {7, 2, 1}, {false, true, true}, true);
}

TEST_CASE("stencil matrix: 3D, periodic along x and z") { check(3, {6, 5, 4}, {true, false, true}, true); }
