// Checkpoint files (checkpoint.h5 in the output folder, docs/output.md, section `checkpoint.h5`):
// a StateArchive as HDF5, one dataset per entry ("fluid/u_0" is dataset u_0 of group /fluid):
// float64 arrays, uint64 arrays (counters, ids, flags) and fixed-length strings, all rank 1
// (strings scalar), plus the root attributes format_version (int32) and sluice_version (string).
// Written atomically: a temporary file in the same folder, flushed to disk (fsync), renamed over
// the old checkpoint, and the folder synced, so a kill at any instant leaves the previous or the
// new checkpoint complete, never a mix.
#pragma once

#include <filesystem>

#include "solver/io/state_archive.hpp"

namespace sluice {

/// Version of the checkpoint layout; a checkpoint of another version is refused. 2: the records
/// by their number, only those not yet in a record segment held (docs/output.md).
inline constexpr int checkpoint_format_version = 2;

/// Name of the checkpoint file in the output folder.
inline constexpr const char* checkpoint_file_name = "checkpoint.h5";

/// Writes `a` to `file` atomically (see the file head). Throws OutputError naming the file.
void write_checkpoint(const std::filesystem::path& file, const StateArchive& a);

/// Reads a checkpoint. Throws CheckpointError ("FILE: error: ...") when it is not a
/// readable sluice checkpoint of this format version.
[[nodiscard]] StateArchive read_checkpoint(const std::filesystem::path& file);

}  // namespace sluice
