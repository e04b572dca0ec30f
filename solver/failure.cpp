// Failure detection: see failure.hpp.
#include "solver/failure.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>
#include <variant>
#include <vector>

#include <fmt/format.h>

#include "solver/particles/kick.hpp"

namespace sluice {

std::string particle_failure(const ParticleStore& p, const Domain& dom, std::uint64_t step, double t) {
  const std::size_t n = p.size();
  const bool rot = p.fields().omega;
  const auto bad = [&](std::size_t i) {
    for (int k = 0; k < 3; ++k) {
      const double x = p.x[k][i];
      if (!std::isfinite(x) || !std::isfinite(p.u[k][i]) || (rot && !std::isfinite(p.omega[k][i]))) return true;
      if (!dom.periodic(k) && (x < dom.lo[k] || x > dom.hi[k])) return true;
    }
    return false;
  };
  std::size_t first = n;
  if (n <= omp_threshold) {
    for (std::size_t i = 0; i < n && first == n; ++i)
      if (bad(i)) first = i;
  } else {
#pragma omp parallel for schedule(static) reduction(min : first)
    for (std::size_t i = 0; i < n; ++i)
      if (bad(i)) first = std::min(first, i);
  }
  if (first == n) return {};
  const std::size_t i = first;
  const std::string at = fmt::format("step {} (t = {:.6g} s): particle id {}", step, t, p.id[i]);
  const auto vec = [&](const std::array<DoubleArray, 3>& a) { return fmt::format("[{}, {}, {}]", a[0][i], a[1][i], a[2][i]); };
  const Vec3d x = p.position(i), u = p.velocity(i);
  if (!std::isfinite(x.x) || !std::isfinite(x.y) || !std::isfinite(x.z))
    return fmt::format("{} has a non-finite position {} m", at, vec(p.x));
  if (!std::isfinite(u.x) || !std::isfinite(u.y) || !std::isfinite(u.z))
    return fmt::format("{} has a non-finite velocity {} m/s", at, vec(p.u));
  for (int k = 0; k < 3; ++k)
    if (!dom.periodic(k) && (p.x[k][i] < dom.lo[k] || p.x[k][i] > dom.hi[k])) {
      const bool high = p.x[k][i] > dom.hi[k];
      return fmt::format("{} left the domain through the {}-{} wall: its centre is at {} m, {} = {} m outside [{}, {}]",
                         at, "xyz"[k], high ? "hi" : "lo", vec(p.x), "xyz"[k], p.x[k][i], dom.lo[k], dom.hi[k]);
    }
  return fmt::format("{} has a non-finite angular velocity {} rad/s", at, vec(p.omega));
}

std::string fluid_failure(const fluid::FluidSolver& fs, std::uint64_t step, double t) {
  const fluid::Grid& g = fs.grid();
  const fluid::FluidFields& f = fs.fields();
  // A fixed table of the checked fields: the check runs after every step and allocates nothing.
  struct Checked {
    const fluid::CellArray* a;
    const char* name;
  };
  static constexpr const char* velocity[3] = {"velocity (x) [m/s]", "velocity (y) [m/s]", "velocity (z) [m/s]"};
  std::array<Checked, 7> fields{};
  std::size_t m = 0;
  for (int d = 0; d < g.dim(); ++d) fields[m++] = {&f.u[static_cast<std::size_t>(d)], velocity[d]};
  fields[m++] = {&f.p, "pressure [Pa]"};
  fields[m++] = {&f.alpha, "alpha_f"};
  if (const auto* ke = std::get_if<fluid::KEpsilon>(&fs.turbulence())) {
    fields[m++] = {&ke->k(), "k [m^2/s^2]"};
    fields[m++] = {&ke->epsilon(), "epsilon [m^2/s^3]"};
  }
  const int n = g.cells();
  for (int c = 0; c < n; ++c)
    for (std::size_t i = 0; i < m; ++i)
      if (const auto& [a, name] = fields[i]; !std::isfinite((*a)[static_cast<std::size_t>(c)])) {
        const Vec3d x = g.centre(c);
        return fmt::format("step {} (t = {:.6g} s): the fluid cell ({}, {}, {}) centred at [{:.6g}, {:.6g}, {:.6g}] m has a "
                           "non-finite {}: {}",
                           step, t, g.coord(c, 0), g.coord(c, 1), g.dim() == 3 ? g.coord(c, 2) : 0, x.x, x.y, x.z, name,
                           (*a)[static_cast<std::size_t>(c)]);
      }
  return {};
}

}  // namespace sluice
