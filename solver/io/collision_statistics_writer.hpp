// collisions.h5: the collision statistics of a run (HDF5 1.10 C API), the layout of
// docs/output.md, section `collisions.h5` (its own format_version, 1).
//
//   /                 attributes: format_version (int32, 1), sluice_version (string)
//   /wall_impacts     attribute count (uint64): W, every applied particle-wall impact in time order
//     time (W) s, position (W, 3) m, wall (W) int32, normal_speed (W) m/s, tangential_speed (W) m/s,
//     angle (W) rad, id (W) uint64, mass (W) kg
//   /pair_impacts     attribute count (uint64): P, every applied particle-particle impact in time order
//     time (P) s, id_a (P) uint64, id_b (P) uint64, normal_speed (P) m/s, tangential_speed (P) m/s,
//     angle (P) rad
//   /pair_counts      attribute count (uint64): N, one row per particle of the final store (store order)
//     id (N) uint64, count (N) uint64: particle-particle collisions the particle took part in
// Every dataset carries a string attribute `units`. Conventions of the records (pre-collision
// centre velocities, angle = atan2(v_n, v_t), wall side codes): solver/particles/collision_record.hpp.
#pragma once

#include <filesystem>

#include <vector>

#include "solver/io/record_store.hpp"
#include "solver/particles/collision_record.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice {

/// Format version of collisions.h5 (root attribute format_version); bumped on any incompatible
/// change of that file, independently of the snapshots' output_format_version.
inline constexpr int collision_statistics_format_version = 1;

/// Writes `recorder`'s records and, for every particle of `final_store`, its pair-collision count
/// to a new HDF5 file (replacing any file of that name). Throws OutputError (hdf5_snapshot.hpp)
/// whose message starts with the file name.
void write_collision_statistics(const std::filesystem::path& file, const CollisionRecorder& recorder,
                                const ParticleStore& final_store);

/// The tables of collisions.h5 (wall_impacts, pair_impacts) and the record store of
/// DIR/collisions.h5 (segments in DIR/collisions.d).
[[nodiscard]] std::vector<RecordTable> collision_tables();
[[nodiscard]] RecordStore collision_store(const std::filesystem::path& dir);

/// The records `recorder` holds as a record segment (record_store.hpp): wall_impacts and
/// pair_impacts as in collisions.h5, each group with `first` = wall_first() resp. pair_first();
/// no pair_counts. Throws OutputError.
void write_collision_segment(const std::filesystem::path& file, const CollisionRecorder& recorder);

/// Merges the store's segments into its collisions.h5 with the pair counts of `recorder` for
/// `final_store`, and removes them. Throws OutputError.
void merge_collision_statistics(const RecordStore& store, const CollisionRecorder& recorder,
                                const ParticleStore& final_store);

/// Every wall impact of a collisions.h5 (or of a segment), in its order. Throws OutputError.
[[nodiscard]] std::vector<records::WallImpact> read_wall_impacts(const std::filesystem::path& file);

}  // namespace sluice
