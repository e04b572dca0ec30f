// CollisionEngine: the drift of the kick-drift-kick particle step, an exact, parallel,
// event-driven hard-sphere integrator (Li, Wang & Kang 2008, eqs. 6-7).
//
// Over [t, t + dt] every particle flies in a straight line; every particle-particle and
// particle-wall collision is processed at its exact time, in time order, with the operator of
// kernels/collision/hard_sphere.hpp and the contact times of kernels/collision/contact_time.hpp.
//
// Algorithm (per sub-interval [t_k, t_k+1] of the drift's work plan, h = t_k+1 - t_k):
//  * Each particle carries its own local time t_i: its state (x_i, u_i) is valid at t_i; it is
//    advanced only when it takes part in an event, and everybody is advanced to t + dt (and
//    wrapped on periodic axes) only at the END of the drift. The sync times t_k are a work plan
//    only (the cluster sub-intervals): nobody is advanced or wrapped there, so no intermediate
//    rounding enters the trajectories and the result does not depend on the plan (K, skin_margin,
//    skin_fraction, boost, splits, the Verlet skin: test_engine_plan_independent). Everything that
//    needs a common time uses x_i(t_k) = x_i + u_i (t_k - t_i), computed on the fly by prepare
//    into cpack_ (edge filter, bounds check, hot test, list builds, violators' search).
//  * Moving frame: w = the particles' mean velocity along the periodic axes at the start of the
//    drift (zero along the others; fixed-block sums). Only differences of positions at a common
//    time and distances to walls across the walled axes enter the proofs below, and neither
//    changes when every position is shifted by w (t - t_k); so the bounds are displacements in the
//    frame moving with w, which in a carried suspension are several times shorter than in the
//    box (fewer edges, and fewer sub-intervals, as K follows from the speeds in the frame).
//  * Displacement bounds: particle i gets b_i = h max(skin_margin v_f, |u_i - w| + (skin_margin - 1) v_f),
//    v_f = speed_floor * (rms speed in the frame at the start of the drift): its own flight plus
//    room for speed-ups, with a floor so that a slow particle struck by a fast one keeps some room.
//  * Clusters: pairs with gap(t_k) < b_i + b_j + 2 eps are edges (eps: round-off floor below);
//    connected components of the edge graph are clusters, processed in parallel (OpenMP dynamic
//    schedule), each with its own serial event queue in the total event order. A particle alone in
//    its cluster with no wall needs no work at all.
//  * Proof that clusters are independent: if every particle stays within b_i of x_i(t_k) + w (t - t_k)
//    for the whole sub-interval (checked after every event: |x_i(t_i) - w (t_i - t_k) - x_i(t_k)| +
//    |u_i - w| (t_k+1 - t_i) <= b_i, x_i(t_k) the cpack_ value the edge filter used, which covers
//    the straight flight to t_k+1), then two particles i, j of different
//    clusters are at distance >= |r_ij(t_k)| - b_i - b_j >= sigma_ij + 2 eps > sigma_ij at every t in
//    [t_k, t_k+1]: they never touch, so the union of the clusters' isolated event sequences is an
//    exact hard-sphere trajectory of the whole system, and since each cluster pops its events in
//    the global total order (time, lo, hi), it is the sequence the serial reference produces. A
//    cluster whose bound breaks stops at that event (all events before it were valid, the bound
//    still held), is restored (each member to its state at its own t_i from before the
//    sub-interval, saved on its first event), and the breaking particle's bound is raised
//    (b = max(2 b, skin_margin * displacement it would need at its new speed)); the new, larger
//    bound may create edges to other clusters, which are then restored too and merged with it
//    (local restart); the merged clusters are processed again, until no bound breaks. The partition
//    and every decision depend only on the data, so the result does not depend on the thread count
//    (and any valid partition gives the same bits).
//  * Candidate edges come from a persistent Verlet list (neighbor_list.hpp, upper rows: each pair
//    once, in the row of its lower index; whole rows only for violators) with skin S >= 4 b_max,
//    built at some sync time t_B from x^B. With R_i = D_i + b_i + 2 eps, D_i = |x_i(t_k) - f - x_i^B|
//    (f: the frame's offset since t_B, the sum of w h over the sub-intervals since; a common shift,
//    so it cancels in the pair differences),
//    a pair missing from it had gap(t_B) >= S, so gap(t_k) >= S - D_i - D_j >= b_i + b_j + 4 eps
//    whenever R_i + R_j <= S: it holds every edge between two particles with R <= S / 2. The
//    others are "hot" (R_i > S / 2, typically the few fastest of the gas): their edges that the
//    list lacks are found by a search of the list's cell grid around x_i(t_k) - f (an edge partner q
//    that is not hot has D_q + b_q + 2 eps <= S / 2, so its build position is within 2 R_max + S,
//    the grid's reach, when b_i + 2 eps <= S / 2), hot against hot by the same grid at t_k. The
//    list is rebuilt at a sync time only when there are more than max(hot_floor, hot_fraction N)
//    hot particles or b_max + 2 eps > S / 2, and it is kept across drifts when the store still
//    holds exactly (bitwise) the positions and radii the last drift returned; S grows when a list
//    dies in the drift that built it or the next (CollisionParams::neighbor_skin_adapt). The violators of a
//    local restart (hot or not) get their new edges the same way, from the grid around x_p(t_k) - f
//    and against the hot particles (their raised bounds must keep b + 2 eps <= S / 2, else a
//    global restart); the grid's packed build positions pre-select the partners that are not
//    hot (within R_p + b_p + 2 eps + R_q + S / 2 of x_p(t_k) - f). The events of a cluster consider
//    only its edges; a pair that is no edge cannot touch (same argument, as both members keep
//    their bounds or the cluster is redone), so events are predicted, and members found, along
//    the edges only.
//  * Edge graph: built in parallel in one OpenMP region (link_edges), each thread owning a
//    contiguous block of particles: the edge filter over the block's half rows unites each edge's
//    ends at once in a concurrent union-find (compare-and-swap links of the larger root under the
//    smaller, so every component's root is its smallest index whatever the interleaving), then
//    labels are flattened, and adjacency rows (for the particles that have an edge) are written by
//    the owner of each row and sorted, so labels, rows and the roots' order (ascending index) are
//    the same for any team size. On one thread (par_ false) the serial O(edges) build is used
//    instead (union-find in edge order; no atomics, no O(N) passes): the same components and
//    labels, rows and roots in edge order, which no result depends on (clusters are independent
//    and every event choice is a minimum in the total event order). Clusters: every component; with walls also every particle within b + h |w . n| + 2 eps of
//    a plane (one without an event flies straight and moves at most h |u| <= b, so a particle
//    farther away and without an edge has nothing to do). A local restart adds the violators' new
//    edges to the graph incrementally (rows that grow move to the end of the adjacency array).
//  * Live clusters only: an edge whose two straight flights from x(t_k) do not come within
//    sigma + 2 eps of each other in the sub-interval, and a wall candidate whose flight does not
//    come within 2 eps of a plane, cannot hold an event before one of its particles' flight
//    changes. A cluster with no live edge and no live wall therefore has no event and is not
//    processed (most clusters of a carried suspension). On one thread, a live cluster's first
//    attempt starts with its live particles only and takes in any other member at that member's
//    first event: a straight flyer can only meet a member whose flight has changed, which
//    predicts that event along its own row, so the events are those of the whole cluster.
//  * Event queue: one live prediction per particle (its earliest event among its candidates and
//    the walls), invalidated by per-particle event counters; a popped prediction whose partner
//    has changed is re-predicted (the classic scheme for exact event-driven hard spheres).
//  * Total event order: key (time, lo, hi) where lo < hi are the particle indices and a wall w
//    counts as index N + w. Ties are thus broken by index, identically in the serial reference
//    (tests/support/event_reference.hpp), which makes the comparison bitwise exact.
//  * Global restart (rare): if a raised bound would break the Verlet-list check, every particle is
//    restored (to its state from before t_k), the list is rebuilt at t_k with a larger skin and
//    the sub-interval is redone.
//  * Sub-intervals: K = ceil(boost * 2 skin_margin v_f dt / (skin_fraction d_min)) (skin_fraction
//    larger below skin_fraction_phi: dilute systems), also large
//    enough that the fastest particle's bound stays below max_bound_fraction d_min, at most
//    max_substeps. If a sub-interval's largest cluster is too large (cluster_fraction), the rest
//    of the drift is re-planned with half the sub-interval length before anything is processed,
//    and boost doubles; a drift without a split lets boost decay by 10 % (never below 1). The sync
//    times (sync_times()) depend only on the data and the engine's history, never on the thread
//    count; the results depend on neither.
//  * Periodic axes: positions are wrapped only at the drift's end, so mid-drift they may lie
//    outside the box by what a particle moved in the drift. Every consumer copes: pair
//    differences are the minimum image with one shift of L (exact while the raw difference is
//    below 1.5 L), the cell grid of the list builds bins a coordinate by its image in the box,
//    D_i = |x_i(t_k) - f - x_i^B| is a minimum image (f kept within half a period), max_overlap runs after the final wrap, and
//    walls exist only on the other axes. Wrap reach: one shift is exact while no particle has
//    moved more than L_p / 4 (L_p the shortest periodic length) since it was last wrapped; the sum
//    of the sub-intervals' largest bounds (raised ones included) plus |w| h bounds that motion. A sub-interval
//    that would take it past L_p / 4 (a long drift in a small box) first synchronises and wraps
//    everybody at its t_k (the old behaviour; EngineProfile::wrap_syncs counts it; a violator's
//    raised bound that would pass it makes a global restart that does so). Only then do the
//    results depend on the plan, and the serial reference (which never synchronises) is no bitwise
//    oracle. A single sub-interval's bounds must stay below L_p / 4 (always, unless dt is absurd).
//  * Round-off floor eps = 1e-9 d_min + 1e-12 L_max: positions carry relative errors ~1e-16 of the
//    box size (mid-drift positions are within L_p / 4 of it); contact times ~1e-16 of t, i.e.
//    |u| ulp(t) << eps for t < 1e3 s. The on-the-fly x_i(t_k) = x_i + u_i (t_k - t_i) is rounded
//    three times (time difference, product, sum: |u| ulp(t) plus ~2 ulp of |x| + |u| dt, ~1e-18 m
//    for a 1 cm box and t ~ 1 s), and so differs from the
//    exact straight-line position, and from the rounded event positions along the same flight, by
//    far less than eps: the proofs above, written for exact x(t_k), hold with the 2 eps margins.
//
// Degenerate contacts:
//  * A pair (i, j) whose two members' most recent events were each other's collision is never
//    predicted, and a particle whose last event was wall w never predicts w: in exact arithmetic
//    such a pair is receding (or, for e = 0, sliding apart tangentially with b = 0), so it cannot
//    meet again before one of its members takes part in another event. This removes the
//    dt_c = 0 loops that round-off would otherwise cause for touching pairs and for e = 0. The
//    memory is cleared at the start of each drift (the kicks change the velocities).
//  * Loops of three or more touching contacts at one instant (a sphere wedged between a wall and
//    two neighbours, passing round-off normal speeds around): broken in the contact-time kernel,
//    where a touching pair whose normal approach is below 1e-9 of its relative speed is sliding,
//    not colliding (kernels/collision/contact_time.hpp; tests/stability/test_resting_contacts.cpp).
//  * Inelastic collapse: TC model of Luding & McNamara, "How to handle the inelastic collapse of
//    a dissipative hard-sphere gas with the TC model", Granular Matter 1 (1998) 113-128. A
//    collision in which either particle's previous collision (particle or wall, any drift) was
//    less than tc ago is elastic in the normal direction (e = 1); friction is kept (it cannot
//    cause the collapse, which is the geometric decay of the normal relative speed). Same rule
//    for walls (e_w = 1). tc = 0 switches the model off. The TC clock t_last is indexed like the
//    store and persists across drifts; it is reset if the store size changes.
//  * A runaway (more than max_events_per_step events in one drift) throws std::runtime_error.
//
// Recording (optional, set_recorder): every applied impact goes to a CollisionRecorder
// (collision_record.hpp). A cluster stages its records in its thread's scratch and files them as
// one segment tagged (root, attempt) when it finishes without breaking a bound (a broken attempt
// truncates them at once); at the commit of the sub-interval only the segments of the final
// attempts of the final clusters go to the recorder, so nothing a restart undid is recorded. Off
// (nullptr) it costs one pointer test per collision and one per processed cluster.
//
// Determinism: results are bitwise identical for any number of OpenMP threads (the clusters are
// independent, each is processed serially in the total event order, and every reduction is an
// integer sum, a max, or a floating-point sum over fixed blocks added in block order). No heap allocation inside drift() after warm-up: all scratch buffers are
// members and only grow (with a recorder set, its run-long sequences grow as impacts accumulate).
// Units: SI (m, s, kg, m/s, rad/s).
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "kernels/collision/contact_impulse.hpp"
#include "kernels/collision/hard_sphere.hpp"
#include "kernels/core/vec3.hpp"
#include "solver/particles/cell_list.hpp"
#include "solver/particles/collision_record.hpp"
#include "solver/particles/domain.hpp"
#include "solver/particles/neighbor_list.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice {

struct CollisionParams {
  collision::Material pp{0.9, 0.4};    ///< particle-particle restitution e and friction mu
  double rho_p = 2650.0;               ///< particle density [kg/m^3]; m = rho_p pi d^3 / 6
  double tc = 0.0;                     ///< TC-model duration [s]; 0 = off
  std::size_t max_events_per_step = 0; ///< 0 = automatic cap (1000 N + 1000); exceeding it throws
  double skin_fraction = 0.2;          ///< typical pair skin 2 skin_margin v_f h / d_min (sets K)
  /// Bounds b = h max(margin v_f, |u| + (margin - 1) v_f): room for speed-ups. A smaller margin
  /// means fewer sub-intervals (the cluster-size rule sets K) but more local restarts:
  /// bench_collision_engine_profile phi 0.3, one thread, 1.5 / 1.45 / 1.4 / 1.35 / 1.3 / 1.25 gave
  /// K 10 / 9.8 / 8 / 7.8 / 7.8 / 8.4 and 189 / 177 / 165 / 172 / 187 / 178 ms per drift (medians;
  /// two threads 1.5 / 1.4: 122 / 104); at phi 0.05 (K = 3 either way) no difference. 1.35
  /// rather than 1.4: within the noise as fast, and with 1.4 the chaotic settling run of
  /// test_polydisperse happened to end with one light sphere above that test's energy bound.
  double skin_margin = 1.35;
  double speed_floor = 1.0;            ///< v_f / rms speed in the moving frame: the least speed a bound allows for
  double max_bound_fraction = 0.5;     ///< the fastest particle's bound / d_min (also sets K)
  double neighbor_skin = 0.8;          ///< Verlet-list skin S / d_max (at least 4 b_max); 0.8 measured best at phi 0.3
  /// Below this volume fraction (of the box) the skin is neighbor_skin (phi_ref / phi)^(1/3), at
  /// most twice it: a dilute gas lists few pairs per particle but moves farther between
  /// collisions, so a larger skin saves list builds for little filter work (bench_collision_engine_profile,
  /// phi 0.05, one thread: skin 0.8 / 1.2 / 1.6 / 2.4 d gave 66 / 55 / 52 / 57 ms per drift). 0: off.
  double neighbor_skin_phi = 0.3;
  /// Adaptive Verlet skin: a list that dies within the drift it was built in or the next (fast
  /// particles cross half the skin in one or two steps) makes the next skin 1.25 times larger, up
  /// to this factor; a list that outlives two drifts makes it 1.25 times smaller, down to 1.
  /// Results do not depend on it (a plan parameter). 1: off.
  double neighbor_skin_adapt = 2.0;
  /// Below this volume fraction (of the box) the sub-intervals are longer: skin_fraction f becomes
  /// c (1 + f) - 1 with c = (phi_ref / phi)^(1/3), at most 2, so that the spheres grown by their
  /// bounds fill the box as at phi_ref (K follows; results do not depend on it). 0: off.
  double skin_fraction_phi = 0.3;
  int max_substeps = 64;               ///< upper bound on K (splits may go up to 4 max_substeps)
  /// A sub-interval whose largest cluster exceeds max(cluster_floor, cluster_fraction N) particles
  /// is split in two before it is processed (percolating clusters run serially and their local
  /// restarts redo a lot of work).
  double cluster_fraction = 1.0 / 64.0;
  std::size_t cluster_floor = 512;
  /// "Hot" particles (R_i = D_i + b_i + 2 eps > S / 2, see the header) get their edges from a
  /// cell search at every sub-interval instead of from the Verlet list; the list is rebuilt only
  /// when there are more than max(hot_floor, hot_fraction N) of them.
  double hot_fraction = 1.0 / 512.0;
  std::size_t hot_floor = 64;
  /// Below this many particles the drift runs on one thread: OpenMP barriers cost more than the
  /// work (and far more on an oversubscribed machine). The result is identical either way.
  std::size_t parallel_min_particles = 8192;
  /// Enduring contacts (enduring_contacts.cpp; off when 0): below this normal approach speed
  /// [m/s] a contact is not an impact. At the start of every drift the network of such contacts
  /// (pairs and walls closer than contact_speed dt, approaching slower than it) is solved as one
  /// simultaneous perfectly inelastic impact with Coulomb friction (projected Gauss-Seidel), and
  /// an event slower than it inside a drift has e = 0 and is counted as a contact, not a collision.
  double contact_speed = 0.0;
  int contact_iterations = 1000;     ///< Gauss-Seidel sweeps per drift and island of the network, at most
  /// An island's sweeps stop after a complete sweep in which no contact's velocity changes by more
  /// than contact_tolerance * contact_speed.
  double contact_tolerance = 1e-3;
};

/// One particle-wall impact (pre-collision): speed towards the wall vn >= 0, tangential speed vt,
/// impact angle from the wall plane atan2(vn, vt) in degrees, particle mass [kg].
struct WallImpact {
  std::uint64_t id;
  double t;
  Vec3d x;
  int wall;
  double vn, vt, angle_deg, mass;
};

/// Where the engine's time goes (wall-clock seconds, accumulated since construction or reset).
struct EngineProfile {
  // sync: the prepares at the t_k (x_i(t_k), bounds, hot test) and the final advance, wrap and copy back.
  double list = 0, clusters = 0, events = 0, local_restarts = 0, sync = 0, other = 0;
  std::size_t drifts = 0, subintervals = 0, list_builds = 0, processed_clusters = 0, failed_clusters = 0,
              global_restarts = 0, edges = 0, hot = 0, hot_edges = 0,
              hot_violators = 0,  // violators of local restarts that were or became hot
              wrap_syncs = 0,     // wrap-reach fallbacks: everybody synchronised and wrapped at a t_k
              wakes = 0,          // local restarts because a particle with resting contacts had an event
              contact_lists = 0,  // rebuilds of the enduring contacts' candidate list
              contact_updates = 0;  // contact updates of the enduring-contact sweeps (quiet contacts skipped)
  double contacts = 0;            // time of the enduring-contact solve [s]
};

struct DriftStats {
  std::size_t pp_collisions = 0, wall_collisions = 0, tc_elastic = 0, rounds = 0, restarts = 0;
  std::size_t list_builds = 0;  ///< Verlet-list rebuilds in this drift
  /// Enduring contacts (CollisionParams::contact_speed > 0): contacts of the network solved at the
  /// drift's start (pairs, walls), its Gauss-Seidel sweeps (of its slowest island), and events
  /// slower than contact_speed.
  std::size_t contacts = 0, wall_contacts = 0, contact_sweeps = 0, contact_events = 0;
  double max_overlap = 0.0;  ///< largest relative overlap (1 - |r|/sigma) after the drift
};

/// A plane wall: points x with dot(normal, x) >= offset are inside; normal is the inward unit normal.
struct WallPlane {
  Vec3d normal;
  double offset = 0.0;
  collision::Material mat{};
};

struct StateArchive;

class CollisionEngine {
 public:
  CollisionEngine(const Domain& domain, CollisionParams params);

  /// Moves every particle of `store` over [t, t + dt] with exact collisions. On entry the store
  /// holds positions at t and the post-kick velocities; on return positions at t + dt (wrapped on
  /// periodic axes) and post-collision velocities / angular velocities. A store without omega
  /// means frictionless rotation-free spheres (mu must then be 0 for particles and walls).
  DriftStats drift(ParticleStore& store, double t, double dt);

  /// Records every applied impact of the following drifts into `recorder` (nullptr: none, the
  /// default). The engine does not own it; it must outlive the drifts it records and have the
  /// engine's density (CollisionParams::rho_p, else std::invalid_argument). Each drift calls its
  /// begin_drift() and finish_drift().
  void set_recorder(CollisionRecorder* recorder);
  [[nodiscard]] CollisionRecorder* recorder() const noexcept { return rec_; }

  /// Older optional logs (off by default; superseded by set_recorder): per-particle pp collision
  /// counts by store index (cumulative since enabled) and every particle-wall impact with the
  /// engine's plane index as `wall` and the angle in degrees (appended; clear it when read).
  void enable_logs(bool on);
  [[nodiscard]] const std::vector<std::uint32_t>& pp_counts() const noexcept { return pp_count_; }
  std::vector<WallImpact>& wall_impacts() noexcept { return impacts_; }

  /// Sync times of the last drift: t, the sub-interval ends, t + dt. A work plan only: the
  /// results do not depend on it (unless EngineProfile::wrap_syncs grew; see the header).
  [[nodiscard]] const std::vector<double>& sync_times() const noexcept { return sync_; }
  /// Wall planes: the box walls of the non-periodic axes (not z when planar), then extra planes.
  [[nodiscard]] const std::vector<WallPlane>& planes() const noexcept { return planes_; }
  /// Adds a plane; its impacts are recorded with wall side records::extra_plane_side(j), j = 0, 1, ...
  void add_plane(const WallPlane& p) {
    side_.push_back(records::extra_plane_side(planes_.size() - n_box_planes_));
    planes_.push_back(p);
  }
  [[nodiscard]] const CollisionParams& params() const noexcept { return params_; }
  /// Size of the largest cluster in the last sub-interval (diagnostic for the choice of K).
  [[nodiscard]] std::size_t largest_cluster() const noexcept { return largest_cluster_; }
  /// Normal impulse each plane received from its enduring contacts in the last drift [N s]
  /// (planes() order; wall events not included). Divided by dt, the force on the wall.
  [[nodiscard]] const std::vector<double>& wall_impulse() const noexcept { return wall_impulse_; }
  /// Friction impulse each plane exerted on the particles of its enduring contacts in the last
  /// drift [N s] (in the plane; planes() order).
  [[nodiscard]] const std::vector<Vec3d>& wall_friction_impulse() const noexcept { return wall_friction_; }

  /// Time per phase and counters, accumulated over drifts (for perf/collision_engine_profile).
  [[nodiscard]] const EngineProfile& profile() const noexcept { return prof_; }
  void reset_profile() noexcept { prof_ = EngineProfile{}; }

  /// Reorders the store (and the engine's per-particle state) by cell of a grid with edge about
  /// the largest diameter, for memory locality. Explicit on purpose: it changes the store order.
  void sort_by_cell(ParticleStore& store);

  /// What the next drifts depend on (TC clocks, the enduring contacts' warm start, the learnt
  /// boost) into / from a checkpoint (solver/checkpoint_state.cpp). load_state expects an object
  /// built from the same case; it throws CheckpointError on a missing or mis-sized entry.
  void save_state(StateArchive& a) const;
  void load_state(const StateArchive& a);

 private:
  // What the predictions and the O(N) sweeps read, one cache line per particle; the spin and
  // mass, needed only when a particle collides, are kept apart (Spin).
  struct alignas(64) Body {
    Vec3d x;     // position at local time t
    double t;    // local time
    Vec3d u;     // velocity
    double r;    // radius
  };
  struct Spin {
    Vec3d w;     // angular velocity (zero without the omega field)
    double m;    // mass
  };
  struct Event {
    double t;
    std::uint32_t lo, hi;        // total-order key (hi >= N: wall hi - N)
    std::uint32_t owner, other;  // owner: the particle whose prediction this is
    std::uint32_t c_owner, c_other;
  };
  struct TaggedImpact {
    WallImpact w;
    std::uint32_t root, attempt;  // kept only if this attempt of this cluster is final
  };
  struct Violation {
    std::uint32_t p;
    double need;  // displacement the particle would need at its current speed over the sub-interval
  };
  /// The records one accepted cluster attempt staged: [wall_begin, wall_end) of Scratch::rec_wall
  /// and [pair_begin, pair_end) of Scratch::rec_pair.
  struct RecordSegment {
    std::uint32_t root, attempt;
    std::size_t wall_begin, wall_end, pair_begin, pair_end;
  };
  struct ClusterStats {
    std::uint32_t pp = 0, wall = 0, tc = 0, contact = 0;
    std::size_t events = 0;
  };
  /// Sums of ClusterStats (integers: thread-count independent in any order).
  struct StatSum {
    std::size_t pp = 0, wall = 0, tc = 0, contact = 0, events = 0;
    void add(const ClusterStats& c) noexcept {
      pp += c.pp; wall += c.wall; tc += c.tc; contact += c.contact; events += c.events;
    }
  };
  struct Packed {
    Vec3d x;   // x_i(t_k) = x_i + u_i (t_k - t_i) at the sub-interval start (prepare; body_ keeps x_i at t_i)
    double c;  // radius + displacement bound
  };
  /// The edge predicate, gap(t_k) < b_i + b_j + 2 eps, on cpack_ records: ci = c_i + 2 eps (hoisted
  /// by the callers' loops over i). One expression for the edge filters, the hot particles' search
  /// and the violators' new-edge search, so that they agree bitwise on every pair.
  [[nodiscard]] bool edge_to(const Vec3d& xi, double ci, const Packed& q) const noexcept {
    const double cut = ci + q.c;
    return norm2(mi_(q.x, xi)) < cut * cut;
  }
  /// Whether the edge (i, q) can hold an event in this sub-interval (length h_): the straight
  /// flights from x(t_k) (cpack_) come within sigma + 2 eps of each other in [0, h_]. An edge that
  /// cannot is still an edge (a collision of i or q with a third particle changes its flight),
  /// but a cluster without any live edge or live wall has no event at all (label_clusters*).
  [[nodiscard]] bool live_pair(std::uint32_t i, std::uint32_t q, double eps2) const noexcept {
    const Vec3d r = mi_(cpack_[q].x, cpack_[i].x);
    const Vec3d v = body_[q].u - body_[i].u;
    const double rv = dot(r, v), vv = norm2(v);
    // Closest approach at s = -r.v / |v|^2 if within [0, h_] (approaching), else at an end.
    const double s = rv < 0.0 ? std::min(h_, -rv / vv) : 0.0;
    const double m = body_[i].r + body_[q].r + eps2;
    return norm2(r + v * s) < m * m;
  }
  /// Whether i's straight flight from x(t_k) comes within 2 eps of a plane in [0, h_].
  [[nodiscard]] bool live_wall(std::uint32_t i, const Vec3d& xi, double eps2) const noexcept {
    const Vec3d& u = body_[i].u;
    const double ri = body_[i].r;
    for (const WallPlane& pl : planes_) {
      const double un = dot(pl.normal, u);
      if (un < 0.0 && dot(pl.normal, xi) - pl.offset - ri + un * h_ < eps2) return true;
    }
    return false;
  }
  struct alignas(64) Scratch {
    std::vector<Event> heap;
    std::vector<Event> best;           // predict_all: the members' first predictions
    std::vector<std::uint64_t> edges;  // link_edges: this thread's edges (lo << 32 | hi)
    std::vector<std::uint32_t> wallc;  // link_edges: this thread's wall candidates
    std::vector<std::uint32_t> roots;  // link_edges: the component roots of this thread's block
    std::vector<std::uint64_t> cross;  // link_edges: edges into a later thread's block
    std::vector<std::uint32_t> rroots; // link_edges: roots (in earlier blocks) of this block's members
    std::uint32_t deg_sum = 0, adj_base = 0, largest_c = 0;  // link_edges: block degree sum, offset, largest component
    std::vector<std::uint32_t> hot;    // prepare: this thread's hot particles
    double bmax = 0.0;                 // link_edges' fused prepare: largest bound of this thread's block
    std::vector<std::uint32_t> members, failed;
    std::vector<Violation> violations;
    std::vector<std::uint32_t> wakes;  // particles with resting contacts that had an event (enduring_contacts.cpp)
    std::vector<TaggedImpact> impacts;
    std::vector<records::WallImpact> rec_wall;  // recorder staging (set_recorder)
    std::vector<records::PairImpact> rec_pair;
    std::vector<RecordSegment> rec_segs;
    std::size_t largest = 0, processed = 0;
    StatSum done;  // the clusters this thread finished in this sub-interval (undone_ taken off at the commit)
    bool overflow = false;
  };

  void load(const ParticleStore& store, double t);
  void rebuild_list(double bmax);
  void find_hot_edges();  // hot_edges_: the hot particles' edges that the Verlet list lacks
  void mark_hot(std::uint32_t p) {
    if (hmark_[p] == hstamp_) return;
    hmark_[p] = hstamp_;
    hot_.push_back(p);
  }
  // The prepare of sub-interval k (x_i(t_k) into cpack_, bounds, graph reset, hot test; with
  // advance, the wrap-reach fallback, also the particle synchronised at t_k and wrapped), per
  // particle; the same arithmetic in prepare's block pass and in link_edges' fused pass.
  struct PrepArgs {
    double tk, h, lo, add, half_skin, eps2;
    double wrap_left;  // wrap reach left before the fallback must synchronise (drift())
    Vec3d w, f;        // the drift's frame velocity w_ and the frame offset f_ at t_k
    bool advance, have;
  };
  // hot_ from the first nt threads' Scratch::hot lists (in thread order: ascending), and whether
  // the Verlet list can be kept with b_max = bmax (the rule in drift()).
  bool collect_hot(double bmax, const PrepArgs& pa, std::size_t nt);
  double prepare_one(std::size_t i, const PrepArgs& a, std::vector<std::uint32_t>& hot);
  // pa != nullptr: the prepare is fused into the region (each thread prepares its own block, then
  // the list check, hot_ and find_hot_edges on one thread); returns false, with nothing linked,
  // when the list must be rebuilt or b_max passes pa->wrap_left (fused_bmax_ holds b_max).
  // t_prep_end_: when the prepare ended.
  bool link_edges(const PrepArgs* pa = nullptr);
  std::size_t label_clusters();
  void link_edges_serial();  // one thread: the O(edges) serial graph (no atomics, no O(N) passes)
  [[nodiscard]] bool within_wall_reach(std::uint32_t i, const Vec3d& xi, double eps2) const noexcept;
  std::size_t label_clusters_serial();
  void reset_graph();  // parent_ = identity, deg_ = csize_ = 0 (what link_edges expects), cpack_ radii + current bounds
  void process_all(const std::vector<std::uint32_t>& roots, double t0, double t1);
  void prefetch_ahead(const std::uint32_t* roots, std::ptrdiff_t c, std::ptrdiff_t end) const noexcept;
  void prefetch_collision(std::uint32_t p) const noexcept;
  void prefetch_member(std::uint32_t q) const noexcept;
  void process_cluster(std::uint32_t r, Scratch& sc, double t0, double t1);
  void predict(std::uint32_t p, std::uint32_t r, Scratch& sc, double t1);
  void predict_walls(std::uint32_t p, Event& best, double t1) const noexcept;
  /// sc.best: no event yet for each member (slot_ set); push_best: its events onto sc.heap.
  void clear_best(Scratch& sc);
  void push_best(Scratch& sc);
  void predict_all(Scratch& sc, double t1);
  void predict_live(Scratch& sc, double t1);
  [[nodiscard]] double pair_time(std::uint32_t a, std::uint32_t b) const noexcept;
  void restore(std::uint32_t p);
  [[nodiscard]] double max_overlap() const;
  /// Cluster label of p in the current edge graph (a particle without an edge is its own
  /// cluster); compresses the path (serial phases only).
  std::uint32_t root_of(std::uint32_t p);
  void add_edges(std::size_t from);

  Domain dom_;
  MinimumImage mi_;  // dom_.separation, bitwise, for the pair loops
  CollisionParams params_;
  std::vector<WallPlane> planes_;
  std::vector<std::int32_t> side_;  // recorded wall side of each plane
  std::size_t n_box_planes_ = 0;
  CollisionRecorder* rec_ = nullptr;
  bool logs_ = false;
  bool rot_ = false;  // store has omega
  bool par_ = false;  // run the OpenMP loops in parallel this drift
  const std::uint64_t* ids_ = nullptr;  // store ids during drift (wall log, recorder)

  std::size_t n_ = 0;
  double r_max_ = 0.0, d_min_ = 0.0, l_max_ = 0.0, eps_ = 0.0;
  std::uint32_t stamp_ = 0, vstamp_ = 0;
  std::vector<Body> body_;
  std::vector<double> bound_;          // displacement bound b_i of this sub-interval [m]
  std::vector<std::uint32_t> count_;   // event counters (prediction invalidation)
  std::vector<std::uint32_t> last_;    // partner of the most recent event (N + w: wall w)
  std::vector<double> t_last_;         // time of the most recent collision (TC clock)
  std::vector<std::uint32_t> pp_count_;
  std::vector<std::uint32_t> touched_;  // stamp of the attempt that saved the state
  std::vector<std::uint32_t> visit_;    // stamp of the cluster search that reached the particle
  std::vector<Spin> spin_;
  std::vector<Body> saved_body_;
  std::vector<Vec3d> saved_w_;
  std::vector<std::uint32_t> saved_last_;
  std::vector<double> saved_t_last_;
  std::vector<std::uint32_t> saved_pp_;

  NeighborList nl_;
  bool list_ok_ = false;                // nl_ was built for the current particle set
  std::vector<Vec3d> x_build_;          // positions at the last list build
  // Hot particles of the sub-interval (hmark_ == hstamp_) and their edges missing from the list.
  std::vector<std::uint32_t> hot_, hmark_;
  std::uint32_t hstamp_ = 0;
  std::vector<std::uint64_t> hot_edges_, hot_cells_;
  std::vector<Vec3d> x_end_;            // positions returned by the last drift (list reuse check)
  std::vector<double> r_end_;
  // Edge graph of the sub-interval (rebuilt by label_clusters): the edges (lo << 32 | hi), the
  // particles that have one (emark_ == estamp_) with their adjacency rows [abeg_, aend_) of adj_,
  // and, for those, the union-find forest parent_ (flattened: the cluster label, the smallest index).
  std::vector<std::uint64_t> epairs_;
  std::vector<std::uint32_t> slot_;     // position of a particle in its cluster's member list
  std::vector<std::uint32_t> emark_, rmark_, deg_, abeg_, aend_, adj_, involved_, wallc_;
  std::uint32_t estamp_ = 0;
  // Live particles of the sub-interval (lmark_ == lstamp_: a live edge or wall, live_pair and
  // live_wall) and live components (clive_[root] == lstamp_): only those are processed.
  std::vector<std::uint32_t> lmark_, clive_;
  std::uint32_t lstamp_ = 0;
  // The live particles of each live component with edges, [lbeg_[root], lend_[root]) of live_
  // (label_clusters_serial), and whether process_cluster may start from them (live_members_: the
  // first round of a sub-interval, in which no particle has been moved yet).
  std::vector<std::uint32_t> live_, lbeg_, lend_;
  bool live_members_ = false;
  double h_ = 0.0;                      // length of the sub-interval being linked
  // Moving frame (header, "Displacement bounds"): the drift's frame velocity w_ (the particles'
  // mean velocity along the periodic axes, zero along the others) and the frame's offset f_ since
  // the last list build (x_build_ and the list's cell grid are positions at the build; a position
  // at t_k is compared with them as x_i(t_k) - f_).
  Vec3d w_{}, f_{};
  std::vector<Packed> cpack_;           // x(t_k), R + b per particle (link_edges)
  std::vector<std::uint32_t> parent_;
  int team_ = 1;                        // threads of link_edges' region (blocks of its scratch)
  double fused_bmax_ = 0.0, t_prep_end_ = 0.0;  // link_edges' fused prepare: b_max, end time
  std::size_t hot_cap_ = 0;             // the list is kept with at most this many hot particles
  std::vector<std::uint8_t> flag_;
  std::vector<std::uint32_t> roots_, redo_, attempt_, csize_;
  double boost_ = 1.0;  // K multiplier learnt from cluster sizes (see header)
  double skin_scale_ = 1.0;  // Verlet skin factor of this drift (CollisionParams::neighbor_skin_phi)
  double skin_adapt_ = 1.0;  // adaptive Verlet skin factor (CollisionParams::neighbor_skin_adapt)
  std::uint32_t list_dstamp_ = 0;  // dstamp_ of the drift that built the current list
  double skin_fraction_ = 0.2;  // skin_fraction of this drift (CollisionParams::skin_fraction_phi)
  std::vector<ClusterStats> cstats_;
  // counted_[r] == stamp_: cluster r's last attempt in this sub-interval finished and its cstats_
  // are in a thread's Scratch::done; when a local restart redoes it or merges it into another
  // cluster they move to undone_ (so no pass over the roots is needed at the commit).
  std::vector<std::uint32_t> counted_;
  StatSum undone_;
  void uncount(std::uint32_t r) noexcept {
    if (counted_[r] != stamp_) return;
    counted_[r] = 0;
    const ClusterStats& c = cstats_[r];
    undone_.pp += c.pp; undone_.wall += c.wall; undone_.tc += c.tc; undone_.contact += c.contact;
    undone_.events += c.events;
  }
  // Enduring contacts (enduring_contacts.cpp). The network of the drift's start, its impulses kept
  // by particle ids for the next drift's warm start, and the resting pairs: contacts that cannot
  // touch during the drift unless one of them takes part in an event (pair time beyond t + dt),
  // kept out of the edge graph; an event of such a particle wakes it (a local restart adds its
  // resting pairs as edges, and they stay edges while awake_ == dstamp_, i.e. for the drift).
  struct Contact {
    std::uint32_t i, j;   // j >= N: plane j - N
    std::uint32_t k;      // its candidate (cand_)
    Vec3d n;              // unit normal from i towards j (the plane)
    double target;        // least separation speed after the solve [m/s]
    collision::ContactImpulse acc;
    collision::ContactSide a, b;   // b: all zero for a plane
    double mu;
  };
  struct WarmStart {
    std::uint64_t a, b;   // the particles' ids (a < b), or id and ~plane
    collision::ContactImpulse acc;
  };
  // Candidates of the network: pairs (i < j, by i then j) and walls (j >= N, after i's pairs) that
  // were closer than cand_reach_ = contact_speed dt + skin when the list was built at positions
  // cand_x_. The list holds every contact of a later drift as long as the particles are the same
  // (cand_ids_) and none has moved more than skin / 2 since. cand_acc_: each candidate's impulse of
  // the last drift (zero if it was no contact), the warm start.
  struct Candidate {
    std::uint32_t i, j;
  };
  std::vector<Candidate> cand_;
  std::vector<collision::ContactImpulse> cand_acc_;
  std::vector<Vec3d> cand_x_;
  std::vector<std::uint64_t> cand_ids_;
  double cand_reach_ = 0.0, cand_skin_ = 0.0;
  std::vector<Contact> contacts_;
  // The network's islands: union-find parents by particle, each contact's island, the contacts
  // grouped by island (island s: isl_order_[isl_off_[s], isl_off_[s + 1])), a fill cursor.
  std::vector<std::uint32_t> isl_parent_, isl_of_, isl_order_, isl_off_, isl_fill_;
  // The sweeps' quiet test: moved_[i], the sum of the contact-point speed changes particle i has had
  // in this solve; per contact, moved_ of its particles at its last update, the residual that update
  // left, and the factor by which a change of its particles can change it (friction's cone).
  struct Quiet {
    double seen_i, seen_j, residual, coupling;
  };
  std::vector<double> moved_;
  std::vector<Quiet> quiet_;
  std::vector<WarmStart> warm_;
  std::vector<std::uint32_t> rest_off_, rest_adj_;   // resting partners of i: rest_adj_[rest_off_[i], rest_off_[i+1])
  std::vector<std::uint32_t> awake_;
  std::uint32_t dstamp_ = 0;
  std::vector<double> wall_impulse_;
  std::vector<Vec3d> wall_friction_;
  CellList contact_cells_;
  /// Finds and solves the network at the drift's start [t, t + dt] (body_ synchronised at t);
  /// fills st's contact counts and the resting pairs.
  void solve_contacts(double t, double dt, DriftStats& st);
  /// Rebuilds cand_ for the given reach (rmax: the largest radius), carrying the impulses over by
  /// particle ids.
  void build_candidates(double reach, double skin, double rmax);
  /// The candidates' impulses of the last drift by particle ids, sorted by ids (the warm start).
  void candidate_impulses(std::vector<WarmStart>& out) const;
  /// Whether (i, q) is a resting pair of two particles that are not awake (then it is no edge).
  [[nodiscard]] bool resting(std::uint32_t i, std::uint32_t q) const noexcept {
    if (rest_off_.empty() || awake_[i] == dstamp_ || awake_[q] == dstamp_) return false;
    for (std::uint32_t k = rest_off_[i], e = rest_off_[i + 1]; k < e; ++k)
      if (rest_adj_[k] == q) return true;
    return false;
  }
  /// After an event of p: true (and p woken, listed in sc.wakes) if p has resting pairs and was
  /// not awake. p is in the caller's cluster: no other thread reads or writes its mark.
  bool wake(std::uint32_t p, Scratch& sc) {
    if (rest_off_.empty() || rest_off_[p] == rest_off_[p + 1] || awake_[p] == dstamp_) return false;
    awake_[p] = dstamp_;
    sc.wakes.push_back(p);
    return true;
  }
  std::vector<std::uint32_t> woken_;  // a local restart's woken particles and their resting groups
  std::size_t largest_cluster_ = 0;
  std::vector<Scratch> scratch_;
  std::vector<double> sync_;
  std::vector<double> scratch_block_;  // per-block sums of |u|^2
  std::vector<WallImpact> impacts_;
  EngineProfile prof_;
};

}  // namespace sluice
