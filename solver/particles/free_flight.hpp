// Free flight: the drift of the kick-drift-kick step when particle-particle collisions are off.
//
// Every particle moves in a straight line over dt; the box walls are the only obstacles. Each wall
// impact is found exactly with collision::wall_contact_time (gap / -v_n) and resolved with the
// hard-sphere wall operator collision::collide_wall (restitution e_w, friction mu_w, rotation),
// then the flight goes on with the rest of the step, so a fast particle may bounce many times in
// one step. Periodic axes wrap at the end. No cell list, no pairs: particles are independent, so
// the sweep is OpenMP over particles and its result does not depend on the thread count.
// Round-off guard: after each flight segment a centre is clamped to [lo + R, hi - R] on wall axes,
// so no particle ever ends a step outside the box, whatever its speed.
// Recording (optional): with a CollisionRecorder every applied bounce is recorded as a
// records::WallImpact (collision_record.hpp) at its time t + (flight so far); each thread appends
// to its own stage and the recorder sorts the step's records, so they do not depend on the thread
// count either. Off (nullptr) it costs one pointer test per bounce.
// Units: SI.
#pragma once

#include <cstddef>

#include "solver/particles/collision_record.hpp"
#include "solver/particles/domain.hpp"
#include "solver/particles/particle_store.hpp"

namespace sluice {

struct FreeFlightStats {
  std::size_t wall_collisions = 0;
};

/// Moves every particle over dt with exact wall bounces (walls of `domain`, material domain.wall).
/// Rotation is updated only when the store has omega (friction); without it the wall friction must
/// be zero (the scene guarantees it).
/// recorder: where the bounces are recorded (nullptr: nowhere); the step then runs over [t, t + dt]
/// (t only stamps the records) and the mass of a record is recorder->density() pi d^3 / 6.
FreeFlightStats free_flight(ParticleStore& store, const Domain& domain, double dt, CollisionRecorder* recorder = nullptr,
                            double t = 0.0);

}  // namespace sluice
