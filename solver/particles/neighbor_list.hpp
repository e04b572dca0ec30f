// NeighborList: a Verlet list of all particle pairs closer than a skin S (gap = |r| - R_i - R_j < S,
// minimum image), stored as compressed rows (CSR). Every pair appears in both rows, and
// half_begin(i) marks the first neighbour j > i of row i, so a loop over the half rows visits every
// pair exactly once. A row is [neighbours < i][neighbours > i], each part in the order in which
// the pair search met the pairs (not sorted; the same for any number of threads).
//
// Built from a CellList with reach 2 R_max + S. The search visits every pair once: each cell
// against itself (later slots) and its forward half stencil (13 cells), in chunks of consecutive
// cells, each with its own pair buffer and counts; then a prefix sum and a stable scatter of both
// entries of every pair (which also gives each entry its mirror). Half the distance tests of a
// 27-cell scan per particle and no search for the mirrors. The rows do not depend on the number
// of threads.
// The pair test is batched without changing which pairs are found or their order: each cell
// gathers its candidates once (own particles, then its forward cells in the order
// CellList::for_each_forward_cell visits them; the slots of the cells x-1, x, x+1 of a stencil
// row are one contiguous range unless the row wraps, so this is a few block copies from a
// structure-of-arrays copy of the cell list), and each of its particles tests the entries after
// its own, 8 at a time with AVX-512 (a scalar loop elsewhere), writing the hits in entry order
// without a branch on the outcome. Same IEEE operations as MinimumImage and norm2, so the same
// bits. Rebuilding is the caller's decision; the usual
// rule (the collision engine's) is: the list built at positions x^B holds every pair with
// gap(t) < s_i + s_j as long as |x_i(t) - x_i^B| + s_i <= S / 2 for every particle.
// Units: m.
#pragma once

#include <algorithm>
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include <omp.h>

#if defined(__AVX512F__)
#include <immintrin.h>
#endif

#include "solver/particles/cell_list.hpp"
#include "solver/particles/domain.hpp"

namespace sluice {

namespace detail {

/// A cell's candidates, gathered: its own particles (slot order) then the particles of its forward
/// cells (the order of CellList::for_each_forward_cell, each cell in slot order), as structure of
/// arrays, followed by `pad` far-away entries so that a batch of 8 may run past the end. The
/// probe k (one of the own particles) is tested against entries k+1 .. count-1.
struct alignas(64) Candidates {  // one per chunk; aligned: no false sharing of count
  static constexpr std::uint32_t pad = 8;
  /// Padding coordinate: its distance from any point of a box (|x| << 1e150) squares to about
  /// 1e300, finite and never below a cut^2; no NaN or overflow in the padded lanes.
  static constexpr double far = 1e150;
  std::vector<double> x, y, z, r;
  std::vector<std::uint32_t> id;
  std::uint32_t count = 0;
  /// Room for m entries, the padding, and a block of 8 copied past the end.
  void reserve(std::uint32_t m) {
    if (x.size() >= m + pad) return;
    for (auto* v : {&x, &y, &z, &r}) v->resize(2 * (m + pad));
    id.resize(2 * (m + pad));
  }
  void pad_end() noexcept {
    for (std::uint32_t k = count; k < count + pad; ++k) {
      x[k] = y[k] = z[k] = far;
      r[k] = 0.0;
      id[k] = 0;
    }
  }
};

/// The minimum-image set-up of the pair test (MinimumImage's len and half, and the skin).
struct PairTest {
  double len[3], half[3], skin;
};

/// Writes (lo << 32 | hi) for every entry j in k+1 .. c.count-1 of the gathered candidates with
/// norm2(minimum image of x_j - x_k) < (r_k + r_j + skin)^2, in entry order, to out (which has
/// room for c.count - k - 1 + 8 entries); returns the end. The operations are MinimumImage's and
/// norm2's (r = a - b; per axis r - L if r > L/2, else r + L if r < -L/2; x*x + y*y + z*z;
/// cut = (r_k + r_j) + skin), so the pairs are the scalar predicate's, bitwise. In the SIMD path
/// the two wrap tests are masked updates of the unwrapped r: they exclude each other (L/2 >= 0,
/// or +inf on an axis that does not wrap), as the else-if does.
#if defined(__AVX512F__)
inline std::uint64_t* scan_candidates(const Candidates& c, std::uint32_t k, const PairTest& t,
                                      std::uint64_t* out) noexcept {
  const __m512d xi = _mm512_set1_pd(c.x[k]), yi = _mm512_set1_pd(c.y[k]), zi = _mm512_set1_pd(c.z[k]);
  const __m512d ri = _mm512_set1_pd(c.r[k]), skin = _mm512_set1_pd(t.skin);
  const __m512d hx = _mm512_set1_pd(t.half[0]), hy = _mm512_set1_pd(t.half[1]), hz = _mm512_set1_pd(t.half[2]);
  const __m512d nhx = _mm512_set1_pd(-t.half[0]), nhy = _mm512_set1_pd(-t.half[1]), nhz = _mm512_set1_pd(-t.half[2]);
  const __m512d lx = _mm512_set1_pd(t.len[0]), ly = _mm512_set1_pd(t.len[1]), lz = _mm512_set1_pd(t.len[2]);
  const __m256i vi = _mm256_set1_epi32(static_cast<int>(c.id[k]));
  auto wrap = [](__m512d d, __m512d h, __m512d nh, __m512d len) {
    const __mmask8 above = _mm512_cmp_pd_mask(d, h, _CMP_GT_OQ);
    const __mmask8 below = _mm512_cmp_pd_mask(d, nh, _CMP_LT_OQ);
    d = _mm512_mask_sub_pd(d, above, d, len);
    return _mm512_mask_add_pd(d, below, d, len);
  };
  const double *px = c.x.data(), *py = c.y.data(), *pz = c.z.data(), *pr = c.r.data();
  const std::uint32_t* pid = c.id.data();
  for (std::uint32_t b = k + 1; b < c.count; b += 8) {
    const __m512d dx = wrap(_mm512_sub_pd(_mm512_loadu_pd(px + b), xi), hx, nhx, lx);
    const __m512d dy = wrap(_mm512_sub_pd(_mm512_loadu_pd(py + b), yi), hy, nhy, ly);
    const __m512d dz = wrap(_mm512_sub_pd(_mm512_loadu_pd(pz + b), zi), hz, nhz, lz);
    const __m512d n2 = _mm512_add_pd(_mm512_add_pd(_mm512_mul_pd(dx, dx), _mm512_mul_pd(dy, dy)), _mm512_mul_pd(dz, dz));
    const __m512d cut = _mm512_add_pd(_mm512_add_pd(ri, _mm512_loadu_pd(pr + b)), skin);
    const __mmask8 hit = _mm512_cmp_pd_mask(n2, _mm512_mul_pd(cut, cut), _CMP_LT_OQ);
    const __m256i vj = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(pid + b));
    const __m512i lo = _mm512_cvtepu32_epi64(_mm256_min_epu32(vi, vj));
    const __m512i hi = _mm512_cvtepu32_epi64(_mm256_max_epu32(vi, vj));
    // Compress in a register and store all 8 lanes (the memory form of compress is slow on
    // some cores); the pointer advances by the number of hits.
    _mm512_storeu_si512(out, _mm512_maskz_compress_epi64(hit, _mm512_or_si512(_mm512_slli_epi64(lo, 32), hi)));
    out += std::popcount(static_cast<unsigned>(hit));
  }
  return out;
}
#else
inline std::uint64_t* scan_candidates(const Candidates& c, std::uint32_t k, const PairTest& t,
                                      std::uint64_t* out) noexcept {
  const double xi[3] = {c.x[k], c.y[k], c.z[k]};
  const double ri = c.r[k];
  const std::uint32_t i = c.id[k];
  const double* px[3] = {c.x.data(), c.y.data(), c.z.data()};
  for (std::uint32_t b = k + 1; b < c.count; ++b) {
    double d[3];
    for (int a = 0; a < 3; ++a) {
      d[a] = px[a][b] - xi[a];
      if (d[a] > t.half[a]) d[a] -= t.len[a];
      else if (d[a] < -t.half[a]) d[a] += t.len[a];
    }
    const double cut = ri + c.r[b] + t.skin;
    const std::uint32_t j = c.id[b];
    // Written always, kept when it is a hit (no branch on the outcome).
    *out = static_cast<std::uint64_t>(std::min(i, j)) << 32 | std::max(i, j);
    out += d[0] * d[0] + d[1] * d[1] + d[2] * d[2] < cut * cut;
  }
  return out;
}
#endif

}  // namespace detail

class NeighborList {
 public:
  /// What the rows hold: full = both parts and the mirrors; upper = only the neighbours j > i
  /// (begin(i) == half_begin(i), no mirrors; half the memory and the writes of a build). The
  /// lower neighbours of a row are then found through the cell list (for_each_neighbor).
  enum class Rows { full, upper };

  /// Lists every pair with gap < skin for n particles; pos(i) -> centre, rad(i) -> radius.
  /// parallel: run the chunks on the OpenMP team (the result is the same either way).
  template <class Pos, class Rad>
  void build(const Domain& dom, std::size_t n, double skin, Pos&& pos, Rad&& rad, bool parallel,
             Rows rows = Rows::full);

  /// Calls f(j) for every neighbour j of i (both parts), in either mode. In upper mode the lower
  /// part is a cell-list query with the build's positions and the same predicate (the same set).
  template <class F>
  void for_each_neighbor(std::size_t i, F&& f) const {
    for (std::uint32_t e = half_[i]; e < start_[i + 1]; ++e) f(nbr_[e]);
    if (rows_ == Rows::full) {
      for (std::uint32_t e = start_[i]; e < half_[i]; ++e) f(nbr_[e]);
    } else {
      cells_.for_each_candidate(i, skin_, [&f, i](std::size_t j) {
        if (j < i) f(static_cast<std::uint32_t>(j));
      });
    }
  }

  /// Whether the pair (lo, hi), lo < hi, is listed (a scan of the upper part of row lo).
  [[nodiscard]] bool lists(std::uint32_t lo, std::uint32_t hi) const noexcept {
    for (std::uint32_t e = half_[lo], end = start_[lo + 1]; e < end; ++e)
      if (nbr_[e] == hi) return true;
    return false;
  }
  /// The cell list of the last build (positions and radii at the build, reach 2 R_max + skin).
  [[nodiscard]] const CellList& cells() const noexcept { return cells_; }

  [[nodiscard]] std::size_t size() const noexcept { return half_.size(); }
  [[nodiscard]] double skin() const noexcept { return skin_; }
  /// Number of stored entries (twice the number of pairs; in upper mode the number of pairs).
  [[nodiscard]] std::size_t entries() const noexcept { return nbr_.size(); }
  [[nodiscard]] std::uint32_t begin(std::size_t i) const noexcept { return start_[i]; }
  [[nodiscard]] std::uint32_t half_begin(std::size_t i) const noexcept { return half_[i]; }
  [[nodiscard]] std::uint32_t end(std::size_t i) const noexcept { return start_[i + 1]; }
  [[nodiscard]] std::uint32_t at(std::uint32_t e) const noexcept { return nbr_[e]; }
  [[nodiscard]] const std::uint32_t* data() const noexcept { return nbr_.data(); }
  /// Entry of the same pair in the other row: entry e of row i holds j; mirror(e) is the entry of
  /// row j that holds i (lets a per-pair flag be stored on both entries by one writer). Full mode only.
  [[nodiscard]] std::uint32_t mirror(std::uint32_t e) const noexcept { return mirror_[e]; }

 private:
  double skin_ = 0.0;
  Rows rows_ = Rows::full;
  CellList cells_;
  std::vector<std::uint32_t> start_, half_, nbr_, mirror_;
  std::vector<std::uint32_t> cnt_;                 // per-chunk neighbour counts, then write cursors
  std::vector<std::vector<std::uint64_t>> bufs_;   // per-chunk pairs (lo << 32 | hi), first used_[c]
  std::array<std::size_t, 8> used_{};
  std::vector<std::uint32_t> blk_;                 // row blocks' entry totals
  std::array<std::vector<double>, 4> soa_;         // x, y, z, r in slot order (+ 8 padding)
  std::vector<std::uint32_t> sid_;                 // particle in slot order (+ 8 padding)
  std::vector<detail::Candidates> cands_;          // per-chunk gathered candidates of a cell
};


template <class Pos, class Rad>
void NeighborList::build(const Domain& dom, std::size_t n, double skin, Pos&& pos, Rad&& rad, bool parallel,
                         Rows rows) {
  skin_ = skin;
  rows_ = rows;
  const bool full = rows == Rows::full;
  double rmax = 0.0;
  const std::ptrdiff_t ni = static_cast<std::ptrdiff_t>(n);
#pragma omp parallel for schedule(static) reduction(max : rmax) if (parallel && n >= 4096)
  for (std::ptrdiff_t i = 0; i < ni; ++i) rmax = std::max(rmax, static_cast<double>(rad(static_cast<std::size_t>(i))));
  start_.resize(n + 1);
  half_.resize(n);
  if (n == 0) {
    start_[0] = 0;
    nbr_.clear();
    mirror_.clear();
    return;
  }
  cells_.build(dom, n, 2.0 * rmax + skin, pos, rad);
  const std::uint32_t* order = cells_.order().data();
  const std::uint32_t* cstart = cells_.cell_start().data();
  const CellList::Packed* packed = cells_.packed().data();
  const std::size_t ncell = cells_.cell_count();
  // At most 8 chunks: the per-chunk counts take 4 n (upper) or 8 n (full) bytes per chunk.
  const int nchunks = parallel ? std::clamp(omp_get_max_threads(), 1, 8) : 1;
  const std::size_t nc = static_cast<std::size_t>(nchunks);
  if (bufs_.size() < nc) bufs_.resize(nc);
  // Chunks are contiguous ranges of cells, so the concatenated pair sequence is the same for any
  // number of chunks. The same nc blocks of rows do the prefix sum.
  auto cell_begin = [ncell, nc](std::size_t c) { return ncell * c / nc; };
  auto row_begin = [n, nc](std::size_t c) { return n * c / nc; };
  // Per chunk: counts of lower (j < i, full mode only) and upper (j > i) neighbours of every
  // particle; zeroed by the chunk's thread (in parallel, and first touched there).
  const std::size_t cstride = full ? 2 * n : n;
  cnt_.resize(nc * cstride);
  for (auto& v : soa_) v.resize(n + detail::Candidates::pad);
  sid_.resize(n + detail::Candidates::pad);
  std::uint32_t* sid = sid_.data();
  blk_.resize(nc);
  const double* const xs[3] = {soa_[0].data(), soa_[1].data(), soa_[2].data()};
  const double* rs = soa_[3].data();
  detail::PairTest test{};
  {
    const MinimumImage mi(dom);
    for (int k = 0; k < 3; ++k) {
      test.len[k] = mi.len[k];
      test.half[k] = mi.half[k];
    }
    test.skin = skin;
  }
  if (cands_.size() < nc) cands_.resize(nc);
  const std::ptrdiff_t nci = static_cast<std::ptrdiff_t>(nc);
#pragma omp parallel if (nchunks > 1)
  {
    // 0. Positions and radii as structure of arrays in slot order (the cells' gathers copy
    //    consecutive slots per axis).
#pragma omp for schedule(static)
    for (std::ptrdiff_t s = 0; s < ni; ++s) {
      const CellList::Packed& p = packed[s];
      soa_[0][static_cast<std::size_t>(s)] = p.x.x;
      soa_[1][static_cast<std::size_t>(s)] = p.x.y;
      soa_[2][static_cast<std::size_t>(s)] = p.x.z;
      soa_[3][static_cast<std::size_t>(s)] = p.r;
      sid[s] = order[s];
    }
    // 1. Every pair once (own cell: later slots; forward half of the stencil: all slots), as
    //    (lo, hi) with lo < hi, then the chunk's counts. Each cell gathers its candidates once
    //    (own particles, then the forward cells in for_each_forward_cell order), so the pairs
    //    come out in the order of a cell-by-cell scan, and each particle scans one array.
#pragma omp for schedule(static, 1)
    for (std::ptrdiff_t ci = 0; ci < nci; ++ci) {
      const std::size_t c = static_cast<std::size_t>(ci);
      // The chunk's buffer is a local (swapped in and out): the vectors of bufs_ share cache
      // lines. It is written through a raw pointer; each cell first makes room for its worst case.
      std::vector<std::uint64_t> buf;
      buf.swap(bufs_[c]);
      std::size_t used = 0;
      detail::Candidates& cand = cands_[c];
      for (std::size_t cell = cell_begin(c); cell < cell_begin(c + 1); ++cell) {
        const std::uint32_t s0 = cstart[cell], s1 = cstart[cell + 1];
        if (s0 == s1) continue;
        // The candidate slot ranges: own cell, then the forward cells in visiting order, ranges
        // that follow each other in slot order merged (cells x-1, x, x+1 of a stencil row are
        // consecutive unless the row wraps).
        std::uint32_t rb[16], re[16];
        int nr = 1;
        rb[0] = s0;
        re[0] = s1;
        cells_.for_each_forward_cell(static_cast<std::uint32_t>(cell), [&](std::uint32_t c2) {
          const std::uint32_t b = cstart[c2], e = cstart[c2 + 1];
          if (b == e) return;
          if (b == re[nr - 1]) {
            re[nr - 1] = e;
          } else {
            rb[nr] = b;
            re[nr] = e;
            ++nr;
          }
        });
        std::uint32_t m = 0;
        for (int k = 0; k < nr; ++k) m += re[k] - rb[k];
        cand.reserve(m);
        // Copied in blocks of 8 (the slot arrays are padded by 8); a block that runs past its
        // range is overwritten by the next range or by the end padding.
        m = 0;
        for (int k = 0; k < nr; ++k) {
          const std::uint32_t len = re[k] - rb[k];
          for (std::uint32_t q = 0; q < len; q += 8) {
            std::memcpy(cand.x.data() + m + q, xs[0] + rb[k] + q, 8 * sizeof(double));
            std::memcpy(cand.y.data() + m + q, xs[1] + rb[k] + q, 8 * sizeof(double));
            std::memcpy(cand.z.data() + m + q, xs[2] + rb[k] + q, 8 * sizeof(double));
            std::memcpy(cand.r.data() + m + q, rs + rb[k] + q, 8 * sizeof(double));
            std::memcpy(cand.id.data() + m + q, sid + rb[k] + q, 8 * sizeof(std::uint32_t));
          }
          m += len;
        }
        cand.count = m;
        cand.pad_end();
        const std::size_t own = s1 - s0;
        const std::size_t need = used + own * m + detail::Candidates::pad;
        if (need > buf.size()) buf.resize(std::max(need, 2 * buf.size()));
        std::uint64_t* out = buf.data() + used;
        for (std::uint32_t k = 0; k < own; ++k) out = detail::scan_candidates(cand, k, test, out);
        used = static_cast<std::size_t>(out - buf.data());
      }
      // Counts of lower (j < i, full mode only) and upper (j > i) neighbours of every particle,
      // zeroed by the chunk's thread (in parallel, and first touched there).
      std::uint32_t* cbase = cnt_.data() + c * cstride;
      std::fill(cbase, cbase + cstride, 0u);
      const std::uint64_t* p = buf.data();
      const std::uint64_t* pe = p + used;
      if (full) {
        for (; p != pe; ++p) {
          ++cbase[n + static_cast<std::uint32_t>(*p >> 32)];
          ++cbase[static_cast<std::uint32_t>(*p)];
        }
      } else {
        for (; p != pe; ++p) ++cbase[static_cast<std::uint32_t>(*p >> 32)];
      }
      bufs_[c].swap(buf);
      used_[c] = used;
    }
    // 2. Row layout [lower part][upper part]; inside each part chunk c's entries follow chunk
    //    c-1's (a stable counting sort of the pair sequence, as in CellList), so rows do not
    //    depend on the number of chunks. Block totals, then each block's offset (the sum of the
    //    totals before it) and rows; cnt_ becomes the chunks' write cursors.
#pragma omp for schedule(static, 1)
    for (std::ptrdiff_t bi = 0; bi < nci; ++bi) {
      const std::size_t b = static_cast<std::size_t>(bi);
      std::uint32_t tot = 0;
      for (std::size_t c = 0; c < nc; ++c) {
        const std::uint32_t* v = cnt_.data() + c * cstride;
        for (std::size_t i = row_begin(b); i < row_begin(b + 1); ++i) tot += v[i];
        if (full)
          for (std::size_t i = row_begin(b); i < row_begin(b + 1); ++i) tot += v[n + i];
      }
      blk_[b] = tot;
    }
    // (barrier) Each block sums the totals before it itself (no extra barrier for a single);
    // block 0 sizes the entry arrays, which nobody touches before the next barrier.
#pragma omp for schedule(static, 1)
    for (std::ptrdiff_t bi = 0; bi < nci; ++bi) {
      const std::size_t b = static_cast<std::size_t>(bi);
      std::uint32_t run = 0;
      for (std::size_t q = 0; q < b; ++q) run += blk_[q];
      if (b == 0) {
        std::uint32_t total = 0;
        for (std::size_t q = 0; q < nc; ++q) total += blk_[q];
        start_[n] = total;
        nbr_.resize(total);
        mirror_.resize(full ? total : 0);
      }
      std::uint32_t* cnt = cnt_.data();
      for (std::size_t i = row_begin(b); i < row_begin(b + 1); ++i) {
        start_[i] = run;
        if (full)
          for (std::size_t c = 0; c < nc; ++c) {
            std::uint32_t& v = cnt[c * cstride + i];
            const std::uint32_t k = v;
            v = run;
            run += k;
          }
        half_[i] = run;
        const std::size_t uo = full ? n : 0;
        for (std::size_t c = 0; c < nc; ++c) {
          std::uint32_t& v = cnt[c * cstride + uo + i];
          const std::uint32_t k = v;
          v = run;
          run += k;
        }
      }
    }
    // 3. Scatter; both entries of a pair are written here, so each knows its mirror.
#pragma omp for schedule(static, 1)
    for (std::ptrdiff_t ci = 0; ci < nci; ++ci) {
      const std::size_t c = static_cast<std::size_t>(ci);
      std::uint32_t* low = cnt_.data() + c * cstride;
      std::uint32_t* up = full ? low + n : low;
      const std::uint64_t* p = bufs_[c].data();
      const std::uint64_t* pe = p + used_[c];
      std::uint32_t* nb = nbr_.data();
      if (!full) {
        for (; p != pe; ++p) nb[up[static_cast<std::uint32_t>(*p >> 32)]++] = static_cast<std::uint32_t>(*p);
      } else {
        std::uint32_t* mr = mirror_.data();
        for (; p != pe; ++p) {
          const std::uint32_t lo = static_cast<std::uint32_t>(*p >> 32), hi = static_cast<std::uint32_t>(*p);
          const std::uint32_t eu = up[lo]++, el = low[hi]++;
          nb[eu] = hi;
          nb[el] = lo;
          mr[eu] = el;
          mr[el] = eu;
        }
      }
    }
  }
}

}  // namespace sluice
