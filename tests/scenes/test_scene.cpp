// Scene composition: what a case leaves off does not exist (no angular velocity without friction,
// no collision engine without collisions), the law choices land in the right variant alternative,
// and buoyancy is g (1 - rho_f/rho_p).
#include <doctest/doctest.h>

#include <algorithm>

#include "solver/io/case_file.hpp"
#include "solver/scene.hpp"
#include "solver/stepper.hpp"

using namespace sluice;

namespace {
const std::string base = R"([run]
t_end = 0.01
dt = 0.001

[domain]
lo = [0, 0, 0]
hi = [0.01, 0.01, 0.01]
WALL

[gravity]
acceleration = [0, -9.81, 0]

FLUID

[particles]
density = 2500
PARTICLES

[[particles.init]]
kind = "random"
count = 50
diameter = 0.001
)";

Scene scene_of(const std::string& wall, const std::string& fluid, const std::string& particles) {
  std::string t = base;
  t.replace(t.find("WALL"), 4, wall);
  t.replace(t.find("FLUID"), 5, fluid);
  t.replace(t.find("PARTICLES"), 9, particles);
  return build_scene(read_case_string(t, "scene.toml"));
}

bool has_field(const Scene& s, const std::string& name) {
  const auto f = s.particles.field_names();
  return std::find(f.begin(), f.end(), name) != f.end();
}
}  // namespace

TEST_CASE("scene: collisions off -> no engine; frictionless -> no angular velocity") {
  const Scene s = scene_of("", "", "");
  CHECK(!s.has_collision_engine());
  CHECK(!s.particles.fields().omega);
  CHECK(!has_field(s, "angular_velocity"));
  CHECK(s.particles.omega[0].capacity() == 0);  // not allocated at all
  CHECK(!s.particles.fields().fluid_at_p);
  CHECK(std::holds_alternative<drag::NoDrag>(s.drag));
  CHECK(s.particles.size() == 50);
}

TEST_CASE("scene: collisions on -> an engine; friction (particle or wall) -> angular velocity") {
  const Scene a = scene_of("", "", "[particles.collisions]\ne = 0.8");
  CHECK(a.has_collision_engine());
  CHECK(!a.particles.fields().omega);  // mu defaults to 0
  CHECK(a.collisions->params().pp.e == 0.8);
  CHECK(a.collisions->params().rho_p == 2500.0);

  const Scene b = scene_of("", "", "[particles.collisions]\ne = 0.8\nmu = 0.3");
  CHECK(b.particles.fields().omega);
  CHECK(has_field(b, "angular_velocity"));

  const Scene c = scene_of("[domain.wall]\ne = 0.7\nmu = 0.2", "", "");
  CHECK(!c.has_collision_engine());
  CHECK(c.particles.fields().omega);  // wall friction spins spheres in free flight too
  CHECK(c.domain.wall.e == 0.7);
}

TEST_CASE("scene: fluid, drag law, integrator and buoyancy") {
  const std::string water = "[fluid]\ndensity = 1000\nviscosity = 1e-3";
  const Scene s = scene_of("", water, "drag = \"di_felice\"\nintegrator = \"explicit_euler\"");
  CHECK(s.has_fluid);
  CHECK(std::holds_alternative<drag::DiFelice>(s.drag));
  CHECK(std::holds_alternative<integrate::ExplicitEuler>(s.integrator));
  CHECK(s.buoyancy);  // on by default with a fluid
  CHECK(s.kick.accel.y == doctest::Approx(-9.81 * (1.0 - 1000.0 / 2500.0)).epsilon(1e-15));
  CHECK(s.fluid.rho_f == 1000.0);
  CHECK(!s.particles.fields().fluid_at_p);  // quiescent fluid: no per-particle fluid arrays

  const Scene n = scene_of("", water, "drag = \"stokes\"\nbuoyancy = false");
  CHECK(std::holds_alternative<drag::Stokes>(n.drag));
  CHECK(std::holds_alternative<integrate::Exponential>(n.integrator));
  CHECK(n.kick.accel.y == -9.81);
}

TEST_CASE("scene: memory estimate and description say what is on") {
  const Scene s = scene_of("", "", "[particles.collisions]\ne = 0.8");
  CHECK(s.memory_estimate() > s.particles.bytes());  // the engine counts
  const std::string d = s.describe();
  CHECK(d.find("collisions  on") != std::string::npos);
  CHECK(d.find("fluid       off") != std::string::npos);
  CHECK(d.find("particles   50") != std::string::npos);
  CHECK(s.step_count() == 10);
}

TEST_CASE("scene: a run without an output folder writes nothing and counts its steps") {
  Scene s = scene_of("", "", "");
  const Vec3d x0 = s.particles.position(0);
  const RunSummary sum = run_scene(s, RunOptions{});
  CHECK(sum.steps == 10);
  CHECK(sum.snapshots == 0);
  // Free fall in vacuum from rest (unless a wall is hit): y drops by g t^2 / 2 exactly for KDK.
  if (x0.y - 0.5 * 9.81 * 1e-4 > 5e-4) CHECK(s.particles.x[1][0] == doctest::Approx(x0.y - 0.5 * 9.81 * 1e-4).epsilon(1e-12).scale(0));
}
