// Failure detection (solver/failure.hpp): the first bad particle or fluid cell is named with the
// step, the time and the quantity; a sound state gives no message.
#include <doctest/doctest.h>

#include <limits>
#include <string>

#include "solver/failure.hpp"
#include "solver/io/case_file.hpp"
#include "solver/scene.hpp"

using namespace sluice;

namespace {

const double not_a_number = std::numeric_limits<double>::quiet_NaN();

ParticleStore three_particles() {
  ParticleStore s(FieldSet{true, false});
  for (int i = 0; i < 3; ++i) s.push_back(10 + i, {0.2 + 0.2 * i, 0.5, 0.5}, {0.0, -1.0, 0.0}, 0.01, {0.0, 0.0, 1.0});
  return s;
}

}  // namespace

TEST_CASE("failure: particles: a non-finite value or a centre beyond a wall is named; periodic axes are no walls") {
  Domain dom;   // the unit box, walls on every axis
  ParticleStore s = three_particles();
  CHECK(particle_failure(s, dom, 7, 0.07) == "");

  SUBCASE("non-finite velocity") {
    s.u[1][1] = not_a_number;
    CHECK(particle_failure(s, dom, 7, 0.07) == "step 7 (t = 0.07 s): particle id 11 has a non-finite velocity [0, nan, 0] m/s");
  }
  SUBCASE("non-finite angular velocity") {
    s.omega[2][2] = std::numeric_limits<double>::infinity();
    CHECK(particle_failure(s, dom, 7, 0.07) ==
          "step 7 (t = 0.07 s): particle id 12 has a non-finite angular velocity [0, 0, inf] rad/s");
  }
  SUBCASE("through a wall, and the first one by store index") {
    s.x[0][2] = 1.25;
    s.x[1][1] = -0.5;
    CHECK(particle_failure(s, dom, 3, 0.5) ==
          "step 3 (t = 0.5 s): particle id 11 left the domain through the y-lo wall: its centre is at [0.4, -0.5, 0.5] m, "
          "y = -0.5 m outside [0, 1]");
    dom.axis[1] = AxisKind::periodic;   // mid-drift positions may lie outside on a periodic axis
    CHECK(particle_failure(s, dom, 3, 0.5) ==
          "step 3 (t = 0.5 s): particle id 12 left the domain through the x-hi wall: its centre is at [1.25, 0.5, 0.5] m, "
          "x = 1.25 m outside [0, 1]");
  }
}

TEST_CASE("failure: fluid: the first cell with a non-finite field is named by its indices, centre and quantity") {
  const CaseParams params = read_case_string(R"(format = 1
[run]
t_end = 0.01
dt = 0.001
[domain]
lo = [0.0, 0.0, 0.0]
hi = [1.0, 1.0, 0.1]
planar = true
[fluid]
density = 1.0
viscosity = 0.01
[fluid.grid.x]
n = 4
[fluid.grid.y]
n = 2
[fluid.boundary]
y_hi = { kind = "wall", velocity = [1.0, 0.0, 0.0] }
)",
                                             "failure.toml");
  Scene sc = build_scene(params);
  REQUIRE(sc.fluid_solver);
  fluid::FluidSolver& fs = *sc.fluid_solver;
  CHECK(fluid_failure(fs, 2, 0.002) == "");
  fs.fields().p[6] = not_a_number;   // cell (2, 1)
  CHECK(fluid_failure(fs, 2, 0.002) ==
        "step 2 (t = 0.002 s): the fluid cell (2, 1, 0) centred at [0.625, 0.75, 0.05] m has a non-finite pressure [Pa]: nan");
  fs.fields().u[0][5] = -std::numeric_limits<double>::infinity();   // cell (1, 1), before it
  CHECK(fluid_failure(fs, 2, 0.002) ==
        "step 2 (t = 0.002 s): the fluid cell (1, 1, 0) centred at [0.375, 0.75, 0.05] m has a non-finite velocity (x) "
        "[m/s]: -inf");
}
