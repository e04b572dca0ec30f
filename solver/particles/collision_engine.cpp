// CollisionEngine: parallel exact event-driven drift (algorithm, proof and conventions in the header).
// No fused multiply-add contraction in this file: GCC contracts a*b + c depending on the inlining
// context, so the engine and its oracle (tests/support/event_reference.cpp, same pragma) would
// round the same formula differently and could no longer be compared bit for bit.
#pragma GCC optimize("fp-contract=off")
#include "solver/particles/collision_engine.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <numbers>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include <omp.h>

#include "kernels/collision/contact_time.hpp"

namespace sluice {

namespace {

constexpr std::uint32_t kNone = std::numeric_limits<std::uint32_t>::max();
constexpr double kInf = std::numeric_limits<double>::infinity();
// Fixed block size of the deterministic floating-point sums (independent of the thread count).
constexpr std::size_t kSumBlock = 4096;
// Fewest clusters for which process_all opens a parallel region.
constexpr std::ptrdiff_t kParallelMinClusters = 64;
// process_all's prefetch stages: how many roots ahead of the one being processed (see
// prefetch_ahead). 4/2/1 and 10/6/3 were as fast within the noise (bench_collision_engine_profile,
// phi 0.3, one thread); two more stages (the neighbours' rows, then their neighbours' lines) were
// 3-8 % slower in the events phase.
constexpr std::ptrdiff_t kAheadRow = 6, kAheadRoot = 4, kAheadNeighbours = 2;

// Min-heap comparator on the total event order (time, lo, hi): true if a comes after b.
struct Later {
  template <class E>
  bool operator()(const E& a, const E& b) const noexcept {
    if (a.t != b.t) return a.t > b.t;
    if (a.lo != b.lo) return a.lo > b.lo;
    return a.hi > b.hi;
  }
};

template <class E>
inline bool before(double t, std::uint32_t lo, std::uint32_t hi, const E& b) noexcept {
  if (t != b.t) return t < b.t;
  if (lo != b.lo) return lo < b.lo;
  return hi < b.hi;
}

class Stopwatch {
 public:
  Stopwatch() : t_(omp_get_wtime()) {}
  double lap() {
    const double now = omp_get_wtime();
    const double d = now - t_;
    t_ = now;
    return d;
  }
  double split(double at) {  // lap ending at an earlier reading `at` of omp_get_wtime
    const double d = at - t_;
    t_ = at;
    return d;
  }

 private:
  double t_;
};

}  // namespace

CollisionEngine::CollisionEngine(const Domain& domain, CollisionParams params)
    : dom_(domain), mi_(domain), params_(params) {
  for (int k = 0; k < 3; ++k) {
    if (dom_.periodic(k) || (k == 2 && dom_.planar)) continue;
    Vec3d n_lo{}, n_hi{};
    n_lo[k] = 1.0;
    n_hi[k] = -1.0;
    planes_.push_back(WallPlane{n_lo, dom_.lo[k], dom_.wall});
    planes_.push_back(WallPlane{n_hi, -dom_.hi[k], dom_.wall});
    side_.push_back(records::box_side(k, false));
    side_.push_back(records::box_side(k, true));
  }
  n_box_planes_ = planes_.size();
  if (!(params_.skin_fraction > 0.0) || !(params_.skin_margin >= 1.0) || params_.max_substeps < 1 ||
      !(params_.speed_floor >= 0.0) || !(params_.max_bound_fraction > 0.0) || !(params_.neighbor_skin > 0.0) ||
      !(params_.neighbor_skin_adapt >= 1.0))
    throw std::invalid_argument(
        "CollisionParams: need skin_fraction > 0, skin_margin >= 1, speed_floor >= 0, max_bound_fraction > 0, "
        "neighbor_skin > 0, neighbor_skin_adapt >= 1, max_substeps >= 1");
}

void CollisionEngine::set_recorder(CollisionRecorder* recorder) {
  if (recorder && recorder->density() != params_.rho_p)
    throw std::invalid_argument("CollisionEngine::set_recorder: the recorder's density differs from CollisionParams::rho_p");
  rec_ = recorder;
}

void CollisionEngine::enable_logs(bool on) {
  logs_ = on;
  if (on) pp_count_.assign(n_, 0u);
}

void CollisionEngine::load(const ParticleStore& s, double t) {
  const bool same_n = n_ == s.size();
  n_ = s.size();
  rot_ = s.fields().omega;
  body_.resize(n_);
  bound_.resize(n_);
  count_.resize(n_);
  last_.resize(n_);
  touched_.resize(n_, 0u);
  visit_.resize(n_, 0u);
  spin_.resize(n_);
  saved_body_.resize(n_);
  saved_w_.resize(rot_ ? n_ : 0);
  saved_last_.resize(n_);
  saved_t_last_.resize(n_);
  parent_.resize(n_);
  emark_.resize(n_, 0u);
  rmark_.resize(n_, 0u);
  hmark_.resize(n_, 0u);
  slot_.resize(n_);
  deg_.resize(n_);
  abeg_.resize(n_);
  aend_.resize(n_);
  cpack_.resize(n_);
  flag_.resize(n_, 0);
  attempt_.resize(n_, 0u);
  cstats_.resize(n_);
  counted_.resize(n_, 0u);
  csize_.resize(n_);
  awake_.resize(n_, 0u);
  lmark_.resize(n_, 0u);
  clive_.resize(n_, 0u);
  lbeg_.resize(n_);
  lend_.resize(n_);
  if (t_last_.size() != n_) t_last_.assign(n_, -kInf);
  if (logs_) {
    if (pp_count_.size() != n_) pp_count_.assign(n_, 0u);
    saved_pp_.resize(n_);
  }
  // The Verlet list survives the drift boundary only if the store still holds exactly what the last
  // drift returned (the kicks change velocities only; anything else invalidates it).
  const bool can_reuse = same_n && list_ok_ && x_end_.size() == n_ && r_end_.size() == n_;
  bool same = can_reuse;
  const double rho = params_.rho_p;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(n_);
#pragma omp parallel for schedule(static) reduction(&& : same) if (par_)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    const double d = s.d[i];
    Body& b = body_[i];
    b.x = s.position(i);
    b.t = t;
    b.u = s.velocity(i);
    b.r = 0.5 * d;
    spin_[i].w = rot_ ? s.angular(i) : Vec3d{};
    spin_[i].m = rho * (std::numbers::pi / 6.0) * d * d * d;
    count_[i] = 0;
    last_[i] = kNone;
    if (can_reuse)  // the private copy of `same` starts true in every thread
      same = same && b.x.x == x_end_[i].x && b.x.y == x_end_[i].y && b.x.z == x_end_[i].z && b.r == r_end_[i];
  }
  list_ok_ = same;
}

[[gnu::always_inline]] inline double CollisionEngine::pair_time(std::uint32_t a, std::uint32_t b) const noexcept {
  // Both states brought to the later of the two local times; same expression as the reference.
  const Body& A = body_[a];
  const Body& B = body_[b];
  const double t0 = std::max(A.t, B.t);
  const Vec3d xa = A.x + A.u * (t0 - A.t);
  const Vec3d xb = B.x + B.u * (t0 - B.t);
  const Vec3d r = mi_(xa, xb);
  const Vec3d v = A.u - B.u;
  return t0 + collision::pair_contact_time(r, v, A.r + B.r);
}

// What a collision of p reads and writes beyond its Body (the saved state at t_k, the spin and
// mass, the TC clock, the bound), asked for when p's event is queued: a particle rarely collides
// (~6 % per sub-interval in a dense gas), so these lines are cold, and the event follows soon.
[[gnu::always_inline]] inline void CollisionEngine::prefetch_collision(std::uint32_t p) const noexcept {
  __builtin_prefetch(&spin_[p]);
  __builtin_prefetch(&saved_body_[p], 1);
  if (rot_) __builtin_prefetch(&saved_w_[p], 1);
  __builtin_prefetch(&saved_last_[p], 1);
  __builtin_prefetch(&saved_t_last_[p], 1);
  __builtin_prefetch(&t_last_[p]);
  __builtin_prefetch(&bound_[p]);
}

// What a cluster's member search and first predictions read of member q (its row bounds, its
// restore mark, its state, event counter and last partner).
[[gnu::always_inline]] inline void CollisionEngine::prefetch_member(std::uint32_t q) const noexcept {
  __builtin_prefetch(&touched_[q]);
  __builtin_prefetch(&emark_[q]);
  __builtin_prefetch(&abeg_[q]);
  __builtin_prefetch(&aend_[q]);
  __builtin_prefetch(&body_[q]);
  __builtin_prefetch(&count_[q]);
  __builtin_prefetch(&last_[q]);
}

void CollisionEngine::predict(std::uint32_t p, std::uint32_t /*r*/, Scratch& sc, double t1) {
  Event best{kInf, kNone, kNone, p, kNone, count_[p], 0u};
  const std::uint32_t lp = last_[p];
  // Edges only: any other pair cannot touch (header).
  const std::uint32_t* nb = adj_.data();
  const bool has = emark_[p] == estamp_;
  for (std::uint32_t e = has ? abeg_[p] : 0u, end = has ? aend_[p] : 0u; e < end; ++e) {
    const std::uint32_t q = nb[e];
    if (lp == q && last_[q] == p) continue;  // just collided with each other: receding
    const std::uint32_t lo = std::min(p, q), hi = std::max(p, q);
    const double tt = pair_time(lo, hi);
    if (tt <= t1 && before(tt, lo, hi, best)) {
      best.t = tt; best.lo = lo; best.hi = hi; best.other = q; best.c_other = count_[q];
    }
  }
  predict_walls(p, best, t1);
  if (best.lo != kNone) {
    if (best.hi < n_) prefetch_collision(best.other);  // p has just collided: its lines are in
    sc.heap.push_back(best);
    std::push_heap(sc.heap.begin(), sc.heap.end(), Later{});
  }
}

void CollisionEngine::predict_walls(std::uint32_t p, Event& best, double t1) const noexcept {
  const Body& b = body_[p];
  const std::uint32_t lp = last_[p];
  const std::uint32_t nw = static_cast<std::uint32_t>(planes_.size());
  for (std::uint32_t w = 0; w < nw; ++w) {
    const std::uint32_t code = static_cast<std::uint32_t>(n_) + w;
    if (lp == code) continue;  // just bounced off this wall
    const WallPlane& pl = planes_[w];
    const double gap = dot(pl.normal, b.x) - pl.offset - b.r;
    const double tt = b.t + collision::wall_contact_time(gap, dot(pl.normal, b.u));
    if (tt <= t1 && before(tt, p, code, best)) {
      best.t = tt; best.lo = p; best.hi = code; best.other = code; best.c_other = 0;
    }
  }
}

void CollisionEngine::clear_best(Scratch& sc) {
  const std::vector<std::uint32_t>& mem = sc.members;
  sc.best.resize(mem.size());
  for (std::size_t k = 0; k < mem.size(); ++k) {
    const std::uint32_t p = mem[k];
    slot_[p] = static_cast<std::uint32_t>(k);
    sc.best[k] = Event{kInf, kNone, kNone, p, kNone, count_[p], 0u};
  }
}

void CollisionEngine::push_best(Scratch& sc) {
  for (const Event& b : sc.best)
    if (b.lo != kNone) {
      prefetch_collision(b.owner);
      sc.heap.push_back(b);
      std::push_heap(sc.heap.begin(), sc.heap.end(), Later{});
    }
}

void CollisionEngine::predict_all(Scratch& sc, double t1) {
  // The first prediction of every member, as predict() would make it, but each edge's pair time
  // computed once (from its lower end) and offered to both members: pair_time(lo, hi) and the
  // exclusion rule are symmetric, and no count changes before the first event.
  const std::vector<std::uint32_t>& mem = sc.members;
  std::vector<Event>& best = sc.best;
  clear_best(sc);
  const std::uint32_t* nb = adj_.data();
  for (std::size_t k = 0; k < mem.size(); ++k) {
    const std::uint32_t p = mem[k];
    if (emark_[p] == estamp_) {
      const std::uint32_t lp = last_[p];
      for (std::uint32_t e = abeg_[p], end = aend_[p]; e < end; ++e) {
        const std::uint32_t q = nb[e];
        if (q < p) continue;  // met from q's row
        if (lp == q && last_[q] == p) continue;  // just collided with each other: receding
        const double tt = pair_time(p, q);
        if (!(tt <= t1)) continue;
        if (before(tt, p, q, best[k])) best[k] = Event{tt, p, q, p, q, count_[p], count_[q]};
        Event& bq = best[slot_[q]];
        if (before(tt, p, q, bq)) bq = Event{tt, p, q, q, p, count_[q], count_[p]};
      }
    }
    predict_walls(p, best[k], t1);
  }
  push_best(sc);
}

void CollisionEngine::predict_live(Scratch& sc, double t1) {
  // predict_all for the live members (visit_ == vstamp_) of a component: an edge between two of
  // them is computed once (from its lower end) and offered to both, an edge to a straight flyer
  // from the member's row and offered to the member only.
  const std::vector<std::uint32_t>& mem = sc.members;
  std::vector<Event>& best = sc.best;
  clear_best(sc);
  const std::uint32_t* nb = adj_.data();
  for (std::size_t k = 0; k < mem.size(); ++k) {
    const std::uint32_t p = mem[k];
    const std::uint32_t lp = last_[p];
    for (std::uint32_t e = abeg_[p], end = aend_[p]; e < end; ++e) {
      const std::uint32_t q = nb[e];
      const bool both = visit_[q] == vstamp_;
      if (both && q < p) continue;  // met from q's row
      if (lp == q && last_[q] == p) continue;  // just collided with each other: receding
      const std::uint32_t lo = std::min(p, q), hi = std::max(p, q);
      const double tt = pair_time(lo, hi);
      if (!(tt <= t1)) continue;
      if (before(tt, lo, hi, best[k])) best[k] = Event{tt, lo, hi, p, q, count_[p], count_[q]};
      if (both) {
        Event& bq = best[slot_[q]];
        if (before(tt, lo, hi, bq)) bq = Event{tt, lo, hi, q, p, count_[q], count_[p]};
      }
    }
    predict_walls(p, best[k], t1);
  }
  push_best(sc);
}

void CollisionEngine::restore(std::uint32_t p) {
  body_[p] = saved_body_[p];
  if (rot_) spin_[p].w = saved_w_[p];
  last_[p] = saved_last_[p];
  t_last_[p] = saved_t_last_[p];
  if (logs_) pp_count_[p] = saved_pp_[p];
}

void CollisionEngine::process_cluster(std::uint32_t r, Scratch& sc, double t0, double t1) {
  // Members: breadth-first search from the root along the edges (the cluster is connected by them).
  // A member that an earlier attempt in this sub-interval moved (this cluster's, or one of the
  // clusters merged into it) is restored first (to its state at its own t_i from before t_k).
  std::vector<std::uint32_t>& mem = sc.members;
  mem.clear();
  const std::uint32_t* nb = adj_.data();
  // Two members out of reach of every wall (about half the clusters of a dense gas): the root's
  // row is its one partner q and q's row is the root. Then the general path below would predict
  // the one pair time for both and no wall event (a wall farther than b + 2 eps at t_k is not
  // reached while the bound holds, as for a particle without an edge), and after that collision
  // (if any) neither predicts a pair again (they have just collided with each other), so that
  // collision is the first event: it is queued alone, without the member search and
  // predict_all, and runs through the same loop (bound check, re-predictions, broken-bound restart
  // and statistics unchanged).
  std::uint32_t pair = kNone;
  if (emark_[r] == estamp_ && aend_[r] - abeg_[r] == 1u) {
    const std::uint32_t q = nb[abeg_[r]];
    if (emark_[q] == estamp_ && aend_[q] - abeg_[q] == 1u &&
        (planes_.empty() || (!within_wall_reach(r, cpack_[r].x, 2.0 * eps_) &&
                             !within_wall_reach(q, cpack_[q].x, 2.0 * eps_))))
      pair = q;
  }
  // In a sub-interval's first round (nothing moved yet) a larger component starts with its live
  // particles only (the ends of its live edges, those with a live wall): every other member flies
  // straight and meets no wall and no other straight flyer, so it can only take part in an event
  // with a member whose flight has changed, which predicts that event along its row; it joins the
  // members at its first event (activate). The events are those of the whole component.
  const bool live = live_members_ && pair == kNone && emark_[r] == estamp_;
  if (live) {
    for (std::uint32_t k = lbeg_[r], e = lend_[r]; k < e; ++k) {
      const std::uint32_t p = live_[k];
      visit_[p] = vstamp_;
      mem.push_back(p);
      prefetch_member(p);
      __builtin_prefetch(&slot_[p], 1);
    }
  } else {
    mem.push_back(r);
    visit_[r] = vstamp_;
  }
  if (pair != kNone) {
    mem.push_back(pair);
    visit_[pair] = vstamp_;
    if (touched_[r] == stamp_) restore(r);
    if (touched_[pair] == stamp_) restore(pair);
  }
  for (std::size_t k = 0; k < mem.size() && pair == kNone && !live; ++k) {
    const std::uint32_t p = mem[k];
    if (touched_[p] == stamp_) restore(p);
    if (emark_[p] != estamp_) continue;  // no edge
    for (std::uint32_t e = abeg_[p], end = aend_[p]; e < end; ++e) {
      const std::uint32_t q = nb[e];
      if (visit_[q] != vstamp_) {
        visit_[q] = vstamp_;
        mem.push_back(q);
        // What this search and predict_all read of q, asked for now so that the members' misses
        // overlap: a redone cluster's lines are cold (the whole sub-interval ran in between), and
        // its search and predictions waited on them one by one (bench_collision_engine_profile,
        // phi 0.3, margin 1.1: member search + predict_all of the redone clusters -45 %).
        prefetch_member(q);
        __builtin_prefetch(&slot_[q], 1);
      }
    }
  }
  // The state from before the sub-interval (x_i, u_i at the particle's own t_i <= t_k) is saved on
  // a particle's first event (most members of most clusters have none).
  auto touch = [this, &mem](std::uint32_t p) {
    if (visit_[p] != vstamp_) {  // activate: a straight flyer's first event (live members only)
      visit_[p] = vstamp_;
      mem.push_back(p);
    }
    if (touched_[p] == stamp_) return;
    touched_[p] = stamp_;
    saved_body_[p] = body_[p];
    if (rot_) saved_w_[p] = spin_[p].w;
    saved_last_[p] = last_[p];
    saved_t_last_[p] = t_last_[p];
    if (logs_) saved_pp_[p] = pp_count_[p];
  };
  sc.largest = std::max(sc.largest, mem.size());
  ++sc.processed;
  // The attempt number only tags staged records (a miss per cluster on attempt_ otherwise).
  const std::uint32_t attempt = (logs_ || rec_) ? ++attempt_[r] : 0u;
  const std::size_t rec_w0 = sc.rec_wall.size(), rec_p0 = sc.rec_pair.size();

  std::vector<Event>& heap = sc.heap;
  heap.clear();
  if (live) {
    predict_live(sc, t1);
  } else if (pair == kNone) {
    predict_all(sc, t1);
  } else {
    const std::uint32_t i = std::min(r, pair), j = std::max(r, pair);
    if (!(last_[i] == j && last_[j] == i)) {  // else receding: no event at all (predict_all's rule)
      const double tt = pair_time(i, j);
      if (tt <= t1) {
        prefetch_collision(i);
        prefetch_collision(j);
        heap.push_back(Event{tt, i, j, i, j, count_[i], count_[j]});
      }
    }
  }
  const std::size_t cap = params_.max_events_per_step ? params_.max_events_per_step : 1000 * n_ + 1000;
  const double tc = params_.tc;
  ClusterStats cs;
  // Displacement bound of the cluster assumption; false (and the need recorded) if q breaks it.
  // The displacement is from x_q(t_k) as the edge filter saw it (cpack_, same unwrapped frame as
  // body_: nothing wraps before the drift's end).
  bool broken = false;
  auto within = [&](std::uint32_t q) {
    const Body& b = body_[q];
    const Vec3d ub = b.u - w_;  // in the moving frame
    const double need = norm(b.x - w_ * (b.t - t0) - cpack_[q].x) + norm(ub) * (t1 - b.t);
    if (need <= bound_[q]) return true;
    sc.violations.push_back(Violation{q, need + norm(ub) * (b.t - t0)});
    broken = true;
    return false;
  };
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), Later{});
    const Event e = heap.back();
    heap.pop_back();
    if (count_[e.owner] != e.c_owner) continue;  // superseded by a newer prediction of the owner
    const bool wall = e.hi >= n_;
    if (!wall && count_[e.other] != e.c_other) {  // partner changed: predict the owner again
      predict(e.owner, r, sc, t1);
      continue;
    }
    if (++cs.events > cap) {
      sc.overflow = true;
      return;
    }
    const double te = e.t;
    if (wall) {
      const std::uint32_t p = e.lo;
      const std::uint32_t w = e.hi - static_cast<std::uint32_t>(n_);
      touch(p);
      Body& b = body_[p];
      Spin& bs = spin_[p];
      b.x = b.x + b.u * (te - b.t);
      b.t = te;
      const WallPlane& pl = planes_[w];
      collision::Material mat = pl.mat;
      const Vec3d n = -pl.normal;  // from the particle towards the wall
      // Slower than contact_speed: an enduring contact closing, not an impact (e = 0, not counted).
      const bool slow = params_.contact_speed > 0.0 && dot(b.u, n) < params_.contact_speed;
      // The TC rule first: an e = 0 contact right after another collision would collapse too.
      if (tc > 0.0 && te - t_last_[p] < tc) {
        mat.e = 1.0;
        ++cs.tc;
      } else if (slow) {
        mat.e = 0.0;
      }
      // Positions are wrapped only at the end of the drift; what is recorded is in the box.
      const Vec3d xw = (logs_ || rec_) ? dom_.wrap(b.x) : b.x;
      if (logs_ && !slow) {
        const double vn = dot(b.u, n);
        const double vt = norm(b.u - vn * n);
        sc.impacts.push_back(TaggedImpact{WallImpact{ids_[p], te, xw, static_cast<int>(w), vn, vt,
                                                     std::atan2(vn, vt) * (180.0 / std::numbers::pi), bs.m},
                                          r, attempt});
      }
      const collision::Delta d = collision::collide_wall(n, b.u, bs.w, b.r, Vec3d{}, mat);
      if (rec_ && !slow && d.regime != collision::Regime::none) {  // b.u is still the pre-collision velocity
        const double vn = dot(b.u, n);
        const double vt = norm(b.u - vn * n);
        sc.rec_wall.push_back(records::WallImpact{te, xw, vn, vt, std::atan2(vn, vt), ids_[p], bs.m, side_[w]});
      }
      b.u += d.du1;
      if (rot_) bs.w += d.dw1;
      if (d.regime != collision::Regime::none) ++(slow ? cs.contact : cs.wall);
      ++count_[p];
      last_[p] = e.hi;
      t_last_[p] = te;
      if (!within(p)) break;
      if (wake(p, sc)) {  // its resting pairs become edges: a local restart
        broken = true;
        break;
      }
      predict(p, r, sc, t1);
    } else {
      const std::uint32_t i = e.lo, j = e.hi;
      touch(i);
      touch(j);
      Body& a = body_[i];
      Body& b = body_[j];
      Spin& as = spin_[i];
      Spin& bs = spin_[j];
      a.x = a.x + a.u * (te - a.t);
      a.t = te;
      b.x = b.x + b.u * (te - b.t);
      b.t = te;
      collision::Material mat = params_.pp;
      const Vec3d r12 = mi_(b.x, a.x);
      const Vec3d n = r12 * (1.0 / norm(r12));
      const bool slow = params_.contact_speed > 0.0 && dot(a.u - b.u, n) < params_.contact_speed;
      if (tc > 0.0 && (te - t_last_[i] < tc || te - t_last_[j] < tc)) {
        mat.e = 1.0;
        ++cs.tc;
      } else if (slow) {
        mat.e = 0.0;
      }
      const collision::Delta d = collision::collide_pair(n, a.u, as.w, a.r, as.m, b.u, bs.w, b.r, bs.m, mat);
      if (rec_ && !slow && d.regime != collision::Regime::none) {  // a.u, b.u are still pre-collision
        const Vec3d g = a.u - b.u;
        const double vn = dot(g, n);
        const double vt = norm(g - vn * n);
        sc.rec_pair.push_back(records::PairImpact{te, std::min(ids_[i], ids_[j]), std::max(ids_[i], ids_[j]), vn, vt,
                                                  std::atan2(vn, vt)});
      }
      a.u += d.du1;
      b.u += d.du2;
      if (rot_) {
        as.w += d.dw1;
        bs.w += d.dw2;
      }
      if (d.regime != collision::Regime::none && slow) {
        ++cs.contact;
      } else if (d.regime != collision::Regime::none) {
        ++cs.pp;
        if (logs_) {
          ++pp_count_[i];
          ++pp_count_[j];
        }
      }
      ++count_[i];
      ++count_[j];
      last_[i] = j;
      last_[j] = i;
      t_last_[i] = te;
      t_last_[j] = te;
      const bool ok_i = within(i), ok_j = within(j);
      if (!ok_i || !ok_j) break;
      const bool woke_i = wake(i, sc), woke_j = wake(j, sc);
      if (woke_i || woke_j) {  // their resting pairs become edges: a local restart
        broken = true;
        break;
      }
      predict(i, r, sc, t1);
      predict(j, r, sc, t1);
    }
  }
  if (broken) {  // local restart: back to the states before t_k; the caller raises the bound and merges
    for (const std::uint32_t p : mem)
      if (touched_[p] == stamp_) restore(p);
    sc.failed.push_back(r);
    if (rec_) {  // this attempt's records are void
      sc.rec_wall.resize(rec_w0);
      sc.rec_pair.resize(rec_p0);
    }
    return;
  }
  cstats_[r] = cs;
  counted_[r] = stamp_;
  sc.done.add(cs);
  if (rec_ && (sc.rec_wall.size() != rec_w0 || sc.rec_pair.size() != rec_p0))
    sc.rec_segs.push_back(RecordSegment{r, attempt, rec_w0, sc.rec_wall.size(), rec_p0, sc.rec_pair.size()});
}

// Always inlined (also prefetch_collision): out of line, GCC finds such a function free of side
// effects (loads and prefetches only) and drops the call.
[[gnu::always_inline]] inline void CollisionEngine::prefetch_ahead(const std::uint32_t* roots, std::ptrdiff_t c,
                                                                   std::ptrdiff_t end) const noexcept {
  // The clusters are latency-bound: each reads a few scattered lines per member (most clusters
  // have 2-4 members and no event), and the member search can only ask for a member's lines once
  // it has read the row that names it. So the lines of the clusters a few roots ahead are asked
  // for in three stages, each reading only what the previous stage (a cluster earlier) brought in:
  // the root's row bounds, then the root's own lines and its row, then its neighbours' lines.
  const std::uint32_t* nb = adj_.data();
  if (c + kAheadRow < end) {
    const std::uint32_t r = roots[c + kAheadRow];
    __builtin_prefetch(&emark_[r]);
    __builtin_prefetch(&abeg_[r]);
    __builtin_prefetch(&aend_[r]);
  }
  if (c + kAheadRoot < end) {
    const std::uint32_t r = roots[c + kAheadRoot];
    __builtin_prefetch(&body_[r]);
    __builtin_prefetch(&touched_[r]);
    __builtin_prefetch(&visit_[r], 1);
    __builtin_prefetch(&last_[r]);
    __builtin_prefetch(&count_[r]);
    __builtin_prefetch(&cstats_[r], 1);
    __builtin_prefetch(&counted_[r], 1);
    if (emark_[r] == estamp_) __builtin_prefetch(nb + abeg_[r]);
  }
  if (c + kAheadNeighbours < end) {
    const std::uint32_t r = roots[c + kAheadNeighbours];
    if (emark_[r] == estamp_) {
      for (std::uint32_t e = abeg_[r], e1 = std::min(aend_[r], abeg_[r] + 4u); e < e1; ++e) {
        const std::uint32_t q = nb[e];
        prefetch_member(q);
        __builtin_prefetch(&visit_[q], 1);
      }
    }
  }
}

void CollisionEngine::process_all(const std::vector<std::uint32_t>& roots, double t0, double t1) {
  for (Scratch& sc : scratch_) {
    sc.failed.clear();
    sc.violations.clear();
    sc.wakes.clear();
  }
  // A local-restart round has a few (merged, larger) clusters: below kParallelMinClusters it runs
  // on one thread (a parallel region per round costs a scheduler time slice whenever the machine
  // is loaded; at phi 0.3 a sub-interval's first round has ~130 clusters and the later ones a few:
  // with 64 the first runs on the team, which took the restarts phase from 8.1-9.2 to 6.2-6.9 ms
  // per drift on 2 threads in a quiet window, the same as with 16 and one region fewer per round), and
  // rounds of a few thousand are dealt one cluster at a time for balance; larger ones in chunks of
  // 128 consecutive roots (neighbouring clusters share cache lines of the per-particle arrays:
  // chunks of 16 cost 7-10 % more in the events phase on 2 threads). The
  // result is the same either way (independent clusters).
  // Owner first: the roots (ascending index, but for a few appended at the end) are cut into one
  // contiguous range per thread, like link_edges' blocks, so that a thread mostly works on the
  // particles whose sync and edge rows it handled (their cache lines are in its own cache, not
  // dirty in the other core's, and the next sync finds them there too); a thread that has
  // finished its range takes chunks from the others'. With a plain dynamic schedule each thread
  // got interleaved chunks of both halves: on 2 threads (phi 0.3, N = 1e5) the events phase took
  // 15-17 % longer and the next sync 25-30 % longer.
  const std::ptrdiff_t nr = static_cast<std::ptrdiff_t>(roots.size());
  const std::ptrdiff_t chunk = nr >= 4096 ? 128 : 1;
  if (!(par_ && nr >= kParallelMinClusters)) {
    Scratch& sc = scratch_[0];
    for (std::ptrdiff_t c = 0; c < nr; ++c) {
      prefetch_ahead(roots.data(), c, nr);
      process_cluster(roots[static_cast<std::size_t>(c)], sc, t0, t1);
    }
    return;
  }
  struct alignas(64) Range {
    std::atomic<std::ptrdiff_t> next{0};
    std::ptrdiff_t end = 0;
  };
  const int tmax = omp_get_max_threads();
  std::vector<Range> rg(static_cast<std::size_t>(tmax));
  for (int t = 0; t < tmax; ++t) {
    rg[static_cast<std::size_t>(t)].next.store(nr * t / tmax, std::memory_order_relaxed);
    rg[static_cast<std::size_t>(t)].end = nr * (t + 1) / tmax;
  }
#pragma omp parallel
  {
    const int tid = omp_get_thread_num();
    Scratch& sc = scratch_[static_cast<std::size_t>(tid)];
    for (int k = 0; k < tmax; ++k) {
      Range& r = rg[static_cast<std::size_t>((tid + k) % tmax)];
      for (;;) {
        const std::ptrdiff_t c0 = r.next.fetch_add(chunk, std::memory_order_relaxed);
        if (c0 >= r.end) break;
        const std::ptrdiff_t c1 = std::min(r.end, c0 + chunk);
        for (std::ptrdiff_t c = c0; c < c1; ++c) {
          prefetch_ahead(roots.data(), c, c1);
          process_cluster(roots[static_cast<std::size_t>(c)], sc, t0, t1);
        }
      }
    }
  }
}

void CollisionEngine::rebuild_list(double bmax) {
  // Adaptive factor (CollisionParams::neighbor_skin_adapt) from the age of the list it replaces, in
  // drifts: 0 or 1, it died in the drift that built it or the next (a list rebuilt every drift
  // costs more than the longer rows of a larger skin); 2 or more, it lasted long.
  if (list_ok_) {
    const std::uint32_t age = dstamp_ - list_dstamp_;
    if (age <= 1) skin_adapt_ = std::min(params_.neighbor_skin_adapt, 1.25 * skin_adapt_);
    else skin_adapt_ = std::max(1.0, skin_adapt_ / 1.25);
  }
  list_dstamp_ = dstamp_;
  // Skin: the configured one, but at least 4 b_max so that the list lasts more than one sub-interval.
  const double skin =
      std::max(params_.neighbor_skin * skin_scale_ * skin_adapt_ * 2.0 * r_max_, 4.0 * (bmax + 2.0 * eps_));
  // Built from x_i(t_k) (cpack_, filled by prepare; unwrapped: the cell grid bins a coordinate
  // outside the box by its image, and the pair test is the minimum image).
  f_ = Vec3d{};  // the build positions are the frame's origin
  nl_.build(dom_, n_, skin, [this](std::size_t i) { return cpack_[i].x; },
            [this](std::size_t i) { return body_[i].r; }, par_, NeighborList::Rows::upper);
  x_build_.resize(n_);
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(n_);
#pragma omp parallel for schedule(static) if (par_)
  for (std::ptrdiff_t i = 0; i < n; ++i) x_build_[i] = cpack_[i].x;
  list_ok_ = true;
  ++prof_.list_builds;
  // D = 0 now and b_i + 2 eps <= S / 4: nobody is hot.
  ++hstamp_;
  hot_.clear();
}

void CollisionEngine::find_hot_edges() {
  // Edges (gap(t_k) < b_i + b_j + 2 eps, from cpack_) with a hot end that the Verlet list does not
  // hold. A hot particle p against the others: every edge partner q that is not hot has
  // D_q + b_q + 2 eps <= S / 2, so |x_p(t_k) - x_q^B| < 2 R_max + b_p + S / 2 <= 2 R_max + S, the
  // reach of the list's cell list (b_p <= S / 2, checked by prepare), and q is among the build
  // positions of the 27 cells around x_p(t_k). Hot against hot: all pairs (few). Sequential and
  // in a fixed order (the order of hot_, which is ascending, then ascending rows).
  hot_edges_.clear();
  if (hot_.empty()) return;
  const Packed* cp = cpack_.data();
  const double eps2 = 2.0 * eps_;
  const CellList& cl = nl_.cells();
  auto edge = [&](std::uint32_t p, std::uint32_t q) {
    if (!edge_to(cp[p].x, cp[p].c + eps2, cp[q]) || resting(p, q)) return;
    const std::uint32_t lo = std::min(p, q), hi = std::max(p, q);
    if (!nl_.lists(lo, hi)) hot_edges_.push_back(static_cast<std::uint64_t>(lo) << 32 | hi);
  };
  // Hot against hot: both bounds are <= S / 2 - 2 eps, so an edge is closer than 2 R_max + S at
  // t_k, within the 27 cells of the same grid around x_p(t_k); the hot particles are sorted by
  // that cell (cell << 32 | index) and each cell's range is found by binary search.
  hot_cells_.clear();
  for (const std::uint32_t p : hot_)
    hot_cells_.push_back(static_cast<std::uint64_t>(cl.cell_of_point(cp[p].x - f_)) << 32 | p);
  std::sort(hot_cells_.begin(), hot_cells_.end());
  for (const std::uint64_t hc : hot_cells_) {
    const std::uint32_t p = static_cast<std::uint32_t>(hc);
    cl.for_each_near(cp[p].x - f_, [&](std::uint32_t q, const CellList::Packed&) {
      if (hmark_[q] != hstamp_) edge(p, q);
    });
    cl.for_each_stencil_cell(static_cast<std::uint32_t>(hc >> 32), [&](std::uint32_t c) {
      auto it = std::lower_bound(hot_cells_.begin(), hot_cells_.end(), static_cast<std::uint64_t>(c) << 32);
      for (; it != hot_cells_.end() && (*it >> 32) == c; ++it) {
        const std::uint32_t q = static_cast<std::uint32_t>(*it);
        if (q > p) edge(p, q);  // each hot pair once
      }
    });
  }
  prof_.hot += hot_.size();
  prof_.hot_edges += hot_edges_.size();
}

namespace {

// Concurrent union-find on parent[] (every entry starts as its own index). A node's parent is
// always smaller than the node: a root is only ever linked (by compare-and-swap, so it must still
// be a root) under a smaller root, and path halving replaces a parent by the grandparent. Hence
// the minimum of every component is never linked and, once every union has returned, every
// component is one tree whose root is its smallest index, whatever the number of threads and the
// interleaving of the unions (the labels are canonical, bitwise thread-count independent).
inline std::uint32_t uf_find(std::uint32_t* parent, std::uint32_t a) noexcept {
  for (;;) {
    std::atomic_ref<std::uint32_t> pa(parent[a]);
    const std::uint32_t p = pa.load(std::memory_order_acquire);
    if (p == a) return a;
    const std::uint32_t g = std::atomic_ref<std::uint32_t>(parent[p]).load(std::memory_order_acquire);
    // Halving: g is an ancestor of a (ancestors only accumulate), so any interleaved write to
    // parent[a] is replaced by another ancestor, smaller than a.
    if (g != p) pa.store(g, std::memory_order_release);
    a = g;
  }
}

inline void uf_unite(std::uint32_t* parent, std::uint32_t a, std::uint32_t b) noexcept {
  for (;;) {
    std::uint32_t ra = uf_find(parent, a), rb = uf_find(parent, b);
    if (ra == rb) return;
    if (ra > rb) std::swap(ra, rb);
    std::uint32_t expect = rb;  // link the larger root under the smaller one, if still a root
    if (std::atomic_ref<std::uint32_t>(parent[rb]).compare_exchange_strong(expect, ra, std::memory_order_acq_rel))
      return;
  }
}

// Ascending sort of one adjacency row: rows are short (a few entries), where insertion sort
// beats a call to std::sort.
inline void sort_row(std::uint32_t* a, std::uint32_t d) noexcept {
  if (d > 16) {
    std::sort(a, a + d);
    return;
  }
  for (std::uint32_t k = 1; k < d; ++k) {
    const std::uint32_t v = a[k];
    std::uint32_t m = k;
    for (; m > 0 && a[m - 1] > v; --m) a[m] = a[m - 1];
    a[m] = v;
  }
}

}  // namespace

bool CollisionEngine::collect_hot(double bmax, const PrepArgs& pa, std::size_t nt) {
  ++hstamp_;
  hot_.clear();
  for (std::size_t t = 0; t < nt; ++t)
    for (const std::uint32_t p : scratch_[t].hot) mark_hot(p);
  return pa.have && hot_.size() <= hot_cap_ && bmax + pa.eps2 <= pa.half_skin;
}

inline double CollisionEngine::prepare_one(std::size_t i, const PrepArgs& a, std::vector<std::uint32_t>& hot) {
  // x_i(t_k) on the fly: the particle keeps its own state (x_i, u_i, t_i); only the rare
  // wrap-reach fallback (advance, see the header) synchronises it at t_k and wraps it.
  Body& b = body_[i];
  Vec3d xk;
  if (a.advance) {
    b.x = b.x + b.u * (a.tk - b.t);
    b.t = a.tk;
    b.x = dom_.wrap(b.x);
    xk = b.x;
  } else {
    xk = b.x + b.u * (a.tk - b.t);
  }
  const double bi = a.h * std::max(a.lo, norm(b.u - a.w) + a.add);
  bound_[i] = bi;
  parent_[i] = static_cast<std::uint32_t>(i);  // the edge graph's reset (link_edges)
  deg_[i] = 0;
  csize_[i] = 0;
  cpack_[i] = Packed{xk, b.r + bi};
  if (a.have && norm(mi_(xk - a.f, x_build_[i])) + bi + a.eps2 > a.half_skin) hot.push_back(static_cast<std::uint32_t>(i));
  return bi;
}

// Whether particle i (at xi) can reach one of the planes within its displacement bound plus the
// contact tolerance eps2 over the sub-interval (then it is a singleton cluster for the wall events).
bool CollisionEngine::within_wall_reach(std::uint32_t i, const Vec3d& xi, double eps2) const noexcept {
  // The bound holds in the moving frame: towards a plane the particle moves at most b + h |w . n|.
  const double reach = bound_[i] + eps2;
  const double ri = body_[i].r;
  for (const WallPlane& pl : planes_)
    if (dot(pl.normal, xi) - pl.offset - ri < reach + h_ * std::abs(dot(pl.normal, w_))) return true;
  return false;
}

bool CollisionEngine::link_edges(const PrepArgs* pa) {
  // The edge graph of the sub-interval, built in one OpenMP region in which thread t of T owns
  // the contiguous block of rows [t n / T, (t + 1) n / T) throughout and is the only one to write
  // the degrees, rows and component sizes of its block's particles (parent_ is the identity and
  // deg_, csize_ are zero on entry: prepare() or reset_graph() reset them):
  //  1. edge filter over the block's half rows: edge (i, q), q > i, if gap(t_k) < b_i + b_j + 2 eps,
  //     positions at t_k (cpack_: x_i(t_k), R_i + b_i, filled by prepare); each edge is united at
  //     once (concurrent union-find above) and counted in its block's degrees; an edge whose q
  //     lies in a later block (few, at the block boundaries, when the store is sorted by cell) is also listed
  //     as a cross edge. Wall candidates: particles that could reach a plane within the
  //     sub-interval (gap < b + 2 eps; a particle without an event flies straight and moves at
  //     most h |u| <= b);
  //  2. (barrier: every union is done) the earlier blocks' cross edges counted in this block's
  //     degrees; labels flattened (parent_ = root = smallest index of the component), component
  //     sizes counted (a member whose root lies in an earlier block is listed for that block),
  //     rows laid out relative to the block, roots (label == own index) collected in index order;
  //  3. (barrier) the other blocks' members counted in this block's roots' sizes; rows made
  //     absolute (block offsets from the degree sums); both entries of every edge written by the
  //     owner of their row (the block's edges, the earlier blocks' cross edges), and the rows
  //     sorted: ascending index order for any thread count. Two barriers in all.
  // label_clusters then concatenates the blocks' roots (ascending index) and wall candidates.
  const std::uint32_t* nb = nl_.data();
  const Packed* cp = cpack_.data();
  const double eps2 = 2.0 * eps_;
  const std::size_t nw = planes_.size();
  ++estamp_;
  const std::uint32_t stamp = estamp_;
  std::uint32_t* parent = parent_.data();
  std::uint32_t* deg = deg_.data();
  std::uint32_t* csize = csize_.data();
  std::uint32_t* abeg = abeg_.data();
  std::uint32_t* aend = aend_.data();
  const std::size_t nn = n_;
  int nteam = 1;
  bool linked = true;
  // Live marks (live_pair, live_wall; atomic stores of one value: another block may mark a
  // partner), then the live components (clive_ at the root), which alone label_clusters lists.
  const std::uint32_t ls = ++lstamp_;
  std::uint32_t* lmark = lmark_.data();
  std::uint32_t* clive = clive_.data();
#pragma omp parallel if (par_)
  {
    const int tid = omp_get_thread_num(), nt = omp_get_num_threads();
    Scratch& sc = scratch_[static_cast<std::size_t>(tid)];
    auto block = [nn, nt](int b) {
      return static_cast<std::uint32_t>(nn * static_cast<std::size_t>(b) / static_cast<std::size_t>(nt));
    };
    const std::uint32_t i0 = block(tid), i1 = block(tid + 1);
    if (pa) {
      // 0. The fused prepare (x(t_k), bounds, hot test): this block's particles, by the thread that filters their rows
      //    next (no separate region, and cpack_, deg_, parent_ of the block stay in its cache).
      //    b_max is a maximum (exact in any order); the blocks are contiguous and ascending in
      //    tid, so hot_ collected in thread order is ascending, as in prepare.
      sc.hot.clear();
      double bm = 0.0;
      for (std::uint32_t i = i0; i < i1; ++i) bm = std::max(bm, prepare_one(i, *pa, sc.hot));
      sc.bmax = bm;
#pragma omp barrier
#pragma omp single
      {
        double bmax = 0.0;
        for (int t = 0; t < nt; ++t) bmax = std::max(bmax, scratch_[static_cast<std::size_t>(t)].bmax);
        fused_bmax_ = bmax;
        // Not linked if the list must be rebuilt or the wrap-reach fallback must synchronise.
        linked = collect_hot(bmax, *pa, static_cast<std::size_t>(nt)) && bmax <= pa->wrap_left;
        t_prep_end_ = omp_get_wtime();
        if (linked) find_hot_edges();
      }  // implicit barrier: every thread sees linked, hot_edges_ and the whole cpack_
    }
    if (linked) {
      sc.edges.clear();
      sc.cross.clear();
      sc.wallc.clear();
      sc.roots.clear();
      sc.rroots.clear();
      for (std::uint32_t i = i0; i < i1; ++i) {
        const Vec3d xi = cp[i].x;
        const double ci = cp[i].c + eps2;
        for (std::uint32_t e = nl_.half_begin(i), end = nl_.end(i); e < end; ++e) {
          const std::uint32_t q = nb[e];
          if (edge_to(xi, ci, cp[q]) && !resting(i, q)) {
            const std::uint64_t pr = static_cast<std::uint64_t>(i) << 32 | q;
            sc.edges.push_back(pr);
            uf_unite(parent, i, q);
            ++deg[i];
            if (q < i1) ++deg[q];
            else sc.cross.push_back(pr);
            if (live_pair(i, q, eps2)) {
              std::atomic_ref<std::uint32_t>(lmark[i]).store(ls, std::memory_order_relaxed);
              std::atomic_ref<std::uint32_t>(lmark[q]).store(ls, std::memory_order_relaxed);
            }
          }
        }
        if (nw && within_wall_reach(i, xi, eps2) && live_wall(i, xi, eps2)) {
          sc.wallc.push_back(i);
          std::atomic_ref<std::uint32_t>(lmark[i]).store(ls, std::memory_order_relaxed);
        }
      }
      for (const std::uint64_t pr : hot_edges_) {  // the hot edges whose lower end is in this block
        const std::uint32_t i = static_cast<std::uint32_t>(pr >> 32), q = static_cast<std::uint32_t>(pr);
        if (i < i0 || i >= i1) continue;
        if (live_pair(i, q, eps2)) {
          std::atomic_ref<std::uint32_t>(lmark[i]).store(ls, std::memory_order_relaxed);
          std::atomic_ref<std::uint32_t>(lmark[q]).store(ls, std::memory_order_relaxed);
        }
        sc.edges.push_back(pr);
        uf_unite(parent, i, q);
        ++deg[i];
        if (q < i1) ++deg[q];
        else sc.cross.push_back(pr);
      }
#pragma omp barrier
      if (tid == 0) {
        std::size_t total = 0;
        for (int t = 0; t < nt; ++t) total += scratch_[static_cast<std::size_t>(t)].edges.size();
        adj_.resize(2 * total);  // nobody touches adj_ before the next barrier
        nteam = nt;
      }
      for (int t = 0; t < tid; ++t)
        for (const std::uint64_t pr : scratch_[static_cast<std::size_t>(t)].cross) {
          const std::uint32_t q = static_cast<std::uint32_t>(pr);
          if (q >= i0 && q < i1) ++deg[q];
        }
      std::uint32_t run = 0;
      for (std::uint32_t i = i0; i < i1; ++i) {
        if (deg[i] == 0) continue;
        emark_[i] = stamp;
        const std::uint32_t root = uf_find(parent, i);
        std::atomic_ref<std::uint32_t>(parent[i]).store(root, std::memory_order_relaxed);
        if (std::atomic_ref<std::uint32_t>(lmark[i]).load(std::memory_order_relaxed) == ls)
          std::atomic_ref<std::uint32_t>(clive[root]).store(ls, std::memory_order_relaxed);
        if (root >= i0) ++csize[root];
        else sc.rroots.push_back(root);
        abeg[i] = aend[i] = run;
        run += deg[i];
        if (root == i) sc.roots.push_back(i);
      }
      sc.deg_sum = run;
#pragma omp barrier
      std::uint32_t base = 0;
      for (int t = 0; t < tid; ++t) base += scratch_[static_cast<std::size_t>(t)].deg_sum;
      for (int t = tid + 1; t < nt; ++t)
        for (const std::uint32_t r : scratch_[static_cast<std::size_t>(t)].rroots)
          if (r >= i0 && r < i1) ++csize[r];
      std::uint32_t largest = 0;
      for (const std::uint32_t r : sc.roots) largest = std::max(largest, csize[r]);
      sc.largest_c = largest;
      // Every write below goes to a row of this block (cursors relative to the block's offset), so
      // no barrier is needed before the rows are made absolute and sorted.
      std::uint32_t* adj = adj_.data();
      std::uint32_t* ab = adj + base;
      for (const std::uint64_t pr : sc.edges) {
        const std::uint32_t a = static_cast<std::uint32_t>(pr >> 32), q = static_cast<std::uint32_t>(pr);
        ab[aend[a]++] = q;
        if (q < i1) ab[aend[q]++] = a;
      }
      for (int t = 0; t < tid; ++t)
        for (const std::uint64_t pr : scratch_[static_cast<std::size_t>(t)].cross) {
          const std::uint32_t a = static_cast<std::uint32_t>(pr >> 32), q = static_cast<std::uint32_t>(pr);
          if (q >= i0 && q < i1) ab[aend[q]++] = a;
        }
      for (std::uint32_t i = i0; i < i1; ++i) {
        const std::uint32_t d = deg[i];
        if (d == 0) continue;
        abeg[i] += base;
        aend[i] += base;
        if (d > 1) sort_row(adj + abeg[i], d);
      }
    }  // linked
  }
  if (!linked) return false;
  team_ = nteam;
  std::size_t total = 0;
  for (int t = 0; t < nteam; ++t) total += scratch_[static_cast<std::size_t>(t)].edges.size();
  // The edges themselves are not kept: local restarts append theirs to epairs_ (add_edges).
  epairs_.clear();
  prof_.edges += total;
  return true;
}

std::size_t CollisionEngine::label_clusters() {
  // The clusters to process: every component of link_edges' graph (its root: ascending index,
  // block after block), then every wall candidate without an edge; and the largest component.
  // Live components only (link_edges marked them); the wall candidates were kept only if live.
  roots_.clear();
  std::uint32_t largest = 0;
  for (int t = 0; t < team_; ++t) {
    const Scratch& sc = scratch_[static_cast<std::size_t>(t)];
    for (const std::uint32_t r : sc.roots)
      if (clive_[r] == lstamp_) {
        roots_.push_back(r);
        rmark_[r] = estamp_;
      }
    largest = std::max(largest, sc.largest_c);
  }
  for (int t = 0; t < team_; ++t)
    for (const std::uint32_t p : scratch_[static_cast<std::size_t>(t)].wallc)
      if (emark_[p] != estamp_) {
        roots_.push_back(p);
        rmark_[p] = estamp_;
      }
  // The processing order does not matter (independent clusters).
  return std::max<std::size_t>(largest, 1);
}

// One thread (par_ false): the edge graph of the engine before the parallel build, serial in
// O(edges): the same components and labels (root = smallest index), the rows in edge order and the
// roots in first-edge order instead of ascending (neither order changes a result: clusters are
// independent, and every event choice is a minimum in the total event order). It leaves parent_
// as the identity outside the graph (prepare resets it before every link_edges anyway).
void CollisionEngine::link_edges_serial() {
  // Edge: gap(t_k) < b_i + b_j + 2 eps, positions at t_k (cpack_: x_i(t_k), R_i + b_i, filled by
  // prepare). Each thread collects the edges of its static block of rows; the blocks are
  // contiguous and in thread order, so the concatenation is in row order for any thread count.
  // Wall candidates: particles that could reach a plane within the sub-interval (gap < b + 2 eps;
  // a particle without an event flies straight and moves at most h |u| <= b).
  const std::uint32_t* nb = nl_.data();
  const Packed* cp = cpack_.data();
  const double eps2 = 2.0 * eps_;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(n_);
  const std::size_t nw = planes_.size();
  for (Scratch& sc : scratch_) {
    sc.edges.clear();
    sc.wallc.clear();
  }
  // Live marks (live_pair, live_wall): written only for the row's own particle i and, through an
  // atomic store of the same value, for its partner q (another thread's row may mark q too).
  const std::uint32_t ls = ++lstamp_;
  std::uint32_t* lmark = lmark_.data();
#pragma omp parallel if (par_)
  {
    Scratch& sc = scratch_[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(static)
    for (std::ptrdiff_t ii = 0; ii < n; ++ii) {
      const std::uint32_t i = static_cast<std::uint32_t>(ii);
      const Vec3d xi = cp[i].x;
      const double ci = cp[i].c + eps2;
      for (std::uint32_t e = nl_.half_begin(i), end = nl_.end(i); e < end; ++e) {
        const std::uint32_t q = nb[e];
        if (edge_to(xi, ci, cp[q]) && !resting(i, q)) sc.edges.push_back(static_cast<std::uint64_t>(i) << 32 | q);
      }
      if (nw && within_wall_reach(i, xi, eps2)) {
        sc.wallc.push_back(i);
        if (live_wall(i, xi, eps2)) std::atomic_ref<std::uint32_t>(lmark[i]).store(ls, std::memory_order_relaxed);
      }
    }
  }
  epairs_.clear();
  wallc_.clear();
  // Grown geometrically: an insert into a cleared vector reserves exactly what it needs, and would
  // reallocate at every new largest count.
  std::size_t ne_all = hot_edges_.size(), nw_c = 0;
  for (const Scratch& sc : scratch_) {
    ne_all += sc.edges.size();
    nw_c += sc.wallc.size();
  }
  if (ne_all > epairs_.capacity()) epairs_.reserve(std::max(ne_all, 2 * epairs_.capacity()));
  if (nw_c > wallc_.capacity()) wallc_.reserve(std::max(nw_c, 2 * wallc_.capacity()));
  for (std::size_t t = 0; t < scratch_.size(); ++t) {
    epairs_.insert(epairs_.end(), scratch_[t].edges.begin(), scratch_[t].edges.end());
    wallc_.insert(wallc_.end(), scratch_[t].wallc.begin(), scratch_[t].wallc.end());
  }
  epairs_.insert(epairs_.end(), hot_edges_.begin(), hot_edges_.end());
  prof_.edges += epairs_.size();
  // The live edges, in a pass of their own: the partners' states are scattered, so they are asked
  // for a few edges ahead (in the filter loop each waited on its miss).
  constexpr std::size_t ahead = 8;
  const std::size_t ne = epairs_.size();
  for (std::size_t k = 0; k < ne; ++k) {
    if (k + ahead < ne) {
      const std::uint32_t qa = static_cast<std::uint32_t>(epairs_[k + ahead]);
      __builtin_prefetch(&body_[qa]);
      __builtin_prefetch(&cpack_[qa]);
    }
    const std::uint32_t i = static_cast<std::uint32_t>(epairs_[k] >> 32), q = static_cast<std::uint32_t>(epairs_[k]);
    if (live_pair(i, q, eps2)) lmark[i] = lmark[q] = ls;
  }
}

std::size_t CollisionEngine::label_clusters_serial() {
  // The edge graph of epairs_ as adjacency rows (abeg_, aend_, adj_) of the particles that have
  // an edge (emark_ == estamp_), its connected components by union-find (root = smallest index:
  // the larger root is linked under the smaller), and the clusters to process: every component,
  // and every wall candidate without an edge. O(edges), serial: far fewer edges than particles.
  ++estamp_;
  involved_.clear();
  std::uint32_t* parent = parent_.data();
  auto find = [parent](std::uint32_t a) {
    while (parent[a] != a) {
      parent[a] = parent[parent[a]];
      a = parent[a];
    }
    return a;
  };
  for (const std::uint64_t pr : epairs_) {
    const std::uint32_t ab[2] = {static_cast<std::uint32_t>(pr >> 32), static_cast<std::uint32_t>(pr)};
    for (const std::uint32_t p : ab) {
      if (emark_[p] != estamp_) {
        emark_[p] = estamp_;
        deg_[p] = 0;
        parent[p] = p;
        csize_[p] = 0;
        involved_.push_back(p);
      }
      ++deg_[p];
    }
    std::uint32_t ra = find(ab[0]), rb = find(ab[1]);
    if (ra != rb) {
      if (ra > rb) std::swap(ra, rb);
      parent[rb] = ra;
    }
  }
  std::uint32_t run = 0;
  for (const std::uint32_t p : involved_) {
    abeg_[p] = run;
    aend_[p] = run;
    run += deg_[p];
  }
  adj_.resize(run);
  for (const std::uint64_t pr : epairs_) {
    const std::uint32_t a = static_cast<std::uint32_t>(pr >> 32), b = static_cast<std::uint32_t>(pr);
    adj_[aend_[a]++] = b;
    adj_[aend_[b]++] = a;
  }
  roots_.clear();
  std::uint32_t largest = 0;
  for (const std::uint32_t p : involved_) {
    const std::uint32_t root = find(p);
    parent[p] = root;
    ++csize_[root];
  }
  // Only live components are processed: one without a live edge or a live wall has no event
  // (its members fly straight), so processing it would change nothing. A component that a local
  // restart merges into a live one is processed then, as a part of it.
  // Each live component's live particles, grouped by root (counting sort, in involved_ order).
  for (const std::uint32_t p : involved_)
    if (lmark_[p] == lstamp_) {
      const std::uint32_t r = parent[p];
      if (clive_[r] != lstamp_) {
        clive_[r] = lstamp_;
        lend_[r] = 0;
      }
      ++lend_[r];
    }
  std::uint32_t lrun = 0;
  for (const std::uint32_t p : involved_)
    if (parent[p] == p) {
      largest = std::max(largest, csize_[p]);
      if (clive_[p] != lstamp_) continue;
      roots_.push_back(p);
      rmark_[p] = estamp_;
      lbeg_[p] = lrun;
      lrun += lend_[p];
      lend_[p] = lbeg_[p];
    }
  live_.resize(lrun);
  for (const std::uint32_t p : involved_)
    if (lmark_[p] == lstamp_) live_[lend_[parent[p]]++] = p;
  for (const std::uint32_t p : wallc_)
    if (emark_[p] != estamp_ && lmark_[p] == lstamp_) {
      roots_.push_back(p);
      rmark_[p] = estamp_;
    }
  // roots_ is in an order fixed by the data (edge order, then wall candidates); the processing
  // order does not matter anyway (independent clusters).
  return std::max<std::size_t>(largest, 1);
}

void CollisionEngine::reset_graph() {
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(n_);
#pragma omp parallel for schedule(static) if (par_)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    parent_[i] = static_cast<std::uint32_t>(i);
    deg_[i] = 0;
    csize_[i] = 0;
    // The edges of the redone sub-interval must use the raised bounds (positions are x(t_k)).
    cpack_[i].c = body_[i].r + bound_[i];
  }
}

std::uint32_t CollisionEngine::root_of(std::uint32_t p) {
  if (emark_[p] != estamp_) return p;  // no edge: its own cluster
  std::uint32_t* parent = parent_.data();
  while (parent[p] != p) {
    parent[p] = parent[parent[p]];
    p = parent[p];
  }
  return p;
}

void CollisionEngine::add_edges(std::size_t from) {
  // Edges epairs_[from, end) into the graph of label_clusters (serial): a row that grows is moved
  // to the end of adj_ first (its old place is left unused), the components are united (smaller
  // root on top, as there).
  auto append = [this](std::uint32_t p, std::uint32_t q) {
    if (emark_[p] != estamp_) {
      emark_[p] = estamp_;
      parent_[p] = p;
      abeg_[p] = aend_[p] = static_cast<std::uint32_t>(adj_.size());
    }
    if (aend_[p] != adj_.size()) {
      const std::uint32_t b = abeg_[p], e = aend_[p];
      abeg_[p] = static_cast<std::uint32_t>(adj_.size());
      for (std::uint32_t k = b; k < e; ++k) {
        const std::uint32_t v = adj_[k];
        adj_.push_back(v);
      }
    }
    adj_.push_back(q);
    aend_[p] = static_cast<std::uint32_t>(adj_.size());
  };
  for (std::size_t k = from; k < epairs_.size(); ++k) {
    const std::uint32_t a = static_cast<std::uint32_t>(epairs_[k] >> 32), b = static_cast<std::uint32_t>(epairs_[k]);
    append(a, b);
    append(b, a);
    std::uint32_t ra = root_of(a), rb = root_of(b);
    if (ra != rb) {
      if (ra > rb) std::swap(ra, rb);
      parent_[rb] = ra;
      uncount(rb);  // merged away: redone as part of ra's cluster (which the caller uncounts)
    }
  }
}

double CollisionEngine::max_overlap() const {
  // A pair that overlaps at t_K (the drift's end) was an edge of the last sub-interval: both
  // members stayed within their bounds, so gap(t_K-1) <= gap(t_K) + b_i + b_j < b_i + b_j. Scanning
  // the last edge graph (with the local restarts' edges) is therefore exact.
  double worst = 0.0;
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(n_);
  const std::uint32_t* nb = adj_.data();
#pragma omp parallel for schedule(static) reduction(max : worst) if (par_)
  for (std::ptrdiff_t i = 0; i < n; ++i) {
    if (emark_[i] != estamp_) continue;
    for (std::uint32_t e = abeg_[i], end = aend_[i]; e < end; ++e) {
      const std::uint32_t j = nb[e];
      if (j < static_cast<std::uint32_t>(i)) continue;  // met from j's row
      const double sigma = body_[i].r + body_[j].r;
      const double r2 = norm2(mi_(body_[i].x, body_[j].x));
      // Clearly apart (the factor covers the rounding of the squares): overlap <= 0, no sqrt.
      if (r2 > sigma * sigma * (1.0 + 1e-12)) continue;
      const double ov = 1.0 - std::sqrt(r2) / sigma;
      worst = std::max(worst, ov);
    }
  }
  return worst;
}

DriftStats CollisionEngine::drift(ParticleStore& store, double t, double dt) {
  DriftStats st;
  if (!store.fields().omega && (params_.pp.mu != 0.0 || dom_.wall.mu != 0.0))
    throw std::invalid_argument("CollisionEngine: friction (mu > 0) needs the omega field in the store");
  for (const WallPlane& pl : planes_)
    if (!store.fields().omega && pl.mat.mu != 0.0)
      throw std::invalid_argument("CollisionEngine: wall friction needs the omega field in the store");
  Stopwatch clock;
  par_ = store.size() >= params_.parallel_min_particles && omp_get_max_threads() > 1;
  load(store, t);
  ids_ = store.id.data();
  sync_.assign(1, t);
  // The engine stages per cluster in its scratch and hands accepted records over serially (stage 0).
  if (rec_) rec_->begin_drift(1);
  if (n_ == 0 || !(dt > 0.0)) {
    if (n_ == 0) sync_.push_back(t + dt);
    if (rec_) rec_->finish_drift();
    return st;
  }
  if (n_ >= kNone / 2) throw std::length_error("CollisionEngine: too many particles for 32-bit indices");
  ++prof_.drifts;
  ++dstamp_;
  if (params_.contact_speed > 0.0) solve_contacts(t, dt, st);
  else rest_off_.clear();

  // Speed statistics. The sum of |u|^2 is taken over fixed blocks, added in block order, so that
  // it (and with it K) does not depend on the thread count.
  const std::ptrdiff_t n = static_cast<std::ptrdiff_t>(n_);
  const std::ptrdiff_t nblocks = static_cast<std::ptrdiff_t>((n_ + kSumBlock - 1) / kSumBlock);
  std::vector<double>& block_sum = scratch_block_;
  // The frame velocity w_ (the mean velocity along the periodic axes) first, then the speeds in
  // that frame.
  block_sum.assign(4 * static_cast<std::size_t>(nblocks), 0.0);  // sum u, then sum |u - w|^2, sum r^3 per block
  double rmax = 0.0, dmin = kInf;
#pragma omp parallel for schedule(static) reduction(max : rmax) reduction(min : dmin) if (par_)
  for (std::ptrdiff_t bk = 0; bk < nblocks; ++bk) {
    Vec3d su{};
    const std::size_t i1 = std::min(n_, static_cast<std::size_t>(bk + 1) * kSumBlock);
    for (std::size_t i = static_cast<std::size_t>(bk) * kSumBlock; i < i1; ++i) {
      su += body_[i].u;
      rmax = std::max(rmax, body_[i].r);
      dmin = std::min(dmin, 2.0 * body_[i].r);
    }
    for (int a = 0; a < 3; ++a) block_sum[4 * static_cast<std::size_t>(bk) + static_cast<std::size_t>(a)] = su[a];
  }
  w_ = Vec3d{};
  for (std::size_t bk = 0; bk < static_cast<std::size_t>(nblocks); ++bk)
    for (int a = 0; a < 3; ++a) w_[a] += block_sum[4 * bk + static_cast<std::size_t>(a)];
  for (int a = 0; a < 3; ++a) w_[a] = dom_.periodic(a) ? w_[a] / static_cast<double>(n_) : 0.0;
  double vmax = 0.0;
#pragma omp parallel for schedule(static) reduction(max : vmax) if (par_)
  for (std::ptrdiff_t bk = 0; bk < nblocks; ++bk) {
    double s = 0.0, s3 = 0.0;
    const std::size_t i1 = std::min(n_, static_cast<std::size_t>(bk + 1) * kSumBlock);
    for (std::size_t i = static_cast<std::size_t>(bk) * kSumBlock; i < i1; ++i) {
      const double u2 = norm2(body_[i].u - w_);
      s += u2;
      s3 += body_[i].r * body_[i].r * body_[i].r;
      vmax = std::max(vmax, std::sqrt(u2));
    }
    block_sum[4 * static_cast<std::size_t>(bk) + 1] = s;
    block_sum[4 * static_cast<std::size_t>(bk) + 2] = s3;
  }
  double sum_u2 = 0.0, sum_r3 = 0.0;
  for (std::size_t bk = 0; bk < static_cast<std::size_t>(nblocks); ++bk) {
    sum_u2 += block_sum[4 * bk + 1];
    sum_r3 += block_sum[4 * bk + 2];
  }
  // Verlet skin scale for dilute systems (CollisionParams::neighbor_skin_phi): the volume
  // fraction of the box, from fixed-block sums (thread-count independent, like K).
  {
    const double phi = (4.0 * std::numbers::pi / 3.0) * sum_r3 / (dom_.length(0) * dom_.length(1) * dom_.length(2));
    const double ref = params_.neighbor_skin_phi;
    skin_scale_ = (ref > 0.0 && phi > 0.0 && phi < ref) ? std::min(2.0, std::cbrt(ref / phi)) : 1.0;
    // Sub-interval skin for dilute systems (CollisionParams::skin_fraction_phi): spheres grown by
    // their bounds, diameter d (1 + skin_fraction), fill the box as they would at the reference
    // fraction, phi (1 + f)^3 = phi_ref (1 + skin_fraction)^3 (the edge graph's percolation, which
    // sets the cluster sizes, depends on that filling), with the Verlet skin's cap of 2 on the
    // cube root.
    const double fref = params_.skin_fraction_phi;
    skin_fraction_ = params_.skin_fraction;
    if (fref > 0.0 && phi > 0.0 && phi < fref)
      skin_fraction_ = std::min(2.0, std::cbrt(fref / phi)) * (1.0 + params_.skin_fraction) - 1.0;
  }
  if (r_max_ != rmax) list_ok_ = false;
  r_max_ = rmax;
  d_min_ = dmin;
  l_max_ = std::max({dom_.length(0), dom_.length(1), dom_.length(2)});
  eps_ = 1e-9 * d_min_ + 1e-12 * l_max_;
  // Wrap reach (header): positions are wrapped only at the drift's end, unless the sum of the
  // sub-intervals' largest bounds since the last wrap (moved, plus the current sub-interval's)
  // would pass L_p / 4 (L_p: the shortest periodic length); then everybody is synchronised at t_k
  // and wrapped (rare fallback).
  double l_per = kInf;
  for (int a = 0; a < 3; ++a)
    if (dom_.periodic(a)) l_per = std::min(l_per, dom_.length(a));
  const double wrap_reach = 0.25 * l_per;
  double moved = 0.0;
  const double margin = params_.skin_margin;
  const double vf = params_.speed_floor * std::sqrt(sum_u2 / static_cast<double>(n_));
  // K from the data: typical pair skin 2 margin v_f h about skin_fraction d_min, and the fastest
  // particle's bound h (v_max + (margin - 1) v_f) at most max_bound_fraction d_min.
  const double k_typ = boost_ * 2.0 * margin * vf * dt / (skin_fraction_ * d_min_);
  const double k_max = (vmax + (margin - 1.0) * vf) * dt / (params_.max_bound_fraction * d_min_);
  const double kk = std::ceil(std::max(k_typ, k_max));
  const int K = static_cast<int>(std::clamp(kk, 1.0, static_cast<double>(params_.max_substeps)));
  for (int k = 1; k < K; ++k) sync_.push_back(t + dt * static_cast<double>(k) / static_cast<double>(K));
  sync_.push_back(t + dt);

  const int nthreads = omp_get_max_threads();
  if (static_cast<int>(scratch_.size()) < nthreads) scratch_.resize(static_cast<std::size_t>(nthreads));
  for (Scratch& sc : scratch_) {
    sc.impacts.clear();
    sc.rec_wall.clear();
    sc.rec_pair.clear();
    sc.rec_segs.clear();
    sc.largest = 0;
    sc.overflow = false;
  }
  const std::size_t cap = params_.max_events_per_step ? params_.max_events_per_step : 1000 * n_ + 1000;
  std::size_t events = 0;
  const std::size_t impacts_before = impacts_.size();
  const double eps2 = 2.0 * eps_;

  // Bounds for sub-interval k, the union-find reset, and the Verlet-list check; returns
  // {check, b_max}, check = 0 if the list can be kept, else infinity. With R_i = D_i + b_i + 2 eps,
  // a particle is hot if R_i > S / 2 (hot_, hmark_): a pair of two particles that are not hot has
  // R_i + R_j <= S, so it is in the list if it is an edge (header); the hot particles' edges come
  // from find_hot_edges. The list is kept while there are at most hot_cap hot particles and
  // b_max + 2 eps <= S / 2 (what find_hot_edges needs). The hot particles are collected per thread
  // over a static schedule, so hot_ is ascending for any thread count.
  hot_cap_ = std::max(params_.hot_floor, static_cast<std::size_t>(params_.hot_fraction * static_cast<double>(n_)));
  std::vector<double>& blk = scratch_block_;
  // Positions x_i(t_k) are computed on the fly (cpack_); advance (the wrap-reach fallback only):
  // synchronise everybody at t_k = sync_[k] and wrap periodic axes, in the same pass.
  auto prep_args = [&](std::size_t k, bool advance) {
    const double h = sync_[k + 1] - sync_[k];
    return PrepArgs{sync_[k], h, margin * vf, (margin - 1.0) * vf, 0.5 * nl_.skin(), eps2,
                    wrap_reach - moved - norm(w_) * h, w_, f_, advance, list_ok_ && x_build_.size() == n_};
  };
  auto prepare = [&](std::size_t k, bool advance) {
    const PrepArgs pa = prep_args(k, advance);
    blk.assign(static_cast<std::size_t>(nblocks), 0.0);
    for (Scratch& sc : scratch_) sc.hot.clear();
#pragma omp parallel for schedule(static) if (par_)
    for (std::ptrdiff_t bk = 0; bk < nblocks; ++bk) {
      double bm = 0.0;
      std::vector<std::uint32_t>& hot = scratch_[static_cast<std::size_t>(omp_get_thread_num())].hot;
      const std::size_t i1 = std::min(n_, static_cast<std::size_t>(bk + 1) * kSumBlock);
      for (std::size_t i = static_cast<std::size_t>(bk) * kSumBlock; i < i1; ++i)
        bm = std::max(bm, prepare_one(i, pa, hot));
      blk[static_cast<std::size_t>(bk)] = bm;
    }
    double bmax = 0.0;
    for (const double bm : blk) bmax = std::max(bmax, bm);
    const bool keep = collect_hot(bmax, pa, scratch_.size());
    return std::pair<double, double>{keep ? 0.0 : kInf, bmax};
  };
  // The wrap-reach fallback: everybody synchronised at t_k and wrapped, the reach starts anew.
  auto wrap_sync = [&](std::size_t k) {
    const std::pair<double, double> p = prepare(k, true);
    moved = 0.0;
    ++prof_.wrap_syncs;
    return p;
  };

  std::pair<double, double> prep = prepare(0, false);
  prof_.other += clock.lap();
  const std::size_t too_large = std::max(params_.cluster_floor,
                                          static_cast<std::size_t>(params_.cluster_fraction * static_cast<double>(n_)));
  const std::size_t max_rounds = 4 * static_cast<std::size_t>(params_.max_substeps);
  int splits = 0;
  // Splits stop for the rest of the drift once one has not shrunk the largest cluster by a
  // quarter (touching particles, a bed, stay one cluster however short the sub-interval); such a
  // drift teaches boost nothing.
  bool futile = false;
  std::size_t split_from = 0;   // the largest cluster before the last split (0: none yet)
  // On a team (par_), the prepare at t_k (k > 0) is deferred into link_edges' region (fused_sync).
  bool fused_sync = false;
  for (std::size_t k = 0; k + 1 < sync_.size(); ++k) {
    const double t0 = sync_[k];
    double t1 = sync_[k + 1];
    ++stamp_;
    double bmax_k = 0.0;  // the largest bound of this sub-interval's final attempt (raised ones included)
    for (;;) {  // splits and global restarts (rare) loop back here
      for (Scratch& sc : scratch_) sc.done = StatSum{};
      undone_ = StatSum{};
      bool linked = false;
      h_ = t1 - t0;
      if (fused_sync) {  // the prepare at t_k, the list check and the hot edges, then the graph
        fused_sync = false;
        const PrepArgs pa = prep_args(k, false);
        linked = link_edges(&pa);
        prof_.sync += clock.split(t_prep_end_);
        if (linked) prep = {0.0, fused_bmax_};
        else if (fused_bmax_ <= pa.wrap_left) prep = {kInf, fused_bmax_};
        else prep = wrap_sync(k);  // the list check is redone there
      }
      bmax_k = prep.second;
      std::size_t largest = 0;
      if (!linked) {
        if (prep.first > nl_.skin()) {
          rebuild_list(prep.second);
          ++st.list_builds;
        }
        find_hot_edges();
        prof_.list += clock.lap();
        if (par_) link_edges();
        else link_edges_serial();
      }
      largest = par_ ? label_clusters() : label_clusters_serial();
      prof_.clusters += clock.lap();
      if (split_from > 0 && 4 * largest >= 3 * split_from) futile = true;
      split_from = 0;
      if (largest > too_large && sync_.size() - 1 < max_rounds && !futile) {
        split_from = largest;
        // Re-plan the rest of the drift with half the sub-interval length; nothing has moved yet.
        const double t_end = sync_.back();
        const double h_new = 0.5 * (t1 - t0);
        const std::size_t m = static_cast<std::size_t>(std::ceil((t_end - t0) / h_new - 1e-9));
        sync_.resize(k + 1);
        for (std::size_t j = 1; j < m; ++j)
          sync_.push_back(t0 + (t_end - t0) * static_cast<double>(j) / static_cast<double>(m));
        sync_.push_back(t_end);
        t1 = sync_[k + 1];
        ++splits;
        prep = prepare(k, false);
        continue;
      }
      ++vstamp_;
      live_members_ = !par_;  // the live lists exist for the serial graph (label_clusters_serial)
      process_all(roots_, t0, t1);
      live_members_ = false;
      prof_.processed_clusters += roots_.size();
      prof_.events += clock.lap();

      // Local restarts: raise the bounds of the particles that broke them, merge what they can now
      // reach, restore the merged clusters and process them again.
      bool global = false, wrap_now = false;
      for (;;) {
        redo_.clear();
        for (Scratch& sc : scratch_) redo_.insert(redo_.end(), sc.failed.begin(), sc.failed.end());
        if (redo_.empty()) break;
        for (const Scratch& sc : scratch_) prof_.wakes += sc.wakes.size();
        st.restarts += redo_.size();
        prof_.failed_clusters += redo_.size();
        // A violator whose R_p = D_p + b_p + 2 eps passes S / 2 becomes hot; its raised bound must
        // keep b_p + 2 eps <= S / 2 (the cell search below), else the list is rebuilt.
        const double half_skin = 0.5 * nl_.skin();
        for (Scratch& sc : scratch_)
          for (const Violation& v : sc.violations) {
            const std::uint32_t p = v.p;
            bound_[p] = std::max(2.0 * bound_[p], margin * v.need);
            cpack_[p].c = body_[p].r + bound_[p];  // the new-edge search below reads it
            bmax_k = std::max(bmax_k, bound_[p]);
            if (moved > 0.0 && bound_[p] > wrap_reach - moved - norm(w_) * (t1 - t0))
              global = wrap_now = true;  // wrap-reach fallback
            const double rp = norm(mi_(cpack_[p].x - f_, x_build_[p])) + bound_[p] + eps2;
            if (rp > half_skin) {
              if (bound_[p] + eps2 > half_skin) global = true;
              mark_hot(p);
            }
            if (hmark_[p] == hstamp_) ++prof_.hot_violators;
          }
        if (global) break;
        // New edges of the violators at their raised bounds (those not yet in the graph), with the
        // edge filter's predicate on cpack_ (x(t_k) and R + b, kept current for raised bounds):
        // against every hot particle directly, and against the particles that are not hot from a
        // scan of the list's cell grid around x_p(t_k). A non-hot edge partner q has
        // D_q + b_q + 2 eps <= S / 2, so its build position is within R_p + b_p + 2 eps + R_q + S / 2
        // of x_p(t_k) (the pre-test on the grid's packed build positions; the 2 eps cover the
        // rounding of D_q), inside the grid's reach 2 R_max + S as b_p + 2 eps <= S / 2 (checked
        // above). (Was: the list row, its lower part by a cell query, and a test on the per-particle
        // arrays: ~20 % more time per violator.)
        const std::size_t first_new = epairs_.size();
        const Packed* cpk = cpack_.data();
        for (const Scratch& sc : scratch_)
          for (const Violation& v : sc.violations) {
            const std::uint32_t p = v.p;
            const Vec3d xp = cpk[p].x;
            const Vec3d xf = xp - f_;  // x_p(t_k) in the frame of the build positions
            const double cp = cpk[p].c + eps2;
            const double pre = cp + half_skin;
            auto test = [&](std::uint32_t q) {
              if (!edge_to(xp, cp, cpk[q]) || resting(p, q)) return;
              bool known = false;
              if (emark_[p] == estamp_)
                for (std::uint32_t f = abeg_[p]; f < aend_[p] && !known; ++f) known = adj_[f] == q;
              if (!known) epairs_.push_back(static_cast<std::uint64_t>(std::min(p, q)) << 32 | std::max(p, q));
            };
            nl_.cells().for_each_near(xf, [&](std::uint32_t q, const CellList::Packed& pq) {
              const double c = pre + pq.r;
              if (norm2(mi_(pq.x, xf)) < c * c && q != p && hmark_[q] != hstamp_) test(q);
            });
            for (const std::uint32_t q : hot_)
              if (q != p) test(q);
          }
        // Woken particles: each with the whole group connected to it by resting pairs (one restart
        // for the group instead of one per particle as the impulse travels through it); their
        // resting pairs (awake now, so no longer resting) join the edges.
        woken_.clear();
        for (const Scratch& sc : scratch_) woken_.insert(woken_.end(), sc.wakes.begin(), sc.wakes.end());
        for (std::size_t k = 0; k < woken_.size(); ++k) {
          const std::uint32_t p = woken_[k];
          for (std::uint32_t m = rest_off_[p], me = rest_off_[p + 1]; m < me; ++m)
            if (const std::uint32_t q = rest_adj_[m]; awake_[q] != dstamp_) {
              awake_[q] = dstamp_;
              woken_.push_back(q);
            }
        }
        for (const std::uint32_t p : woken_)
          for (std::uint32_t m = rest_off_[p], me = rest_off_[p + 1]; m < me; ++m) {
            const std::uint32_t q = rest_adj_[m];
            if (q < p) continue;   // each pair once (the group holds both ends)
            bool known = false;
            if (emark_[p] == estamp_)
              for (std::uint32_t f = abeg_[p]; f < aend_[p] && !known; ++f) known = adj_[f] == q;
            if (!known) epairs_.push_back(static_cast<std::uint64_t>(p) << 32 | q);
          }
        // Merge them into the graph; the failed clusters (under their new roots, which cover the
        // clusters merged into them) are redone; process_cluster restores members an earlier
        // attempt moved. Roots merged away are dropped from roots_ at the commit.
        add_edges(first_new);
        for (std::uint32_t& r : redo_) r = root_of(r);
        std::sort(redo_.begin(), redo_.end());
        redo_.erase(std::unique(redo_.begin(), redo_.end()), redo_.end());
        for (const std::uint32_t r : redo_) uncount(r);
        for (const std::uint32_t r : redo_)
          if (rmark_[r] != estamp_) {
            rmark_[r] = estamp_;
            roots_.push_back(r);
          }
        ++vstamp_;
        process_all(redo_, t0, t1);
        prof_.processed_clusters += redo_.size();
      }
      bool overflow = false;
      for (const Scratch& sc : scratch_) overflow = overflow || sc.overflow;
      if (global || overflow) {
        for (std::uint32_t i = 0; i < n_; ++i)
          if (touched_[i] == stamp_) restore(i);
      }
      if (overflow)
        throw std::runtime_error("CollisionEngine: more than " + std::to_string(cap) +
                                 " events in one drift (inelastic collapse? switch the TC model on with "
                                 "particles.collisions.tc > 0, or raise particles.collisions.max_events_per_step)");
      prof_.local_restarts += clock.lap();
      if (global) {  // the raised bounds do not fit the list: rebuild it at t_k and redo everything
        ++st.restarts;
        ++prof_.global_restarts;
        ++stamp_;
        if (wrap_now) {  // synchronise at t_k from the restored states, with fresh bounds
          prep = wrap_sync(k);
          continue;
        }
        double bmax = 0.0;
        for (std::uint32_t i = 0; i < n_; ++i) bmax = std::max(bmax, bound_[i]);
        prep = {kInf, bmax};
        reset_graph();  // prepare() is skipped here
        continue;
      }
      break;
    }
    // Commit: the final clusters' statistics (what the threads counted, less what restarts undid)
    // and logs (roots merged into others are gone).
    std::size_t largest = 1;
    for (const Scratch& sc : scratch_) largest = std::max(largest, sc.largest);
    for (Scratch& sc : scratch_) sc.largest = 0;
    largest_cluster_ = roots_.empty() ? 1 : largest;
    StatSum done;
    for (const Scratch& sc : scratch_) {
      done.pp += sc.done.pp;
      done.wall += sc.done.wall;
      done.tc += sc.done.tc;
      done.contact += sc.done.contact;
      done.events += sc.done.events;
    }
    st.pp_collisions += done.pp - undone_.pp;
    st.wall_collisions += done.wall - undone_.wall;
    st.tc_elastic += done.tc - undone_.tc;
    st.contact_events += done.contact - undone_.contact;
    events += done.events - undone_.events;
    if (logs_ || rec_) {
      roots_.erase(std::remove_if(roots_.begin(), roots_.end(), [this](std::uint32_t r) { return root_of(r) != r; }),
                   roots_.end());
      // Final attempts of final clusters only: a cluster merged into another one is no root any
      // more, and a redone one has a newer attempt number.
      for (const std::uint32_t r : roots_) flag_[r] = 1;
      for (Scratch& sc : scratch_) {
        for (const TaggedImpact& ti : sc.impacts)
          if (flag_[ti.root] && attempt_[ti.root] == ti.attempt) impacts_.push_back(ti.w);
        sc.impacts.clear();
        if (rec_) {
          for (const RecordSegment& g : sc.rec_segs)
            if (flag_[g.root] && attempt_[g.root] == g.attempt) {
              rec_->stage_walls(0, sc.rec_wall.data() + g.wall_begin, sc.rec_wall.data() + g.wall_end);
              rec_->stage_pairs(0, sc.rec_pair.data() + g.pair_begin, sc.rec_pair.data() + g.pair_end);
            }
          sc.rec_wall.clear();
          sc.rec_pair.clear();
          sc.rec_segs.clear();
        }
      }
      for (const std::uint32_t r : roots_) flag_[r] = 0;
    }
    if (events > cap)
      throw std::runtime_error("CollisionEngine: more than " + std::to_string(cap) +
                               " events in one drift (inelastic collapse? switch the TC model on with "
                               "particles.collisions.tc > 0, or raise particles.collisions.max_events_per_step)");
    ++st.rounds;
    moved += bmax_k + norm(w_) * (t1 - t0);  // the bounds hold in the moving frame
    f_ += w_ * (t1 - t0);
    // Kept within half a period: x(t_k) - f_ - x_build_ is then within the one shift of L that
    // the minimum image makes (another image would only overstate D and make particles hot).
    for (int a = 0; a < 3; ++a)
      if (dom_.periodic(a)) {
        const double len = dom_.length(a);
        if (f_[a] > 0.5 * len) f_[a] -= len;
        else if (f_[a] < -0.5 * len) f_[a] += len;
      }
    // The bounds, x(t_k+1) and the list check for k + 1 (nobody is advanced, unless the wrap-reach
    // fallback must synchronise everybody at t_k+1).
    if (k + 2 < sync_.size()) {
      if (par_) fused_sync = true;
      else {
        prep = prepare(k + 1, false);
        if (prep.second > prep_args(k + 1, false).wrap_left) prep = wrap_sync(k + 1);  // the fused path's test
      }
    } else {  // the drift's end: everybody advanced to t + dt and wrapped, fused with the copy back
              // to the store and the list-reuse record
      x_end_.resize(n_);
      r_end_.resize(n_);
#pragma omp parallel for schedule(static) if (par_)
      for (std::ptrdiff_t i = 0; i < n; ++i) {
        Body& b = body_[i];
        b.x = b.x + b.u * (t1 - b.t);
        b.t = t1;
        b.x = dom_.wrap(b.x);
        store.set_position(i, b.x);
        store.set_velocity(i, b.u);
        if (rot_) store.set_angular(i, spin_[i].w);
        x_end_[i] = b.x;
        r_end_[i] = b.r;
      }
    }
    prof_.sync += clock.lap();
  }
  prof_.subintervals += sync_.size() - 1;
  boost_ = splits > 0 && !futile ? std::min(std::ldexp(boost_, splits), static_cast<double>(params_.max_substeps))
                                 : std::max(1.0, 0.9 * boost_);
  st.max_overlap = max_overlap();  // the store, x_end_ and r_end_ were written at the drift's end
  if (rec_) rec_->finish_drift();  // sorts the drift's records: thread-count independent order
  if (logs_)  // thread-count independent order
    std::sort(impacts_.begin() + static_cast<std::ptrdiff_t>(impacts_before), impacts_.end(),
              [](const WallImpact& a, const WallImpact& b) {
                return a.t != b.t ? a.t < b.t : (a.id != b.id ? a.id < b.id : a.wall < b.wall);
              });
  prof_.other += clock.lap();
  return st;
}

void CollisionEngine::sort_by_cell(ParticleStore& s) {
  const std::size_t n = s.size();
  if (n == 0) return;
  double rmax = 0.0;
  for (std::size_t i = 0; i < n; ++i) rmax = std::max(rmax, 0.5 * s.d[i]);
  CellList cl;
  cl.build(dom_, n, 2.0 * rmax, [&s](std::size_t i) { return s.position(i); },
           [&s](std::size_t i) { return 0.5 * s.d[i]; });
  const std::vector<std::uint32_t>& ord = cl.order();
  auto permute = [&](auto& v) {
    if (v.size() != n) return;
    auto tmp = v;
    for (std::size_t k = 0; k < n; ++k) v[k] = tmp[ord[k]];
  };
  permute(s.id);
  for (int a = 0; a < 3; ++a) {
    permute(s.x[a]);
    permute(s.u[a]);
    permute(s.omega[a]);
    permute(s.u_f[a]);
    permute(s.dufdt[a]);
    permute(s.omega_f[a]);
  }
  permute(s.d);
  permute(s.alpha_f);
  permute(t_last_);
  if (logs_) permute(pp_count_);
  list_ok_ = false;  // the indices changed
}

}  // namespace sluice
