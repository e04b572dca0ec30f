// Benchmark: what a scene costs in memory and time when it leaves physics out (issue 5).
//
// Scenes, all through build_scene / run_scene (no output):
//   particles (gas)    cases/granular_gas: particles only, collisions, frictionless (no omega)
//   particles (bed)    cases/settling_bed: particles only, collisions, friction (omega)
//   fluid only         the seed scene's fluid (cases/sudden_expansion with no particles)
//   one-way            the seed scene with [coupling] mode = one_way and no [particles.collisions]
//   two-way            the seed scene with mode = two_way and no [particles.collisions]
//   seed (four-way)    cases/sudden_expansion as written
// For each: the objects the scene holds (ParticleStore::bytes() and field names, the collision
// engine's estimate = Scene::memory_estimate() minus the store and the fluid estimate,
// Coupler::bytes() and array names after the first step, which is when the weights are
// allocated), the fluid solver's per-cell estimate (the memory_estimate of the fluid-only scene),
// and the measured resident memory: VmRSS of /proc/self/status before build_scene, after it, and
// after the first step (so lazily allocated engine and coupler buffers count). Each scene runs in
// a child process of its own (fork before any OpenMP region), so that memory freed by one scene
// and reused by the allocator cannot hide another's. RSS counts whole 4 KiB pages that were
// touched: figures below about 100 KiB are not resolved.
// Time per step: median over `--repeats` runs of k steps each after one warm-up step, k chosen
// so that a run lasts about 0.2 s (particle-only steps take microseconds).
//
// Usage: bench_footprint [--source-dir DIR] [--repeats 5] [--threads 1]
//   DIR defaults to $SLUICE_SOURCE_DIR, else the folder above this source file.
#include <omp.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>
#include <vector>

#include "perf/bench_common.hpp"
#include "solver/io/case_file.hpp"
#include "solver/scene.hpp"
#include "solver/stepper.hpp"

namespace {

using namespace sluice;
namespace fs = std::filesystem;

/// A field of /proc/self/status in bytes ("VmRSS", "VmHWM"); 0 if absent.
std::size_t proc_status_bytes(const std::string& key) {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line))
    if (line.rfind(key + ":", 0) == 0) return 1024 * std::strtoull(line.c_str() + key.size() + 1, nullptr, 10);
  return 0;
}

/// The seed case without particles: its fluid alone.
CaseParams fluid_only(CaseParams p) {
  p.particles.init.clear();
  p.particles.collisions.reset();
  p.coupling.reset();
  p.trajectories = {};
  return p;
}

struct SceneSpec {
  std::string name;
  std::string file;                              // relative to the source dir
  std::function<void(CaseParams&)> edit;
};

/// What a child reports back through the pipe (plain data).
struct Result {
  char name[32] = {};
  std::size_t particles = 0;
  int cells = 0;
  std::size_t store_bytes = 0, engine_est = 0, coupler_bytes = 0, fluid_est = 0;
  std::size_t rss_build = 0, rss_step = 0;   // VmRSS growth after build_scene, after the first step
  double ms_per_step = 0, ms_min = 0, ms_max = 0;
  double outer_per_step = 0;   // SIMPLEC outer iterations per step (solved fluid only)
  bool engine = false, omega = false, fluid_at_p = false;
};

Result measure(const SceneSpec& spec, const fs::path& src, int repeats) {
  Result r;
  std::snprintf(r.name, sizeof r.name, "%s", spec.name.c_str());
  CaseParams p = read_case_file(src / spec.file);
  spec.edit(p);
  p.run.t_end = p.run.dt;   // one step per run_scene call unless changed below

  const std::size_t rss0 = proc_status_bytes("VmRSS");
  Scene sc = build_scene(p);
  r.rss_build = proc_status_bytes("VmRSS") - rss0;
  // The first step allocates what is allocated lazily (engine lists, coupling weights).
  const auto t0 = std::chrono::steady_clock::now();
  (void)run_scene(sc, RunOptions{});
  const double first = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.rss_step = proc_status_bytes("VmRSS") - rss0;

  r.particles = sc.particles.size();
  r.cells = sc.fluid_solver ? sc.fluid_solver->grid().cells() : 0;
  r.store_bytes = sc.particles.bytes();
  r.coupler_bytes = sc.coupler ? sc.coupler->bytes() : 0;
  r.engine = sc.has_collision_engine();
  r.omega = sc.particles.fields().omega;
  r.fluid_at_p = sc.particles.fields().fluid_at_p;

  std::string fields;
  for (const std::string& f : sc.particles.field_names()) fields += (fields.empty() ? "" : ", ") + f;
  std::printf("## %s\n#   store fields: %s\n", spec.name.c_str(), fields.c_str());
  if (sc.coupler) {
    std::string arrays;
    for (const std::string& a : sc.coupler->array_names()) arrays += (arrays.empty() ? "" : ", ") + a;
    std::printf("#   coupler arrays: %s\n", arrays.c_str());
  }
  std::printf("#   collision engine: %s; fluid solver: %s%s\n", r.engine ? "yes" : "none",
              sc.fluid_solver ? "yes" : "none",
              sc.fluid_solver ? (std::holds_alternative<fluid::KEpsilon>(sc.fluid_solver->turbulence()) ? " (k-epsilon)"
                                                                                                      : " (laminar)")
                              : "");

  // Timed runs: k steps each, k so that a run takes about 0.2 s.
  const auto k = static_cast<std::uint64_t>(std::clamp(std::ceil(0.2 / std::max(first, 1e-9)), 1.0, 2000.0));
  sc.run.t_end = static_cast<double>(k) * sc.run.dt;
  std::vector<double> t(static_cast<std::size_t>(repeats));
  for (double& ti : t) {
    const RunSummary s = run_scene(sc, RunOptions{});
    ti = s.wall_total / static_cast<double>(std::max<std::uint64_t>(1, s.steps));
    if (s.fluid)
      r.outer_per_step = static_cast<double>(s.fluid->outer_iterations) / static_cast<double>(std::max<std::uint64_t>(1, s.steps));
  }
  std::sort(t.begin(), t.end());
  r.ms_per_step = 1e3 * t[t.size() / 2];
  r.ms_min = 1e3 * t.front();
  r.ms_max = 1e3 * t.back();
  std::printf("#   %llu step(s) per run, %d runs\n", static_cast<unsigned long long>(k), repeats);

  // Estimates: the fluid's is the memory_estimate of the same fluid without particles (built last,
  // after the RSS readings); the engine's is what memory_estimate adds beyond store and fluid.
  if (sc.fluid_solver) {
    CaseParams q = read_case_file(src / spec.file);
    spec.edit(q);
    r.fluid_est = build_scene(fluid_only(q)).memory_estimate();
  }
  const std::size_t est = sc.memory_estimate();
  r.engine_est = est - std::min(est, r.store_bytes + r.fluid_est);
  std::fflush(stdout);
  return r;
}

/// Runs measure() in a child process and returns what it sent back.
bool measure_in_child(const SceneSpec& spec, const fs::path& src, int repeats, int threads, Result& out) {
  int fd[2];
  if (pipe(fd) != 0) return false;
  std::fflush(stdout);
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    close(fd[0]);
    omp_set_num_threads(threads);
    const Result r = measure(spec, src, repeats);
    const ssize_t w = write(fd[1], &r, sizeof r);
    close(fd[1]);
    std::fflush(stdout);
    _exit(w == static_cast<ssize_t>(sizeof r) ? 0 : 1);
  }
  close(fd[1]);
  const ssize_t n = read(fd[0], &out, sizeof out);
  close(fd[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  return n == static_cast<ssize_t>(sizeof out) && WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

}  // namespace

int main(int argc, char** argv) {
  fs::path src = std::getenv("SLUICE_SOURCE_DIR") ? fs::path(std::getenv("SLUICE_SOURCE_DIR"))
                                                   : fs::path(__FILE__).parent_path().parent_path();
  int repeats = 5, threads = 1;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--source-dir" && i + 1 < argc) src = argv[++i];
    else if (a == "--repeats" && i + 1 < argc) repeats = std::max(1, std::atoi(argv[++i]));
    else if (a == "--threads" && i + 1 < argc) threads = std::max(1, std::atoi(argv[++i]));
    else {
      std::fprintf(stderr, "usage: bench_footprint [--source-dir DIR] [--repeats 5] [--threads 1]\n");
      return 2;
    }
  }
  // No OpenMP region may run in this process before the forks (a child cannot use a thread pool it
  // inherited); the header only reads the thread-count setting.
  bench::print_header("bench_footprint: memory per particle and per cell, and time per step, of scenes that leave physics out");
  std::printf("# threads per scene: %d\n", threads);

  const std::string seed = "cases/sudden_expansion/case.toml";
  const std::vector<SceneSpec> specs{
      {"particles (gas)", "cases/granular_gas/case.toml", [](CaseParams&) {}},
      {"particles (bed)", "cases/settling_bed/case.toml", [](CaseParams&) {}},
      {"fluid only", seed, [](CaseParams& p) { p = fluid_only(p); }},
      {"one-way", seed,
       [](CaseParams& p) {
         p.coupling->mode = CouplingMode::one_way;
         p.particles.collisions.reset();
       }},
      {"two-way", seed,
       [](CaseParams& p) {
         p.coupling->mode = CouplingMode::two_way;
         p.particles.collisions.reset();
       }},
      {"seed (four-way)", seed, [](CaseParams&) {}},
  };
  std::vector<Result> res;
  for (const SceneSpec& s : specs) {
    Result r;
    if (!measure_in_child(s, src, repeats, threads, r)) {
      std::fprintf(stderr, "scene %s failed\n", s.name.c_str());
      return 1;
    }
    res.push_back(r);
  }

  const auto per = [](std::size_t b, std::size_t n) { return n ? static_cast<double>(b) / static_cast<double>(n) : 0.0; };
  std::printf("\n| scene | particles | cells | store B/particle | engine est. B/particle | coupler B/particle | fluid est. "
              "B/cell | RSS after build | RSS after 1st step | ms/step (min-max) | outer it/step |\n");
  std::printf("|---|---|---|---|---|---|---|---|---|---|---|\n");
  for (const Result& r : res)
    std::printf("| %s | %zu | %d | %.0f | %.0f | %.0f | %.0f | %.2f MiB | %.2f MiB | %.3g (%.3g-%.3g) | %.1f |\n", r.name,
                r.particles, r.cells, per(r.store_bytes, r.particles), per(r.engine_est, r.particles),
                per(r.coupler_bytes, r.particles), per(r.fluid_est, static_cast<std::size_t>(r.cells)),
                static_cast<double>(r.rss_build) / (1 << 20), static_cast<double>(r.rss_step) / (1 << 20),
                r.ms_per_step, r.ms_min, r.ms_max, r.outer_per_step);

  // Measured per cell and per particle: the fluid-only scene's RSS per cell; a coupled scene's RSS
  // beyond the fluid-only one, per particle.
  const Result* fo = nullptr;
  for (const Result& r : res)
    if (std::string(r.name) == "fluid only") fo = &r;
  if (fo && fo->cells > 0) {
    std::printf("\n# measured: fluid solver %.0f B/cell (RSS after the first step / cells)\n",
                per(fo->rss_step, static_cast<std::size_t>(fo->cells)));
    for (const Result& r : res)
      if (r.cells > 0 && r.particles > 0)
        std::printf("# measured: %s, RSS beyond the fluid-only scene %.0f B/particle (estimates: store + engine + "
                    "coupler = %.0f)\n",
                    r.name, (static_cast<double>(r.rss_step) - static_cast<double>(fo->rss_step)) / static_cast<double>(r.particles),
                    per(r.store_bytes + r.engine_est + r.coupler_bytes, r.particles));
  }
  for (const Result& r : res)
    if (r.cells == 0 && r.particles > 0)
      std::printf("# measured: %s, RSS %.0f B/particle (estimates: store + engine = %.0f)\n", r.name,
                  per(r.rss_step, r.particles), per(r.store_bytes + r.engine_est, r.particles));
  return 0;
}
