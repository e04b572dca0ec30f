// CellList: uniform-grid binning of particles for candidate-pair search.
//
// The box of a Domain is cut into cells whose edge is at least `reach`, the largest centre
// distance any query will ask about; then every pair closer than `reach` lies in the same or in
// adjacent cells (27-cell stencil). Particles are binned by a stable counting sort (OpenMP
// parallel, per-thread histograms), so the order inside a cell is by particle index and the
// result does not depend on the number of threads. Positions and radii are copied in cell order
// (`packed`), so that stencil scans read contiguous memory even when the store is unsorted.
//
// Periodic axes wrap the stencil (minimum image). An axis with fewer than 3 cells on a periodic
// axis, or a planar (2D) domain's z axis, gets a single cell layer: the stencil would otherwise
// visit the same neighbour cell twice. On periodic axes a coordinate outside the box (not yet
// wrapped, mid-drift) is binned by its image inside the box; on wall axes positions outside by
// round-off are clamped into the edge cells (harmless: still within one cell of the true cell).
// Candidate query: pairs (i, j) with |x_i - x_j| < R_i + R_j + skin (minimum image), i.e. gap < skin.
// Units: m.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <vector>

#include <omp.h>

#include "kernels/core/vec3.hpp"
#include "solver/particles/domain.hpp"

namespace sluice {

/// Domain::separation with the axis tests taken out of the loop: half = L / 2 on a periodic axis
/// and +infinity on the others (no branch is ever taken there), so the same operations run and
/// the result is bitwise Domain::separation's. For the pair loops, where the compiler cannot keep
/// the Domain's axis flags in registers across the loop's stores.
struct MinimumImage {
  double len[3], half[3];
  explicit MinimumImage(const Domain& dom) noexcept {
    for (int k = 0; k < 3; ++k) {
      len[k] = dom.length(k);
      half[k] = dom.periodic(k) ? 0.5 * len[k] : std::numeric_limits<double>::infinity();
    }
  }
  [[nodiscard]] Vec3d operator()(const Vec3d& a, const Vec3d& b) const noexcept {
    Vec3d r = a - b;
    for (int k = 0; k < 3; ++k) {
      if (r[k] > half[k]) r[k] -= len[k];
      else if (r[k] < -half[k]) r[k] += len[k];
    }
    return r;
  }
};

class CellList {
 public:
  struct Packed {
    Vec3d x;   ///< centre [m]
    double r;  ///< radius [m]
  };

  /// Bins n particles; pos(i) -> Vec3d centre, rad(i) -> radius. reach: cell edge lower bound [m]
  /// (for gap queries with skin s and largest diameter d_max, reach = d_max + s).
  template <class Pos, class Rad>
  void build(const Domain& dom, std::size_t n, double reach, Pos&& pos, Rad&& rad);

  /// Calls f(j) for every j != i with gap(i, j) < skin (skin <= reach - 2 R_max at build time).
  template <class F>
  void for_each_candidate(std::size_t i, double skin, F&& f) const;

  /// Calls f(j) for every j != i in the 27-cell stencil of i (no distance filter).
  template <class F>
  void for_each_in_stencil(std::size_t i, F&& f) const;

  /// Calls f(j, packed_j) for every particle j in the 27-cell stencil of the cell that holds the
  /// point x (any point; binned like a particle): every j with |x - x_j| < reach is among them.
  template <class F>
  void for_each_near(const Vec3d& x, F&& f) const;

  /// The cell that holds the point x (binned like a particle), and f(c) for the cells of its
  /// 27-cell stencil (each once).
  [[nodiscard]] std::uint32_t cell_of_point(const Vec3d& x) const noexcept { return cell_index(x); }
  template <class F>
  void for_each_stencil_cell(std::uint32_t cell, F&& f) const {
    visit_stencil_cells(cell, f);
  }

  /// Calls f(c2) for the forward half of the stencil of `cell`: every distinct neighbour cell
  /// reached by an offset (dx, dy, dz) that is lexicographically positive in (dz, dy, dx), at most
  /// 13. Each unordered pair of adjacent distinct cells is thus visited exactly once (from the cell
  /// whose offset to the other is positive; with >= 3 cells on every periodic axis, or 1, the
  /// offset between two cells is unique), so a scan of the cell itself (slots after s) plus its
  /// forward cells finds every pair once.
  template <class F>
  void for_each_forward_cell(std::uint32_t cell, F&& f) const;

  [[nodiscard]] std::size_t size() const noexcept { return cell_of_.size(); }
  [[nodiscard]] std::size_t cell_count() const noexcept { return cell_start_.empty() ? 0 : cell_start_.size() - 1; }
  [[nodiscard]] const std::array<int, 3>& dims() const noexcept { return dims_; }
  [[nodiscard]] std::uint32_t cell_of(std::size_t i) const noexcept { return cell_of_[i]; }
  /// Particle indices in cell order (stable: by index inside a cell).
  [[nodiscard]] const std::vector<std::uint32_t>& order() const noexcept { return order_; }
  [[nodiscard]] const std::vector<std::uint32_t>& cell_start() const noexcept { return cell_start_; }
  [[nodiscard]] const std::vector<Packed>& packed() const noexcept { return packed_; }
  [[nodiscard]] std::uint32_t slot_of(std::size_t i) const noexcept { return slot_[i]; }

 private:
  /// Chooses the grid for n particles and a given reach (caps the cell count near 2 n).
  void setup_grid(const Domain& dom, std::size_t n, double reach);
  [[nodiscard]] std::uint32_t cell_index(const Vec3d& x) const noexcept {
    std::uint32_t c = 0;
    for (int k = 2; k >= 0; --k) {
      int ik = static_cast<int>(std::floor((x[k] - dom_.lo[k]) * inv_h_[k]));
      if (dom_.periodic(k)) {  // unwrapped coordinate: bin its image inside the box
        if (ik < 0 || ik >= dims_[k]) {  // rare (mid-drift, outside the box): skip the division
          ik %= dims_[k];
          if (ik < 0) ik += dims_[k];
        }
      } else {
        ik = std::clamp(ik, 0, dims_[k] - 1);
      }
      c = c * static_cast<std::uint32_t>(dims_[k]) + static_cast<std::uint32_t>(ik);
    }
    return c;
  }
  template <class F>
  void visit_stencil_cells(std::uint32_t cell, F&& f) const;
  /// A cell's coordinates and the neighbour offsets per axis, -1..1, clipped at walls and 0 on
  /// axes with one cell (shared by the full and the forward stencil).
  struct StencilRange {
    int c[3], lo[3], hi[3];
  };
  [[nodiscard]] StencilRange stencil_range(std::uint32_t cell) const noexcept {
    StencilRange r{};
    r.c[0] = static_cast<int>(cell % static_cast<std::uint32_t>(dims_[0]));
    r.c[1] = static_cast<int>((cell / static_cast<std::uint32_t>(dims_[0])) % static_cast<std::uint32_t>(dims_[1]));
    r.c[2] = static_cast<int>(cell / static_cast<std::uint32_t>(dims_[0] * dims_[1]));
    for (int k = 0; k < 3; ++k) {
      if (dims_[k] == 1) { r.lo[k] = r.hi[k] = 0; continue; }
      r.lo[k] = -1;
      r.hi[k] = 1;
      if (!dom_.periodic(k)) {  // walls: no wrap, clip at the box
        if (r.c[k] == 0) r.lo[k] = 0;
        if (r.c[k] == dims_[k] - 1) r.hi[k] = 0;
      }
    }
    return r;
  }

  Domain dom_{};
  std::array<int, 3> dims_{1, 1, 1};
  Vec3d inv_h_{1, 1, 1};
  std::vector<std::uint32_t> cell_of_;     // particle -> cell
  std::vector<std::uint32_t> slot_;        // particle -> position in order_
  std::vector<std::uint32_t> order_;       // slot -> particle
  std::vector<std::uint32_t> cell_start_;  // cell -> first slot (size cells + 1)
  std::vector<std::uint32_t> counts_;      // per-chunk histograms (chunks x cells)
  std::vector<Packed> packed_;             // slot -> (x, r)
};

template <class Pos, class Rad>
void CellList::build(const Domain& dom, std::size_t n, double reach, Pos&& pos, Rad&& rad) {
  setup_grid(dom, n, reach);
  const std::size_t nc = cell_count();
  cell_of_.resize(n);
  slot_.resize(n);
  order_.resize(n);
  packed_.resize(n);
  // Fixed chunking (independent of the team size) keeps the counting sort stable and the result
  // identical for any thread count.
  const int nchunks = n < 4096 ? 1 : std::max(1, omp_get_max_threads());
  counts_.assign(static_cast<std::size_t>(nchunks) * nc, 0u);
  auto chunk_begin = [n, nchunks](int c) { return n * static_cast<std::size_t>(c) / static_cast<std::size_t>(nchunks); };
#pragma omp parallel for schedule(static) if (nchunks > 1)
  for (int c = 0; c < nchunks; ++c) {
    std::uint32_t* cnt = counts_.data() + static_cast<std::size_t>(c) * nc;
    const std::size_t i1 = chunk_begin(c + 1);
    for (std::size_t i = chunk_begin(c); i < i1; ++i) {
      const std::uint32_t cell = cell_index(pos(i));
      cell_of_[i] = cell;
      ++cnt[cell];
    }
  }
  // Exclusive prefix over (cell, chunk): chunk c's particles of a cell follow chunk c-1's.
  std::uint32_t run = 0;
  for (std::size_t cell = 0; cell < nc; ++cell) {
    cell_start_[cell] = run;
    for (int c = 0; c < nchunks; ++c) {
      std::uint32_t& v = counts_[static_cast<std::size_t>(c) * nc + cell];
      const std::uint32_t k = v;
      v = run;
      run += k;
    }
  }
  cell_start_[nc] = run;
#pragma omp parallel for schedule(static) if (nchunks > 1)
  for (int c = 0; c < nchunks; ++c) {
    std::uint32_t* off = counts_.data() + static_cast<std::size_t>(c) * nc;
    const std::size_t i1 = chunk_begin(c + 1);
    for (std::size_t i = chunk_begin(c); i < i1; ++i) {
      const std::uint32_t s = off[cell_of_[i]]++;
      order_[s] = static_cast<std::uint32_t>(i);
      slot_[i] = s;
      packed_[s] = Packed{pos(i), rad(i)};
    }
  }
}

template <class F>
void CellList::visit_stencil_cells(std::uint32_t cell, F&& f) const {
  const StencilRange sr = stencil_range(cell);
  const int cx = sr.c[0], cy = sr.c[1], cz = sr.c[2];
  const int* lo = sr.lo;
  const int* hi = sr.hi;
  for (int dz = lo[2]; dz <= hi[2]; ++dz) {
    int z = cz + dz;
    if (z < 0) z += dims_[2]; else if (z >= dims_[2]) z -= dims_[2];
    for (int dy = lo[1]; dy <= hi[1]; ++dy) {
      int y = cy + dy;
      if (y < 0) y += dims_[1]; else if (y >= dims_[1]) y -= dims_[1];
      const std::uint32_t base = (static_cast<std::uint32_t>(z) * static_cast<std::uint32_t>(dims_[1]) +
                                  static_cast<std::uint32_t>(y)) * static_cast<std::uint32_t>(dims_[0]);
      for (int dx = lo[0]; dx <= hi[0]; ++dx) {
        int x = cx + dx;
        if (x < 0) x += dims_[0]; else if (x >= dims_[0]) x -= dims_[0];
        f(base + static_cast<std::uint32_t>(x));
      }
    }
  }
}

template <class F>
void CellList::for_each_forward_cell(std::uint32_t cell, F&& f) const {
  const StencilRange sr = stencil_range(cell);
  const int cx = sr.c[0], cy = sr.c[1], cz = sr.c[2];
  const int* lo = sr.lo;
  const int* hi = sr.hi;
  for (int dz = std::max(lo[2], 0); dz <= hi[2]; ++dz) {
    int z = cz + dz;
    if (z >= dims_[2]) z -= dims_[2];
    for (int dy = dz > 0 ? lo[1] : std::max(lo[1], 0); dy <= hi[1]; ++dy) {
      int y = cy + dy;
      if (y < 0) y += dims_[1]; else if (y >= dims_[1]) y -= dims_[1];
      const std::uint32_t base = (static_cast<std::uint32_t>(z) * static_cast<std::uint32_t>(dims_[1]) +
                                  static_cast<std::uint32_t>(y)) * static_cast<std::uint32_t>(dims_[0]);
      for (int dx = (dz > 0 || dy > 0) ? lo[0] : 1; dx <= hi[0]; ++dx) {
        int x = cx + dx;
        if (x < 0) x += dims_[0]; else if (x >= dims_[0]) x -= dims_[0];
        f(base + static_cast<std::uint32_t>(x));
      }
    }
  }
}

template <class F>
void CellList::for_each_in_stencil(std::size_t i, F&& f) const {
  visit_stencil_cells(cell_of_[i], [&](std::uint32_t c) {
    for (std::uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s)
      if (order_[s] != i) f(static_cast<std::size_t>(order_[s]));
  });
}

template <class F>
void CellList::for_each_near(const Vec3d& x, F&& f) const {
  visit_stencil_cells(cell_index(x), [&](std::uint32_t c) {
    for (std::uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) f(order_[s], packed_[s]);
  });
}

template <class F>
void CellList::for_each_candidate(std::size_t i, double skin, F&& f) const {
  const Packed pi = packed_[slot_[i]];
  visit_stencil_cells(cell_of_[i], [&](std::uint32_t c) {
    for (std::uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
      const Packed& pj = packed_[s];
      const Vec3d r = dom_.separation(pj.x, pi.x);
      const double cut = pi.r + pj.r + skin;
      if (norm2(r) < cut * cut && order_[s] != i) f(static_cast<std::size_t>(order_[s]));
    }
  });
}

}  // namespace sluice
