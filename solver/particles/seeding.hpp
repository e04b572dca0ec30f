// Seeding: the initial particles of a case, from its [[particles.init]] sources, reproducibly.
//
// Sources are placed in order; every particle avoids every particle placed before it (also those
// of earlier sources) and stays inside the domain (a full radius from each wall; periodic axes wrap).
//   random  - random sequential addition (RSA): uniform trial centres, rejected on overlap, tested
//             against a uniform grid of cells no smaller than the largest diameter, so each trial
//             looks at 27 (9 in 2D) cells: O(N) for N particles. RSA jams at a volume fraction of
//             about 0.38 in 3D (0.547 for discs in 2D; Torquato, Random Heterogeneous Materials,
//             2002), and the number of trials explodes before that, so requests above
//             rsa_limit_3d / rsa_limit_2d are refused (the parser says so and points to `lattice`).
//   lattice - simple-cubic sites in a box, optionally jittered within the free gap (up to pi/6 =
//             0.52 in 3D with touching spheres); filled in order x fastest, then z, then y.
//   line    - evenly spaced along a segment, every second particle (indices 1, 3, ...) displaced
//             by the source's stagger (a zig-zag);  list - explicit positions.
// Velocities: a source's velocity spec (mean plus random_speed). A source with velocity = "inlet"
// (VelocitySpec::from_inlet) is seeded at rest here: the scene sets those velocities from the
// fluid's inlet profile after seeding (seeding knows no fluid), using the id ranges returned.
// Randomness: std::mt19937_64 (its output sequence is fixed by the C++ standard) mapped to doubles
// by our own uniform01 (the standard distributions are implementation-defined), so a seed gives
// the same particles with every compiler and library.
// Ids are 64-bit, globally unique: 0, 1, 2, ... in placement order (after the largest id already
// in the store), so the particles of one source have consecutive ids: seed_particles returns the
// [first, last) id range of each source, and trajectory_ids resolves [trajectories] against them.
// Units: SI.
#pragma once

#include <cstdint>
#include <stdexcept>
#include <utility>
#include <vector>

#include "solver/io/case_params.hpp"
#include "solver/particles/domain.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice::seeding {

/// Largest volume fraction accepted for random placement in 3D: RSA jams at 0.384 and needs ever
/// more trials before; 0.35 still completes 1e5 particles in about a second.
inline constexpr double rsa_limit_3d = 0.35;
/// Largest area fraction accepted for random placement of discs (planar): RSA jams at 0.547.
inline constexpr double rsa_limit_2d = 0.50;
/// Default lattice pitch as a multiple of the largest diameter (a 1 % gap: no touching pairs).
inline constexpr double default_lattice_pitch = 1.01;

/// Maps 64 random bits to a double uniform in [0, 1): the top 53 bits times 2^-53.
[[nodiscard]] constexpr double uniform01(std::uint64_t bits) noexcept {
  return static_cast<double>(bits >> 11) * 0x1.0p-53;
}

/// Fraction of the region's volume (of its x-y area when planar) a random source asks to fill,
/// with the mean of d^3 (d^2) of its diameter distribution.
[[nodiscard]] double requested_fraction(const RandomSource& src, bool planar);

/// Number of lattice sites a lattice source has inside its region and the domain.
[[nodiscard]] std::size_t lattice_capacity(const LatticeSource& src, const Domain& domain);

/// Position of particle i of a line source: from + i/(count-1) (to - from), plus the stagger for
/// odd i (before the planar mid-plane and the periodic wrap are applied).
[[nodiscard]] Vec3d line_position(const LineSource& src, std::size_t i);

/// Smallest centre distance between two particles of a line source (+inf for fewer than two),
/// counting the stagger; the line's particles overlap iff it is below the diameter. Exact: pairs
/// i, i + k are k steps apart, plus or minus the stagger for odd k, and only the k up to
/// |stagger| / |step| + 2 can be nearest.
[[nodiscard]] double line_min_separation(const LineSource& src);

/// Thrown when a source cannot be placed (overlap in an explicit list, RSA gave up, ...).
class SeedingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Ids [first, second) of the particles one source created (first == second: none).
using IdRange = std::pair<std::uint64_t, std::uint64_t>;

/// Places every source into `store` (appending) and returns the id range of each source, in the
/// order of `sources` (the return value may be ignored). Throws SeedingError naming the source's
/// origin. Sources with velocity = "inlet" are left at rest (the scene sets them, see above).
std::vector<IdRange> seed_particles(ParticleStore& store, const std::vector<InitSource>& sources,
                                    const Domain& domain);

/// The ids whose trajectories are recorded: every id of each source in `traj.sources`, plus
/// `traj.random_count` ids drawn without repetition from source `traj.random_source` (1-based
/// indices into `ranges`, as returned by seed_particles). The draw is selection sampling (Knuth,
/// TAOCP vol. 2, 3.4.2, Algorithm S) over the source's ids in order with std::mt19937_64 seeded
/// with `traj.random_seed` and uniform01: reproducible with every compiler and library, and the
/// same ids for the same seed whatever else the case records. Returned sorted, without duplicates
/// (an id both listed and drawn appears once). Throws std::invalid_argument if a source index is
/// outside [1, ranges.size()] or the source has fewer than random_count particles.
[[nodiscard]] std::vector<std::uint64_t> trajectory_ids(const TrajectoryParams& traj,
                                                        const std::vector<IdRange>& ranges);

/// Number of particles the sources will create (for reserve, memory estimates and the parser's
/// checks of [trajectories]).
[[nodiscard]] std::size_t particle_count(const std::vector<InitSource>& sources, const Domain& domain);

/// Largest diameter over all sources [m] (0 without sources).
[[nodiscard]] double max_diameter(const std::vector<InitSource>& sources);

}  // namespace sluice::seeding
