// Benchmark: a bed that settles and comes to rest, with and without enduring contacts
// (CollisionParams::contact_speed, solver/particles/enduring_contacts.cpp).
//
// Scene: N spheres of 0.9-1.1 mm (rho 2650, e = 0.5, mu = 0.4 with each other and the walls, TC
// model 1e-5 s) on a jittered lattice (pitch 1.15 mm in x and z, 1.3 mm in y, from 12 mm up) in a
// closed box of side 1.15 mm * ceil(sqrt(N / 7)) in x and z (7 layers of lattice), released at
// rest under gravity; steps of 1 ms (a full kick g dt, then the drift: what the stepper's two
// half-kicks add up to between drifts). No fluid.
// Printed per variant (contact_speed 0 = the event engine alone, TC model; and the given speeds):
// for each window of --window s of simulated time, the wall time per simulated second, the
// engine's phase split of it (contact solve, edge graph = lists + clusters, events + restarts,
// sync and the rest), the collisions (impacts) and slow contact events per step, the contact
// network's active contacts and sweeps per step (of its slowest island), the contact updates per
// active contact and step (sweeps that skip the quiet contacts and the converged islands), the floor force over the window against the
// bed's weight, and the fastest grain at the window's end. A variant whose window takes longer
// than --budget s of wall time stops there (the pure event engine on a large bed).
//
// --layout rain: instead, N spheres of 1 mm rained from a disordered sparse lattice (8 x 8 per
// layer, pitch 1.6 mm, from 2 mm up; tests/support/granular_beds.hpp) into a box periodic in x and
// z, which makes a random packing; its solid fraction is printed at the end.
//
// Usage: bench_bed_settling [--n 400,4000] [--t-end 0.6] [--window 0.1] [--speeds 0,0.05]
//                           [--iterations 1000] [--tolerance 1e-3] [--budget 60] [--threads 1]
//                           [--layout lattice|rain]
#include <omp.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <numbers>
#include <string>
#include <vector>

#include "perf/bench_common.hpp"
#include "solver/particles/collision_engine.hpp"
#include "solver/particles/domain.hpp"
#include "solver/particles/particle_store.hpp"
#include "tests/support/granular_beds.hpp"

namespace {

using namespace sluice;
using bench::split;

constexpr double kRho = 2650.0, kG = 9.81, kDt = 1e-3;

struct Bed {
  Domain dom;
  ParticleStore store{FieldSet{true, false}};
  double weight = 0.0;
  double area = 0.0;   // floor area of a rain [m^2] (0: the lattice layout)
};

Bed make_bed(int n, bool rain) {
  Bed b;
  if (rain) {
    // A disordered rain (tests/support/granular_beds.hpp) of 1 mm spheres, 8 x 8 per layer, into
    // a box periodic in x and z: a random packing, about 10 diameters deep per 2000 grains.
    const double w = 8 * 1.6e-3;
    b.dom.lo = {0.0, 0.0, 0.0};
    b.dom.hi = {w, 0.002 + (n / 64 + 1) * 1.6e-3 + 0.002, w};
    b.dom.axis = {AxisKind::periodic, AxisKind::walls, AxisKind::periodic};
    b.dom.wall = {0.5, 0.4};
    test::add_rain(b.store, n, 1e-3, 8, 8, 0.002, 7);
    b.weight = n * kRho * std::numbers::pi / 6.0 * 1e-9 * kG;
    b.area = w * w;
    return b;
  }
  const int side = static_cast<int>(std::ceil(std::sqrt(n / 7.0)));
  const double pitch = 1.15e-3, w = side * pitch;
  b.dom.lo = {0.0, 0.0, 0.0};
  b.dom.hi = {w, 0.012 + 8 * 1.3e-3 + 0.005, w};
  b.dom.wall = {0.5, 0.4};
  std::uint64_t id = 0;
  for (int iy = 0; iy < 8 && id < static_cast<std::uint64_t>(n); ++iy)
    for (int iz = 0; iz < side && id < static_cast<std::uint64_t>(n); ++iz)
      for (int ix = 0; ix < side && id < static_cast<std::uint64_t>(n); ++ix) {
        const double d = 0.9e-3 + 0.2e-3 * static_cast<double>((id * 37) % 101) / 100.0;
        const double jx = 0.02e-3 * static_cast<double>(((ix * 7 + iz * 3) % 9) - 4) / 4.0;
        b.store.push_back(id++, Vec3d{(ix + 0.5) * pitch + jx, 0.012 + iy * 1.3e-3, (iz + 0.5) * pitch}, Vec3d{}, d,
                          Vec3d{});
        b.weight += kRho * std::numbers::pi / 6.0 * d * d * d * kG;
      }
  return b;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<int> ns{400, 4000};
  std::vector<double> speeds{0.0, 0.05};
  double t_end = 0.6, window = 0.1, tolerance = 1e-3, budget = 60.0;
  int iterations = 1000, threads = 1;
  bool rain = false;
  for (int a = 1; a < argc; ++a) {
    const std::string k = argv[a];
    auto value = [&]() -> std::string {
      if (a + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", k.c_str());
        std::exit(2);
      }
      return argv[++a];
    };
    if (k == "--n") {
      ns.clear();
      for (const std::string& v : split(value())) ns.push_back(std::atoi(v.c_str()));
    } else if (k == "--speeds") {
      speeds.clear();
      for (const std::string& v : split(value())) speeds.push_back(std::atof(v.c_str()));
    } else if (k == "--t-end") t_end = std::atof(value().c_str());
    else if (k == "--window") window = std::atof(value().c_str());
    else if (k == "--iterations") iterations = std::atoi(value().c_str());
    else if (k == "--tolerance") tolerance = std::atof(value().c_str());
    else if (k == "--budget") budget = std::atof(value().c_str());
    else if (k == "--threads") threads = std::atoi(value().c_str());
    else if (k == "--layout") {
      const std::string v = value();
      if (v != "lattice" && v != "rain") {
        std::fprintf(stderr, "--layout: 'lattice' or 'rain', got '%s'\n", v.c_str());
        return 2;
      }
      rain = v == "rain";
    }
    else {
      std::fprintf(stderr,
                   "unknown option '%s' (valid: --n, --speeds, --t-end, --window, --iterations, --tolerance, --budget, "
                   "--threads, --layout)\n",
                   k.c_str());
      return 2;
    }
  }
  omp_set_num_threads(threads);
  bench::print_header("bed_settling");
  std::printf("# dt %g s, window %g s, contact_iterations %d, contact_tolerance %g, budget %g s per window\n", kDt,
              window, iterations, tolerance, budget);
  std::printf("%7s %6s %11s | %10s | %7s %7s %7s %7s | %9s %9s %9s %7s %7s | %8s %10s\n", "N", "v_c", "window s",
              "wall s/s", "contact", "graph", "events", "other", "impacts", "slow ev", "contacts", "sweeps",
              "upd/c", "F/W", "v_max m/s");
  for (const int n : ns)
    for (const double vc : speeds) {
      Bed b = make_bed(n, rain);
      CollisionParams cp{{0.5, 0.4}};
      cp.rho_p = kRho;
      cp.tc = 1e-5;
      cp.contact_speed = vc;
      cp.contact_iterations = iterations;
      cp.contact_tolerance = tolerance;
      CollisionEngine e(b.dom, cp);
      std::size_t fl = 0;
      for (std::size_t w = 0; w < e.planes().size(); ++w)
        if (e.planes()[w].normal.y > 0.5) fl = w;
      const int per_window = static_cast<int>(std::lround(window / kDt));
      const int windows = static_cast<int>(std::lround(t_end / window));
      int step = 0;
      for (int wdw = 0; wdw < windows; ++wdw) {
        e.reset_profile();
        std::size_t impacts = 0, slow = 0, contacts = 0, sweeps = 0;
        double floor = 0.0;
        const auto t0 = std::chrono::steady_clock::now();
        try {
          for (int k = 0; k < per_window; ++k, ++step) {
            for (std::size_t i = 0; i < b.store.size(); ++i)
              b.store.set_velocity(i, b.store.velocity(i) + Vec3d{0.0, -kG * kDt, 0.0});
            const DriftStats st = e.drift(b.store, step * kDt, kDt);
            impacts += st.pp_collisions + st.wall_collisions;
            slow += st.contact_events;
            contacts += st.contacts + st.wall_contacts;
            sweeps += st.contact_sweeps;
            if (!e.wall_impulse().empty()) floor += e.wall_impulse()[fl];
            if (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() > budget) {
              std::printf("%7d %6.3f %5.2f-%5.2f | stopped: over %g s of wall time in this window (step %d)\n", n, vc,
                          wdw * window, (wdw + 1) * window, budget, step);
              wdw = windows;
              break;
            }
          }
        } catch (const std::exception& ex) {
          std::printf("%7d %6.3f stopped at step %d: %s\n", n, vc, step, ex.what());
          break;
        }
        if (wdw >= windows) break;
        const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        const EngineProfile& p = e.profile();
        // The contact solve runs inside the drift's first phase, which the profile counts as other.
        const double tot = std::max(p.list + p.clusters + p.events + p.local_restarts + p.sync + p.other, 1e-300);
        double vmax = 0.0;
        for (std::size_t i = 0; i < b.store.size(); ++i) vmax = std::max(vmax, norm(b.store.velocity(i)));
        std::printf("%7d %6.3f %5.2f-%5.2f | %10.3g | %6.0f%% %6.0f%% %6.0f%% %6.0f%% | %9.1f %9.1f %9.1f %7.1f %7.1f | %8.4f %10.3g\n",
                    n, vc, wdw * window, (wdw + 1) * window, wall / window, 100.0 * p.contacts / tot,
                    100.0 * (p.list + p.clusters) / tot, 100.0 * (p.events + p.local_restarts) / tot,
                    100.0 * (p.sync + p.other - p.contacts) / tot, static_cast<double>(impacts) / per_window,
                    static_cast<double>(slow) / per_window, static_cast<double>(contacts) / per_window,
                    static_cast<double>(sweeps) / per_window,
                    static_cast<double>(p.contact_updates) / static_cast<double>(std::max<std::size_t>(contacts, 1)), floor / (per_window * kDt) / b.weight, vmax);
        std::fflush(stdout);
      }
      if (b.area > 0.0) {
        // The bulk of a rain's bed: three diameters clear of the floor and of the surface.
        double ymax = 0.0;
        for (std::size_t i = 0; i < b.store.size(); ++i) ymax = std::max(ymax, b.store.position(i).y);
        std::printf("%7d %6.3f solid fraction %.4f in 3 d < y < %.1f d\n", n, vc,
                    test::slab_solid_fraction(b.store, 3e-3, ymax - 3e-3, b.area), ymax / 1e-3 - 3.0);
      }
    }
  return 0;
}
