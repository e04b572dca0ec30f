// The sluice executable: a bad case exits non-zero, prints FILE:LINE:COLUMN: KEY: reason, and
// writes nothing; check and --version succeed. The build passes the executable's path
// (SLUICE_EXECUTABLE) and builds it before this test.
#include <doctest/doctest.h>

#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <string_view>
#include <initializer_list>
#include <sys/wait.h>

#include "tests/support/temp_dir.hpp"

namespace fs = std::filesystem;

namespace {

// The build makes test_io depend on the sluice target and passes its path.
fs::path sluice_exe() { return fs::path(SLUICE_EXECUTABLE); }

struct Result {
  int rc = -1;
  std::string out, err;
};

Result run(const fs::path& exe, const std::string& args, const fs::path& dir) {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  // Appended piece by piece: GCC 12 misreads the chained operator+ of literals as an overlapping
  // memcpy (-Wrestrict, GCC bug 105329).
  std::string cmd = "'";
  cmd.append(exe.string()).append("' ").append(args).append(" >'").append(out.string()).append("' 2>'");
  cmd.append(err.string()).append("'");
  const int status = std::system(cmd.c_str());
  Result r;
  r.rc = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  const auto slurp = [](const fs::path& p) {
    std::ifstream in(p);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
  };
  r.out = slurp(out);
  r.err = slurp(err);
  return r;
}

void write(const fs::path& p, const std::string& text) {
  std::ofstream(p) << text;
}

const char* good_case = R"([run]
t_end = 0.002
dt = 0.001

[domain]
lo = [0, 0, 0]
hi = [0.01, 0.01, 0.01]

[particles]

[[particles.init]]
kind = "random"
count = 10
diameter = 0.001
)";

}  // namespace

TEST_CASE("cli: bad case file -> non-zero exit, located messages, nothing written") {
  const fs::path exe = sluice_exe();
  REQUIRE_MESSAGE(fs::exists(exe), "sluice executable missing: " << exe.string());
  sluice::testing::TempDir dir("cli");
  std::string text = good_case;
  text.replace(text.find("dt = 0.001"), 10, "dt = 0.001\nseeed = 3");
  text.replace(text.find("count = 10"), 10, "count = -4");
  write(dir.path() / "bad.toml", text);
  const fs::path out = dir.path() / "out";
  const Result r = run(exe, "run '" + (dir.path() / "bad.toml").string() + "' --quiet --output '" + out.string() + "'",
                       dir.path());
  CHECK(r.rc == 2);
  CHECK(r.err.find("bad.toml:4:1: run.seeed: unknown key (did you mean 'seed'?)") != std::string::npos);
  CHECK(r.err.find("bad.toml:14:9: particles.init[0].count: expected an integer >= 1, got -4") != std::string::npos);
  CHECK(!fs::exists(out));

  // Particles that cannot be placed (a second source overlapping the first: only seeding sees
  // that): also refused before any output.
  write(dir.path() / "overlap.toml", std::string(good_case).replace(std::string(good_case).find("kind = \"random\""),
                                                                      std::string("kind = \"random\"\ncount = 10\ndiameter = 0.001").size(),
                                                                      "kind = \"list\"\npositions = [[0.005, 0.005, 0.005]]\ndiameters = 0.001\n"
                                                                      "[[particles.init]]\nkind = \"list\"\npositions = [[0.0055, 0.005, 0.005]]\n"
                                                                      "diameters = 0.001"));
  const Result r2 = run(exe, "run '" + (dir.path() / "overlap.toml").string() + "' --quiet --output '" + out.string() + "'",
                        dir.path());
  CHECK(r2.rc == 3);
  CHECK(r2.err.find("overlaps particle id 0") != std::string::npos);
  CHECK(!fs::exists(out));
}

TEST_CASE("cli: check, run and --version") {
  const fs::path exe = sluice_exe();
  REQUIRE_MESSAGE(fs::exists(exe), "sluice executable missing: " << exe.string());
  sluice::testing::TempDir dir("cli_ok");
  write(dir.path() / "good.toml", good_case);
  const Result c = run(exe, "check '" + (dir.path() / "good.toml").string() + "'", dir.path());
  CHECK(c.rc == 0);
  CHECK(c.out.find("collisions  off") != std::string::npos);
  CHECK(c.out.find("particles   10") != std::string::npos);

  const fs::path out = dir.path() / "out";
  const Result r = run(exe, "run '" + (dir.path() / "good.toml").string() + "' --quiet --threads 1 --output '" +
                                out.string() + "'",
                       dir.path());
  CHECK(r.rc == 0);
  CHECK(r.out.empty());  // --quiet
  CHECK(fs::exists(out / "particles.xmf"));
  CHECK(fs::exists(out / "summary.json"));

  const Result v = run(exe, "--version", dir.path());
  CHECK(v.rc == 0);
  CHECK(v.out.find(std::string("sluice ") + SLUICE_VERSION) != std::string::npos);
}

TEST_CASE("cli: a fluid-only case: check prints the fluid physics, run marches it and writes fluid.xmf") {
  const fs::path exe = sluice_exe();
  REQUIRE_MESSAGE(fs::exists(exe), "sluice executable missing: " << exe.string());
  sluice::testing::TempDir dir("cli_fluid");
  const fs::path cavity = fs::path(SLUICE_SOURCE_DIR) / "cases" / "cavity_re100" / "case.toml";
  const Result c = run(exe, "check '" + cavity.string() + "'", dir.path());
  CHECK(c.rc == 0);
  CHECK(c.out.find("fluid       solved, 2D, 64 x 64 = 4096 cells") != std::string::npos);
  CHECK(c.out.find("steady: pseudo-time march") != std::string::npos);
  CHECK(c.out.find("convection QUICK") != std::string::npos);
  CHECK(c.out.find("turbulence  off (laminar)") != std::string::npos);
  CHECK(c.out.find("y_hi wall moving [1, 0, 0] m/s") != std::string::npos);
  CHECK(c.out.find("memory      about") != std::string::npos);

  // A small transient channel: three steps, progress line with the SIMPLEC residuals.
  write(dir.path() / "channel.toml", R"([run]
t_end = 0.3
dt = 0.1
[domain]
lo = [0, 0, 0]
hi = [2, 1, 0.1]
planar = true
[fluid]
density = 1.0
viscosity = 0.05
[fluid.grid.x]
n = 8
[fluid.grid.y]
n = 4
[fluid.boundary]
x_lo = { kind = "inlet", u_ref = 1.0 }
x_hi = { kind = "outflow" }
)");
  const fs::path out = dir.path() / "out";
  const Result r = run(exe, "run '" + (dir.path() / "channel.toml").string() + "' --threads 1 --output '" + out.string() + "'",
                       dir.path());
  CHECK(r.rc == 0);
  CHECK(r.out.find("step 3/3") != std::string::npos);   // the last line is always printed
  CHECK(r.out.find("res u ") != std::string::npos);
  CHECK(r.out.find(" cont ") != std::string::npos);
  CHECK(r.out.find("lin mom ") != std::string::npos);
  CHECK(r.out.find("transient") != std::string::npos);
  CHECK(fs::exists(out / "fluid.xmf"));
  CHECK(fs::exists(out / "snapshot_000001.h5"));
  CHECK(!fs::exists(out / "particles.xmf"));
}

TEST_CASE("cli: usage errors are one short line each, with exit status 1") {
  const fs::path exe = sluice_exe();
  REQUIRE_MESSAGE(fs::exists(exe), "sluice executable missing: " << exe.string());
  sluice::testing::TempDir dir("cli_usage");
  write(dir.path() / "good.toml", good_case);
  // Strings joined by append: GCC 12 misreads chained operator+ (-Wrestrict, GCC bug 105329).
  const auto cat = [](std::initializer_list<std::string_view> parts) {
    std::string s;
    for (std::string_view p : parts) s.append(p);
    return s;
  };
  const std::string good = cat({"'", (dir.path() / "good.toml").string(), "'"});
  const std::string folder = dir.path().string();
  const std::pair<std::string, std::string> cases[] = {
      {cat({"run ", good, " --threads 0"}), "sluice: error: --threads expects a whole number from 1 to 1024, got '0'"},
      {cat({"run ", good, " --threads abc"}), "sluice: error: --threads expects a whole number from 1 to 1024, got 'abc'"},
      {cat({"run ", good, " --threads 1.5"}), "sluice: error: --threads expects a whole number from 1 to 1024, got '1.5'"},
      {cat({"run ", good, " --threads 100000"}), "sluice: error: --threads expects a whole number from 1 to 1024, got '100000'"},
      {cat({"run ", good, " --thread 2"}), "sluice: error: unknown option '--thread' for sluice run (did you mean --threads?)"},
      {cat({"run ", good, " --bogus"}), "sluice: error: unknown option '--bogus' for sluice run"},
      {cat({"check ", good, " extra"}), "sluice: error: unexpected argument 'extra': give one case file"},
      {cat({"run ", good, " --output ''"}), "sluice: error: --output expects a folder, got ''"},
      {"run missing.toml", "sluice: error: no case file 'missing.toml' (no such file)"},
      {cat({"check '", folder, "'"}), cat({"sluice: error: the case file '", folder, "' is a directory"})},
      {"run", "sluice: error: no case file given"},
      {"", "sluice: error: no command: sluice run CASE.toml or sluice check CASE.toml"},
      {cat({"frobnicate ", good}), "sluice: error: unknown command 'frobnicate' (the commands are run and check)"},
  };
  for (const auto& [case_args, message] : cases) {
    const auto& args = case_args;   // clang before 16 cannot capture a binding in CAPTURE's lambda
    CAPTURE(args);
    const Result r = run(exe, args, dir.path());
    CHECK(r.rc == 1);
    CHECK(r.err == cat({message, "\n(see sluice --help, sluice run --help)\n"}));
    CHECK(r.out.empty());
  }
  CHECK(!fs::exists(dir.path() / "out"));
}
