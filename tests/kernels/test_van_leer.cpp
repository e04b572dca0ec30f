// Van Leer's limiter and face value (kernels/fluid/van_leer.hpp) against literals: the limiter's
// values, its TVD region and symmetry; face values on a uniform and a stretched grid, the
// clipping at extrema and steep fronts, and the fall-back to upwind without a far-upwind node.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <initializer_list>

#include "kernels/fluid/van_leer.hpp"

using namespace sluice::fluid;

namespace {

/// Uniform grid of unit spacing: far upwind at -1.5, upwind at -0.5, downwind at +0.5.
FaceStencil<double> uniform(double phi_uu, double phi_u, double phi_d) {
  return {phi_uu, phi_u, phi_d, -1.5, -0.5, 0.5, true};
}

}  // namespace

TEST_CASE("van leer: limiter values psi(r) = (r + |r|) / (1 + |r|)") {
  CHECK(van_leer_limiter(-2.0) == 0.0);   // extremum: upwind
  CHECK(van_leer_limiter(0.0) == 0.0);
  CHECK(van_leer_limiter(0.5) == doctest::Approx(2.0 / 3.0).epsilon(1e-15).scale(0));
  CHECK(van_leer_limiter(1.0) == 1.0);    // smooth profile: linear interpolation
  CHECK(van_leer_limiter(3.0) == doctest::Approx(1.5).epsilon(1e-15));
  CHECK(van_leer_limiter(1e12) < 2.0);
  CHECK(van_leer_limiter(1e12) == doctest::Approx(2.0).epsilon(1e-11));
}

TEST_CASE("van leer: the limiter lies in Sweby's TVD region and is symmetric") {
  for (double r : {1e-6, 0.01, 0.1, 0.3, 0.5, 0.9, 1.0, 1.5, 2.0, 4.0, 10.0, 1e3}) {
    const double psi = van_leer_limiter(r);
    CHECK(psi >= 0.0);
    CHECK(psi <= std::min(2.0 * r, 2.0));
    // psi(r)/r = psi(1/r): a rising and a falling front are limited alike.
    CHECK(psi / r == doctest::Approx(van_leer_limiter(1.0 / r)).epsilon(1e-14).scale(0));
  }
}

TEST_CASE("van leer: face values on a uniform grid") {
  // Linear profile: r = 1, the central value.
  CHECK(VanLeer::face_value(uniform(0.0, 1.0, 2.0)) == doctest::Approx(1.5).epsilon(1e-15));
  // r = 1/2: psi = 2/3, phi_f = 1 + 1/2 * 2/3 * 2 = 5/3.
  CHECK(VanLeer::face_value(uniform(0.0, 1.0, 3.0)) == doctest::Approx(5.0 / 3.0).epsilon(1e-15));
  // r = 4: psi = 8/5, phi_f = 1 + 1/2 * 8/5 * 0.25 = 1.2 (below the downwind 1.25).
  CHECK(VanLeer::face_value(uniform(0.0, 1.0, 1.25)) == doctest::Approx(1.2).epsilon(1e-15));
  // Extremum at the upwind cell (r < 0) and a plateau behind it (r = 0): upwind.
  CHECK(VanLeer::face_value(uniform(2.0, 1.0, 3.0)) == 1.0);
  CHECK(VanLeer::face_value(uniform(1.0, 1.0, 3.0)) == 1.0);
  // Constant field: no division by the zero downwind difference.
  CHECK(VanLeer::face_value(uniform(1.0, 1.0, 1.0)) == 1.0);
  // No far-upwind node (boundary or solid cell): upwind.
  CHECK(VanLeer::face_value({0.0, 1.0, 3.0, 0.0, -0.5, 0.5, false}) == 1.0);
}

TEST_CASE("van leer: mirror and shift symmetry of the face value") {
  for (const auto& [uu, u, d] : {std::array{0.0, 1.0, 3.0}, std::array{0.0, 1.0, 1.25}, std::array{3.0, 2.0, 0.5}}) {
    const double f = VanLeer::face_value(uniform(uu, u, d));
    CHECK(VanLeer::face_value(uniform(-uu, -u, -d)) == doctest::Approx(-f).epsilon(1e-14));
    CHECK(VanLeer::face_value(uniform(uu + 7.0, u + 7.0, d + 7.0)) == doctest::Approx(f + 7.0).epsilon(1e-14));
    CHECK(f >= std::min(u, d));
    CHECK(f <= std::max(u, d));
  }
}

TEST_CASE("van leer: a stretched grid keeps the linear profile and clips at the downwind value") {
  // Spacings 0.5 (far upwind to upwind) and 1 (upwind to downwind), face 0.25 after the upwind node.
  const FaceStencil<double> lin{0.0, 0.5, 1.5, -0.75, -0.25, 0.75, true};   // phi = s + 0.75
  CHECK(VanLeer::face_value(lin) == doctest::Approx(0.75).epsilon(1e-15).scale(0));
  // lambda = 0.9 (the face near the downwind node) and a steep upwind gradient: r = 100,
  // lambda psi = 0.9 * 200/101 > 1, clipped to the downwind value.
  const FaceStencil<double> steep{0.0, 1.0, 1.1, -1.0, -0.9, 0.1, true};
  CHECK(VanLeer::face_value(steep) == doctest::Approx(1.1).epsilon(1e-15));
  // r = 1/2 on that grid: lambda psi = 0.9 * 2/3 = 0.6, phi_f = 1 + 0.6 * 2.
  const FaceStencil<double> mild{0.9, 1.0, 3.0, -1.0, -0.9, 0.1, true};
  CHECK(VanLeer::face_value(mild) == doctest::Approx(2.2).epsilon(1e-14));
}
