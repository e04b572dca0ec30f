// Case file (TOML) -> CaseParams. The only place in sluice where a key is spelled.
//
// Every problem in the file is collected (not just the first): syntax errors, unknown keys (with a
// "did you mean" suggestion), wrong types, values out of range, missing required keys, and
// inconsistent combinations (a drag law without a fluid, more particles than a region can hold, a
// coupling mode that contradicts [particles.collisions], velocity = "inlet" without a fluid inlet).
// Each diagnostic names FILE:LINE:COLUMN, the full key path (e.g. `particles.collisions.e`, with
// 0-based indices for arrays of tables: `particles.init[1].count`) and what is wrong. Parsing has
// no side effect: callers validate everything before creating any output.
// The format is documented key by key in docs/case-file.md.
#pragma once

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "solver/io/case_params.hpp"

namespace sluice {

/// One problem found in a case file.
struct CaseDiagnostic {
  std::string file;
  std::uint32_t line = 0;    ///< 1-based; 0 when unknown
  std::uint32_t column = 0;  ///< 1-based; 0 when unknown
  std::string key;           ///< full key path; empty for syntax errors
  std::string message;       ///< what is wrong and what was expected

  /// "FILE:LINE:COLUMN: KEY: MESSAGE".
  [[nodiscard]] std::string str() const;
};

/// Thrown when a case file has one or more problems; what() lists all of them, one per line.
class CaseFileError : public std::runtime_error {
 public:
  explicit CaseFileError(std::vector<CaseDiagnostic> diagnostics);
  [[nodiscard]] const std::vector<CaseDiagnostic>& diagnostics() const noexcept { return diags_; }

 private:
  std::vector<CaseDiagnostic> diags_;
};

/// Reads and validates a case file. Throws CaseFileError (also when the file cannot be read).
[[nodiscard]] CaseParams read_case_file(const std::filesystem::path& file);

/// Same, from text; `file_name` is used in the diagnostics and as the default case name's source.
[[nodiscard]] CaseParams read_case_string(std::string_view toml_text, std::string_view file_name);

}  // namespace sluice
