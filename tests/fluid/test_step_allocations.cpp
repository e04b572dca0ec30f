// The transient fluid step allocates no heap memory once it has run: the seed fluid-only case
// (k-epsilon, QUICK, Van Leer, PISO, direct pressure solve with a kept operator) is stepped a few
// times, then malloc is counted over further steps in which the operator is kept. (A step that
// sets the operator up may allocate inside CHOLMOD's factorisation.) The count comes from
// interposing malloc and its kin in this test executable (glibc's __libc_* entry points);
// sanitizer builds interpose malloc themselves, so there the test only runs the steps.
#include <doctest/doctest.h>

#include <atomic>
#include <cstddef>
#include <string>

#include "solver/fluid/fluid_solver.hpp"
#include "solver/io/case_file.hpp"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SLUICE_COUNT_MALLOC 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define SLUICE_COUNT_MALLOC 0
#endif
#endif
#ifndef SLUICE_COUNT_MALLOC
#define SLUICE_COUNT_MALLOC 1
#endif

namespace {
std::atomic<long> g_allocations{0};
std::atomic<bool> g_counting{false};
inline void count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1, std::memory_order_relaxed);
}
}  // namespace

#if SLUICE_COUNT_MALLOC
extern "C" {
void* __libc_malloc(std::size_t);
void* __libc_calloc(std::size_t, std::size_t);
void* __libc_realloc(void*, std::size_t);
void* __libc_memalign(std::size_t, std::size_t);
void* malloc(std::size_t n) {
  count();
  return __libc_malloc(n);
}
void* calloc(std::size_t m, std::size_t n) {
  count();
  return __libc_calloc(m, n);
}
void* realloc(void* p, std::size_t n) {
  count();
  return __libc_realloc(p, n);
}
void* aligned_alloc(std::size_t a, std::size_t n) {
  count();
  return __libc_memalign(a, n);
}
int posix_memalign(void** p, std::size_t a, std::size_t n) {
  count();
  *p = __libc_memalign(a, n);
  return *p ? 0 : 12;   // ENOMEM
}
}
#endif

using namespace sluice;
using namespace sluice::fluid;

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
