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

void Bicgstab::set_matrix(const SparseMatrix& a, GridShape shape, bool same_pattern) {
  const int n = static_cast<int>(a.rows());
  const int* outer = a.outerIndexPtr();
  const int* inner = a.innerIndexPtr();
  const double* val = a.valuePtr();
  const bool same = n == n_ && (same_pattern || (a.nonZeros() == nnz_ && std::equal(outer, outer + n + 1, outer_.begin()) &&
                                                  std::equal(inner, inner + a.nonZeros(), inner_.begin())));
  if (!same) {
    // A new pattern: where each diagonal's coefficient of each row sits in the value array.
    n_ = n;
    nnz_ = static_cast<long>(a.nonZeros());
    outer_.assign(outer, outer + n + 1);
    inner_.assign(inner, inner + nnz_);
    const int nx = shape.nx, nxy = shape.nx * shape.ny;
    const std::array<int, 6> all{-1, 1, -nx, nx, -nxy, nxy};
    const std::array<int, 3> cells{shape.nx, shape.ny, shape.nz};
    diagonals_ = 0;
    halo_ = 1;
    for (int d = 0; d < 3; ++d)
      if (cells[d] > 1)   // an axis of one cell has no neighbours
        for (int side = 0; side < 2; ++side) {
          offset_[diagonals_++] = all[2 * d + side];
          halo_ = std::max(halo_, std::abs(all[2 * d + side]));
        }
    diag_pos_.assign(n, -1);
    for (int k = 0; k < diagonals_; ++k) {
      pos_[k].assign(n, -1);
      coef_[k].assign(n, 0.0);
    }
    diag_.assign(n, 0.0);
    dinv_.assign(n, 1.0);
    exceptions_.clear();
    exc_begin_.assign(kSumBlocks + 1, 0);
    int block = 0;
    for (int i = 0; i < n; ++i) {
      while (i >= static_cast<long>(n) * (block + 1) / kSumBlocks)
        exc_begin_[++block] = static_cast<int>(exceptions_.size());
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
    while (block < kSumBlocks) exc_begin_[++block] = static_cast<int>(exceptions_.size());
    for (std::vector<double>* h : {&y_, &z_, &xh_}) h->assign(static_cast<std::size_t>(n) + 2 * halo_, 0.0);
  }
  for (int i = 0; i < n; ++i) {
    const double d = diag_pos_[i] >= 0 ? val[diag_pos_[i]] : 0.0;
    diag_[i] = d;
    dinv_[i] = d != 0.0 ? 1.0 / d : 1.0;
  }
  for (int k = 0; k < diagonals_; ++k) {
    const int* pk = pos_[k].data();
    double* ck = coef_[k].data();
    for (int i = 0; i < n; ++i) ck[i] = pk[i] >= 0 ? val[pk[i]] : 0.0;
  }
  for (Exception& e : exceptions_) e.value = val[e.pos];
}

void Bicgstab::product(const double* x, double* v, int b, int lo, int hi) const {
  const double* __restrict d = diag_.data();
  for (int i = lo; i < hi; ++i) v[i] = d[i] * x[i];
  for (int k = 0; k < diagonals_; ++k) {
    const double* __restrict c = coef_[k].data();
    const double* __restrict xo = x + offset_[k];
    for (int i = lo; i < hi; ++i) v[i] += c[i] * xo[i];
  }
  for (int q = exc_begin_[b]; q < exc_begin_[b + 1]; ++q) v[exceptions_[q].row] += exceptions_[q].value * x[exceptions_[q].col];
}

BicgstabReport Bicgstab::solve(const Eigen::VectorXd& b, Eigen::VectorXd& x, double tol, int max_iter, bool parallel) {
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
  double* xs = x.data();
  const double* bs = b.data();
  const double* dinv = dinv_.data();

  // r = r0 = b - A x; p = v = 0.
  const auto restart = [&] {
    std::copy(xs, xs + n, xh);
    return blocks<2>(n, parallel, [&](int blk, int lo, int hi) {
      std::array<double, 2> acc{0.0, 0.0};   // |r|^2, |b|^2
      product(xh, r, blk, lo, hi);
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
  auto [rr, bb] = restart();
  if (bb == 0.0) {
    x.setZero();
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
      rr = r0_sq = rho_new = restart()[0];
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
