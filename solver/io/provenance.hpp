// The provenance of a run, written into its output folder when the run starts so that the folder
// is self-contained (docs/output.md, `provenance.json` and `case.toml`):
//   case.toml        a byte-for-byte copy of the case file as run
//   provenance.json  sluice version, git commit, compiler and build type; the command line, the
//                    case file's path as given, the OpenMP thread count, the machine (host name,
//                    CPU model, logical CPUs, operating system) and the start time (UTC); each
//                    particle source's id range and the [trajectories] groups
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace sluice {

/// Version of provenance.json's layout (its key format_version).
inline constexpr int provenance_format_version = 1;

struct Provenance {
  std::filesystem::path case_file;          ///< the case file as given on the command line
  std::vector<std::string> command_line;    ///< argv, word by word
};

/// What the scene knows about where its particles come from.
struct ParticleOrigins {
  std::vector<std::pair<std::uint64_t, std::uint64_t>> source_ids;   ///< [first, last) id per source
  std::vector<std::size_t> trajectory_sources;   ///< [trajectories] sources (1-based)
  std::size_t random_source = 0, random_count = 0;   ///< [trajectories] random draw (count 0: none)
};

/// provenance.json's text for a run on `threads` threads.
[[nodiscard]] std::string provenance_json(const Provenance& p, const ParticleOrigins& origins, int threads);

/// Creates `dir` if needed and writes case.toml and provenance.json into it, each atomically.
/// Throws OutputError (hdf5_snapshot.hpp).
void write_provenance(const std::filesystem::path& dir, const Provenance& p, const ParticleOrigins& origins,
                      int threads);

}  // namespace sluice
