// The coupled scene of the restart tests (tests/io/test_restart.cpp, tests/trust): particles in a
// solved fluid, four-way, collisions with TC clocks, buoyancy with the implicit pressure drag,
// BDF2, two particle substeps, a time average whose end follows t_end, trajectories and collision
// records; 12 steps of 1 ms.
#pragma once

#include <string>

namespace sluice::testing {

/// The case file text, with `name` as its [name].
inline std::string coupled_restart_case(const std::string& name) {
  return "format = 1\nname = \"" + name + "\"\n" + R"([run]
t_end = 0.012
dt = 1.0e-3
output_interval = 0.004
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.004, 0.008, 0.004]
[domain.wall]
e = 0.5
mu = 0.4
[gravity]
acceleration = [0.0, -9.81, 0.0]
[fluid]
density = 1000.0
viscosity = 1.0e-3
[fluid.grid.x]
n = 3
[fluid.grid.y]
n = 6
[fluid.grid.z]
n = 3
[fluid.solver]
max_outer = 40
time_scheme = "bdf2"
[fluid.average]
start = 0.003
[particles]
density = 2650.0
drag = "di_felice"
buoyancy = true
[particles.collisions]
e = 0.5
mu = 0.4
tc = 2.0e-3
[coupling]
mode = "four_way"
substeps = 2
[[particles.init]]
kind = "random"
count = 60
diameter = 8.0e-4
random_speed = 0.2
[trajectories]
sources = [1]
every = 3
)";
}

}  // namespace sluice::testing
