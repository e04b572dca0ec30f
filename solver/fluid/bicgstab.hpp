// Jacobi-preconditioned BiCGSTAB (H. A. van der Vorst, SIAM J. Sci. Stat. Comput. 13 (1992)
// 631-644) on the fluid's matrices: its vector updates fused into four passes over the rows per
// iteration, and no heap allocation once the workspace has the system's size.
//
// The matrix is taken in diagonal form: an entry in row c and column c + o, o one of the grid's
// neighbour offsets (+-1, +-nx, +-nx ny), goes to the coefficient array of offset o; any other
// entry (a periodic wrap) is kept in a short list of exceptions. The products then run down unit
// strides (vectorised), reading zeros from a halo around the vectors where a coefficient is zero.
//
//   stops when |r| <= tol |b| (r the recursive residual) or after max_iter iterations;
//   restarts the shadow residual r0 = r when r0 . r falls to round-off relative to |r0|^2.
//
// Every dot product is summed over a fixed number of row blocks, each in row order, the blocks
// in block order (ordered_sum.hpp), so the iterates do not depend on the thread count. `parallel`
// shares the blocks out over the OpenMP threads (worth it on large grids only).
#pragma once

#include <Eigen/Core>
#include <array>
#include <vector>

#include "solver/fluid/linear_solver.hpp"   // InitialResidual
#include "solver/fluid/multigrid.hpp"       // SparseMatrix
#include "solver/fluid/stencil_matrix.hpp"

namespace sluice::fluid {

struct BicgstabReport {
  int iterations;
  double residual;   ///< |r| / |b| at the end (0 for b = 0)
  bool converged;
};

class Bicgstab {
 public:
  /// Takes the matrix (its values are copied) of a grid of this shape; the Jacobi preconditioner
  /// is its inverse diagonal (a zero diagonal entry counts as 1).
  /// same_pattern: the caller knows the pattern is that of the last call (skips the comparison).
  void set_matrix(const SparseMatrix& a, GridShape shape, bool same_pattern = false);
  /// Takes the matrix in its diagonal form without copying it: `m` must stay unchanged and alive
  /// until the last solve with it.
  void set_matrix(const StencilMatrix& m, GridShape shape);
  /// x: initial guess in, solution out (n values each). initial: if given, receives the initial
  /// guess's residual (each sum over the row blocks in row order, as ordered_sum.hpp).
  BicgstabReport solve(const double* b, double* x, double tol, int max_iter, bool parallel,
                       InitialResidual* initial = nullptr);
  BicgstabReport solve(const Eigen::VectorXd& b, Eigen::VectorXd& x, double tol, int max_iter, bool parallel) {
    return solve(b.data(), x.data(), tol, max_iter, parallel);
  }

 private:
  /// v = A x over rows [lo, hi) of row block b; x is a halo vector.
  void product(const double* x, double* v, int b, int lo, int hi) const;
  /// The diagonals present on a grid of this shape (an axis of one cell has none); sizes the halo
  /// vectors.
  void set_offsets(GridShape shape);
  /// Sizes the work vectors for n rows; block ranges of the (row-sorted) exceptions.
  void set_rows(int n);
  /// dinv_ and rowsum_ from the diagonals and exceptions.
  void set_inverse_diagonal();
  struct Exception {
    int row, col, pos;
    double value;
  };
  int n_ = -1, halo_ = 0, diagonals_ = 0;
  const double* diag_ptr_ = nullptr;                // the diagonal in use (own or the stencil's)
  std::array<const double*, 6> coef_ptr_{};         // ... and each offset's coefficients
  const StencilMatrix* stencil_ = nullptr;          // the stencil whose exceptions are set up
  long nnz_ = -1;
  std::vector<int> outer_, inner_;      // the pattern the positions below belong to
  std::vector<int> diag_pos_;           // value-array position of each row's diagonal (-1: none)
  std::array<std::vector<int>, 6> pos_; // ... of each row's coefficient of each offset
  std::array<int, 6> offset_{}, slot_{};   // each diagonal's offset and stencil slot
  std::vector<double> diag_, dinv_, rowsum_;
  std::array<std::vector<double>, 6> coef_;
  std::vector<Exception> exceptions_;   // sorted by row
  std::vector<int> exc_begin_;          // exceptions of row block b: [exc_begin_[b], exc_begin_[b + 1])
  Eigen::VectorXd r_, r0_, p_, v_, s_, t_;
  std::vector<double> y_, z_, xh_;      // halo vectors: n + 2 halo, the halo zero
};

}  // namespace sluice::fluid
