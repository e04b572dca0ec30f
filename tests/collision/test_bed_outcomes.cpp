// Beds of spheres with enduring contacts (CollisionParams::contact_speed): what a poured bed, a
// bed on a tilted floor and a heap come to. Each step is a kick of the whole gravity impulse
// g dt followed by one drift (as the stepper's two half-kicks add up between two drifts); no fluid.
#include <doctest/doctest.h>

#include <cmath>
#include <iomanip>
#include <numbers>

#include "solver/particles/collision_engine.hpp"
#include "solver/particles/domain.hpp"
#include "solver/particles/particle_store.hpp"
#include "tests/support/granular_beds.hpp"

using namespace sluice;

namespace {

constexpr double kD = 1e-3;      // diameter [m]
constexpr double kRho = 2650.0;  // [kg/m^3]
constexpr double kG = 9.81;      // [m/s^2]
constexpr double kDt = 1e-3;     // [s]
constexpr double kVc = 0.05;     // contact_speed [m/s]
constexpr double kTol = 1e-3;    // contact_tolerance (of kVc)

CollisionParams bed_params(double mu) {
  CollisionParams cp{{0.5, mu}};
  cp.rho_p = kRho;
  cp.tc = 1e-5;
  cp.contact_speed = kVc;
  cp.contact_tolerance = kTol;
  return cp;
}

double weight(const ParticleStore& s) {
  double w = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) w += kRho * std::numbers::pi / 6.0 * std::pow(s.d[i], 3) * kG;
  return w;
}

struct Outcome {
  Vec3d wall_force{};          // force of the planes on the grains (normal and friction), over the last window [N]
  double max_overlap = 0.0;    // largest relative overlap of the run
  std::size_t late_impacts = 0;
  double vmax = 0.0;           // fastest grain at the end [m/s]
};

/// Runs `steps` steps under gravity g; the wall force is averaged over the last `window` steps.
Outcome settle(CollisionEngine& e, ParticleStore& s, const Vec3d& g, int steps, int window) {
  Outcome o;
  for (int k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i < s.size(); ++i) s.set_velocity(i, s.velocity(i) + g * kDt);
    const DriftStats st = e.drift(s, k * kDt, kDt);
    o.max_overlap = std::max(o.max_overlap, st.max_overlap);
    if (k >= steps - window) {
      // The planes push on the grains along their normals (into the domain), and rub on them.
      for (std::size_t w = 0; w < e.planes().size(); ++w)
        o.wall_force += (1.0 / (window * kDt)) * (e.wall_impulse()[w] * e.planes()[w].normal + e.wall_friction_impulse()[w]);
      o.late_impacts += st.pp_collisions + st.wall_collisions;
    }
  }
  for (std::size_t i = 0; i < s.size(); ++i) o.vmax = std::max(o.vmax, norm(s.velocity(i)));
  return o;
}

}  // namespace

TEST_CASE("beds: a poured bed of equal spheres packs at a random packing fraction and rests") {
  // 1000 spheres of 1 mm rained from a disordered sparse lattice (6 x 6 per layer, pitch 1.6 mm)
  // into a box periodic in x and z (9.6 mm) with a floor, about 10 diameters deep at rest;
  // e = 0.5, mu = 0.4; 0.6 s of 1 ms steps.
  Domain dom;
  dom.lo = {0.0, 0.0, 0.0};
  dom.hi = {6 * 1.6 * kD, 0.05, 6 * 1.6 * kD};
  dom.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::periodic};
  dom.wall = {0.5, 0.4};
  ParticleStore s(FieldSet{true, false});
  test::add_rain(s, 1000, kD, 6, 6, 2.0 * kD, 7);
  CollisionEngine e(dom, bed_params(0.4));
  const Outcome o = settle(e, s, {0.0, -kG, 0.0}, 600, 200);
  double ymax = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) ymax = std::max(ymax, s.position(i).y);
  // The bulk: three diameters clear of the floor's layering and of the rough surface.
  const double area = dom.length(0) * dom.length(2);
  const double phi = test::slab_solid_fraction(s, 3.0 * kD, ymax - 3.0 * kD, area);
  MESSAGE("solid fraction " << std::setprecision(4) << phi << " in 3 d < y < " << (ymax - 3.0 * kD) / kD
                            << " d; floor force / weight " << std::setprecision(8) << o.wall_force.y / weight(s)
                            << ", fastest " << o.vmax << " m/s");
  // Random packings of equal spheres lie between random loose packing, 0.55 (G. Y. Onoda and
  // E. G. Liniger, Phys. Rev. Lett. 64 (1990) 2727: 0.555 in the limit of zero effective gravity),
  // and random close packing, 0.64 (G. D. Scott and D. M. Kilgour, J. Phys. D 2 (1969) 863:
  // 0.6366); frictional spheres poured under gravity pack in between (C. Song, P. Wang and
  // H. A. Makse, Nature 453 (2008) 629: 0.536-0.634 with friction).
  CHECK(phi > 0.55);
  CHECK(phi < 0.64);
  // Rest: the floor carries the weight (1 %, the bound), no impacts, the grains at rest
  // to a few of the solve's tolerance tol_v = 5e-5 m/s, no overlap beyond the engine's round-off.
  CHECK(std::abs(o.wall_force.y / weight(s) - 1.0) < 0.01);
  CHECK(o.late_impacts == 0);
  CHECK(o.vmax < 4.0 * kTol * kVc);
  CHECK(o.max_overlap < 1e-9);
}

TEST_CASE("beds: a bed on a tilted floor flows down to the end wall and rests there, the walls carry its weight") {
  // 600 spheres of 1 mm rained (6 x 6 per layer) onto the floor of a box closed in x and y,
  // periodic in z (9.6 mm), with gravity tilted by 30 degrees towards the wall x = lo. Spheres
  // without rolling resistance roll down a flat floor at any tilt (5/7 g sin(theta) for a lone
  // one), so the bed does not rest where it landed: it gathers against the end wall and comes to
  // rest there. e = 0.5, mu = 0.4; 1 s of 1 ms steps.
  const double th = 30.0 * std::numbers::pi / 180.0;
  const Vec3d g{-kG * std::sin(th), -kG * std::cos(th), 0.0};
  Domain dom;
  dom.lo = {0.0, 0.0, 0.0};
  dom.hi = {6 * 1.6 * kD, 0.03, 6 * 1.6 * kD};
  dom.axis = {AxisKind::walls, AxisKind::walls, AxisKind::periodic};
  dom.wall = {0.5, 0.4};
  ParticleStore s(FieldSet{true, false});
  test::add_rain(s, 600, kD, 6, 6, 2.0 * kD, 11);
  auto mean_x = [&] {
    double m = 0.0;
    for (std::size_t i = 0; i < s.size(); ++i) m += s.position(i).x;
    return m / static_cast<double>(s.size());
  };
  const double x0 = mean_x();
  CollisionEngine e(dom, bed_params(0.4));
  const Outcome o = settle(e, s, g, 1000, 200);
  const double w = weight(s);
  MESSAGE("centre moved by " << (mean_x() - x0) / kD << " d; wall force / weight (" << o.wall_force.x / w << ", "
                             << o.wall_force.y / w << "), fastest " << o.vmax << " m/s");
  // The bed went down the slope: its centre moved towards x = lo (by about a diameter: a bed six
  // layers deep over the whole floor tilts its surface to the end wall).
  CHECK(mean_x() - x0 < -0.5 * kD);
  // At rest, the floor and the end wall together carry the tilted weight -M g, by their normal
  // and their friction impulses: both components to 1 % of the weight (the bound).
  CHECK(std::abs(o.wall_force.x / w - std::sin(th)) < 0.01);
  CHECK(std::abs(o.wall_force.y / w - std::cos(th)) < 0.01);
  CHECK(o.late_impacts == 0);
  CHECK(o.vmax < 4.0 * kTol * kVc);
  CHECK(o.max_overlap < 1e-9);
}
