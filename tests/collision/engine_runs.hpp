// Test helpers for the engine tests that compare many drifts of CollisionEngine with the serial
// EventReference and across thread counts: run the engine for a number of drifts with a given
// thread count (keeping the sync times of every drift), then run the reference over the same
// sync times (the round-off of both depends on them; see test_engine_vs_reference.cpp).
#pragma once

#include <omp.h>

#include <cstddef>
#include <vector>

#include "solver/particles/collision_engine.hpp"
#include "solver/particles/event_reference.hpp"
#include "tests/collision/collision_fixtures.hpp"

namespace sluice::test {

struct EngineRun {
  ParticleStore store;
  DriftStats st;  // counters summed over the drifts (pp, wall, restarts, rounds, list builds)
  EngineProfile prof;
  std::vector<std::vector<double>> syncs;  // each drift's sync times
};

/// `steps` drifts of length dt from t = 0 with `threads` OpenMP threads (restored afterwards).
inline EngineRun run_engine(const Scene& sc, const CollisionParams& cp, double dt, int steps, int threads) {
  const int saved = omp_get_max_threads();
  omp_set_num_threads(threads);
  CollisionEngine eng(sc.dom, cp);
  EngineRun r{sc.store, {}, {}, {}};
  for (int k = 0; k < steps; ++k) {
    const DriftStats d = eng.drift(r.store, k * dt, dt);
    r.st.pp_collisions += d.pp_collisions;
    r.st.wall_collisions += d.wall_collisions;
    r.st.restarts += d.restarts;
    r.st.rounds += d.rounds;
    r.st.list_builds += d.list_builds;
    r.syncs.push_back(eng.sync_times());
  }
  r.prof = eng.profile();
  omp_set_num_threads(saved);
  return r;
}

/// The serial reference over the engine run's sync times, from the same start; pp and wall
/// collision counts summed in `st`.
inline ParticleStore run_reference(const Scene& sc, const CollisionParams& cp, const EngineRun& run, DriftStats& st) {
  EventReference ref(sc.dom, cp);
  ParticleStore rs = sc.store;
  for (const std::vector<double>& sync : run.syncs) {
    const DriftStats d = ref.drift(rs, sync);
    st.pp_collisions += d.pp_collisions;
    st.wall_collisions += d.wall_collisions;
  }
  return rs;
}

}  // namespace sluice::test
