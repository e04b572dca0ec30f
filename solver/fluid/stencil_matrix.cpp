// Fixed-pattern stencil matrix in diagonal form (see stencil_matrix.hpp).
#include "solver/fluid/stencil_matrix.hpp"

#include <algorithm>

namespace sluice::fluid {

StencilMatrix::StencilMatrix(const Grid& g, const Topology& t) : n_(g.cells()), slots_(t.slots()) {
  const int n = n_;
  const GridShape sh = g.shape();
  const int stride[3] = {1, sh.nx, sh.nx * sh.ny};
  target_.assign(static_cast<std::size_t>(n) * slots_, 0);
  std::vector<Eigen::Triplet<double, int>> trip;
  trip.reserve(static_cast<std::size_t>(n) * (slots_ + 1));
  int next = (1 + slots_) * n;   // first wrap value
  for (int c = 0; c < n; ++c) {
    trip.emplace_back(c, c, 0.0);
    for (int s = 0; s < slots_; ++s) {
      const int nb = t.neighbour(c, s);
      const int regular = c + ((s & 1) ? stride[s / 2] : -stride[s / 2]);
      int& tg = target_[c * slots_ + s];
      tg = (1 + s) * n + c;   // also for a slot without a neighbour: stays zero
      if (nb < 0) continue;
      trip.emplace_back(c, nb, 0.0);
      if (nb == c) {
        tg = c;
        self_neighbours_ = true;
      } else if (nb != regular) {
        tg = next++;
        wraps_.push_back({c, nb, tg});
      }
    }
  }
  vals_.assign(static_cast<std::size_t>(next), 0.0);
  a_.resize(n, n);
  a_.setFromTriplets(trip.begin(), trip.end());
  a_.makeCompressed();
  csr_diag_.assign(n, -1);
  csr_nb_.assign(static_cast<std::size_t>(n) * slots_, -1);
  const int* outer = a_.outerIndexPtr();
  const int* inner = a_.innerIndexPtr();
  auto find = [&](int row, int col) {
    const int* b = inner + outer[row];
    const int* e = inner + outer[row + 1];
    return static_cast<int>(std::lower_bound(b, e, col) - inner);
  };
  for (int c = 0; c < n; ++c) {
    csr_diag_[c] = find(c, c);
    for (int s = 0; s < slots_; ++s)
      if (const int nb = t.neighbour(c, s); nb >= 0) csr_nb_[c * slots_ + s] = find(c, nb);
  }
}

const SparseMatrix& StencilMatrix::matrix() {
  const int n = n_, ns = slots_;
  double* val = a_.valuePtr();
  const int* outer = a_.outerIndexPtr();
#pragma omp parallel for schedule(static)
  for (int c = 0; c < n; ++c) {
    std::fill(val + outer[c], val + outer[c + 1], 0.0);
    for (int s = 0; s < ns; ++s) {
      const int tg = target_[c * ns + s];
      // A self-neighbour's coefficient is in the diagonal already.
      if (const int pos = csr_nb_[c * ns + s]; pos >= 0 && tg != c) val[pos] += vals_[tg];
    }
    val[csr_diag_[c]] += vals_[c];
  }
  return a_;
}

}  // namespace sluice::fluid
