// Crash-safe replacement of output files: a file is written under a temporary name in the same
// folder (NAME.tmp), flushed to the disk (fsync), and renamed over NAME; the folder is flushed
// too, so that the rename survives a power cut. A kill at any instant leaves either the old or the
// new NAME complete, never a mix; at worst a stale NAME.tmp, which the next write replaces.
#pragma once

#include <filesystem>
#include <string>

namespace sluice {

/// The temporary name of `file` while it is written: NAME.tmp beside it.
[[nodiscard]] std::filesystem::path temporary_of(const std::filesystem::path& file);

/// Flushes `tmp` to the disk, renames it over `file` and flushes their folder. Throws OutputError
/// (hdf5_snapshot.hpp) naming the file.
void commit_file(const std::filesystem::path& tmp, const std::filesystem::path& file);

/// Writes `text` to `file` atomically (temporary_of, then commit_file). Throws OutputError.
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

}  // namespace sluice
