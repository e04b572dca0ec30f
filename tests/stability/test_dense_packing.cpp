// Dense packing: solid fraction 0.6 (between the random loose ~0.56 and random close ~0.64
// packings of monodisperse spheres), where alpha_f = 0.4 is near the coupling's floor.
//
// The packing is a jittered face-centred cubic lattice at phi = 0.6 (stability_support.hpp:
// fcc_packing; random placement is refused above 0.35, the simple cubic lattice stops at 0.52),
// which is dense but not a random packing; the settled beds of test_inelastic_collapse.cpp are
// the random ones (~0.52).
// Scenes:
//  * an inelastic gas at phi 0.6 in a periodic box (e = 0.8, TC model) cooling without a stall;
//  * a bed of 0.1 mm sand (tau_p = 1.5 ms; ~0.3 ms in the bed, where Di Felice's alpha_f^(2-chi)
//    multiplies the drag by ~5) filling the lower half of a closed box of water, two-way coupled
//    (four-way: with collisions), with the default floor 0.2 (not reached) and with the floor
//    raised to 0.45 (clamped in the bed), with and without the solved pressure's buoyancy, for the
//    semi-implicit and the explicit drag reaction.
// Three failures this suite found, now fixed and checked here: clamped steps never converged
// (continuity now takes d(alpha_f)/dt of the unclamped alpha_f: fields.hpp, alpha_raw), the
// solved pressure's buoyancy lifted the bed (the lagged drag-balancing part of grad p, now
// implicit: coupler.hpp), and the explicit reaction blew the bed up silently (now refused with
// the limit named).
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <string>
#include <vector>

#include "tests/stability/stability_support.hpp"

using namespace sluice;
using namespace sluice::stability;

TEST_CASE("stability: an inelastic gas at solid fraction 0.6 cools without a stall or an overlap") {
  const double d = 1e-3;
  const Packing pk = fcc_packing(d, 0.6, {4, 4, 4}, {0, 0, 0}, 1.0, 21);
  const std::string text = fill(R"(
format = 1
[run]
t_end = 2.0e-3
dt = 1.0e-4
[domain]
lo = [0.0, 0.0, 0.0]
hi = [{L}, {L}, {L}]
periodic = [true, true, true]
[particles]
density = 2650.0
[particles.collisions]
e = 0.8
mu = 0.0
tc = 1.0e-6
[[particles.init]]
kind = "list"
positions = {X}
velocities = {V}
diameters = 1.0e-3
)",
                                {{"L", num(pk.extent.x)},
                                 {"X", toml_vectors(pk.positions)},
                                 {"V", toml_vectors(random_velocities(pk.positions.size(), 1.0, 9))}});
  Scene s = scene_of(text);
  const double e0 = kinetic_energy(s.particles, 2650.0);
  const RunSummary sum = run_scene(s, RunOptions{});
  REQUIRE(all_finite(s.particles));
  CHECK(all_inside(s.particles, s.domain));
  const double e1 = kinetic_energy(s.particles, 2650.0);
  const double ov = max_overlap(s.particles, s.domain);
  MESSAGE("pp " << sum.pp_collisions << " (TC-elastic " << sum.tc_elastic << "), energy " << e0 << " -> " << e1
                << " J, overlap " << ov);
  // Collisions happen at a high rate (the gaps are 7 % of d): measured ~34 per sphere in 2 ms.
  CHECK(sum.pp_collisions > 3000);
  // e = 0.8 dissipates: each inelastic collision loses 36 % of its normal relative energy, and
  // after ~34 collisions per sphere the gas has lost most of its energy (measured: see message).
  CHECK(e1 < 0.5 * e0);
  CHECK(e1 > 0.0);
  CHECK(ov < 1e-9);
}

namespace {

// Lower half: the FCC bed (3 x 3 x 3 cells, 108 spheres of 0.1 mm); upper half clear water.
std::string coupled_bed(double alpha_floor, bool semi_implicit, bool buoyancy, int steps,
                        bool implicit_pressure_drag = true) {
  const double d = 1e-4;
  Packing pk = fcc_packing(d, 0.6, {3, 3, 3}, {0, 0, 0}, 1.0, 31);
  const double shift = 0.5 * d - 0.25 * pk.cell + 0.03 * d;  // the jitter is at most 0.021 d
  for (auto& x : pk.positions) x += Vec3d{shift, shift, shift};
  const double len = pk.extent.x - 0.5 * pk.cell + 1.06 * d;  // the bed's width plus 0.03 d each side
  return fill(R"(
format = 1
[run]
t_end = {T_END}
dt = 1.0e-3
[domain]
lo = [0.0, 0.0, 0.0]
hi = [{L}, {H}, {L}]
[domain.wall]
e = 0.5
mu = 0.4
[gravity]
acceleration = [0.0, -9.81, 0.0]
[fluid]
density = 1000.0
viscosity = 1.0e-3
[fluid.grid.x]
n = 3
[fluid.grid.y]
n = 6
[fluid.grid.z]
n = 3
[fluid.solver]
max_outer = 40
[particles]
density = 2650.0
drag = "di_felice"
buoyancy = {BUOYANCY}
[particles.collisions]
e = 0.5
mu = 0.4
tc = 1.0e-5
[coupling]
mode = "four_way"
alpha_floor = {FLOOR}
semi_implicit = {SEMI}
implicit_pressure_drag = {IPD}
[[particles.init]]
kind = "list"
positions = {X}
diameters = 1.0e-4
)",
              {{"T_END", num(steps * 1e-3)},
               {"L", num(len)},
               {"H", num(2.0 * len)},
               {"FLOOR", num(alpha_floor)},
               {"SEMI", semi_implicit ? "true" : "false"},
               {"IPD", implicit_pressure_drag ? "true" : "false"},
               {"BUOYANCY", buoyancy ? "true" : "false"},
               {"X", toml_vectors(pk.positions)}});
}

struct FluidCheck {
  bool finite = true;
  double umax = 0.0;
};
FluidCheck check_fluid(const Scene& s) {
  FluidCheck c;
  const auto& f = s.fluid_solver->fields();
  for (int k = 0; k < s.fluid_solver->grid().dim(); ++k)
    for (double v : f.u[k]) {
      c.finite = c.finite && std::isfinite(v);
      c.umax = std::max(c.umax, std::abs(v));
    }
  for (double v : f.p) c.finite = c.finite && std::isfinite(v);
  for (double v : f.alpha) c.finite = c.finite && std::isfinite(v);
  return c;
}


double mean_height(const ParticleStore& p) {
  double y = 0.0;
  for (double v : p.x[1]) y += v;
  return y / static_cast<double>(p.size());
}

/// The bed run to 10, 20 and 50 steps (fresh scenes: the state is looked at mid-run too).
struct BedRun {
  int steps;
  RunSummary sum;
  bool finite, fluid_finite, inside;
  double overlap, rise_over_d, vmax, umax;
};
std::vector<BedRun> run_bed(double floor, bool semi, bool buoyancy, bool implicit_pressure_drag = true,
                            std::vector<int> lengths = {10, 20, 50}) {
  std::vector<BedRun> out;
  for (const int n : lengths) {
    Scene s = scene_of(coupled_bed(floor, semi, buoyancy, n, implicit_pressure_drag));
    REQUIRE(s.coupled());
    const double y0 = mean_height(s.particles);
    BedRun r{n, run_scene(s, RunOptions{}), false, false, false, 1.0, 0.0, 0.0, 0.0};
    r.finite = all_finite(s.particles);
    const FluidCheck fc = check_fluid(s);
    r.fluid_finite = fc.finite;
    r.umax = fc.umax;
    if (r.finite) {
      r.inside = all_inside(s.particles, s.domain);
      r.overlap = max_overlap(s.particles, s.domain);
      r.rise_over_d = (mean_height(s.particles) - y0) / 1e-4;
      r.vmax = max_speed(s.particles);
    }
    const auto& c = *r.sum.coupling;
    MESSAGE("floor " << floor << std::string(semi ? " semi-implicit" : " explicit")
                     << std::string(buoyancy ? " buoyancy" : "")
                     << std::string(buoyancy && !implicit_pressure_drag ? " (lagged pressure drag)" : "") << ", "
                     << n << " steps: mean height change " << r.rise_over_d << " d, max particle speed " << r.vmax
                     << " m/s, max fluid speed " << r.umax << " m/s, min alpha_f " << c.min_alpha << ", floored steps "
                     << c.floored_steps << ", unconverged fluid steps " << r.sum.fluid->unconverged_steps
                     << ", exchange mismatch " << c.max_exchange_mismatch << ", overlap " << r.overlap);
    out.push_back(r);
  }
  return out;
}

/// The checks every bed run must pass, whatever the bed does.
void check_sane(const BedRun& r) {
  CAPTURE(r.steps);
  REQUIRE(r.finite);
  CHECK(r.fluid_finite);
  CHECK(r.inside);
  CHECK(r.overlap < 1e-9);  // the engine's round-off floor, 1e-9 d_min
  CHECK(r.sum.coupling->max_exchange_mismatch < 1e-12);
}

/// At rest: the bed compacts by its 7 % gaps (mean height falls by up to ~0.35 d) and then rests;
/// the last half kick leaves the spheres at about g dt/2 = 5e-3 m/s (measured <= 7e-3), and the
/// fluid is set in motion only by the compaction (measured <= 1.24e-2 m/s). Bounds: 0.02 m/s =
/// 4 g dt/2, and the bed may not rise.
void check_rest(const BedRun& r) {
  CAPTURE(r.steps);
  CHECK(r.rise_over_d < 0.0);
  CHECK(r.vmax < 0.02);
  CHECK(r.umax < 0.02);
}

}  // namespace

TEST_CASE("stability: a bed at solid fraction 0.6 in water (alpha_f ~0.35, floor 0.2) stays finite and at rest") {
  for (const BedRun& r : run_bed(0.2, true, false)) {
    check_sane(r);
    check_rest(r);
    const auto& c = *r.sum.coupling;
    // The tent kernel smooths the bed's volume over a cell either side and the walls fold it back:
    // the smallest cell value is near 1 - 0.6 (measured 0.34 once the bed has compacted).
    CHECK(c.min_alpha > 0.3);
    CHECK(c.min_alpha < 0.45);
    CHECK(c.floored_steps == 0);
    CHECK(r.sum.fluid->unconverged_steps == 0);
  }
}

TEST_CASE("stability: a bed whose alpha_f is clamped at a raised floor (0.45) stays finite and at rest, the clamp counted") {
  // alpha_floor = 0.45 lies above the bed's alpha_f: the clamp acts in the bed's cells every step.
  for (const BedRun& r : run_bed(0.45, true, false)) {
    check_sane(r);
    check_rest(r);
    CHECK(r.sum.coupling->floored_steps > 0);
    CHECK(r.sum.coupling->max_floored_cells > 0);
    // Found by this suite: every clamped step used to end unconverged (all 40 outer iterations,
    // 50 of 50 steps): in this closed box the clamped alpha_f's time change does not sum to zero
    // over the cells (a clamped cell stops changing while its neighbours do), so the pressure
    // correction had no solution. Continuity now takes the unclamped alpha_f's time change
    // (measured: 0 unconverged steps of 50).
    CHECK(r.sum.fluid->unconverged_steps == 0);
  }
}

TEST_CASE("stability: a bed at solid fraction 0.6 with the solved pressure's buoyancy stays finite and at rest") {
  // The same bed with buoyancy = true (-grad p / rho_p of the solved pressure) and the default
  // implicit_pressure_drag. Measured: it compacts like the bed without buoyancy (mean height
  // -0.06, -0.12, -0.25 d after 10, 20, 50 steps; spheres <= 3.9e-3 m/s).
  for (const BedRun& r : run_bed(0.2, true, true)) {
    check_sane(r);
    check_rest(r);
    CHECK(r.sum.fluid->unconverged_steps == 0);
  }
}

TEST_CASE("stability: with the lagged pressure drag (implicit_pressure_drag = false) the dense bed is lifted") {
  // The mechanism the default removes (coupler.hpp): taken from grad p of t^n, the part of the
  // pressure force that balances the drag feeds back with gain phi / alpha_f ~ 1.5 here. Found by
  // this suite before the fix: mean height +0.26 d after 10 steps, +1.42 d after 20, spheres at
  // 0.06 m/s. Asserted: the lift (the bed rises instead of compacting) and the speed above the
  // resting bound, so this run shows that the lag, and nothing else, lifted the bed; and it stays
  // finite (the expanded bed is stable again, phi / alpha_f < 1).
  const std::vector<BedRun> runs = run_bed(0.2, true, true, false, {20});
  const BedRun& r = runs.front();
  check_sane(r);
  CHECK(r.rise_over_d > 0.5);
  CHECK(r.vmax > 0.02);
}

TEST_CASE("stability: the explicit drag reaction in a dense bed of small grains is refused with the limit named") {
  // (1 + m_p/m_f)(1 - exp(-dt/tau_p)) in the bed: m_p/m_f = phi rho_p / (alpha_f rho_f) ~ 4 and
  // dt/tau_p ~ 3, so ~4.9 > 2 (coupler.hpp, "Why semi-implicit"). Found by this suite: the run used
  // to blow the bed up silently (+1.49 d, spheres at 0.31 m/s after 20 steps). Now the first step
  // stops with the step, the cell, the value, the limit and the key to change.
  Scene s = scene_of(coupled_bed(0.2, false, false, 20));
  try {
    run_scene(s, RunOptions{});
    FAIL("the unstable explicit reaction ran to the end");
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    CAPTURE(m);
    CHECK(m.find("step 1 ") != std::string::npos);
    CHECK(m.find("explicit drag reaction is unstable") != std::string::npos);
    CHECK(m.find("> 2") != std::string::npos);
    CHECK(m.find("semi_implicit = true") != std::string::npos);
  }
}
