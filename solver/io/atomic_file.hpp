// Crash-safe replacement of output files: a file is written under a temporary name in the same
// folder (NAME.tmp), flushed to the disk (fsync), and renamed over NAME. A kill at any instant,
// even a power cut, leaves either the old or the new NAME complete, never a mix; at worst a stale
// NAME.tmp, which the next write replaces. The folder itself is flushed only by sync_folder (at
// the end of a run): a folder fsync costs about ten times a small file's, and without it a power
// cut can only undo the latest renames, leaving the previous complete versions.
#pragma once

#include <filesystem>
#include <string>

namespace sluice {

/// The temporary name of `file` while it is written: NAME.tmp beside it.
[[nodiscard]] std::filesystem::path temporary_of(const std::filesystem::path& file);

/// Flushes `tmp` to the disk and renames it over `file`. Throws OutputError (hdf5_snapshot.hpp)
/// naming the file.
void commit_file(const std::filesystem::path& tmp, const std::filesystem::path& file);

/// Flushes the folder `dir` to the disk, which makes the renames into it durable. Throws OutputError.
void sync_folder(const std::filesystem::path& dir);

/// Writes `text` to `file` atomically (temporary_of, then commit_file). Throws OutputError.
void write_file_atomically(const std::filesystem::path& file, const std::string& text);

}  // namespace sluice
