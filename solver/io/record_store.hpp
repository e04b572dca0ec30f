// Append-only record files (collisions.h5, trajectories.h5; docs/output.md, section "Record
// segments"). During a run the records go, at every snapshot and checkpoint, into segment
// files NAME.d/NNNNNN.h5 beside NAME.h5, each written once and atomically (atomic_file.hpp) and
// holding only its interval's rows; at the end of the run they are concatenated once into NAME.h5
// (atomically) and removed. Each record is so written twice, whatever the run's length.
//
// A store is NAME.h5 (the base, optional) and NAME.d/. A table is a group of datasets with the same
// number of rows (dimension 0): its group carries the row count in an attribute; a segment's group
// also carries `first`, the index of its first row in the whole record. The rows of the store are
// the first `first` rows of the base (the `first` of the lowest-numbered segment; all of the base
// without segments), then the segments in number order, each starting where the previous ended.
// So a run killed at any instant, in the middle of a merge too, leaves a store that reads as every
// row of its complete segments; a `.tmp` file is an interrupted write and is never read.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include <hdf5.h>

namespace sluice {

/// Format version of the segment files (their root attribute format_version).
inline constexpr int record_segment_format_version = 1;

/// One table of a record file: the group ("/" for the root), the name of its row-count
/// attribute, and its datasets (all with the rows along dimension 0).
struct RecordTable {
  std::string group;
  std::string count_attribute;
  std::vector<std::string> datasets;
};

class RecordStore {
 public:
  /// Writes what a file holds besides the tables (root attributes, other datasets).
  using Extra = std::function<void(hid_t file)>;

  /// The store of `file` (NAME.h5; segments in NAME.d). `segment_header` writes the non-table
  /// part of a segment (at least format_version and sluice_version).
  RecordStore(std::filesystem::path file, std::vector<RecordTable> tables, Extra segment_header);

  [[nodiscard]] const std::filesystem::path& file() const noexcept { return file_; }
  [[nodiscard]] const std::filesystem::path& segment_dir() const noexcept { return dir_; }
  [[nodiscard]] const std::vector<RecordTable>& tables() const noexcept { return tables_; }

  /// Removes the base and every segment (a run that starts from t = 0).
  void clear() const;

  /// The name of the next segment (one above the highest number present).
  [[nodiscard]] std::filesystem::path next_segment() const;

  /// Makes this store hold exactly rows [0, rows[t]) of each table t (a continued run): newer
  /// segments are removed, one that reaches past `rows` is cut. When this store lacks some of
  /// them, it is cleared and they are copied, as one segment, from the first of `elsewhere` that
  /// holds them. Throws OutputError when none does.
  void resume(const std::vector<std::uint64_t>& rows, const std::vector<std::filesystem::path>& elsewhere) const;

  /// Writes the store's rows into file() (replacing it atomically) with `extra` and the tables,
  /// then removes the segments. Throws OutputError when the store is not readable whole.
  void merge(const Extra& extra) const;

 private:
  struct Source {
    std::filesystem::path file;
    std::vector<std::uint64_t> rows;   // per table, the first rows of the file
  };
  /// The files holding rows [0, limit) (all rows when `limit` is empty); false when the store
  /// is not contiguous or holds fewer.
  bool sources(const std::vector<std::uint64_t>& limit, std::vector<Source>& out) const;
  /// Writes `src` concatenated to `file` (atomically), `first` as the segment offsets (empty:
  /// a merged file, no offsets), `extra` for the rest.
  void concatenate(const std::filesystem::path& file, const std::vector<Source>& src,
                   const std::vector<std::uint64_t>& first, const Extra& extra) const;

  std::filesystem::path file_, dir_;
  std::vector<RecordTable> tables_;
  Extra segment_header_;
};

/// The `first` attribute of a table group in a segment.
inline constexpr const char* segment_first_attribute = "first";

}  // namespace sluice
