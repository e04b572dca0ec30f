// Enduring contacts (CollisionParams::contact_speed, solver/particles/enduring_contacts.cpp):
// resting, rolling and sliding spheres against closed forms. Each step is a kick of the whole
// gravity impulse g dt followed by one drift, as the stepper's two half-kicks add up between two
// drifts. The analytic references hold exactly for this time stepping (the contact solve removes
// the normal approach the kick made and applies the friction impulse of the step), so the
// tolerances are round-off ones unless a comment says otherwise.
#include <doctest/doctest.h>

#include <omp.h>

#include <cmath>
#include <iomanip>
#include <numbers>
#include <utility>

#include "solver/particles/collision_engine.hpp"
#include "solver/particles/domain.hpp"
#include "solver/particles/particle_store.hpp"

using namespace sluice;

namespace {

constexpr double kD = 1e-3;      // diameter [m]
constexpr double kRho = 2650.0;  // [kg/m^3]
constexpr double kG = 9.81;      // [m/s^2]
constexpr double kDt = 1e-4;     // [s]

/// The gap at which a resting contact settles: the solve keeps a separation margin tol_v =
/// contact_tolerance * contact_speed, and a contact with gap g may close g / 2 per step, so it
/// rests where g / (2 dt) = tol_v.
constexpr double kRestGap = 2.0 * 1e-6 * 0.05 * kDt;

double mass() { return kRho * std::numbers::pi / 6.0 * kD * kD * kD; }

Domain box(double mu_wall) {
  Domain d;
  d.lo = {0.0, 0.0, 0.0};
  d.hi = {0.02, 0.02, 0.02};
  d.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::periodic};
  d.wall = {0.5, mu_wall};
  return d;
}

CollisionParams contact_params(double mu) {
  CollisionParams cp{{0.5, mu}};
  cp.rho_p = kRho;
  cp.contact_speed = 0.05;
  cp.contact_tolerance = 1e-6;
  return cp;
}

/// Index of the floor y = lo in the engine's planes.
std::size_t floor_plane(const CollisionEngine& e) {
  const auto& pl = e.planes();
  for (std::size_t w = 0; w < pl.size(); ++w)
    if (pl[w].normal.y > 0.5) return w;
  FAIL("no floor plane");
  return 0;
}

/// Relative difference |a - b| / |b| (doctest's approximate comparison adds an absolute scale of
/// 1, far above these quantities' magnitudes).
double rel(double a, double b) { return std::abs(a - b) / std::abs(b); }

/// One step: the kick g dt on every particle, then the drift.
DriftStats step(CollisionEngine& e, ParticleStore& s, const Vec3d& g, double t) {
  for (std::size_t i = 0; i < s.size(); ++i) s.set_velocity(i, s.velocity(i) + g * kDt);
  return e.drift(s, t, kDt);
}

}  // namespace

TEST_CASE("enduring contacts: a sphere resting on the floor stays put and the floor carries its weight") {
  ParticleStore s(FieldSet{true, false});
  s.push_back(0, Vec3d{0.01, 0.5 * kD, 0.01}, Vec3d{}, kD, Vec3d{});
  CollisionEngine e(box(0.4), contact_params(0.4));
  const std::size_t fl = floor_plane(e);
  for (int k = 0; k < 200; ++k) {
    const DriftStats st = step(e, s, {0.0, -kG, 0.0}, k * kDt);
    CHECK(st.pp_collisions + st.wall_collisions + st.contact_events == 0);   // no event at all
    CHECK(st.wall_contacts == 1);
    // The floor's impulse per step is the step's weight impulse m g dt, once the separation
    // margin has opened the resting gap (the excess m tol_v halves every step: 5e-5 of the weight
    // at first, round-off after 50 steps).
    if (k >= 50) CHECK(rel(e.wall_impulse()[fl] / kDt, mass() * kG) < 1e-9);
  }
  // It has not moved but for the resting gap (1e-11 m; twice that covers the sweeps' tolerance)
  // and is at rest after the drift.
  CHECK(s.position(0).y >= 0.5 * kD);
  CHECK(s.position(0).y - 0.5 * kD < 2.0 * kRestGap);
  CHECK(norm(s.velocity(0)) < 1e-9);
}

TEST_CASE("enduring contacts: a column of five spheres on the floor, the floor carries all five") {
  ParticleStore s(FieldSet{true, false});
  for (int k = 0; k < 5; ++k) s.push_back(k, Vec3d{0.01, (0.5 + k) * kD, 0.01}, Vec3d{}, kD, Vec3d{});
  CollisionEngine e(box(0.4), contact_params(0.4));
  const std::size_t fl = floor_plane(e);
  DriftStats st;
  for (int k = 0; k < 300; ++k) st = step(e, s, {0.0, -kG, 0.0}, k * kDt);
  CHECK(st.contacts == 4);
  CHECK(st.pp_collisions + st.wall_collisions + st.contact_events == 0);
  // Gauss-Seidel down a column converges geometrically; with the warm start and tolerance 1e-6
  // of contact_speed (5e-8 m/s against the kick's g dt = 1e-3 m/s) the floor force is exact to 1e-4.
  CHECK(rel(e.wall_impulse()[fl] / kDt, 5.0 * mass() * kG) < 1e-4);
  for (int k = 0; k < 5; ++k) {
    CHECK(s.position(k).y >= (0.5 + k) * kD);
    CHECK(s.position(k).y - (0.5 + k) * kD < 2.0 * (k + 1) * kRestGap);
    CHECK(norm(s.velocity(k)) < 1e-6);
  }
}

TEST_CASE("enduring contacts: a sphere rolls down an incline at 5/7 g sin(theta) without slipping") {
  // Rolling needs tan(theta) <= 7/2 mu: theta = 20 deg, mu = 0.4 (limit 54.5 deg).
  const double th = 20.0 * std::numbers::pi / 180.0;
  const Vec3d g{kG * std::sin(th), -kG * std::cos(th), 0.0};   // the floor tilted by theta
  ParticleStore s(FieldSet{true, false});
  s.push_back(0, Vec3d{0.01, 0.5 * kD, 0.01}, Vec3d{}, kD, Vec3d{});
  CollisionEngine e(box(0.4), contact_params(0.4));
  const int steps = 300;
  for (int k = 0; k < steps; ++k) step(e, s, g, k * kDt);
  const double t = steps * kDt;
  const double v = 5.0 / 7.0 * kG * std::sin(th) * t;
  CHECK(rel(s.velocity(0).x, v) < 1e-9);
  CHECK(std::abs(s.velocity(0).y) < 1e-9);
  // No slip: the contact point is at rest, u_x + omega_z r = 0 (omega_z < 0 rolling towards +x).
  CHECK(std::abs(s.velocity(0).x + s.angular(0).z * 0.5 * kD) < 1e-9 * v);
  CHECK(std::abs(s.position(0).y - 0.5 * kD) < 2.0 * kRestGap);
}

TEST_CASE("enduring contacts: a sphere slides down a steep incline at g (sin - mu cos) and spins up") {
  // tan(theta) > 7/2 mu: theta = 40 deg, mu = 0.1 (rolling would need mu >= 0.24).
  const double th = 40.0 * std::numbers::pi / 180.0, mu = 0.1;
  const Vec3d g{kG * std::sin(th), -kG * std::cos(th), 0.0};
  ParticleStore s(FieldSet{true, false});
  s.push_back(0, Vec3d{0.01, 0.5 * kD, 0.01}, Vec3d{}, kD, Vec3d{});
  CollisionEngine e(box(mu), contact_params(mu));
  const int steps = 300;
  for (int k = 0; k < steps; ++k) step(e, s, g, k * kDt);
  const double t = steps * kDt;
  // Friction mu N with N = m g cos: a = g (sin - mu cos); its torque r mu N spins the sphere up,
  // alpha = r mu N / I = (5/2) mu g cos / r.
  CHECK(rel(s.velocity(0).x, kG * (std::sin(th) - mu * std::cos(th)) * t) < 1e-9);
  CHECK(rel(-s.angular(0).z, 2.5 * mu * kG * std::cos(th) / (0.5 * kD) * t) < 1e-9);
  CHECK(std::abs(s.velocity(0).y) < 1e-9);
}

TEST_CASE("enduring contacts: an impact faster than contact_speed is an event, a slower landing is not") {
  ParticleStore s(FieldSet{true, false});
  // 0: lands on the floor at 0.2 m/s (an impact: it bounces, e = 0.5); 1: at 0.02 m/s (stops).
  s.push_back(0, Vec3d{0.005, 0.5 * kD + 0.5e-5, 0.01}, Vec3d{0.0, -0.2, 0.0}, kD, Vec3d{});
  s.push_back(1, Vec3d{0.015, 0.5 * kD + 0.5e-6, 0.01}, Vec3d{0.0, -0.02, 0.0}, kD, Vec3d{});
  CollisionEngine e(box(0.4), contact_params(0.4));
  const DriftStats st = e.drift(s, 0.0, kDt);
  CHECK(st.wall_collisions == 1);
  CHECK(rel(s.velocity(0).y, 0.1) < 1e-12);
  // The slow one was in the network at the drift's start (gap 5e-7 m < contact_speed dt = 5e-6 m):
  // it closes half its gap in the step and keeps no velocity towards the floor.
  CHECK(st.contact_events == 0);
  CHECK(s.velocity(1).y > -0.5 * 0.5e-6 / kDt - 1e-12);
  CHECK(s.position(1).y > 0.5 * kD);
}

TEST_CASE("enduring contacts: a settling bed gives the same bits on 1 and 2 threads") {
  // 600 spheres rained onto the floor, the parallel paths of the engine forced on
  // (parallel_min_particles = 0): the contact solve is serial and ordered, the events are the
  // engine's, so every position, velocity and spin must agree bitwise.
  auto run = [](int threads) {
    ParticleStore s(FieldSet{true, false});
    std::uint64_t id = 0;
    for (int iz = 0; iz < 10; ++iz)
      for (int iy = 0; iy < 6; ++iy)
        for (int ix = 0; ix < 10; ++ix) {
          const double jitter = 0.05 * kD * (((ix * 7 + iy * 13 + iz * 5) % 11) - 5) / 5.0;
          s.push_back(id++, Vec3d{(ix + 0.5) * 2.0 * kD + jitter, (iy + 0.5) * 1.2 * kD, (iz + 0.5) * 2.0 * kD},
                      Vec3d{0.0, -0.1, 0.0}, kD, Vec3d{});
        }
    CollisionParams cp = contact_params(0.4);
    cp.tc = 1e-5;
    cp.contact_iterations = 50;   // capped: the unresolved contacts become events (both paths run)
    cp.parallel_min_particles = 0;
    CollisionEngine e(box(0.4), cp);
    omp_set_num_threads(threads);
    DriftStats total;
    for (int k = 0; k < 400; ++k) {
      const DriftStats st = step(e, s, {0.0, -kG, 0.0}, k * kDt);
      total.pp_collisions += st.pp_collisions;
      total.contacts += st.contacts;
      total.contact_events += st.contact_events;
    }
    omp_set_num_threads(1);
    return std::pair{s, total};
  };
  const auto [s1, t1] = run(1);
  const auto [s2, t2] = run(2);
  MESSAGE("pp " << t1.pp_collisions << " contacts " << t1.contacts << " slow events " << t1.contact_events);
  CHECK(t1.pp_collisions > 0);
  CHECK(t1.contacts > 0);
  CHECK(t1.pp_collisions == t2.pp_collisions);
  CHECK(t1.contact_events == t2.contact_events);
  std::size_t diff = 0;
  for (std::size_t i = 0; i < s1.size(); ++i)
    for (int a = 0; a < 3; ++a)
      diff += (s1.x[a][i] != s2.x[a][i]) + (s1.u[a][i] != s2.u[a][i]) + (s1.omega[a][i] != s2.omega[a][i]);
  CHECK(diff == 0);
}

TEST_CASE("enduring contacts: a poured bed comes to rest and the floor carries its weight") {
  // 400 spheres of 0.9-1.1 mm on a jittered lattice (pitch 1.15 mm, 8 x 8 per layer, from 12 mm
  // up) in a closed 9.2 x 30 x 9.2 mm box (e = 0.5, mu = 0.4 everywhere, TC model 1e-5 s),
  // released at rest; 0.6 s of 1 ms steps.
  Domain dom;
  dom.lo = {0.0, 0.0, 0.0};
  dom.hi = {0.0092, 0.03, 0.0092};
  dom.wall = {0.5, 0.4};
  ParticleStore s(FieldSet{true, false});
  std::uint64_t id = 0;
  double weight = 0.0;
  for (int iy = 0; iy < 7 && id < 400; ++iy)
    for (int iz = 0; iz < 8 && id < 400; ++iz)
      for (int ix = 0; ix < 8 && id < 400; ++ix) {
        const double d = 0.9e-3 + 0.2e-3 * static_cast<double>((id * 37) % 101) / 100.0;
        const double jx = 0.02e-3 * static_cast<double>(((ix * 7 + iz * 3) % 9) - 4) / 4.0;
        s.push_back(id++, Vec3d{(ix + 0.5) * 1.15e-3 + jx, 0.012 + iy * 1.3e-3, (iz + 0.5) * 1.15e-3}, Vec3d{}, d,
                    Vec3d{});
        weight += kRho * std::numbers::pi / 6.0 * d * d * d * kG;
      }
  CollisionParams cp = contact_params(0.4);
  cp.tc = 1e-5;
  cp.contact_tolerance = 1e-3;
  CollisionEngine e(dom, cp);
  const std::size_t fl = floor_plane(e);
  const double dt = 1e-3;
  double floor_impulse = 0.0, max_overlap = 0.0;
  std::size_t late_impacts = 0;
  const int steps = 600, window = 200;
  for (int k = 0; k < steps; ++k) {
    for (std::size_t i = 0; i < s.size(); ++i) s.set_velocity(i, s.velocity(i) + Vec3d{0.0, -kG * dt, 0.0});
    const DriftStats st = e.drift(s, k * dt, dt);
    max_overlap = std::max(max_overlap, st.max_overlap);
    if (k >= steps - window) {
      floor_impulse += e.wall_impulse()[fl];
      late_impacts += st.pp_collisions + st.wall_collisions;
    }
  }
  const double floor_force = floor_impulse / (window * dt);
  double vmax = 0.0, ymax = 0.0;
  for (std::size_t i = 0; i < s.size(); ++i) {
    vmax = std::max(vmax, norm(s.velocity(i)));
    ymax = std::max(ymax, s.position(i).y);
  }
  MESSAGE("floor force / weight " << std::setprecision(8) << floor_force / weight << ", impacts in the last 0.2 s " << late_impacts
                                  << ", fastest " << vmax << " m/s, top " << ymax);
  // Over the last 0.2 s the floor carries the weight: 1 %, the bound (the side walls'
  // friction may carry a little of it, the Janssen effect, so the floor a little less).
  CHECK(std::abs(floor_force / weight - 1.0) < 0.01);
  CHECK(max_overlap < 1e-9);       // the engine's round-off floor, as in the other bed tests
  // At rest after the drift: the kick's g dt = 1e-2 m/s removed down to what the solve's tolerance
  // and separation margin tol_v = 1e-3 contact_speed = 5e-5 m/s leave (a few tol_v).
  CHECK(vmax < 4.0 * 1e-3 * 0.05);
  CHECK(late_impacts == 0);        // nothing lands any more: no events at rest
  CHECK(ymax < 0.009);             // 400 grains of 1 mm in 9.2 x 9.2 mm: about 5 layers at rest
}
