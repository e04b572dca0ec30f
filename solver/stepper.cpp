// The time loop: see stepper.hpp. RunBook is the loop and everything a run does around its steps
// (summary, snapshots, records, checkpoints, stop, failure); ParticleRun, FluidRun and CoupledRun
// are the steps. The drag law, the integrator, the extra forces (added mass, lift) and the kind of
// drift are chosen by one std::visit around the whole run, so the loop is compiled once per
// combination and no particle sweep ever tests which physics is on.
#include "solver/stepper.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <csignal>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <vector>

#include <omp.h>

#include <fmt/format.h>

#include "solver/fluid/field_average.hpp"
#include "solver/fluid/reattachment.hpp"
#include "solver/io/checkpoint.hpp"
#include "solver/io/collision_statistics_writer.hpp"
#include "solver/io/output_writer.hpp"
#include "solver/io/trajectory_recorder.hpp"
#include "solver/io/wear.hpp"
#include "solver/io/progress.hpp"
#include "solver/particles/free_flight.hpp"
#include "solver/failure.hpp"
#include "solver/restart.hpp"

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

/// Runs f, adding the step and the time to the message of what it throws (an engine's event cap,
/// a linear solver): the parts of a step know neither.
template <class F>
decltype(auto) at_step(std::uint64_t step, double t, F&& f) {
  try {
    return f();
  } catch (const OutputError&) {
    throw;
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
/// t = 0 and after every `every`-th particle step. At every snapshot and every checkpoint the
/// records since the last segment are written as a record segment (record_store.hpp) and
/// forgotten; at the end of the run (also a stopped one) the segments are merged into the two
/// files. A checkpoint holds only the records not yet in a segment (after a failed step), the
/// others by their number.
class RunRecords {
 public:
  RunRecords(Scene& sc, const RunOptions& opt) : every_(std::max<std::uint64_t>(1, sc.track_every)) {
    if (!opt.output_dir || sc.particles.size() == 0) return;
    dir_ = *opt.output_dir;
    if (sc.collision_statistics) {
      collisions_.emplace(sc.kick.rho_p, sc.particles.size());
      collision_store_.emplace(collision_store(dir_));
      if (sc.collisions) {
        sc.collisions->set_recorder(&*collisions_);
        engine_ = sc.collisions.get();
      }
    }
    if (!sc.tracked_ids.empty()) {
      trajectories_.emplace(sc.tracked_ids);
      trajectories_->set_groups(sc.origins);
      trajectory_store_.emplace(trajectory_store(dir_, *trajectories_));
    }
  }
  RunRecords(const RunRecords&) = delete;
  RunRecords& operator=(const RunRecords&) = delete;
  ~RunRecords() {
    if (engine_) engine_->set_recorder(nullptr);   // the recorder dies with the run
  }
  /// The recorder free flight must write into (null: none).
  [[nodiscard]] CollisionRecorder* recorder() noexcept { return collisions_ ? &*collisions_ : nullptr; }
  /// A run from t = 0: the records of an earlier run in the folder are removed.
  void begin(double t, const ParticleStore& s) {
    if (collision_store_) collision_store_->clear();
    if (trajectory_store_) trajectory_store_->clear();
    if (trajectories_) trajectories_->sample(t, s);
  }
  /// A run continued from a checkpoint (after load_state): the folder is made to hold exactly the
  /// records before those the checkpoint holds, taken from `elsewhere` if it lacks them; those
  /// the checkpoint holds then go into a segment of their own.
  void resume(const std::vector<std::filesystem::path>& elsewhere) {
    if (collision_store_) collision_store_->resume({collisions_->wall_first(), collisions_->pair_first()}, elsewhere);
    if (trajectory_store_) trajectory_store_->resume({trajectories_->first_sample()}, elsewhere);
    flush();
  }
  /// After particle step number `k` (1-based, counting every particle step of the run).
  void after_step(std::uint64_t k, double t, const ParticleStore& s) {
    if (trajectories_ && k % every_ == 0) trajectories_->sample(t, s);
  }
  /// The records held into a new segment each (none for a kind with nothing held, unless
  /// `empty_too`); they are forgotten.
  void flush(bool empty_too = true) {
    if (collision_store_ && (empty_too || !collisions_->wall_impacts().empty() || !collisions_->pair_impacts().empty())) {
      make_folder(collision_store_->segment_dir());
      write_collision_segment(collision_store_->next_segment(), *collisions_);
      collisions_->drop_records();
    }
    if (trajectory_store_ && (empty_too || trajectories_->samples() > 0)) {
      make_folder(trajectory_store_->segment_dir());
      trajectories_->write_segment(trajectory_store_->next_segment());
      trajectories_->drop_samples();
    }
  }
  /// The segments merged into collisions.h5 and trajectories.h5 (after a flush).
  void merge(const ParticleStore& s) const {
    if (collision_store_) merge_collision_statistics(*collision_store_, *collisions_, s);
    if (trajectory_store_) merge_trajectories(*trajectory_store_, *trajectories_);
  }
  /// Every wall impact of the run, read back from collisions.h5 (after merge()).
  [[nodiscard]] std::vector<records::WallImpact> wall_impacts() const {
    if (!collision_store_) return {};
    return read_wall_impacts(collision_store_->file());
  }
  /// The records' lengths over the run (they only grow): a prefix of them is the state after an
  /// earlier step.
  struct Marks {
    std::uint64_t walls = 0, pairs = 0, samples = 0;
  };
  [[nodiscard]] Marks marks() const {
    Marks m;
    if (collisions_) {
      m.walls = collisions_->wall_total();
      m.pairs = collisions_->pair_total();
    }
    if (trajectories_) m.samples = trajectories_->total_samples();
    return m;
  }
  void save_state(StateArchive& a, const Marks& m) const {
    if (collisions_) collisions_->save_state(a, static_cast<std::size_t>(m.walls), static_cast<std::size_t>(m.pairs));
    if (trajectories_) trajectories_->save_state(a, static_cast<std::size_t>(m.samples));
    // Where the records before those held are, for a run continued in another folder.
    if (collisions_ || trajectories_) a.put_text("records/folder", std::filesystem::absolute(dir_).string());
  }
  void load_state(const StateArchive& a) {
    if (collisions_) collisions_->load_state(a);
    if (trajectories_) trajectories_->load_state(a);
  }

 private:
  static void make_folder(const std::filesystem::path& d) {
    std::error_code ec;
    std::filesystem::create_directories(d, ec);
    if (ec) throw OutputError(d.string() + ": cannot create the folder: " + ec.message());
  }

  std::uint64_t every_;
  std::filesystem::path dir_;
  std::optional<CollisionRecorder> collisions_;
  std::optional<TrajectoryRecorder> trajectories_;
  std::optional<RecordStore> collision_store_, trajectory_store_;
  CollisionEngine* engine_ = nullptr;
};

/// [erosion]: the wear map of the run's wall impacts into wear.h5 and wear.xmf, once at the end (after the
/// records are merged); the intervals are those between the snapshots written (t_reached closes
/// the last one).
WearRunSummary write_wear_map(const Scene& sc, const RunRecords& records, const OutputWriter& out, double t_reached) {
  std::vector<double> edges{0.0};
  for (const XdmfIndex::Entry& e : out.index().entries())
    if (e.time > edges.back()) edges.push_back(e.time);
  if (t_reached > edges.back()) edges.push_back(t_reached);
  WearMap m = WearMap::empty(*sc.erosion, sc.domain, sc.fluid_solver ? &sc.fluid_solver->grid() : nullptr, sc.kick.rho_p,
                             t_reached, std::move(edges));
  m.add(records.wall_impacts());
  write_wear(out.dir() / "wear.h5", m);
  write_wear_xdmf(out.dir() / "wear.xmf", m, "wear.h5");
  return m.summary();
}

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
  /// A run continued at t: what due() would have skipped up to t.
  void skip_to(double t) {
    if (interval_ > 0.0) (void)due(t);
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

/// When a run checkpoints and whether it is asked to stop (stepper.hpp).
class RunControl {
 public:
  RunControl(const Scene& sc, const RunOptions& opt) : opt_(opt), schedule_(sc.run.checkpoint_interval, sc.run.dt) {}
  /// Whether a checkpoint is due at the end of the step ending at t.
  bool checkpoint_due(double t) { return schedule_.due(t); }
  void skip_to(double t) { schedule_.skip_to(t); }
  /// Why the run must stop after the step that just ended, `elapsed` [s] after its start (empty: go on).
  [[nodiscard]] std::string stop_reason(double elapsed) const {
    if (opt_.stop_flag && *opt_.stop_flag != 0) {
      const int sig = *opt_.stop_flag;
      return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : fmt::format("signal {}", sig);
    }
    if (opt_.max_wall_time && elapsed >= *opt_.max_wall_time) return "--max-wall-time";
    return {};
  }

 private:
  const RunOptions& opt_;
  SnapshotSchedule schedule_;
};

// The summary's counters and timers in a checkpoint (timers included: a continued run reports
// the wall time of all its parts).
void save_summary(StateArchive& a, const RunSummary& s) {
  a.put_u("summary/counts", {s.steps, s.pp_collisions, s.wall_collisions, s.tc_elastic, s.restarts, s.contact_pairs,
                             s.contact_walls, s.contact_sweeps, s.contact_sweeps_max, s.contact_events, s.drifts});
  a.put("summary/values", {s.max_overlap, s.wall_kick, s.wall_drift, s.wall_fluid, s.wall_output, s.wall_total});
}

void load_summary(const StateArchive& a, RunSummary& s) {
  const std::vector<std::uint64_t>& c = a.counts("summary/counts", 11);
  s.steps = c[0];
  s.pp_collisions = c[1];
  s.wall_collisions = c[2];
  s.tc_elastic = c[3];
  s.restarts = c[4];
  s.contact_pairs = c[5];
  s.contact_walls = c[6];
  s.contact_sweeps = c[7];
  s.contact_sweeps_max = c[8];
  s.contact_events = c[9];
  s.drifts = c[10];
  const std::vector<double>& v = a.doubles("summary/values", 6);
  s.max_overlap = v[0];
  s.wall_kick = v[1];
  s.wall_drift = v[2];
  s.wall_fluid = v[3];
  s.wall_output = v[4];
  s.wall_total = v[5];
}

/// The fluid totals and the last step's report (the summary's residuals come from it).
void save_fluid_summary(StateArchive& a, const FluidRunSummary& f, const fluid::StepReport& rep) {
  a.put_u("summary/fluid_counts", {f.unconverged_steps, f.outer_iterations, f.momentum_iterations, f.pressure_iterations,
                                   f.turbulence_iterations, f.linear_solves_converged ? 1u : 0u, f.converged ? 1u : 0u});
  a.put("summary/fluid_last_step", {rep.momentum_residual[0], rep.momentum_residual[1], rep.momentum_residual[2],
                                    rep.continuity_residual, rep.mass_imbalance, rep.turbulence_residual});
}

void load_fluid_summary(const StateArchive& a, FluidRunSummary& f, fluid::StepReport& rep) {
  const std::vector<std::uint64_t>& c = a.counts("summary/fluid_counts", 7);
  f.unconverged_steps = c[0];
  f.outer_iterations = c[1];
  f.momentum_iterations = c[2];
  f.pressure_iterations = c[3];
  f.turbulence_iterations = c[4];
  f.linear_solves_converged = c[5] != 0;
  f.converged = c[6] != 0;
  const std::vector<double>& v = a.doubles("summary/fluid_last_step", 6);
  rep.momentum_residual = {v[0], v[1], v[2]};
  rep.continuity_residual = v[3];
  rep.mass_imbalance = v[4];
  rep.turbulence_residual = v[5];
}

void save_coupling_summary(StateArchive& a, const CouplingRunSummary& c, bool warned_floor) {
  a.put_u("summary/coupling_counts", {c.floored_steps, c.max_floored_cells, warned_floor ? 1u : 0u});
  a.put("summary/coupling_values", {c.wall_coupling, c.min_alpha, c.to_fluid[0], c.to_fluid[1], c.to_fluid[2],
                                    c.to_particles[0], c.to_particles[1], c.to_particles[2], c.max_exchange_mismatch});
}

void load_coupling_summary(const StateArchive& a, CouplingRunSummary& c, bool& warned_floor) {
  const std::vector<std::uint64_t>& n = a.counts("summary/coupling_counts", 3);
  c.floored_steps = n[0];
  c.max_floored_cells = static_cast<std::size_t>(n[1]);
  warned_floor = n[2] != 0;
  const std::vector<double>& v = a.doubles("summary/coupling_values", 9);
  c.wall_coupling = v[0];
  c.min_alpha = v[1];
  c.to_fluid = {v[2], v[3], v[4]};
  c.to_particles = {v[5], v[6], v[7]};
  c.max_exchange_mismatch = v[8];
}

/// The state after the last step that passed the checks, everything but the records (they only
/// grow: kept by their lengths; a checkpoint takes those not yet in a segment from the
/// recorders). It is what every checkpoint writes: at a checkpoint time, at a stop, at the end,
/// and after a failed step (the state before it).
struct LastGood {
  StateArchive state;
  RunRecords::Marks marks;
  std::uint64_t step = 0;
  double t = 0.0;
};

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
/// and phase times at the end (FluidSteps).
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
  f.pressure_operator_setups = static_cast<std::uint64_t>(fs.pressure_operator_setups());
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


/// The bookkeeping of a run, the same whatever it steps: the summary, the output folder
/// (snapshots, records, checkpoints, the wear map), the progress line, the stop requests, the
/// last good state and the stop at a failed step. run() is the time loop; a Kind (ParticleRun,
/// FluidRun, CoupledRun) is what one step does and what it adds to the state and the summary:
///   content()                  what a snapshot holds
///   save(a), load(a)           its state and its parts of the summary in a checkpoint
///   begin()                    at t = 0, before the first snapshot; resume(): after load()
///   step(n, t, t_next)         the algorithm of step n over [t, t_next]; throws on a failure
///   failure(n, t)              what makes the state after step n invalid (empty: nothing)
///   after_step(n, t)           totals and samples of a step that passed the checks
///   progress(n, steps, t)      the progress line's state
///   done()                     whether the run has converged (a steady fluid)
///   finish(sum)                its parts of the summary, at the end
///   particles                  whether it moves particles (the wear map is theirs)
///   forced_last_line           whether the last step's progress line is always printed
class RunBook {
 public:
  RunBook(Scene& sc, const RunOptions& opt)
      : sc_(sc), opt_(opt), records_(sc, opt), progress_(opt.progress, opt.progress_interval_s), control_(sc, opt),
        schedule_(sc.run.output_interval, sc.run.dt) {
    sum_.case_name = sc.name;
    sum_.dt = sc.run.dt;
    sum_.threads = omp_get_max_threads();
    if (opt.output_dir) out_.emplace(*opt.output_dir, sc.fluid_solver.get());
  }

  [[nodiscard]] Scene& scene() noexcept { return sc_; }
  [[nodiscard]] const RunOptions& options() const noexcept { return opt_; }
  [[nodiscard]] RunSummary& summary() noexcept { return sum_; }
  [[nodiscard]] RunRecords& records() noexcept { return records_; }

  template <class Kind>
  RunSummary run(Kind& kind) {
    const std::uint64_t steps = sc_.step_count();
    double t = 0.0;
    bool last_written = true;
    std::uint64_t first = 1;
    if (opt_.restart) {
      const StateArchive& a = *opt_.restart;
      kind.load(a);
      records_.load_state(a);
      if (out_) out_->load_state(a);
      load_summary(a, sum_);
      if (out_) {
        Phase timer(sum_.wall_output);
        std::vector<std::filesystem::path> elsewhere;
        if (opt_.restart_folder) elsewhere.push_back(*opt_.restart_folder);
        if (a.text.count("records/folder") > 0) elsewhere.emplace_back(a.string("records/folder"));
        records_.resume(elsewhere);
      }
      wall_before_ = sum_.wall_total;
      t = a.scalar("meta/time");
      first = a.count("meta/step") + 1;
      schedule_.skip_to(t);
      control_.skip_to(t);
      kind.resume();
    } else {
      kind.begin();
      records_.begin(t, sc_.particles);
      write(kind, t, 0);
    }
    remember(kind, t, first - 1);

    for (std::uint64_t step = first; step <= steps && !kind.done(); ++step) {
      // t from the step index, not accumulated, so that long runs do not drift off t_end.
      const double t_next = std::min(sc_.run.t_end, static_cast<double>(step) * sc_.run.dt);
      try {
        kind.step(step, t, t_next);
      } catch (const OutputError&) {
        throw;
      } catch (const std::runtime_error& e) {
        fail(e.what());
      }
      t = t_next;
      if (const std::string bad = kind.failure(step, t); !bad.empty()) fail(bad);
      sum_.steps = step;
      kind.after_step(step, t);

      last_written = schedule_.due(t);
      if (last_written) write(kind, t, step);
      progress_.update(kind.progress(step, steps, t), Kind::forced_last_line && (kind.done() || step == steps));
      remember(kind, t, step);
      if (kind.done() || step == steps) break;
      sum_.stopped_early = control_.stop_reason(progress_.elapsed());
      if (!sum_.stopped_early.empty()) break;
      if (control_.checkpoint_due(t)) checkpoint();
      if (opt_.observer) opt_.observer(step, opt_.observer_data);
    }

    if (!sum_.stopped_early.empty()) {
      if (out_) {
        Phase timer(sum_.wall_output);
        records_.flush();
      }
    } else if (!last_written) {
      write(kind, t, sum_.steps);
      remember(kind, t, sum_.steps);
    }
    checkpoint();
    if (out_) {
      Phase timer(sum_.wall_output);
      records_.merge(sc_.particles);
    }
    if constexpr (Kind::particles) {
      if (out_ && sc_.erosion) {
        Phase timer(sum_.wall_output);
        sum_.wear = write_wear_map(sc_, records_, *out_, t);
      }
    }
    kind.finish(sum_);
    sum_.t_end = t;
    sum_.snapshots = out_ ? out_->snapshots() : 0;
    sum_.wall_total = wall_before_ + progress_.elapsed();
    if (out_) sum_.write(out_->dir());
    return sum_;
  }

 private:
  /// A snapshot and the records.
  template <class Kind>
  void write(const Kind& kind, double t, std::uint64_t step) {
    if (!out_) return;
    Phase timer(sum_.wall_output);
    out_->snapshot(kind.content(), t, step);
    records_.flush();
  }

  /// The state after step `step` (ending at t) becomes the last good one.
  template <class Kind>
  void remember(const Kind& kind, double t, std::uint64_t step) {
    if (!out_) return;
    Phase timer(sum_.wall_output);
    StateArchive& a = good_.state;
    save_meta(a, sc_, step, t);
    kind.save(a);
    out_->save_state(a);
    sum_.wall_total = wall_before_ + progress_.elapsed();
    save_summary(a, sum_);
    good_.marks = records_.marks();
    good_.step = step;
    good_.t = t;
  }

  /// A checkpoint of the state after the last step, its records first into segments (so that
  /// the checkpoint holds none of them; every caller has just remembered that step).
  void checkpoint() {
    if (!out_) return;
    Phase timer(sum_.wall_output);
    records_.flush(false);
    write_last_good();
  }

  /// A step failed (`what` names step, time and quantity): the last good state is checkpointed
  /// (with an output folder), and the run ends with a message saying so.
  [[noreturn]] void fail(const std::string& what) {
    if (!out_) throw std::runtime_error(what);
    write_last_good();
    throw std::runtime_error(fmt::format("{}\nthe run stopped; its last good state (step {}, t = {} s) is checkpointed in {}",
                                         what, good_.step, good_.t, (out_->dir() / checkpoint_file_name).string()));
  }

  void write_last_good() {
    records_.save_state(good_.state, good_.marks);
    write_checkpoint(out_->dir() / checkpoint_file_name, good_.state);
    good_.state.erase_group("collisions/");   // a copy of the records is kept only while written
    good_.state.erase_group("trajectories/");
    good_.state.erase_group("records/");
  }

  Scene& sc_;
  const RunOptions& opt_;
  RunSummary sum_;
  std::optional<OutputWriter> out_;
  RunRecords records_;
  ProgressLine progress_;
  RunControl control_;
  SnapshotSchedule schedule_;
  LastGood good_;
  double wall_before_ = 0.0;   // wall time of the runs before a restart [s]
};

/// The particles' parts of a step, each timed into the summary (the particle-only and the coupled run).
template <class Drag, class Integrator, class Drift, class Extra>
class ParticleSteps {
 public:
  ParticleSteps(RunBook& book, const Drag& drag, const Integrator& integ, const Drift& drift, const Extra& forces)
      : sc_(book.scene()), sum_(book.summary()), drag_(drag), integ_(integ),
        drift_(with_recorder(drift, book.records().recorder())), forces_(forces) {}

  /// Drag and gravity (+ buoyancy) over h: velocities only.
  void kick(double h, DragImpulseOut out = {}, LocalAccel extra = {}) {
    Phase timer(sum_.wall_kick);
    sluice::kick(sc_.particles, drag_, integ_, sc_.fluid, sc_.kick, h, out, extra, forces_);
  }
  /// The kick that opens step n at t, checked: the drift must not see a diverged velocity.
  void first_kick(double h, std::uint64_t n, double t, DragImpulseOut out = {}, LocalAccel extra = {}) {
    Phase timer(sum_.wall_kick);
    sluice::kick(sc_.particles, drag_, integ_, sc_.fluid, sc_.kick, h, out, extra, forces_);
    check_finite(sc_.particles, n, t);
  }
  /// Straight-line flight over [t, t + h], every collision at its exact time.
  void drift(std::uint64_t n, double t, double h) {
    Phase timer(sum_.wall_drift);
    add_drift(sum_, at_step(n, t, [&] { return drift_(sc_.particles, t, h); }));
  }

  void save(StateArchive& a) const {
    save_particles(a, sc_.particles);
    if (sc_.collisions) sc_.collisions->save_state(a);
  }
  void load(const StateArchive& a) {
    load_particles(a, sc_.particles);
    if (sc_.collisions) sc_.collisions->load_state(a);
  }
  [[nodiscard]] std::string failure(std::uint64_t n, double t) const {
    return particle_failure(sc_.particles, sc_.domain, n, t);
  }

 private:
  Scene& sc_;
  RunSummary& sum_;
  const Drag& drag_;
  const Integrator& integ_;
  const Drift drift_;
  const Extra forces_;
};

/// The fluid's part of a run (the fluid-only and the coupled run): its step, totals, last step's
/// report and time average.
class FluidSteps {
 public:
  explicit FluidSteps(RunBook& book)
      : fs_(*book.scene().fluid_solver), sum_(book.summary()), fsum_(start_fluid_summary(fs_)),
        average_(make_average(book.scene(), fs_)) {
    fs_.reset_phase_times();
  }

  /// One fluid step of run.dt.
  void step() {
    Phase timer(sum_.wall_fluid);
    rep_ = fs_.step();
  }
  /// One pseudo-time step of a steady fluid; whether it converged to `tol`.
  bool steady_step(double tol) {
    Phase timer(sum_.wall_fluid);
    // solve_steady(1, ...) is one step() with the solver's own steady convergence test.
    return fs_.solve_steady(1, tol, &rep_) == 1;
  }

  [[nodiscard]] FluidRunSummary& totals() noexcept { return fsum_; }
  [[nodiscard]] const FluidRunSummary& totals() const noexcept { return fsum_; }
  [[nodiscard]] SnapshotContent content(const ParticleStore* p) const {
    return SnapshotContent{p, &fs_, average_ ? &*average_ : nullptr};
  }
  void save(StateArchive& a) const {
    fs_.save_state(a);
    if (average_) average_->save_state(a);
    save_fluid_summary(a, fsum_, rep_);
  }
  void load(const StateArchive& a) {
    fs_.load_state(a);
    if (average_) average_->load_state(a, fs_);
    load_fluid_summary(a, fsum_, rep_);
  }
  void begin() {
    if (average_) average_->sample(fs_, 0);
  }
  [[nodiscard]] std::string failure(std::uint64_t n, double t) const { return fluid_failure(fs_, n, t); }
  void after_step(std::uint64_t n) {
    add_fluid_step(fsum_, rep_);
    if (average_) average_->sample(fs_, n);
  }
  [[nodiscard]] FluidProgress progress() const { return fluid_progress(fs_, rep_); }
  FluidRunSummary finish() {
    finish_fluid_summary(fsum_, fs_, rep_);
    finish_average(fsum_, fs_, average_);
    return fsum_;
  }

 private:
  fluid::FluidSolver& fs_;
  RunSummary& sum_;
  FluidRunSummary fsum_;
  fluid::StepReport rep_;
  std::optional<fluid::FieldAverage> average_;
};

/// Particles without a solved fluid: kick-drift-kick (stepper.hpp).
template <class Drag, class Integrator, class Drift, class Extra>
class ParticleRun {
 public:
  static constexpr bool particles = true;
  static constexpr bool forced_last_line = false;

  ParticleRun(RunBook& book, const Drag& drag, const Integrator& integ, const Drift& drift, const Extra& forces)
      : book_(book), p_(book.scene().particles), particles_(book, drag, integ, drift, forces) {
    book.summary().particles = p_.size();
  }

  void step(std::uint64_t n, double t, double t_next) {
    const double h = t_next - t;
    particles_.first_kick(0.5 * h, n, t);   // half the forces, velocities only
    particles_.drift(n, t, h);              // straight lines, every collision at its exact time
    particles_.kick(0.5 * h);               // the other half, with the post-collision velocities
  }

  [[nodiscard]] SnapshotContent content() const { return SnapshotContent{&p_, nullptr}; }
  void save(StateArchive& a) const { particles_.save(a); }
  void load(const StateArchive& a) { particles_.load(a); }
  void begin() {}
  void resume() {}
  [[nodiscard]] std::string failure(std::uint64_t n, double t) const { return particles_.failure(n, t); }
  void after_step(std::uint64_t n, double t) { book_.records().after_step(n, t, p_); }
  [[nodiscard]] ProgressState progress(std::uint64_t n, std::uint64_t steps, double t) const {
    const RunSummary& s = book_.summary();
    return {n, steps, t, p_.size(), s.pp_collisions, s.wall_collisions, std::nullopt};
  }
  [[nodiscard]] bool done() const noexcept { return false; }
  void finish(RunSummary& /*sum*/) {}

 private:
  RunBook& book_;
  ParticleStore& p_;
  ParticleSteps<Drag, Integrator, Drift, Extra> particles_;
};

/// A solved fluid without particles: one fluid step (SIMPLEC or PISO) per time step; a steady
/// fluid marches in pseudo time and stops once a step's residuals fall below the steady tolerance.
class FluidRun {
 public:
  static constexpr bool particles = false;
  static constexpr bool forced_last_line = true;

  explicit FluidRun(RunBook& book)
      : steady_(book.scene().fluid_solver->params().steady), tol_(book.scene().steady_tol), fluid_(book) {
    fluid_.totals().steady = steady_;
    fluid_.totals().steady_tol = tol_;
  }

  void step(std::uint64_t n, double t, double /*t_next*/) {
    at_step(n, t, [&] {
      if (steady_) converged_ = fluid_.steady_step(tol_);
      else fluid_.step();
    });
  }

  [[nodiscard]] SnapshotContent content() const { return fluid_.content(nullptr); }
  void save(StateArchive& a) const { fluid_.save(a); }
  void load(const StateArchive& a) { fluid_.load(a); }
  void begin() { fluid_.begin(); }
  void resume() {}
  [[nodiscard]] std::string failure(std::uint64_t n, double t) const { return fluid_.failure(n, t); }
  void after_step(std::uint64_t n, double /*t*/) {
    fluid_.after_step(n);
    if (converged_) fluid_.totals().converged = true;
  }
  [[nodiscard]] ProgressState progress(std::uint64_t n, std::uint64_t steps, double t) const {
    return {n, steps, t, 0, 0, 0, fluid_.progress()};
  }
  [[nodiscard]] bool done() const noexcept { return fluid_.totals().converged; }
  void finish(RunSummary& sum) { sum.fluid = fluid_.finish(); }

 private:
  bool steady_;
  double tol_;
  bool converged_ = false;   // the last step converged
  FluidSteps fluid_;
};

/// Particles in a solved fluid, one fluid step of run.dt per time step:
///   gather    fluid at the particles (t^n)
///   particles `substeps` kick-drift-kick steps in the fluid of t^n, the drag impulses accumulated
///   deposit   alpha_f^{n+1} and the drag reaction into the fluid
///   fluid     one SIMPLEC step to t^{n+1}
///   correct   the particles' share of the implicit drag term; fluid at the particles again (t^{n+1})
/// (coupler.hpp gives the equations and why this order conserves the momentum exchanged).
template <class Drag, class Integrator, class Drift, class Extra>
class CoupledRun {
 public:
  static constexpr bool particles = true;
  static constexpr bool forced_last_line = true;

  CoupledRun(RunBook& book, const Drag& drag, const Integrator& integ, const Drift& drift, const Extra& forces)
      : book_(book), p_(book.scene().particles), fs_(*book.scene().fluid_solver), cp_(*book.scene().coupler),
        sub_(cp_.params().substeps), particles_(book, drag, integ, drift, forces), fluid_(book) {
    RunSummary& sum = book.summary();
    sum.particles = p_.size();
    sum.substeps = sub_;
    const CouplingMode mode = cp_.params().mode;
    csum_.mode = mode == CouplingMode::one_way ? "one_way" : mode == CouplingMode::two_way ? "two_way" : "four_way";
    csum_.kernel_width = cp_.kernel_width();
    csum_.substeps = sub_;
    csum_.semi_implicit = cp_.params().semi_implicit;
    csum_.pressure_drag = cp_.pressure_drag();
    csum_.alpha_floor = cp_.params().alpha_floor;
  }

  void step(std::uint64_t n, double t, double /*t_next*/) {
    const double h = book_.scene().run.dt / sub_;
    cp_.begin_step(fs_, p_);   // the fluid of t^n is at the particles: the last step's final gather
    for (int k = 0; k < sub_; ++k) {
      particles_.first_kick(0.5 * h, n, t + k * h, cp_.kick_out(), cp_.local_accel());
      particles_.drift(n, t + k * h, h);
      cp_.moved();
      gather();   // the second half kick feels the fluid (still of t^n) at the new positions
      particles_.kick(0.5 * h, cp_.kick_out(), cp_.local_accel());
      // The last particle step of a fluid step is sampled after the implicit-drag correction.
      if (k + 1 < sub_) book_.records().after_step((n - 1) * sub_ + k + 1, t + (k + 1) * h, p_);
    }
    coupling::ExchangeStats ex = deposit();
    if (ex.explicit_gain > 2.0) refuse_explicit_reaction(fs_, ex, n, t);
    fluid_.step();
    correct(ex);
    gather();
    tally(ex, n);
  }

  [[nodiscard]] SnapshotContent content() const { return fluid_.content(&p_); }
  void save(StateArchive& a) const {
    particles_.save(a);
    fluid_.save(a);
    cp_.save_state(a);
    save_coupling_summary(a, csum_, warned_floor_);
  }
  void load(const StateArchive& a) {
    particles_.load(a);
    fluid_.load(a);
    cp_.load_state(a);
    load_coupling_summary(a, csum_, warned_floor_);
  }
  void begin() {
    {
      Phase timer(csum_.wall_coupling);
      tally_alpha(cp_.initialise(fs_, p_), 0);
    }
    fluid_.begin();   // after initialise: alpha_f of the particles at t = 0
  }
  /// The weights and the pressure-gradient acceleration, as the last step's final gather left them.
  void resume() { gather(); }
  [[nodiscard]] std::string failure(std::uint64_t n, double t) const {
    if (std::string bad = particles_.failure(n, t); !bad.empty()) return bad;
    return fluid_.failure(n, t);
  }
  void after_step(std::uint64_t n, double t) {
    book_.records().after_step(n * static_cast<std::uint64_t>(sub_), t, p_);
    fluid_.after_step(n);
  }
  [[nodiscard]] ProgressState progress(std::uint64_t n, std::uint64_t steps, double t) const {
    const RunSummary& s = book_.summary();
    return {n, steps, t, p_.size(), s.pp_collisions, s.wall_collisions, fluid_.progress()};
  }
  [[nodiscard]] bool done() const noexcept { return false; }
  void finish(RunSummary& sum) {
    const FluidRunSummary f = fluid_.finish();
    csum_.reattachment_length = f.reattachment_length;
    sum.fluid = f;
    sum.coupling = csum_;
  }

 private:
  void gather() {
    Phase timer(csum_.wall_coupling);
    cp_.gather(fs_, p_);
  }
  coupling::ExchangeStats deposit() {
    Phase timer(csum_.wall_coupling);
    return cp_.deposit(fs_, p_);
  }
  void correct(coupling::ExchangeStats& ex) {
    Phase timer(csum_.wall_coupling);
    cp_.correct(fs_, p_, ex);
  }

  /// alpha_f's minimum and the cells clamped at the floor (a warning the first time).
  void tally_alpha(const coupling::ExchangeStats& ex, std::uint64_t n) {
    csum_.min_alpha = std::min(csum_.min_alpha, ex.min_alpha);
    if (ex.floored_cells == 0) return;
    ++csum_.floored_steps;
    csum_.max_floored_cells = std::max(csum_.max_floored_cells, ex.floored_cells);
    std::ostream* progress = book_.options().progress;
    if (!warned_floor_ && progress) {
      *progress << fmt::format("warning: step {}: alpha_f fell to {:.4f} in {} cell(s), clamped at the floor {} "
                               "(reported once; the summary counts every step)\n",
                               n, ex.min_alpha, ex.floored_cells, cp_.params().alpha_floor);
      warned_floor_ = true;
    }
  }
  /// A step's exchange into the summary: alpha_f, the momentum each way and their mismatch.
  void tally(const coupling::ExchangeStats& ex, std::uint64_t n) {
    tally_alpha(ex, n);
    double scale = 0.0, miss = 0.0;
    for (int d = 0; d < 3; ++d) {
      csum_.to_fluid[d] += ex.to_fluid[d];
      csum_.to_particles[d] += ex.to_particles[d];
      scale = std::max(scale, std::abs(ex.to_fluid[d]));
      miss = std::max(miss, std::abs(ex.to_fluid[d] + ex.to_particles[d]));
    }
    if (scale > 0.0) csum_.max_exchange_mismatch = std::max(csum_.max_exchange_mismatch, miss / scale);
  }

  RunBook& book_;
  ParticleStore& p_;
  fluid::FluidSolver& fs_;
  coupling::Coupler& cp_;
  const int sub_;
  ParticleSteps<Drag, Integrator, Drift, Extra> particles_;
  FluidSteps fluid_;
  CouplingRunSummary csum_;
  bool warned_floor_ = false;
};

}  // namespace

RunSummary run_scene(Scene& sc, const RunOptions& opt) {
  if (opt.output_dir && opt.provenance)
    write_provenance(*opt.output_dir, *opt.provenance, sc.origins, omp_get_max_threads());
  RunBook book(sc, opt);
  if (sc.fluid_solver && !sc.coupler) {
    FluidRun kind(book);
    return book.run(kind);
  }
  // The one place where the runtime choices become compile-time ones. Added mass and lift need a
  // drag law, and lift a solved fluid (the parser refuses them otherwise): no loop is compiled
  // for those combinations.
  return std::visit(
      [&](const auto& drag, const auto& integ, const auto& lift_law) {
        const auto run = [&](const auto& drift, const auto& forces) {
          using Drag = std::decay_t<decltype(drag)>;
          using Integrator = std::decay_t<decltype(integ)>;
          using Drift = std::decay_t<decltype(drift)>;
          using Extra = std::decay_t<decltype(forces)>;
          if (sc.coupler) {
            CoupledRun<Drag, Integrator, Drift, Extra> kind(book, drag, integ, drift, forces);
            return book.run(kind);
          }
          if constexpr (Extra::lift) {
            throw std::logic_error("run_scene: a lift law without a solved fluid");
          } else {
            ParticleRun<Drag, Integrator, Drift, Extra> kind(book, drag, integ, drift, forces);
            return book.run(kind);
          }
        };
        const auto with_drift = [&](const auto& forces) {
          if (sc.collisions) return run(CollidingDrift{*sc.collisions}, forces);
          return run(FreeDrift{sc.domain}, forces);
        };
        using L = std::decay_t<decltype(lift_law)>;
        if constexpr (drag::is_null_v<std::decay_t<decltype(drag)>>) {
          if (sc.added_mass || !lift::is_null_lift_v<L>)
            throw std::logic_error("run_scene: added mass or lift without drag");
          return with_drift(NoExtraForces{});
        } else {
          if (sc.added_mass) return with_drift(ExtraForces<true, L>{lift_law});
          return with_drift(ExtraForces<false, L>{lift_law});
        }
      },
      sc.drag, sc.integrator, sc.lift);
}

}  // namespace sluice
