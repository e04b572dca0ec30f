// Benchmark: the particle kick (Di Felice drag + gravity, exponential velocity update, the generic
// kick sweep of solver/particles/kick.hpp) followed by the drift x += u dt, in particle-steps/s,
// next to the memory-bandwidth limit measured by a triad in the same run.
//
// Scene: a coupled CFD-DEM store (fluid velocity and alpha_f interpolated at each particle), 0.4 mm
// sand-like grains with a 20 % spread of diameter, random slips up to 0.3 m/s, alpha_f in
// [0.4, 1]: every particle takes the full Di Felice path (sqrt, two log, two exp, then expm1 in
// the exponential update; the cost is the same for any input: no branches in the sweep).
//
// Bytes per particle-step the sweeps must move (doubles, 8 B each; stores go to lines the same
// sweep has just read, so they cost no read-for-ownership):
//   kick : read d, u(3), u_f(3), alpha_f = 8, write u(3) = 3   -> 88 B
//   drift: read x(3), u(3) = 6, write x(3) = 3                 -> 72 B
//   total, as two sweeps: 160 B;  the fused sweep (u and x updated in one pass) moves
//   read 11 (d, u, u_f, alpha_f, x), write 6 = 136 B.
// The triad is counted at 32 B per element (its store does pay the read-for-ownership), so both
// figures are memory-system traffic.
//
// Columns: wall-clock medians per particle-step; "kick cpu" / "fused cpu" are process CPU time
// (1 thread only: the compute cost, immune to time lost to other processes); "fraction" = bytes
// the sweep must move / time / triad bandwidth (160 B for kick then drift, 136 B fused).
// Variants: kick then drift (two sweeps, what a time loop with collisions does: the collision
// engine moves the particles); fused = kick_drift() of solver/particles/kick.hpp, the kick and
// the drift in one pass (collision-free loops), checked bitwise equal to kick then drift.
// Run: build/release/perf/bench_particle_kick [--quick]
#include <omp.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <vector>

#include "kernels/drag/di_felice.hpp"
#include "kernels/integrate/exponential.hpp"
#include "perf/bench_common.hpp"
#include "solver/particles/kick.hpp"
#include "solver/particles/particle_store.hpp"

using namespace sluice;

namespace {

// Deterministic, thread-independent pseudo-random numbers in [0, 1) for the fill.
double hash01(std::uint64_t i, std::uint64_t salt) {
  std::uint64_t z = i * 0x9E3779B97F4A7C15ull + salt * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  z ^= z >> 31;
  return static_cast<double>(z >> 11) * 0x1.0p-53;
}

ParticleStore make_store(std::size_t n) {
  ParticleStore s(FieldSet{.omega = false, .fluid_at_p = true});
  s.resize(n);
#pragma omp parallel for schedule(static)
  for (std::size_t i = 0; i < n; ++i) {
    s.id[i] = i;
    s.d[i] = 4e-4 * (0.9 + 0.2 * hash01(i, 1));
    for (int k = 0; k < 3; ++k) {
      s.x[k][i] = hash01(i, 2 + k);
      s.u[k][i] = 0.1 * (hash01(i, 5 + k) - 0.5);
      s.u_f[k][i] = s.u[k][i] + 0.2 * (hash01(i, 8 + k) - 0.5);
    }
    s.alpha_f[i] = 0.4 + 0.6 * hash01(i, 11);
  }
  return s;
}

void drift(ParticleStore& s, double dt) {
  const std::size_t n = s.size();
  for (int k = 0; k < 3; ++k) {
    double* x = s.x[k].data();
    const double* u = s.u[k].data();
#pragma omp parallel for simd schedule(static)
    for (std::size_t i = 0; i < n; ++i) x[i] += u[i] * dt;
  }
}

bool bitwise_equal(const ParticleStore& a, const ParticleStore& b) {
  for (int k = 0; k < 3; ++k)
    if (std::memcmp(a.x[k].data(), b.x[k].data(), a.size() * sizeof(double)) != 0 ||
        std::memcmp(a.u[k].data(), b.u[k].data(), a.size() * sizeof(double)) != 0)
      return false;
  return true;
}

struct Row {
  int threads;
  std::size_t n;
  bench::Timing kick_t, step_t, fused_t;  // seconds per step
};

}  // namespace

int main(int argc, char** argv) {
  const bool quick = argc > 1 && std::strcmp(argv[1], "--quick") == 0;
  bench::print_header("bench_particle_kick: Di Felice + exponential kick, then drift");
  const FluidProps fluid{};  // water; the store's own u_f and alpha_f arrays are used
  const KickParams kp{};     // gravity, rho_p = 2650
  const double dt = 1e-4;    // s; the exponential update costs the same for any dt
  const std::size_t triad_n = std::size_t(1) << 25;  // 3 x 256 MiB: far beyond any cache
  const std::vector<std::size_t> sizes = quick ? std::vector<std::size_t>{10000, 1000000}
                                               : std::vector<std::size_t>{10000, 100000, 1000000, 10000000};
  std::printf("# bytes per particle-step: kick 88, drift 72, kick+drift 160, fused 136\n");
  // Same arithmetic check: one step of each variant from the same state.
  {
    ParticleStore a = make_store(100003), b = a;
    kick(a, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, dt);
    drift(a, dt);
    kick_drift(b, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, dt, dt);
    std::printf("# fused sweep (kick_drift) bitwise equal to kick + drift: %s\n", bitwise_equal(a, b) ? "yes" : "NO");
  }
  std::printf("# %7s %9s %12s %9s %12s %14s %12s %10s %10s | %12s %9s %14s %12s %10s\n", "threads", "N", "kick [ns/p]",
              "kick cpu", "step [ns/p]", "p-steps/s", "GB/s moved", "triad GB/s", "fraction", "fused [ns/p]",
              "fused cpu", "p-steps/s", "GB/s moved", "fraction");
  for (int threads : {1, 2}) {
    omp_set_num_threads(threads);
    const bench::TriadResult tr = bench::triad(triad_n, threads);
    std::printf("# triad, %d thread(s): %.2f GB/s at 32 B/element (%.2f GB/s STREAM-counted), spread %.0f%%\n",
                threads, tr.bw * 1e-9, tr.stream_bw * 1e-9, 100.0 * (tr.t.max - tr.t.min) / tr.t.median);
    for (std::size_t n : sizes) {
      ParticleStore s = make_store(n);
      // Steps per repeat: about 5e6 particle-steps (tens of ms), at least one.
      const int steps = static_cast<int>(std::max<std::size_t>(1, 5000000 / n));
      const int repeats = n >= 10000000 ? 5 : 7;
      Row r{threads, n, {}, {}, {}};
      const auto kick_only = [&] {
        for (int k = 0; k < steps; ++k) kick(s, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, dt);
      };
      const auto fused = [&] {
        for (int k = 0; k < steps; ++k) kick_drift(s, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, dt, dt);
      };
      r.kick_t = bench::time_repeats(repeats, kick_only);
      const double kick_cpu = threads == 1 ? bench::cpu_time_median(repeats, kick_only) / steps / static_cast<double>(n) : 0.0;
      r.step_t = bench::time_repeats(repeats, [&] {
        for (int k = 0; k < steps; ++k) {
          kick(s, drag::DiFelice{}, integrate::Exponential{}, fluid, kp, dt);
          drift(s, dt);
        }
      });
      r.fused_t = bench::time_repeats(repeats, fused);
      const double fused_cpu = threads == 1 ? bench::cpu_time_median(repeats, fused) / steps / static_cast<double>(n) : 0.0;
      const double per_step = r.step_t.median / steps;
      const double per_fused = r.fused_t.median / steps;
      const double pps = static_cast<double>(n) / per_step;
      const double moved = 160.0 * static_cast<double>(n) / per_step;
      const double moved_f = 136.0 * static_cast<double>(n) / per_fused;
      char cpu[16] = "-";
      char fcpu[16] = "-";
      if (threads == 1) std::snprintf(cpu, sizeof cpu, "%.2f", 1e9 * kick_cpu);
      if (threads == 1) std::snprintf(fcpu, sizeof fcpu, "%.2f", 1e9 * fused_cpu);
      std::printf("  %7d %9zu %12.2f %9s %12.2f %14.4g %12.2f %10.2f %9.0f%% | %12.2f %9s %14.4g %12.2f %9.0f%%\n", threads, n,
                  1e9 * r.kick_t.median / steps / static_cast<double>(n), cpu, 1e9 * per_step / static_cast<double>(n),
                  pps, moved * 1e-9, tr.bw * 1e-9, 100.0 * moved / tr.bw, 1e9 * per_fused / static_cast<double>(n), fcpu,
                  static_cast<double>(n) / per_fused, moved_f * 1e-9, 100.0 * moved_f / tr.bw);
      std::fflush(stdout);
    }
  }
  return 0;
}
