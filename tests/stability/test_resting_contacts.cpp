// Resting contacts: zero-time collision loops of a sphere wedged among its neighbours and a wall.
//
// Scene: the polydisperse settling bed of test_polydisperse.cpp (300 spheres, d uniform in
// [0.1, 1] mm, e = 0.5, mu = 0.4, TC model tc = 1e-5 s, closed 6 x 8 x 6 mm box, dt = 5e-4 s) with
// seeds whose runs, before the sliding-contact rule (kernels/collision/contact_time.hpp: a
// touching pair approaching at less than 1e-9 of its relative speed does not collide), stopped at
// the event cap (301000 events in one drift): seed 33 at t = 0.059 s, seed 27 at 0.084 s. The cap's events were one instant: a 0.13 mm sphere on a side wall and two larger
// neighbours on it (one with a third on top) exchanging normal speeds of ~1e-16 m/s around the
// loop wall - 289 - 223 - 130 - 289 - 242 - wall ..., every collision elastic by the TC rule, so
// nothing decayed; the "just collided with each other" exclusion only breaks loops of two.
// Now the runs complete, inside the box and without overlap (the rule lets a sliding pair overlap by
// at most 5e-19 sigma). Over seeds 3-40 run to 0.2 s: 5 stopped at the cap before, none after.
#include <doctest/doctest.h>

#include <algorithm>
#include <string>

#include "tests/stability/stability_support.hpp"

using namespace sluice;
using namespace sluice::stability;

TEST_CASE("stability: a sphere wedged on a wall among its neighbours does not loop at one instant") {
  for (const char* seed : {"33", "27"}) {
    CAPTURE(seed);
    Scene s = scene_of(bed_case({.t_end = "0.09", .count = "300", .diameter = "[1.0e-4, 1.0e-3]", .seed = seed}));
    RunSummary sum;
    REQUIRE_NOTHROW(sum = run_scene(s, RunOptions{}));
    REQUIRE(all_finite(s.particles));
    CHECK(all_inside(s.particles, s.domain));
    // Relative overlap 1 - |r| / sigma; 1e-9 is the tolerance of the other bed tests (the
    // engine's round-off floor is 1e-9 d_min + 1e-12 L).
    CHECK(max_overlap(s.particles, s.domain) < 1e-9);
    CHECK(sum.max_overlap < 1e-9);
    // It did collide a lot (the loop is not avoided by a quiet run): 1e5 is ~1/3 of the old
    // stop's single drift, spread over 180 steps.
    CHECK(sum.pp_collisions > 100000);
  }
}

TEST_CASE("stability: [long] polydisperse settling beds of 38 seeds run 0.2 s and come to rest") {
  // The sweep behind the README's claim (scripts/test.sh --long; about a minute): seeds 3-40 of the
  // bed above, each to t = 0.2 s. Before the sliding-contact rule 5 of them (13, 27, 33, 35, 38)
  // stopped at the event cap. Rest bound as in test_polydisperse.cpp: the most energetic sphere
  // below 100 e_ref, e_ref = m(d_max) (g dt/2)^2 / 2 (measured: at most 26 e_ref).
  const double g_half_step = 9.81 * 0.5 * 5e-4;
  for (int seed = 3; seed <= 40; ++seed) {
    CAPTURE(seed);
    Scene s = scene_of(
        bed_case({.t_end = "0.2", .count = "300", .diameter = "[1.0e-4, 1.0e-3]", .seed = std::to_string(seed)}));
    RunSummary sum;
    REQUIRE_NOTHROW(sum = run_scene(s, RunOptions{}));
    REQUIRE(all_finite(s.particles));
    CHECK(all_inside(s.particles, s.domain));
    CHECK(sum.max_overlap < 1e-9);
    double d_max = 0.0, e_max = 0.0;
    for (double d : s.particles.d) d_max = std::max(d_max, d);
    for (std::size_t i = 0; i < s.particles.size(); ++i)
      e_max = std::max(e_max, 0.5 * mass_of(s.particles.d[i], 2650.0) * norm2(s.particles.velocity(i)));
    CHECK(e_max < 100.0 * 0.5 * mass_of(d_max, 2650.0) * g_half_step * g_half_step);
  }
}
