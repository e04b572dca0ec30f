// NeighborList (Verlet list) against brute force: on random polydisperse clouds, for every
// combination of periodic and wall axes and for planar scenes, the half rows hold exactly the
// pairs with gap < skin of the O(N^2) minimum-image search, every row is split at half_begin into
// neighbours below and above its own index, every pair is in both rows (and each entry knows its
// mirror in the other row), and the result is the same when built serially or on the OpenMP team. No tolerance:
// both sides evaluate the same predicate on the same numbers.
#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <utility>
#include <vector>

#include "solver/particles/neighbor_list.hpp"
#include "tests/support/random_cloud.hpp"

using namespace sluice;

namespace {

using PairSet = std::vector<std::pair<std::uint32_t, std::uint32_t>>;

using Cloud = test::RandomCloud;

Cloud cloud(std::size_t n, int combo, bool planar, std::uint64_t seed) {
  return test::random_cloud(n, combo, planar, seed, test::CloudBox{{0.1, -0.2, 1.0}, {1.1, 0.5, 1.6}, 1.3, 0.008, 0.012});
}

PairSet brute(const Cloud& c, double skin) {
  PairSet out;
  for (std::uint32_t i = 0; i < c.x.size(); ++i)
    for (std::uint32_t j = i + 1; j < c.x.size(); ++j) {
      const double cut = c.r[i] + c.r[j] + skin;
      if (norm2(c.dom.separation(c.x[j], c.x[i])) < cut * cut) out.emplace_back(i, j);
    }
  return out;
}

struct Listed {
  PairSet half;
  bool split = true, symmetric = true;
  std::vector<std::uint32_t> flat;
};

Listed listed(const Cloud& c, double skin, bool parallel) {
  NeighborList nl;
  nl.build(c.dom, c.x.size(), skin, [&](std::size_t i) { return c.x[i]; }, [&](std::size_t i) { return c.r[i]; },
           parallel);
  Listed out;
  REQUIRE(nl.size() == c.x.size());
  for (std::uint32_t i = 0; i < c.x.size(); ++i) {
    for (std::uint32_t e = nl.begin(i); e < nl.end(i); ++e) {
      const std::uint32_t j = nl.at(e);
      out.flat.push_back(j);
      // half_begin splits the row at i: entries before it are < i, from it on > i.
      out.split = out.split && ((e < nl.half_begin(i)) == (j < i)) && j != i;
      // mirror(e) is the entry of row j that holds i, and mirroring twice comes back.
      const std::uint32_t m = nl.mirror(e);
      out.split = out.split && m >= nl.begin(j) && m < nl.end(j) && nl.at(m) == i && nl.mirror(m) == e;
      bool back = false;
      for (std::uint32_t f = nl.begin(j); f < nl.end(j); ++f) back = back || nl.at(f) == i;
      out.symmetric = out.symmetric && back;
    }
    for (std::uint32_t e = nl.half_begin(i); e < nl.end(i); ++e) out.half.emplace_back(i, nl.at(e));
  }
  std::sort(out.half.begin(), out.half.end());  // rows are in stencil order, not sorted
  CHECK(nl.entries() == 2 * out.half.size());
  return out;
}

}  // namespace

TEST_CASE("neighbor list: pairs with gap < skin equal brute force, every axis combination, 3D and planar") {
  for (int combo = 0; combo < 8; ++combo)
    for (const bool planar : {false, true}) {
      if (planar && combo >= 4) continue;  // z has no role in a planar scene
      CAPTURE(combo);
      CAPTURE(planar);
      const Cloud c = cloud(planar ? 1500 : 4000, combo, planar, 300 + combo);
      for (const double skin : {0.005, 0.03}) {
        const PairSet bf = brute(c, skin);
        CHECK(bf.size() > 500);  // the comparison is not vacuous
        const Listed a = listed(c, skin, false);
        const Listed b = listed(c, skin, true);
        CHECK(a.half == bf);
        CHECK(a.split);
        CHECK(a.symmetric);
        CHECK(a.flat == b.flat);  // serial and threaded builds agree entry by entry
      }
    }
}
