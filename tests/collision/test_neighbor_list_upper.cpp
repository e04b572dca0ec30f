// NeighborList in upper mode (only the neighbours j > i stored, as the collision engine builds it)
// against the full mode on random polydisperse clouds, every combination of periodic and wall
// axes, 3D and planar, serial and threaded builds: the stored rows equal the full list's upper
// parts entry by entry (both come from the same pair sequence and the same stable scatter), and
// for_each_neighbor (upper row + cell-list query for j < i) yields exactly the full row's set.
// No tolerance: both modes evaluate the same predicate on the same numbers.
#include <doctest/doctest.h>

#include <algorithm>
#include <random>
#include <vector>

#include "solver/particles/neighbor_list.hpp"
#include "tests/support/random_cloud.hpp"

using namespace sluice;

namespace {

using Cloud = test::RandomCloud;

Cloud make_cloud(std::size_t n, int combo, bool planar, std::uint64_t seed) {
  return test::random_cloud(n, combo, planar, seed, test::CloudBox{{0.0, -0.3, 0.5}, {0.9, 0.4, 1.2}, 0.8, 0.006, 0.012});
}

}  // namespace

TEST_CASE("neighbor list, upper rows: equal to the full list's upper parts; for_each_neighbor equals the full rows") {
  for (int combo = 0; combo < 8; ++combo)
    for (const bool planar : {false, true}) {
      if (planar && combo >= 4) continue;
      CAPTURE(combo);
      CAPTURE(planar);
      const Cloud c = make_cloud(planar ? 1200 : 3000, combo, planar, 900 + combo);
      auto pos = [&](std::size_t i) { return c.x[i]; };
      auto rad = [&](std::size_t i) { return c.r[i]; };
      for (const bool parallel : {false, true}) {
        NeighborList full, up;
        full.build(c.dom, c.x.size(), 0.02, pos, rad, parallel);
        up.build(c.dom, c.x.size(), 0.02, pos, rad, parallel, NeighborList::Rows::upper);
        CHECK(full.entries() > 1000);  // not vacuous
        CHECK(up.entries() * 2 == full.entries());
        bool rows_equal = true, sets_equal = true;
        for (std::size_t i = 0; i < c.x.size(); ++i) {
          rows_equal = rows_equal && up.begin(i) == up.half_begin(i) &&
                       up.end(i) - up.begin(i) == full.end(i) - full.half_begin(i) &&
                       std::equal(up.data() + up.begin(i), up.data() + up.end(i), full.data() + full.half_begin(i));
          std::vector<std::uint32_t> a(full.data() + full.begin(i), full.data() + full.end(i)), b;
          up.for_each_neighbor(i, [&b](std::uint32_t j) { b.push_back(j); });
          std::sort(a.begin(), a.end());
          std::sort(b.begin(), b.end());
          sets_equal = sets_equal && a == b;
        }
        CHECK(rows_equal);
        CHECK(sets_equal);
      }
    }
}
