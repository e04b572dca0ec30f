// Checkpoint, restart and graceful stop, through the sluice executable: a run stopped early
// (--max-wall-time 0 stops after the first step it makes, SIGTERM after the current step) and
// continued with --restart writes the same data, bit for bit, as the uninterrupted run: every
// snapshot and record file (each dataset and attribute compared byte for byte), the XDMF
// indices, and summary.json less its wall times. A checkpoint of another case, of another
// format version or no checkpoint at all is refused with exit status 2 and names what differs.
#include <doctest/doctest.h>

#include <csignal>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <hdf5.h>

#include "solver/io/checkpoint.hpp"
#include "tests/support/hdf5_compare.hpp"
#include "tests/support/temp_dir.hpp"
#include "tests/support/restart_cases.hpp"

namespace fs = std::filesystem;

namespace {

struct Result {
  int rc = -1;
  std::string err;
};

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

/// Runs `sluice ARGS` (stdout and stderr to files in `dir`).
Result run_sluice(const std::string& args, const fs::path& dir) {
  const fs::path out = dir / "stdout.txt", err = dir / "stderr.txt";
  std::string cmd = "'";
  cmd.append(SLUICE_EXECUTABLE).append("' ").append(args).append(" >'").append(out.string()).append("' 2>'");
  cmd.append(err.string()).append("'");
  const int status = std::system(cmd.c_str());
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, slurp(err)};
}

std::string q(const fs::path& p) { return "'" + p.string() + "'"; }

/// summary.json without what depends on the wall clock.
std::string summary_data(const fs::path& dir) {
  std::string s = slurp(dir / "summary.json");
  s = std::regex_replace(s, std::regex(R"("wall_time_s": (\{[^}]*\}|[-+.0-9eE]+))"), "");
  return std::regex_replace(s, std::regex(R"("particle_steps_per_s": [-+.0-9eE]+)"), "");
}

/// Every output file of `a` is in `b` with the same data (checkpoints and the logs aside).
void require_same_outputs(const fs::path& a, const fs::path& b) {
  std::set<std::string> fa, fb;
  // provenance.json records the run (its command line and start time differ).
  const std::set<std::string> skip{"checkpoint.h5", "summary.txt", "provenance.json", "stdout.txt", "stderr.txt"};
  for (const auto& e : fs::directory_iterator(a))
    if (!skip.count(e.path().filename().string())) fa.insert(e.path().filename().string());
  for (const auto& e : fs::directory_iterator(b))
    if (!skip.count(e.path().filename().string())) fb.insert(e.path().filename().string());
  REQUIRE(fa == fb);
  REQUIRE(fa.count("summary.json") == 1);
  int h5 = 0;
  for (const std::string& f : fa) {
    CAPTURE(f);
    if (fs::path(f).extension() == ".h5") {
      CHECK(sluice::testing::compare_h5((a / f).string(), (b / f).string()) == "");
      ++h5;
    } else if (f == "summary.json") {
      CHECK(summary_data(a) == summary_data(b));
    } else {
      CHECK(slurp(a / f) == slurp(b / f));
    }
  }
  CHECK(h5 >= 3);
}

// Particles in a solved fluid, four-way (tests/support/restart_cases.hpp).
const std::string coupled_case = sluice::testing::coupled_restart_case("restart_coupled");

// Particles alone: a 2D bed settling onto enduring contacts (warm start carried between drifts).
const char* particle_case = R"(format = 1
name = "restart_particles"
[run]
t_end = 0.05
dt = 1.0e-3
output_interval = 0.01
seed = 13
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.02, 0.0011]
planar = true
[domain.wall]
e = 0.5
mu = 0.4
[gravity]
acceleration = [0.0, -9.81, 0.0]
[particles]
density = 2650
[particles.collisions]
e = 0.5
mu = 0.4
tc = 1.0e-5
contact_speed = 0.05
[[particles.init]]
kind = "random"
count = 60
diameter = [0.9e-3, 1.1e-3]
random_speed = 0.05
[trajectories]
random = { source = 1, count = 5 }
)";

// A solved fluid alone: turbulent (k-epsilon) PISO with BDF2 and a time average.
const char* fluid_case = R"(format = 1
name = "restart_fluid"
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
pressure_matrix_tolerance = 0.3   # the kept operator is state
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

/// An uninterrupted run into `a`; then into `b` a run stopped after its first step and continued
/// with a stop after each of the next two steps, then to the end: the same outputs.
void check_stop_and_restart(const char* text, const std::string& tag) {
  sluice::testing::TempDir dir(tag);
  const fs::path c = dir.path() / "case.toml", a = dir.path() / "a", b = dir.path() / "b";
  std::ofstream(c) << text;
  const Result ra = run_sluice("run " + q(c) + " --quiet --threads 1 --output " + q(a), dir.path());
  REQUIRE_MESSAGE(ra.rc == 0, ra.err);
  REQUIRE(fs::exists(a / sluice::checkpoint_file_name));   // always at the end

  Result rb = run_sluice("run " + q(c) + " --quiet --threads 1 --max-wall-time 0 --output " + q(b), dir.path());
  REQUIRE_MESSAGE(rb.rc == 5, rb.err);
  CHECK(rb.err.find("stopped by --max-wall-time after step 1") != std::string::npos);
  CHECK(slurp(b / "summary.json").find("\"stopped_early\": \"--max-wall-time\"") != std::string::npos);
  const std::string ck = q(b / sluice::checkpoint_file_name);
  for (int k = 2; k <= 3; ++k) {
    rb = run_sluice("run " + q(c) + " --quiet --threads 1 --max-wall-time 0 --restart " + ck + " --output " + q(b), dir.path());
    REQUIRE_MESSAGE(rb.rc == 5, rb.err);
    CHECK(rb.err.find("after step " + std::to_string(k) + " ") != std::string::npos);
  }
  // Without --output a restart writes into the checkpoint's folder.
  rb = run_sluice("run " + q(c) + " --quiet --threads 1 --restart " + ck, dir.path());
  REQUIRE_MESSAGE(rb.rc == 0, rb.err);
  CHECK(slurp(b / "summary.json").find("\"stopped_early\": null") != std::string::npos);
  require_same_outputs(a, b);
  if (std::string(text).find("[erosion]") != std::string::npos) CHECK(fs::exists(a / "wear.h5"));
}

}  // namespace

TEST_CASE("restart: a coupled four-way run stopped and continued equals the uninterrupted run bitwise") {
  check_stop_and_restart(coupled_case.c_str(), "restart_coupled");
}

TEST_CASE("restart: with added mass and shear lift a coupled run stopped and continued equals the uninterrupted run") {
  // The fluid acceleration and vorticity at the particles are recomputed from the checkpointed
  // fluid levels (u^n, u^{n-1}) by the gather after a load: nothing new is state.
  std::string text = coupled_case;
  const std::string table = "[particles]\n";
  REQUIRE(text.find(table) != std::string::npos);
  text.insert(text.find(table) + table.size(), "added_mass = true\nlift = \"saffman_mei\"\n");
  check_stop_and_restart(text.c_str(), "restart_forces");
}

TEST_CASE("restart: with [erosion] the wear map of a stopped and continued run equals the uninterrupted run's") {
  // The map is computed at the end from the impact log, which the checkpoints carry: wear.h5 and
  // summary.json's erosion object of the continued run cover the whole run.
  const std::string text = std::string(coupled_case) +
                           "[erosion]\nmodel = \"dnv\"\nmaterial = \"carbon_steel\"\nwall_density = 7850\n";
  check_stop_and_restart(text.c_str(), "restart_wear");
}

TEST_CASE("restart: a particle-only run with enduring contacts stopped and continued equals the uninterrupted run") {
  check_stop_and_restart(particle_case, "restart_particles");
}

TEST_CASE("restart: a turbulent fluid-only run stopped and continued equals the uninterrupted run bitwise") {
  check_stop_and_restart(fluid_case, "restart_fluid");
}

TEST_CASE("restart: a run continued past its t_end into another folder ends as a run straight to the later t_end") {
  sluice::testing::TempDir dir("restart_interval");
  const fs::path c = dir.path() / "case.toml", a = dir.path() / "a", b = dir.path() / "b";
  std::string text = coupled_case;
  text.replace(text.find("output_interval = 0.004"), 23, "output_interval = 0.004\ncheckpoint_interval = 0.005");
  text.replace(text.find("t_end = 0.012"), 13, "t_end = 0.007");
  text.replace(text.find("start = 0.003"), 13, "start = 0.003\nend = 0.006");   // the same window in both
  std::ofstream(c) << text;
  // A run to t = 0.007 (checkpoints at t = 0.005 and at its end) is continued to 0.012 in another
  // folder from its last checkpoint, and compared with a run straight to 0.012.
  REQUIRE(run_sluice("run " + q(c) + " --quiet --output " + q(a), dir.path()).rc == 0);
  const fs::path mid = dir.path() / "mid.h5";
  fs::copy_file(a / sluice::checkpoint_file_name, mid);
  {
    // The checkpoint counts the records and holds none: they are in the folder's record files.
    const sluice::StateArchive m = sluice::read_checkpoint(mid);
    CHECK(m.count("collisions/wall_first") + m.count("collisions/pair_first") > 0);
    CHECK(m.counts("collisions/wall_id").empty());
    CHECK(m.counts("collisions/pair_id_a").empty());
    CHECK(m.count("trajectories/first") > 0);
    CHECK(m.doubles("trajectories/time").empty());
    CHECK(m.string("records/folder") == fs::absolute(a).string());
  }
  text.replace(text.find("t_end = 0.007"), 13, "t_end = 0.012");
  std::ofstream(c) << text;
  const fs::path full = dir.path() / "full";
  REQUIRE(run_sluice("run " + q(c) + " --quiet --output " + q(full), dir.path()).rc == 0);
  const Result r = run_sluice("run " + q(c) + " --quiet --restart " + q(mid) + " --output " + q(b), dir.path());
  REQUIRE_MESSAGE(r.rc == 0, r.err);
  // Snapshots 0-2 (t = 0, 0.004 and the end at 0.007) belong to the first run; the continued
  // run writes snapshot 3 at 0.008 and 4 at 0.012, where the straight run writes 2 and 3: the
  // first run's end snapshot shifts the numbering. The records hold the whole run.
  for (const char* f : {"collisions.h5", "trajectories.h5"}) {
    CAPTURE(f);
    CHECK(sluice::testing::compare_h5((full / f).string(), (b / f).string()) == "");
  }
  // The last snapshots (same time and step) are the same.
  const std::string last_full = (full / "snapshot_000003.h5").string(), last_b = (b / "snapshot_000004.h5").string();
  CHECK(sluice::testing::compare_h5(last_full, last_b) == "");
  CHECK(sluice::testing::compare_h5((full / "snapshot_000002.h5").string(), (b / "snapshot_000003.h5").string()) == "");
}

TEST_CASE("restart: SIGTERM stops a run after the current step with a checkpoint; its restart equals the uninterrupted run") {
  sluice::testing::TempDir dir("restart_sigterm");
  const fs::path c = dir.path() / "case.toml", a = dir.path() / "a", b = dir.path() / "b";
  std::string text = particle_case;
  std::ofstream(c) << text;
  REQUIRE(run_sluice("run " + q(c) + " --quiet --threads 1 --output " + q(a), dir.path()).rc == 0);
  // The signal arrives before the run starts stepping or while it steps: either way the run ends
  // with status 5 after some step, or with 0 if it finished first; both continue to the same end.
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const std::string out = (dir.path() / "child_err.txt").string();
    const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 2);
      dup2(fd, 1);
    }
    execl(SLUICE_EXECUTABLE, SLUICE_EXECUTABLE, "run", c.c_str(), "--quiet", "--threads", "1", "--output", b.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  // Wait until the run has written its first snapshot (its handlers are installed by then).
  for (int i = 0; i < 2000 && !fs::exists(b / "snapshot_000000.h5"); ++i) usleep(5000);
  kill(pid, SIGTERM);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  const int rc = WEXITSTATUS(status);
  CAPTURE(slurp(dir.path() / "child_err.txt"));
  REQUIRE((rc == 5 || rc == 0));
  if (rc == 5) {
    CHECK(slurp(dir.path() / "child_err.txt").find("stopped by SIGTERM") != std::string::npos);
    const Result r = run_sluice("run " + q(c) + " --quiet --threads 1 --restart " + q(b / sluice::checkpoint_file_name) +
                                " --output " + q(b),
                            dir.path());
    REQUIRE_MESSAGE(r.rc == 0, r.err);
  }
  require_same_outputs(a, b);
}

TEST_CASE("restart: a checkpoint of another case, of another format version or no checkpoint is refused (exit 2)") {
  sluice::testing::TempDir dir("restart_bad");
  const fs::path c = dir.path() / "case.toml", a = dir.path() / "a";
  std::ofstream(c) << particle_case;
  REQUIRE(run_sluice("run " + q(c) + " --quiet --output " + q(a), dir.path()).rc == 0);
  const fs::path ck = a / sluice::checkpoint_file_name;

  SUBCASE("another dt and particle count") {
    std::string text = particle_case;
    text.replace(text.find("dt = 1.0e-3"), 11, "dt = 5.0e-4");
    text.replace(text.find("count = 60"), 10, "count = 61");
    const fs::path other = dir.path() / "other.toml";
    std::ofstream(other) << text;
    const Result r = run_sluice("run " + q(other) + " --quiet --restart " + q(ck) + " --output " + q(dir.path() / "x"), dir.path());
    CHECK(r.rc == 2);
    CHECK(r.err.find(ck.string() + ": error: the checkpoint was written by a case that differs from " + other.string() + ":") !=
          std::string::npos);
    CHECK(r.err.find("  run.dt: 0.001 s in the checkpoint, 0.0005 s in the case") != std::string::npos);
    CHECK(r.err.find("  particles: 60 in the checkpoint, 61 in the case") != std::string::npos);
    CHECK(!fs::exists(dir.path() / "x"));
  }
  SUBCASE("collisions off") {
    std::string text = particle_case;
    const std::size_t at = text.find("[particles.collisions]");
    text.erase(at, text.find("[[particles.init]]") - at);
    const fs::path other = dir.path() / "other.toml";
    std::ofstream(other) << text;
    const Result r = run_sluice("run " + q(other) + " --quiet --restart " + q(ck) + " --output " + q(dir.path() / "x"), dir.path());
    CHECK(r.rc == 2);
    CHECK(r.err.find("  collisions: on in the checkpoint, off in the case") != std::string::npos);
  }
  SUBCASE("another format version") {
    const hid_t f = H5Fopen(ck.string().c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(f >= 0);
    const hid_t at = H5Aopen(f, "format_version", H5P_DEFAULT);
    const std::int32_t v = 99;
    REQUIRE(H5Awrite(at, H5T_NATIVE_INT32, &v) >= 0);
    H5Aclose(at);
    H5Fclose(f);
    const Result r = run_sluice("run " + q(c) + " --quiet --restart " + q(ck) + " --output " + q(dir.path() / "x"), dir.path());
    CHECK(r.rc == 2);
    CHECK(r.err.find(ck.string() + ": error: checkpoint format version 99, this sluice reads version 2") !=
          std::string::npos);
  }
  SUBCASE("not a checkpoint") {
    const Result r = run_sluice("run " + q(c) + " --quiet --restart " + q(a / "snapshot_000000.h5") + " --output " +
                                q(dir.path() / "x"),
                            dir.path());
    CHECK(r.rc == 2);
    CHECK(r.err.find("snapshot_000000.h5: error: not a sluice checkpoint") != std::string::npos);
    const Result t = run_sluice("run " + q(c) + " --quiet --restart " + q(c) + " --output " + q(dir.path() / "x"), dir.path());
    CHECK(t.rc == 2);
    CHECK(t.err.find("case.toml: error: not an HDF5 file (not a sluice checkpoint)") != std::string::npos);
  }
  SUBCASE("no such file, a bad --max-wall-time: usage errors") {
    const Result r = run_sluice("run " + q(c) + " --restart " + q(dir.path() / "none.h5"), dir.path());
    CHECK(r.rc == 1);
    CHECK(r.err.find("no checkpoint file") != std::string::npos);
    const Result w = run_sluice("run " + q(c) + " --max-wall-time -1", dir.path());
    CHECK(w.rc == 1);
    CHECK(w.err.find("--max-wall-time expects a number of seconds >= 0, got '-1'") != std::string::npos);
  }
}

TEST_CASE("failure: a failed step stops the run (exit 4) naming step and time, after checkpointing the state before it") {
  // Two spheres fall onto the floor and hit it in the same step (31), which the event cap of one
  // per drift refuses; the state after step 30 is checkpointed. Continued with the cap lifted
  // (max_events_per_step is no part of the fingerprint), the run ends as one that never had it.
  sluice::testing::TempDir dir("restart_failure");
  const std::string text = R"(format = 1
name = "restart_failure"
[run]
t_end = 0.05
dt = 1.0e-3
output_interval = 0.01
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.01, 0.01, 0.01]
[domain.wall]
e = 0.5
[gravity]
acceleration = [0.0, -9.81, 0.0]
[particles]
density = 2650
[particles.collisions]
e = 0.5
max_events_per_step = 1
[[particles.init]]
kind = "list"
positions = [[0.002, 0.005, 0.002], [0.006, 0.005, 0.006]]
diameters = 1.0e-3
)";
  const fs::path capped = dir.path() / "capped.toml", open = dir.path() / "open.toml";
  std::ofstream(capped) << text;
  std::string lifted = text;
  lifted.replace(lifted.find("max_events_per_step = 1"), 23, "max_events_per_step = 0");
  std::ofstream(open) << lifted;
  const fs::path a = dir.path() / "a", b = dir.path() / "b";
  REQUIRE(run_sluice("run " + q(open) + " --quiet --output " + q(a), dir.path()).rc == 0);
  const Result r = run_sluice("run " + q(capped) + " --quiet --output " + q(b), dir.path());
  CHECK(r.rc == 4);
  CHECK(r.err.find("error: step 31 (t = 0.03 s): CollisionEngine: more than 1 events in one drift") != std::string::npos);
  CHECK(r.err.find("the run stopped; its last good state (step 30, t = 0.03 s) is checkpointed in " +
                   (b / sluice::checkpoint_file_name).string()) != std::string::npos);
  const Result c = run_sluice("run " + q(open) + " --quiet --restart " + q(b / sluice::checkpoint_file_name) +
                                  " --output " + q(b),
                              dir.path());
  REQUIRE_MESSAGE(c.rc == 0, c.err);
  require_same_outputs(a, b);
}

TEST_CASE("stop: a second SIGINT ends the run at once (exit 130) and leaves the last checkpoint whole") {
  // A long run that checkpoints after every step (so the kill often lands inside a checkpoint
  // write): two SIGINTs in a row. Whether the second arrives before the graceful stop finished
  // (130) or after (5), the checkpoint in place reads back complete.
  sluice::testing::TempDir dir("restart_sigint");
  std::string text = particle_case;
  text.replace(text.find("t_end = 0.05"), 12, "t_end = 1000.0");
  text.replace(text.find("output_interval = 0.01"), 22, "output_interval = 0.01\ncheckpoint_interval = 1.0e-3");
  const fs::path c = dir.path() / "case.toml", b = dir.path() / "b";
  std::ofstream(c) << text;
  const pid_t pid = fork();
  REQUIRE(pid >= 0);
  if (pid == 0) {
    const std::string out = (dir.path() / "child_err.txt").string();
    const int fd = ::open(out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 2);
      dup2(fd, 1);
    }
    execl(SLUICE_EXECUTABLE, SLUICE_EXECUTABLE, "run", c.c_str(), "--quiet", "--threads", "1", "--output", b.c_str(),
          static_cast<char*>(nullptr));
    _exit(127);
  }
  const fs::path ck = b / sluice::checkpoint_file_name;
  for (int i = 0; i < 4000 && !fs::exists(ck); ++i) usleep(5000);
  usleep(20000);
  // Apart by a moment: two signals pending at once would merge into one.
  kill(pid, SIGINT);
  usleep(300);
  kill(pid, SIGINT);
  int status = 0;
  REQUIRE(waitpid(pid, &status, 0) == pid);
  REQUIRE(WIFEXITED(status));
  const int rc = WEXITSTATUS(status);
  INFO("exit status after two SIGINTs: " << rc);
  CHECK((rc == 130 || rc == 5));
  REQUIRE(fs::exists(ck));
  const sluice::StateArchive a = sluice::read_checkpoint(ck);
  CHECK(a.count("meta/step") >= 1);
  CHECK(a.counts("particles/id").size() == 60);
  // The first snapshot, complete long before, still opens and reads.
  CHECK(sluice::testing::compare_h5((b / "snapshot_000000.h5").string(), (b / "snapshot_000000.h5").string()) == "");
}
