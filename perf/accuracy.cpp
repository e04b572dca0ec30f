// Work-precision studies (issue 5): for each study, sweep its resolution knob, measure the error
// against a reference and the wall time (median of repeats, one thread), and write a table
// (<study>.csv and <study>.txt) into the output folder; scripts/plot_accuracy.py draws error
// against wall time, one curve per method. perf/README.md ("Work-precision") has the results.
//
//   integrator  one particle, kick-drift-kick with the solver's kick sweep (solver/particles/kick.hpp),
//               dt / tau_p from 1e-2 to 1e4, explicit Euler vs the exponential update:
//                 settling  0.4 mm sand from rest in still water, Schiller-Naumann drag, buoyant
//                           gravity; reference: RK4 in long double at tau_p / 4000 (velocity and
//                           position; beyond 60 tau_p the terminal state, found by bisection);
//                 relaxing  10 um sand thrown horizontally at 0.1 m/s, Stokes drag, gravity;
//                           reference: the analytic solution u = v_t + (u0 - v_t) exp(-t/tau_p).
//               Horizon T = max(1e3 tau_p, 10 dt) (at least 10 steps). Errors:
//               "velocity" = max over the step points of |u_n - u(t_n)| / U (U = |v_t| settling,
//               |u0 - v_t| relaxing); "position" = max over the step points of |x_n - x(t_n)| /
//               (U tau_p), i.e. in relaxation lengths.
//   collisions  (a) granular gas: N frictionless spheres (d = 1 mm, e = 0.9, phi = 0.15) in a
//               periodic cube, Maxwellian start; T(t) against Haff's law T0 / (1 + t/t0)^2 with
//               t0 = 6 / ((1 - e^2) omega0), omega0 = 4 sqrt(pi) n d^2 g0 sqrt(T0/m) (Enskog
//               collision frequency, Carnahan-Starling g0 = (1 - phi/2) / (1 - phi)^3): computed,
//               not fitted (the fitted t0 is printed next to it). Error = max over 12 samples in
//               [0, 3 t0] of |T / T_Haff - 1|. Knobs: the particle step dt (t0/4 ... t0/256;
//               nothing in a force-free gas depends on it except round-off), and N (statistics).
//               (b) settling bed: cases/settling_bed (400 spheres, e = 0.5, mu = 0.4, TC) to
//               t = 0.24 s; error = max over 10 samples of |<y>(t) - <y>_ref(t)| / d (mean height,
//               in diameters) against the finest run (dt = 1.25e-4 s); the same finest run with
//               one particle moved by 1e-9 m gives the chaotic-divergence floor.
//               Both use the stepper's kick-drift-kick with the CollisionEngine (solver/stepper.cpp),
//               written out here so that the state can be sampled at any time.
//   beds        enduring contacts (particles.collisions.contact_speed) in cases/settling_bed, poured
//               and left to rest (0.6 s; 0.4 s --quick): the final mean height against the event
//               engine alone, in diameters, and the walls' vertical network contact force (normal
//               and friction) over the last 0.1 s against the weight, swept over contact_speed (at most 1000 sweeps) and over
//               the sweep cap contact_iterations (at contact_speed 0.05 m/s).
//   fluid       decaying Taylor-Green vortices, 2D periodic [0, 2 pi]^2, rho = 1:
//               u = (sin x cos y, -cos x sin y) F, p = (cos 2x + cos 2y) F^2 / 4, F = exp(-2 nu t).
//               Error = RMS velocity error / RMS exact velocity at t_end.
//                 grid       nu = 0.01 (Re 100), t_end = 1, dt = 0.01 (BDF2), n = 16 ... 128;
//                            central vs QUICK vs upwind;
//                 timestep   nu = 0.25, t_end = 2, 64^2 (32^2 --quick) central, dt = 1 ... 1/32, implicit Euler vs
//                            BDF2; error against the exact solution and against the dt/4-finer
//                            run on the same grid (which cancels the spatial error);
//                 tolerance  the grid case at 64^2 (32^2 --quick) QUICK, SIMPLEC outer_tol 1e-1 ... 1e-8
//                            (max_outer 200); error against exact and against outer_tol = 1e-10.
//   seed        cases/sudden_expansion SHORTENED to t_end = --t-end (default 10 ms = 100 steps);
//               reference: the case's grid and dt (200 x 30, 1e-4 s) with SIMPLEC iterated to
//               outer_tol 1e-6 (at most 60 outer iterations, relax 0.7) at that t_end. Variants:
//               the pressure-velocity algorithm (PISO with 2 or 3 correctors, one or two outer
//               iterations; PISO with the pressure-correction operator kept while its coefficients
//               move less than pressure_matrix_tolerance; SIMPLEC to outer_tol 1e-5 with at most 40 ... 2 outer iterations),
//               and, with the case's PISO, coarser grids and larger dt. Errors: the mean particle
//               velocity profile u_x(y) (10 bins of 3 mm; RMS difference over bins / RMS of the
//               reference) and the reattachment length (|L - L_ref| / L_ref).
//   erosion     cases/sudden_expansion_erosion (its wear map, wear.h5) run to T = t_ref / 16 ... t_ref
//               (--quick: / 8 ... ; t_ref = --t-end, else the case's t_end, rounded to a multiple
//               of 64 steps), snapshots every t_ref / 64. Each run is the start of the next longer one (same seeds), so the
//               reference is the longest. Errors of the mean rates over [0, T]: the total eroded
//               mass rate and the rate of the reference's worst bin (largest rate), |r - r_ref| /
//               r_ref; beside them the batch-means standard error of the same run (its snapshot
//               intervals as batches, SE = sd / sqrt(K), relative), the error a user can compute
//               from one run without a reference, and the run's own worst-bin rate (which bin that
//               is may change) against the reference's. The notes give the total rate of the
//               second half of each run over that of the first: a trend (the start-up) that batch
//               means do not see, since they assume a stationary rate.
//
// Observed order: least-squares slope of log(error) against log(knob) over the three finest rows
// whose error is finite, above 1e-13 (round-off) and below 1 (no accuracy left); the local order
// between successive rows is in the tables.
//
// Usage: bench_accuracy integrator|collisions|fluid|beds|seed|erosion|all [--quick] [--out DIR] [--repeats R]
//                       [--case PATH] [--t-end S]
//   --out defaults to out/accuracy; `all` runs integrator, collisions, beds and fluid (not seed, erosion).
//   --quick: fewer points (studies 1-3 in a few minutes together); --repeats: timing repeats (3).
#include <hdf5.h>
#include <omp.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <numbers>
#include <optional>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <tuple>
#include <vector>

#include "kernels/drag/drag_law.hpp"
#include "kernels/drag/schiller_naumann.hpp"
#include "kernels/drag/stokes.hpp"
#include "kernels/integrate/explicit_euler.hpp"
#include "kernels/integrate/exponential.hpp"
#include "perf/bench_common.hpp"
#include "solver/fluid/fluid_solver.hpp"
#include "solver/io/case_file.hpp"
#include "solver/particles/kick.hpp"
#include "solver/scene.hpp"
#include "solver/stepper.hpp"

namespace {

using namespace sluice;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

constexpr double nan_v = std::numeric_limits<double>::quiet_NaN();

struct Options {
  bool quick = false;
  int repeats = 3;
  fs::path out = "out/accuracy";
  fs::path case_path;
  double seed_t_end = 1e-2;
  bool t_end_set = false;   ///< --t-end given
};

/// One row of a study's table.
struct Row {
  std::string scenario;   ///< sub-study (settling, gas, grid, ...)
  std::string method;     ///< the curve
  std::string knob;       ///< name of the resolution knob
  double value = 0;       ///< knob value
  std::string metric;     ///< what error
  double error = nan_v;
  double wall = 0, wall_min = 0, wall_max = 0;   ///< [s] median, min, max over repeats
  std::string note;
};

double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

/// Median, min and max of `repeats` calls of f(), each returning its own timed wall time [s].
struct Timed {
  double median = 0, min = 0, max = 0;
};
Timed time_runs(int repeats, const std::function<double()>& f) {
  std::vector<double> t;
  for (int r = 0; r < repeats; ++r) t.push_back(f());
  std::sort(t.begin(), t.end());
  return {t[t.size() / 2], t.front(), t.back()};
}

// ------------------------------------------------------------------------------------------------
// Output: CSV, text table, observed orders.

std::string fmt_g(double v, int prec = 3) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : "inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", prec, v);
  return buf;
}

/// Observed order: least-squares slope of log(error) vs log(knob) over the three finest usable rows
/// (finest = smallest knob, except N and max_outer, where more is finer); usable: finite error
/// with 1e-13 < error < 1 (above round-off, below "no accuracy left").
double observed_order(std::vector<const Row*> rows) {
  rows.erase(std::remove_if(rows.begin(), rows.end(),
                            [](const Row* r) {
                              return !std::isfinite(r->error) || r->error <= 1e-13 || r->error >= 1.0 || !(r->value > 0);
                            }),
             rows.end());
  const bool more_is_finer = !rows.empty() && (rows.front()->knob == "N" || rows.front()->knob == "max_outer");
  std::sort(rows.begin(), rows.end(),
            [&](const Row* a, const Row* b) { return more_is_finer ? a->value > b->value : a->value < b->value; });
  if (rows.size() > 3) rows.resize(3);
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  const double n = static_cast<double>(rows.size());
  for (const Row* r : rows) {
    const double x = std::log(r->value), y = std::log(r->error);
    sx += x; sy += y; sxx += x * x; sxy += x * y;
  }
  if (rows.size() < 2) return nan_v;
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

void write_study(const Options& opt, const std::string& study, const std::vector<Row>& rows,
                 const std::string& header_note) {
  fs::create_directories(opt.out);
  {
    std::ofstream csv(opt.out / (study + ".csv"));
    csv << "study,scenario,method,knob,value,metric,error,wall_s,wall_min_s,wall_max_s,note\n";
    for (const Row& r : rows)
      csv << study << ",\"" << r.scenario << "\",\"" << r.method << "\",\"" << r.knob << "\"," << fmt_g(r.value, 10)
          << ",\"" << r.metric << "\"," << fmt_g(r.error, 10) << ',' << fmt_g(r.wall, 6) << ',' << fmt_g(r.wall_min, 6) << ','
          << fmt_g(r.wall_max, 6) << ",\"" << r.note << "\"\n";
  }
  std::ostringstream txt;
  txt << "# Work-precision study: " << study << "\n" << header_note << "\n";
  // Group by (scenario, metric, method), keeping first-appearance order.
  struct Group {
    std::string scenario, metric, method;
    std::vector<const Row*> rows;
  };
  std::vector<Group> groups;
  for (const Row& r : rows) {
    auto it = std::find_if(groups.begin(), groups.end(), [&](const Group& g) {
      return g.scenario == r.scenario && g.metric == r.metric && g.method == r.method;
    });
    if (it == groups.end()) {
      groups.push_back({r.scenario, r.metric, r.method, {}});
      it = groups.end() - 1;
    }
    it->rows.push_back(&r);
  }
  std::string last;
  for (const Group& g : groups) {
    const std::string head = g.scenario + " / " + g.metric;
    if (head != last) {
      txt << "\n## " << head << "\n\n| method | " << g.rows.front()->knob
          << " | error | local order | wall s (median) | wall min-max | note |\n|---|---|---|---|---|---|---|\n";
      last = head;
    }
    const Row* prev = nullptr;
    for (const Row* r : g.rows) {
      double q = nan_v;
      if (prev && prev->error > 0 && r->error > 0 && prev->value != r->value)
        q = std::log(prev->error / r->error) / std::log(prev->value / r->value);
      txt << "| " << g.method << " | " << fmt_g(r->value, 4) << " | " << fmt_g(r->error) << " | "
          << (prev ? fmt_g(q, 3) : std::string("-")) << " | " << fmt_g(r->wall) << " | " << fmt_g(r->wall_min) << "-"
          << fmt_g(r->wall_max) << " | " << r->note << " |\n";
      prev = r;
    }
  }
  txt << "\n## Observed orders (least-squares slope of log error vs log knob over the 3 finest rows with 1e-13 < "
         "error < 1)\n\n"
         "| scenario | metric | method | knob | order |\n|---|---|---|---|---|\n";
  for (const Group& g : groups)
    txt << "| " << g.scenario << " | " << g.metric << " | " << g.method << " | " << g.rows.front()->knob << " | "
        << fmt_g(observed_order(g.rows), 3) << " |\n";
  std::ofstream(opt.out / (study + ".txt")) << txt.str();
  std::fputs(txt.str().c_str(), stdout);
  std::fflush(stdout);
}

// ------------------------------------------------------------------------------------------------
// Study 1: the particle integrator.

constexpr double rho_p = 2650.0, rho_f = 1000.0, mu_f = 1.005e-3, g_acc = 9.81;

struct ParticleCase {
  std::string name;
  double d;        ///< diameter [m]
  Vec3d u0;        ///< initial velocity [m/s]
  bool stokes;     ///< Stokes drag (analytic reference) or Schiller-Naumann (RK4 reference)
};

double tau_stokes(double d) { return rho_p * d * d / (18.0 * mu_f); }

/// Reference solution of m du/dt = m a - beta(|u|) u (still fluid), long double.
class Reference {
 public:
  Reference(const ParticleCase& c, Vec3d a) : c_(c), tau_(tau_stokes(c.d)) {
    for (int k = 0; k < 3; ++k) {
      u_[k] = c.u0[k];
      a_[k] = a[k];
    }
    if (c.stokes) {
      for (int k = 0; k < 3; ++k) vt_[k] = a_[k] * tau_;
    } else {
      // Terminal speed along a: |a| = beta(v)/m v, by bisection (beta/m grows with v).
      const long double amag = std::sqrt(a_[0] * a_[0] + a_[1] * a_[1] + a_[2] * a_[2]);
      long double lo = 0, hi = amag * tau_;   // the Stokes terminal speed bounds it from above
      for (int it = 0; it < 200; ++it) {
        const long double mid = 0.5L * (lo + hi);
        (beta_m(mid) * mid < amag ? lo : hi) = mid;
      }
      for (int k = 0; k < 3; ++k) vt_[k] = a_[k] / amag * 0.5L * (lo + hi);
    }
  }
  /// Velocity scale U of the errors [m/s].
  [[nodiscard]] double scale() const {
    long double s = 0;
    for (int k = 0; k < 3; ++k) s += (c_.u0[k] - vt_[k]) * (c_.u0[k] - vt_[k]);
    return static_cast<double>(c_.stokes ? std::sqrt(s) : std::sqrt(vt_[0] * vt_[0] + vt_[1] * vt_[1] + vt_[2] * vt_[2]));
  }
  [[nodiscard]] double tau() const { return tau_; }
  /// Advances to time t >= the current time; returns (u, x).
  void advance(long double t, Vec3d& u, Vec3d& x) {
    if (c_.stokes) {
      const long double e = std::exp(-t / tau_), em1 = -std::expm1(-t / tau_);
      for (int k = 0; k < 3; ++k) {
        u[k] = static_cast<double>(vt_[k] + (c_.u0[k] - vt_[k]) * e);
        x[k] = static_cast<double>(vt_[k] * t + (c_.u0[k] - vt_[k]) * tau_ * em1);
      }
      return;
    }
    const long double t_switch = 60.0L * tau_;   // beyond: terminal to far below double round-off
    const long double t_int = std::min(t, t_switch);
    while (t_ < t_int) {
      const long double h = std::min(static_cast<long double>(tau_) / 4000.0L, t_int - t_);
      rk4(h);
      t_ += h;
    }
    for (int k = 0; k < 3; ++k) {
      u[k] = static_cast<double>(t > t_switch ? vt_[k] : u_[k]);
      x[k] = static_cast<double>(x_[k] + (t > t_switch ? vt_[k] * (t - t_switch) : 0.0L));
    }
  }

 private:
  [[nodiscard]] long double beta_m(long double slip) const {
    const long double re = rho_f * c_.d * slip / mu_f;
    const long double m = rho_p * std::numbers::pi_v<long double> * c_.d * c_.d * c_.d / 6.0L;
    const long double stokes = 3.0L * std::numbers::pi_v<long double> * mu_f * c_.d;
    return (c_.stokes ? stokes : stokes * (1.0L + 0.15L * std::pow(re, 0.687L))) / m;
  }
  void rhs(const long double* u, long double* du) const {
    const long double s = std::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
    const long double b = beta_m(s);
    for (int k = 0; k < 3; ++k) du[k] = a_[k] - b * u[k];
  }
  void rk4(long double h) {
    long double k1[3], k2[3], k3[3], k4[3], w[3];
    rhs(u_, k1);
    for (int k = 0; k < 3; ++k) w[k] = u_[k] + 0.5L * h * k1[k];
    rhs(w, k2);
    for (int k = 0; k < 3; ++k) w[k] = u_[k] + 0.5L * h * k2[k];
    rhs(w, k3);
    for (int k = 0; k < 3; ++k) w[k] = u_[k] + h * k3[k];
    rhs(w, k4);
    // dx/dt = u: integrated with the same stages (the stage velocities are u_ and the w's).
    long double xv[3];
    for (int k = 0; k < 3; ++k) {
      const long double u1 = u_[k], u2 = u_[k] + 0.5L * h * k1[k], u3 = u_[k] + 0.5L * h * k2[k],
                        u4 = u_[k] + h * k3[k];
      xv[k] = h / 6.0L * (u1 + 2 * u2 + 2 * u3 + u4);
      u_[k] += h / 6.0L * (k1[k] + 2 * k2[k] + 2 * k3[k] + k4[k]);
      x_[k] += xv[k];
    }
  }

  ParticleCase c_;
  long double tau_;
  long double u_[3]{}, x_[3]{}, a_[3]{}, vt_[3]{};
  long double t_ = 0;
};

/// Runs one particle over `steps` kick-drift-kick steps of dt; with `ref`, returns the two errors.
template <class Drag, class Integ>
std::pair<double, double> run_particle(const ParticleCase& c, const Drag& drag, const Integ& integ, double dt,
                                       std::uint64_t steps, Reference* ref) {
  ParticleStore s{FieldSet{}};
  s.push_back(0, {0, 0, 0}, c.u0, c.d);
  FluidProps fluid;
  fluid.rho_f = rho_f;
  fluid.mu_f = mu_f;
  KickParams kp;
  kp.rho_p = rho_p;
  kp.accel = {0.0, -g_acc * (1.0 - rho_f / rho_p), 0.0};   // buoyant gravity in still water
  double eu = 0, ex = 0;
  for (std::uint64_t n = 1; n <= steps; ++n) {
    kick(s, drag, integ, fluid, kp, 0.5 * dt);
    for (int k = 0; k < 3; ++k) s.x[k][0] += s.u[k][0] * dt;
    kick(s, drag, integ, fluid, kp, 0.5 * dt);
    if (ref) {
      Vec3d u, x;
      ref->advance(static_cast<long double>(n) * dt, u, x);
      const double du = norm(s.velocity(0) - u), dx = norm(s.position(0) - x);
      // A diverged explicit update: count it as infinite error (NaN would hide in max()).
      eu = std::isfinite(du) ? std::max(eu, du) : std::numeric_limits<double>::infinity();
      ex = std::isfinite(dx) ? std::max(ex, dx) : std::numeric_limits<double>::infinity();
    }
  }
  if (ref) return {eu / ref->scale(), ex / (ref->scale() * ref->tau())};
  return {s.u[1][0], 0.0};   // keeps the timed loop observable
}

void study_integrator(const Options& opt) {
  omp_set_num_threads(1);
  const std::vector<ParticleCase> cases{{"settling", 4e-4, {0, 0, 0}, false}, {"relaxing", 1e-5, {0.1, 0, 0}, true}};
  std::vector<double> ratios;
  const int per_decade = opt.quick ? 2 : 4;
  for (int k = -2 * per_decade; k <= 4 * per_decade; ++k) ratios.push_back(std::pow(10.0, static_cast<double>(k) / per_decade));
  const double horizon = 1e3;   // T / tau_p (at least 10 steps)
  std::vector<Row> rows;
  const Vec3d a{0.0, -g_acc * (1.0 - rho_f / rho_p), 0.0};
  for (const ParticleCase& c : cases) {
    const double tau = tau_stokes(c.d);
    auto sweep = [&](const auto& drag, const auto& integ, const char* method) {
      for (double r : ratios) {
        const double dt = r * tau;
        const auto steps = std::max<std::uint64_t>(10, static_cast<std::uint64_t>(std::llround(horizon / r)));
        Reference ref(c, a);
        const auto [eu, ex] = run_particle(c, drag, integ, dt, steps, &ref);
        const Timed t = time_runs(opt.repeats, [&] {
          const auto t0 = Clock::now();
          volatile double sink = run_particle(c, drag, integ, dt, steps, nullptr).first;
          (void)sink;
          return seconds_since(t0);
        });
        const std::string note = std::isfinite(eu) && eu < 1.0 ? "" : "unstable or no accuracy (error >= 1)";
        rows.push_back({c.name, method, "dt/tau_p", r, "velocity", eu, t.median, t.min, t.max, note});
        rows.push_back({c.name, method, "dt/tau_p", r, "position", ex, t.median, t.min, t.max, note});
      }
    };
    if (c.stokes) {
      sweep(drag::Stokes{}, integrate::ExplicitEuler{}, "explicit_euler");
      sweep(drag::Stokes{}, integrate::Exponential{}, "exponential");
    } else {
      sweep(drag::SchillerNaumann{}, integrate::ExplicitEuler{}, "explicit_euler");
      sweep(drag::SchillerNaumann{}, integrate::Exponential{}, "exponential");
    }
  }
  // Keep the rows of one metric together in the table.
  std::stable_sort(rows.begin(), rows.end(), [](const Row& x, const Row& y) {
    return std::tie(x.scenario, x.metric) < std::tie(y.scenario, y.metric);
  });
  write_study(opt, "integrator", rows,
              "One particle, kick-drift-kick (solver kick sweep), horizon max(1e3 tau_p, 10 dt). settling: d = 0.4 mm sand, "
              "Schiller-Naumann, tau_p = " + fmt_g(tau_stokes(4e-4)) + " s, reference RK4 (long double). relaxing: "
              "d = 10 um, Stokes, u0 = 0.1 m/s horizontal, tau_p = " + fmt_g(tau_stokes(1e-5)) +
              " s, analytic reference. velocity error: max |u_n - u(t_n)| / U; position error: max |x_n - x(t_n)| / "
              "(U tau_p). Wall time: whole run, median of " + std::to_string(opt.repeats) + ", 1 thread.");
}

// ------------------------------------------------------------------------------------------------
// Study 2: collisions.

/// Kick-drift-kick of a collision scene without fluid, as solver/stepper.cpp's ParticleRun does,
/// from time t over `steps` steps of dt. Returns the collision count.
std::size_t advance_collisions(Scene& sc, double& t, double dt, std::uint64_t steps) {
  std::size_t coll = 0;
  for (std::uint64_t n = 0; n < steps; ++n) {
    kick(sc.particles, drag::NoDrag{}, integrate::Exponential{}, sc.fluid, sc.kick, 0.5 * dt);
    const DriftStats st = sc.collisions->drift(sc.particles, t, dt);
    coll += st.pp_collisions;
    kick(sc.particles, drag::NoDrag{}, integrate::Exponential{}, sc.fluid, sc.kick, 0.5 * dt);
    t += dt;
  }
  return coll;
}

/// Granular temperature per unit mass, T/m = <|u - <u>|^2> / 3 [m^2/s^2].
double temperature(const ParticleStore& s) {
  Vec3d mean{};
  for (std::size_t i = 0; i < s.size(); ++i) mean = mean + s.velocity(i);
  mean = mean * (1.0 / static_cast<double>(s.size()));
  double e = 0;
  for (std::size_t i = 0; i < s.size(); ++i) e += norm2(s.velocity(i) - mean);
  return e / (3.0 * static_cast<double>(s.size()));
}

struct GasSetup {
  double phi = 0.15, e = 0.9, d = 1e-3, sigma = 0.1;   // sigma: velocity std per component [m/s]
};

std::string gas_case(const GasSetup& g, std::size_t n, double dt, double t_end) {
  const double side = std::cbrt(static_cast<double>(n) * std::numbers::pi * g.d * g.d * g.d / (6.0 * g.phi));
  std::ostringstream s;
  s.precision(17);
  s << "format = 1\nname = \"haff_gas\"\n[run]\nt_end = " << t_end << "\ndt = " << dt << "\nseed = 7\n"
    << "[domain]\nlo = [0.0, 0.0, 0.0]\nhi = [" << side << ", " << side << ", " << side << "]\n"
    << "periodic = [true, true, true]\n[particles]\ndensity = 2650\n[particles.collisions]\ne = " << g.e
    << "\nmu = 0.0\n[[particles.init]]\nkind = \"random\"\ncount = " << n << "\ndiameter = " << g.d
    << "\nrandom_speed = 0.1\n";
  return s.str();
}

/// Haff's cooling time t0 = 6 / ((1 - e^2) omega0) with the Enskog collision frequency.
double haff_t0(const GasSetup& g, std::size_t n, double t0_over_m) {
  const double vol = static_cast<double>(n) * std::numbers::pi * g.d * g.d * g.d / (6.0 * g.phi);
  const double nd = static_cast<double>(n) / vol;
  const double g0 = (1.0 - 0.5 * g.phi) / std::pow(1.0 - g.phi, 3);
  const double omega0 = 4.0 * std::sqrt(std::numbers::pi) * nd * g.d * g.d * g0 * std::sqrt(t0_over_m);
  return 6.0 / ((1.0 - g.e * g.e) * omega0);
}

/// Replaces the velocities by a Maxwellian with zero total momentum and T/m = sigma^2 exactly.
void maxwellian(ParticleStore& s, double sigma, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> gauss(0.0, sigma);
  for (std::size_t i = 0; i < s.size(); ++i) s.set_velocity(i, {gauss(rng), gauss(rng), gauss(rng)});
  Vec3d mean{};
  for (std::size_t i = 0; i < s.size(); ++i) mean = mean + s.velocity(i);
  mean = mean * (1.0 / static_cast<double>(s.size()));
  for (std::size_t i = 0; i < s.size(); ++i) s.set_velocity(i, s.velocity(i) - mean);
  const double f = sigma / std::sqrt(temperature(s));
  for (std::size_t i = 0; i < s.size(); ++i) s.set_velocity(i, s.velocity(i) * f);
}

struct GasResult {
  double err_enskog = 0, err_fit = 0, t0 = 0, t0_fit = 0, wall = 0;
  std::size_t collisions = 0;
};

/// One gas run: 12 samples every t0/4; m steps per sample interval.
GasResult run_gas(const GasSetup& g, std::size_t n, int m) {
  const double t0 = haff_t0(g, n, g.sigma * g.sigma);
  const double interval = 0.25 * t0, dt = interval / m;
  const int samples = 12;
  Scene sc = build_scene(read_case_string(gas_case(g, n, dt, samples * interval), "haff_gas.toml"));
  maxwellian(sc.particles, g.sigma, 11);
  const double T0 = temperature(sc.particles);
  std::vector<double> ts{0.0}, Ts{T0};
  double t = 0;
  GasResult r;
  r.t0 = t0;
  const auto c0 = Clock::now();
  for (int k = 1; k <= samples; ++k) {
    r.collisions += advance_collisions(sc, t, dt, static_cast<std::uint64_t>(m));
    ts.push_back(k * interval);
    Ts.push_back(temperature(sc.particles));
  }
  r.wall = seconds_since(c0);
  // Fit: T^{-1/2} = T0^{-1/2} (1 + t / t0) is linear in t; least squares through the samples.
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  for (std::size_t k = 0; k < ts.size(); ++k) {
    const double y = 1.0 / std::sqrt(Ts[k]);
    sx += ts[k]; sy += y; sxx += ts[k] * ts[k]; sxy += ts[k] * y;
  }
  const double nn = static_cast<double>(ts.size());
  const double slope = (nn * sxy - sx * sy) / (nn * sxx - sx * sx), icpt = (sy - slope * sx) / nn;
  r.t0_fit = icpt / slope;
  for (std::size_t k = 1; k < ts.size(); ++k) {
    const double haff = T0 / std::pow(1.0 + ts[k] / t0, 2), fit = T0 / std::pow(1.0 + ts[k] / r.t0_fit, 2);
    r.err_enskog = std::max(r.err_enskog, std::abs(Ts[k] / haff - 1.0));
    r.err_fit = std::max(r.err_fit, std::abs(Ts[k] / fit - 1.0));
  }
  return r;
}

/// Mean heights of the bed at the sample times, and the wall time of the run.
struct BedResult {
  std::vector<double> mean_y;
  double wall = 0;
  std::size_t collisions = 0;
};

BedResult run_bed(const CaseParams& base, double dt, int steps_per_sample, int samples, bool perturb) {
  CaseParams p = base;
  p.run.dt = dt;
  p.run.t_end = dt * steps_per_sample * samples;
  Scene sc = build_scene(p);
  if (perturb) sc.particles.x[0][0] += 1e-9;   // 1e-6 d: the chaotic-divergence floor
  BedResult r;
  double t = 0;
  const auto c0 = Clock::now();
  for (int k = 1; k <= samples; ++k) {
    r.collisions += advance_collisions(sc, t, dt, static_cast<std::uint64_t>(steps_per_sample));
    double y = 0;
    for (std::size_t i = 0; i < sc.particles.size(); ++i) y += sc.particles.x[1][i];
    r.mean_y.push_back(y / static_cast<double>(sc.particles.size()));
  }
  r.wall = seconds_since(c0);
  return r;
}

fs::path source_dir() {
  if (const char* src = std::getenv("SLUICE_SOURCE_DIR")) return src;
  // __FILE__ is this source's path as the build saw it: perf/ is one level below the root.
  return fs::path(__FILE__).parent_path().parent_path();
}

void study_collisions(const Options& opt) {
  omp_set_num_threads(1);
  std::vector<Row> rows;
  const GasSetup g;
  const std::size_t n_gas = 2000;
  std::vector<int> ms = opt.quick ? std::vector<int>{1, 4, 16, 64} : std::vector<int>{1, 2, 4, 8, 16, 32, 64, 128};
  std::string fit_note;
  for (int m : ms) {
    GasResult res;
    const Timed t = time_runs(opt.repeats, [&] {
      res = run_gas(g, n_gas, m);
      return res.wall;
    });
    const double dt_over_t0 = 0.25 / m;
    const std::string note = "t0 Enskog " + fmt_g(res.t0, 4) + " s, fitted " + fmt_g(res.t0_fit, 4) + " s; " +
                             std::to_string(res.collisions) + " collisions";
    rows.push_back({"gas_N2000", "haff_enskog_t0", "dt/t0", dt_over_t0, "max abs(T/T_haff - 1)", res.err_enskog, t.median,
                    t.min, t.max, note});
    rows.push_back({"gas_N2000", "haff_fitted_t0", "dt/t0", dt_over_t0, "max abs(T/T_haff - 1)", res.err_fit, t.median,
                    t.min, t.max, note});
  }
  // Statistics: the particle count at dt = t0/16.
  std::vector<std::size_t> ns = opt.quick ? std::vector<std::size_t>{250, 1000, 4000}
                                          : std::vector<std::size_t>{250, 500, 1000, 2000, 4000, 8000};
  for (std::size_t n : ns) {
    GasResult res;
    const Timed t = time_runs(opt.repeats, [&] {
      res = run_gas(g, n, 4);
      return res.wall;
    });
    const std::string note = "t0 Enskog " + fmt_g(res.t0, 4) + " s, fitted " + fmt_g(res.t0_fit, 4) + " s";
    rows.push_back({"gas_N_sweep", "haff_enskog_t0", "N", static_cast<double>(n), "max abs(T/T_haff - 1)",
                    res.err_enskog, t.median, t.min, t.max, note});
    rows.push_back({"gas_N_sweep", "haff_fitted_t0", "N", static_cast<double>(n), "max abs(T/T_haff - 1)", res.err_fit,
                    t.median, t.min, t.max, note});
  }
  // Settling bed against its finest run.
  const CaseParams bed = read_case_file(source_dir() / "cases/settling_bed/case.toml");
  const int samples = 10;
  const double interval = 0.024;   // s; every dt below divides it
  const std::vector<int> per = opt.quick ? std::vector<int>{192, 48, 12, 3} : std::vector<int>{192, 96, 48, 24, 12, 6, 3};
  const BedResult ref = run_bed(bed, interval / per.front(), per.front(), samples, false);
  const BedResult twin = run_bed(bed, interval / per.front(), per.front(), samples, true);
  const double dmean = 1e-3;   // the case's mean diameter [m]
  auto bed_error = [&](const BedResult& r) {
    double e = 0;
    for (int k = 0; k < samples; ++k) e = std::max(e, std::abs(r.mean_y[k] - ref.mean_y[k]) / dmean);
    return e;
  };
  const double floor_err = bed_error(twin);
  for (std::size_t j = 1; j < per.size(); ++j) {
    BedResult res;
    const double dt = interval / per[j];
    const Timed t = time_runs(opt.repeats, [&] {
      res = run_bed(bed, dt, per[j], samples, false);
      return res.wall;
    });
    rows.push_back({"settling_bed", "kdk_event_driven", "dt_s", dt, "max abs(<y> - <y>_ref) / d", bed_error(res), t.median,
                    t.min, t.max, std::to_string(res.collisions) + " collisions"});
  }
  rows.push_back({"settling_bed", "chaos_floor", "dt_s", interval / per.front(), "max abs(<y> - <y>_ref) / d", floor_err,
                  ref.wall, ref.wall, ref.wall, "finest run, one particle moved by 1e-9 m (1e-6 d)"});
  write_study(opt, "collisions", rows,
              "(a) periodic granular gas, d = 1 mm, e = 0.9, mu = 0, phi = 0.15, Maxwellian start (T/m = 0.01 m^2/s^2), "
              "12 samples in [0, 3 t0]; Haff t0 from the Enskog collision frequency with Carnahan-Starling g0 "
              "(computed) or fitted to the samples. (b) cases/settling_bed to t = 0.24 s, mean height every 0.024 s "
              "against the finest run (dt = " + fmt_g(interval / per.front()) + " s). Wall: median of " +
                  std::to_string(opt.repeats) + ", 1 thread.");
}

// ------------------------------------------------------------------------------------------------
// Study 2b: enduring contacts in a bed at rest.

/// The settled bed after `t_end`: mean height, the walls' vertical contact force (normal and
/// friction; side walls carry part of the weight by friction) over the last `window` against the
/// weight, the fastest grain after the last drift, and the wall time.
struct RestingBed {
  double mean_y = 0, support_over_weight = 0, v_max = 0, wall = 0, sweeps = 0;
  std::size_t impacts = 0;
};

RestingBed run_resting_bed(CaseParams p, double contact_speed, int iterations, double t_end, double window,
                           bool perturb = false) {
  p.particles.collisions->contact_speed = contact_speed;
  p.particles.collisions->contact_iterations = iterations;
  p.run.t_end = t_end;
  Scene sc = build_scene(p);
  if (perturb) sc.particles.x[0][0] += 1e-9;   // 1e-6 d: the chaotic-divergence floor
  const double dt = p.run.dt;
  const auto steps = static_cast<std::uint64_t>(std::llround(t_end / dt));
  const auto last = static_cast<std::uint64_t>(std::llround(window / dt));
  CollisionEngine& e = *sc.collisions;
  double weight = 0;
  for (std::size_t i = 0; i < sc.particles.size(); ++i)
    weight += p.particles.density * std::numbers::pi / 6.0 * std::pow(sc.particles.d[i], 3) * 9.81;
  RestingBed r;
  double t = 0, impulse = 0;
  std::size_t sweeps = 0;
  const auto c0 = Clock::now();
  for (std::uint64_t n = 0; n < steps; ++n) {
    kick(sc.particles, drag::NoDrag{}, integrate::Exponential{}, sc.fluid, sc.kick, 0.5 * dt);
    const DriftStats st = e.drift(sc.particles, t, dt);
    if (n + 1 == steps)   // between the half kicks: a grain at rest has no velocity here
      for (std::size_t i = 0; i < sc.particles.size(); ++i) r.v_max = std::max(r.v_max, norm(sc.particles.velocity(i)));
    kick(sc.particles, drag::NoDrag{}, integrate::Exponential{}, sc.fluid, sc.kick, 0.5 * dt);
    t += dt;
    if (n + last >= steps) {
      r.impacts += st.pp_collisions + st.wall_collisions;
      sweeps += st.contact_sweeps;
      for (std::size_t w = 0; w < e.wall_impulse().size(); ++w)
        impulse += e.wall_impulse()[w] * e.planes()[w].normal.y + e.wall_friction_impulse()[w].y;
    }
  }
  r.wall = seconds_since(c0);
  for (std::size_t i = 0; i < sc.particles.size(); ++i) r.mean_y += sc.particles.x[1][i];
  r.mean_y /= static_cast<double>(sc.particles.size());
  r.support_over_weight = impulse / (static_cast<double>(last) * dt) / weight;
  r.sweeps = static_cast<double>(sweeps) / static_cast<double>(last);
  return r;
}

void study_beds(const Options& opt) {
  omp_set_num_threads(1);
  std::vector<Row> rows;
  const CaseParams bed = read_case_file(source_dir() / "cases/settling_bed/case.toml");
  const double t_end = opt.quick ? 0.4 : 0.6, window = 0.1, dmean = 1e-3;
  // Reference bed height: the event engine alone (every contact an exact TC-regulated impact).
  RestingBed ref;
  const Timed tref = time_runs(opt.repeats, [&] {
    ref = run_resting_bed(bed, 0.0, 1000, t_end, window);
    return ref.wall;
  });
  const auto add = [&](const std::string& method, const std::string& knob, double value, const RestingBed& r,
                       const Timed& t) {
    const std::string note = fmt_g(r.sweeps) + " sweeps/step, " + std::to_string(r.impacts) +
                             " impacts in the last window, v_max " + fmt_g(r.v_max) + " m/s";
    rows.push_back({method, method, knob, value, "abs(<y> - <y>_event) / d", std::abs(r.mean_y - ref.mean_y) / dmean,
                    t.median, t.min, t.max, note});
    rows.push_back({method, method, knob, value, "abs(F_walls,y / W - 1)", std::abs(r.support_over_weight - 1.0),
                    t.median, t.min, t.max, note});
  };
  const std::vector<double> speeds = opt.quick ? std::vector<double>{0.02, 0.1} : std::vector<double>{0.01, 0.02, 0.05, 0.1, 0.2};
  for (double vc : speeds) {
    RestingBed r;
    const Timed t = time_runs(opt.repeats, [&] {
      r = run_resting_bed(bed, vc, 1000, t_end, window);
      return r.wall;
    });
    add("contact_speed_sweeps1000", "contact_speed_m_s", vc, r, t);
  }
  const std::vector<int> caps = opt.quick ? std::vector<int>{10, 100} : std::vector<int>{5, 10, 20, 40, 100, 1000};
  for (int cap : caps) {
    RestingBed r;
    const Timed t = time_runs(opt.repeats, [&] {
      r = run_resting_bed(bed, 0.05, cap, t_end, window);
      return r.wall;
    });
    add("sweep_cap_vc0.05", "contact_iterations", cap, r, t);
  }
  RestingBed twin;
  const Timed ttwin = time_runs(1, [&] {
    twin = run_resting_bed(bed, 0.0, 1000, t_end, window, true);
    return twin.wall;
  });
  rows.push_back({"event_engine_twin", "event_engine_twin", "contact_speed_m_s", 0.0, "abs(<y> - <y>_event) / d",
                  std::abs(twin.mean_y - ref.mean_y) / dmean, ttwin.median, ttwin.min, ttwin.max,
                  "the reference with one grain moved by 1e-9 m: the chaotic-divergence floor"});
  write_study(opt, "beds", rows,
              "cases/settling_bed (400 spheres of 0.9-1.1 mm, e = 0.5, mu = 0.4, TC 1e-5 s, dt 1 ms) poured and left "
              "to rest until t = " + fmt_g(t_end) + " s. Errors: the final mean height against the event engine "
              "alone (no enduring contacts; its run took " + fmt_g(tref.median) + " s, <y> = " +
                  fmt_g(ref.mean_y * 1e3, 5) + " mm), in mean diameters; the walls' vertical network contact force (normal and friction) over the "
              "last " + fmt_g(window) + " s against the bed's weight (1 at rest; impacts not counted). Wall: median of " +
                  std::to_string(opt.repeats) + ", 1 thread.");
}

// ------------------------------------------------------------------------------------------------
// Study 3: the fluid (decaying Taylor-Green vortices).

struct TgSetup {
  int n = 32;
  double nu = 0.01, t_end = 1.0, dt = 0.01, outer_tol = 1e-6;
  int max_outer = 20;
  fluid::ConvectionScheme scheme = fluid::ConvectionScheme::quick;
  fluid::TimeScheme time = fluid::TimeScheme::bdf2;
};

struct TgResult {
  double error = 0, wall = 0;
  int outer = 0;
  std::vector<double> u;   ///< final u_x, u_y (concatenated) for run-to-run comparisons
};

TgResult run_tg(const TgSetup& s) {
  using namespace sluice::fluid;
  const double two_pi = 2.0 * std::numbers::pi;
  FluidParams p;
  p.dim = 2;
  for (int d = 0; d < 2; ++d) {
    p.axes[d] = AxisParams{s.n, 0.0, two_pi};
    p.boundary[2 * d].kind = BoundaryKind::periodic;
    p.boundary[2 * d + 1].kind = BoundaryKind::periodic;
  }
  p.axes[2] = AxisParams{1, 0.0, 1.0};
  p.boundary[4].kind = p.boundary[5].kind = BoundaryKind::wall;
  p.rho = 1.0;
  p.mu = s.nu;
  p.convection = s.scheme;
  p.time_scheme = s.time;
  p.dt = s.dt;
  p.max_outer = s.max_outer;
  p.outer_tol = s.outer_tol;
  // Linear solves well below every outer tolerance swept, so that outer_tol is what is measured.
  p.momentum_solver.tol = 1e-12;
  p.momentum_solver.max_iter = 1000;
  p.pressure_solver.tol = 1e-12;
  FluidSolver fsol(p);
  const Grid& g = fsol.grid();
  FluidFields& f = fsol.fields();
  for (int c = 0; c < g.cells(); ++c) {
    const Vec3d x = g.centre(c);
    f.u[0][c] = std::sin(x.x) * std::cos(x.y);
    f.u[1][c] = -std::cos(x.x) * std::sin(x.y);
    f.p[c] = 0.25 * (std::cos(2 * x.x) + std::cos(2 * x.y));
  }
  fsol.initialise_fluxes();
  const int steps = static_cast<int>(std::lround(s.t_end / s.dt));
  TgResult r;
  const auto c0 = Clock::now();
  for (int k = 0; k < steps; ++k) r.outer += fsol.step().outer_iterations;
  r.wall = seconds_since(c0);
  const double F = std::exp(-2.0 * s.nu * steps * s.dt);
  double e2 = 0, r2 = 0;
  for (int c = 0; c < g.cells(); ++c) {
    const Vec3d x = g.centre(c);
    const double ex[2] = {std::sin(x.x) * std::cos(x.y) * F, -std::cos(x.x) * std::sin(x.y) * F};
    for (int i = 0; i < 2; ++i) {
      e2 += (f.u[i][c] - ex[i]) * (f.u[i][c] - ex[i]);
      r2 += ex[i] * ex[i];
    }
  }
  r.error = std::sqrt(e2 / r2);
  r.u = f.u[0];
  r.u.insert(r.u.end(), f.u[1].begin(), f.u[1].end());
  return r;
}

double rel_diff(const std::vector<double>& a, const std::vector<double>& b) {
  double e2 = 0, r2 = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    e2 += (a[i] - b[i]) * (a[i] - b[i]);
    r2 += b[i] * b[i];
  }
  return std::sqrt(e2 / r2);
}

const char* scheme_name(fluid::ConvectionScheme s) {
  switch (s) {
    case fluid::ConvectionScheme::upwind: return "upwind";
    case fluid::ConvectionScheme::central: return "central";
    default: return "quick";
  }
}

void study_fluid(const Options& opt) {
  omp_set_num_threads(1);
  std::vector<Row> rows;
  auto timed = [&](const TgSetup& s, TgResult& res) {
    return time_runs(opt.repeats, [&] {
      res = run_tg(s);
      return res.wall;
    });
  };
  // (a) grid.
  const std::vector<int> ns = opt.quick ? std::vector<int>{16, 32, 64} : std::vector<int>{16, 32, 64, 128};
  for (auto scheme : {fluid::ConvectionScheme::central, fluid::ConvectionScheme::quick, fluid::ConvectionScheme::upwind}) {
    for (int n : ns) {
      TgSetup s;
      s.n = n;
      s.scheme = scheme;
      TgResult res;
      const Timed t = timed(s, res);
      rows.push_back({"grid", scheme_name(scheme), "h", 2 * std::numbers::pi / n, "rms velocity error vs exact",
                      res.error, t.median, t.min, t.max, std::to_string(n) + "^2, " + std::to_string(res.outer) + " outer its"});
    }
  }
  // (b) time step.
  const int n_dt = opt.quick ? 32 : 64;
  const std::vector<double> dts = opt.quick ? std::vector<double>{0.5, 0.25, 0.125, 0.0625}
                                            : std::vector<double>{1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125};
  for (auto ts : {fluid::TimeScheme::euler, fluid::TimeScheme::bdf2}) {
    const char* name = ts == fluid::TimeScheme::euler ? "implicit_euler" : "bdf2";
    TgSetup fine;
    fine.n = n_dt;
    fine.nu = 0.25;
    fine.t_end = 2.0;
    fine.scheme = fluid::ConvectionScheme::central;
    fine.time = ts;
    fine.dt = dts.back() / 4;
    const TgResult ref = run_tg(fine);
    for (double dt : dts) {
      TgSetup s = fine;
      s.dt = dt;
      TgResult res;
      const Timed t = timed(s, res);
      const std::string note = std::to_string(res.outer) + " outer its";
      rows.push_back({"timestep", name, "dt", dt, "rms velocity error vs exact", res.error, t.median, t.min, t.max, note});
      rows.push_back({"timestep", name, "dt", dt, "rms velocity difference vs dt/4-finer run", rel_diff(res.u, ref.u),
                      t.median, t.min, t.max, note + "; reference dt = " + fmt_g(fine.dt)});
    }
  }
  // (c) SIMPLEC outer tolerance.
  {
    TgSetup base;
    base.n = opt.quick ? 32 : 64;
    base.scheme = fluid::ConvectionScheme::quick;
    base.max_outer = 200;
    TgSetup tight = base;
    tight.outer_tol = 1e-10;
    const TgResult ref = run_tg(tight);
    const std::string tol_method = "simplec_quick_" + std::to_string(base.n);
    const std::vector<double> tols = opt.quick ? std::vector<double>{1e-2, 1e-4, 1e-5, 1e-6, 1e-8}
                                               : std::vector<double>{1e-1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8};
    for (double tol : tols) {
      TgSetup s = base;
      s.outer_tol = tol;
      TgResult res;
      const Timed t = timed(s, res);
      const std::string note = std::to_string(res.outer) + " outer its in " + std::to_string(std::lround(s.t_end / s.dt)) + " steps";
      rows.push_back({"outer_tol", tol_method, "outer_tol", tol, "rms velocity error vs exact", res.error,
                      t.median, t.min, t.max, note});
      rows.push_back({"outer_tol", tol_method, "outer_tol", tol, "rms velocity difference vs outer_tol 1e-10",
                      rel_diff(res.u, ref.u), t.median, t.min, t.max, note + "; reference " + std::to_string(ref.outer) + " outer its"});
    }
  }
  std::stable_sort(rows.begin(), rows.end(), [](const Row& x, const Row& y) {
    return std::tie(x.scenario, x.metric) < std::tie(y.scenario, y.metric);
  });
  write_study(opt, "fluid", rows,
              "Decaying Taylor-Green vortices, 2D periodic [0, 2 pi]^2, rho = 1. grid: nu = 0.01, t_end = 1, dt = 0.01, "
              "BDF2. timestep: nu = 0.25, t_end = 2, central, " + std::to_string(n_dt) + "^2. outer_tol: grid case, QUICK, "
              "max_outer 200, " + std::to_string(opt.quick ? 32 : 64) + "^2. "
              "Linear solves to 1e-12. Wall: time stepping only, median of " + std::to_string(opt.repeats) + ", 1 thread.");
}

// ------------------------------------------------------------------------------------------------
// Study 4: the seed scene, shortened.

struct SeedResult {
  std::vector<double> profile;   ///< mean u_x per y bin [m/s]
  std::optional<double> reattach;
  double wall = 0, outer_per_step = 0;
};

SeedResult run_seed(const CaseParams& p) {
  Scene sc = build_scene(p);
  const RunSummary sum = run_scene(sc, RunOptions{});
  SeedResult r;
  r.wall = sum.wall_total;
  if (sum.fluid) r.outer_per_step = static_cast<double>(sum.fluid->outer_iterations) / static_cast<double>(std::max<std::uint64_t>(1, sum.steps));
  if (sum.coupling) r.reattach = sum.coupling->reattachment_length;
  const int bins = 10;
  const double lo = p.domain.lo.y, hi = p.domain.hi.y;
  std::vector<double> su(bins, 0.0), cnt(bins, 0.0);
  for (std::size_t i = 0; i < sc.particles.size(); ++i) {
    const int b = std::clamp(static_cast<int>((sc.particles.x[1][i] - lo) / (hi - lo) * bins), 0, bins - 1);
    su[b] += sc.particles.u[0][i];
    cnt[b] += 1.0;
  }
  for (int b = 0; b < bins; ++b) r.profile.push_back(cnt[b] > 0 ? su[b] / cnt[b] : 0.0);
  return r;
}

void study_seed(const Options& opt) {
  omp_set_num_threads(1);
  const fs::path path = opt.case_path.empty() ? source_dir() / "cases/sudden_expansion/case.toml" : opt.case_path;
  CaseParams base = read_case_file(path);
  base.run.t_end = opt.seed_t_end;
  base.run.output_interval = 0.0;
  base.trajectories = TrajectoryParams{};
  base.collision_statistics = false;
  struct Variant {
    std::string method, knob;
    double value;
    std::function<void(CaseParams&)> edit;
  };
  auto grid = [](int nx, int ny) {
    return [nx, ny](CaseParams& p) {
      p.fluid->solver->axes[0].n = nx;
      p.fluid->solver->axes[1].n = ny;
    };
  };
  auto step = [](double dt) {
    return [dt](CaseParams& p) {
      p.run.dt = dt;
      p.fluid->solver->dt = dt;
    };
  };
  auto simplec = [](int max_outer, double tol) {
    return [max_outer, tol](CaseParams& p) {
      fluid::FluidParams& f = *p.fluid->solver;
      f.algorithm = fluid::Algorithm::simplec;
      f.max_outer = max_outer;
      f.outer_tol = tol;
      f.correctors = 1;
      f.relax_u = 0.7;
      f.relax_turb = 0.7;
    };
  };
  auto piso = [](int outer, int correctors) {
    return [outer, correctors](CaseParams& p) {
      fluid::FluidParams& f = *p.fluid->solver;
      f.algorithm = fluid::Algorithm::piso;
      f.max_outer = outer;
      f.outer_tol = 1e-12;   // outer corrections: always the given count
      f.correctors = correctors;
    };
  };
  auto piso_lag = [piso](double tol) {
    return [piso, tol](CaseParams& p) {
      piso(1, 2)(p);
      p.fluid->solver->pressure_matrix_tolerance = tol;
    };
  };
  std::vector<Variant> vs{{"piso_outer1", "correctors", 2, piso(1, 2)},  {"piso_outer1", "correctors", 3, piso(1, 3)},
                          {"piso_lagged_operator", "pressure_matrix_tolerance", 0.03, piso_lag(0.03)},
                          {"piso_lagged_operator", "pressure_matrix_tolerance", 0.1, piso_lag(0.1)},
                          {"piso_lagged_operator", "pressure_matrix_tolerance", 0.3, piso_lag(0.3)},
                          {"piso_outer2", "correctors", 2, piso(2, 2)},  {"simplec", "max_outer", 40, simplec(40, 1e-5)},
                          {"simplec", "max_outer", 20, simplec(20, 1e-5)}, {"simplec", "max_outer", 10, simplec(10, 1e-5)},
                          {"simplec", "max_outer", 5, simplec(5, 1e-5)},   {"simplec", "max_outer", 2, simplec(2, 1e-5)},
                          {"grid", "h_y_mm", 30.0 / 24, grid(150, 24)},    {"grid", "h_y_mm", 2.5, grid(100, 12)},
                          {"grid", "h_y_mm", 5.0, grid(50, 6)},            {"timestep", "dt_s", 2e-4, step(2e-4)},
                          {"timestep", "dt_s", 5e-4, step(5e-4)},          {"timestep", "dt_s", 1e-3, step(1e-3)}};
  const int reps = opt.repeats;
  SeedResult ref;
  CaseParams ref_case = base;
  simplec(60, 1e-6)(ref_case);
  const Timed tref = time_runs(reps, [&] {
    ref = run_seed(ref_case);
    return ref.wall;
  });
  std::printf("# seed reference: %.1f s, %.1f outer its/step, reattachment %s m\n", tref.median, ref.outer_per_step,
              ref.reattach ? fmt_g(*ref.reattach).c_str() : "none");
  std::fflush(stdout);
  std::vector<Row> rows;
  auto profile_error = [&](const SeedResult& r) {
    double e2 = 0, r2 = 0;
    for (std::size_t b = 0; b < r.profile.size(); ++b) {
      e2 += (r.profile[b] - ref.profile[b]) * (r.profile[b] - ref.profile[b]);
      r2 += ref.profile[b] * ref.profile[b];
    }
    return std::sqrt(e2 / r2);
  };
  auto add = [&](const std::string& method, const std::string& knob, double value, const SeedResult& r, const Timed& t,
                 const std::string& extra) {
    const std::string note = fmt_g(r.outer_per_step) + " outer its/step; L_r = " +
                             (r.reattach ? fmt_g(*r.reattach * 1e3) + " mm" : std::string("none")) + extra;
    rows.push_back({method, method, knob, value, "particle u_x(y) profile, rms rel.", profile_error(r), t.median, t.min,
                    t.max, note});
    double el = nan_v;
    if (r.reattach && ref.reattach) el = std::abs(*r.reattach - *ref.reattach) / *ref.reattach;
    rows.push_back({method, method, knob, value, "reattachment length, rel.", el, t.median, t.min, t.max, note});
  };
  add("reference", "-", 0, ref, tref, " (SIMPLEC to 1e-6)");
  for (const Variant& v : vs) {
    CaseParams p = base;
    v.edit(p);
    SeedResult res;
    const Timed t = time_runs(reps, [&] {
      res = run_seed(p);
      return res.wall;
    });
    add(v.method, v.knob, v.value, res, t, "");
    std::printf("# %s %s = %g: %.1f s\n", v.method.c_str(), v.knob.c_str(), v.value, t.median);
    std::fflush(stdout);
  }
  write_study(opt, "seed", rows,
              "cases/sudden_expansion SHORTENED to t_end = " + fmt_g(opt.seed_t_end) +
                  " s; reference = the case's grid and dt (200 x 30, 1e-4 s) with SIMPLEC to outer_tol 1e-6 (max_outer 60) at "
                  "that t_end; grid and timestep rows use the case's PISO. "
                  "Profile: mean particle u_x in 10 bins of y. Wall: whole run, median of " + std::to_string(reps) +
                  ", 1 thread.");
}


// ------------------------------------------------------------------------------------------------
// Study 6: the wear map's statistical error against the simulated time.

/// What a run's wear.h5 says: per snapshot interval, the total eroded mass and that of every bin.
struct WearRun {
  std::vector<double> edges;                 ///< interval edges [s]
  std::vector<double> total;                 ///< eroded mass per interval, all walls [kg]
  std::vector<std::vector<double>> bins;     ///< [bin][interval] eroded mass per area [kg/m^2]
  double wall = 0;
};

std::vector<double> read_f64(hid_t f, const std::string& path) {
  const hid_t d = H5Dopen2(f, path.c_str(), H5P_DEFAULT);
  if (d < 0) throw std::runtime_error("wear.h5 lacks " + path);
  const hid_t sp = H5Dget_space(d);
  const auto n = static_cast<std::size_t>(H5Sget_simple_extent_npoints(sp));
  std::vector<double> v(n);
  H5Dread(d, H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data());
  H5Sclose(sp);
  H5Dclose(d);
  return v;
}

WearRun run_wear(const CaseParams& p, const fs::path& dir) {
  fs::remove_all(dir);
  Scene sc = build_scene(p);
  RunOptions o;
  o.output_dir = dir;
  const RunSummary sum = run_scene(sc, o);
  WearRun r;
  r.wall = sum.wall_total;
  const hid_t f = H5Fopen((dir / "wear.h5").string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) throw std::runtime_error("no wear.h5 in " + dir.string());
  r.edges = read_f64(f, "/interval_edges");
  const std::size_t nk = r.edges.size() - 1;
  r.total.assign(nk, 0.0);
  for (const char* w : {"x_lo", "x_hi", "y_lo", "y_hi", "z_lo", "z_hi"}) {
    if (H5Lexists(f, w, H5P_DEFAULT) <= 0) continue;
    const std::vector<double> m = read_f64(f, std::string("/") + w + "/interval_eroded_mass");
    const std::vector<double> a = read_f64(f, std::string("/") + w + "/area");
    const std::size_t nb = a.size();
    for (std::size_t b = 0; b < nb; ++b) {
      std::vector<double> per(nk);
      for (std::size_t k = 0; k < nk; ++k) {
        per[k] = m[b + nb * k] / a[b];
        r.total[k] += m[b + nb * k];
      }
      r.bins.push_back(std::move(per));
    }
  }
  H5Fclose(f);
  fs::remove_all(dir);   // the snapshots: tens of MB per run
  return r;
}

/// Mean rate over the first k intervals of x (a mass per interval) and its batch-means standard
/// error: the intervals' rates x_i / len_i as K independent batches, SE = sd / sqrt(K) (weighted
/// by length: all intervals are equally long here but the last, which may be shorter).
struct RateEstimate {
  double mean = 0, se = 0;
};
RateEstimate batch_rate(const std::vector<double>& x, const std::vector<double>& edges, std::size_t k) {
  double mass = 0, len = 0;
  for (std::size_t i = 0; i < k; ++i) {
    mass += x[i];
    len += edges[i + 1] - edges[i];
  }
  RateEstimate e;
  e.mean = mass / len;
  if (k < 2) return {e.mean, nan_v};
  double ss = 0;
  for (std::size_t i = 0; i < k; ++i) {
    const double li = edges[i + 1] - edges[i], d = x[i] / li - e.mean;
    ss += li * d * d;
  }
  const double var = ss / len * static_cast<double>(k) / static_cast<double>(k - 1);
  e.se = std::sqrt(var / static_cast<double>(k));
  return e;
}

void study_erosion(const Options& opt) {
  omp_set_num_threads(1);
  const fs::path path =
      opt.case_path.empty() ? source_dir() / "cases/sudden_expansion_erosion/case.toml" : opt.case_path;
  CaseParams base = read_case_file(path);
  // The reference: --t-end, else the case's t_end, with 64 snapshot intervals over it (batches),
  // rounded to a multiple of 64 steps, so that every run and every interval is whole steps.
  const int n_int = 64;
  const double asked = opt.t_end_set ? opt.seed_t_end : base.run.t_end;
  const double t_ref = base.run.dt * n_int * std::max(1.0, std::round(asked / (base.run.dt * n_int)));
  base.run.output_interval = t_ref / n_int;
  base.trajectories = TrajectoryParams{};
  base.collision_statistics = true;   // the wear map is made from the logged impacts
  const std::vector<int> fractions = opt.quick ? std::vector<int>{8, 4, 2, 1} : std::vector<int>{16, 8, 4, 2, 1};
  std::vector<WearRun> runs;
  std::vector<Timed> times;
  for (int q : fractions) {
    CaseParams p = base;
    p.run.t_end = t_ref / q;
    WearRun r;
    const Timed t = time_runs(opt.repeats, [&] {
      r = run_wear(p, opt.out / "erosion_run");
      return r.wall;
    });
    std::printf("# erosion: t_end = %g s: %.1f s, %zu intervals\n", p.run.t_end, t.median, r.total.size());
    std::fflush(stdout);
    runs.push_back(std::move(r));
    times.push_back(t);
  }
  const WearRun& ref = runs.back();
  const std::size_t k_ref = ref.total.size();
  const RateEstimate ref_total = batch_rate(ref.total, ref.edges, k_ref);
  // The reference's worst bin: the largest mean rate (one wall density: the thickness rate's order).
  std::size_t worst = 0;
  double worst_rate = -1;
  for (std::size_t b = 0; b < ref.bins.size(); ++b) {
    const double r = batch_rate(ref.bins[b], ref.edges, k_ref).mean;
    if (r > worst_rate) {
      worst_rate = r;
      worst = b;
    }
  }
  const RateEstimate ref_worst = batch_rate(ref.bins[worst], ref.edges, k_ref);
  std::vector<Row> rows;
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const WearRun& r = runs[i];
    const std::size_t k = r.total.size();
    const double t_ms = r.edges.back() * 1e3;
    const RateEstimate tot = batch_rate(r.total, r.edges, k);
    // The worst bin of this run (what summary.txt reports) and this run's rate in the reference's.
    double run_max = 0;
    for (const auto& b : r.bins) run_max = std::max(run_max, batch_rate(b, r.edges, k).mean);
    const RateEstimate at_ref = batch_rate(r.bins[worst], r.edges, k);
    const Timed& t = times[i];
    // Stationarity: the mean rate of the second half of the intervals over that of the first (a
    // trend that batch means cannot see).
    std::vector<double> first(r.total.begin(), r.total.begin() + static_cast<std::ptrdiff_t>(k / 2));
    std::vector<double> second(r.total.begin() + static_cast<std::ptrdiff_t>(k / 2), r.total.end());
    std::vector<double> e1(r.edges.begin(), r.edges.begin() + static_cast<std::ptrdiff_t>(k / 2) + 1);
    std::vector<double> e2(r.edges.begin() + static_cast<std::ptrdiff_t>(k / 2), r.edges.end());
    const double trend = k >= 2 ? batch_rate(second, e2, second.size()).mean / batch_rate(first, e1, first.size()).mean : nan_v;
    const std::string note = std::to_string(k) + " intervals; 2nd/1st half rate " + fmt_g(trend);
    const bool is_ref = i + 1 == runs.size();
    rows.push_back({"total", "vs reference", "T_ms", t_ms, "total eroded mass rate, rel. error",
                    is_ref ? nan_v : std::abs(tot.mean - ref_total.mean) / ref_total.mean, t.median, t.min, t.max,
                    note + "; rate " + fmt_g(tot.mean) + " kg/s"});
    rows.push_back({"total", "batch-means SE", "T_ms", t_ms, "total eroded mass rate, rel. error", tot.se / tot.mean,
                    t.median, t.min, t.max, note});
    rows.push_back({"worst_bin", "vs reference (reference's worst bin)", "T_ms", t_ms, "bin rate, rel. error",
                    is_ref ? nan_v : std::abs(at_ref.mean - ref_worst.mean) / ref_worst.mean, t.median, t.min, t.max,
                    note + "; rate " + fmt_g(at_ref.mean) + " kg/m^2/s"});
    rows.push_back({"worst_bin", "batch-means SE (reference's worst bin)", "T_ms", t_ms, "bin rate, rel. error",
                    at_ref.se / at_ref.mean, t.median, t.min, t.max, note});
    rows.push_back({"worst_bin", "run's own worst bin vs reference's", "T_ms", t_ms, "bin rate, rel. error",
                    is_ref ? nan_v : std::abs(run_max - ref_worst.mean) / ref_worst.mean, t.median, t.min, t.max,
                    note + "; max rate " + fmt_g(run_max) + " kg/m^2/s"});
  }
  write_study(opt, "erosion", rows,
              (opt.case_path.empty() ? std::string("cases/sudden_expansion_erosion") : path.string()) +
                  " run to T = t_ref / 2^j; reference: the run to t_ref = " + fmt_g(t_ref) +
                  " s (its own batch-means SE: total " + fmt_g(ref_total.se / ref_total.mean) + ", worst bin " +
                  fmt_g(ref_worst.se / ref_worst.mean) + "; worst bin = bin " + std::to_string(worst) +
                  " in file order). The snapshot intervals (t_ref / " + std::to_string(n_int) +
                  ") are the batches. Wall: whole run with output, median of " + std::to_string(opt.repeats) +
                  ", 1 thread.");
}

}  // namespace

int main(int argc, char** argv) {
  Options opt;
  std::string study;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto next = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--quick") opt.quick = true;
    else if (a == "--out") opt.out = next();
    else if (a == "--repeats") opt.repeats = std::max(1, std::atoi(next().c_str()));
    else if (a == "--case") opt.case_path = next();
    else if (a == "--t-end") {
      opt.seed_t_end = std::atof(next().c_str());
      opt.t_end_set = true;
    }
    else if (a == "-h" || a == "--help") {
      std::puts("usage: bench_accuracy integrator|collisions|fluid|beds|seed|erosion|all [--quick] [--out DIR] [--repeats R] "
                "[--case PATH] [--t-end S]");
      return 0;
    } else if (study.empty() && a[0] != '-') study = a;
    else {
      std::fprintf(stderr, "unknown argument %s\n", a.c_str());
      return 2;
    }
  }
  if (study.empty()) {
    std::fprintf(stderr, "usage: bench_accuracy integrator|collisions|fluid|beds|seed|erosion|all [--quick] [--out DIR]\n");
    return 2;
  }
  bench::print_header("bench_accuracy");
  const auto t0 = Clock::now();
  if (study == "integrator" || study == "all") study_integrator(opt);
  if (study == "collisions" || study == "all") study_collisions(opt);
  if (study == "fluid" || study == "all") study_fluid(opt);
  if (study == "seed") study_seed(opt);
  if (study == "erosion") study_erosion(opt);
  if (study == "beds" || study == "all") study_beds(opt);
  if (study != "integrator" && study != "collisions" && study != "fluid" && study != "seed" && study != "erosion" && study != "beds" &&
      study != "all") {
    std::fprintf(stderr, "unknown study %s\n", study.c_str());
    return 2;
  }
  std::printf("# total %.1f s\n", seconds_since(t0));
  return 0;
}
