// Enduring contacts of the collision engine (CollisionParams::contact_speed > 0).
//
// At the start of a drift (everybody at t, post-kick velocities) the contact network is every
// pair and particle-wall contact closer than contact_speed * dt whose normal approach is slower
// than contact_speed: contacts that could close within the step, but not as impacts. It is
// solved as one simultaneous perfectly inelastic impact with Coulomb friction, by projected
// Gauss-Seidel sweeps over the contacts in a fixed order (kernels/collision/contact_impulse.hpp),
// warm-started from the impulses the same contacts (by particle ids) carried in the last drift.
// A contact with gap g > 0 may still close half of it (separation speed >= -g / (2 dt)), so a
// grain settles onto its neighbours over a few steps without ever touching them at speed.
// Serial and in a fixed order: the same bits on any number of threads.
//
// After the solve, a pair of the network whose pair time lies beyond t + dt cannot touch in this
// drift as long as neither of them takes part in an event (straight flights): it is a resting pair,
// kept out of the edge graph, so a bed at rest is no giant cluster. A particle with resting pairs
// that does take part in an event is woken (CollisionEngine::wake): the cluster stops there
// (a local restart, like a broken bound), its resting pairs are added as edges, and the merged
// clusters are processed again; it stays awake for the rest of the drift.
// Units: SI.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <numbers>

#include "kernels/collision/contact_time.hpp"
#include "solver/particles/collision_engine.hpp"

namespace sluice {

namespace {

/// Over-relaxation of the sweeps after the first (perf/README.md, "Beds that rest": 1.5 halved the
/// sweeps of a settling bed against 1 and 1.8).
constexpr double kOverRelax = 1.5;

/// The side of a contact: a solid sphere of radius r and mass m (I = 2/5 m r^2).
collision::ContactSide sphere_side(double m, double r) noexcept {
  return {1.0 / m, 2.5 / (m * r * r), r};
}

bool key_less(std::uint64_t a1, std::uint64_t b1, std::uint64_t a2, std::uint64_t b2) noexcept {
  return a1 != a2 ? a1 < a2 : b1 < b2;
}

}  // namespace

void CollisionEngine::solve_contacts(double t, double dt, DriftStats& st) {
  const auto t_start = std::chrono::steady_clock::now();
  const double vc = params_.contact_speed;
  const double reach = vc * dt;   // gap below which a slow contact can close within the step
  const std::uint32_t n = static_cast<std::uint32_t>(n_);
  const std::size_t nw = planes_.size();
  contacts_.clear();
  // The solve's tolerance is also a separation margin: a contact must open at tol_v more than its
  // target, so that what the sweeps leave (below tol_v) cannot make it touch within the step.
  const double tol_v = params_.contact_tolerance * vc;
  double rmax = 0.0;
  for (std::uint32_t i = 0; i < n; ++i) rmax = std::max(rmax, body_[i].r);
  contact_cells_.build(dom_, n_, 2.0 * rmax + reach, [this](std::size_t i) { return body_[i].x; },
                       [this](std::size_t i) { return body_[i].r; });
  for (std::uint32_t i = 0; i < n; ++i) {
    const Body& bi = body_[i];
    contact_cells_.for_each_near(bi.x, [&](std::uint32_t q, const CellList::Packed&) {
      if (q <= i) return;
      const Body& bq = body_[q];
      const Vec3d r = mi_(bq.x, bi.x);   // from i towards q
      const double dist = norm(r);
      const double gap = dist - bi.r - bq.r;
      if (!(gap < reach) || !(dist > 0.0)) return;
      const Vec3d nrm = r * (1.0 / dist);
      if (!(dot(bi.u - bq.u, nrm) < vc)) return;   // an impact: left to the events
      contacts_.push_back(Contact{i, q, nrm, tol_v - 0.5 * std::max(gap, 0.0) / dt, {}, sphere_side(spin_[i].m, bi.r),
                                  sphere_side(spin_[q].m, bq.r), rot_ ? params_.pp.mu : 0.0});
    });
    for (std::size_t w = 0; w < nw; ++w) {
      const WallPlane& pl = planes_[w];
      const double gap = dot(pl.normal, bi.x) - pl.offset - bi.r;
      if (!(gap < reach)) continue;
      const Vec3d nrm = -pl.normal;   // towards the wall
      if (!(dot(bi.u, nrm) < vc)) continue;
      contacts_.push_back(Contact{i, n + static_cast<std::uint32_t>(w), nrm, tol_v - 0.5 * std::max(gap, 0.0) / dt, {},
                                  sphere_side(spin_[i].m, bi.r), collision::ContactSide{}, rot_ ? pl.mat.mu : 0.0});
    }
  }

  // Warm start: last drift's impulse of the same contact, on the current tangent plane and cone.
  auto key_of = [this, n](const Contact& c) {
    if (c.j >= n) return std::pair<std::uint64_t, std::uint64_t>{ids_[c.i], ~static_cast<std::uint64_t>(c.j - n)};
    const std::uint64_t a = ids_[c.i], b = ids_[c.j];
    return std::pair<std::uint64_t, std::uint64_t>{std::min(a, b), std::max(a, b)};
  };
  // A plane's side of the update: at rest, and nothing it receives is kept.
  Vec3d plane_u{}, plane_w{};
  auto other = [&](const Contact& c) -> std::pair<Vec3d*, Vec3d*> {
    if (c.j < n) return {&body_[c.j].u, &spin_[c.j].w};
    plane_u = plane_w = Vec3d{};
    return {&plane_u, &plane_w};
  };
  for (Contact& c : contacts_) {
    const auto [ka, kb] = key_of(c);
    const auto it = std::lower_bound(warm_.begin(), warm_.end(), std::pair{ka, kb}, [](const WarmStart& w, const auto& k) {
      return key_less(w.a, w.b, k.first, k.second);
    });
    if (it == warm_.end() || it->a != ka || it->b != kb) continue;
    const auto [u2, w2] = other(c);
    const collision::ContactSide& a = c.a;
    const collision::ContactSide& b = c.b;
    collision::ContactImpulse p = it->acc;
    p.t = p.t - dot(p.t, c.n) * c.n;
    const double lim = c.mu * p.n, mag = norm(p.t);
    if (mag > lim) p.t = mag > 0.0 ? p.t * (lim / mag) : Vec3d{};
    const Vec3d imp = p.n * c.n + p.t;
    const Vec3d nxp = cross(c.n, imp);
    body_[c.i].u -= a.inv_m * imp;
    spin_[c.i].w -= (a.r * a.inv_i) * nxp;
    *u2 += b.inv_m * imp;
    *w2 -= (b.r * b.inv_i) * nxp;
    c.acc = p;
  }

  int sweeps = 0;
  while (!contacts_.empty() && sweeps < params_.contact_iterations) {
    // The first sweep plain (a lone contact is then solved exactly), the later ones over-relaxed:
    // projected SOR contracts faster than Gauss-Seidel through a deep network.
    const double omega = sweeps == 0 ? 1.0 : kOverRelax;
    double change = 0.0;
    for (Contact& c : contacts_) {
      const auto [u2, w2] = other(c);
      change = std::max(change, collision::contact_update(c.n, body_[c.i].u, spin_[c.i].w, *u2, *w2, c.a, c.b, c.mu,
                                                          c.target, c.acc, omega));
    }
    ++sweeps;
    if (change <= tol_v) break;
  }

  // A pair rests if it does not touch before t + dt: CollisionEngine::pair_time's expression for
  // two particles at the common time t (so the events would find the same).
  auto rests = [&](const Contact& c) {
    const Body& A = body_[c.i];
    const Body& B = body_[c.j];
    return t + collision::pair_contact_time(mi_(A.x, B.x), A.u - B.u, A.r + B.r) > t + dt;
  };
  // Results: wall impulses, the warm start of the next drift, the resting pairs.
  wall_impulse_.assign(nw, 0.0);
  warm_next_.clear();
  rest_off_.assign(n_ + 1, 0u);
  for (const Contact& c : contacts_) {
    if (c.acc.n > 0.0) {
      const auto [ka, kb] = key_of(c);
      warm_next_.push_back(WarmStart{ka, kb, c.acc});
      if (c.j >= n) {
        wall_impulse_[c.j - n] += c.acc.n;
        ++st.wall_contacts;
      } else {
        ++st.contacts;
      }
    }
    if (c.j < n && rests(c)) {
      ++rest_off_[c.i + 1];
      ++rest_off_[c.j + 1];
    }
  }
  std::sort(warm_next_.begin(), warm_next_.end(),
            [](const WarmStart& x, const WarmStart& y) { return key_less(x.a, x.b, y.a, y.b); });
  warm_.swap(warm_next_);
  for (std::uint32_t i = 0; i < n; ++i) rest_off_[i + 1] += rest_off_[i];
  rest_adj_.resize(rest_off_[n]);
  std::vector<std::uint32_t>& fill = slot_;   // scratch cursor (slot_ is rewritten by every cluster)
  for (std::uint32_t i = 0; i < n; ++i) fill[i] = rest_off_[i];
  for (const Contact& c : contacts_)
    if (c.j < n && rests(c)) {
      rest_adj_[fill[c.i]++] = c.j;
      rest_adj_[fill[c.j]++] = c.i;
    }
  st.contact_sweeps = static_cast<std::size_t>(sweeps);
  prof_.contacts += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
}

}  // namespace sluice
