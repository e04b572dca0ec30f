// Particle <-> cell transfer weights (see transfer.hpp): tent-kernel masses per axis, folded at
// walls, wrapped on periodic axes, masked by solid cells; CSR storage and its stable transpose.
#include "solver/coupling/transfer.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <omp.h>

#include "kernels/coupling/tent_kernel.hpp"

namespace sluice::coupling {

namespace {

/// Floor division (the cell index of an unwrapped coordinate may be negative).
long floor_div(long a, long b) noexcept {
  const long q = a / b;
  return (a % b != 0 && ((a < 0) != (b < 0))) ? q - 1 : q;
}

constexpr std::size_t parallel_from = kParallelParticles;

}  // namespace

Transfer::Transfer(const fluid::Grid& grid, const fluid::Topology& topo, double half_width)
    : dim_(grid.dim()), h_(half_width), cells_(grid.cells()) {
  if (!(half_width > 0.0) || !std::isfinite(half_width))
    throw std::invalid_argument("coupling transfer: the kernel half-width must be positive and finite");
  for (int d = 0; d < 3; ++d) {
    n_[d] = grid.n(d);
    stride_[d] = grid.stride(d);
    periodic_[d] = topo.periodic(d);
    xf_[d].resize(static_cast<std::size_t>(n_[d]) + 1);
    for (int i = 0; i <= n_[d]; ++i) xf_[d][i] = grid.face(d, i);
    // Four buckets per cell on average: on a uniform axis the walk is at most one face.
    const int nb = 4 * n_[d];
    const double lo = xf_[d][0], len = xf_[d][n_[d]] - lo;
    bucket_scale_[d] = nb / len;
    bucket_[d].resize(static_cast<std::size_t>(nb));
    int i = 0;
    for (int b = 0; b < nb; ++b) {
      const double edge = lo + len * b / nb;
      while (i + 1 < n_[d] && xf_[d][i + 1] <= edge) ++i;
      bucket_[d][b] = i;
    }
  }
  solid_.resize(static_cast<std::size_t>(cells_));
  for (int c = 0; c < cells_; ++c) solid_[c] = topo.solid(c) ? 1 : 0;
  cbegin_.assign(static_cast<std::size_t>(cells_) + 1, 0);
  begin_.assign(1, 0);
}

inline int Transfer::cell_of(int d, double s) const noexcept {
  // The cell [f_i, f_{i+1}) holding s, clamped to the axis: from the bucket's cell, walk up
  // while the next face is at or below s, and down while the cell's low face is above s (the
  // bucket index is a rounded guess). Same answer as a binary search over the faces.
  const std::vector<double>& f = xf_[d];
  const int n = n_[d];
  const double pos = (s - f[0]) * bucket_scale_[d];
  const int nb = static_cast<int>(bucket_[d].size());
  const int b = !(pos > 0.0) ? 0 : (pos >= nb ? nb - 1 : static_cast<int>(pos));   // NaN: 0
  int i = bucket_[d][b];
  while (i + 1 < n && f[i + 1] <= s) ++i;
  while (i > 0 && f[i] > s) --i;
  return i;
}

inline Transfer::AxisRun Transfer::axis_run(int d, double x) const noexcept {
  const int n = n_[d];
  if (n == 1) return {x, 0, 0, 1};   // one cell (the z axis in 2D): all the mass, weight 1
  const double lo = xf_[d][0], hi = xf_[d][n], len = hi - lo;
  if (periodic_[d]) {
    // Any image is a valid position; take the one in [lo, hi] so the unwrapped indices stay small.
    x -= len * std::floor((x - lo) / len);
    x = std::clamp(x, lo, hi);
    auto unwrapped_cell = [&](double s) {
      const double q = std::floor((s - lo) / len);
      return cell_of(d, s - q * len) + static_cast<long>(q) * n;
    };
    const long j0 = unwrapped_cell(x - h_), j1 = unwrapped_cell(x + h_);
    // A support longer than the axis covers every cell (more than once: merged in axis_weights).
    return {x, j0, j1, static_cast<int>(std::min<long>(j1 - j0 + 1, n))};
  }
  // Wall axis. A particle outside the grid should not exist (the walls reflect particles);
  // clamp it onto the end face so it deposits into the edge cells rather than nowhere.
  x = std::clamp(x, lo, hi);
  // Every mirror image's part inside [lo, hi] lies within [x - h, x + h] (an image about lo is
  // nearer lo than x), so the main support, clamped, names every cell that gets weight.
  const int i0 = cell_of(d, std::max(x - h_, lo)), i1 = cell_of(d, std::min(x + h_, hi));
  return {x, i0, i1, i1 - i0 + 1};
}

inline void Transfer::axis_weights(int d, const AxisRun& r, int* cell, double* w) const noexcept {
  const int n = n_[d];
  if (n == 1) {
    cell[0] = 0;
    w[0] = 1.0;
    return;
  }
  const double lo = xf_[d][0], hi = xf_[d][n], len = hi - lo, x = r.x;
  for (int e = 0; e < r.count; ++e) w[e] = 0.0;
  if (periodic_[d]) {
    // Unwrapped cells from first to last (the one holding x + h); a cell seen twice (support
    // longer than the axis) accumulates into its one entry. Each face's F is evaluated once and
    // shared by the two cells it bounds (w = F(b) - F(a), the same numbers as cell_weight).
    // Unwrapped face j = q n + jj (0 <= jj < n) stepped along without divisions: the same
    // integers, hence the same face coordinates, as a floor division per face.
    const long q0 = floor_div(r.first, n);
    long jj = r.first - q0 * n;
    for (int e = 0; e < r.count; ++e) {
      cell[e] = static_cast<int>(jj);
      if (++jj == n) jj = 0;
    }
    const double* xf = xf_[d].data();
    long q = q0;
    jj = r.first - q0 * n;
    double f_lo = tent_cumulative(x, h_, xf[jj] + static_cast<double>(q) * len);
    int k = 0;   // (j - first) mod n
    for (long j = r.first; j <= r.last; ++j) {
      if (++jj == n) {
        jj = 0;
        ++q;
      }
      const double f_hi = tent_cumulative(x, h_, xf[jj] + static_cast<double>(q) * len);
      w[k] += f_hi - f_lo;
      f_lo = f_hi;
      if (++k == n) k = 0;
    }
    return;
  }
  for (int e = 0; e < r.count; ++e) cell[e] = static_cast<int>(r.first) + e;
  const double* f = xf_[d].data() + r.first;
  auto add_image = [&](double c) {
    double f_lo = tent_cumulative(c, h_, f[0]);
    for (int e = 0; e < r.count; ++e) {
      const double f_hi = tent_cumulative(c, h_, f[e + 1]);
      w[e] += f_hi - f_lo;
      f_lo = f_hi;
    }
  };
  // Method of images on [lo, hi] with mirror (reflecting) ends: the tent at x + 2 k L and its
  // mirror at 2 lo - x + 2 k L, wherever the support reaches into the axis. With h <= L these
  // are x itself and at most one mirror per end (2 lo - x and 2 hi - x).
  if (h_ <= len) {
    add_image(x);
    if (x - h_ < lo) add_image(2.0 * lo - x);
    if (x + h_ > hi) add_image(2.0 * hi - x);
    return;
  }
  const long kmax = static_cast<long>(std::ceil(h_ / (2.0 * len))) + 1;
  for (long k = -kmax; k <= kmax; ++k) {
    for (int mirror = 0; mirror < 2; ++mirror) {
      const double c = (mirror ? 2.0 * lo - x : x) + 2.0 * static_cast<double>(k) * len;
      if (c - h_ < hi && c + h_ > lo) add_image(c);
    }
  }
}

int Transfer::nearest_fluid(const Vec3d& x) const noexcept {
  int best = -1;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int c = 0; c < cells_; ++c) {
    if (solid_[c]) continue;
    double d2 = 0.0;
    for (int d = 0; d < dim_; ++d) {
      const int i = (c / stride_[d]) % n_[d];
      double dx = x[d] - 0.5 * (xf_[d][i] + xf_[d][i + 1]);
      if (periodic_[d]) {
        const double len = xf_[d][n_[d]] - xf_[d][0];
        dx -= len * std::round(dx / len);
      }
      d2 += dx * dx;
    }
    if (d2 < best_d2) {   // strict: the lowest index wins a tie, whatever the thread
      best_d2 = d2;
      best = c;
    }
  }
  return best;
}

void Transfer::update(const ParticleStore& s) {
  const std::size_t np = s.size();
  if (np > std::numeric_limits<std::uint32_t>::max())
    throw std::length_error("coupling transfer: more than 2^32 particles");
  const int threads = std::max(1, omp_get_max_threads());
  const std::size_t axis_total = static_cast<std::size_t>(n_[0] + n_[1] + n_[2]);
  const std::size_t scratch = static_cast<std::size_t>(threads) * axis_total;
  if (scratch_cell_.size() < scratch) {
    scratch_cell_.resize(scratch);
    scratch_w_.resize(scratch);
  }
  begin_.resize(np + 1);
  runs_.resize(3 * np);
  const bool par = np >= parallel_from;

  // Pass 1: the per-axis runs (kept for pass 2) and the entry count of each particle (their
  // product), then an exclusive scan.
  begin_[0] = 0;
#pragma omp parallel for schedule(static) if (par)
  for (std::size_t i = 0; i < np; ++i) {
    std::size_t m = 1;
    for (int d = 0; d < 3; ++d) {
      const AxisRun r = axis_run(d, s.x[d][i]);
      runs_[3 * i + static_cast<std::size_t>(d)] = r;
      m *= static_cast<std::size_t>(r.count);
    }
    begin_[i + 1] = m;
  }
  for (std::size_t i = 0; i < np; ++i) begin_[i + 1] += begin_[i];
  const std::size_t ne = begin_[np];
  if (ne > std::numeric_limits<std::uint32_t>::max())
    throw std::length_error("coupling transfer: more than 2^32 weight entries (kernel too wide?)");
  cell_.resize(ne);
  w_.resize(ne);

  // Pass 2: tensor product of the 1D weights, solid cells zeroed, renormalised to sum 1.
  std::size_t stranded = 0;
#pragma omp parallel if (par) reduction(+ : stranded)
  {
    const std::size_t t = static_cast<std::size_t>(omp_get_thread_num());
    int* sc = scratch_cell_.data() + t * axis_total;
    double* sw = scratch_w_.data() + t * axis_total;
    std::array<int*, 3> ac{sc, sc + n_[0], sc + n_[0] + n_[1]};
    std::array<double*, 3> aw{sw, sw + n_[0], sw + n_[0] + n_[1]};
#pragma omp for schedule(static)
    for (std::size_t i = 0; i < np; ++i) {
      std::array<int, 3> m{};
      for (int d = 0; d < 3; ++d) {
        const AxisRun& r = runs_[3 * i + static_cast<std::size_t>(d)];
        m[d] = r.count;
        axis_weights(d, r, ac[d], aw[d]);
      }
      const std::size_t b = begin_[i];
      std::size_t e = b;
      double sum = 0.0;
      for (int kz = 0; kz < m[2]; ++kz) {
        for (int ky = 0; ky < m[1]; ++ky) {
          const double wyz = aw[2][kz] * aw[1][ky];
          const int cyz = ac[2][kz] * stride_[2] + ac[1][ky] * stride_[1];
          for (int kx = 0; kx < m[0]; ++kx, ++e) {
            const int c = cyz + ac[0][kx];
            const double w = solid_[c] ? 0.0 : wyz * aw[0][kx];
            cell_[e] = c;
            w_[e] = w;
            sum += w;
          }
        }
      }
      if (sum > 0.0) {
        // Dividing (not multiplying by 1/sum) keeps each weight correctly rounded; the sum is then
        // 1 within a few ulp even when it started well below 1 next to solid cells.
        for (std::size_t k = b; k < e; ++k) w_[k] /= sum;
      } else {
        cell_[b] = nearest_fluid(s.position(i));   // the other entries are solid, weight 0
        w_[b] = 1.0;
        ++stranded;
      }
    }
  }
  stranded_ = stranded;

  // The transpose serves the parallel deposition; a serial one scatters in particle order.
  transposed_ = false;
  if (par) build_transpose();
}

void Transfer::build_transpose() const {
  const std::size_t np = size();
  const std::size_t ne = cell_.size();
  const int threads = std::max(1, omp_get_max_threads());
  const bool par = np >= parallel_from;
  // Transpose: stable counting sort of the entries by cell with a fixed chunking of the
  // particles, so a cell's entries are in particle order whatever the thread count.
  const std::size_t nc = static_cast<std::size_t>(cells_);
  const int nchunks = par ? threads : 1;
  counts_.assign(static_cast<std::size_t>(nchunks) * nc, 0);
  tp_.resize(ne);
  tw_.resize(ne);
  auto chunk_begin = [np, nchunks](int k) {
    return np * static_cast<std::size_t>(k) / static_cast<std::size_t>(nchunks);
  };
#pragma omp parallel for schedule(static) if (nchunks > 1)
  for (int k = 0; k < nchunks; ++k) {
    std::uint32_t* cnt = counts_.data() + static_cast<std::size_t>(k) * nc;
    for (std::size_t e = begin_[chunk_begin(k)]; e < begin_[chunk_begin(k + 1)]; ++e) ++cnt[cell_[e]];
  }
  // Exclusive scan over (cell, chunk): chunk k's entries of a cell follow chunk k-1's.
  std::size_t run = 0;
  for (std::size_t c = 0; c < nc; ++c) {
    cbegin_[c] = run;
    for (int k = 0; k < nchunks; ++k) {
      std::uint32_t& v = counts_[static_cast<std::size_t>(k) * nc + c];
      const std::uint32_t cnt = v;
      v = static_cast<std::uint32_t>(run);   // run <= entries < 2^32 (checked above)
      run += cnt;
    }
  }
  cbegin_[nc] = run;
#pragma omp parallel for schedule(static) if (nchunks > 1)
  for (int k = 0; k < nchunks; ++k) {
    std::uint32_t* off = counts_.data() + static_cast<std::size_t>(k) * nc;
    for (std::size_t i = chunk_begin(k); i < chunk_begin(k + 1); ++i) {
      for (std::size_t e = begin_[i]; e < begin_[i + 1]; ++e) {
        const std::size_t slot = off[cell_[e]]++;
        tp_[slot] = static_cast<std::uint32_t>(i);
        tw_[slot] = w_[e];
      }
    }
  }
  transposed_ = true;
}

void Transfer::interpolate_to(const fluid::CellArray& field, double* out) const {
  const std::size_t np = size();
#pragma omp parallel for schedule(static) if (np >= parallel_from)
  for (std::size_t i = 0; i < np; ++i) {
    double acc = 0.0;
    for (std::size_t e = begin_[i]; e < begin_[i + 1]; ++e) acc += w_[e] * field[cell_[e]];
    out[i] = acc;
  }
}

void Transfer::interpolate_many(const fluid::CellArray* const* field, double* const* out, int m) const {
  if (m < 1 || m > kMaxFields) throw std::invalid_argument("coupling transfer: interpolate_many takes 1 to 4 fields");
  const double* f[kMaxFields] = {};
  for (int k = 0; k < m; ++k) f[k] = field[k]->data();
  // The field count as a template argument keeps the sums in registers.
  switch (m) {
    case 1: interpolate_fixed<1>(f, out); break;
    case 2: interpolate_fixed<2>(f, out); break;
    case 3: interpolate_fixed<3>(f, out); break;
    default: interpolate_fixed<4>(f, out); break;
  }
}

template <int M>
void Transfer::interpolate_fixed(const double* const* f, double* const* out) const {
  const std::size_t np = size();
  const std::size_t* begin = begin_.data();
  const int* cell = cell_.data();
  const double* wt = w_.data();
#pragma omp parallel for schedule(static) if (np >= parallel_from)
  for (std::size_t i = 0; i < np; ++i) {
    double acc[M];
    for (int k = 0; k < M; ++k) acc[k] = 0.0;
    for (std::size_t e = begin[i]; e < begin[i + 1]; ++e) {
      const double w = wt[e];
      const int c = cell[e];
      for (int k = 0; k < M; ++k) acc[k] += w * f[k][c];
    }
    for (int k = 0; k < M; ++k) out[k][i] = acc[k];
  }
}

void Transfer::deposit_many(const double* const* value, fluid::CellArray* const* cell, int m) const {
  const std::size_t nc = static_cast<std::size_t>(cells_);
  if (m < 1 || m > kMaxFields) throw std::invalid_argument("coupling transfer: deposit_many takes 1 to 4 values");
  const double* v[kMaxFields] = {};
  double* out[kMaxFields] = {};
  for (int k = 0; k < m; ++k) {
    v[k] = value[k];
    cell[k]->assign(nc, 0.0);
    out[k] = cell[k]->data();
  }
  switch (m) {
    case 1: deposit_fixed<1>(v, out); break;
    case 2: deposit_fixed<2>(v, out); break;
    case 3: deposit_fixed<3>(v, out); break;
    default: deposit_fixed<4>(v, out); break;
  }
}

template <int M>
void Transfer::deposit_fixed(const double* const* v, double* const* out) const {
  const std::size_t np = size();
  if (np < parallel_from) {
    // Serial: each cell accumulates its terms in particle-index order starting from +0, the
    // additions of deposit()'s per-cell sum (0 + sum: the same bits).
    const std::size_t* begin = begin_.data();
    const int* cell = cell_.data();
    const double* wt = w_.data();
    for (std::size_t i = 0; i < np; ++i) {
      double vi[M];
      for (int k = 0; k < M; ++k) vi[k] = v[k][i];
      for (std::size_t e = begin[i]; e < begin[i + 1]; ++e) {
        const double w = wt[e];
        const int c = cell[e];
        for (int k = 0; k < M; ++k) out[k][c] += w * vi[k];
      }
    }
    return;
  }
  if (!transposed_) build_transpose();
  const std::size_t nc = static_cast<std::size_t>(cells_);
#pragma omp parallel for schedule(static)
  for (std::size_t c = 0; c < nc; ++c) {
    if (cbegin_[c] == cbegin_[c + 1]) continue;
    double acc[M];
    for (int k = 0; k < M; ++k) acc[k] = 0.0;
    for (std::size_t e = cbegin_[c]; e < cbegin_[c + 1]; ++e) {
      const double w = tw_[e];
      const std::uint32_t p = tp_[e];
      for (int k = 0; k < M; ++k) acc[k] += w * v[k][p];
    }
    for (int k = 0; k < M; ++k) out[k][c] += acc[k];
  }
}

void Transfer::deposit(const double* value, fluid::CellArray& cell) const {
  const std::size_t nc = static_cast<std::size_t>(cells_);
  if (!transposed_) build_transpose();
  // Parallel over cells: each cell's sum runs in its fixed (particle-index) order, on one thread.
#pragma omp parallel for schedule(static) if (size() >= parallel_from)
  for (std::size_t c = 0; c < nc; ++c) {
    if (cbegin_[c] == cbegin_[c + 1]) continue;
    double acc = 0.0;
    for (std::size_t e = cbegin_[c]; e < cbegin_[c + 1]; ++e) acc += tw_[e] * value[tp_[e]];
    cell[c] += acc;
  }
}

std::size_t Transfer::bytes() const noexcept {
  std::size_t b = begin_.capacity() * sizeof(std::size_t) + cell_.capacity() * sizeof(int) +
                  w_.capacity() * sizeof(double) + cbegin_.capacity() * sizeof(std::size_t) +
                  tp_.capacity() * sizeof(std::uint32_t) + tw_.capacity() * sizeof(double) +
                  counts_.capacity() * sizeof(std::uint32_t) + runs_.capacity() * sizeof(AxisRun) +
                  scratch_cell_.capacity() * sizeof(int) +
                  scratch_w_.capacity() * sizeof(double) + solid_.capacity();
  for (const auto& v : bucket_) b += v.capacity() * sizeof(int);
  for (const auto& f : xf_) b += f.capacity() * sizeof(double);
  return b;
}

}  // namespace sluice::coupling
