// Stiff drag: 10 micrometre sand grains (tau_p = rho_p d^2 / (18 mu_f) = 14.6 us) with time steps of
// 6.8 (the seed's dt = 1e-4 s) and 1e3, 1e4, 1e5 response times.
//
// Exponential integrator (kernels/integrate/exponential.hpp), Stokes drag: the half kick is
//   u <- u + (u_f - u) h phi(h) + a (dt/2) phi(h),  h = dt / (2 tau_p),  phi(h) = (1 - e^-h) / h,
// so for h >= 745 (e^-h = 0 in double) one half kick lands on u_f + a tau_p exactly, whatever u was:
// the particle moves at the terminal slip
//   v_t = tau_p g (1 - rho_f / rho_p) = 8.95e-5 m/s
// relative to the fluid (Re_p = 9e-4). With Di Felice drag the same holds with the drag law's own
// force balance (beta depends on the slip; the large-step update is the fixed-point iteration
// v <- a m / beta(v), which converges at the rate s = d ln beta / d ln v ~ 0.004 at this Re_p).
//
// Explicit Euler: the half kick multiplies the velocity relative to u_f + a tau_p by (1 - h),
// |1 - h| >> 1 for h = dt / (2 tau_p) >= 3.4: the state grows geometrically and overflows. The solver
// has no check of non-finite state: what happens is recorded here (see the report of the issue).
//
// Scenes: particles in quiescent water (one-way, box walls) with and without collisions, and in a
// solved uniform stream (two-way coupling, semi-implicit and explicit drag reaction).
#include <doctest/doctest.h>

#include <limits>

#include <cmath>
#include <stdexcept>
#include <string>

#include "kernels/drag/di_felice.hpp"
#include "tests/stability/stability_support.hpp"

using namespace sluice;
using namespace sluice::stability;

namespace {

constexpr double d_p = 1e-5, rho_p = 2650.0, rho_f = 1000.0, mu_f = 1.005e-3, g = 9.81;
constexpr double tau_p = rho_p * d_p * d_p / (18.0 * mu_f);
constexpr double v_stokes = tau_p * g * (1.0 - rho_f / rho_p);

const std::string quiescent_case = std::string(case_head) + R"(hi = [4.0e-4, 1.0e-3, 4.0e-4]
[domain.wall]
e = 0.5
[gravity]
acceleration = [0.0, -9.81, 0.0]
[fluid]
density = 1000.0
viscosity = 1.005e-3
[particles]
density = 2650.0
drag = "{DRAG}"
integrator = "{INTEGRATOR}"
{COLLISIONS}
[[particles.init]]
kind = "random"
count = {COUNT}
diameter = 1.0e-5
lo = [0.0, 0.5e-3, 0.0]
)";

std::string quiescent(double ratio, int steps, const std::string& drag_law, const std::string& integ,
                      const std::string& collisions = "", int count = 100) {
  const double dt = ratio * tau_p;
  return fill(quiescent_case, {{"T_END", num(steps * dt)},
                               {"DT", num(dt)},
                               {"DRAG", drag_law},
                               {"INTEGRATOR", integ},
                               {"COLLISIONS", collisions},
                               {"COUNT", std::to_string(count)}});
}

/// Di Felice terminal slip at alpha_f = 1 from the kernel's own force balance (bisection).
double v_di_felice() {
  const double weight = mass_of(d_p, rho_p) * g * (1.0 - rho_f / rho_p);
  double lo = 0.0, hi = 1.0;
  for (int i = 0; i < 200; ++i) {
    const double v = 0.5 * (lo + hi);
    (drag::DiFelice{}.beta(v, 1.0, rho_f, mu_f, d_p) * v < weight ? lo : hi) = v;
  }
  return 0.5 * (lo + hi);
}

}  // namespace

TEST_CASE("stability: stiff drag, 10 um particles at dt/tau_p = 6.8 .. 1e5 settle at the terminal slip (exponential)") {
  for (const std::string law : {"stokes", "di_felice"}) {
    const double v_t = law == "stokes" ? v_stokes : v_di_felice();
    for (double ratio : {1e-4 / tau_p, 1e3, 1e4, 1e5}) {
      CAPTURE(law);
      CAPTURE(ratio);
      // At most 30 steps, and no more than a fall of 0.4 mm, so that no grain reaches the floor
      // (released above y = 0.5 mm): a wall bounce right before the last kick would leave a Di
      // Felice grain one fixed-point iteration away from v_t. At the seed's dt (h = 3.4 per half
      // kick) the start from rest decays as e^-6.8 per step, e^-204 after 30 steps; at the large
      // ratios a single half kick reaches the fixed point (Stokes) or its first iterate, and the
      // 6 half kicks of the 3 steps at 1e5 contract the Di Felice error by s^6 ~ 1e-14.
      const int steps = std::clamp(static_cast<int>(4e-4 / (v_t * ratio * tau_p)), 3, 30);
      Scene s = scene_of(quiescent(ratio, steps, law, "exponential"));
      const RunSummary sum = run_scene(s, RunOptions{});
      REQUIRE(sum.steps == static_cast<std::uint64_t>(steps));
      REQUIRE(sum.wall_collisions == 0);
      REQUIRE(all_finite(s.particles));
      CHECK(all_inside(s.particles, s.domain));
      double worst = 0.0, worst_x = 0.0;
      for (std::size_t i = 0; i < s.particles.size(); ++i) {
        worst = std::max(worst, std::abs(s.particles.u[1][i] + v_t) / v_t);
        worst_x = std::max(worst_x, std::abs(s.particles.u[0][i]) + std::abs(s.particles.u[2][i]));
      }
      MESSAGE(law << " dt/tau_p " << ratio << " (" << steps << " steps): v_t " << v_t
                  << " m/s, max |u_y + v_t| / v_t " << worst);
      // Stokes: the fixed point is reached to round-off (a tau_p evaluated as a dt phi(h): a few
      // ulps, measured <= 5e-16); Di Felice: measured <= 8e-15 (the 3 steps at 1e5). 1e-12 is round-off with
      // margin for both.
      CHECK(worst < 1e-12);
      // Nothing pushes sideways: x and z velocities stay exactly zero.
      CHECK(worst_x == 0.0);
    }
  }
}

TEST_CASE("stability: stiff drag with collisions, 10 um grains settle into a bed at dt/tau_p = 1e3 .. 1e5") {
  // 400 grains, collisions e = 0.5, mu = 0.4, TC model: a bed forms at the bottom (the grains travel
  // 1.3 um .. 0.13 mm per step; 60 steps at dt/tau_p = 1e5 is 88 s, long enough for every grain to
  // reach the bed, 1e3 is a few bed-forming collisions only). Every kick resets the velocity to the
  // terminal one, the drift's collisions stop the grains on the bed.
  for (double ratio : {1e3, 1e4, 1e5}) {
    CAPTURE(ratio);
    Scene s = scene_of(quiescent(ratio, 60, "di_felice", "exponential",
                                 "[particles.collisions]\ne = 0.5\nmu = 0.4\ntc = 1.0e-3", 400));
    const RunSummary sum = run_scene(s, RunOptions{});
    REQUIRE(all_finite(s.particles));
    CHECK(all_inside(s.particles, s.domain));
    const double ov = max_overlap(s.particles, s.domain);
    MESSAGE("dt/tau_p " << ratio << ": pp " << sum.pp_collisions << " wall " << sum.wall_collisions
                        << " engine overlap " << sum.max_overlap << " brute-force overlap " << ov
                        << " max speed " << max_speed(s.particles));
    // The engine's round-off floor is 1e-9 d_min (collision_engine.hpp): overlaps are below it.
    CHECK(ov < 1e-9);
    CHECK(sum.max_overlap < 1e-9);
    // After the last kick every grain moves at most at the terminal slip (plus the collisions'
    // rebound, which the second half kick damps to the terminal velocity again): bounded by v_t
    // (1 % margin for the Di Felice fixed point, which is exact to 1e-12 as shown above).
    CHECK(max_speed(s.particles) < 1.01 * v_di_felice());
  }
}

// Explicit Euler beyond its stability limit dt < 2 tau_p: build_scene refuses the case with the
// limit (before the fix the run blew up silently: 53 m/s grains in a closed box where v_t = 9e-5
// m/s, NaN in a periodic one).
TEST_CASE("stability: explicit Euler at dt/tau_p = 1e3 is refused with a message naming dt < 2 tau_p") {
  const std::string text = quiescent(1e3, 200, "stokes", "explicit_euler");
  bool refused = false;
  std::string message;
  try {
    Scene s = scene_of(text);
    (void)run_scene(s, RunOptions{});
  } catch (const std::exception& e) {
    refused = true;
    message = e.what();
  }
  CHECK(refused);
  CHECK(message.find("tau_p") != std::string::npos);
  CHECK(message.find("particles.integrator") != std::string::npos);
}

// A non-finite particle state (here injected by hand: the integrators that could produce one are
// refused above) stops the run with the step, the time and the particle's id before it reaches the
// collision engine, which used to hang on NaN positions.
TEST_CASE("stability: a non-finite particle state stops the run with the particle's id instead of hanging") {
  std::string text = quiescent(1.0, 20, "stokes", "exponential", "[particles.collisions]\ne = 0.5", 20);
  text.replace(text.find("[domain]\n"), 9, "[domain]\nperiodic = [true, true, true]\n");
  Scene s = scene_of(text);
  REQUIRE(s.particles.size() > 3);
  s.particles.u[0][3] = std::numeric_limits<double>::quiet_NaN();
  std::string what;
  try {
    (void)run_scene(s, RunOptions{});
  } catch (const std::runtime_error& e) {
    what = e.what();
  }
  CHECK(what.find("step 1 ") != std::string::npos);
  CHECK(what.find("particle id " + std::to_string(s.particles.id[3])) != std::string::npos);
  CHECK(what.find("non-finite") != std::string::npos);
}

TEST_CASE("stability: explicit Euler inside its limit (dt = 1.9 tau_p) converges to the terminal slip") {
  // h = 0.95 per half kick: the error shrinks by (1 - h)^2 = 2.5e-3 per step; 40 steps: 1e-104.
  Scene s = scene_of(quiescent(1.9, 40, "stokes", "explicit_euler"));
  (void)run_scene(s, RunOptions{});
  REQUIRE(all_finite(s.particles));
  double worst = 0.0;
  for (std::size_t i = 0; i < s.particles.size(); ++i)
    worst = std::max(worst, std::abs(s.particles.u[1][i] + v_stokes) / v_stokes);
  // The explicit fixed point is exact too (u = u_f + a tau_p); round-off only.
  CHECK(worst < 1e-12);
}

namespace {

// A uniform stream (periodic in x, free-slip planes at y = 0 and y = H for the fluid, walls for the
// particles) carrying 10 um grains, two-way coupled. The uniform stream with the hydrostatic
// pressure is an exact steady state of the fluid; the grains' feedback perturbs it slightly.
const std::string stream_case = std::string(case_head) + R"(hi = [2.0e-3, 1.0e-3, 1.0e-4]
periodic = [true, false, false]
planar = true
[domain.wall]
e = 0.5
[gravity]
acceleration = [0.0, -9.81, 0.0]
[fluid]
density = 1000.0
viscosity = 1.005e-3
[fluid.grid.x]
n = 8
[fluid.grid.y]
n = 4
[fluid.boundary]
y_lo = { kind = "symmetry" }
y_hi = { kind = "symmetry" }
[fluid.initial]
velocity = [0.01, 0.0, 0.0]
[fluid.solver]
max_outer = 30
outer_tol = 1e-8
[fluid.momentum_solver]
tol = 1e-10
[fluid.pressure_solver]
tol = 1e-10
[particles]
density = 2650.0
drag = "{DRAG}"
buoyancy = {BUOYANCY}
[coupling]
mode = "two_way"
semi_implicit = {SEMI}
[[particles.init]]
kind = "random"
count = 60
diameter = 1.0e-5
lo = [0.0, 0.6e-3, 0.0]
velocity = [0.01, 0.0, 0.0]
)";

}  // namespace

TEST_CASE("stability: stiff drag in a solved stream, 10 um grains follow the fluid at dt/tau_p = 1e3 .. 1e5") {
  for (const bool buoyancy : {false, true})
    for (const std::string semi : {"true", "false"})
      for (double ratio : {1e3, 1e4, 1e5}) {
        CAPTURE(buoyancy);
        CAPTURE(semi);
        CAPTURE(ratio);
        const double dt = ratio * tau_p;
        // Without buoyancy the body force is g alone: terminal slip tau_p g.
        const double v_t = buoyancy ? v_stokes : tau_p * g;
        Scene s = scene_of(fill(stream_case, {{"T_END", num(10 * dt)},
                                              {"DT", num(dt)},
                                              {"DRAG", "stokes"},
                                              {"BUOYANCY", buoyancy ? "true" : "false"},
                                              {"SEMI", semi}}));
        REQUIRE(s.coupled());
        const RunSummary sum = run_scene(s, RunOptions{});
        REQUIRE(sum.steps == 10);
        REQUIRE(all_finite(s.particles));
        CHECK(all_inside(s.particles, s.domain));
        double worst_x = 0.0, worst_y = 0.0;
        for (std::size_t i = 0; i < s.particles.size(); ++i) {
          worst_x = std::max(worst_x, std::abs(s.particles.u[0][i] - s.particles.u_f[0][i]));
          worst_y = std::max(worst_y, std::abs(s.particles.u[1][i] - s.particles.u_f[1][i] + v_t) / v_t);
        }
        const auto& f = s.fluid_solver->fields();
        bool fluid_finite = true;
        double fluid_dev = 0.0;
        for (int d = 0; d < 2; ++d)
          for (double v : f.u[d]) {
            fluid_finite = fluid_finite && std::isfinite(v);
            fluid_dev = std::max(fluid_dev, std::abs(v - (d == 0 ? 0.01 : 0.0)));
          }
        for (double v : f.p) fluid_finite = fluid_finite && std::isfinite(v);
        MESSAGE("buoyancy " << buoyancy << " semi " << semi << " dt/tau_p " << ratio << ": max |slip_x| " << worst_x
                            << " m/s, max |slip_y + v_t|/v_t " << worst_y << ", max fluid deviation from the stream "
                            << fluid_dev << " m/s, exchange mismatch " << sum.coupling->max_exchange_mismatch);
        CHECK(fluid_finite);
        // The fluid stays near the stream. The grains' weight, deposited as a body force of
        // f ~ phi (rho_p - rho_f) g = 2.5 N/m^3 in the cells they occupy, is uneven in x and drives
        // a circulation of order f dx^2 / mu_f ~ 1.6e-4 m/s (measured <= 1.1e-4 m/s); bounded by
        // 1e-3 m/s, a tenth of the stream.
        CHECK(fluid_dev < 1e-3);
        CHECK(sum.coupling->max_exchange_mismatch < 1e-12);
        if (semi == "true") {
          // Semi-implicit: each grain receives kappa (u_f^{n+1} - u_f^n) with kappa = 1 - e^-h = 1,
          // so it ends the step at u_f^{n+1} + terminal slip, whatever the fluid did.
          if (!buoyancy) {
            // Only drag and g act: the slip is exactly (0, -tau_p g) up to round-off of the
            // velocities (1e-2 m/s times a few ulps, measured <= 1e-17 m/s) and of tau_p g.
            CHECK(worst_x < 1e-14);
            CHECK(worst_y < 1e-9);
          } else {
            // The buoyancy is the solved pressure's -grad p / rho_p of t^n, which the circulation
            // makes slightly non-hydrostatic and which changes over a step: measured slip_x <=
            // 3.3e-9 m/s (4e-5 v_t) and |slip_y + v_t| <= 4e-4 v_t; bounded by 1e-3 v_t and 1e-2 v_t.
            CHECK(worst_x < 1e-3 * v_t);
            CHECK(worst_y < 1e-2);
          }
        } else {
          // Explicit reaction: the grains are not corrected, they end at u_f^n + slip while u_f
          // has moved on to u_f^{n+1}: the slip against the new fluid is off by the fluid's change
          // over one step (the circulation's spin-up: measured up to 0.27 v_t = 2.4e-5 m/s).
          // Stable and bounded: less than v_t off.
          CHECK(worst_y < 1.0);
        }
      }
}
