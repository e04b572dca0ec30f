// A run continued to a raised run.t_end. A run to T2 continued (--restart, into the same folder)
// from the checkpoint that a run to T1 < T2 wrote at its end equals the uninterrupted run to T2 in
// every output file's data, when T1 is a snapshot time of the schedule: what depends on t_end is
// the end snapshot (written at T1 whether due or not), the averaging window whose end is left
// out (it follows t_end, and is carried on from the checkpoint's sums) and the summary's totals
// (written again at T2). With T1 off the schedule the first run's extra end snapshot stays and
// shifts the numbering (tests/io/test_restart.cpp). A checkpoint the new window does not contain,
// a moved window start and a checkpoint after a shortened last step are refused, naming what
// differs.
#include <doctest/doctest.h>

#include <filesystem>
#include <regex>
#include <set>
#include <string>

#include "solver/io/checkpoint.hpp"
#include "tests/support/hdf5_compare.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/restart_cases.hpp"
#include "tests/trust/run_support.hpp"

namespace fs = std::filesystem;
using namespace sluice::testing;

namespace {

// Four-way coupled, BDF2, TC clocks, trajectories and a time average whose end follows t_end.
const std::string coupled_case = sluice::testing::coupled_restart_case("later_end_coupled");

// A turbulent (k-epsilon) PISO fluid alone, BDF2, k and mu_t averaged too.
const char* fluid_case = R"(format = 1
name = "later_end_fluid"
[run]
t_end = 0.002
dt = 1.0e-4
output_interval = 0.0005
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.04, 0.012, 4.0e-4]
planar = true
[gravity]
acceleration = [0.0, -9.81, 0.0]
[fluid]
density = 1000.0
viscosity = 1.005e-3
[fluid.solver]
convection = "quick"
algorithm = "piso"
time_scheme = "bdf2"
[fluid.turbulence]
model = "k_epsilon"
convection = "van_leer"
initial_k = 1e-4
initial_epsilon = 1e-3
[fluid.average]
start = 0.0005
[fluid.grid.x]
n = 20
[fluid.grid.y]
n = 6
[fluid.boundary]
x_lo = { kind = "inlet", profile = "uniform", u_ref = 1.0, intensity = 0.05, length_scale = 0.002 }
x_hi = { kind = "pressure_outlet", pressure = 0.0 }
y_lo = { kind = "wall" }
y_hi = { kind = "symmetry" }
)";

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

/// summary.json without what depends on the wall clock.
std::string summary_data(const fs::path& dir) {
  std::string s = slurp(dir / "summary.json");
  s = std::regex_replace(s, std::regex(R"("wall_time_s": (\{[^}]*\}|[-+.0-9eE]+))"), "");
  return std::regex_replace(s, std::regex(R"("particle_steps_per_s": [-+.0-9eE]+)"), "");
}

/// Every output file of `a` is in `b` with the same data (the checkpoint, provenance and logs aside).
void require_same_outputs(const fs::path& a, const fs::path& b) {
  const std::set<std::string> skip{"checkpoint.h5", "summary.txt", "provenance.json", "stdout.txt", "stderr.txt"};
  std::set<std::string> fa, fb;
  for (const auto& e : fs::directory_iterator(a))
    if (!skip.count(e.path().filename().string())) fa.insert(e.path().filename().string());
  for (const auto& e : fs::directory_iterator(b))
    if (!skip.count(e.path().filename().string())) fb.insert(e.path().filename().string());
  REQUIRE(fa == fb);
  int h5 = 0;
  for (const std::string& f : fa) {
    CAPTURE(f);
    if (fs::path(f).extension() == ".h5") {
      CHECK(compare_h5(a / f, b / f) == "");
      ++h5;
    } else if (f == "summary.json") {
      CHECK(summary_data(a) == summary_data(b));
    } else {
      CHECK(slurp(a / f) == slurp(b / f));
    }
  }
  CHECK(h5 >= 4);
}

/// `text` with run.t_end set to `t_end`.
std::string with_t_end(const std::string& text, const std::string& t_end) { return with_key(text, "run", "t_end", t_end); }

/// A run straight to the case's t_end; a run to `t1` continued with --restart to the case's t_end.
void check_raised_end(const std::string& text, const std::string& t1, const std::string& t2, const std::string& tag) {
  TempDir dir(tag);
  const fs::path c = dir.path() / "case.toml", c1 = dir.path() / "short.toml";
  const fs::path full = dir.path() / "full", b = dir.path() / "b";
  write_text(c, text);
  write_text(c1, with_t_end(text, t1));
  REQUIRE(run_sluice("run " + q(c) + " --quiet --threads 1 --output " + q(full), dir.path()) == 0);
  REQUIRE(run_sluice("run " + q(c1) + " --quiet --threads 1 --output " + q(b), dir.path()) == 0);
  const int rc = run_sluice("run " + q(c) + " --quiet --threads 1 --restart " + q(b / sluice::checkpoint_file_name),
                            dir.path());
  REQUIRE_MESSAGE(rc == 0, slurp(dir.path() / "stderr.txt"));
  require_same_outputs(full, b);
  // The average covers the window up to the raised t_end.
  CHECK(slurp(b / "summary.json").find("\"end\": " + t2 + "}") != std::string::npos);
}

/// The first line of the error a refused restart of `text` from `ck` writes, and its exit status.
std::string refused(const std::string& text, const fs::path& ck, const fs::path& dir, int& rc) {
  const fs::path c = dir / "other.toml";
  write_text(c, text);
  rc = run_sluice("run " + q(c) + " --quiet --restart " + q(ck) + " --output " + q(dir / "x"), dir);
  return slurp(dir / "stderr.txt");
}

}  // namespace

TEST_CASE("restart later end: a coupled run to 0.008 s continued to t_end = 0.012 s equals the run straight to 0.012 s bitwise") {
  check_raised_end(coupled_case, "0.008", "0.012", "later_end_coupled");
}

TEST_CASE("restart later end: a turbulent fluid run to 0.001 s continued to t_end = 0.002 s equals the run straight to 0.002 s bitwise") {
  check_raised_end(fluid_case, "0.001", "0.002", "later_end_fluid");
}

TEST_CASE("restart later end: a checkpoint outside the new window, a moved window start or a shortened last step is refused") {
  TempDir dir("later_end_refused");
  int rc = 0;
  SUBCASE("the checkpoint lies past the old window's end") {
    // Averaged over [0.003, 0.006] up to t = 0.008: the new window [0.003, 0.012] lacks (0.006, 0.008].
    const std::string first = with_key(with_t_end(coupled_case, "0.008"), "fluid.average", "end", "0.006");
    write_text(dir.path() / "first.toml", first);
    REQUIRE(run_sluice("run " + q(dir.path() / "first.toml") + " --quiet --output " + q(dir.path() / "a"), dir.path()) == 0);
    const std::string err = refused(coupled_case, dir.path() / "a" / sluice::checkpoint_file_name, dir.path(), rc);
    CHECK(rc == 2);
    CHECK(err.find("  fluid.average.end (run.t_end where left out): 0.006 s in the checkpoint, 0.012 s in the case (the "
                   "window's end may change on restart only while the checkpoint, at t = 0.008 s, lies before both ends)") !=
          std::string::npos);
    CHECK(!fs::exists(dir.path() / "x"));
  }
  SUBCASE("the checkpoint lies past the new window's end, or the start moved") {
    write_text(dir.path() / "first.toml", with_t_end(coupled_case, "0.008"));
    REQUIRE(run_sluice("run " + q(dir.path() / "first.toml") + " --quiet --output " + q(dir.path() / "a"), dir.path()) == 0);
    const fs::path ck = dir.path() / "a" / sluice::checkpoint_file_name;
    std::string err = refused(with_key(coupled_case, "fluid.average", "end", "0.006"), ck, dir.path(), rc);
    CHECK(rc == 2);
    CHECK(err.find("  fluid.average.end (run.t_end where left out): 0.008 s in the checkpoint, 0.006 s in the case") !=
          std::string::npos);
    err = refused(with_key(coupled_case, "fluid.average", "start", "0.002"), ck, dir.path(), rc);
    CHECK(rc == 2);
    CHECK(err.find("  fluid.average.start: 0.003 s in the checkpoint, 0.002 s in the case (a restart may move the window's "
                   "end, never its start)") != std::string::npos);
    // The window's end may also come down, to no earlier than the checkpoint.
    err = refused(with_key(coupled_case, "fluid.average", "end", "0.008"), ck, dir.path(), rc);
    CHECK_MESSAGE(rc == 0, err);
  }
  SUBCASE("a particle-only run whose last step was shortened to t_end") {
    const std::string particles = R"(format = 1
name = "later_end_particles"
[run]
t_end = 0.0105
dt = 1.0e-3
output_interval = 0.005
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.02, 0.01]
[gravity]
acceleration = [0.0, -9.81, 0.0]
[particles]
density = 2650
[[particles.init]]
kind = "random"
count = 20
diameter = 1.0e-3
random_speed = 0.05
)";
    write_text(dir.path() / "first.toml", particles);
    REQUIRE(run_sluice("run " + q(dir.path() / "first.toml") + " --quiet --output " + q(dir.path() / "a"), dir.path()) == 0);
    const std::string err =
        refused(with_t_end(particles, "0.02"), dir.path() / "a" / sluice::checkpoint_file_name, dir.path(), rc);
    CHECK(rc == 2);
    CHECK(err.find("error: the checkpoint is at t = 0.0105 s, after step 11 that was shortened to the run.t_end of its "
                   "run (not 11 x dt = 0.011 s): continued to run.t_end = 0.02 s, its next step would be longer than dt") !=
          std::string::npos);
  }
}
