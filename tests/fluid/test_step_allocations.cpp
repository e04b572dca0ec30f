// The transient fluid step allocates no heap memory once it has run: the seed fluid-only case
// (k-epsilon, QUICK, Van Leer, PISO, direct pressure solve with a kept operator) is stepped a few
// times, then malloc is counted over further steps in which the operator is kept. (A step that
// sets the operator up may allocate inside CHOLMOD's factorisation.)
// tests/support/count_allocations.hpp counts (not in sanitizer builds).
#include <doctest/doctest.h>

#include <string>

#include "solver/fluid/fluid_solver.hpp"
#include "solver/io/case_file.hpp"
#include "tests/support/count_allocations.hpp"

using namespace sluice;
using namespace sluice::fluid;
using sluice::testing::g_allocations;
using sluice::testing::g_counting;

TEST_CASE("fluid: a transient PISO step allocates nothing after the first steps") {
  const CaseParams c = read_case_file(std::string(SLUICE_SOURCE_DIR) + "/cases/seed_fluid_only/case.toml");
  REQUIRE(c.fluid);
  REQUIRE(c.fluid->solver);
  FluidParams p = *c.fluid->solver;
  REQUIRE(p.pressure_matrix_tolerance > 0.0);
  FluidSolver s(p);
  for (int k = 0; k < 3; ++k) (void)s.step();
  const long setups = s.pressure_operator_setups();
  g_allocations = 0;
  g_counting = true;
  for (int k = 0; k < 5; ++k) (void)s.step();
  g_counting = false;
  REQUIRE(s.pressure_operator_setups() == setups);   // the steps counted kept the operator
#if SLUICE_COUNT_MALLOC
  CHECK(g_allocations.load() == 0);
#endif
  CHECK(s.time() > 0.0);
}
