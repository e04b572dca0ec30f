// A steady coupled step allocates no heap memory after warm-up: the seed scene (four-way, 2D,
// k-epsilon PISO with the pressure operator kept, 3100 particles with TC collisions, collision
// records, trajectories every step) runs through run_scene with an output folder, and malloc is
// counted (tests/support/count_allocations.hpp) step by step: gather, kicks, the drift with its
// collisions, deposition, the fluid step, the correction, the failure checks, the records, the
// last good state kept for a checkpoint.
// Warm-up: the run is stopped after step 30 (checkpoint) and continued to its end; then continued
// from the same checkpoint once more, counted. The continued runs are the same bit for bit, so
// every buffer that grows amortised (the collision engine's, the coupler's, the fluid's) has grown
// to its largest in the first and needs no allocation in the second. Excluded from the count:
//  - steps that set the pressure operator up (the factorisation may allocate inside CHOLMOD;
//    tests/fluid/test_step_allocations.cpp counts the steps that keep it);
//  - steps that write a snapshot (HDF5 output and the record segments);
//  - allocations within the collision and trajectory recorders: their buffers hold the records
//    until the next snapshot writes them, and grow geometrically as they fill (each run's
//    recorders are new, so the warm-up does not size them).
#include <doctest/doctest.h>

#include <csignal>
#include <cstdint>
#include <filesystem>
#include <string>

#include "solver/io/case_file.hpp"
#include "solver/io/checkpoint.hpp"
#include "solver/io/state_archive.hpp"
#include "solver/scene.hpp"
#include "solver/stepper.hpp"
#include "tests/support/count_allocations.hpp"
#include "tests/support/temp_dir.hpp"

using namespace sluice;
using namespace sluice::testing;

namespace {

constexpr std::uint64_t stop_after = 30, snapshot_every = 10, steps = 70;

/// The per-step tally of the counted run.
struct Tally {
  const fluid::FluidSolver* fluid = nullptr;
  long setups = -1;
  long counted = 0;    // allocations that must not be
  long recorders = 0;  // allocations within the recorders
  int steps_counted = 0, setup_steps = 0, snapshot_steps = 0;
  std::string first_sites;   // the call stacks of the first few counted allocations
};

void tally(std::uint64_t step, void* data) {
  auto& w = *static_cast<Tally*>(data);
  g_counting = false;
  const long n = std::min<long>(g_allocations.exchange(0), static_cast<long>(g_sites.size()));
  const long setups = w.fluid ? w.fluid->pressure_operator_setups() : 0;
  if (w.setups >= 0) {   // not the first step of the run: counting covered the whole step
    if (setups != w.setups) {
      ++w.setup_steps;
    } else if (step % snapshot_every == 0) {
      ++w.snapshot_steps;
    } else {
      ++w.steps_counted;
      for (long k = 0; k < n; ++k) {
        const AllocationSite& s = g_sites[static_cast<std::size_t>(k)];
        if (allocation_site_in(s, "17CollisionRecorder") || allocation_site_in(s, "18TrajectoryRecorder")) {
          ++w.recorders;
        } else {
          if (w.counted < 3) w.first_sites += "step " + std::to_string(step) + ":\n" + allocation_site_names(s);
          ++w.counted;
        }
      }
    }
  }
  w.setups = setups;
  g_counting = true;
}

void stop_at(std::uint64_t step, void* data) {
  if (step + 1 == stop_after) *static_cast<volatile std::sig_atomic_t*>(data) = SIGTERM;   // stops after the next step
}

}  // namespace

TEST_CASE("coupled: a steady four-way step of the seed scene allocates nothing after warm-up") {
  CaseParams p = read_case_file(std::string(SLUICE_SOURCE_DIR) + "/cases/sudden_expansion/case.toml");
  p.run.t_end = static_cast<double>(steps) * p.run.dt;
  p.run.output_interval = static_cast<double>(snapshot_every) * p.run.dt;
  REQUIRE(p.collision_statistics);
  Scene sc = build_scene(p);
  REQUIRE(sc.coupled());
  REQUIRE(sc.collisions);
  REQUIRE(!sc.tracked_ids.empty());
  TempDir dir("coupled_alloc");
  const std::filesystem::path out = dir.path() / "out";

  volatile std::sig_atomic_t stop = 0;
  RunOptions first;
  first.output_dir = out;
  first.stop_flag = &stop;
  first.observer = stop_at;
  first.observer_data = const_cast<std::sig_atomic_t*>(&stop);
  REQUIRE(run_scene(sc, first).steps == stop_after);
  const StateArchive ck = read_checkpoint(out / checkpoint_file_name);

  RunOptions more;
  more.output_dir = out;
  more.restart = &ck;
  const RunSummary warm = run_scene(sc, more);
  REQUIRE(warm.steps == steps);

  Tally w;
  w.fluid = sc.fluid_solver.get();
  more.observer = tally;
  more.observer_data = &w;
  {
    void* frames[4];
    (void)backtrace(frames, 4);   // its one allocation, before counting
  }
  g_keep_sites = true;
  const RunSummary counted = run_scene(sc, more);
  g_counting = false;
  g_keep_sites = false;
  REQUIRE(counted.steps == steps);
  // The same run again: the same collisions.
  CHECK(counted.pp_collisions == warm.pp_collisions);
  CHECK(counted.wall_collisions == warm.wall_collisions);
  CHECK(counted.pp_collisions > 0);
  MESSAGE(w.steps_counted << " steps counted, " << w.setup_steps << " set the pressure operator up, "
                          << w.snapshot_steps << " wrote a snapshot; " << w.recorders << " allocations in the recorders");
  CHECK(w.steps_counted >= 20);
#if SLUICE_COUNT_MALLOC
  CHECK_MESSAGE(w.counted == 0, w.first_sites);
#endif
}

