// Friction extremes: mu = 0 (no tangential impulse: no spin, energy of an elastic gas conserved
// exactly) and mu = 10 (every collision sticks: the criterion |Gct0| > (7/2) mu (1 + e) (n.G0) of
// the operator in kernels/collision/hard_sphere.hpp then needs a grazing angle below atan(1/52) =
// 1.1 degrees to slide).
// Checked on one oblique wall impact against the operator's closed form, on an elastic gas, and on
// beds settling under gravity.
#include <doctest/doctest.h>

#include <cmath>
#include <string>

#include "tests/stability/stability_support.hpp"

using namespace sluice;
using namespace sluice::stability;

TEST_CASE("stability: an oblique wall impact with mu_w = 0, 0.01 and 10: slide, slide, stick (closed form)") {
  // Sphere d = 1 mm at (1, -1, 0) m/s onto the floor, e_w = 0.5, no gravity, one step of 1 ms from
  // 0.5 mm above contact: hits at 0.5 ms. n = -y (towards the wall), n.G0 = 1 m/s, |Gct0| = 1 m/s.
  //  mu = 0:    u_x = 1, omega = 0 (no rotation stored at all).
  //  mu = 0.01: 1 > 3.5 * 0.01 * 1.5 -> slides: u_x = 1 - mu (1 + e) = 0.985,
  //             omega_z = -5/(2R) mu (1 + e) = -75 rad/s (the contact point's slip is reduced).
  //  mu = 10:   sticks: u_x = 1 - 2/7 = 5/7, omega_z = -(5/7)/R: the contact point rolls without slip.
  const std::string text = sphere_case({.t_end = "1.0e-3",
                                        .dt = "1.0e-3",
                                        .wall_e = "0.5",
                                        .wall_mu = "{MU}",
                                        .collisions = "",
                                        .position = "[0.002, 0.001, 0.005]",
                                        .velocity = "[1.0, -1.0, 0.0]"});
  const double r = 5e-4;
  for (const double mu : {0.0, 0.01, 10.0}) {
    CAPTURE(mu);
    Scene s = scene_of(fill(text, {{"MU", num(mu)}}));
    const RunSummary sum = run_scene(s, RunOptions{});
    REQUIRE(sum.wall_collisions == 1);
    REQUIRE(all_finite(s.particles));
    const double ux = s.particles.u[0][0], uy = s.particles.u[1][0];
    const double wz = s.particles.fields().omega ? s.particles.omega[2][0] : 0.0;
    MESSAGE("mu_w " << mu << ": u = (" << ux << ", " << uy << "), omega_z " << wz << " rad/s, contact slip "
                    << ux + r * wz << " m/s");
    CHECK(uy == doctest::Approx(0.5).epsilon(1e-15).scale(0));
    // Closed forms above; 1e-14 relative is a few roundings.
    if (mu == 0.0) {
      CHECK(!s.particles.fields().omega);
      CHECK(ux == 1.0);
    } else if (mu == 0.01) {
      CHECK(ux == doctest::Approx(0.985).epsilon(1e-14).scale(0));
      CHECK(wz == doctest::Approx(-2.5 / r * 0.01 * 1.5).epsilon(1e-14));
    } else {
      CHECK(ux == doctest::Approx(5.0 / 7.0).epsilon(1e-14).scale(0));
      CHECK(wz == doctest::Approx(-(5.0 / 7.0) / r).epsilon(1e-14));
      // Sticking: no slip at the contact point (ux + R omega_z, see the sign of n x t).
      CHECK(std::abs(ux + r * wz) < 1e-14);
    }
    // After the impact the sphere flies 0.5 ms at its new velocity: it is above the floor.
    CHECK(all_inside(s.particles, s.domain));
  }
}

namespace {

// A periodic gas of 300 spheres (d = 1 mm, phi 0.16), e = 1, speeds 1 m/s, no gravity.
std::string gas(double mu) {
  return gas_case(
      {.t_end = "2.0e-2", .dt = "1.0e-3", .edge = "0.01", .mu = num(mu), .count = "300", .speed = "1.0", .seed = "4"});
}

}  // namespace

TEST_CASE("stability: an elastic gas with mu = 0 conserves the energy, with mu = 10 it never gains any") {
  for (const double mu : {0.0, 10.0}) {
    CAPTURE(mu);
    Scene s = scene_of(gas(mu));
    const double e0 = kinetic_energy(s.particles, 2650.0);
    const Vec3d p0 = momentum(s.particles, 2650.0);
    const RunSummary sum = run_scene(s, RunOptions{});
    REQUIRE(all_finite(s.particles));
    CHECK(all_inside(s.particles, s.domain));
    const double e1 = kinetic_energy(s.particles, 2650.0);
    const double events = static_cast<double>(sum.pp_collisions);
    const double scale = mass_of(1e-3, 2650.0) * 300.0;
    const double dp = norm(momentum(s.particles, 2650.0) - p0) / scale;
    const double ov = max_overlap(s.particles, s.domain);
    MESSAGE("mu " << mu << ": pp " << events << ", energy " << e0 << " -> " << e1 << " (relative change "
                  << (e1 - e0) / e0 << "), momentum change " << dp << ", overlap " << ov);
    CHECK(events > 1000);
    // Round-off per event, added at worst linearly (as in test_inelastic_collapse.cpp).
    if (mu == 0.0) CHECK(std::abs(e1 - e0) / e0 < 1e-16 * events + 1e-15);
    // mu = 10: sticking collisions remove the tangential slip energy (translation + rotation
    // counted): the energy falls, never rises beyond round-off.
    else CHECK(e1 < e0);
    CHECK(dp < 1e-16 * events + 1e-15);
    CHECK(ov < 1e-9);
  }
}

TEST_CASE("stability: beds with mu = 0 and mu = 10 settle under gravity, rest and never overlap") {
  // The bed of test_inelastic_collapse.cpp (120 spheres, e = 0.5, TC model), with the friction of
  // particles and walls at the two extremes.
  const std::string text = bed_case({.wall_mu = "{MU}", .mu = "{MU}"});
  for (const double mu : {0.0, 10.0}) {
    CAPTURE(mu);
    Scene s = scene_of(fill(text, {{"MU", num(mu)}}));
    const RunSummary sum = run_scene(s, RunOptions{});
    REQUIRE(all_finite(s.particles));
    CHECK(all_inside(s.particles, s.domain));
    const double ov = max_overlap(s.particles, s.domain);
    double y_top = 0.0, u2 = 0.0;
    for (std::size_t i = 0; i < s.particles.size(); ++i) {
      y_top = std::max(y_top, s.particles.x[1][i]);
      u2 += norm2(s.particles.velocity(i));
    }
    const double vrms = std::sqrt(u2 / 120.0), g_half_step = 9.81 * 0.5 * 5e-4;
    MESSAGE("mu " << mu << ": pp " << sum.pp_collisions << " wall " << sum.wall_collisions << " (TC-elastic "
                  << sum.tc_elastic << "), overlap " << ov << ", highest centre " << y_top << " m, rms speed " << vrms
                  << " m/s (g dt/2 = " << g_half_step << "), max " << max_speed(s.particles));
    CHECK(ov < 1e-9);
    CHECK(sum.max_overlap < 1e-9);
    // Bed formed (as in test_inelastic_collapse.cpp: 3.4 mm of bed; frictionless spheres pack a
    // little denser, mu = 10 a little looser) and at rest to the jiggle of the TC-elastic bounces.
    CHECK(y_top < 0.0045);
    CHECK(vrms < 2.0 * g_half_step);
    CHECK(max_speed(s.particles) < 10.0 * g_half_step);
  }
}
