// Tiny and huge fluid time steps: a transient lid-driven cavity (Re = 100, 16 x 16 cells, lid speed
// U = 1 m/s, dx = 1/16 m) started impulsively, with CFL = U dt / dx = 0.01 and 10, implicit Euler and
// BDF2 (QUICK by deferred correction).
// Implicit steps must stay bounded at any CFL: the velocity is bounded by the lid speed (a discrete
// maximum principle holds for the upwind part; QUICK's deferred correction may overshoot by a few
// per cent), finite, and the huge steps march to the steady cavity (the minimum of u on the
// vertical centreline is -0.21 at Re = 100, Ghia, Ghia & Shin 1982; -0.20 on this coarse grid),
// while the tiny steps show the start-up boundary layer (nothing has reached the centre yet).
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "tests/stability/stability_support.hpp"

using namespace sluice;
using namespace sluice::stability;

namespace {

const std::string cavity_case = std::string(case_head) + R"(hi = [1.0, 1.0, 1.0]
planar = true
[fluid]
density = 1.0
viscosity = 0.01
[fluid.solver]
time_scheme = "{SCHEME}"
convection = "quick"
max_outer = 50
outer_tol = 1e-6
[fluid.grid.x]
n = 16
[fluid.grid.y]
n = 16
[fluid.boundary]
y_hi = { kind = "wall", velocity = [1.0, 0.0, 0.0] }
[fluid.pressure_solver]
method = "cg"
preconditioner = "multigrid"
)";

struct CavityResult {
  RunSummary sum;
  bool finite = true;
  double umax = 0.0;        ///< max |u| over the cells [m/s]
  double u_min_centre = 0;  ///< min of u_x on the cells next to x = 0.5 [m/s]
};

CavityResult cavity(double cfl, int steps, const std::string& scheme) {
  const double dt = cfl / 16.0;
  Scene s = scene_of(fill(cavity_case, {{"T_END", num(steps * dt)}, {"DT", num(dt)}, {"SCHEME", scheme}}));
  CavityResult r;
  r.sum = run_scene(s, RunOptions{});
  const auto& g = s.fluid_solver->grid();
  const auto& f = s.fluid_solver->fields();
  for (int d = 0; d < 2; ++d)
    for (double v : f.u[d]) {
      r.finite = r.finite && std::isfinite(v);
      r.umax = std::max(r.umax, std::abs(v));
    }
  for (double v : f.p) r.finite = r.finite && std::isfinite(v);
  // Cells i = 7 and 8 straddle x = 0.5: their mean is the centreline value.
  r.u_min_centre = 1e300;
  for (int j = 0; j < 16; ++j) {
    const double u = 0.5 * (f.u[0][g.index(7, j, 0)] + f.u[0][g.index(8, j, 0)]);
    r.u_min_centre = std::min(r.u_min_centre, u);
  }
  return r;
}

}  // namespace

TEST_CASE("stability: a transient cavity at CFL 10 stays bounded and marches to the steady state") {
  for (const std::string scheme : {"euler", "bdf2"}) {
    CAPTURE(scheme);
    // 30 steps of dt = 0.625 s: t = 18.75 s, ~19 lid transits and ~0.2 viscous times L^2/nu = 100 s,
    // enough for the primary vortex (which spins up in a few lid transits) to settle.
    const CavityResult r = cavity(10.0, 30, scheme);
    MESSAGE(scheme << " CFL 10: max |u| " << r.umax << " m/s, centreline u_min " << r.u_min_centre
                   << ", unconverged steps " << r.sum.fluid->unconverged_steps << " of " << r.sum.steps
                   << ", outer iterations " << r.sum.fluid->outer_iterations << ", continuity residual "
                   << r.sum.fluid->continuity_residual);
    REQUIRE(r.finite);
    // Bounded by the lid speed; 5 % for QUICK's overshoot (measured 0.81 m/s: no overshoot).
    CHECK(r.umax < 1.05);
    // Near the steady centreline minimum (-0.21 Ghia; measured -0.2005 on this grid for both
    // schemes, all steps converged): within [-0.25, -0.15].
    CHECK(r.u_min_centre < -0.15);
    CHECK(r.u_min_centre > -0.25);
  }
}

TEST_CASE("stability: a transient cavity at CFL 0.01 stays bounded, its start-up confined to the lid") {
  for (const std::string scheme : {"euler", "bdf2"}) {
    CAPTURE(scheme);
    // 40 steps of dt = 6.25e-4 s: t = 0.025 s; the viscous layer under the lid is sqrt(nu t) =
    // 0.016 m thick, a quarter of the top cell.
    const CavityResult r = cavity(0.01, 40, scheme);
    MESSAGE(scheme << " CFL 0.01: max |u| " << r.umax << " m/s, centreline u_min " << r.u_min_centre
                   << ", unconverged steps " << r.sum.fluid->unconverged_steps << " of " << r.sum.steps
                   << ", outer iterations " << r.sum.fluid->outer_iterations << ", continuity residual "
                   << r.sum.fluid->continuity_residual);
    REQUIRE(r.finite);
    CHECK(r.umax < 1.05);
    // The interior has barely moved: the return flow is weak (the impulsive start sets up a
    // pressure-driven potential flow of order dx U / L, ~0.1 m/s at most on this grid; measured
    // -0.018 m/s, max |u| 0.13 m/s in the top cells).
    CHECK(r.u_min_centre > -0.1);
    // Tiny steps: the implicit system is dominated by the time term and converges easily.
    CHECK(r.sum.fluid->unconverged_steps == 0);
  }
}
