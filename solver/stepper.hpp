// Stepper: the time loop of a scene.
//
// One particle step over [t, t + dt] is a kick-drift-kick (Strang) splitting:
//   kick(dt/2)  drag + gravity (+ buoyancy): a velocity update only (kernels/integrate);
//   drift(dt)   straight-line flight with every collision at its exact time: the CollisionEngine
//               when collisions are on, free flight with exact wall bounces otherwise;
//   kick(dt/2)  the second half of the forces, with the post-collision velocities.
// Because the forces act only in the kicks, the flight between collisions is exactly straight,
// which is what the hard-sphere contact times (Li, Wang & Kang 2008, eq. 7) assume. The splitting is second
// order for forces that do not depend on the velocity; with drag frozen over each kick it is first
// order (kernels/integrate/exponential.hpp states the error; exact for Stokes drag).
// A scene with a solved fluid and no particles runs the fluid's loop instead: one SIMPLEC fluid
// step per time step; a steady fluid marches in pseudo time to its convergence tolerance or to
// t_end. A scene with both runs the coupled loop, the paper's section 2 step by step:
//   gather fluid at particles -> `substeps` kick-drift-kick particle steps (collisions in the
//   drift) -> deposit alpha_f and the drag reaction -> SIMPLEC fluid step -> implicit-drag
//   correction of the particles (solver/coupling/coupler.hpp).
// Snapshots: at t = 0, whenever t reaches a multiple of run.output_interval, and at the end.
// Checkpoints (checkpoint.h5 in the output folder): whenever t reaches a multiple of
// run.checkpoint_interval, at the end, and when the run is asked to stop (stop_flag,
// max_wall_time): then it finishes the current step, writes the checkpoint and the records,
// and returns early (RunSummary::stopped_early). A run given a checkpoint continues from it and
// writes what the uninterrupted run would have written from there on, bit for bit.
// Failures: a step that throws (a diverging integrator, the engine's event cap, an unstable
// explicit drag reaction, a linear solver) or ends with a non-finite particle or fluid value or a
// particle centre outside a wall stops the run with a message naming the step, the time, the
// particle or cell and the quantity, after writing the checkpoint of the state before that step
// (kept in memory after every step that passed the checks; the records by their lengths).
#pragma once

#include <csignal>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <ostream>

#include "solver/io/provenance.hpp"
#include "solver/io/run_summary.hpp"
#include "solver/scene.hpp"

namespace sluice {

struct StateArchive;

struct RunOptions {
  /// Output folder; nullopt runs without writing anything (tests, benchmarks).
  std::optional<std::filesystem::path> output_dir;
  std::ostream* progress = nullptr;   ///< where the progress line goes; nullptr = quiet
  double progress_interval_s = 1.5;   ///< wall time between progress lines [s]
  /// Written into output_dir (case.toml, provenance.json) before the first step; none: not written.
  std::optional<Provenance> provenance;
  /// Continue from this checkpoint (checked against the scene by check_restart); null: from t = 0.
  const StateArchive* restart = nullptr;
  /// The folder the checkpoint is in: where a continued run looks for the records before the
  /// checkpoint when output_dir lacks them (then in the folder the checkpoint names).
  std::optional<std::filesystem::path> restart_folder;
  /// Polled between steps: non-zero (a signal number, set by a handler) stops the run after the
  /// current step, with a checkpoint. Null: never.
  const volatile std::sig_atomic_t* stop_flag = nullptr;
  /// Stop the same way after the first step that ends at least this long after the start [s].
  std::optional<double> max_wall_time;
  /// Called with `observer_data` after every step but the last, once the step's outputs and
  /// checkpoint are done (tests: what happens between two calls is one whole step). Null: never.
  void (*observer)(std::uint64_t step, void* data) = nullptr;
  void* observer_data = nullptr;
};

/// Runs the scene from t = 0 (or the checkpoint's time) to run.t_end (a steady fluid: until
/// converged, at most to t_end), or until asked to stop. Throws OutputError on an I/O failure.
RunSummary run_scene(Scene& scene, const RunOptions& options);

}  // namespace sluice
