// Time averages of the fluid fields (solver/fluid/field_average.hpp) against exact integrals: a
// constant field averages to itself, a field linear in time to its value at the window's midpoint
// (the trapezoidal rule is exact for it, also for window bounds between time levels), and levels
// whose steps lie outside the window contribute nothing. The fields are written directly into a
// small solver's arrays, one set per time level; no fluid step is solved.
#include <doctest/doctest.h>

#include <cmath>

#include "solver/fluid/field_average.hpp"
#include "solver/fluid/fluid_solver.hpp"

using namespace sluice;
using namespace sluice::fluid;

namespace {

/// 4 x 3 cells, 2D laminar or 3D k-epsilon.
FluidParams small(bool three_d) {
  FluidParams p;
  p.dim = three_d ? 3 : 2;
  p.axes[0] = {4, 0.0, 1.0};
  p.axes[1] = {3, 0.0, 0.5};
  p.axes[2] = {2, 0.0, 0.2};
  p.depth = 0.1;
  if (three_d) p.turbulence = TurbulenceModel::k_epsilon;
  return p;
}

constexpr AveragedField every_field[] = {AveragedField::u, AveragedField::v,       AveragedField::w, AveragedField::p,
                                         AveragedField::alpha_f, AveragedField::k, AveragedField::mu_t};

/// Every averaged field of cell c at time t: a_f(c) + b_f(c) t (b = 0: constant). k and mu_t (3D)
/// keep the model's initial values, constant since no step is solved.
double value(AveragedField f, std::size_t c, double t, double slope) {
  const double a = 1.0 + 0.5 * static_cast<double>(f) + 0.125 * static_cast<double>(c);
  const double b = slope * (static_cast<double>(f) - 2.0 + 0.25 * static_cast<double>(c));
  return a + b * t;
}

void set_fields(FluidSolver& s, double t, double slope) {
  FluidFields& f = s.fields();
  for (std::size_t c = 0; c < f.p.size(); ++c) {
    for (int d = 0; d < s.grid().dim(); ++d)
      f.u[static_cast<std::size_t>(d)][c] = value(static_cast<AveragedField>(d), c, t, slope);
    f.p[c] = value(AveragedField::p, c, t, slope);
    f.alpha[c] = value(AveragedField::alpha_f, c, t, slope);
  }
}

/// Samples levels 0 .. last of a run with steps dt to t_end, the fields of level k set by `fields(t_k)`.
template <class SetFields>
void run(FieldAverage& avg, FluidSolver& s, double dt, double t_end, std::uint64_t last, SetFields fields) {
  for (std::uint64_t k = 0; k <= last; ++k) {
    fields(std::min(t_end, static_cast<double>(k) * dt));
    avg.sample(s, k);
  }
}

}  // namespace

TEST_CASE("field average: a constant field averages to itself, every field, 2D and 3D k-epsilon") {
  for (const bool three_d : {false, true}) {
    CAPTURE(three_d);
    FluidSolver s(small(three_d));
    const auto* ke = std::get_if<KEpsilon>(&s.turbulence());
    REQUIRE((ke != nullptr) == three_d);
    FieldAverage avg(s, {0.3, 0.7}, 0.1, 1.0);
    CHECK(avg.has(AveragedField::w) == three_d);
    CHECK(avg.has(AveragedField::k) == three_d);
    CHECK(avg.has(AveragedField::mu_t) == three_d);
    CHECK(avg.has(AveragedField::alpha_f));
    run(avg, s, 0.1, 1.0, 10, [&](double t) { set_fields(s, t, 0.0); });
    REQUIRE(avg.has_data());
    CHECK(avg.averaged_from() == doctest::Approx(0.3).epsilon(1e-15).scale(0));
    CHECK(avg.averaged_to() == doctest::Approx(0.7).epsilon(1e-15).scale(0));
    CellArray m;
    for (const AveragedField f : every_field) {
      if (!avg.has(f)) continue;
      CAPTURE(static_cast<int>(f));
      avg.mean(f, m);
      REQUIRE(m.size() == s.fields().p.size());
      for (std::size_t c = 0; c < m.size(); ++c) {
        const double want = f == AveragedField::mu_t ? ke->eddy_viscosity()[c]
                            : f == AveragedField::k  ? ke->k()[c]
                                                     : value(f, c, 0.0, 0.0);
        CHECK(m[c] == doctest::Approx(want).epsilon(1e-14).scale(0));
      }
    }
  }
}

TEST_CASE("field average: a field linear in time averages to its value at the window's midpoint") {
  FluidSolver s(small(false));
  struct Window {
    double start, end;
  };
  // On step boundaries, between time levels, inside one step, and up to t_end (end = infinity).
  for (const Window w : {Window{0.2, 0.8}, Window{0.25, 0.75}, Window{0.03, 0.97}, Window{0.42, 0.47}, Window{0.35, INFINITY}}) {
    CAPTURE(w.start);
    CAPTURE(w.end);
    FieldAverage avg(s, {w.start, w.end}, 0.1, 1.0);
    run(avg, s, 0.1, 1.0, 10, [&](double t) { set_fields(s, t, 3.0); });
    const double end = std::min(w.end, 1.0), mid = 0.5 * (w.start + end);
    CHECK(avg.averaged_from() == doctest::Approx(w.start).epsilon(1e-15).scale(0));
    CHECK(avg.averaged_to() == doctest::Approx(end).epsilon(1e-15).scale(0));
    CellArray m;
    for (const AveragedField f : {AveragedField::u, AveragedField::v, AveragedField::p, AveragedField::alpha_f}) {
      avg.mean(f, m);
      for (std::size_t c = 0; c < m.size(); ++c) CHECK(m[c] == doctest::Approx(value(f, c, mid, 3.0)).epsilon(1e-13));
    }
  }
  SUBCASE("the mean so far, mid-window, is that of the span averaged so far") {
    FieldAverage avg(s, {0.2, 0.9}, 0.1, 1.0);
    run(avg, s, 0.1, 1.0, 6, [&](double t) { set_fields(s, t, 3.0); });
    CHECK(avg.averaged_to() == doctest::Approx(0.6).epsilon(1e-15).scale(0));
    CellArray m;
    avg.mean(AveragedField::p, m);
    for (std::size_t c = 0; c < m.size(); ++c) CHECK(m[c] == doctest::Approx(value(AveragedField::p, c, 0.4, 3.0)).epsilon(1e-13));
  }
}

TEST_CASE("field average: steps outside the window contribute nothing") {
  FluidSolver s(small(false));
  // Window [0.3, 0.6] on step boundaries: levels 3..6 carry the field, every other level 1e6.
  FieldAverage avg(s, {0.3, 0.6}, 0.1, 1.0);
  for (std::uint64_t k = 0; k <= 10; ++k) {
    const bool inside = k >= 3 && k <= 6;
    FluidFields& f = s.fields();
    for (std::size_t c = 0; c < f.p.size(); ++c) f.p[c] = inside ? value(AveragedField::p, c, 0.0, 0.0) : 1.0e6;
    avg.sample(s, k);
    CHECK(avg.has_data() == (k >= 4));   // the window has begun once a step inside it is done
  }
  CellArray m;
  avg.mean(AveragedField::p, m);
  for (std::size_t c = 0; c < m.size(); ++c) CHECK(m[c] == doctest::Approx(value(AveragedField::p, c, 0.0, 0.0)).epsilon(1e-14));
  SUBCASE("levels out of order, an empty window, and means before the window are refused") {
    FieldAverage a2(s, {0.3, 0.6}, 0.1, 1.0);
    CHECK_THROWS_AS(a2.sample(s, 1), std::logic_error);
    a2.sample(s, 0);
    CHECK_THROWS_AS(a2.mean(AveragedField::p, m), std::logic_error);
    CHECK_THROWS_AS(FieldAverage(s, {1.0, 2.0}, 0.1, 1.0), std::invalid_argument);
  }
}
