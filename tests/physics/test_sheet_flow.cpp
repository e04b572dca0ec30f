// A bed under a fast fluid (sheet flow): a bed of sand grains at the bottom of a periodic channel
// of water driven at a bulk velocity far above the grains' threshold of motion, four-way coupled,
// with enduring contacts. Stability check: the run completes, nothing overlaps or leaves the
// channel, the coupling's momentum balance holds, and the flow sets the bed moving downstream while
// gravity keeps it near the floor.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>

#include "solver/io/case_file.hpp"
#include "solver/scene.hpp"
#include "solver/stepper.hpp"

using namespace sluice;

namespace {

// Channel 16 x 8 mm (slab one diameter deep), 0.4 mm cells, walls at y; water driven at a bulk
// velocity of 0.5 m/s from rest, nine times the grains' settling velocity. The flow starts as a
// plug over a thin Stokes layer, whose wall shear mu U / sqrt(pi nu t) gives the 0.4 mm grains a
// Shields number of 0.44 at 10 ms and 0.2 at 50 ms: 4-9 times the threshold of motion (about
// 0.05). The bed: 234 grains on a jittered lattice, six layers deep, at rest. 0.1 s of 0.1 ms steps.
const char* sheet_case = R"(
format = 1
[run]
t_end = 0.1
dt = 1.0e-4
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.016, 0.008, 4.0e-4]
periodic = [true, false, false]
planar = true
[domain.wall]
e = 0.9
mu = 0.4
[gravity]
acceleration = [0.0, -9.81, 0.0]
[fluid]
density = 1000.0
viscosity = 1.0e-3
[fluid.solver]
steady = false
convection = "quick"
algorithm = "piso"
[fluid.drive]
bulk_velocity = [0.5, 0.0, 0.0]
[fluid.grid.x]
n = 40
[fluid.grid.y]
n = 20
[fluid.boundary]
x_lo = { kind = "periodic" }
x_hi = { kind = "periodic" }
y_lo = { kind = "wall" }
y_hi = { kind = "wall" }
[particles]
density = 2650.0
drag = "di_felice"
buoyancy = true
[particles.collisions]
e = 0.9
mu = 0.4
tc = 1.0e-6
contact_speed = 0.085
contact_iterations = 100
[coupling]
mode = "four_way"
[[particles.init]]
kind = "lattice"
count = 234
diameter = 4.0e-4
spacing = 4.1e-4
jitter = 0.5
lo = [0.0, 0.0, 0.0]
hi = [0.016, 0.0026, 4.0e-4]
)";

}  // namespace

TEST_CASE("stability: a bed under a fast fluid (sheet flow) is carried downstream, nothing overlaps or escapes") {
  const CaseParams p = read_case_string(sheet_case, "sheet_flow.toml");
  Scene s = build_scene(p);
  REQUIRE(s.coupled());
  REQUIRE(s.particles.size() == 234);
  double y_mean0 = 0.0;
  for (std::size_t i = 0; i < s.particles.size(); ++i) y_mean0 += s.particles.position(i).y;
  y_mean0 /= static_cast<double>(s.particles.size());
  const RunSummary sum = run_scene(s, RunOptions{});
  const std::size_t n = s.particles.size();
  double ux = 0.0, y_mean = 0.0, y_min = 1.0, y_max = 0.0;
  bool finite = true;
  for (std::size_t i = 0; i < n; ++i) {
    const Vec3d x = s.particles.position(i), u = s.particles.velocity(i);
    finite = finite && std::isfinite(x.x) && std::isfinite(x.y) && std::isfinite(u.x) && std::isfinite(u.y);
    ux += u.x;
    y_mean += x.y;
    y_min = std::min(y_min, x.y - 2.0e-4);
    y_max = std::max(y_max, x.y + 2.0e-4);
  }
  ux /= static_cast<double>(n);
  y_mean /= static_cast<double>(n);
  MESSAGE("mean grain velocity " << ux << " m/s, mean height " << y_mean << " m (from " << y_mean0
                                 << "), lowest edge " << y_min << ", highest " << y_max << ", overlap "
                                 << sum.max_overlap);
  CHECK(n == 234);   // none lost
  CHECK(finite);
  CHECK(y_min >= 0.0);      // no grain through the floor
  CHECK(y_max <= 0.008);    // nor through the lid
  CHECK(sum.max_overlap < 1e-9);   // the engine's round-off floor, as in the other bed tests
  // The flow carries the bed: its mean velocity is a sizeable part of the bulk velocity (a resting
  // bed would have ~0; the grains near the floor lag behind the fluid).
  CHECK(ux > 0.05);
  CHECK(ux < 0.5);
  // Gravity keeps it a bed near the floor: its mean height stays within the lower half.
  CHECK(y_mean < 0.004);
  REQUIRE(sum.coupling);
  // Momentum exchanged, fluid side + particle side: round-off (coupler's conservation).
  CHECK(sum.coupling->max_exchange_mismatch < 1e-12);
}
