// Polydisperse particles: diameters spanning 10x (0.1 .. 1 mm; masses 1000x, Stokes response
// times 100x) in one scene.
//  * an elastic periodic gas: energy and momentum conserved per event, no overlap (the engine's
//    cell list is sized by d_max, its round-off floor by d_min);
//  * a bed settling under gravity (e = 0.5, mu = 0.4, TC model): rests, no overlap, inside;
//  * dilute grains of 40 .. 400 um settling in a closed, solved water column (two-way): each at
//    its own Di Felice terminal slip, with dt / tau_p from 0.04 (largest) to 4 (smallest).
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "kernels/drag/di_felice.hpp"
#include "tests/stability/stability_support.hpp"

using namespace sluice;
using namespace sluice::stability;

TEST_CASE("stability: an elastic gas with diameters spanning 10x conserves energy and momentum, never overlaps") {
  // 400 spheres, d uniform in [0.1, 1] mm, in a periodic 6 mm box: phi = 0.27 (E[d^3] = 0.278 mm^3).
  const std::string text = gas_case({.t_end = "5.0e-3",
                                     .dt = "1.0e-3",
                                     .edge = "0.006",
                                     .count = "400",
                                     .diameter = "[1.0e-4, 1.0e-3]",
                                     .speed = "1.0",
                                     .seed = "8"});
  Scene s = scene_of(text);
  double dmin = 1.0, dmax = 0.0, pscale = 0.0;
  for (double d : s.particles.d) {
    dmin = std::min(dmin, d);
    dmax = std::max(dmax, d);
    pscale += mass_of(d, 2650.0);
  }
  const double e0 = kinetic_energy(s.particles, 2650.0);
  const Vec3d p0 = momentum(s.particles, 2650.0);
  const RunSummary sum = run_scene(s, RunOptions{});
  REQUIRE(all_finite(s.particles));
  CHECK(all_inside(s.particles, s.domain));
  const double e1 = kinetic_energy(s.particles, 2650.0);
  const double events = static_cast<double>(sum.pp_collisions);
  const double dp = norm(momentum(s.particles, 2650.0) - p0) / pscale;  // per unit speed
  const double ov = max_overlap(s.particles, s.domain);
  MESSAGE("d " << dmin << " .. " << dmax << " m, pp " << events << ", relative energy change " << (e1 - e0) / e0
               << ", momentum change " << dp << " (of total mass x 1 m/s), overlap " << ov);
  CHECK(dmax / dmin > 8.0);
  CHECK(events > 1000);
  // Round-off per event (unequal masses: the exchange m_2/M, m_1/M rounds once more each).
  CHECK(std::abs(e1 - e0) / e0 < 1e-16 * events + 1e-15);
  CHECK(dp < 1e-16 * events + 1e-15);
  CHECK(ov < 1e-9);
}

TEST_CASE("stability: a bed with diameters spanning 10x settles under gravity, rests and never overlaps") {
  // 0.2 s: dropped from up to 8 mm (0.04 s of fall), the heavy spheres bounce at e = 0.5 for a few
  // hundredths of a second more and the pile then rearranges. At 0.1 s (this test's run until
  // 2026-12-15) it is still settling: over seeds 3-9 at t = 0.095, 0.1 and 0.105 s the most
  // energetic sphere, a heavy one (d 0.7-0.95 mm) in most runs, carried 4 to 172 e_ref, a quantity
  // that valid round-off changes of the engine moved across the bound below. At 0.2 s: at most
  // 12 e_ref for seeds 3-9 and 26 for seeds 10-40 (5 of which stopped at the event cap until the
  // sliding-contact rule of contact_time.hpp; test_resting_contacts.cpp).
  const std::string text = bed_case({.t_end = "0.2", .count = "300", .diameter = "[1.0e-4, 1.0e-3]", .seed = "5"});
  Scene s = scene_of(text);
  const RunSummary sum = run_scene(s, RunOptions{});
  REQUIRE(all_finite(s.particles));
  CHECK(all_inside(s.particles, s.domain));
  const double ov = max_overlap(s.particles, s.domain);
  // Rest measured by energy: a light sphere in the pores of heavy ones takes the same jiggle
  // energy as its neighbours (equipartition of the TC-elastic bounces), so its speed is
  // sqrt(m_max / m) times theirs, up to 30 times for 10x in diameter. The yardstick is the energy
  // of the largest sphere at g dt/2: e_ref = m(d_max) (g dt/2)^2 / 2.
  const double g_half_step = 9.81 * 0.5 * 5e-4;
  double y_top = 0.0, d_max = 0.0;
  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    y_top = std::max(y_top, s.particles.x[1][i]);
    d_max = std::max(d_max, s.particles.d[i]);
  }
  const double e_ref = 0.5 * mass_of(d_max, 2650.0) * g_half_step * g_half_step;
  double e_max = 0.0, e_sum = 0.0;
  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    const double e = 0.5 * mass_of(s.particles.d[i], 2650.0) * norm2(s.particles.velocity(i));
    e_max = std::max(e_max, e);
    e_sum += e;
  }
  const double e_mean = e_sum / static_cast<double>(s.particles.size());
  MESSAGE("pp " << sum.pp_collisions << " wall " << sum.wall_collisions << " (TC-elastic " << sum.tc_elastic
                << "), overlap " << ov << ", highest centre " << y_top << " m, max speed " << max_speed(s.particles)
                << " m/s (g dt/2 = " << g_half_step << "), kinetic energy per sphere: mean " << e_mean / e_ref
                << " e_ref, max " << e_max / e_ref << " e_ref");
  CHECK(ov < 1e-9);
  CHECK(sum.max_overlap < 1e-9);
  // 300 spheres of mean volume 0.145 mm^3 at a packing ~0.55 fill ~2.2 mm of the box's 8 mm.
  CHECK(y_top < 0.004);
  // At rest (the monodisperse beds of test_inelastic_collapse.cpp: rms speed ~1.3 g dt/2, i.e.
  // mean energy ~1.7 e_ref, max ~6 g dt/2 = 36 e_ref). A sphere still falling would carry
  // ~(1 m/s / 2.5e-3 m/s)^2 = 1.6e5 e_ref at d_max. Bounds: mean < 5 e_ref, max < 100 e_ref.
  CHECK(e_mean < 5.0 * e_ref);
  CHECK(e_max < 100.0 * e_ref);
}

TEST_CASE("stability: grains of 40 .. 400 um settle in a solved column, each at its own terminal slip") {
  // Closed 2D column of water, 10 x 30 mm, 1 mm cells; 20 grains, d uniform in [40, 400] um, in the
  // upper part, no collisions (dilute), two-way. dt = 1e-3 s; tau_p = 0.23 ms .. 23 ms.
  const std::string text = R"(
format = 1
[run]
t_end = 0.12
dt = 1.0e-3
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.03, 4.0e-4]
planar = true
[gravity]
acceleration = [0.0, -9.81, 0.0]
[fluid]
density = 1000.0
viscosity = 1.0e-3
[fluid.solver]
max_outer = 30
outer_tol = 1e-7
[fluid.grid.x]
n = 10
[fluid.grid.y]
n = 30
[fluid.momentum_solver]
tol = 1e-10
[fluid.pressure_solver]
tol = 1e-10
[particles]
density = 2650.0
drag = "di_felice"
[coupling]
mode = "two_way"
[[particles.init]]
kind = "random"
count = 20
diameter = [4.0e-5, 4.0e-4]
lo = [0.0, 0.024, 0.0]
seed = 2
)";
  Scene s = scene_of(text);
  const RunSummary sum = run_scene(s, RunOptions{});
  REQUIRE(all_finite(s.particles));
  CHECK(all_inside(s.particles, s.domain));
  double worst = 0.0, dmin = 1.0, dmax = 0.0;
  for (std::size_t i = 0; i < s.particles.size(); ++i) {
    const double d = s.particles.d[i];
    dmin = std::min(dmin, d);
    dmax = std::max(dmax, d);
    const double slip = s.particles.u[1][i] - s.particles.u_f[1][i];
    const double alpha = s.particles.alpha_f[i];
    const double weight = mass_of(d, 2650.0) * 9.81 * (1.0 - 1000.0 / 2650.0);
    double lo = 0.0, hi = 1.0;  // the kernel's own force balance, by bisection
    for (int it = 0; it < 200; ++it) {
      const double v = 0.5 * (lo + hi);
      (drag::DiFelice{}.beta(v, alpha, 1000.0, 1e-3, d) * v < weight ? lo : hi) = v;
    }
    const double v_t = 0.5 * (lo + hi);
    worst = std::max(worst, std::abs(-slip - v_t) / v_t);
  }
  MESSAGE("d " << dmin << " .. " << dmax << " m: worst |slip - v_t| / v_t " << worst << ", exchange mismatch "
               << sum.coupling->max_exchange_mismatch);
  CHECK(dmax / dmin > 5.0);
  // 0.12 s is five response times of the largest grain (23 ms; e^-5 of its transient is left,
  // but the Di Felice drag at Re_p ~ 20 relaxes ~3 times faster than Stokes: e^-15) and
  // hundreds of the smallest. As in tests/physics/test_coupled_settling.cpp the remaining error
  // is the slow fluid evolution and the solved buoyancy (0.2 .. 0.5 % there); 2 % bounds it here.
  CHECK(worst < 0.02);
  CHECK(sum.coupling->max_exchange_mismatch < 1e-12);
}
