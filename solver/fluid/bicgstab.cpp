// Fused, allocation-free Jacobi BiCGSTAB (see bicgstab.hpp).
#include "solver/fluid/bicgstab.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdlib>
#include <limits>

#include "solver/fluid/ordered_sum.hpp"

namespace sluice::fluid {

namespace {

/// Runs pass(block, lo, hi) -> std::array<double, K> over the fixed row blocks and sums the results in
/// block order.
template <std::size_t K, class Pass>
std::array<double, K> blocks(int n, bool parallel, Pass&& pass) {
  std::array<std::array<double, K>, kSumBlocks> part{};
  const auto run = [&](int b) {
    const int lo = static_cast<int>(static_cast<long>(n) * b / kSumBlocks);
    const int hi = static_cast<int>(static_cast<long>(n) * (b + 1) / kSumBlocks);
    part[static_cast<std::size_t>(b)] = pass(b, lo, hi);
  };
  if (parallel) {
#pragma omp parallel for schedule(static)
    for (int b = 0; b < kSumBlocks; ++b) run(b);
  } else {
    for (int b = 0; b < kSumBlocks; ++b) run(b);
  }
  std::array<double, K> sum{};
  for (const auto& p : part)
    for (std::size_t k = 0; k < K; ++k) sum[k] += p[k];
  return sum;
}

/// sum_i x[i] y[i] over [lo, hi) in eight interleaved partial sums (lane i - lo mod 8), added in
/// a fixed tree: vectorised, and the same bits wherever the arrays lie and however many threads.
inline double dot(const double* __restrict x, const double* __restrict y, int lo, int hi) {
  double a[8] = {0, 0, 0, 0, 0, 0, 0, 0};
  int i = lo;
  for (; i + 8 <= hi; i += 8)
    for (int l = 0; l < 8; ++l) a[l] += x[i + l] * y[i + l];
  for (int l = 0; i < hi; ++i, ++l) a[l] += x[i] * y[i];
  return ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]));
}

}  // namespace

void Bicgstab::set_offsets(GridShape shape) {
  const int nx = shape.nx, nxy = shape.nx * shape.ny;
  const std::array<int, 6> all{-1, 1, -nx, nx, -nxy, nxy};
  const std::array<int, 3> cells{shape.nx, shape.ny, shape.nz};
  diagonals_ = 0;
  halo_ = 1;
  for (int d = 0; d < 3; ++d)
    if (cells[d] > 1)   // an axis of one cell has no neighbours
      for (int side = 0; side < 2; ++side) {
        slot_[diagonals_] = 2 * d + side;
        offset_[diagonals_++] = all[2 * d + side];
        halo_ = std::max(halo_, std::abs(all[2 * d + side]));
      }
}

void Bicgstab::set_rows(int n) {
  n_ = n;
  exc_begin_.assign(kSumBlocks + 1, 0);
  std::size_t q = 0;
  for (int b = 0; b < kSumBlocks; ++b) {
    const long hi = static_cast<long>(n) * (b + 1) / kSumBlocks;
    while (q < exceptions_.size() && exceptions_[q].row < hi) ++q;
    exc_begin_[b + 1] = static_cast<int>(q);
  }
  for (std::vector<double>* h : {&y_, &z_, &xh_}) h->assign(static_cast<std::size_t>(n) + 2 * halo_, 0.0);
  dinv_.assign(n, 1.0);
  rowsum_.assign(n, 0.0);
}

void Bicgstab::set_inverse_diagonal() {
  const int n = n_;
  const double* __restrict d = diag_ptr_;
  double* __restrict dinv = dinv_.data();
  double* __restrict rs = rowsum_.data();
  for (int i = 0; i < n; ++i) {
    dinv[i] = d[i] != 0.0 ? 1.0 / d[i] : 1.0;
    rs[i] = d[i];
  }
  for (int k = 0; k < diagonals_; ++k) {
    const double* __restrict c = coef_ptr_[k];
    for (int i = 0; i < n; ++i) rs[i] += c[i];
  }
  for (const Exception& e : exceptions_) rs[e.row] += e.value;
}

void Bicgstab::set_matrix(const SparseMatrix& a, GridShape shape, bool same_pattern) {
  const int n = static_cast<int>(a.rows());
  const int* outer = a.outerIndexPtr();
  const int* inner = a.innerIndexPtr();
  const double* val = a.valuePtr();
  const bool same = stencil_ == nullptr && n == n_ &&
                    (same_pattern || (a.nonZeros() == nnz_ && std::equal(outer, outer + n + 1, outer_.begin()) &&
                                      std::equal(inner, inner + a.nonZeros(), inner_.begin())));
  if (!same) {
    // A new pattern: where each diagonal's coefficient of each row sits in the value array.
    stencil_ = nullptr;
    nnz_ = static_cast<long>(a.nonZeros());
    outer_.assign(outer, outer + n + 1);
    inner_.assign(inner, inner + nnz_);
    set_offsets(shape);
    diag_pos_.assign(n, -1);
    for (int k = 0; k < diagonals_; ++k) {
      pos_[k].assign(n, -1);
      coef_[k].assign(n, 0.0);
      coef_ptr_[k] = coef_[k].data();
    }
    diag_.assign(n, 0.0);
    diag_ptr_ = diag_.data();
    exceptions_.clear();
    for (int i = 0; i < n; ++i) {
      for (int q = outer[i]; q < outer[i + 1]; ++q) {
        const int o = inner[q] - i;
        int k = 0;
        while (k < diagonals_ && offset_[k] != o) ++k;
        if (o == 0)
          diag_pos_[i] = q;
        else if (k < diagonals_)
          pos_[k][i] = q;
        else
          exceptions_.push_back({i, inner[q], q, 0.0});
      }
    }
    set_rows(n);
  }
  for (int i = 0; i < n; ++i) diag_[i] = diag_pos_[i] >= 0 ? val[diag_pos_[i]] : 0.0;
  for (int k = 0; k < diagonals_; ++k) {
    const int* pk = pos_[k].data();
    double* ck = coef_[k].data();
    for (int i = 0; i < n; ++i) ck[i] = pk[i] >= 0 ? val[pk[i]] : 0.0;
  }
  for (Exception& e : exceptions_) e.value = val[e.pos];
  set_inverse_diagonal();
}

void Bicgstab::set_matrix(const StencilMatrix& m, GridShape shape) {
  const int n = m.rows();
  const auto& wraps = m.wraps();
  if (stencil_ != &m || n != n_ || exceptions_.size() != wraps.size()) {
    stencil_ = &m;
    nnz_ = -1;
    set_offsets(shape);
    exceptions_.clear();
    for (const StencilMatrix::Wrap& w : wraps) exceptions_.push_back({w.row, w.col, w.index, 0.0});   // rows ascending
    set_rows(n);
  }
  diag_ptr_ = m.diagonal();
  for (int k = 0; k < diagonals_; ++k) coef_ptr_[k] = m.slot_values(slot_[k]);
  for (Exception& e : exceptions_) e.value = m.value(e.pos);
  set_inverse_diagonal();
}

void Bicgstab::product(const double* x, double* v, int b, int lo, int hi) const {
  const double* __restrict d = diag_ptr_;
  for (int i = lo; i < hi; ++i) v[i] = d[i] * x[i];
  for (int k = 0; k < diagonals_; ++k) {
    const double* __restrict c = coef_ptr_[k];
    const double* __restrict xo = x + offset_[k];
    for (int i = lo; i < hi; ++i) v[i] += c[i] * xo[i];
  }
  for (int q = exc_begin_[b]; q < exc_begin_[b + 1]; ++q) v[exceptions_[q].row] += exceptions_[q].value * x[exceptions_[q].col];
}

BicgstabReport Bicgstab::solve(const double* b, double* x, double tol, int max_iter, bool parallel,
                               InitialResidual* initial) {
  const int n = n_;
  for (Eigen::VectorXd* w : {&r_, &r0_, &p_, &v_, &s_, &t_})
    if (w->size() != n) w->setZero(n);
  double* r = r_.data();
  double* r0 = r0_.data();
  double* p = p_.data();
  double* v = v_.data();
  double* y = y_.data() + halo_;
  double* s = s_.data();
  double* z = z_.data() + halo_;
  double* t = t_.data();
  double* xh = xh_.data() + halo_;
  double* xs = x;
  const double* bs = b;
  const double* dinv = dinv_.data();
  const double* rowsum = rowsum_.data();

  // The initial guess's mean, for its residual's normalisation (residual.hpp).
  double xbar = 0.0;
  if (initial)
    xbar = blocks<1>(n, parallel, [&](int, int lo, int hi) {
             double acc = 0.0;
             for (int i = lo; i < hi; ++i) acc += xs[i];
             return std::array<double, 1>{acc};
           })[0] /
           std::max(n, 1);

  // r = r0 = b - A x; p = v = 0. with_initial: also the initial residual's two sums.
  const auto restart = [&](bool with_initial) {
    std::copy(xs, xs + n, xh);
    return blocks<4>(n, parallel, [&](int blk, int lo, int hi) {
      std::array<double, 4> acc{0.0, 0.0, 0.0, 0.0};   // |r|^2, |b|^2, sum |r|, normalisation
      product(xh, r, blk, lo, hi);
      if (with_initial)
        for (int i = lo; i < hi; ++i) {
          const double ax = r[i], ref = xbar * rowsum[i];
          acc[2] += std::abs(bs[i] - ax);
          acc[3] += std::abs(ax - ref) + std::abs(bs[i] - ref);
        }
      for (int i = lo; i < hi; ++i) {
        const double ri = bs[i] - r[i];
        r[i] = r0[i] = ri;
        p[i] = v[i] = 0.0;
      }
      acc[0] = dot(r, r, lo, hi);
      acc[1] = dot(bs, bs, lo, hi);
      return acc;
    });
  };
  const auto first = restart(initial != nullptr);
  double rr = first[0];
  const double bb = first[1];
  if (initial) *initial = {first[2], first[3]};
  if (bb == 0.0) {
    std::fill(xs, xs + n, 0.0);
    return {0, 0.0, true};
  }
  const double tol2 = tol * tol * bb;
  const double eps2 = std::numeric_limits<double>::epsilon() * std::numeric_limits<double>::epsilon();
  double r0_sq = rr, rho = 1.0, alpha = 1.0, omega = 1.0;
  double rho_new = rr;   // r0 . r
  int it = 0, restarts = 0;
  while (rr > tol2 && it < max_iter) {
    if (std::abs(rho_new) < eps2 * r0_sq) {
      // r has become orthogonal to r0 to round-off: start again from the current x.
      rr = r0_sq = rho_new = restart(false)[0];
      rho = alpha = omega = 1.0;
      if (restarts++ == 0) it = 0;
    }
    const double beta = (rho_new / rho) * (alpha / omega);
    rho = rho_new;
    // p = r + beta (p - omega v); y = M^-1 p.
    blocks<1>(n, parallel, [&](int, int lo, int hi) {
      for (int i = lo; i < hi; ++i) {
        p[i] = r[i] + beta * (p[i] - omega * v[i]);
        y[i] = dinv[i] * p[i];
      }
      return std::array<double, 1>{0.0};
    });
    // v = A y; r0 . v.
    const double r0v = blocks<1>(n, parallel, [&](int blk, int lo, int hi) {
      product(y, v, blk, lo, hi);
      std::array<double, 1> acc{0.0};
      acc[0] = dot(r0, v, lo, hi);
      return acc;
    })[0];
    alpha = rho / r0v;
    // s = r - alpha v; z = M^-1 s.
    blocks<1>(n, parallel, [&](int, int lo, int hi) {
      for (int i = lo; i < hi; ++i) {
        s[i] = r[i] - alpha * v[i];
        z[i] = dinv[i] * s[i];
      }
      return std::array<double, 1>{0.0};
    });
    // t = A z; t . t, t . s.
    const auto [tt, ts] = blocks<2>(n, parallel, [&](int blk, int lo, int hi) {
      product(z, t, blk, lo, hi);
      std::array<double, 2> acc{0.0, 0.0};
      acc[0] = dot(t, t, lo, hi);
      acc[1] = dot(t, s, lo, hi);
      return acc;
    });
    omega = tt > 0.0 ? ts / tt : 0.0;
    // x += alpha y + omega z; r = s - omega t; |r|^2, r0 . r.
    const auto [r2, r0r] = blocks<2>(n, parallel, [&](int, int lo, int hi) {
      std::array<double, 2> acc{0.0, 0.0};
      for (int i = lo; i < hi; ++i) {
        xs[i] += alpha * y[i] + omega * z[i];
        r[i] = s[i] - omega * t[i];
      }
      acc[0] = dot(r, r, lo, hi);
      acc[1] = dot(r0, r, lo, hi);
      return acc;
    });
    rr = r2;
    rho_new = r0r;
    ++it;
  }
  const double res = std::sqrt(rr / bb);
  return {it, res, rr <= tol2 && std::isfinite(res)};
}

}  // namespace sluice::fluid
