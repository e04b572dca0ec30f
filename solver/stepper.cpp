// The time loop: see stepper.hpp. The drag law, the integrator and the kind of drift are chosen by
// one std::visit around the whole loop, so the loop body is compiled once per combination and no
// particle sweep ever tests which physics is on.
#include "solver/stepper.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <stdexcept>

#include <omp.h>

#include <fmt/format.h>

#include "solver/fluid/field_average.hpp"
#include "solver/fluid/reattachment.hpp"
#include "solver/io/collision_statistics_writer.hpp"
#include "solver/io/output_writer.hpp"
#include "solver/io/trajectory_recorder.hpp"
#include "solver/io/progress.hpp"
#include "solver/particles/free_flight.hpp"

namespace sluice {

namespace {

/// Collision counts of one drift, whichever drift ran.
struct DriftCounts {
  std::size_t pp = 0, wall = 0, tc_elastic = 0, restarts = 0;
  std::size_t contacts = 0, wall_contacts = 0, sweeps = 0, contact_events = 0;   // enduring contacts
  double max_overlap = 0.0;
};

/// Drift with hard-sphere collisions (collisions on).
struct CollidingDrift {
  CollisionEngine& engine;
  DriftCounts operator()(ParticleStore& s, double t, double dt) const {
    const DriftStats st = engine.drift(s, t, dt);
    return {st.pp_collisions, st.wall_collisions, st.tc_elastic, st.restarts, st.contacts, st.wall_contacts,
            st.contact_sweeps, st.contact_events, st.max_overlap};
  }
};

/// Drift without particle-particle collisions: straight lines and wall bounces.
struct FreeDrift {
  const Domain& domain;
  CollisionRecorder* recorder = nullptr;   ///< wall impacts recorded here (null: none)
  DriftCounts operator()(ParticleStore& s, double t, double dt) const {
    return {0, free_flight(s, domain, dt, recorder, t).wall_collisions, 0, 0, 0, 0, 0, 0, 0.0};
  }
};

/// Throws std::runtime_error naming the step, the time and the first particle (by id) whose
/// velocity is not finite: a diverging integrator (explicit Euler beyond dt = 2 tau_p, which
/// build_scene refuses when it can tell) must stop the run with a message, not feed NaN to the
/// collision engine or the fluid. One read of the velocities per check.
void check_finite(const ParticleStore& p, std::uint64_t step, double t) {
  const std::size_t n = p.size();
  const auto bad = [&](std::size_t i) {
    return !std::isfinite(p.u[0][i]) || !std::isfinite(p.u[1][i]) || !std::isfinite(p.u[2][i]);
  };
  std::size_t first = n;
  if (n <= omp_threshold) {   // no OpenMP region for small stores (its entry costs more than the scan)
    for (std::size_t i = 0; i < n && first == n; ++i)
      if (bad(i)) first = i;
  } else {
#pragma omp parallel for schedule(static) reduction(min : first)
    for (std::size_t i = 0; i < n; ++i)
      if (bad(i)) first = std::min(first, i);
  }
  if (first == n) return;
  throw std::runtime_error(fmt::format(
      "step {} (t = {:.6g} s): particle id {} has a non-finite velocity [{}, {}, {}] m/s: the particle update "
      "diverged (particles.integrator = \"explicit_euler\" needs dt < 2 tau_p; \"exponential\" is stable for any dt)",
      step, t, p.id[first], p.u[0][first], p.u[1][first], p.u[2][first]));
}

void add_drift(RunSummary& sum, const DriftCounts& c) {
  sum.pp_collisions += c.pp;
  sum.wall_collisions += c.wall;
  sum.tc_elastic += c.tc_elastic;
  sum.restarts += c.restarts;
  sum.contact_pairs += c.contacts;
  sum.contact_walls += c.wall_contacts;
  sum.contact_sweeps += c.sweeps;
  sum.contact_sweeps_max = std::max(sum.contact_sweeps_max, c.sweeps);
  sum.contact_events += c.contact_events;
  ++sum.drifts;
  sum.max_overlap = std::max(sum.max_overlap, c.max_overlap);
}

/// Runs a drift, adding the step and time to an engine error (the event cap).
template <class Drift>
DriftCounts drift_at(const Drift& drift, ParticleStore& p, double t, double h, std::uint64_t step) {
  try {
    return drift(p, t, h);
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(fmt::format("step {} (t = {:.6g} s): {}", step, t, e.what()));
  }
}

/// The explicit drag reaction amplifies the slip by more than 1 per step in some cell (coupler.hpp,
/// "Why semi-implicit"): stop before the fluid step instead of letting the oscillation grow.
[[noreturn]] void refuse_explicit_reaction(const fluid::FluidSolver& fs, const coupling::ExchangeStats& ex,
                                           std::uint64_t step, double t) {
  const fluid::Grid& g = fs.grid();
  const int c = ex.explicit_gain_cell;
  const Vec3d x = g.centre(c);
  throw std::runtime_error(fmt::format(
      "step {} (t = {:.6g} s): the explicit drag reaction is unstable in the fluid cell ({}, {}, {}) centred at "
      "[{:.6g}, {:.6g}, {:.6g}] m: (1 + m_p/m_f)(1 - exp(-dt/tau_p)) = {:.4g} > 2 (its particles outweigh the cell's "
      "fluid and relax within the step); use [coupling] semi_implicit = true (the default) or a smaller run.dt",
      step, t, g.coord(c, 0), g.coord(c, 1), g.dim() == 3 ? g.coord(c, 2) : 0, x.x, x.y, x.z, ex.explicit_gain));
}

/// The drift with the run's collision recorder attached (the engine's is set by RunRecords).
CollidingDrift with_recorder(const CollidingDrift& d, CollisionRecorder* /*rec*/) { return d; }
FreeDrift with_recorder(const FreeDrift& d, CollisionRecorder* rec) { return FreeDrift{d.domain, rec}; }

/// What a run records besides snapshots: collision statistics (collisions.h5) and trajectories
/// (trajectories.h5), both only when an output folder is written. Trajectories are sampled at
/// t = 0 and after every `every`-th particle step; both files are rewritten at every snapshot, so
/// an unfinished run leaves readable files.
class RunRecords {
 public:
  RunRecords(Scene& sc, const RunOptions& opt) : every_(std::max<std::uint64_t>(1, sc.track_every)) {
    if (!opt.output_dir || sc.particles.size() == 0) return;
    if (sc.collision_statistics) {
      collisions_.emplace(sc.kick.rho_p, sc.particles.size());
      if (sc.collisions) {
        sc.collisions->set_recorder(&*collisions_);
        engine_ = sc.collisions.get();
      }
    }
    if (!sc.tracked_ids.empty()) {
      trajectories_.emplace(sc.tracked_ids);
      trajectories_->set_groups(sc.origins);
    }
  }
  RunRecords(const RunRecords&) = delete;
  RunRecords& operator=(const RunRecords&) = delete;
  ~RunRecords() {
    if (engine_) engine_->set_recorder(nullptr);   // the recorder dies with the run
  }
  /// The recorder free flight must write into (null: none).
  [[nodiscard]] CollisionRecorder* recorder() noexcept { return collisions_ ? &*collisions_ : nullptr; }
  void start(double t, const ParticleStore& s) {
    if (trajectories_) trajectories_->sample(t, s);
  }
  /// After particle step number `k` (1-based, counting every particle step of the run).
  void after_step(std::uint64_t k, double t, const ParticleStore& s) {
    if (trajectories_ && k % every_ == 0) trajectories_->sample(t, s);
  }
  void write(const std::filesystem::path& dir, const ParticleStore& s) const {
    if (collisions_) write_collision_statistics(dir / "collisions.h5", *collisions_, s);
    if (trajectories_) trajectories_->write(dir / "trajectories.h5");
  }

 private:
  std::uint64_t every_;
  std::optional<CollisionRecorder> collisions_;
  std::optional<TrajectoryRecorder> trajectories_;
  CollisionEngine* engine_ = nullptr;
};

/// When snapshots are due: snapshot k at t = k * output_interval (0 = none between the first and
/// the last), at most one per step. The tolerance (a millionth of a step) keeps round-off in
/// step * dt from pushing a due snapshot to the next step.
class SnapshotSchedule {
 public:
  SnapshotSchedule(double interval, double dt) : interval_(interval), tol_(1e-6 * dt) {}
  /// Whether the step ending at t is due; skips the snapshots that fell inside it.
  bool due(double t) {
    if (!(interval_ > 0.0) || t + tol_ < static_cast<double>(next_) * interval_) return false;
    while (static_cast<double>(next_) * interval_ <= t + tol_) ++next_;
    return true;
  }

 private:
  double interval_, tol_;
  std::uint64_t next_ = 1;
};

/// Wall-clock stopwatch accumulating into a phase total.
class Phase {
 public:
  explicit Phase(double& total) : total_(total), t0_(std::chrono::steady_clock::now()) {}
  ~Phase() { total_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }
  Phase(const Phase&) = delete;
  Phase& operator=(const Phase&) = delete;

 private:
  double& total_;
  std::chrono::steady_clock::time_point t0_;
};

template <class Drag, class Integrator, class Drift>
RunSummary time_loop(Scene& sc, const Drag& drag, const Integrator& integ, const Drift& drift_in,
                     const RunOptions& opt) {
  ParticleStore& p = sc.particles;
  const RunParams& run = sc.run;
  RunSummary sum;
  sum.case_name = sc.name;
  sum.particles = p.size();
  sum.dt = run.dt;
  sum.threads = omp_get_max_threads();
  const std::uint64_t steps = sc.step_count();

  std::optional<OutputWriter> out;
  if (opt.output_dir) out.emplace(*opt.output_dir);
  RunRecords records(sc, opt);
  const Drift drift = with_recorder(drift_in, records.recorder());
  const auto write = [&](double t, std::uint64_t step) {
    if (!out) return;
    Phase timer(sum.wall_output);
    out->snapshot(p, t, step);
    records.write(out->dir(), p);
  };
  ProgressLine progress(opt.progress, opt.progress_interval_s);

  SnapshotSchedule schedule(run.output_interval, run.dt);
  double t = 0.0;
  bool last_written = true;
  records.start(t, p);
  write(t, 0);

  for (std::uint64_t step = 1; step <= steps; ++step) {
    // t from the step index, not accumulated, so that long runs do not drift off t_end.
    const double t_next = std::min(run.t_end, static_cast<double>(step) * run.dt);
    const double h = t_next - t;
    {
      // 1. Kick: half a step of drag and gravity (+ buoyancy), velocities only.
      Phase timer(sum.wall_kick);
      kick(p, drag, integ, sc.fluid, sc.kick, 0.5 * h);
      check_finite(p, step, t);
    }
    {
      // 2. Drift: straight-line flight over the whole step, every collision at its exact time.
      Phase timer(sum.wall_drift);
      add_drift(sum, drift_at(drift, p, t, h, step));
    }
    {
      // 3. Kick: the second half step of the forces, with the post-collision velocities.
      Phase timer(sum.wall_kick);
      kick(p, drag, integ, sc.fluid, sc.kick, 0.5 * h);
    }
    t = t_next;
    sum.steps = step;
    records.after_step(step, t, p);

    last_written = schedule.due(t);
    if (last_written) write(t, step);
    progress.update({step, steps, t, p.size(), sum.pp_collisions, sum.wall_collisions, std::nullopt});
  }
  check_finite(p, sum.steps, t);
  if (!last_written) write(t, steps);

  sum.t_end = t;
  sum.snapshots = out ? out->snapshots() : 0;
  sum.wall_total = progress.elapsed();
  if (out) sum.write(out->dir());
  return sum;
}

FluidProgress fluid_progress(const fluid::FluidSolver& fs, const fluid::StepReport& r) {
  FluidProgress f;
  f.dim = fs.grid().dim();
  f.outer_iterations = r.outer_iterations;
  f.converged = r.converged;
  f.momentum_residual = r.momentum_residual;
  f.continuity_residual = r.continuity_residual;
  if (std::holds_alternative<fluid::KEpsilon>(fs.turbulence())) f.turbulence_residual = r.turbulence_residual;
  f.momentum_iterations = r.momentum_iterations;
  f.pressure_iterations = r.pressure_iterations;
  return f;
}

/// The fluid part of a run summary: grid facts at the start, step totals, last-step residuals
/// and phase times at the end (shared by the fluid-only and the coupled loop).
FluidRunSummary start_fluid_summary(const fluid::FluidSolver& fs) {
  FluidRunSummary f;
  f.dim = fs.grid().dim();
  f.n = {fs.grid().n(0), fs.grid().n(1), fs.grid().n(2)};
  f.fluid_cells = fs.topology().fluid_cells();
  f.algorithm = fs.params().algorithm == fluid::Algorithm::piso ? "piso" : "simplec";
  return f;
}

void add_fluid_step(FluidRunSummary& f, const fluid::StepReport& rep) {
  f.outer_iterations += static_cast<std::uint64_t>(rep.outer_iterations);
  f.momentum_iterations += static_cast<std::uint64_t>(rep.momentum_iterations);
  f.pressure_iterations += static_cast<std::uint64_t>(rep.pressure_iterations);
  f.turbulence_iterations += static_cast<std::uint64_t>(rep.turbulence_iterations);
  f.linear_solves_converged = f.linear_solves_converged && rep.linear_solves_converged;
  if (!rep.converged) ++f.unconverged_steps;
}

void finish_fluid_summary(FluidRunSummary& f, const fluid::FluidSolver& fs, const fluid::StepReport& rep) {
  f.momentum_residual = rep.momentum_residual;
  f.continuity_residual = rep.continuity_residual;
  f.mass_imbalance = rep.mass_imbalance;
  if (std::holds_alternative<fluid::KEpsilon>(fs.turbulence())) f.turbulence_residual = rep.turbulence_residual;
  const fluid::PhaseTimes& pt = fs.phase_times();
  f.wall_assembly = pt.assembly;
  f.wall_momentum = pt.momentum_solve;
  f.wall_pressure_factor = pt.pressure_factor;
  f.wall_pressure = pt.pressure_solve;
  f.wall_correction = pt.correction;
  f.wall_turbulence = pt.turbulence;
  f.reattachment_length = fluid::reattachment_length(fs);
}

/// The scene's time average of the fluid fields, if it asks for one.
std::optional<fluid::FieldAverage> make_average(const Scene& sc, const fluid::FluidSolver& fs) {
  std::optional<fluid::FieldAverage> avg;
  if (sc.average) avg.emplace(fs, *sc.average, sc.run.dt, sc.run.t_end);
  return avg;
}

/// The averaged window and the reattachment length of the mean velocity into the summary.
void finish_average(FluidRunSummary& f, const fluid::FluidSolver& fs, const std::optional<fluid::FieldAverage>& avg) {
  if (!avg || !avg->has_data()) return;
  f.average_window = std::array<double, 2>{avg->averaged_from(), avg->averaged_to()};
  f.mean_reattachment_length = fluid::reattachment_length(fs, avg->mean_velocity());
}

/// The time loop of a scene with a solved fluid and no particles: one fluid step (SIMPLEC outer
/// iterations to the new time level) per time step. A steady fluid marches in pseudo time and
/// stops early once the residuals of a step fall below the scene's steady tolerance.
RunSummary fluid_time_loop(Scene& sc, const RunOptions& opt) {
  fluid::FluidSolver& fs = *sc.fluid_solver;
  const RunParams& run = sc.run;
  const bool steady = fs.params().steady;
  RunSummary sum;
  sum.case_name = sc.name;
  sum.dt = run.dt;
  sum.threads = omp_get_max_threads();
  FluidRunSummary fsum = start_fluid_summary(fs);
  fsum.steady = steady;
  fsum.steady_tol = sc.steady_tol;
  const std::uint64_t steps = sc.step_count();

  std::optional<fluid::FieldAverage> average = make_average(sc, fs);
  std::optional<OutputWriter> out;
  if (opt.output_dir) out.emplace(*opt.output_dir, &fs);
  const auto write = [&](double t, std::uint64_t step) {
    if (!out) return;
    Phase timer(sum.wall_output);
    out->snapshot(SnapshotContent{nullptr, &fs, average ? &*average : nullptr}, t, step);
  };
  ProgressLine progress(opt.progress, opt.progress_interval_s);
  SnapshotSchedule schedule(run.output_interval, run.dt);
  fs.reset_phase_times();

  double t = 0.0;
  bool last_written = true;
  if (average) average->sample(fs, 0);
  write(t, 0);
  fluid::StepReport rep;
  for (std::uint64_t step = 1; step <= steps; ++step) {
    bool converged = false;
    {
      Phase timer(sum.wall_fluid);
      // solve_steady(1, ...) is one step() with the solver's own steady convergence test.
      if (steady) converged = fs.solve_steady(1, sc.steady_tol, &rep) == 1;
      else rep = fs.step();
    }
    // The parser made t_end a whole number of steps: the fluid's fixed dt lands on it.
    t = std::min(run.t_end, static_cast<double>(step) * run.dt);
    sum.steps = step;
    add_fluid_step(fsum, rep);
    if (average) average->sample(fs, step);

    last_written = schedule.due(t);
    if (last_written) write(t, step);
    const ProgressState state{step, steps, t, 0, 0, 0, fluid_progress(fs, rep)};
    progress.update(state, converged || step == steps);
    if (converged) {
      fsum.converged = true;
      break;
    }
  }
  if (!last_written) write(t, sum.steps);

  finish_fluid_summary(fsum, fs, rep);
  finish_average(fsum, fs, average);
  sum.fluid = fsum;
  sum.t_end = t;
  sum.snapshots = out ? out->snapshots() : 0;
  sum.wall_total = progress.elapsed();
  if (out) sum.write(out->dir());
  return sum;
}

/// The coupled loop (particles with a solved fluid), one fluid step of run.dt per iteration:
///   gather    fluid at the particles (t^n)
///   particles `substeps` kick-drift-kick steps in the fluid of t^n, the drag impulses accumulated
///   deposit   alpha_f^{n+1} and the drag reaction into the fluid
///   fluid     one SIMPLEC step to t^{n+1}
///   correct   the particles' share of the implicit drag term; fluid at the particles again (t^{n+1})
/// (coupler.hpp gives the equations and why this order conserves the momentum exchanged).
template <class Drag, class Integrator, class Drift>
RunSummary coupled_time_loop(Scene& sc, const Drag& drag, const Integrator& integ, const Drift& drift_in,
                             const RunOptions& opt) {
  ParticleStore& p = sc.particles;
  fluid::FluidSolver& fs = *sc.fluid_solver;
  coupling::Coupler& cp = *sc.coupler;
  const RunParams& run = sc.run;
  const int sub = cp.params().substeps;
  RunSummary sum;
  sum.case_name = sc.name;
  sum.particles = p.size();
  sum.dt = run.dt;
  sum.substeps = sub;
  sum.threads = omp_get_max_threads();
  FluidRunSummary fsum = start_fluid_summary(fs);
  CouplingRunSummary csum;
  const CouplingMode mode = cp.params().mode;
  csum.mode = mode == CouplingMode::one_way ? "one_way" : mode == CouplingMode::two_way ? "two_way" : "four_way";
  csum.kernel_width = cp.kernel_width();
  csum.substeps = sub;
  csum.semi_implicit = cp.params().semi_implicit;
  csum.pressure_drag = cp.pressure_drag();
  csum.alpha_floor = cp.params().alpha_floor;
  const std::uint64_t steps = sc.step_count();

  std::optional<fluid::FieldAverage> average = make_average(sc, fs);
  std::optional<OutputWriter> out;
  if (opt.output_dir) out.emplace(*opt.output_dir, &fs);
  RunRecords records(sc, opt);
  const Drift drift = with_recorder(drift_in, records.recorder());
  const auto write = [&](double t, std::uint64_t step) {
    if (!out) return;
    Phase timer(sum.wall_output);
    out->snapshot(SnapshotContent{&p, &fs, average ? &*average : nullptr}, t, step);
    records.write(out->dir(), p);
  };
  ProgressLine progress(opt.progress, opt.progress_interval_s);
  SnapshotSchedule schedule(run.output_interval, run.dt);
  fs.reset_phase_times();
  bool warned_floor = false;
  const auto note_exchange = [&](const coupling::ExchangeStats& ex, std::uint64_t step) {
    csum.min_alpha = std::min(csum.min_alpha, ex.min_alpha);
    if (ex.floored_cells == 0) return;
    ++csum.floored_steps;
    csum.max_floored_cells = std::max(csum.max_floored_cells, ex.floored_cells);
    if (!warned_floor && opt.progress) {
      *opt.progress << fmt::format("warning: step {}: alpha_f fell to {:.4f} in {} cell(s), clamped at the floor {} "
                                   "(reported once; the summary counts every step)\n",
                                   step, ex.min_alpha, ex.floored_cells, cp.params().alpha_floor);
      warned_floor = true;
    }
  };

  double t = 0.0;
  {
    Phase timer(csum.wall_coupling);
    note_exchange(cp.initialise(fs, p), 0);
  }
  bool last_written = true;
  records.start(t, p);
  if (average) average->sample(fs, 0);   // after initialise: alpha_f of the particles at t = 0
  write(t, 0);
  fluid::StepReport rep;
  const double h = run.dt / sub;
  for (std::uint64_t step = 1; step <= steps; ++step) {
    cp.begin_step(fs, p);
    for (int k = 0; k < sub; ++k) {
      {
        Phase timer(sum.wall_kick);
        kick(p, drag, integ, sc.fluid, sc.kick, 0.5 * h, cp.kick_out(), cp.local_accel());
        check_finite(p, step, t + k * h);
      }
      {
        Phase timer(sum.wall_drift);
        add_drift(sum, drift_at(drift, p, t + k * h, h, step));
        cp.moved();
      }
      {
        // The second half kick feels the fluid (still of t^n) at the new positions.
        Phase timer(csum.wall_coupling);
        cp.gather(fs, p);
      }
      {
        Phase timer(sum.wall_kick);
        kick(p, drag, integ, sc.fluid, sc.kick, 0.5 * h, cp.kick_out(), cp.local_accel());
      }
      // The last particle step of a fluid step is sampled after the implicit-drag correction.
      if (k + 1 < sub) records.after_step((step - 1) * sub + k + 1, t + (k + 1) * h, p);
    }
    coupling::ExchangeStats ex;
    {
      Phase timer(csum.wall_coupling);
      ex = cp.deposit(fs, p);
    }
    if (ex.explicit_gain > 2.0) refuse_explicit_reaction(fs, ex, step, t);
    {
      Phase timer(sum.wall_fluid);
      rep = fs.step();
    }
    {
      Phase timer(csum.wall_coupling);
      cp.correct(fs, p, ex);
      cp.gather(fs, p);
    }
    note_exchange(ex, step);
    double scale = 0.0, miss = 0.0;
    for (int d = 0; d < 3; ++d) {
      csum.to_fluid[d] += ex.to_fluid[d];
      csum.to_particles[d] += ex.to_particles[d];
      scale = std::max(scale, std::abs(ex.to_fluid[d]));
      miss = std::max(miss, std::abs(ex.to_fluid[d] + ex.to_particles[d]));
    }
    if (scale > 0.0) csum.max_exchange_mismatch = std::max(csum.max_exchange_mismatch, miss / scale);

    t = std::min(run.t_end, static_cast<double>(step) * run.dt);
    sum.steps = step;
    records.after_step(step * static_cast<std::uint64_t>(sub), t, p);
    add_fluid_step(fsum, rep);
    if (average) average->sample(fs, step);

    last_written = schedule.due(t);
    if (last_written) write(t, step);
    progress.update({step, steps, t, p.size(), sum.pp_collisions, sum.wall_collisions, fluid_progress(fs, rep)},
                    step == steps);
  }
  check_finite(p, sum.steps, t);
  if (!last_written) write(t, sum.steps);

  finish_fluid_summary(fsum, fs, rep);
  finish_average(fsum, fs, average);
  csum.reattachment_length = fsum.reattachment_length;
  sum.fluid = fsum;
  sum.coupling = csum;
  sum.t_end = t;
  sum.snapshots = out ? out->snapshots() : 0;
  sum.wall_total = progress.elapsed();
  if (out) sum.write(out->dir());
  return sum;
}

}  // namespace

RunSummary run_scene(Scene& sc, const RunOptions& opt) {
  if (opt.output_dir && opt.provenance)
    write_provenance(*opt.output_dir, *opt.provenance, sc.origins, omp_get_max_threads());
  if (sc.fluid_solver && !sc.coupler) return fluid_time_loop(sc, opt);
  // The one place where the runtime choices become compile-time ones.
  return std::visit(
      [&](const auto& drag, const auto& integ) {
        if (sc.coupler) {
          if (sc.collisions) return coupled_time_loop(sc, drag, integ, CollidingDrift{*sc.collisions}, opt);
          return coupled_time_loop(sc, drag, integ, FreeDrift{sc.domain}, opt);
        }
        if (sc.collisions) return time_loop(sc, drag, integ, CollidingDrift{*sc.collisions}, opt);
        return time_loop(sc, drag, integ, FreeDrift{sc.domain}, opt);
      },
      sc.drag, sc.integrator);
}

}  // namespace sluice
