// Collision time (eq. 7): analytic cases, grazing, receding pairs, tiny |v|, touching pairs.
#include <doctest/doctest.h>

#include <cmath>
#include <initializer_list>

#include "kernels/collision/contact_time.hpp"

using namespace sluice;
using sluice::collision::no_contact;
using sluice::collision::pair_contact_time;
using sluice::collision::wall_contact_time;

TEST_CASE("contact time: head-on pair meets when the gap closes") {
  // Centres 1 m apart on x, radii sum 0.2, closing at 2 m/s: gap 0.8 closes in 0.4 s.
  CHECK(pair_contact_time({1.0, 0, 0}, {-2.0, 0, 0}, 0.2) == doctest::Approx(0.4).epsilon(1e-15).scale(0));
}

TEST_CASE("contact time: oblique analytic case") {
  // r = (3, 1, 0), v = (-1, 0, 0), sigma = 2: contact when (3 - t)^2 + 1 = 4, t = 3 - sqrt(3).
  CHECK(pair_contact_time({3.0, 1.0, 0}, {-1.0, 0, 0}, 2.0) == doctest::Approx(3.0 - std::sqrt(3.0)).epsilon(1e-14));
}

TEST_CASE("contact time: grazing and missing pairs") {
  // Offset exactly sigma: tangent contact (D = 0) at t = 3.
  CHECK(pair_contact_time({3.0, 2.0, 0}, {-1.0, 0, 0}, 2.0) == doctest::Approx(3.0).epsilon(1e-14));
  // Offset beyond sigma: no contact.
  CHECK(pair_contact_time({3.0, 2.0 + 1e-9, 0}, {-1.0, 0, 0}, 2.0) == no_contact);
}

TEST_CASE("contact time: receding pairs and parallel motion never collide") {
  CHECK(pair_contact_time({1.0, 0, 0}, {1.0, 0, 0}, 0.2) == no_contact);
  CHECK(pair_contact_time({1.0, 0, 0}, {0.0, 1.0, 0}, 0.2) == no_contact);  // b = 0
  CHECK(pair_contact_time({1.0, 0, 0}, {0.0, 0.0, 0}, 0.2) == no_contact);  // at rest
  // Touching but receding: never (this is what keeps a processed pair from looping at dt = 0).
  CHECK(pair_contact_time({0.2, 0, 0}, {1e-3, 0, 0}, 0.2) == no_contact);
}

TEST_CASE("contact time: touching or overlapping approaching pairs collide now") {
  CHECK(pair_contact_time({0.2, 0, 0}, {-1.0, 0, 0}, 0.2) == 0.0);
  CHECK(pair_contact_time({0.2 * (1 - 1e-15), 0, 0}, {-1.0, 0, 0}, 0.2) == 0.0);
}

TEST_CASE("contact time: tiny relative speeds keep full relative accuracy") {
  // Gap 1e-3 closing at 1e-12 m/s: t = 1e9 s. The textbook (-b - sqrt(D))/|v|^2 loses all digits
  // to cancellation for nearly-head-on approach; the form used must be accurate to round-off.
  for (double speed : {1e-6, 1e-9, 1e-12, 1e-15}) {
    const double gap = 1e-3;
    const double t = pair_contact_time({0.2 + gap, 0, 0}, {-speed, 0, 0}, 0.2);
    CHECK(t == doctest::Approx(gap / speed).epsilon(1e-12));
    // Slightly oblique: exact root of |r + v t| = sigma computed in long double as the check.
    const long double rx = 0.2L + gap, ry = 1e-4L, vx = -speed, s = 0.2L;
    const long double bb = rx * vx, vv = vx * vx, cc = rx * rx + ry * ry - s * s;
    const long double tex = (-bb - std::sqrt(bb * bb - vv * cc)) / vv;
    CHECK(pair_contact_time({0.2 + gap, 1e-4, 0}, {-speed, 0, 0}, 0.2) ==
          doctest::Approx(static_cast<double>(tex)).epsilon(1e-9));
  }
}

TEST_CASE("contact time: plane wall") {
  CHECK(wall_contact_time(0.5, -2.0) == doctest::Approx(0.25).scale(0));
  CHECK(wall_contact_time(0.5, 2.0) == no_contact);
  CHECK(wall_contact_time(0.5, 0.0) == no_contact);
  CHECK(wall_contact_time(-1e-16, -1.0) == 0.0);
  CHECK(wall_contact_time(-1e-16, 1.0) == no_contact);
}

TEST_CASE("contact time: touching pairs that slide (grazing below 1e-9 rad) do not collide") {
  // Touching (c = 0) or overlapping (c < 0); normal approach 1e-16 m/s against a relative speed
  // of 1e-2 m/s (ratio 1e-14, what the wedged sphere of test_resting_contacts.cpp carried): no
  // contact. Ratios just above and below kGrazing = 1e-9 decide; a pair that is not yet touching
  // is predicted by the root however slow its approach (the ratio only matters at contact).
  for (double x : {0.2, 0.2 * (1 - 1e-15)}) {
    CHECK(pair_contact_time({x, 0, 0}, {-1e-16, 1e-2, 0}, 0.2) == no_contact);
    CHECK(pair_contact_time({x, 0, 0}, {-2e-9 * 1e-2, 1e-2, 0}, 0.2) == 0.0);
    CHECK(pair_contact_time({x, 0, 0}, {-0.5e-9 * 1e-2, 1e-2, 0}, 0.2) == no_contact);
    CHECK(pair_contact_time({x, 0, 0}, {-1e-3, 5e-3, -2e-3}, 0.2) == 0.0);  // a real impact
    CHECK(pair_contact_time({x, 0, 0}, {-1e-16, 0, 0}, 0.2) == 0.0);       // head-on, however slow
  }
  CHECK(pair_contact_time({0.2 + 1e-6, 0, 0}, {-1e-16, 1e-2, 0}, 0.2) == no_contact);  // misses: D < 0
  CHECK(pair_contact_time({0.2 + 1e-12, 0, 0}, {-1e-12, 0, 0}, 0.2) == doctest::Approx(1.0));
  // Walls keep the plain rule.
  CHECK(wall_contact_time(0.0, -1e-16) == 0.0);
}
