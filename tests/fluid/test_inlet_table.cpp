// Tabulated inlet profile (issue 3: "velocity inlet with a profile (uniform, parabolic, the 1/7
// power law of the seed scene, or a table)").
//  * the law: linear between the rows, exact at the rows, zero outside the table;
//  * a channel whose inlet table samples the parabola at the inlet face centres runs bitwise like
//    the parabolic inlet (the table is exact at its rows: the same face velocities, the same
//    arithmetic after them);
//  * the parser reads `profile = "table"` and refuses malformed tables with the key and the row.
#include <doctest/doctest.h>

#include "kernels/fluid/inlet_profile.hpp"
#include "solver/fluid/fluid_solver.hpp"
#include "solver/io/case_file.hpp"
#include "tests/fluid/scenes.hpp"
#include "tests/support/case_diagnostics.hpp"

using namespace sluice;

TEST_CASE("fluid: table inlet profile, the law") {
  const double ys[] = {0.0, 1.0, 3.0};
  const double us[] = {1.0, 3.0, 2.0};
  CHECK(fluid::table_profile(0.0, ys, us, 3) == 1.0);
  CHECK(fluid::table_profile(1.0, ys, us, 3) == 3.0);
  CHECK(fluid::table_profile(3.0, ys, us, 3) == 2.0);
  CHECK(fluid::table_profile(0.5, ys, us, 3) == 2.0);
  CHECK(fluid::table_profile(2.0, ys, us, 3) == 2.5);
  CHECK(fluid::table_profile(-1e-12, ys, us, 3) == 0.0);
  CHECK(fluid::table_profile(3.0 + 1e-12, ys, us, 3) == 0.0);
}

TEST_CASE("fluid: a table sampling the parabola at the face centres runs bitwise like the parabolic inlet") {
  using namespace fluid;
  FluidParams p = fluid::testing::box(2, {12, 8, 1}, {0.3, 0.1, 0.01});
  p.rho = 1.0;
  p.mu = 1e-3;
  p.dt = 0.05;
  p.max_outer = 5;
  p.boundary[0].kind = BoundaryKind::inlet;
  p.boundary[0].inlet.profile = InletProfile::parabolic;
  p.boundary[0].inlet.axis = 1;
  p.boundary[0].inlet.span_lo = 0.0;
  p.boundary[0].inlet.span_hi = 0.1;
  p.boundary[0].inlet.u_ref = 0.2;
  p.boundary[1].kind = BoundaryKind::outflow;
  FluidParams q = p;
  InletParams& t = q.boundary[0].inlet;
  t.profile = InletProfile::table;
  const Grid g = Grid::from_params(p);
  for (int j = 0; j < g.n(1); ++j) {
    t.table_pos.push_back(g.centre(1, j));
    t.table_u.push_back(parabolic_profile(g.centre(1, j), 0.0, 0.1, 0.2));
  }
  FluidSolver a(p), b(q);
  for (int s = 0; s < 4; ++s) {
    (void)a.step();
    (void)b.step();
  }
  bool same = true;
  for (std::size_t c = 0; c < a.fields().p.size(); ++c)
    same = same && a.fields().u[0][c] == b.fields().u[0][c] && a.fields().u[1][c] == b.fields().u[1][c] &&
           a.fields().p[c] == b.fields().p[c];
  CHECK(same);
  CHECK(a.fields().u[0][static_cast<std::size_t>(g.index(11, 4, 0))] > 0.1);   // the flow got through
}

TEST_CASE("fluid: table inlet in the case file") {
  const std::string base = R"(
format = 1
[run]
t_end = 0.1
dt = 0.01
[domain]
lo = [0.0, 0.0, 0.0]
hi = [0.3, 0.1, 0.01]
planar = true
[fluid]
density = 1.0
viscosity = 1e-3
[fluid.solver]
max_outer = 5
[fluid.grid.x]
n = 12
[fluid.grid.y]
n = 8
[fluid.boundary]
x_lo = { kind = "inlet", profile = "table", axis = "y", table = [[0.0, 0.0], [0.05, 0.3], [0.1, 0.0]] }
x_hi = { kind = "outflow" }
y_lo = { kind = "wall" }
y_hi = { kind = "wall" }
)";
  const CaseParams ok = read_case_string(base, "table.toml");
  const fluid::InletParams& in = ok.fluid->solver->boundary[0].inlet;
  CHECK(in.profile == fluid::InletProfile::table);
  CHECK(in.table_pos == std::vector<double>{0.0, 0.05, 0.1});
  CHECK(in.table_u == std::vector<double>{0.0, 0.3, 0.0});
  const auto bad = [&](const std::string& from, const std::string& to, const std::string& key, const std::string& what) {
    const auto d = sluice::testing::find(sluice::testing::errors_of(sluice::testing::replace(base, from, to)), key);
    CHECK(d.line == 20);   // the x_lo line of the text above
    CHECK(d.message.find(what) != std::string::npos);
  };
  bad("[0.05, 0.3], [0.1, 0.0]", "[0.05, 0.3], [0.04, 0.0]", "fluid.boundary.x_lo.table", "increase strictly");
  bad("[0.05, 0.3], [0.1, 0.0]", "[0.05, -0.3], [0.1, 0.0]", "fluid.boundary.x_lo.table", "velocity >= 0");
  bad("[0.05, 0.3], [0.1, 0.0]", "[0.05], [0.1, 0.0]", "fluid.boundary.x_lo.table", "row 2");
  bad("table = [[0.0, 0.0], [0.05, 0.3], [0.1, 0.0]]", "table = [[0.0, 0.0]]", "fluid.boundary.x_lo.table", "at least two");
  bad("axis = \"y\",", "axis = \"y\", u_ref = 1.0,", "fluid.boundary.x_lo.u_ref", "table");
}
