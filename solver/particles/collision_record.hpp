// Collision records: every particle-wall and particle-particle impact that a drift applied, as
// plain records, and the recorder that collects them over a run (collisions.h5, docs/output.md).
//
// What is recorded, all pre-collision, at the instant of contact:
//  * WallImpact: centre position x, the wall side (box sides 0 x-lo, 1 x-hi, 2 y-lo, 3 y-hi,
//    4 z-lo, 5 z-hi; a CollisionEngine extra plane j (add_plane) is 6 + j), and the particle
//    centre velocity u relative to the (resting) wall split along the wall normal n pointing from
//    the particle into the wall: v_n = u . n > 0, v_t = |u - v_n n|. Impact angle between the
//    velocity and the wall plane: angle = atan2(v_n, v_t) in [0, pi/2] rad (pi/2 = head-on).
//  * PairImpact: the two ids (id_a < id_b) and the centre relative velocity g = u_a - u_b split
//    along the line of centres n (from a to b, so approaching means v_n = g . n > 0) and the
//    tangent plane: v_t = |g - v_n n|; angle = atan2(v_n, v_t) w.r.t. the tangent plane.
//  Rotation is left out of both on purpose: the impact angle is the one of the translational
//  motion (the erosion literature's impact angle); the surface slip that sets the sliding/sticking
//  regime of the hard-sphere operator (kernels/collision/hard_sphere.hpp) also contains R omega x n.
// Only applied impacts are recorded (the collision operator acted: regime sliding or sticking),
// so the counts equal DriftStats::pp_collisions / wall_collisions. A drift that processes work
// it later undoes (the engine's local and global restarts) stages records per cluster attempt and
// hands over only the accepted ones.
//
// Determinism: a drift appends into per-thread stages (no locks: thread t only touches stage t),
// then finish_drift() merges them and sorts the drift's records by a total order on all their
// fields (time, ids, wall, then the remaining values), so the stored sequence does not depend on
// the thread count or on which thread processed what.
// Memory: 48 bytes per pair impact, 80 per wall impact, kept until drop_records() (after they are
// written to a record segment, docs/output.md) or clear().
// Units: SI (s, m, m/s, rad, kg).
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

#include "kernels/core/vec3.hpp"

namespace sluice {

// Own namespace: CollisionEngine's older wall log (enable_logs) still owns the name
// sluice::WallImpact (degrees, engine plane index).
namespace records {

/// One applied particle-wall impact (see the file head for the conventions).
struct WallImpact {
  double t;          ///< time of contact [s]
  Vec3d x;           ///< particle centre at contact [m]
  double v_n;        ///< normal speed towards the wall, > 0 [m/s]
  double v_t;        ///< tangential speed of the centre [m/s]
  double angle;      ///< atan2(v_n, v_t) [rad]: 0 grazing, pi/2 head-on
  std::uint64_t id;  ///< particle id
  double mass;       ///< particle mass [kg]
  std::int32_t wall; ///< side: 0 x-lo, 1 x-hi, 2 y-lo, 3 y-hi, 4 z-lo, 5 z-hi; 6 + j engine extra plane j
};

/// One applied particle-particle impact.
struct PairImpact {
  double t;                 ///< time of contact [s]
  std::uint64_t id_a, id_b; ///< the two ids, id_a < id_b
  double v_n;               ///< approach speed along the line of centres, > 0 [m/s]
  double v_t;               ///< tangential part of the centre relative velocity [m/s]
  double angle;             ///< atan2(v_n, v_t) [rad]: 0 grazing, pi/2 head-on
};

/// Wall side of box axis k (0, 1, 2) and its high (true) or low (false) end.
[[nodiscard]] constexpr std::int32_t box_side(int axis, bool high) noexcept { return 2 * axis + (high ? 1 : 0); }
/// Side code of the extra plane j of a CollisionEngine.
[[nodiscard]] constexpr std::int32_t extra_plane_side(std::size_t j) noexcept {
  return 6 + static_cast<std::int32_t>(j);
}

}  // namespace records

/// Collects the impacts of a run. A drift (CollisionEngine::drift, free_flight) that is given a
/// recorder calls begin_drift() serially, appends from its threads into their own stages, and
/// calls finish_drift() serially at its end. Users read the sequences after any drift.
struct StateArchive;

class CollisionRecorder {
 public:
  /// rho_p: particle density [kg/m^3], the mass of free_flight's wall records (the engine uses
  /// its own CollisionParams::rho_p and refuses a recorder with another density).
  /// expected_ids: pair counts are pre-sized for ids 0 .. expected_ids - 1 (they grow as needed).
  explicit CollisionRecorder(double rho_p, std::size_t expected_ids = 0);

  [[nodiscard]] double density() const noexcept { return rho_p_; }

  // --- the drift's side -------------------------------------------------------------------
  /// Serial. Discards anything staged and not finished, makes at least `threads` empty stages.
  void begin_drift(int threads);
  /// The stage of thread t (0 <= t < threads of begin_drift); thread t alone may touch it.
  [[nodiscard]] std::vector<records::WallImpact>& wall_stage(int t) { return stages_[static_cast<std::size_t>(t)].wall; }
  [[nodiscard]] std::vector<records::PairImpact>& pair_stage(int t) { return stages_[static_cast<std::size_t>(t)].pair; }
  /// Appends [first, last) to stage t (thread t alone), its buffer grown geometrically (kept
  /// between drifts, it would otherwise be reallocated at every new largest drift).
  void stage_walls(int t, const records::WallImpact* first, const records::WallImpact* last);
  void stage_pairs(int t, const records::PairImpact* first, const records::PairImpact* last);
  /// Serial, once per drift: moves the staged records, in thread order, to the end of the run's
  /// sequences, sorts the part that this drift added (total order on all fields), and adds the
  /// drift's pair impacts to the per-id counts.
  void finish_drift();

  // --- the reader's side ------------------------------------------------------------------
  /// Every recorded impact, drift after drift, each drift's records sorted by (t, id, wall, ...)
  /// resp. (t, id_a, id_b, ...).
  [[nodiscard]] const std::vector<records::WallImpact>& wall_impacts() const noexcept { return wall_; }
  [[nodiscard]] const std::vector<records::PairImpact>& pair_impacts() const noexcept { return pair_; }
  /// Pair collisions per particle id (entry id; ids beyond the vector have 0): each pair impact
  /// counts for both its particles.
  [[nodiscard]] const std::vector<std::uint64_t>& pair_counts() const noexcept { return counts_; }
  [[nodiscard]] std::uint64_t pair_count(std::uint64_t id) const noexcept {
    return id < counts_.size() ? counts_[static_cast<std::size_t>(id)] : 0;
  }
  /// Forgets every record and count (keeps the capacity).
  void clear();

  /// Records written elsewhere (a record segment) before the ones held: wall_impacts()[k] is wall
  /// impact wall_first() + k of the run; the counts keep every pair impact.
  [[nodiscard]] std::uint64_t wall_first() const noexcept { return wall_first_; }
  [[nodiscard]] std::uint64_t pair_first() const noexcept { return pair_first_; }
  [[nodiscard]] std::uint64_t wall_total() const noexcept { return wall_first_ + wall_.size(); }
  [[nodiscard]] std::uint64_t pair_total() const noexcept { return pair_first_ + pair_.size(); }
  /// Forgets the records held (they have been written), keeping the counts: the next record
  /// held is number wall_total() resp. pair_total() of the run.
  void drop_records();

  /// The run's first `walls` wall and `pairs` pair records (default: all) into / from a checkpoint
  /// (solver/checkpoint_state.cpp; the records only grow, so a prefix is the state of an earlier
  /// drift): the offsets wall_first(), pair_first(), the records held up to those totals (at least
  /// the first ones held, else std::logic_error) and the counts. load_state expects an object
  /// built from the same case; it throws CheckpointError on a missing or mis-sized entry.
  void save_state(StateArchive& a, std::size_t walls = static_cast<std::size_t>(-1),
                  std::size_t pairs = static_cast<std::size_t>(-1)) const;
  void load_state(const StateArchive& a);

 private:
  /// v += [first, last), the capacity at least doubled when it grows.
  template <class T>
  static void append(std::vector<T>& v, const T* first, const T* last);
  struct Stage {
    std::vector<records::WallImpact> wall;
    std::vector<records::PairImpact> pair;
  };
  double rho_p_;
  std::vector<Stage> stages_;
  std::vector<records::WallImpact> wall_;
  std::vector<records::PairImpact> pair_;
  std::vector<std::uint64_t> counts_;
  std::uint64_t wall_first_ = 0, pair_first_ = 0;
};

}  // namespace sluice
