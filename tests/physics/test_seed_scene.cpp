// A quick version of the seed scene (cases/sudden_expansion, issue 4 "Validation"): the paper's
// case file, run for its first 30 fluid steps (3 ms) instead of 882. Checked: no particle lost
// or created, no overlap beyond the engine's round-off tolerance (checked by brute force over all
// pairs, not only by the engine's own report), every fluid field finite (k, epsilon positive), the
// coupling's momentum exchange equal on both sides to round-off, and the 100 start-up particles
// carried downstream by the jet.
#include <doctest/doctest.h>

#include <cmath>

#include "solver/io/case_file.hpp"
#include "solver/scene.hpp"
#include "solver/stepper.hpp"

using namespace sluice;

TEST_CASE("seed scene: a short run of cases/sudden_expansion stays physical") {
  CaseParams p = read_case_file(std::string(SLUICE_SOURCE_DIR) + "/cases/sudden_expansion/case.toml");
  p.run.t_end = 30 * p.run.dt;
  p.run.output_interval = 0.0;
  Scene s = build_scene(p);
  REQUIRE(s.coupled());
  REQUIRE(s.has_collision_engine());
  const std::size_t n0 = s.particles.size();
  REQUIRE(n0 == 3100);
  std::vector<double> x0(100);
  for (std::size_t i = 0; i < 100; ++i) {
    REQUIRE(s.particles.id[i] == i);
    x0[i] = s.particles.x[0][i];
    // Start-up particles carry the inlet's power-law velocity: 5 (1 - r/R)^(1/7) from 2.5 m/s at
    // y = 5.2 mm (r = 24.8 mm) to 5 m/s on the axis.
    CHECK(s.particles.u[0][i] > 2.4);
    CHECK(s.particles.u[0][i] <= 5.0);
  }

  const RunSummary sum = run_scene(s, RunOptions{});
  CHECK(sum.steps == 30);
  CHECK(s.particles.size() == n0);
  REQUIRE(sum.coupling);
  // Per step the exchange is a sum of ~3e4 weighted terms: 1e-12 relative is round-off with margin.
  CHECK(sum.coupling->max_exchange_mismatch < 1e-12);
  CHECK(sum.coupling->floored_steps == 0);

  // Overlap: the engine promises gap >= -eps with eps = 1e-9 d_min + 1e-12 L_max
  // (collision_engine.hpp); brute force over all pairs, minimum image along periodic x.
  const ParticleStore& q = s.particles;
  double worst = 0.0;
  for (std::size_t i = 0; i < q.size(); ++i)
    for (std::size_t j = i + 1; j < q.size(); ++j) {
      const Vec3d r = s.domain.separation(q.position(i), q.position(j));
      const double sigma = 0.5 * (q.d[i] + q.d[j]);
      worst = std::max(worst, sigma - std::sqrt(dot(r, r)));
    }
  CHECK(worst <= 1e-9 * 4e-4 + 1e-12 * 0.2);
  for (std::size_t i = 0; i < q.size(); ++i) {
    CHECK(std::isfinite(q.u[0][i]));
    CHECK(q.x[1][i] >= s.domain.lo.y + 0.5 * q.d[i] - 1e-12);
    CHECK(q.x[1][i] <= s.domain.hi.y - 0.5 * q.d[i] + 1e-12);
  }

  const fluid::FluidSolver& fs = *s.fluid_solver;
  const fluid::FluidFields& f = fs.fields();
  bool finite = true;
  for (std::size_t c = 0; c < f.p.size(); ++c)
    finite = finite && std::isfinite(f.p[c]) && std::isfinite(f.u[0][c]) && std::isfinite(f.u[1][c]) &&
             std::isfinite(f.alpha[c]) && f.alpha[c] > 0.0 && f.alpha[c] <= 1.0;
  CHECK(finite);
  REQUIRE(std::holds_alternative<fluid::KEpsilon>(fs.turbulence()));
  const auto& ke = std::get<fluid::KEpsilon>(fs.turbulence());
  bool positive = true;
  for (std::size_t c = 0; c < ke.k().size(); ++c)
    positive = positive && ke.k()[c] > 0.0 && ke.epsilon()[c] > 0.0 && std::isfinite(ke.k()[c]) &&
               std::isfinite(ke.epsilon()[c]);
  CHECK(positive);

  // Downstream: in 3 ms at ~4-5 m/s a start-up particle travels 12-15 mm unless slowed; ask for
  // each to have advanced and for the mean to be well beyond a few particle diameters.
  double mean = 0.0;
  int advanced = 0;
  for (std::size_t i = 0; i < 100; ++i) {
    const double dx = q.x[0][i] - x0[i];
    mean += dx / 100.0;
    if (dx > 0.0) ++advanced;
  }
  MESSAGE("start-up particles: mean x advance " << mean << " m; " << advanced << " of 100 advanced; pp collisions "
                                                << sum.pp_collisions << ", wall " << sum.wall_collisions);
  CHECK(advanced == 100);
  CHECK(mean > 5e-3);
}
