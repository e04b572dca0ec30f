// Driving the sluice executable from the tests of tests/trust: the path the build passes
// (SLUICE_EXECUTABLE), a run with its exit status, and case files derived from the shipped ones
// with keys of one table set to other values.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <sys/wait.h>

namespace sluice::testing {

inline std::filesystem::path sluice_exe() { return std::filesystem::path(SLUICE_EXECUTABLE); }

inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

/// A shipped case file's text (cases/NAME/case.toml).
inline std::string shipped_case(const std::string& name) {
  return slurp(std::filesystem::path(SLUICE_SOURCE_DIR) / "cases" / name / "case.toml");
}

/// `text` with `key = value` in table [table] (or the first [[table]]): the key's line replaced if
/// the table has it, else the line added right below the table's header (which must exist).
inline std::string with_key(std::string text, const std::string& table, const std::string& key,
                            const std::string& value) {
  std::string header = "\n[" + table + "]\n";
  std::size_t at = text.find(header);
  if (at == std::string::npos) {
    header = "\n[[" + table + "]]\n";
    at = text.find(header);
  }
  if (at == std::string::npos) throw std::invalid_argument("no table [" + table + "]");
  const std::size_t body = at + header.size();
  std::size_t end = text.find("\n[", body);
  if (end == std::string::npos) end = text.size();
  for (std::size_t line = body; line < end;) {
    const std::size_t next = text.find('\n', line);
    const std::size_t stop = next == std::string::npos ? text.size() : next;
    const std::string l = text.substr(line, stop - line);
    if (l.rfind(key + " ", 0) == 0 || l.rfind(key + "=", 0) == 0) {
      text.replace(line, stop - line, key + " = " + value);
      return text;
    }
    line = stop + 1;
  }
  text.insert(body, key + " = " + value + "\n");
  return text;
}

/// Runs `sluice ARGS` through the shell, stdout and stderr into files of `log_dir`; the exit status
/// (-1 if it did not exit).
inline int run_sluice(const std::string& args, const std::filesystem::path& log_dir, const std::string& env = "") {
  std::string cmd = env;
  cmd.append(env.empty() ? "" : " ").append("'").append(sluice_exe().string()).append("' ").append(args);
  cmd.append(" >'").append((log_dir / "stdout.txt").string()).append("' 2>'");
  cmd.append((log_dir / "stderr.txt").string()).append("'");
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

}  // namespace sluice::testing
