// Crash-safe output: a `sluice run` child killed with SIGKILL at pseudo-random instants (fixed
// seed) leaves an output folder in which every file under its final name is complete: each
// snapshot, collisions.h5 and trajectories.h5 opens with HDF5 and its datasets agree with its
// count attributes, the record segments (collisions.d/, trajectories.d/) each open and agree
// with their counts and follow each other without a gap or an overlap from the rows of the
// merged file they continue, the snapshots are numbered without a gap, the XDMF indices end
// properly and name only snapshots that exist, and summary.json and provenance.json parse. What the kill
// interrupts is at most a NAME.tmp, never a file under its final name. The asserts hold wherever
// the kill lands (before the first output, during any write, after the run ended). A killed run
// that has written a checkpoint continues from it to the uninterrupted run's data.
#include <doctest/doctest.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <filesystem>
#include <random>
#include <regex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <hdf5.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include "tests/support/hdf5_compare.hpp"
#include "tests/support/json_check.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/trust/run_support.hpp"

extern char** environ;

namespace fs = std::filesystem;
using namespace sluice::testing;

namespace {

/// Starts `sluice run CASE --threads 1 --quiet --output OUT`, waits until its first snapshot exists
/// (or it ended), kills it with SIGKILL `delay` later and reaps it. Returns whether the kill found
/// it still running.
bool run_and_kill(const fs::path& case_file, const fs::path& out, std::chrono::milliseconds delay) {
  const std::string exe = sluice_exe().string(), c = case_file.string(), o = out.string();
  std::vector<std::string> args{exe, "run", c, "--threads", "1", "--quiet", "--output", o};
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  REQUIRE(rc == 0);
  // Start-up (seeding, the fluid's set-up) takes a machine-dependent time: the delay counts from
  // the first snapshot, so that it lands among the writes on any machine.
  while (!fs::exists(out / "snapshot_000000.h5") && waitpid(pid, nullptr, WNOHANG) == 0)
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  std::this_thread::sleep_for(delay);
  const bool running = waitpid(pid, nullptr, WNOHANG) == 0;
  if (running) kill(pid, SIGKILL);
  if (running) waitpid(pid, nullptr, 0);
  return running;
}

/// Dimensions of a dataset in an H5Contents key's value ("d0,d1,|bytes").
std::vector<std::uint64_t> dims(const H5Contents& c, const std::string& path) {
  std::vector<std::uint64_t> d;
  const auto it = c.find(path);
  if (it == c.end()) return d;
  const std::string& v = it->second;
  std::size_t b = 0;
  for (std::size_t e; (e = v.find(',', b)) != std::string::npos && e < v.find('|');) {
    d.push_back(std::stoull(v.substr(b, e - b)));
    b = e + 1;
  }
  return d;
}

std::uint64_t u64_attribute(const H5Contents& c, const std::string& key) {
  const auto it = c.find(key);
  REQUIRE_MESSAGE(it != c.end(), "no attribute " << key);
  const std::string bytes = it->second.substr(it->second.find('|') + 1);
  REQUIRE(bytes.size() == 8);
  std::uint64_t v = 0;
  for (int k = 7; k >= 0; --k) v = (v << 8) | static_cast<unsigned char>(bytes[static_cast<std::size_t>(k)]);
  return v;   // the writers store little-endian (H5T_STD_U64LE / native x86-64)
}

H5Contents open_h5(const fs::path& file) {
  bool ok = false;
  H5Contents c = h5_contents(file, ok);
  REQUIRE_MESSAGE(ok, file.filename().string() << " does not open or read with HDF5");
  return c;
}

/// The record segments of `dir` (collisions.d or trajectories.d in `out`): each complete one
/// agrees with its counts, and they follow each other from rows the merged file holds. Returns
/// the number of segments.
std::size_t check_segments(const fs::path& out, const std::string& dir) {
  const bool collisions = dir == "collisions.d";
  // Tables: the group of the attributes, the prefix of the datasets.
  const std::vector<std::string> groups = collisions ? std::vector<std::string>{"/wall_impacts", "/pair_impacts"}
                                                     : std::vector<std::string>{"/"};
  const auto data = [&](std::size_t g) { return groups[g] == "/" ? std::string() : groups[g]; };
  const std::string count_name = collisions ? "count" : "samples";
  // Rows the merged file holds (0 without one).
  std::vector<std::uint64_t> base(groups.size(), 0);
  const fs::path merged = out / (collisions ? "collisions.h5" : "trajectories.h5");
  if (fs::exists(merged)) {
    const H5Contents c = open_h5(merged);
    for (std::size_t g = 0; g < groups.size(); ++g) base[g] = u64_attribute(c, groups[g] + "@" + count_name);
  }
  std::set<std::string> files;
  for (const auto& e : fs::directory_iterator(out / dir)) files.insert(e.path().filename().string());
  std::vector<std::uint64_t> pos;
  std::size_t segments = 0;
  for (const std::string& n : files) {
    INFO("segment " << dir << "/" << n);
    if (n.size() > 4 && n.substr(n.size() - 4) == ".tmp") continue;   // an interrupted write
    CHECK(std::regex_match(n, std::regex(R"([0-9]{6}\.h5)")));
    const H5Contents c = open_h5(out / dir / n);
    std::vector<std::uint64_t> first;
    for (std::size_t g = 0; g < groups.size(); ++g) {
      const std::uint64_t count = u64_attribute(c, groups[g] + "@" + count_name);
      first.push_back(u64_attribute(c, groups[g] + "@first"));
      CHECK(dims(c, data(g) + "/time") == std::vector<std::uint64_t>{count});
      if (!collisions) CHECK(dims(c, "/position") == std::vector<std::uint64_t>{count, u64_attribute(c, "/@particles"), 3});
    }
    if (pos.empty()) {
      for (std::size_t g = 0; g < groups.size(); ++g) CHECK(first[g] <= base[g]);
    } else {
      CHECK(first == pos);
    }
    pos = first;
    for (std::size_t g = 0; g < groups.size(); ++g) pos[g] += u64_attribute(c, groups[g] + "@" + count_name);
    ++segments;
  }
  return segments;
}

/// The checks of the file comment on one output folder; returns the number of snapshots.
std::size_t check_folder(const fs::path& out, std::size_t cells) {
  if (!fs::exists(out)) return 0;   // killed before the folder was created
  std::set<std::string> names;
  for (const auto& e : fs::directory_iterator(out)) names.insert(e.path().filename().string());
  std::size_t snapshots = 0;
  while (names.count("snapshot_" + std::string(6 - std::to_string(snapshots).size(), '0') +
                     std::to_string(snapshots) + ".h5"))
    ++snapshots;
  for (const std::string& n : names) {
    INFO("file " << n);
    const bool tmp = n.size() > 4 && n.substr(n.size() - 4) == ".tmp";
    if (tmp) continue;   // at most one interrupted write; never read by anybody
    if (n.rfind("snapshot_", 0) == 0) {
      CHECK(std::stoul(n.substr(9, 6)) < snapshots);   // numbered without a gap
      const H5Contents c = open_h5(out / n);
      CHECK(c.count("/@time") == 1);
      CHECK(c.count("/@step") == 1);
      const std::uint64_t np = u64_attribute(c, "/particles@count");
      CHECK(dims(c, "/particles/id") == std::vector<std::uint64_t>{np});
      CHECK(dims(c, "/particles/position") == std::vector<std::uint64_t>{np, 3});
      CHECK(dims(c, "/particles/velocity") == std::vector<std::uint64_t>{np, 3});
      CHECK(dims(c, "/fluid/velocity") == std::vector<std::uint64_t>{cells, 3});
      CHECK(dims(c, "/fluid/pressure") == std::vector<std::uint64_t>{cells});
    } else if (n == "collisions.h5") {
      const H5Contents c = open_h5(out / n);
      for (const std::string g : {"wall_impacts", "pair_impacts"}) {
        const std::uint64_t count = u64_attribute(c, "/" + g + "@count");
        CHECK(dims(c, "/" + g + "/time") == std::vector<std::uint64_t>{count});
        CHECK(dims(c, "/" + g + "/normal_speed") == std::vector<std::uint64_t>{count});
      }
    } else if (n == "trajectories.h5") {
      const H5Contents c = open_h5(out / n);
      const std::uint64_t m = u64_attribute(c, "/@samples"), k = u64_attribute(c, "/@particles");
      CHECK(m >= 1);
      CHECK(dims(c, "/time") == std::vector<std::uint64_t>{m});
      CHECK(dims(c, "/position") == std::vector<std::uint64_t>{m, k, 3});
      CHECK(dims(c, "/source") == std::vector<std::uint64_t>{k});
    } else if (n == "particles.xmf" || n == "fluid.xmf") {
      const std::string x = slurp(out / n);
      CHECK(x.rfind("<?xml", 0) == 0);
      CHECK(x.ends_with("  </Domain>\n</Xdmf>\n"));
      // Every snapshot the index names exists (it is rewritten after the snapshot is complete).
      const std::regex ref("(snapshot_[0-9]{6}\\.h5):");
      std::set<std::string> named;
      for (auto it = std::sregex_iterator(x.begin(), x.end(), ref); it != std::sregex_iterator(); ++it)
        named.insert((*it)[1].str());
      CHECK(!named.empty());
      for (const std::string& s : named) CHECK_MESSAGE(names.count(s) == 1, s << " named by " << n << " is missing");
    } else if (n == "summary.json" || n == "provenance.json") {
      CHECK(JsonCheck::valid(slurp(out / n)));
    } else if (n == "summary.txt") {
      CHECK(slurp(out / n).rfind("summary of ", 0) == 0);
    } else if (n == "case.toml") {
      CHECK(!slurp(out / n).empty());
    } else if (n == "collisions.d" || n == "trajectories.d") {
      check_segments(out, n);
    } else if (n == "checkpoint.h5") {
      // Written at the end (and on a stop): complete, with the step it continues after.
      const H5Contents c = open_h5(out / n);
      CHECK(c.count("/meta/step") == 1);
      CHECK(c.count("/meta/time") == 1);
    } else {
      FAIL_CHECK("unexpected file " << n);
    }
  }
  // The files written next to every snapshot exist once the first one does.
  if (snapshots > 0) {
    CHECK(names.count("provenance.json") == 1);
    CHECK(names.count("case.toml") == 1);
  }
  return snapshots;
}

}  // namespace

TEST_CASE("crash-safe output: runs killed with SIGKILL at random instants leave only complete files") {
  REQUIRE_MESSAGE(fs::exists(sluice_exe()), "sluice executable missing: " << sluice_exe().string());
  TempDir dir("crash");
  // The seed scene, 40 fluid steps with a snapshot (a record segment each and rewritten indices)
  // after each, 3000 particles tracked, so that kills land in writes; the end's merge of 6 MB of
  // trajectories is a window for kills too.
  std::string c = shipped_case("sudden_expansion");
  c = with_key(c, "run", "t_end", "4.0e-3");
  c = with_key(c, "run", "output_interval", "1.0e-4");
  c = with_key(c, "run", "collision_statistics", "true");
  c = with_key(c, "trajectories", "random", "{ source = 2, count = 3000, seed = 3 }");
  c = with_key(c, "run", "checkpoint_interval", "1.0e-3");
  const fs::path case_file = dir.path() / "case.toml";
  write_text(case_file, c);
  const std::size_t cells = 200 * 30;

  // A run left alone to its end passes the same checks, with all 41 snapshots and its summary.
  const fs::path full = dir.path() / "out_full";
  REQUIRE(run_sluice("run '" + case_file.string() + "' --quiet --threads 1 --output '" + full.string() + "'",
                     dir.path()) == 0);
  CHECK(check_folder(full, cells) == 41);
  CHECK(fs::exists(full / "summary.json"));
  for (const auto& e : fs::directory_iterator(full)) CHECK(e.path().extension() != ".tmp");
  // The segments are merged into collisions.h5 and trajectories.h5 at the end, and removed.
  CHECK(!fs::exists(full / "collisions.d"));
  CHECK(!fs::exists(full / "trajectories.d"));

  // Delays spread over the run's length (a few seconds); which phase each lands in varies with
  // the machine, which the checks do not depend on.
  std::mt19937 gen(14);
  std::uniform_int_distribution<int> ms(0, 2500);
  std::size_t killed = 0, snapshots = 0, restarted = 0, with_segments = 0;
  for (int k = 0; k < 10; ++k) {
    const fs::path out = dir.path() / ("out_" + std::to_string(k));
    const auto delay = std::chrono::milliseconds(ms(gen));
    INFO("kill " << k << " after " << delay.count() << " ms");
    killed += run_and_kill(case_file, out, delay) ? 1 : 0;
    snapshots += check_folder(out, cells);
    with_segments += fs::exists(out / "collisions.d") ? 1 : 0;
    // A killed run with a checkpoint (one every 10 steps) continues from it, in its folder, to the
    // uninterrupted run's data: every HDF5 file bit for bit, the XDMF indices byte for byte.
    if (!fs::exists(out / "checkpoint.h5") || fs::exists(out / "summary.json")) continue;
    ++restarted;
    REQUIRE(run_sluice("run '" + case_file.string() + "' --quiet --threads 1 --restart '" +
                           (out / "checkpoint.h5").string() + "'",
                       dir.path()) == 0);
    CHECK(check_folder(out, cells) == 41);
    for (const auto& e : fs::directory_iterator(full)) {
      const std::string n = e.path().filename().string();
      INFO("file " << n);
      if (e.path().extension() == ".h5" && n != "checkpoint.h5") CHECK(compare_h5(full / n, out / n) == "");
      if (e.path().extension() == ".xmf") CHECK(slurp(full / n) == slurp(out / n));
    }
  }
  MESSAGE(killed << " of 10 runs were killed while running; " << snapshots << " snapshots checked in them; "
                 << restarted << " continued from their checkpoints; " << with_segments << " left record segments");
}
