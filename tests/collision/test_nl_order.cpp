// NeighborList rows entry by entry against a plain reference: the scalar cell-by-cell pair search
// (each cell's particles in slot order against the later slots of their own cell, then against
// the forward half of the stencil in CellList::for_each_forward_cell order, minimum image with
// MinimumImage, x*x + y*y + z*z < (r_i + r_j + skin)^2), followed by a stable counting sort of the
// pairs into rows [lower part][upper part]. The build batches candidates (merged slot ranges, 8 at a
// time with SIMD where available); this checks that it lists the same pairs in the same order in
// every row, in full and upper mode, serially and with 1 to 3 OpenMP chunks, on clouds that
// exercise wrapped stencil rows (3 cells on a periodic axis), clipped rows (walls), dense cells
// (ranges longer than 8, partial last batches) and empty cells. No tolerance: the same predicate on
// the same numbers must give the same bits.
#include <doctest/doctest.h>

#include <omp.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <vector>

#include "solver/particles/neighbor_list.hpp"
#include "tests/support/random_cloud.hpp"

using namespace sluice;

namespace {

struct Rows {
  std::vector<std::uint32_t> begin, half, end, nbr, mirror;
};

Rows reference(const test::RandomCloud& c, double skin, bool full) {
  const std::size_t n = c.x.size();
  double rmax = 0.0;
  for (const double r : c.r) rmax = std::max(rmax, r);
  CellList cl;
  cl.build(c.dom, n, 2.0 * rmax + skin, [&](std::size_t i) { return c.x[i]; }, [&](std::size_t i) { return c.r[i]; });
  const MinimumImage mi(c.dom);
  const auto& order = cl.order();
  const auto& cs = cl.cell_start();
  const auto& pk = cl.packed();
  std::vector<std::vector<std::uint32_t>> lower(n), upper(n);
  for (std::uint32_t cell = 0; cell < cl.cell_count(); ++cell)
    for (std::uint32_t s = cs[cell]; s < cs[cell + 1]; ++s) {
      auto test = [&](std::uint32_t s2) {
        const double cut = pk[s].r + pk[s2].r + skin;
        if (!(norm2(mi(pk[s2].x, pk[s].x)) < cut * cut)) return;
        const std::uint32_t lo = std::min(order[s], order[s2]), hi = std::max(order[s], order[s2]);
        upper[lo].push_back(hi);
        lower[hi].push_back(lo);
      };
      for (std::uint32_t s2 = s + 1; s2 < cs[cell + 1]; ++s2) test(s2);
      cl.for_each_forward_cell(cell, [&](std::uint32_t c2) {
        for (std::uint32_t s2 = cs[c2]; s2 < cs[c2 + 1]; ++s2) test(s2);
      });
    }
  Rows out;
  for (std::size_t i = 0; i < n; ++i) {
    out.begin.push_back(static_cast<std::uint32_t>(out.nbr.size()));
    if (full) out.nbr.insert(out.nbr.end(), lower[i].begin(), lower[i].end());
    out.half.push_back(static_cast<std::uint32_t>(out.nbr.size()));
    out.nbr.insert(out.nbr.end(), upper[i].begin(), upper[i].end());
    out.end.push_back(static_cast<std::uint32_t>(out.nbr.size()));
  }
  if (full) {  // mirror: the entry of row j that holds i
    out.mirror.resize(out.nbr.size());
    for (std::uint32_t i = 0; i < n; ++i)
      for (std::uint32_t e = out.begin[i]; e < out.end[i]; ++e) {
        const std::uint32_t j = out.nbr[e];
        for (std::uint32_t f = out.begin[j]; f < out.end[j]; ++f)
          if (out.nbr[f] == i) out.mirror[e] = f;
      }
  }
  return out;
}

Rows built(const test::RandomCloud& c, double skin, bool full, bool parallel) {
  NeighborList nl;
  nl.build(c.dom, c.x.size(), skin, [&](std::size_t i) { return c.x[i]; }, [&](std::size_t i) { return c.r[i]; },
           parallel, full ? NeighborList::Rows::full : NeighborList::Rows::upper);
  Rows out;
  for (std::size_t i = 0; i < nl.size(); ++i) {
    out.begin.push_back(nl.begin(i));
    out.half.push_back(nl.half_begin(i));
    out.end.push_back(nl.end(i));
  }
  for (std::uint32_t e = 0; e < nl.entries(); ++e) {
    out.nbr.push_back(nl.at(e));
    if (full) out.mirror.push_back(nl.mirror(e));
  }
  return out;
}

void check_same(const Rows& a, const Rows& b) {
  CHECK(a.begin == b.begin);
  CHECK(a.half == b.half);
  CHECK(a.end == b.end);
  CHECK(a.nbr == b.nbr);
  CHECK(a.mirror == b.mirror);
}

}  // namespace

TEST_CASE("neighbor list: rows equal the scalar cell-by-cell search entry by entry") {
  struct Scene {
    std::size_t n;
    test::CloudBox box;
    double skin;
  };
  // Dense: a box of about 3 to 4 cells per axis (wrapped rows on periodic axes) with ~15 to 30
  // particles per cell (ranges of 3 cells longer than 8). Dilute: many empty cells. Mid: n >= 4096,
  // so that the cell list bins in several chunks when threaded.
  const Scene scenes[] = {
      {1500, {{0.0, 0.0, 0.0}, {0.21, 0.17, 0.25}, 0.1, 0.010, 0.012}, 0.02},
      {800, {{-0.5, 0.1, 0.2}, {1.5, 1.1, 1.4}, 0.7, 0.02, 0.02}, 0.02},
      {5000, {{0.1, -0.2, 1.0}, {1.1, 0.5, 1.6}, 1.3, 0.008, 0.012}, 0.03},
  };
  int seed = 900;
  for (const Scene& sc : scenes)
    for (int combo = 0; combo < 8; ++combo)
      for (const bool planar : {false, true}) {
        if (planar && combo >= 4) continue;
        CAPTURE(sc.n);
        CAPTURE(combo);
        CAPTURE(planar);
        const test::RandomCloud c = test::random_cloud(planar ? sc.n / 3 : sc.n, combo, planar, ++seed, sc.box);
        for (const bool full : {true, false}) {
          CAPTURE(full);
          const Rows ref = reference(c, sc.skin, full);
          CHECK(ref.nbr.size() > 100);  // not vacuous
          check_same(built(c, sc.skin, full, false), ref);
          const int saved = omp_get_max_threads();
          for (const int nt : {1, 2, 3}) {
            CAPTURE(nt);
            omp_set_num_threads(nt);
            check_same(built(c, sc.skin, full, true), ref);
          }
          omp_set_num_threads(saved);
        }
      }
}

TEST_CASE("neighbor list: a rebuild with fewer pairs or particles leaves no stale entries") {
  // The buffers and counts persist between builds (resized, not reallocated): a second build on a
  // smaller, sparser cloud must equal a fresh reference.
  const test::CloudBox box{{0.0, 0.0, 0.0}, {0.3, 0.3, 0.3}, 0.1, 0.008, 0.010};
  const test::RandomCloud big = test::random_cloud(3000, 7, false, 41, box);
  const test::RandomCloud small = test::random_cloud(700, 5, false, 42, box);
  for (const bool full : {true, false}) {
    NeighborList nl;
    auto run = [&](const test::RandomCloud& c, double skin) {
      nl.build(c.dom, c.x.size(), skin, [&](std::size_t i) { return c.x[i]; }, [&](std::size_t i) { return c.r[i]; },
               true, full ? NeighborList::Rows::full : NeighborList::Rows::upper);
    };
    run(big, 0.03);
    run(small, 0.005);
    const Rows ref = reference(small, 0.005, full);
    CHECK(ref.nbr.size() > 50);
    REQUIRE(nl.size() == small.x.size());
    bool same = nl.entries() == ref.nbr.size();
    for (std::uint32_t i = 0; same && i < nl.size(); ++i) {
      same = nl.begin(i) == ref.begin[i] && nl.half_begin(i) == ref.half[i] && nl.end(i) == ref.end[i];
      for (std::uint32_t e = nl.begin(i); same && e < nl.end(i); ++e) same = nl.at(e) == ref.nbr[e];
    }
    CHECK(same);
  }
}

TEST_CASE("cell list: a coordinate several box lengths outside a periodic box is binned by its image") {
  // Binning takes a fast path for indices inside the grid and the modulo otherwise. Points at the
  // centres of a 1/64 grid of the box lie at least 1/128 of a cell from any cell boundary (for
  // fewer than 128 cells per axis), far beyond the rounding of a shift by a few box lengths, so
  // a shifted point must land in the cell of the unshifted one.
  Domain dom;
  dom.lo = {0.0, -1.0, 2.0};
  dom.hi = {1.0, -0.5, 4.0};
  dom.axis = {AxisKind::periodic, AxisKind::periodic, AxisKind::periodic};
  std::mt19937_64 rng(77);
  std::uniform_int_distribution<int> bin(0, 63);
  const std::size_t n = 2000;
  std::vector<Vec3d> x(n), shifted(n);
  for (std::size_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) {
      x[i][k] = dom.lo[k] + dom.length(k) * (bin(rng) + 0.5) / 64.0;
      shifted[i][k] = x[i][k] + static_cast<double>(static_cast<int>(i % 7) - 3) * dom.length(k);
    }
  CellList a, b;
  auto rad = [](std::size_t) { return 0.01; };
  a.build(dom, n, 0.05, [&](std::size_t i) { return x[i]; }, rad);
  b.build(dom, n, 0.05, [&](std::size_t i) { return shifted[i]; }, rad);
  REQUIRE(a.dims()[0] >= 3);  // several cells per axis, so the shift matters
  REQUIRE(*std::max_element(a.dims().begin(), a.dims().end()) < 128);
  bool same = true;
  for (std::size_t i = 0; i < n; ++i) same = same && a.cell_of(i) == b.cell_of(i);
  CHECK(same);
  CHECK(a.order() == b.order());
}
