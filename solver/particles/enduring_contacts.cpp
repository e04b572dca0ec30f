// Enduring contacts of the collision engine (CollisionParams::contact_speed > 0).
//
// At the start of a drift (everybody at t, post-kick velocities) the contact network is every
// pair and particle-wall contact closer than contact_speed * dt whose normal approach is slower
// than contact_speed: contacts that could close within the step, but not as impacts. It is
// solved as one simultaneous perfectly inelastic impact with Coulomb friction, by projected
// Gauss-Seidel sweeps over the contacts in a fixed order (kernels/collision/contact_impulse.hpp),
// warm-started from the impulses the same contacts (by particle ids) carried in the last drift.
// Each island of the network (connected by pair contacts) sweeps until it has converged, and a
// sweep skips the contacts that cannot change by more than the tolerance (quiet contacts), but the
// last one, which tests the convergence, updates them all.
// A contact with gap g > 0 may still close half of it (separation speed >= -g / (2 dt)), so a
// grain settles onto its neighbours over a few steps without ever touching them at speed.
// Serial and in a fixed order: the same bits on any number of threads.
// The contacts are found among candidates kept from drift to drift (a Verlet list: pairs and walls
// within contact_speed * dt plus a skin when it was built; rebuilt when a particle has moved half
// the skin, or the particles changed), so a bed at rest does no neighbour search; the candidates
// are ordered by particle index, so the network's order, and the results, do not depend on when
// the list was rebuilt.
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
#include <limits>
#include <numbers>
#include <utility>

#include "kernels/collision/contact_time.hpp"
#include "solver/particles/collision_engine.hpp"

namespace sluice {

namespace {

/// Over-relaxation of the sweeps after the first (the choice is measured in perf/README.md, "Beds
/// that rest").
constexpr double kOverRelax = 1.5;
/// Sweeps without a new least change after which SOR gives way to plain Gauss-Seidel.
constexpr int kStall = 4;
constexpr double kInfinity = std::numeric_limits<double>::infinity();

/// Skin of the candidate list, a fraction of the largest diameter: the list is rebuilt when a
/// particle has moved half of it.
constexpr double kSkin = 0.1;

/// The side of a contact: a solid sphere of radius r and mass m (I = 2/5 m r^2).
collision::ContactSide sphere_side(double m, double r) noexcept {
  return {1.0 / m, 2.5 / (m * r * r), r};
}

bool key_less(std::uint64_t a1, std::uint64_t b1, std::uint64_t a2, std::uint64_t b2) noexcept {
  return a1 != a2 ? a1 < a2 : b1 < b2;
}

/// The key of contact (i, j) by particle ids: the pair's ids (smaller first), or i's id and ~plane
/// for j = n + plane.
std::pair<std::uint64_t, std::uint64_t> contact_key(const std::uint64_t* ids, std::uint32_t n, std::uint32_t i,
                                                    std::uint32_t j) noexcept {
  if (j >= n) return {ids[i], ~static_cast<std::uint64_t>(j - n)};
  return {std::min(ids[i], ids[j]), std::max(ids[i], ids[j])};
}

}  // namespace

void CollisionEngine::candidate_impulses(std::vector<WarmStart>& out) const {
  const std::uint32_t n_old = static_cast<std::uint32_t>(cand_ids_.size());
  out.clear();
  for (std::size_t k = 0; k < cand_.size(); ++k) {
    if (!(cand_acc_[k].n > 0.0)) continue;
    const auto [a, b] = contact_key(cand_ids_.data(), n_old, cand_[k].i, cand_[k].j);
    out.push_back(WarmStart{a, b, cand_acc_[k]});
  }
  std::sort(out.begin(), out.end(), [](const WarmStart& x, const WarmStart& y) { return key_less(x.a, x.b, y.a, y.b); });
}

void CollisionEngine::build_candidates(double reach, double skin, double rmax) {
  const std::uint32_t n = static_cast<std::uint32_t>(n_);
  // The impulses of the old list by particle ids (the store may have changed between drifts);
  // without an old list, warm_ is what a checkpoint restored (or empty).
  if (!cand_.empty()) candidate_impulses(warm_);
  const double range = reach + skin;
  contact_cells_.build(dom_, n_, 2.0 * rmax + range, [this](std::size_t i) { return body_[i].x; },
                       [this](std::size_t i) { return body_[i].r; });
  cand_.clear();
  for (std::uint32_t i = 0; i < n; ++i) {
    const Body& bi = body_[i];
    const std::size_t first = cand_.size();
    contact_cells_.for_each_near(bi.x, [&](std::uint32_t q, const CellList::Packed&) {
      if (q <= i) return;
      const Body& bq = body_[q];
      if (norm(mi_(bq.x, bi.x)) - bi.r - bq.r < range) cand_.push_back(Candidate{i, q});
    });
    std::sort(cand_.begin() + static_cast<std::ptrdiff_t>(first), cand_.end(),
              [](const Candidate& x, const Candidate& y) { return x.j < y.j; });
    for (std::size_t w = 0; w < planes_.size(); ++w)
      if (dot(planes_[w].normal, bi.x) - planes_[w].offset - bi.r < range)
        cand_.push_back(Candidate{i, n + static_cast<std::uint32_t>(w)});
  }
  cand_acc_.assign(cand_.size(), collision::ContactImpulse{});
  for (std::size_t k = 0; k < cand_.size() && !warm_.empty(); ++k) {
    const auto [ka, kb] = contact_key(ids_, n, cand_[k].i, cand_[k].j);
    const auto it = std::lower_bound(warm_.begin(), warm_.end(), std::pair{ka, kb}, [](const WarmStart& w, const auto& key) {
      return key_less(w.a, w.b, key.first, key.second);
    });
    if (it != warm_.end() && it->a == ka && it->b == kb) cand_acc_[k] = it->acc;
  }
  warm_.clear();   // used once: later lists carry their own impulses
  cand_x_.resize(n_);
  for (std::uint32_t i = 0; i < n; ++i) cand_x_[i] = body_[i].x;
  cand_ids_.assign(ids_, ids_ + n_);
  cand_reach_ = reach;
  cand_skin_ = skin;
}

void CollisionEngine::solve_contacts(double t, double dt, DriftStats& st) {
  const auto t_start = std::chrono::steady_clock::now();
  const double vc = params_.contact_speed;
  const double reach = vc * dt;   // gap below which a slow contact can close within the step
  const std::uint32_t n = static_cast<std::uint32_t>(n_);
  const std::size_t nw = planes_.size();
  // The solve's tolerance is also a separation margin: a contact must open at tol_v more than its
  // target, so that what the sweeps leave (below tol_v) cannot make it touch within the step.
  const double tol_v = params_.contact_tolerance * vc;

  // The candidate list stays while the particles are the same and none has moved more than half
  // the skin since it was built.
  double rmax = 0.0;
  for (std::uint32_t i = 0; i < n; ++i) rmax = std::max(rmax, body_[i].r);
  const double skin = kSkin * 2.0 * rmax;
  bool valid = cand_ids_.size() == n_ && reach == cand_reach_ && skin == cand_skin_ &&
               std::equal(cand_ids_.begin(), cand_ids_.end(), ids_);
  const double lim2 = 0.25 * skin * skin;
  for (std::uint32_t i = 0; i < n && valid; ++i) valid = norm2(mi_(body_[i].x, cand_x_[i])) < lim2;
  if (!valid) {
    build_candidates(reach, skin, rmax);
    ++prof_.contact_lists;
  }

  // The network: candidates closer than reach and approaching slower than vc (faster: an impact,
  // left to the events), warm-started by last drift's impulse on the current tangent plane and cone.
  Vec3d plane_u{}, plane_w{};
  auto other = [&](const Contact& c) -> std::pair<Vec3d*, Vec3d*> {
    if (c.j < n) return {&body_[c.j].u, &spin_[c.j].w};
    plane_u = plane_w = Vec3d{};   // a plane's side of the update: at rest, and nothing it receives is kept
    return {&plane_u, &plane_w};
  };
  contacts_.clear();
  for (std::uint32_t k = 0; k < static_cast<std::uint32_t>(cand_.size()); ++k) {
    const Candidate& cd = cand_[k];
    const Body& bi = body_[cd.i];
    collision::ContactImpulse p = cand_acc_[k];
    cand_acc_[k] = collision::ContactImpulse{};
    Vec3d nrm;
    double gap;
    collision::ContactSide side_b{};
    double mu;
    if (cd.j < n) {
      const Body& bq = body_[cd.j];
      const Vec3d r = mi_(bq.x, bi.x);   // from i towards q
      const double dist = norm(r);
      gap = dist - bi.r - bq.r;
      if (!(gap < reach) || !(dist > 0.0)) continue;
      nrm = r * (1.0 / dist);
      if (!(dot(bi.u - bq.u, nrm) < vc)) continue;
      side_b = sphere_side(spin_[cd.j].m, bq.r);
      mu = rot_ ? params_.pp.mu : 0.0;
    } else {
      const WallPlane& pl = planes_[cd.j - n];
      gap = dot(pl.normal, bi.x) - pl.offset - bi.r;
      if (!(gap < reach)) continue;
      nrm = -pl.normal;   // towards the wall
      if (!(dot(bi.u, nrm) < vc)) continue;
      mu = rot_ ? pl.mat.mu : 0.0;
    }
    Contact c{cd.i, cd.j, k, nrm, tol_v - 0.5 * std::max(gap, 0.0) / dt, {}, sphere_side(spin_[cd.i].m, bi.r), side_b, mu};
    if (p.n > 0.0) {
      p.t = p.t - dot(p.t, c.n) * c.n;
      const double lim = c.mu * p.n, mag = norm(p.t);
      if (mag > lim) p.t = mag > 0.0 ? p.t * (lim / mag) : Vec3d{};
      c.acc = p;
    }
    contacts_.push_back(c);
  }
  // An impulse imp on j (-imp on i) of contact c, applied to the velocities.
  auto apply = [&](const Contact& c, const Vec3d& imp) {
    const auto [u2, w2] = other(c);
    const Vec3d nxp = cross(c.n, imp);
    body_[c.i].u -= c.a.inv_m * imp;
    spin_[c.i].w -= (c.a.r * c.a.inv_i) * nxp;
    *u2 += c.b.inv_m * imp;
    *w2 -= (c.b.r * c.b.inv_i) * nxp;
  };
  // Applied once the network is known (an impulse changes the approach speeds that select it).
  for (const Contact& c : contacts_)
    if (c.acc.n > 0.0) apply(c, c.acc.n * c.n + c.acc.t);

  // Islands: the connected components of the network (a wall connects nothing: its side stays at
  // rest), each solved to its own convergence, so that islands that have converged stop sweeping
  // while another still needs sweeps. Within an island the contacts keep the network's order.
  const std::uint32_t nc = static_cast<std::uint32_t>(contacts_.size());
  isl_parent_.resize(n_);
  for (std::uint32_t i = 0; i < n; ++i) isl_parent_[i] = i;
  auto find = [&](std::uint32_t i) {
    while (isl_parent_[i] != i) i = isl_parent_[i] = isl_parent_[isl_parent_[i]];
    return i;
  };
  for (const Contact& c : contacts_)
    if (c.j < n) {
      const std::uint32_t a = find(c.i), b = find(c.j);
      if (a != b) isl_parent_[std::max(a, b)] = std::min(a, b);
    }
  // Islands numbered in the order of their first contacts; isl_order_ lists the contacts by island,
  // island s at [isl_off_[s], isl_off_[s + 1]).
  constexpr std::uint32_t kNoIsland = std::numeric_limits<std::uint32_t>::max();
  std::vector<std::uint32_t>& label = slot_;   // scratch by root (slot_ is rewritten by every cluster)
  if (label.size() < n_) label.resize(n_);
  for (const Contact& c : contacts_) label[find(c.i)] = kNoIsland;
  isl_of_.resize(nc);
  isl_off_.assign(1, 0u);
  for (std::uint32_t k = 0; k < nc; ++k) {
    std::uint32_t& l = label[find(contacts_[k].i)];
    if (l == kNoIsland) {
      l = static_cast<std::uint32_t>(isl_off_.size() - 1);
      isl_off_.push_back(0u);
    }
    isl_of_[k] = l;
    ++isl_off_[l + 1];
  }
  const std::size_t islands = isl_off_.size() - 1;
  for (std::size_t s = 0; s < islands; ++s) isl_off_[s + 1] += isl_off_[s];
  isl_order_.resize(nc);
  isl_fill_.assign(isl_off_.begin(), isl_off_.end() - 1);
  for (std::uint32_t k = 0; k < nc; ++k) isl_order_[isl_fill_[isl_of_[k]]++] = k;

  // Quiet contacts: after its update a contact is left with the residual |1 - omega| / omega times
  // the change it made (0 for a plain update); its next update can change it by at most
  // omega (residual + m) (1 + mu K_t / K_n), m the contact-point speed changes its particles have had
  // since (the cone's radius moves with l_n). Where that bound is below tol_v the update is skipped
  // and the bound stands for its change. An island has converged only after a complete sweep (no
  // skips) within the tolerance: skips leave residuals below tol_v that add up along a chain.
  moved_.assign(n_, 0.0);
  quiet_.resize(nc);
  for (std::uint32_t k = 0; k < nc; ++k) {
    const Contact& c = contacts_[k];
    const double kn = c.a.inv_m + c.b.inv_m;
    const double kt = kn + c.a.r * c.a.r * c.a.inv_i + c.b.r * c.b.r * c.b.inv_i;
    quiet_[k] = Quiet{0.0, 0.0, 0.0, 1.0 + c.mu * kt / kn};
  }

  // Per island: the first sweep plain and complete (a lone contact is then solved exactly), the
  // later ones over-relaxed: projected SOR contracts faster than Gauss-Seidel through a deep
  // network. Where it stalls (no new least change for kStall sweeps: the projections of a jammed
  // random packing can make it cycle) the rest of the island's sweeps are plain.
  int max_sweeps = 0;
  std::size_t updates = 0;
  for (std::size_t s = 0; s < islands; ++s) {
    const std::uint32_t* first = isl_order_.data() + isl_off_[s];
    const std::uint32_t* last = isl_order_.data() + isl_off_[s + 1];
    int sweeps = 0, best_at = 0;
    double best = kInfinity;
    bool plain = false, complete = true;   // complete: a sweep that updates every contact
    while (sweeps < params_.contact_iterations) {
      const double omega = sweeps == 0 || plain ? 1.0 : kOverRelax;
      double change = 0.0;
      for (const std::uint32_t* q = first; q != last; ++q) {
        Contact& c = contacts_[*q];
        Quiet& qt = quiet_[*q];
        const bool pair = c.j < n;
        if (!complete) {
          const double m = (moved_[c.i] - qt.seen_i) + (pair ? moved_[c.j] - qt.seen_j : 0.0);
          const double bound = omega * (qt.residual + m) * qt.coupling;
          if (bound <= tol_v) {
            change = std::max(change, bound);
            continue;
          }
        }
        const auto [u2, w2] = other(c);
        const collision::ContactImpulse before = c.acc;
        const double ch = collision::contact_update(c.n, body_[c.i].u, spin_[c.i].w, *u2, *w2, c.a, c.b, c.mu,
                                                    c.target, c.acc, omega);
        ++updates;
        // The impulse's change dP = dl_n n + dl_t (dl_t in the plane) moves a side's contact point by
        // |dP| / m + r^2 / I |dl_t|.
        const double dn = c.acc.n - before.n, dt2 = norm2(c.acc.t - before.t);
        const double dp = std::sqrt(dn * dn + dt2), dtm = std::sqrt(dt2);
        moved_[c.i] += dp * c.a.inv_m + c.a.r * c.a.r * c.a.inv_i * dtm;
        if (pair) moved_[c.j] += dp * c.b.inv_m + c.b.r * c.b.r * c.b.inv_i * dtm;
        qt.seen_i = moved_[c.i];
        qt.seen_j = pair ? moved_[c.j] : 0.0;
        qt.residual = std::abs(1.0 - omega) / omega * ch;
        change = std::max(change, ch);
      }
      ++sweeps;
      // Converged after a complete sweep within the tolerance; a sweep with skips within it is
      // followed by a complete one.
      if (change <= tol_v) {
        if (complete) break;
        complete = true;
        continue;
      }
      complete = false;
      if (change < best) {
        best = change;
        best_at = sweeps;
      } else if (sweeps - best_at > kStall) {
        plain = true;
      }
    }
    max_sweeps = std::max(max_sweeps, sweeps);
  }
  prof_.contact_updates += updates;

  // A pair rests if it does not touch before t + dt: CollisionEngine::pair_time's expression for
  // two particles at the common time t (so the events would find the same).
  auto rests = [&](const Contact& c) {
    const Body& A = body_[c.i];
    const Body& B = body_[c.j];
    return t + collision::pair_contact_time(mi_(A.x, B.x), A.u - B.u, A.r + B.r) > t + dt;
  };
  // Results: wall impulses, the warm start of the next drift, the resting pairs.
  wall_impulse_.assign(nw, 0.0);
  wall_friction_.assign(nw, Vec3d{});
  rest_off_.assign(n_ + 1, 0u);
  for (const Contact& c : contacts_) {
    if (c.acc.n > 0.0) {
      cand_acc_[c.k] = c.acc;
      if (c.j >= n) {
        wall_impulse_[c.j - n] += c.acc.n;
        wall_friction_[c.j - n] -= c.acc.t;   // acc acts on the wall, -acc on the particle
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
  for (std::uint32_t i = 0; i < n; ++i) rest_off_[i + 1] += rest_off_[i];
  rest_adj_.resize(rest_off_[n]);
  std::vector<std::uint32_t>& fill = slot_;   // scratch cursor (slot_ is rewritten by every cluster)
  for (std::uint32_t i = 0; i < n; ++i) fill[i] = rest_off_[i];
  for (const Contact& c : contacts_)
    if (c.j < n && rests(c)) {
      rest_adj_[fill[c.i]++] = c.j;
      rest_adj_[fill[c.j]++] = c.i;
    }
  st.contact_sweeps = static_cast<std::size_t>(max_sweeps);
  prof_.contacts += std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
}

}  // namespace sluice
