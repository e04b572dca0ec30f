// The fused BiCGSTAB (solver/fluid/bicgstab.hpp) on non-symmetric convection-diffusion stencils,
// 2D and 3D, with periodic axes (entries off the grid's diagonals: the exception list, including
// an axis of two cells where both neighbours are one cell): against a sparse LU solution, the same bits with and without threads, and the same bits
// when solved again with the workspace already sized.
#include <doctest/doctest.h>

#include <Eigen/SparseLU>
#include <array>
#include <cmath>
#include <vector>

#include "solver/fluid/bicgstab.hpp"

using namespace sluice::fluid;

namespace {

/// Upwinded convection (speed along +x) plus diffusion on an nx x ny x nz box with the given
/// periodic axes; Dirichlet (diagonal only) where an axis is not periodic. Diagonally dominant.
SparseMatrix convection_diffusion(GridShape s, std::array<bool, 3> periodic) {
  const int n = s.nx * s.ny * s.nz;
  const std::array<int, 3> dims{s.nx, s.ny, s.nz}, stride{1, s.nx, s.nx * s.ny};
  std::vector<Eigen::Triplet<double, int>> trip;
  for (int c = 0; c < n; ++c) {
    const std::array<int, 3> ijk{c % s.nx, (c / s.nx) % s.ny, c / (s.nx * s.ny)};
    double diag = 0.1;   // a time term
    for (int d = 0; d < 3; ++d) {
      if (dims[d] == 1) continue;
      for (int side = -1; side <= 1; side += 2) {
        int j = ijk[d] + side;
        if (j < 0 || j >= dims[d]) {
          if (!periodic[d]) {
            diag += 2.0;   // wall: Dirichlet half a cell away
            continue;
          }
          j = (j + dims[d]) % dims[d];
        }
        const int nb = c + (j - ijk[d]) * stride[d];
        const double a = 1.0 + (d == 0 && side < 0 ? 3.0 : 0.0) + 0.01 * (c % 7);   // upwind from -x
        trip.emplace_back(c, nb, -a);
        diag += a + (d == 0 && side > 0 ? 0.5 : 0.0);
      }
    }
    trip.emplace_back(c, c, diag);
  }
  SparseMatrix a(n, n);
  a.setFromTriplets(trip.begin(), trip.end());   // duplicates (a periodic axis of two) are summed
  a.makeCompressed();
  return a;
}

Eigen::VectorXd rhs(int n) {
  Eigen::VectorXd b(n);
  for (int i = 0; i < n; ++i) b[i] = std::sin(0.37 * i) + 0.2;
  return b;
}

void check_against_lu(GridShape s, std::array<bool, 3> periodic) {
  const SparseMatrix a = convection_diffusion(s, periodic);
  const int n = static_cast<int>(a.rows());
  const Eigen::VectorXd b = rhs(n);
  Eigen::SparseMatrix<double> ac = a;
  Eigen::SparseLU<Eigen::SparseMatrix<double>> lu(ac);
  REQUIRE(lu.info() == Eigen::Success);
  const Eigen::VectorXd exact = lu.solve(b);

  Bicgstab solver;
  solver.set_matrix(a, s);
  const double tol = 1e-12;
  Eigen::VectorXd x = Eigen::VectorXd::Zero(n), xp = Eigen::VectorXd::Zero(n);
  const BicgstabReport r = solver.solve(b, x, tol, 500, false);
  CHECK(r.converged);
  CHECK(r.iterations > 0);
  CHECK(r.residual <= tol);
  // The recursive residual is the true one to round-off: |b - A x| / |b| a few times tol at most.
  CHECK((b - a * x).norm() / b.norm() < 10 * tol);
  // Error <= condition number x residual; these matrices are well conditioned (dominant diagonal).
  CHECK((x - exact).lpNorm<Eigen::Infinity>() < 1e-9 * exact.lpNorm<Eigen::Infinity>());
  // Threads share the row blocks; every sum is in block order, so the iterates are the same bits.
  const BicgstabReport rp = solver.solve(b, xp, tol, 500, true);
  CHECK(rp.iterations == r.iterations);
  CHECK((xp.array() == x.array()).all());
  // A second solve from the same guess reuses the workspace and gives the same bits.
  Eigen::VectorXd x2 = Eigen::VectorXd::Zero(n);
  solver.solve(b, x2, tol, 500, false);
  CHECK((x2.array() == x.array()).all());
}

}  // namespace

TEST_CASE("bicgstab: 2D convection-diffusion, walls") { check_against_lu({40, 17, 1}, {false, false, false}); }

TEST_CASE("bicgstab: 2D, periodic along x (wrap entries off the diagonals)") {
  check_against_lu({40, 17, 1}, {true, false, false});
}

TEST_CASE("bicgstab: 3D, periodic along y and z, an axis of two cells") {
  check_against_lu({9, 2, 6}, {false, true, true});
}

TEST_CASE("bicgstab: zero right-hand side gives zero at once") {
  const GridShape s{8, 5, 1};
  const SparseMatrix a = convection_diffusion(s, {false, false, false});
  Bicgstab solver;
  solver.set_matrix(a, s);
  Eigen::VectorXd x = Eigen::VectorXd::Constant(a.rows(), 3.0);
  const BicgstabReport r = solver.solve(Eigen::VectorXd::Zero(a.rows()), x, 1e-10, 100, false);
  CHECK(r.iterations == 0);
  CHECK(r.converged);
  CHECK(x.isZero(0.0));
}

TEST_CASE("bicgstab: new values on the same pattern") {
  const GridShape s{30, 12, 1};
  SparseMatrix a = convection_diffusion(s, {true, false, false});
  Bicgstab solver;
  solver.set_matrix(a, s);
  for (int k = 0; k < a.nonZeros(); ++k) a.valuePtr()[k] *= 2.0;   // A -> 2 A: x -> x / 2
  solver.set_matrix(a, s);
  const Eigen::VectorXd b = rhs(static_cast<int>(a.rows()));
  Eigen::VectorXd x = Eigen::VectorXd::Zero(a.rows());
  solver.solve(b, x, 1e-12, 500, false);
  CHECK((b - a * x).norm() / b.norm() < 1e-11);
}
