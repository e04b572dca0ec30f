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

}  // namespace sluice
