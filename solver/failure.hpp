// Failure detection between steps: the first particle or fluid cell whose state makes the run
// invalid, as a message naming the step, the time, the particle (id) or cell (indices, centre)
// and the quantity (the time loops stop with it after checkpointing the last good state).
#pragma once

#include <cstdint>
#include <string>

#include "solver/fluid/fluid_solver.hpp"
#include "solver/particles/domain.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice {

/// The first particle (by store index) with a non-finite position, velocity or angular velocity,
/// or whose centre is outside the box on an axis with walls; empty if none.
[[nodiscard]] std::string particle_failure(const ParticleStore& p, const Domain& dom, std::uint64_t step, double t);

/// The first fluid cell (by index) with a non-finite velocity, pressure, alpha_f, k or epsilon;
/// empty if none.
[[nodiscard]] std::string fluid_failure(const fluid::FluidSolver& fs, std::uint64_t step, double t);

}  // namespace sluice
