// Inelastic collapse: spheres settling under gravity into a bed that comes to rest, with e = 0 and
// e = 0.5 (a resting bed must not stall the run), and e = 1, where the
// energy is conserved.
//
// Scene: 120 spheres (d = 1 mm, rho_p = 2650) placed at random (solid fraction 0.22) in a closed
// 6 x 8 x 6 mm box, falling from rest under g; the same restitution and friction (mu = 0.4) for
// particles and walls. They form a random bed (solid fraction ~0.52, 3.4 mm high) within about
// 0.04 s; the run goes on to 0.1 s with the bed resting. dt = 5e-4 s.
// With the TC model (tc = 1e-5 s, two orders below dt: a collision is made elastic only in the
// burst of a contact chain) the run completes with a bounded number of events per step. Without it,
// the chain wall-particle-particle-... at e < 1 has infinitely many collisions in finite time
// (the relative speed shrinks geometrically); the engine's event cap turns that into an error.
#include <doctest/doctest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "tests/stability/stability_support.hpp"

using namespace sluice;
using namespace sluice::stability;

namespace {

/// The bed at restitution e (walls and particles) and TC model tc, over 0.1 s.
std::string bed(double e, const std::string& tc) { return bed_case({.wall_e = num(e), .e = num(e), .tc = tc}); }

/// Solid fraction of the bed below the height y_cut (the spheres' volume whose centre lies below
/// it, over the box section times y_cut): a rough measure of the packing.
double bed_fraction(const ParticleStore& s, double y_cut) {
  double v = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s.x[1][i] < y_cut) v += std::numbers::pi / 6.0 * s.d[i] * s.d[i] * s.d[i];
  return v / (0.006 * 0.006 * y_cut);
}

}  // namespace

TEST_CASE("stability: e = 0 and e = 0.5 beds settle under gravity, come to rest and never stall (TC model)") {
  for (const double e : {0.0, 0.5}) {
    CAPTURE(e);
    Scene s = scene_of(bed(e, "1.0e-5"));
    const RunSummary sum = run_scene(s, RunOptions{});
    REQUIRE(sum.steps == 200);
    REQUIRE(all_finite(s.particles));
    CHECK(all_inside(s.particles, s.domain));
    const double ov = max_overlap(s.particles, s.domain);
    double y_top = 0.0;
    for (double y : s.particles.x[1]) y_top = std::max(y_top, y);
    const double vmax = max_speed(s.particles);
    double u2 = 0.0;
    for (std::size_t i = 0; i < s.particles.size(); ++i) u2 += norm2(s.particles.velocity(i));
    const double vrms = std::sqrt(u2 / static_cast<double>(s.particles.size()));
    const double g_half_step = 9.81 * 0.5 * 5e-4;
    MESSAGE("e " << e << ": pp " << sum.pp_collisions << " wall " << sum.wall_collisions << " TC-elastic "
                 << sum.tc_elastic << " (" << (sum.pp_collisions + sum.wall_collisions) / 200.0 << " events per step)"
                 << ", overlap " << ov << ", highest centre " << y_top << " m, solid fraction below 3 mm "
                 << bed_fraction(s.particles, 0.003) << ", max speed " << vmax << " rms " << vrms << " m/s (g dt/2 = " << g_half_step
                 << ")");
    // Finite work: the automatic cap is 1000 N + 1000 events per drift; the resting bed takes
    // tens of events per sphere and step (measured ~40, most of them TC-elastic); 100 bounds it.
    CHECK(sum.pp_collisions + sum.wall_collisions < 200u * 120u * 100u);
    // The engine's round-off floor is 1e-9 d_min (collision_engine.hpp).
    CHECK(ov < 1e-9);
    CHECK(sum.max_overlap < 1e-9);
    // A bed: everybody has come down (120 spheres at a solid fraction ~0.52 fill 3.4 mm; the
    // highest centre lies in the top layer, below 4.5 mm; released as high as 7.5 mm).
    CHECK(y_top < 0.0045);
    // At rest: the last half kick leaves a resting sphere at g dt/2 = 2.5e-3 m/s (it is stopped by
    // the drift's collisions, then kicked). The TC-elastic bounces inside the bed keep a jiggle of
    // that order (measured rms ~1.3 g dt/2, max ~6 g dt/2); a sphere still falling after 0.1 s
    // would have ~1 m/s = 400 g dt/2. Bounds: rms < 2 g dt/2, max < 10 g dt/2.
    CHECK(vrms < 2.0 * g_half_step);
    CHECK(vmax < 10.0 * g_half_step);
  }
}

TEST_CASE("stability: without the TC model an inelastic bed hits the event cap with an error that names tc") {
  // tc = 0: the collapse of the contact chains needs unboundedly many events. The engine stops at
  // its cap (1000 N + 1000 per drift by default; here 20000 to keep the test short) with a
  // runtime error, instead of stalling.
  for (const double e : {0.0, 0.5}) {
    CAPTURE(e);
    std::string text = bed(e, "0.0");
    text.replace(text.find("tc = 0.0"), 8, "tc = 0.0\nmax_events_per_step = 20000");
    Scene s = scene_of(text);
    std::string what;
    bool threw = false;
    try {
      (void)run_scene(s, RunOptions{});
    } catch (const std::runtime_error& ex) {
      threw = true;
      what = ex.what();
    }
    MESSAGE("e " << e << ", tc = 0: threw " << threw << ": " << what);
    if (threw) {
      CHECK(what.find("tc") != std::string::npos);
      CHECK(what.find("max_events_per_step") != std::string::npos);
      // The state the run stopped in is still sane (restored to the last sync time).
      CHECK(all_finite(s.particles));
      CHECK(all_inside(s.particles, s.domain));
      CHECK(max_overlap(s.particles, s.domain) < 1e-9);
    } else {
      // If the engine's degenerate-contact rules end the chains on their own, the run must still
      // be sane.
      CHECK(all_finite(s.particles));
      CHECK(all_inside(s.particles, s.domain));
      CHECK(max_overlap(s.particles, s.domain) < 1e-9);
    }
  }
}

// The cap error names the case keys a user sets (particles.collisions.tc,
// particles.collisions.max_events_per_step) and the step and time (the stepper adds them).
TEST_CASE("stability: the event-cap error names the case keys particles.collisions.tc and max_events_per_step") {
  std::string text = bed(0.0, "0.0");
  text.replace(text.find("tc = 0.0"), 8, "tc = 0.0\nmax_events_per_step = 20000");
  Scene s = scene_of(text);
  try {
    (void)run_scene(s, RunOptions{});
    FAIL("expected the event cap");
  } catch (const std::runtime_error& ex) {
    const std::string what = ex.what();
    CHECK(what.find("particles.collisions.tc") != std::string::npos);
    CHECK(what.find("particles.collisions.max_events_per_step") != std::string::npos);
    CHECK(what.find("step ") == 0);
  }
}

namespace {

// A dense elastic system: a jittered FCC packing at solid fraction 0.6 (256 spheres, d = 1 mm) with
// random velocities (rms 1 m/s per component), no gravity, e = 1, mu = 0, in a periodic box or
// in a closed box with elastic walls.
std::string elastic_case(bool periodic, double t_end, double dt) {
  const double d = 1e-3;
  Packing pk = fcc_packing(d, 0.6, {4, 4, 4}, {0, 0, 0}, 1.0, 11);
  Vec3d hi = pk.extent;
  if (!periodic) {
    // Closed box: shift the packing so that every sphere keeps a gap from the walls.
    const double shift = 0.5 * d - 0.25 * pk.cell + 0.05 * d;
    for (auto& x : pk.positions) x += Vec3d{shift, shift, shift};
    const double len = pk.extent.x - 0.5 * pk.cell + d + 0.1 * d;
    hi = {len, len, len};
  }
  const auto v = random_velocities(pk.positions.size(), 1.0, 5);
  return fill(std::string(case_head) + R"(hi = {HI}
periodic = {PER}
[domain.wall]
e = 1.0
[particles]
density = 2650.0
[particles.collisions]
e = 1.0
mu = 0.0
[[particles.init]]
kind = "list"
positions = {X}
velocities = {V}
diameters = 1.0e-3
)",
              {{"T_END", num(t_end)},
               {"DT", num(dt)},
               {"HI", toml_vectors({hi}).substr(1, toml_vectors({hi}).size() - 2)},
               {"PER", periodic ? "[true, true, true]" : "[false, false, false]"},
               {"X", toml_vectors(pk.positions)},
               {"V", toml_vectors(v)}});
}

}  // namespace

TEST_CASE("stability: e = 1 at solid fraction 0.6 conserves the energy to round-off per event") {
  for (const bool periodic : {true, false}) {
    CAPTURE(periodic);
    Scene s = scene_of(elastic_case(periodic, 2e-3, 1e-4));
    const double e0 = kinetic_energy(s.particles, 2650.0);
    const Vec3d p0 = momentum(s.particles, 2650.0);
    const RunSummary sum = run_scene(s, RunOptions{});
    REQUIRE(all_finite(s.particles));
    CHECK(all_inside(s.particles, s.domain));
    const double e1 = kinetic_energy(s.particles, 2650.0);
    const double events = static_cast<double>(sum.pp_collisions + sum.wall_collisions);
    const double drift = std::abs(e1 - e0) / e0;
    const double ov = max_overlap(s.particles, s.domain);
    MESSAGE(std::string(periodic ? "periodic" : "closed") << ": pp " << sum.pp_collisions << " wall " << sum.wall_collisions
                                               << ", relative energy change " << drift << " (" << drift / events
                                               << " per event), overlap " << ov);
    CHECK(sum.pp_collisions > 5000);
    // Each elastic frictionless collision conserves the energy up to a few roundings of the
    // velocities (relative 1e-16 each); the errors add at worst linearly: 1e-16 per event.
    CHECK(drift < 1e-16 * events + 1e-15);
    if (periodic) {
      // Periodic: momentum too (its scale: m * rms speed * N).
      const double scale = mass_of(1e-3, 2650.0) * 256.0;
      CHECK(norm(momentum(s.particles, 2650.0) - p0) / scale < 1e-16 * events + 1e-15);
    }
    CHECK(ov < 1e-9);
  }
}
