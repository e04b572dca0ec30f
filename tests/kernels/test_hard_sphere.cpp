// Hard-sphere collision operator (kernels/collision/hard_sphere.hpp, Li, Wang & Kang 2008 eq. 6):
// the invariants of eq. 6 over random collisions, the head-on restitution law, the stick/slide
// switch, the wall as the infinite-mass limit of a pair, and receding pairs left alone.
//
// Angular momentum about the contact point x_c = x_1 + R_1 n = x_2 - R_2 n:
//   L = I_1 w_1 + I_2 w_2 + m_1 (x_1 - x_c) x u_1 + m_2 (x_2 - x_c) x u_2
//     = I_1 w_1 + I_2 w_2 - R_1 m_1 n x u_1 + R_2 m_2 n x u_2 ,   I = (2/5) m R^2.
// The impulse J acts at x_c, so its moment about x_c vanishes: L is conserved, and in fact for each
// sphere separately (I_1 dw_1 = R_1 n x J_1 cancels -R_1 n x m_1 du_1 = -R_1 n x J_1). Both are
// checked. Units: SI; every tolerance below is a multiple of the double epsilon times the scale of
// the terms that were summed, so round-off, not physics, sets it.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "kernels/collision/hard_sphere.hpp"

using namespace sluice;
using collision::Delta;
using collision::Material;
using collision::Regime;

namespace {

constexpr double eps = std::numeric_limits<double>::epsilon();

struct Sphere {
  Vec3d u, w;     // velocity [m/s], angular velocity [rad/s]
  double m, r;    // mass [kg], radius [m]
  [[nodiscard]] double inertia() const { return 0.4 * m * r * r; }
};

struct Pair {
  Sphere a, b;
  Vec3d n;  // unit, from a towards b
};

Pair apply(const Pair& p, const Delta& dl) {
  Pair q = p;
  q.a.u += dl.du1; q.a.w += dl.dw1;
  q.b.u += dl.du2; q.b.w += dl.dw2;
  return q;
}

Delta collide(const Pair& p, Material mat) {
  return collision::collide_pair(p.n, p.a.u, p.a.w, p.a.r, p.a.m, p.b.u, p.b.w, p.b.r, p.b.m, mat);
}

Vec3d momentum(const Pair& p) { return p.a.m * p.a.u + p.b.m * p.b.u; }
double momentum_scale(const Pair& p) { return p.a.m * norm(p.a.u) + p.b.m * norm(p.b.u); }

Vec3d ang_mom_a(const Pair& p) { return p.a.inertia() * p.a.w - (p.a.r * p.a.m) * cross(p.n, p.a.u); }
Vec3d ang_mom_b(const Pair& p) { return p.b.inertia() * p.b.w + (p.b.r * p.b.m) * cross(p.n, p.b.u); }
double ang_scale(const Pair& p) {
  return p.a.inertia() * norm(p.a.w) + p.b.inertia() * norm(p.b.w) + p.a.r * p.a.m * norm(p.a.u) +
         p.b.r * p.b.m * norm(p.b.u);
}

// Kinetic energy summed in long double so that the comparison sees the state, not the summation.
long double kinetic(const Pair& p) {
  auto one = [](const Sphere& s) {
    return 0.5L * s.m * static_cast<long double>(norm2(s.u)) +
           0.5L * s.inertia() * static_cast<long double>(norm2(s.w));
  };
  return one(p.a) + one(p.b);
}

Vec3d contact_velocity(const Pair& p) { return p.a.u - p.b.u + cross(p.a.r * p.a.w + p.b.r * p.b.w, p.n); }
double velocity_scale(const Pair& p) {
  return norm(p.a.u) + norm(p.b.u) + p.a.r * norm(p.a.w) + p.b.r * norm(p.b.w);
}

Vec3d random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> g;
  Vec3d v{g(rng), g(rng), g(rng)};
  return v * (1.0 / norm(v));
}

double log_uniform(std::mt19937_64& rng, double lo, double hi) {
  std::uniform_real_distribution<double> u(std::log(lo), std::log(hi));
  return std::exp(u(rng));
}

Material random_material(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Material mat;
  const double pe = u(rng), pm = u(rng);
  mat.e = pe < 0.2 ? 0.0 : (pe < 0.4 ? 1.0 : u(rng));
  mat.mu = pm < 0.2 ? 0.0 : (pm < 0.3 ? log_uniform(rng, 1.0, 1e3) : u(rng));  // 0, large, moderate
  return mat;
}

Pair random_pair(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Pair p;
  p.n = random_unit(rng);
  for (Sphere* s : {&p.a, &p.b}) {
    s->m = log_uniform(rng, 1e-9, 1e-3);   // masses and radii independent: any density
    s->r = log_uniform(rng, 1e-5, 1e-2);
    const double speed = log_uniform(rng, 1e-3, 10.0);
    s->u = Vec3d{u(rng), u(rng), u(rng)} * speed;
    // Spin with a surface speed R w comparable to the translational speeds.
    s->w = Vec3d{u(rng), u(rng), u(rng)} * (log_uniform(rng, 1e-3, 10.0) / s->r);
  }
  return p;
}

}  // namespace

TEST_CASE("hard sphere: invariants over 1e5 random approaching collisions") {
  std::mt19937_64 rng(20080601);
  int collisions = 0, receding = 0, sliding = 0, sticking = 0;
  double worst_p = 0, worst_l = 0, worst_t = 0, worst_slip = 0;
  while (collisions < 100000) {
    Pair p = random_pair(rng);
    const Material mat = random_material(rng);
    double gn = dot(p.n, contact_velocity(p));
    if (!(gn > 0.0)) {
      // Receding (or grazing) pair: the operator must leave it exactly as it is.
      const Delta dl = collide(p, mat);
      ++receding;
      REQUIRE(dl.regime == Regime::none);
      REQUIRE(norm2(dl.du1) + norm2(dl.du2) + norm2(dl.dw1) + norm2(dl.dw2) == 0.0);
      // Flipping n reverses n.G0 (the spin term of G0 is normal to n), making the pair approach.
      p.n = -p.n;
      gn = dot(p.n, contact_velocity(p));
      if (!(gn > 0.0)) continue;
    }
    const Delta dl = collide(p, mat);
    const Pair q = apply(p, dl);
    ++collisions;
    REQUIRE(dl.regime != Regime::none);

    // Linear momentum: m1 du1 + m2 du2 = 0 up to a few roundings of each term (the products by
    // m2/M and m1/M, the additions to u); 8 eps of the momentum magnitudes involved.
    const double sp = momentum_scale(p) + momentum_scale(q);
    const double dp = norm(momentum(q) - momentum(p)) / sp;
    worst_p = std::max(worst_p, dp);
    CHECK(dp <= 8 * eps);

    // Angular momentum about the contact point, per sphere and in total; 16 eps: the cross
    // products add two roundings per term to the momentum budget.
    const double sl = ang_scale(p) + ang_scale(q);
    const double dla = norm(ang_mom_a(q) - ang_mom_a(p)) / sl;
    const double dlb = norm(ang_mom_b(q) - ang_mom_b(p)) / sl;
    const double dlt = norm(ang_mom_a(q) + ang_mom_b(q) - ang_mom_a(p) - ang_mom_b(p)) / sl;
    worst_l = std::max({worst_l, dla, dlb, dlt});
    CHECK(dla <= 16 * eps);
    CHECK(dlb <= 16 * eps);
    CHECK(dlt <= 16 * eps);

    // Kinetic energy never increases. The post-state velocities are rounded (each component by
    // half an ulp), which can raise T by up to ~eps per unit of T; 8 eps T allows that.
    const long double t0 = kinetic(p), t1 = kinetic(q);
    const double rise = static_cast<double>((t1 - t0) / t0);
    worst_t = std::max(worst_t, rise);
    CHECK(rise <= 8 * eps);

    // Slip at the contact after the collision.
    const Vec3d g0 = contact_velocity(p), g1 = contact_velocity(q);
    const Vec3d gct0 = g0 - dot(p.n, g0) * p.n, gct1 = g1 - dot(p.n, g1) * p.n;
    // G1 is a difference of velocities of size velocity_scale, so its error is ~ that times a
    // few eps: 32 eps (five velocity terms, two cross products, several additions).
    const double tol_g = 32 * eps * (velocity_scale(p) + velocity_scale(q));
    CHECK(std::abs(dot(p.n, g1) + mat.e * gn) <= tol_g);  // normal: reversed and scaled by e
    if (dl.regime == Regime::sticking) {
      ++sticking;
      worst_slip = std::max(worst_slip, norm(gct1) / (velocity_scale(p) + velocity_scale(q)));
      CHECK(norm(gct1) <= tol_g);
    } else {
      ++sliding;
      // Sliding reduces the slip by (7/2) mu (1 + e)(n.G0) along t without reversing it.
      const Vec3d t = gct0 * (1.0 / norm(gct0));
      const double expect = norm(gct0) - 3.5 * mat.mu * (1.0 + mat.e) * gn;
      CHECK(expect > 0.0);
      // n.G0 itself carries an absolute rounding error of a few eps times the velocity scale
      // (it is a cancelling dot product: n.G0 can be 1e-3 of |G0|), and the kernel and this test
      // may round it differently (FMA contraction in different inlining contexts). The friction
      // law multiplies that error by (7/2) mu (1 + e), up to 7e3 here, hence the factor.
      CHECK(norm(gct1 - expect * t) <= tol_g * (1.0 + 3.5 * mat.mu * (1.0 + mat.e)));
    }
  }
  MESSAGE("collisions " << collisions << " (sliding " << sliding << ", sticking " << sticking
                        << "), receding pairs " << receding << "; worst |dP|/P " << worst_p / eps
                        << " eps, |dL|/L " << worst_l / eps << " eps, dT/T " << worst_t / eps
                        << " eps, sticking slip " << worst_slip / eps << " eps");
  // The sample must exercise both regimes substantially, or the checks above prove little.
  CHECK(sliding > 10000);
  CHECK(sticking > 10000);
}

TEST_CASE("hard sphere: head-on collision loses exactly 1 - e^2 of the relative-motion energy") {
  for (double e : {0.0, 0.3, 0.7, 0.95, 1.0})
    for (double mu : {0.0, 0.4, 50.0})
      for (double mass_ratio : {1.0, 3.0, 1e-4}) {
        Pair p;
        p.n = Vec3d{1.0, 2.0, -2.0} * (1.0 / 3.0);
        p.a = {1.5 * p.n, 4e3 * p.n, 2e-6, 1e-3};            // spin about n leaves G0 along n
        p.b = {-0.7 * p.n, Vec3d{}, 2e-6 * mass_ratio, 2.5e-3};
        const Delta dl = collide(p, {e, mu});
        const Pair q = apply(p, dl);
        const double m_red = p.a.m * p.b.m / (p.a.m + p.b.m);
        const double e_rel0 = 0.5 * m_red * norm2(p.a.u - p.b.u);
        const double e_rel1 = 0.5 * m_red * norm2(q.a.u - q.b.u);
        CAPTURE(e);
        CAPTURE(mu);
        CAPTURE(mass_ratio);
        // The relative speed 2.2 m/s is computed from velocities of size <= 1.5, so its error is a
        // few eps absolute: sqrt(e_rel1/e_rel0) must match e to 8 eps.
        CHECK(std::abs(std::sqrt(e_rel1 / e_rel0) - e) <= 8 * eps);
        // The centre-of-mass motion and the spins keep their energy, so the total loss is the same.
        const double loss = static_cast<double>(kinetic(p) - kinetic(q));
        CHECK(std::abs(loss - (1.0 - e * e) * e_rel0) <= 32 * eps * static_cast<double>(kinetic(p)));
        // No tangential impulse, so no spin change: the spin is along n, and (R w) x n is zero up
        // to the rounding of the cross product (~eps R |w|), which is all that may leak through.
        CHECK(p.a.r * norm(dl.dw1) + p.b.r * norm(dl.dw2) <= 8 * eps * p.a.r * norm(p.a.w));
      }
}

TEST_CASE("hard sphere: the stick/slide switch sits at |Gct0| = (7/2) mu (1 + e)(n.G0)") {
  for (double e : {0.0, 0.5, 1.0})
    for (double mu : {0.05, 0.3, 2.0}) {
      // n = x, normal approach speed 1 m/s, no spins; the tangential slip s along y sets |Gct0|.
      const double threshold = 3.5 * mu * (1.0 + e) * 1.0;
      auto run = [&](double s) {
        Pair p;
        p.n = {1.0, 0.0, 0.0};
        p.a = {{1.0, s, 0.0}, {}, 1e-6, 1e-3};
        p.b = {{}, {}, 3e-6, 2e-3};
        return collide(p, {e, mu});
      };
      CAPTURE(e);
      CAPTURE(mu);
      const Delta below = run(threshold * (1.0 - 1e-9));
      const Delta above = run(threshold * (1.0 + 1e-9));
      CHECK(below.regime == Regime::sticking);
      CHECK(above.regime == Regime::sliding);
      // At the threshold the two branches coincide (the sliding tangential impulse mu (1+e) n.G0
      // equals the sticking one (2/7)|Gct0|), so the operator is continuous across the switch: a
      // 2e-9 relative step in the input moves the output by O(1e-9) of the velocity scale.
      const double scale = 1.0 + threshold;
      CHECK(norm(below.du1 - above.du1) <= 1e-8 * scale);
      CHECK(norm(below.du2 - above.du2) <= 1e-8 * scale);
      CHECK(norm(below.dw1 - above.dw1) * 1e-3 <= 1e-8 * scale);
      CHECK(norm(below.dw2 - above.dw2) * 2e-3 <= 1e-8 * scale);
    }
}

TEST_CASE("hard sphere: a wall is the infinite-mass, infinite-radius limit of a pair") {
  std::mt19937_64 rng(42);
  int compared = 0;
  while (compared < 2000) {
    Pair p = random_pair(rng);
    const Material mat = random_material(rng);
    p.b.m = 1e12 * p.a.m;
    p.b.r = 1e12 * p.a.r;
    p.b.w = {};
    const Vec3d u_wall = p.b.u;
    const Delta pair = collide(p, mat);
    const Delta wall = collision::collide_wall(p.n, p.a.u, p.a.w, p.a.r, u_wall, mat);
    CHECK(pair.regime == wall.regime);   // the criterion does not involve the masses
    CHECK(norm2(wall.du2) + norm2(wall.dw2) == 0.0);
    if (wall.regime == Regime::none) continue;
    ++compared;
    // The pair's sphere 1 sees the mass fraction m2/M = 1/(1 + 1e-12) instead of 1, so its
    // velocity and spin changes differ by 1e-12 relative, plus round-off: bound 2e-12 of the
    // sphere's velocity scale (|du1| and R1 |dw1| are at most a few times that scale).
    const double vs = norm(p.a.u) + p.a.r * norm(p.a.w) + norm(u_wall);
    CHECK(norm(pair.du1 - wall.du1) <= 2e-12 * vs);
    CHECK(p.a.r * norm(pair.dw1 - wall.dw1) <= 2e-12 * vs);
    // The "wall" sphere takes the opposite momentum: m2 du2 = -m1 du1 to round-off.
    CHECK(norm(p.b.m * pair.du2 + p.a.m * pair.du1) <= 8 * eps * p.a.m * vs);
  }
  // Normal impact on a wall at rest: the normal velocity reverses, scaled by e_w.
  const Delta d = collision::collide_wall({0, 0, -1}, {0.2, 0.0, -3.0}, {}, 1e-3, {}, {0.6, 0.0});
  CHECK(d.du1.z == doctest::Approx(1.6 * 3.0).epsilon(1e-15));
  CHECK(d.du1.x == 0.0);
}

TEST_CASE("hard sphere: receding and grazing pairs are unchanged") {
  Pair p;
  p.n = {0.0, 1.0, 0.0};
  p.a = {{0.3, -1.0, 0.2}, {5.0, 1.0, -2.0}, 1e-6, 1e-3};
  p.b = {{0.0, 0.0, 0.0}, {1.0, 0.0, 0.0}, 2e-6, 1e-3};
  Delta d = collide(p, {0.5, 0.3});
  CHECK(d.regime == Regime::none);
  CHECK(norm2(d.du1) + norm2(d.du2) + norm2(d.dw1) + norm2(d.dw2) == 0.0);
  p.a.u.y = 0.0;  // grazing: n.G0 = 0
  d = collide(p, {0.5, 0.3});
  CHECK(d.regime == Regime::none);
  CHECK(norm2(d.du1) + norm2(d.du2) + norm2(d.dw1) + norm2(d.dw2) == 0.0);
}
