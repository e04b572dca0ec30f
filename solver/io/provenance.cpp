// Provenance of a run: see provenance.hpp.
#include "solver/io/provenance.hpp"

#include <chrono>
#include <ctime>
#include <fstream>
#include <sstream>
#include <thread>

#include <fmt/format.h>
#include <sys/utsname.h>
#include <unistd.h>

#include "solver/io/atomic_file.hpp"
#include "solver/io/build_info.hpp"
#include "solver/io/hdf5_snapshot.hpp"

namespace sluice {

namespace {

/// A JSON string literal of `s` (quotes, backslashes and control characters escaped).
std::string quoted(const std::string& s) {
  std::string q = "\"";
  for (const char c : s) {
    if (c == '"' || c == '\\') {
      q += '\\';
      q += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      q += fmt::format("\\u{:04x}", static_cast<unsigned>(static_cast<unsigned char>(c)));
    } else {
      q += c;
    }
  }
  return q + "\"";
}

std::string host_name() {
  char buf[256] = {};
  return ::gethostname(buf, sizeof buf - 1) == 0 ? std::string(buf) : std::string("unknown");
}

/// The first "model name" of /proc/cpuinfo (Linux), else "unknown".
std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("model name", 0) != 0) continue;
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) break;
    const std::size_t start = line.find_first_not_of(" \t", colon + 1);
    return start == std::string::npos ? std::string("unknown") : line.substr(start);
  }
  return "unknown";
}

std::string operating_system() {
  utsname u{};
  if (::uname(&u) != 0) return "unknown";
  return fmt::format("{} {} {}", u.sysname, u.release, u.machine);
}

std::string utc_now() {
  const std::time_t now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  ::gmtime_r(&now, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

}  // namespace

std::string provenance_json(const Provenance& p, const ParticleOrigins& o, int threads) {
  std::string argv;
  for (std::size_t k = 0; k < p.command_line.size(); ++k) argv += (k ? ", " : "") + quoted(p.command_line[k]);
  std::string sources;
  for (std::size_t k = 0; k < o.source_ids.size(); ++k)
    sources += fmt::format("{}{{\"source\": {}, \"first_id\": {}, \"count\": {}}}", k ? ", " : "", k + 1,
                           o.source_ids[k].first, o.source_ids[k].second - o.source_ids[k].first);
  std::string listed;
  for (std::size_t k = 0; k < o.trajectory_sources.size(); ++k)
    listed += fmt::format("{}{}", k ? ", " : "", o.trajectory_sources[k]);
  const std::string random = o.random_count > 0
                                 ? fmt::format("{{\"source\": {}, \"count\": {}}}", o.random_source, o.random_count)
                                 : std::string("null");
  return fmt::format(
      "{{\n  \"format_version\": {},\n  \"sluice_version\": {},\n  \"git_commit\": {},\n  \"git_describe\": {},\n"
      "  \"compiler\": {},\n  \"build_type\": {},\n  \"command_line\": [{}],\n  \"case_file\": {},\n"
      "  \"case_copy\": \"case.toml\",\n  \"threads\": {},\n"
      "  \"machine\": {{\"host\": {}, \"cpu\": {}, \"logical_cpus\": {}, \"os\": {}}},\n  \"started_utc\": {},\n"
      "  \"sources\": [{}],\n  \"trajectories\": {{\"sources\": [{}], \"random\": {}}}\n}}\n",
      provenance_format_version, quoted(SLUICE_VERSION), quoted(build_info::git_commit),
      quoted(build_info::git_describe), quoted(build_info::compiler), quoted(build_info::build_type), argv,
      quoted(p.case_file.string()), threads, quoted(host_name()), quoted(cpu_model()),
      std::thread::hardware_concurrency(), quoted(operating_system()), quoted(utc_now()), sources, listed, random);
}

void write_provenance(const std::filesystem::path& dir, const Provenance& p, const ParticleOrigins& o, int threads) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw OutputError("cannot create the output folder " + dir.string() + ": " + ec.message());
  std::ifstream in(p.case_file, std::ios::binary);
  if (!in.is_open()) throw OutputError("cannot read the case file " + p.case_file.string() + " to copy it");
  std::stringstream text;
  text << in.rdbuf();
  write_file_atomically(dir / "case.toml", text.str());
  write_file_atomically(dir / "provenance.json", provenance_json(p, o, threads));
}

}  // namespace sluice
