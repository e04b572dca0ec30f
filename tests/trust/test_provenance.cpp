// Provenance (solver/io/provenance.hpp): a run's output folder holds a byte copy of its case file
// (case.toml) and provenance.json (version, commit, command line, threads, machine, the sources'
// id ranges and the trajectory groups), and scripts/plot_seed.py draws every figure from the
// folder alone once it is moved away and the case file is gone.
#include <doctest/doctest.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "solver/io/provenance.hpp"
#include "tests/support/json_check.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/trust/run_support.hpp"

namespace fs = std::filesystem;
using namespace sluice::testing;

namespace {

bool has(const std::string& text, const std::string& what) { return text.find(what) != std::string::npos; }

}  // namespace

TEST_CASE("provenance: case.toml and provenance.json make a moved output folder self-contained") {
  REQUIRE_MESSAGE(fs::exists(sluice_exe()), "sluice executable missing: " << sluice_exe().string());
  TempDir dir("provenance");
  std::string c = shipped_case("sudden_expansion");
  c = with_key(c, "run", "t_end", "3.0e-4");
  c = with_key(c, "run", "output_interval", "1.0e-4");
  fs::create_directories(dir.path() / "case");
  const fs::path case_file = dir.path() / "case" / "seed.toml";
  write_text(case_file, c);
  const fs::path out = dir.path() / "out";
  REQUIRE(run_sluice("run '" + case_file.string() + "' --quiet --threads 2 --output '" + out.string() + "'", dir.path()) == 0);

  CHECK(slurp(out / "case.toml") == c);   // byte for byte
  const std::string p = slurp(out / "provenance.json");
  CHECK(JsonCheck::valid(p));
  CHECK(has(p, "\"format_version\": " + std::to_string(sluice::provenance_format_version) + ","));
  CHECK(has(p, std::string("\"sluice_version\": \"") + SLUICE_VERSION + "\""));
  CHECK(has(p, "\"git_commit\": \""));
  CHECK(has(p, "\"command_line\": [\"" + sluice_exe().string() + "\", \"run\", \"" + case_file.string() +
                   "\", \"--quiet\", \"--threads\", \"2\", \"--output\", \"" + out.string() + "\"]"));
  CHECK(has(p, "\"case_file\": \"" + case_file.string() + "\""));
  CHECK(has(p, "\"threads\": 2,"));
  CHECK(has(p, "\"machine\": {\"host\": \""));
  CHECK(has(p, "\"sources\": [{\"source\": 1, \"first_id\": 0, \"count\": 100}, "
               "{\"source\": 2, \"first_id\": 100, \"count\": 3000}]"));
  CHECK(has(p, "\"trajectories\": {\"sources\": [1], \"random\": {\"source\": 2, \"count\": 50}}"));

  // Moved away, the case gone: the plot script still finds the domain, the sources and the groups.
  fs::remove_all(dir.path() / "case");
  const fs::path moved = dir.path() / "elsewhere" / "run";
  fs::create_directories(moved.parent_path());
  fs::rename(out, moved);
  if (std::system("/usr/bin/python3 -c 'import numpy, h5py, matplotlib' >/dev/null 2>&1") != 0) {
    MESSAGE("plot check skipped: /usr/bin/python3 with numpy, h5py and matplotlib not found");
    return;
  }
  const fs::path script = fs::path(SLUICE_SOURCE_DIR) / "scripts" / "plot_seed.py";
  const std::string cmd = "/usr/bin/python3 '" + script.string() + "' '" + moved.string() + "' >'" +
                          (dir.path() / "plot.txt").string() + "' 2>&1";
  CHECK(std::system(cmd.c_str()) == 0);
  const std::string log = slurp(dir.path() / "plot.txt");
  INFO(log);
  CHECK(has(log, "6 of 6 figures"));
  CHECK(!has(log, "skipping"));
  CHECK(!has(log, "unknown"));
  CHECK(fs::exists(moved / "figures" / "fig6_random_trajectories.png"));
}
