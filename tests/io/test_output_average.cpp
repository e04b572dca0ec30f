// Time-averaged fluid fields in the output ([fluid.average]): a shortened cases/seed_fluid_only
// (the fluid-only loop, k-epsilon) and cases/sudden_expansion (the coupled loop) with a window
// over the second half of the run. Checked: snapshots before the window has begun hold no means,
// later ones hold velocity_mean (cells, 3), pressure_mean, alpha_f_mean, k_mean, mu_t_mean (cells)
// and the span averaged as attributes; fluid.xmf lists the means only for those members; the
// summary reports the window and the mean velocity's reattachment length (a key, null when the
// mean flow has no recirculation); without [fluid.average] nothing of it is written.
#include <doctest/doctest.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <hdf5.h>

#include "solver/io/case_file.hpp"
#include "solver/scene.hpp"
#include "solver/stepper.hpp"
#include "tests/support/hdf5_read.hpp"
#include "tests/support/temp_dir.hpp"

using namespace sluice;
using namespace sluice::testing;

namespace {

std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

bool has(const std::string& s, const std::string& part) { return s.find(part) != std::string::npos; }

CaseParams shortened(const char* name, int steps, bool average) {
  CaseParams p = read_case_file(std::string(SLUICE_SOURCE_DIR) + "/cases/" + name + "/case.toml");
  p.run.t_end = steps * p.run.dt;
  p.run.output_interval = 0.25 * p.run.t_end;   // snapshots at 0, 1/4, 1/2, 3/4 and 1 of the run
  if (average) p.fluid->average = fluid::AverageWindow{0.5 * p.run.t_end, p.run.t_end};
  return p;
}

}  // namespace

TEST_CASE("output, average: the means are in the snapshots from the window's start on, with the right shape") {
  CaseParams p = shortened("seed_fluid_only", 12, true);
  Scene s = build_scene(p);
  testing::TempDir dir("avg_fluid");
  RunOptions opt;
  opt.output_dir = dir.path() / "out";
  const RunSummary sum = run_scene(s, opt);
  REQUIRE(sum.snapshots == 5);
  const auto n = static_cast<std::size_t>(s.fluid_solver->grid().cells());
  for (int k = 0; k < 5; ++k) {
    CAPTURE(k);
    const auto file = *opt.output_dir / fmt::format("snapshot_{:06d}.h5", k);
    const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    REQUIRE(f >= 0);
    const bool begun = k >= 3;   // t = 9 dt and 12 dt are past the window's start 6 dt
    for (const char* name : {"/fluid/velocity_mean", "/fluid/pressure_mean", "/fluid/alpha_f_mean", "/fluid/k_mean",
                             "/fluid/mu_t_mean"}) {
      CAPTURE(name);
      REQUIRE((H5Lexists(f, name, H5P_DEFAULT) > 0) == begun);
      if (!begun) continue;
      const auto dims = dims_of(f, name);
      const bool vector = std::string(name) == "/fluid/velocity_mean";
      REQUIRE(dims.size() == (vector ? 2u : 1u));
      CHECK(dims[0] == n);
      if (vector) CHECK(dims[1] == 3);
    }
    if (begun) {
      const hid_t g = H5Gopen2(f, "/fluid", H5P_DEFAULT);
      CHECK(attribute<double>(g, "average_start", H5T_NATIVE_DOUBLE) == doctest::Approx(6 * p.run.dt).scale(0));
      CHECK(attribute<double>(g, "average_end", H5T_NATIVE_DOUBLE) == doctest::Approx((k == 3 ? 9 : 12) * p.run.dt).scale(0));
      // A 2D mean velocity has w = 0; alpha_f without particles is 1.
      const auto u = read<double>(f, "/fluid/velocity_mean", H5T_NATIVE_DOUBLE, 3 * n);
      const auto a = read<double>(f, "/fluid/alpha_f_mean", H5T_NATIVE_DOUBLE, n);
      for (std::size_t c = 0; c < n; ++c) {
        CHECK(u[3 * c + 2] == 0.0);
        CHECK(a[c] == doctest::Approx(1.0));
      }
      H5Gclose(g);
    }
    H5Fclose(f);
  }
  const std::string xmf = slurp(*opt.output_dir / "fluid.xmf");
  CHECK(!has(xmf, "snapshot_000002.h5:/fluid/velocity_mean"));
  CHECK(has(xmf, "snapshot_000003.h5:/fluid/velocity_mean"));
  CHECK(has(xmf, "snapshot_000004.h5:/fluid/mu_t_mean"));
  REQUIRE(sum.fluid);
  REQUIRE(sum.fluid->average_window);
  CHECK((*sum.fluid->average_window)[0] == doctest::Approx(6 * p.run.dt).scale(0));
  CHECK((*sum.fluid->average_window)[1] == doctest::Approx(12 * p.run.dt).scale(0));
  const std::string json = slurp(*opt.output_dir / "summary.json");
  CHECK(has(json, "\"average\": {\"start\": "));
  CHECK(has(json, "\"mean_reattachment_length\": "));
  CHECK(has(slurp(*opt.output_dir / "summary.txt"), "average    fluid fields over t in ["));
}

TEST_CASE("output, average: the coupled loop averages too, and without [fluid.average] nothing is written") {
  for (const bool average : {true, false}) {
    CAPTURE(average);
    CaseParams p = shortened("sudden_expansion", 4, average);
    p.collision_statistics = false;
    p.trajectories = {};
    Scene s = build_scene(p);
    testing::TempDir dir("avg_coupled");
    RunOptions opt;
    opt.output_dir = dir.path() / "out";
    const RunSummary sum = run_scene(s, opt);
    REQUIRE(sum.fluid);
    CHECK(sum.fluid->average_window.has_value() == average);
    if (!average) CHECK(!sum.fluid->mean_reattachment_length);
    const std::string json = slurp(*opt.output_dir / "summary.json");
    CHECK(has(json, average ? "\"average\": {\"start\": " : "\"average\": null, \"mean_reattachment_length\": null"));
    const auto file = *opt.output_dir / fmt::format("snapshot_{:06d}.h5", sum.snapshots - 1);
    const hid_t f = H5Fopen(file.string().c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    REQUIRE(f >= 0);
    CHECK((H5Lexists(f, "/fluid/alpha_f_mean", H5P_DEFAULT) > 0) == average);
    if (average) {
      // With particles alpha_f < 1 somewhere, and the mean lies within the instantaneous range.
      const auto n = static_cast<std::size_t>(s.fluid_solver->grid().cells());
      const auto a = read<double>(f, "/fluid/alpha_f_mean", H5T_NATIVE_DOUBLE, n);
      double lo = 1.0;
      for (const double x : a) {
        CHECK(x <= 1.0 + 1e-12);
        lo = std::min(lo, x);
      }
      CHECK(lo < 0.99);
    }
    H5Fclose(f);
  }
}
