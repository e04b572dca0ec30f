// Stepper: the time loop of a scene.
//
// One particle step over [t, t + dt] is a kick-drift-kick (Strang) splitting:
//   kick(dt/2)  drag + gravity (+ buoyancy): a velocity update only (kernels/integrate);
//   drift(dt)   straight-line flight with every collision at its exact time: the CollisionEngine
//               when collisions are on, free flight with exact wall bounces otherwise;
//   kick(dt/2)  the second half of the forces, with the post-collision velocities.
// Because the forces act only in the kicks, the flight between collisions is exactly straight,
// which is what the hard-sphere contact times (PHYSICS.md eq. 7) assume. The splitting is second
// order for forces that do not depend on the velocity; with drag frozen over each kick it is first
// order (kernels/integrate/exponential.hpp states the error; exact for Stokes drag).
// A scene with a solved fluid and no particles runs the fluid's loop instead: one SIMPLEC fluid
// step per time step; a steady fluid marches in pseudo time to its convergence tolerance or to
// t_end. A scene with both runs the coupled loop, the paper's section 2 step by step:
//   gather fluid at particles -> `substeps` kick-drift-kick particle steps (collisions in the
//   drift) -> deposit alpha_f and the drag reaction -> SIMPLEC fluid step -> implicit-drag
//   correction of the particles (solver/coupling/coupler.hpp).
// Snapshots: at t = 0, whenever t reaches a multiple of run.output_interval, and at the end.
#pragma once

#include <filesystem>
#include <optional>
#include <ostream>

#include "solver/io/provenance.hpp"
#include "solver/io/run_summary.hpp"
#include "solver/scene.hpp"

namespace sluice {

struct RunOptions {
  /// Output folder; nullopt runs without writing anything (tests, benchmarks).
  std::optional<std::filesystem::path> output_dir;
  std::ostream* progress = nullptr;   ///< where the progress line goes; nullptr = quiet
  double progress_interval_s = 1.5;   ///< wall time between progress lines [s]
  /// Written into output_dir (case.toml, provenance.json) before the first step; none: not written.
  std::optional<Provenance> provenance;
};

/// Runs the scene from t = 0 to run.t_end (a steady fluid: until converged, at most to t_end).
/// Throws OutputError on an I/O failure.
RunSummary run_scene(Scene& scene, const RunOptions& options);

}  // namespace sluice
