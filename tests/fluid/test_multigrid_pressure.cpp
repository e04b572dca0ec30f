// Multigrid-preconditioned CG on pressure-correction matrices of wall-bounded flows (the matrices
// the fluid solver assembles in pressure_correction.cpp): symmetric, zero-flux (Neumann) walls on
// every side, one reference cell whose diagonal is doubled (fixes the pressure level: a regular
// but nearly singular system), solid cells as identity rows, optionally inlet-like rows (an extra
// diagonal term on the x = 0 face, as a Dirichlet face adds). Checks: MG-CG converges to the
// tolerance asked for (true residual too), its solution matches Jacobi-CG's and a direct
// factorisation's, and a lid-driven cavity / inlet-outflow channel stepped with the multigrid
// pressure solver gives the same flow as with Jacobi-CG.
#include <doctest/doctest.h>

#include <Eigen/SparseCholesky>
#include <cmath>
#include <string>
#include <vector>

#include "solver/fluid/linear_solver.hpp"
#include "tests/fluid/scenes.hpp"
#include "tests/fluid/test_linear_solver_poisson.hpp"

using namespace sluice;
using namespace sluice::fluid;

namespace {

struct PressureCase {
  GridShape shape{32, 32, 1};
  bool solid_block = false;   ///< identity rows in the block x > 1/2, y > 1/2 (cell indices)
  bool inlet = false;         ///< extra diagonal (Dirichlet-like) term on the x = 0 face
  int reference = 0;          ///< cell whose diagonal is doubled (-1: none)
};

/// 5-/7-point matrix with face coefficients k = 1 + 0.9 sin(...) in (0.1, 1.9) (a contrast of
/// 19 like alpha_f and the SIMPLEC d_C vary across a flow), built like
/// assemble_pressure_correction: diag = sum k over fluid neighbours, reference diag doubled.
SparseMatrix pressure_matrix(const PressureCase& c) {
  const GridShape s = c.shape;
  const int n = s.nx * s.ny * s.nz;
  auto solid = [&](int i, int j) { return c.solid_block && 2 * i >= s.nx && 2 * j >= s.ny; };
  std::vector<Eigen::Triplet<double>> t;
  for (int k = 0; k < s.nz; ++k)
    for (int j = 0; j < s.ny; ++j)
      for (int i = 0; i < s.nx; ++i) {
        const int r = i + s.nx * (j + s.ny * k);
        if (solid(i, j)) {
          t.emplace_back(r, r, 1.0);
          continue;
        }
        double diag = 0.0;
        auto link = [&](int ii, int jj, int kk, int axis) {
          if (ii < 0 || jj < 0 || kk < 0 || ii >= s.nx || jj >= s.ny || kk >= s.nz || solid(ii, jj)) return;
          // Symmetric: the coefficient depends on the face (the pair's minimum corner and axis).
          const double fx = std::min(i, ii), fy = std::min(j, jj), fz = std::min(k, kk);
          const double kf = 1.0 + 0.9 * std::sin(0.37 * fx + 0.71 * fy + 0.53 * fz + 1.3 * axis);
          t.emplace_back(r, ii + s.nx * (jj + s.ny * kk), -kf);
          diag += kf;
        };
        link(i - 1, j, k, 0);
        link(i + 1, j, k, 0);
        link(i, j - 1, k, 1);
        link(i, j + 1, k, 1);
        if (s.nz > 1) {
          link(i, j, k - 1, 2);
          link(i, j, k + 1, 2);
        }
        if (c.inlet && i == 0) diag += 2.0;   // half-cell distance to the face: 2 k, k = 1
        if (r == c.reference) diag *= 2.0;
        t.emplace_back(r, r, diag);
      }
  SparseMatrix a(n, n);
  a.setFromTriplets(t.begin(), t.end());
  a.makeCompressed();
  return a;
}

struct Solve {
  LinearSolveReport rep;
  Eigen::VectorXd x;
};

Solve solve(const SparseMatrix& a, GridShape shape, const Eigen::VectorXd& b, Preconditioner pc, double tol) {
  LinearSolverParams p{Method::cg, pc, tol, 20000};
  LinearSolver s(p, shape);
  s.compute(a);
  CHECK(s.singular_blocks() == 0);
  Solve out{{}, Eigen::VectorXd::Zero(b.size())};
  out.rep = s.solve(b, out.x);
  return out;
}

}  // namespace

TEST_CASE("Multigrid pressure: MG-CG on Neumann-walled matrices with a doubled reference diagonal") {
  std::vector<std::pair<std::string, PressureCase>> cases{
      {"2D 32x32 cavity", {{32, 32, 1}, false, false, 0}},
      {"2D 40x10 channel, inlet rows", {{40, 10, 1}, false, true, 0}},
      {"2D 64x64 solid block, reference mid-domain", {{64, 64, 1}, true, false, 64 * 10 + 7}},
      {"2D 41x11 odd", {{41, 11, 1}, false, false, 0}},
      {"3D 16x16x16 cavity", {{16, 16, 16}, false, false, 0}},
      {"3D 24x12x8 channel, inlet rows, solid", {{24, 12, 8}, true, true, 0}},
  };
  // Tolerance 1e-12 on the relative residual for both iterative solves.
  constexpr double tol = 1e-12;
  for (const auto& [case_name, c] : cases) {
    const auto& name = case_name;   // clang before 16 cannot capture a binding in CAPTURE's lambda
    CAPTURE(name);
    const SparseMatrix a = pressure_matrix(c);
    Eigen::VectorXd b = test::random_vector(a.rows(), 7);
    for (Eigen::Index i = 0; i < a.rows(); ++i)
      if (a.row(i).nonZeros() == 1) b[i] = 0.0;   // solid rows: zero right-hand side, as assembled
    const Solve mg = solve(a, c.shape, b, Preconditioner::multigrid, tol);
    const Solve jac = solve(a, c.shape, b, Preconditioner::jacobi, tol);
    REQUIRE(mg.rep.converged);
    REQUIRE(jac.rep.converged);
    // Eigen's CG stops on its recursive residual; the true one may differ by round-off
    // accumulated over the iterations (~ iterations * eps * cond): 10 tol covers it.
    const double true_res = (b - a * mg.x).norm() / b.norm();
    CHECK(true_res < 10.0 * tol);
    // Reference: sparse Cholesky. For an SPD matrix |x - x*| / |x*| <= cond(A) |b - A x| / |b|.
    // cond(A) is estimated by 200 power iterations (lambda_max, from below) and 200 inverse
    // iterations (lambda_min, from above), so the estimate is low: a factor 4 covers that (power
    // iteration on these spectra gets lambda_max within a few per cent).
    const Eigen::SparseMatrix<double> a_cm = a;
    Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> ldlt(a_cm);
    REQUIRE(ldlt.info() == Eigen::Success);
    const Eigen::VectorXd ref = ldlt.solve(b);
    Eigen::VectorXd v = test::random_vector(a.rows(), 3), w = v;
    double lmax = 0.0, lmin_inv = 0.0;
    for (int it = 0; it < 200; ++it) {
      v = a * v.normalized();
      lmax = v.norm();
      w = ldlt.solve(w.normalized());
      lmin_inv = w.norm();
    }
    const double cond = 4.0 * lmax * lmin_inv;
    const double res_jac = (b - a * jac.x).norm() / b.norm();
    const double e_mg = (mg.x - ref).norm() / ref.norm(), e_jac = (jac.x - ref).norm() / ref.norm();
    const double e_mj = (mg.x - jac.x).norm() / ref.norm();
    MESSAGE(name << ": cond ~ " << cond / 4.0 << ", MG-CG " << mg.rep.iterations << " its, Jacobi-CG "
                 << jac.rep.iterations << " its; |x_mg - x_ldlt| " << e_mg << " |x_jac - x_ldlt| " << e_jac
                 << " |x_mg - x_jac| " << e_mj);
    CHECK(e_mg <= cond * true_res);
    CHECK(e_mj <= cond * (true_res + res_jac));
    // The multigrid must actually precondition: far fewer iterations than Jacobi.
    CHECK(mg.rep.iterations * 3 < jac.rep.iterations);
  }
}

namespace {

/// Velocity field after `steps` steps of a scene with the given pressure preconditioner, and
/// whether every linear solve converged.
struct Flow {
  std::array<std::vector<double>, 2> u;
  bool converged = true;
  int pressure_iterations = 0;
};

Flow run(FluidParams p, Preconditioner pc, int steps) {
  p.pressure_solver.precond = pc;
  p.pressure_solver.tol = 1e-12;
  p.pressure_solver.max_iter = 20000;
  p.momentum_solver.tol = 1e-12;
  p.momentum_solver.max_iter = 2000;
  FluidSolver s(p);
  Flow f;
  for (int n = 0; n < steps; ++n) {
    const StepReport r = s.step();
    f.converged = f.converged && r.linear_solves_converged;
    f.pressure_iterations += r.pressure_iterations;
  }
  for (int d = 0; d < 2; ++d) f.u[d] = s.fields().u[d];
  return f;
}

double max_difference(const Flow& a, const Flow& b) {
  double e = 0.0;
  for (int d = 0; d < 2; ++d)
    for (std::size_t i = 0; i < a.u[d].size(); ++i) e = std::max(e, std::abs(a.u[d][i] - b.u[d][i]));
  return e;
}

}  // namespace

TEST_CASE("Multigrid pressure: cavity and inlet/outflow channel flows equal those with Jacobi-CG") {
  using testing::box;
  FluidParams cavity = box(2, {32, 32, 1}, {1.0, 1.0, 1.0});
  cavity.boundary[3].wall_velocity = {1.0, 0.0, 0.0};
  cavity.rho = 1.0;
  cavity.mu = 0.01;
  cavity.dt = 0.01;
  cavity.max_outer = 10;
  FluidParams channel = box(2, {40, 10, 1}, {4.0, 1.0, 1.0});
  channel.boundary[0].kind = BoundaryKind::inlet;
  channel.boundary[0].inlet.profile = InletProfile::parabolic;
  channel.boundary[0].inlet.u_ref = 1.5;
  channel.boundary[0].inlet.axis = 1;
  channel.boundary[0].inlet.span_lo = 0.0;
  channel.boundary[0].inlet.span_hi = 1.0;
  channel.boundary[1].kind = BoundaryKind::outflow;
  channel.rho = 1.0;
  channel.mu = 0.01;
  channel.dt = 0.05;
  channel.max_outer = 10;
  for (const auto& [case_name, p] : {std::pair{std::string("cavity"), cavity}, std::pair{std::string("channel"), channel}}) {
    const auto& name = case_name;   // clang before 16 cannot capture a binding in CAPTURE's lambda
    CAPTURE(name);
    const Flow mg = run(p, Preconditioner::multigrid, 3);
    const Flow jac = run(p, Preconditioner::jacobi, 3);
    CHECK(mg.converged);
    CHECK(jac.converged);
    const double e = max_difference(mg, jac);
    MESSAGE(name << ": pressure iterations MG " << mg.pressure_iterations << ", Jacobi " << jac.pressure_iterations
                 << "; max |u_mg - u_jac| " << e);
    // Both pressure solves stop at 1e-12 relative residual; the measured solution differences
    // of the matrices above are <= ~1e-12 relative, and 3 steps of up to 10 outer iterations carry them into u
    // (velocity scale 1 m/s) with O(1) gain: 1e-9 m/s leaves three decades.
    CHECK(e < 1e-9);
  }
}
