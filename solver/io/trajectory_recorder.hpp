// TrajectoryRecorder: the paths of a chosen set of particles (by id), sampled whenever the time
// loop asks, written as trajectories.h5 (HDF5 1.10 C API, docs/output.md, section
// `trajectories.h5`, its own format_version, 2):
//
//   /            attributes: format_version (int32, 2), sluice_version (string),
//                            samples (uint64): M, particles (uint64): K
//   /time        float64 (M)        s     sample times
//   /id          uint64  (K)        -     tracked ids, in the order given to the constructor
//   /source      uint32  (K)        -     1-based [[particles.init]] source of each (0: none)
//   /listed      uint8   (K)        -     1: its source is in [trajectories] sources, 0: drawn at
//                                         random (both only after set_groups)
//   /position    float64 (M, K, 3)  m     centre of particle k at sample m
//   /velocity    float64 (M, K, 3)  m/s   its translational velocity
// Every dataset carries a string attribute `units`. A tracked id that is not in the store at a
// sample (not inserted yet, or removed) has NaN position and velocity there.
//
// Lookup: the store index of each tracked id is cached and checked at every sample (K compares);
// only when the store order changed (CollisionEngine::sort_by_cell, insertions, removals) is it
// rebuilt with one pass over the store. Memory: 6 doubles per particle and sample held
// (150 particles x 1000 samples: 7 MB), until drop_samples(). Units: SI.
#pragma once

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <unordered_map>
#include <vector>

#include "kernels/core/vec3.hpp"
#include "solver/io/provenance.hpp"
#include "solver/io/record_store.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice {

/// Format version of trajectories.h5 (root attribute format_version).
/// 2: /source and /listed (the trajectory groups) added.
inline constexpr int trajectory_format_version = 2;

struct StateArchive;

class TrajectoryRecorder {
 public:
  /// Tracks these ids (each at most once, else std::invalid_argument); none is allowed.
  explicit TrajectoryRecorder(std::vector<std::uint64_t> ids);

  /// Records the source of each tracked id and whether it is tracked as part of a listed source
  /// (written as /source and /listed).
  void set_groups(const ParticleOrigins& origins);

  /// Appends one sample at time t [s] of every tracked particle of `store`.
  void sample(double t, const ParticleStore& store);

  /// Writes every sample so far to a new HDF5 file (replacing any file of that name); may be
  /// called again later (e.g. at every snapshot) to rewrite it. Throws OutputError
  /// (hdf5_snapshot.hpp) whose message starts with the file name.
  void write(const std::filesystem::path& file) const;

  /// Writes the samples held as a record segment (record_store.hpp; docs/output.md, "Record
  /// segments"): time, position and velocity of those samples, `first` = first_sample(), and id.
  void write_segment(const std::filesystem::path& file) const;
  /// Forgets the samples held (they have been written): the next one is number total_samples().
  void drop_samples();
  /// Samples written elsewhere (a record segment) before the ones held.
  [[nodiscard]] std::uint64_t first_sample() const noexcept { return first_; }
  [[nodiscard]] std::uint64_t total_samples() const noexcept { return first_ + time_.size(); }

  [[nodiscard]] const std::vector<std::uint64_t>& ids() const noexcept { return ids_; }
  [[nodiscard]] const std::vector<std::uint32_t>& sources() const noexcept { return source_; }
  [[nodiscard]] const std::vector<std::uint8_t>& listed() const noexcept { return listed_; }
  /// The samples held (all of them until drop_samples()).
  [[nodiscard]] std::size_t samples() const noexcept { return time_.size(); }
  [[nodiscard]] const std::vector<double>& times() const noexcept { return time_; }
  /// Position / velocity of tracked particle k (index into ids()) at sample m.
  [[nodiscard]] Vec3d position(std::size_t m, std::size_t k) const noexcept { return at(pos_, m, k); }
  [[nodiscard]] Vec3d velocity(std::size_t m, std::size_t k) const noexcept { return at(vel_, m, k); }
  /// Reserves room for this many samples.
  void reserve(std::size_t samples);

  /// The run's first `samples` samples (default: all) into / from a checkpoint
  /// (solver/checkpoint_state.cpp): the offset first_sample() and the samples held up to that
  /// total (at least the first one held, else std::logic_error). load_state expects an object
  /// built from the same case; it throws CheckpointError on a missing or mis-sized entry.
  void save_state(StateArchive& a, std::size_t samples = static_cast<std::size_t>(-1)) const;
  void load_state(const StateArchive& a);

 private:
  [[nodiscard]] Vec3d at(const std::vector<double>& v, std::size_t m, std::size_t k) const noexcept {
    const std::size_t o = 3 * (m * ids_.size() + k);
    return {v[o], v[o + 1], v[o + 2]};
  }
  void relocate(const ParticleStore& store);

  std::vector<std::uint64_t> ids_;
  std::unordered_map<std::uint64_t, std::size_t> slot_;  // id -> k
  std::vector<std::size_t> index_;                       // k -> store index (npos: absent)
  std::vector<double> time_;
  std::vector<double> pos_, vel_;  // (M, K, 3) row-major
  std::vector<std::uint32_t> source_;   // k -> 1-based source (empty: groups not set)
  std::vector<std::uint8_t> listed_;    // k -> 1 if its source is listed
  std::uint64_t first_ = 0;             // samples dropped before time_[0]
};

/// The table of trajectories.h5 (its samples) and the record store of DIR/trajectories.h5
/// (segments in DIR/trajectories.d) of `rec`'s particles; `rec` must outlive the store.
[[nodiscard]] std::vector<RecordTable> trajectory_tables();
[[nodiscard]] RecordStore trajectory_store(const std::filesystem::path& dir, const TrajectoryRecorder& rec);

/// Merges the store's segments into its trajectories.h5 (the layout of the file head) with the
/// tracked ids and groups of `rec`, and removes them. Throws OutputError.
void merge_trajectories(const RecordStore& store, const TrajectoryRecorder& rec);

}  // namespace sluice
