// A matrix with the fixed (2 dim + 1)-point pattern of the fluid grid, held in diagonal form:
// row c of A x is
//   diagonal(c) x_c + sum_s coefficient(c, s) x_neighbour(c, s)
// with one array per neighbour slot s, indexed by row (slot_values(s)[c]). A slot whose
// neighbour is the cell at the regular offset (c - stride for a low slot, c + stride for a high
// one) keeps its coefficient there; a periodic wrap keeps it in a short list (wraps()), a slot
// whose neighbour is the cell itself (a periodic axis of one cell) adds to the diagonal. The
// assembly adds into these arrays (one row per thread iteration, no allocation); the native
// BiCGSTAB multiplies with them directly, and the compressed row form for Eigen's solvers is
// refilled from them on request. Solid cells have only their diagonal (identity rows).
// Row index = cell index (grid.hpp).
#pragma once

#include <vector>

#include "solver/fluid/topology.hpp"

namespace sluice::fluid {

class StencilMatrix {
 public:
  StencilMatrix(const Grid& g, const Topology& t);

  [[nodiscard]] int rows() const noexcept { return n_; }
  [[nodiscard]] int slots() const noexcept { return slots_; }

  /// Zeroes row c.
  void clear_row(int c) noexcept {
    vals_[c] = 0.0;
    for (int s = 0; s < slots_; ++s) vals_[target_[c * slots_ + s]] = 0.0;
  }
  void add_diagonal(int c, double v) noexcept { vals_[c] += v; }
  /// Sets the diagonal of row c; only in a matrix without self-neighbours (no periodic axis of
  /// one cell), whose diagonal is only what add_diagonal put there.
  void set_diagonal(int c, double v) noexcept { vals_[c] = v; }
  [[nodiscard]] bool has_self_neighbours() const noexcept { return self_neighbours_; }
  /// Adds v to the coefficient of neighbour slot s of row c; only for a slot with a neighbour.
  void add_neighbour(int c, int s, double v) noexcept { vals_[target_[c * slots_ + s]] += v; }

  [[nodiscard]] const double* diagonal() const noexcept { return vals_.data(); }
  /// Coefficients of slot s by row: zero where the slot has no neighbour at its regular offset.
  [[nodiscard]] const double* slot_values(int s) const noexcept { return vals_.data() + (1 + s) * static_cast<long>(n_); }
  /// A periodic wrap: the coefficient of column `col` in row `row` is value(index).
  struct Wrap {
    int row, col, index;
  };
  [[nodiscard]] const std::vector<Wrap>& wraps() const noexcept { return wraps_; }
  [[nodiscard]] double value(int index) const noexcept { return vals_[index]; }

  /// The compressed row form, its values refilled from the diagonal form.
  [[nodiscard]] const SparseMatrix& matrix();

 private:
  int n_, slots_;
  bool self_neighbours_ = false;
  std::vector<double> vals_;   // diagonal, then each slot's array, then the wraps' values
  std::vector<int> target_;    // [c * slots + s]: where that coefficient lives in vals_
  std::vector<Wrap> wraps_;
  SparseMatrix a_;
  std::vector<int> csr_diag_, csr_nb_;   // positions in a_'s value array (-1: no neighbour)
};

}  // namespace sluice::fluid
