// Linear solvers for the fluid equations: Eigen's preconditioned CG (symmetric pressure
// correction) or BiCGSTAB (any matrix), with a Jacobi, incomplete-factorisation or geometric
// multigrid preconditioner (multigrid.hpp); or a sparse direct LDL^T factorisation (CHOLMOD's
// simplicial LDL^T, fill-reducing ordering by AMD or METIS, CHOLMOD's choice) for symmetric
// positive definite matrices.
// BiCGSTAB with Jacobi, the momentum and turbulence solver, is sluice's own (bicgstab.hpp):
// allocation-free, its products on the grid's diagonals, the same iterates on any thread count.
//
//   A x = b,   stopped when |b - A x| <= tol |b| (Eigen's recursive residual), or at max_iter.
//
// Choices written down here:
//   * Method::ldlt analyses the pattern (ordering, elimination tree) at the first compute() and
//     only refactorises the values at later ones: the fluid matrices keep their pattern for the
//     whole run. Its solve is exact to round-off (tol and max_iter are not used). It needs a
//     regular matrix: the pressure correction always is (a reference cell or a pressure outlet
//     fixes its level); a singular one is refused with an error.
//   * Method::automatic is resolved once, from the grid and the number of solves per matrix:
//     ldlt up to kDirectMaxCells2d cells in 2D and kDirectMaxCells3d in 3D (fewer with one solve
//     per matrix), CG with the given preconditioner above (perf/README.md, "Transient fluid
//     step", gives the measured crossovers).
//   * Tolerance and iteration cap are always set explicitly (Eigen's defaults are machine
//     epsilon and 2n).
//   * CG runs on the full matrix (Eigen's Lower|Upper mode): that is the only mode in which Eigen
//     threads the sparse matrix-vector product (row-major, OpenMP).
//   * Preconditioner::ilu means Eigen's IncompleteLUT for BiCGSTAB and Eigen's IncompleteCholesky
//     for CG (CG needs a symmetric preconditioner; an ILU of a symmetric matrix is not one).
//   * Singular systems (all-Neumann pressure correction: each connected block of the matrix whose
//     rows sum to zero has the constant as null vector): the right-hand side is projected onto the
//     range of A (its mean over each such block is removed: this is the least-squares treatment of
//     a slightly inconsistent source), the system is solved, and the solution's mean over each
//     block is reset to the initial guess's mean (the solve never shifts the pressure level the
//     caller chose). The reported residual is that of the projected system.
//   * compute() copies the matrix, so the caller's matrix may change or die afterwards. A matrix
//     with the pattern of the last one keeps the solver object and the singular blocks found
//     for that pattern (the fluid's matrices keep which rows sum to zero for the whole run: it
//     follows from the boundary conditions, not from the values).
// Units: those of the caller's matrix and vectors.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <memory>

#include "solver/fluid/multigrid.hpp"

namespace sluice::fluid {

class StencilMatrix;

/// The initial guess's residual as residual.hpp defines it: sum |b - A x| and its normalisation
/// sum (|A x - xbar A 1| + |b - xbar A 1|).
struct InitialResidual {
  double residual = 0.0, norm = 0.0;
};

enum class Preconditioner { jacobi, ilu, multigrid };
enum class Method { cg, bicgstab, ldlt, automatic };

/// Largest grids on which Method::automatic factorises, when each factorisation serves two or more
/// solves (PISO's correctors) or one (SIMPLEC): perf/README.md measures the crossovers.
inline constexpr long kDirectMaxCells2d = 200'000;
inline constexpr long kDirectMaxCells3d = 3'000;
inline constexpr long kDirectMaxCells2dOneSolve = 10'000;
inline constexpr long kDirectMaxCells3dOneSolve = 1'500;
/// What Method::automatic means on a grid of this shape with `solves` solves per matrix (ldlt or
/// cg); other methods unchanged.
[[nodiscard]] Method resolve_method(Method m, GridShape shape, int solves = 2) noexcept;

struct LinearSolverParams {
  Method method = Method::bicgstab;
  Preconditioner precond = Preconditioner::jacobi;
  double tol = 1e-8;        ///< relative residual |b - A x| / |b|
  int max_iter = 1000;
  MultigridParams multigrid{};   ///< used when precond == multigrid
  double ilut_droptol = 1e-4;    ///< IncompleteLUT drop tolerance (relative to the row norm)
  int ilut_fill = 2;             ///< IncompleteLUT fill factor (kept entries / original entries)
};

struct LinearSolveReport {
  int iterations;
  double residual;   ///< final relative residual
  bool converged;
};

class LinearSolver {
 public:
  /// `solves`: solves per compute() expected, for Method::automatic.
  LinearSolver(LinearSolverParams p, GridShape shape, int solves = 2);
  ~LinearSolver();
  LinearSolver(LinearSolver&&) noexcept;
  LinearSolver& operator=(LinearSolver&&) noexcept;

  /// (Re)analyses when the matrix changes: copies it, finds its singular blocks, builds the
  /// preconditioner (ldlt: factorises, analysing the pattern only the first time).
  void compute(const SparseMatrix& a);
  /// The same from a stencil matrix. BiCGSTAB with Jacobi multiplies with its diagonal form
  /// directly (no copy: `m` must stay unchanged until the last solve); the other methods copy its
  /// compressed row form.
  void compute(StencilMatrix& m);
  /// x: initial guess in, solution out (resized to zero if its size is wrong).
  LinearSolveReport solve(const Eigen::VectorXd& b, Eigen::VectorXd& x);
  /// The same on n = rows values each, after compute(StencilMatrix&). initial: if given, receives
  /// the initial guess's residual as residual.hpp defines it (of the unprojected system).
  LinearSolveReport solve(const double* b, double* x, InitialResidual* initial = nullptr);

  [[nodiscard]] const LinearSolverParams& params() const noexcept { return params_; }
  /// The method in use (Method::automatic resolved).
  [[nodiscard]] Method method() const noexcept { return params_.method; }
  [[nodiscard]] GridShape shape() const noexcept { return shape_; }
  /// Number of singular blocks found by the last compute() (0 for a non-singular matrix).
  [[nodiscard]] int singular_blocks() const noexcept;

 private:
  void factorise(const SparseMatrix& a);

  struct Impl;
  LinearSolverParams params_;
  GridShape shape_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sluice::fluid
