// Inlet k convention (InletParams::k_from): k = 3/2 (I u)^2 with u the face's own profile speed
// ("local") or the side's area-weighted mean speed over its inlet faces ("mean"); eps follows k.
// The fixture: a parabolic inlet on x_lo spanning y in [0.25, 0.75] of a unit side cut into 8
// cells, so 4 faces blow (profile 4 s (1 - s) at s = 1/8, 3/8, 5/8, 7/8: 0.4375, 0.9375, 0.9375,
// 0.4375 times U, mean 0.6875 U) and the 4 outside the span are walls, which the mean leaves out.
#include <doctest/doctest.h>

#include <cmath>
#include <vector>

#include "kernels/fluid/inlet_profile.hpp"
#include "kernels/fluid/k_epsilon_model.hpp"
#include "solver/fluid/fluid_solver.hpp"
#include "tests/fluid/scenes.hpp"

using namespace sluice;
using namespace sluice::fluid;

namespace {

constexpr double u_peak = 2.0, intensity = 0.1, length_scale = 0.05;

/// Inlet faces of x_lo, in increasing y.
std::vector<BoundaryFace> inlet_faces(InletKFrom k_from) {
  FluidParams p = testing::box(2, {4, 8, 1}, {1.0, 1.0, 0.1});
  p.boundary[0].kind = BoundaryKind::inlet;
  p.boundary[0].inlet.profile = InletProfile::parabolic;
  p.boundary[0].inlet.axis = 1;
  p.boundary[0].inlet.span_lo = 0.25;
  p.boundary[0].inlet.span_hi = 0.75;
  p.boundary[0].inlet.u_ref = u_peak;
  p.boundary[0].inlet.intensity = intensity;
  p.boundary[0].inlet.length_scale = length_scale;
  p.boundary[0].inlet.k_from = k_from;
  p.boundary[1].kind = BoundaryKind::outflow;
  p.turbulence = TurbulenceModel::k_epsilon;
  const FluidSolver s(p);
  std::vector<BoundaryFace> in;
  for (const BoundaryFace& bf : s.topology().boundary_faces())
    if (bf.slot == 0 && bf.kind == BoundaryKind::inlet) in.push_back(bf);
  return in;
}

}  // namespace

TEST_CASE("fluid: inlet k from the local face speed follows the profile") {
  const std::vector<BoundaryFace> in = inlet_faces(InletKFrom::local);
  REQUIRE(in.size() == 4);
  const double shape[4] = {0.4375, 0.9375, 0.9375, 0.4375};
  for (int f = 0; f < 4; ++f) {
    const double u = shape[f] * u_peak, k = 1.5 * (intensity * u) * (intensity * u);
    CHECK(in[f].k == doctest::Approx(k).epsilon(1e-14).scale(0));
  }
  CHECK(in[0].k < in[1].k);
}

TEST_CASE("fluid: inlet k from the side's mean speed is one k over the inlet faces, walls left out") {
  const std::vector<BoundaryFace> in = inlet_faces(InletKFrom::mean);
  REQUIRE(in.size() == 4);
  const double u_mean = 0.6875 * u_peak, k = 1.5 * (intensity * u_mean) * (intensity * u_mean);
  const double eps = inlet_epsilon(k, length_scale, KEpsilonConstants{}.c_mu);
  for (const BoundaryFace& bf : in) {
    CHECK(bf.k == doctest::Approx(k).epsilon(1e-14).scale(0));
    CHECK(bf.eps == doctest::Approx(eps).epsilon(1e-14).scale(0));
    CHECK(std::abs(bf.u.x) > 0.0);   // the velocity stays the profile's
  }
  CHECK(in[0].u.x != in[1].u.x);
}
